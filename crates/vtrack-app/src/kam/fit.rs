//! `kam fit`: both readings fitted to a sweep's impacts, the better kept, reported, written
//! as TOML with its residual plots.

use super::{FitOptions, Report};
use crate::error::{Error, Result};
use crate::report::{write_figure, Figure};
use std::fmt::Write as _;
use std::path::Path;
use vtrack_impact::calibration::{self, Holdout, Reading, Sample};
use vtrack_impact::{ImpactInput, KamCurve};
use vtrack_io::frame::{Column, Frame};
use vtrack_io::run_dir::write_atomic;

fn usage(m: impl Into<String>) -> Error {
    Error::usage(m)
}
fn invalid(m: impl Into<String>) -> Error {
    Error::invalid(m)
}

/// The impacts of a sweep's table as samples (ok rows with a flat and a positive F_max),
/// its title, and the rows left out because a value is outside what an impact can be, each
/// named by line and column.
fn samples(dir: &Path) -> Result<(Vec<Sample>, String, Vec<String>)> {
    let csv = dir.join("cases.csv");
    let text = std::fs::read_to_string(&csv).map_err(|e| {
        usage(format!(
            "cannot read {}: {e} (is it a sweep folder?)",
            csv.display()
        ))
    })?;
    let f = Frame::from_csv(&text, &csv.display().to_string()).map_err(invalid)?;
    let col = |n: &str| -> Result<&[f64]> {
        f.numbers(n)
            .ok_or_else(|| invalid(format!("{}: no column {n}", csv.display())))
    };
    let (v, l, d, r, p, fm) = (
        col("speed_kmh")?,
        col("flat_length_m")?,
        col("flat_depth_m")?,
        col("wheel_radius_m")?,
        col("static_wheel_load_n")?,
        col("impact_force_above_static_n")?,
    );
    let opt = |n: &str| f.numbers(n);
    let (xi, n1, n2, l0) = (
        opt("kam_xi_c"),
        opt("kam_n1"),
        opt("kam_n2"),
        opt("kam_l0_m"),
    );
    let ok: Vec<bool> = match f.column("status") {
        Some(Column::Text(s)) => s.iter().map(|s| s == "ok").collect(),
        _ => vec![true; f.rows()],
    };
    let mut out = Vec::new();
    let mut bad = Vec::new();
    for i in 0..f.rows() {
        if !ok[i] || fm[i].is_nan() || fm[i] <= 0.0 || l[i].is_nan() || l[i] <= 0.0 {
            continue;
        }
        // What a row must hold to be an impact (the ranges of the configuration's fields).
        let checks: [(&str, f64, bool, &str); 6] = [
            (
                "speed_kmh",
                v[i],
                v[i] > 0.0 && v[i] <= 500.0,
                "(0, 500] km/h",
            ),
            (
                "wheel_radius_m",
                r[i],
                (0.2..=1.0).contains(&r[i]),
                "[0.2, 1.0] m",
            ),
            (
                "flat_length_m",
                l[i],
                l[i] < r[i],
                "shorter than the wheel radius",
            ),
            (
                "flat_depth_m",
                d[i],
                d[i] > 0.0 && d[i] <= vtrack_core::flat::chord_depth(l[i], r[i]) * (1.0 + 1e-6),
                "(0, the chord depth]",
            ),
            (
                "static_wheel_load_n",
                p[i],
                p[i] > 0.0 && p[i] <= 1e6,
                "(0, 1e6] N",
            ),
            (
                "impact_force_above_static_n",
                fm[i],
                fm[i] <= 1e8,
                "(0, 1e8] N",
            ),
        ];
        if let Some((name, x, _, allowed)) = checks.iter().find(|c| !(c.1.is_finite() && c.2)) {
            bad.push(format!(
                "line {}, column {name} = {x}: allowed {allowed}",
                i + 2
            ));
            continue;
        }
        let shape = match (xi, n1, n2, l0) {
            (Some(a), Some(b), Some(c), Some(e)) if a[i].is_finite() && e[i] > 0.0 => {
                Some(KamCurve {
                    f_max: fm[i],
                    xi_c: a[i],
                    n1: b[i],
                    n2: c[i],
                    l0: e[i],
                })
            }
            _ => None,
        };
        out.push(Sample {
            input: ImpactInput {
                speed: v[i] / 3.6,
                flat_length: l[i],
                flat_depth: d[i],
                wheel_radius: r[i],
                static_load: p[i],
                psi: 0.0,
            },
            f_max: fm[i],
            shape,
        });
    }
    let def = std::fs::read_to_string(dir.join("sweep.toml")).unwrap_or_default();
    let title = def
        .lines()
        .find_map(|l| l.strip_prefix("title = "))
        .map(|t| t.trim_matches('"').to_string())
        .unwrap_or_else(|| dir.display().to_string());
    Ok((out, title, bad))
}

/// The report lines of the rows a table's fit left out.
fn skipped_text(file: &Path, bad: &[String]) -> String {
    if bad.is_empty() {
        return String::new();
    }
    let mut s = format!(
        "  left out {} rows of {} (not an impact):\n",
        bad.len(),
        file.join("cases.csv").display()
    );
    for b in bad.iter().take(10) {
        s.push_str(&format!("    {b}\n"));
    }
    if bad.len() > 10 {
        s.push_str(&format!("    … {} more\n", bad.len() - 10));
    }
    s
}

/// Fits both readings to the sweep's impacts, keeps the one asked (or the better by
/// cross-validation), reports it, writes it as TOML and plots its residuals.
pub fn fit(o: &FitOptions) -> Result<Report> {
    let (dir, holdout, worn, reading, folds, out) = (
        o.dir.as_path(),
        o.holdout.as_deref(),
        o.worn.as_deref(),
        o.reading.as_str(),
        o.folds,
        o.out.as_path(),
    );
    if !(2..=20).contains(&folds) {
        return Err(invalid(format!("--folds = {folds}: allowed 2–20")));
    }
    let (s, title, bad) = samples(dir)?;
    let source = format!(
        "vtrack sweep {} ({} impacts); regenerate: vtrack kam fit {}",
        dir.display(),
        s.len(),
        dir.display()
    );
    let per_fold = |e: String| {
        invalid(format!(
            "{e}: with --folds {folds} each fold is fitted on {} of the {} impacts; use more folds (up to 20) or a larger sweep",
            s.len() - s.len().div_ceil(folds),
            s.len()
        ))
    };
    let mut fitted = Vec::new();
    for r in [Reading::R1, Reading::R3] {
        let c = calibration::fit_reading(r, &s, title.clone(), source.clone()).map_err(invalid)?;
        let q = calibration::quality(&c, &s, folds).map_err(per_fold)?;
        fitted.push((c, q));
    }
    let (e1, e3) = (fitted[0].1.cv_mean_abs_rel, fitted[1].1.cv_mean_abs_rel);
    let pick =
        match reading {
            "r1" => 0,
            "r3" => 1,
            // A reading whose error is not a number never wins.
            "best" => match (e1.is_finite(), e3.is_finite()) {
                (true, true) => usize::from(e3 < e1),
                (true, false) => 0,
                (false, true) => 1,
                (false, false) => return Err(invalid(
                    "neither reading gives a finite cross-validated error: no calibration written",
                )),
            },
            other => return Err(invalid(format!("--reading = {other}: one of r1, r3, best"))),
        };
    let other_q = fitted[1 - pick].1.clone();
    let (mut cal, q) = fitted.swap_remove(pick);
    cal.quality = q;
    cal.other_reading = Some(other_q);
    let mut text = String::new();
    let mut skipped = skipped_text(dir, &bad);
    if let Some(w) = worn {
        let (ws, _, wbad) = samples(w)?;
        skipped.push_str(&skipped_text(w, &wbad));
        calibration::fit_depth(&mut cal, &ws, folds).map_err(invalid)?;
        cal.source.push_str(&format!(
            "; depth correction: {} worn-flat impacts of {}",
            ws.len(),
            w.display()
        ));
    }
    let hold = match holdout {
        Some(h) => {
            let (hs, _, hbad) = samples(h)?;
            skipped.push_str(&skipped_text(h, &hbad));
            let inputs: Vec<ImpactInput> = hs.iter().map(|x| x.input).collect();
            let mut pred = vec![0.0; hs.len()];
            cal.f_max_batch(&inputs, &mut pred);
            let (mean, _, max) = calibration::errors(&pred, &hs);
            cal.quality.holdout = Some(Holdout {
                source: h.display().to_string(),
                cases: hs.len(),
                mean_abs_rel: mean,
                max_rel: max,
            });
            Some((hs, pred))
        }
        None => None,
    };
    let _ = writeln!(
        text,
        "vtrack kam fit: {} impacts of {}\n  reading {:?}: cross-validated mean error {:.1} % (the other reading {:.1} %)",
        s.len(),
        dir.display(),
        cal.reading,
        100.0 * cal.quality.cv_mean_abs_rel,
        100.0 * cal.other_reading.as_ref().map_or(f64::NAN, |q| q.cv_mean_abs_rel)
    );
    text.push_str(&skipped);
    match (&cal.r1, &cal.r3) {
        (Some(r1), _) => {
            let _ = writeln!(
                text,
                "  k = {:.4e} N/m^n, n = {:.4}, mu = {:.1} kg, lambda = {:.3}, kappa_L = {:.3}, cap p = {:.3}, patch c = {:.3}, q = {:.3}",
                r1.k,
                r1.n,
                r1.mass,
                r1.lambda,
                r1.kappa_l,
                r1.cap.unwrap_or(f64::NAN),
                r1.patch.map_or(f64::NAN, |p| p.scale),
                r1.patch.map_or(f64::NAN, |p| p.exponent)
            );
            for (k, v) in &cal.r1_std_errors {
                let _ = writeln!(text, "    standard error of {k}: {v:.4}");
            }
        }
        (None, Some(r3)) => {
            let _ = writeln!(text, "  ln F_max = Σ b_i x_i:");
            for ((name, b), se) in calibration::FEATURES
                .iter()
                .zip(&r3.ln_f_max.coefficients)
                .zip(&r3.ln_f_max.std_errors)
            {
                let _ = writeln!(text, "    {name:<62} {b:>10.4} ± {se:.4}");
            }
        }
        _ => {}
    }
    let q = &cal.quality;
    let _ = writeln!(
        text,
        "  F_max relative error on the fitted cases: mean |e| {:.1} %, RMS {:.1} %, max {:.1} %",
        100.0 * q.mean_abs_rel,
        100.0 * q.rms_rel,
        100.0 * q.max_rel
    );
    let _ = writeln!(
        text,
        "  {}-fold cross-validation: mean |e| {:.1} %, max {:.1} %",
        q.cv_folds,
        100.0 * q.cv_mean_abs_rel,
        100.0 * q.cv_max_rel
    );
    if let Some(h) = &q.holdout {
        let _ = writeln!(
            text,
            "  held out ({} impacts of {}): mean |e| {:.1} %, max {:.1} %",
            h.cases,
            h.source,
            100.0 * h.mean_abs_rel,
            100.0 * h.max_rel
        );
    }
    if let (Some(g), Some(dq)) = (&cal.depth, &cal.depth_quality) {
        let _ = writeln!(
            text,
            "  depth correction ln(F/F_new) = Σ g_i y_i on {} worn flats:",
            dq.cases
        );
        for ((name, b), se) in calibration::DEPTH_FEATURES
            .iter()
            .zip(&g.coefficients)
            .zip(&g.std_errors)
        {
            let _ = writeln!(text, "    {name:<62} {b:>10.4} ± {se:.4}");
        }
        let _ = writeln!(
            text,
            "  worn flats: mean |e| {:.1} %, max {:.1} %; {}-fold cross-validation {:.1} % / {:.1} %",
            100.0 * dq.mean_abs_rel,
            100.0 * dq.max_rel,
            dq.cv_folds,
            100.0 * dq.cv_mean_abs_rel,
            100.0 * dq.cv_max_rel
        );
    }
    let _ = writeln!(text, "  domain: {}", cal.domain.describe());
    // Never a calibration with a number a prediction cannot use.
    cal.check().map_err(|e| {
        invalid(format!(
            "the fit is not usable, no calibration written: {e} (the table does not determine every coefficient: at least three values of each input, e.g. a Latin hypercube; a --worn sweep of new flats only has no depth to fit)"
        ))
    })?;
    // The calibration, then its plots.
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = out
        .file_name()
        .ok_or_else(|| usage(format!("--out {}: not a file name", out.display())))?
        .to_string_lossy()
        .to_string();
    std::fs::create_dir_all(parent)
        .map_err(|e| usage(format!("cannot create {}: {e}", parent.display())))?;
    let header = format!(
        "# KAM calibration written by vtrack kam fit (MODEL.md §9).\n# Track: {}\n# Domain: {}\n",
        cal.track,
        cal.domain.describe()
    );
    write_atomic(
        parent,
        &name,
        format!("{header}{}", cal.to_toml()).as_bytes(),
    )
    .map_err(Error::from)?;
    let stem = name.trim_end_matches(".toml");
    let plots = parent.join(format!("{stem}-plots"));
    std::fs::create_dir_all(&plots)
        .map_err(|e| usage(format!("cannot create {}: {e}", plots.display())))?;
    let inputs: Vec<ImpactInput> = s.iter().map(|x| x.input).collect();
    let mut pred = vec![0.0; s.len()];
    cal.f_max_batch(&inputs, &mut pred);
    for (stem, fig) in fit_figures(&s, &pred, hold.as_ref()) {
        write_figure(&plots, &stem, &fig).map_err(Error::from)?;
    }
    let _ = writeln!(
        text,
        "  wrote {} and plots in {}",
        out.display(),
        plots.display()
    );
    Ok(Report {
        text,
        files: vec![out.to_path_buf(), plots],
    })
}

/// Predicted against full-model F_max (identity line), and the residuals against each input.
fn fit_figures(
    s: &[Sample],
    pred: &[f64],
    hold: Option<&(Vec<Sample>, Vec<f64>)>,
) -> Vec<(String, Figure)> {
    let kn = |v: &[f64]| v.iter().map(|x| x * 1e-3).collect::<Vec<_>>();
    let full: Vec<f64> = s.iter().map(|x| x.f_max).collect();
    let hi = full.iter().chain(pred).fold(0.0f64, |a, &b| a.max(b)) * 1e-3;
    let mut fig = Figure::new(
        "KAM against the full model: peak force above static",
        "full model F_max, kN",
        "KAM F_max, kN",
    )
    .line("identity", vec![0.0, hi], vec![0.0, hi])
    .scatter("fitted cases", kn(&full), kn(pred));
    if let Some((hs, hp)) = hold {
        let hf: Vec<f64> = hs.iter().map(|x| x.f_max).collect();
        fig = fig.scatter("held-out cases", kn(&hf), kn(hp));
    }
    let mut out = vec![("kam_vs_full_model".to_string(), fig)];
    let rel: Vec<f64> = pred
        .iter()
        .zip(&full)
        .map(|(p, f)| 100.0 * (p / f - 1.0))
        .collect();
    type Input = (&'static str, &'static str, fn(&ImpactInput) -> f64);
    let inputs: [Input; 4] = [
        ("speed", "speed, km/h", |c| c.speed * 3.6),
        ("flat_length", "flat length, mm", |c| c.flat_length * 1e3),
        ("wheel_radius", "wheel radius, m", |c| c.wheel_radius),
        ("static_load", "static load, kN", |c| c.static_load * 1e-3),
    ];
    for (stem, label, g) in inputs {
        let x: Vec<f64> = s.iter().map(|c| g(&c.input)).collect();
        let (x0, x1) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        out.push((
            format!("residual_vs_{stem}"),
            Figure::new(
                &format!("KAM relative error against {label}"),
                label,
                "KAM / full model − 1, %",
            )
            .line("0", vec![x0, x1], vec![0.0, 0.0])
            .scatter("fitted cases", x, rel.clone()),
        ));
    }
    out
}
