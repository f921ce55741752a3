//! `vtrack kam fit | predict | compare`: the closed-form impact force (MODEL.md §9) from the
//! shell: calibrations fitted on sweep tables, predictions with their validity range, and the
//! KAM curve over a full-model run's force history.

use crate::error::{Error, Result};
use crate::report::{write_figure, Figure};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtrack_core::config::Config;
use vtrack_impact::calibration::{self, Calibration, Holdout, Reading, Sample};
use vtrack_impact::methods::{self, JenkinsTrack};
use vtrack_impact::{ImpactInput, KamCurve, Method};
use vtrack_io::frame::{Column, Frame};
use vtrack_io::run_dir::write_atomic;

/// `kam fit`: what to fit.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// Folder of a finished impact-mode sweep (cases.csv).
    pub dir: PathBuf,
    /// A second sweep the fit does not see, to report the held-out error.
    pub holdout: Option<PathBuf>,
    /// A sweep of worn (shallow) flats: fits the depth correction on top (else worn flats
    /// are scaled by S.3.3's Δ/Δ_F).
    pub worn: Option<PathBuf>,
    /// r1, r3 or best (lower cross-validated mean error).
    pub reading: String,
    /// Folds of the cross-validation.
    pub folds: usize,
    /// The calibration file to write; its plots go to `STEM-plots/` beside it.
    pub out: PathBuf,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            dir: PathBuf::new(),
            holdout: None,
            worn: None,
            reading: "best".into(),
            folds: 5,
            out: PathBuf::from("kam.toml"),
        }
    }
}

/// `kam predict`: one case (speed, length, ...) or a CSV batch (`input`).
#[derive(Clone, Debug)]
pub struct PredictOptions {
    pub speed_kmh: Option<f64>,
    pub flat_length_mm: Option<f64>,
    /// Flat depth, mm (default: by `relation` from the length).
    pub depth_mm: Option<f64>,
    /// chord (new flat), rounded (Zhu, L²/16R) or sagitta (L²/8R).
    pub relation: String,
    pub radius_m: f64,
    pub load_kn: f64,
    /// Deviation angle of the deflected rail, rad.
    pub psi_rad: f64,
    /// Work ratio of the zones (R1 only; default: the calibration's).
    pub lambda: Option<f64>,
    /// Calibration file (default: the shipped one).
    pub calibration: Option<PathBuf>,
    /// kam, hertz-drop, hertz-drop-capped, jenkins-p1, jenkins-p2, or all.
    pub method: String,
    /// Unsprung mass for Hertz drop and Jenkins, kg (default: the reference m1 + m2).
    pub mass_kg: Option<f64>,
    /// Jenkins' track: stiffness N/m, damping N s/m, mass kg, rail mass kg (default: derived
    /// from the reference track).
    pub track: Option<Vec<f64>>,
    /// A CSV of cases: speed_kmh, flat_length_mm, radius_m, load_kn [, depth_mm, psi_rad].
    pub input: Option<PathBuf>,
    /// Predict outside the calibrated domain (with a warning) instead of refusing.
    pub extrapolate: bool,
    /// Folder for curve.csv and its plot (one case) or predictions.csv (batch).
    pub out: PathBuf,
}

impl Default for PredictOptions {
    fn default() -> Self {
        PredictOptions {
            speed_kmh: None,
            flat_length_mm: None,
            depth_mm: None,
            relation: "chord".into(),
            radius_m: 0.495,
            load_kn: 100.0,
            psi_rad: 0.0,
            lambda: None,
            calibration: None,
            method: "kam".into(),
            mass_kg: None,
            track: None,
            input: None,
            extrapolate: false,
            out: PathBuf::from("kam-predict"),
        }
    }
}

/// What a `kam` workflow did: its printed report and the files it wrote.
#[derive(Clone, Debug)]
pub struct Report {
    pub text: String,
    pub files: Vec<PathBuf>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

fn usage(m: impl Into<String>) -> Error {
    Error::usage(m)
}
fn invalid(m: impl Into<String>) -> Error {
    Error::invalid(m)
}

/// A calibration file written by `kam fit`, or the shipped one.
pub fn load_calibration(path: Option<&Path>) -> Result<Calibration> {
    match path {
        None => Ok(Calibration::reference()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| usage(format!("cannot read {}: {e}", p.display())))?;
            Calibration::from_toml(&text).map_err(|e| invalid(format!("{}: {e}", p.display())))
        }
    }
}

/// The impacts of a sweep's table as samples (ok rows with a flat and a positive F_max).
fn samples(dir: &Path) -> Result<(Vec<Sample>, String)> {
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
    for i in 0..f.rows() {
        if !ok[i] || fm[i].is_nan() || fm[i] <= 0.0 || l[i].is_nan() || l[i] <= 0.0 {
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
    Ok((out, title))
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
    let (s, title) = samples(dir)?;
    let source = format!(
        "vtrack sweep {} ({} impacts); regenerate: vtrack kam fit {}",
        dir.display(),
        s.len(),
        dir.display()
    );
    let mut fitted = Vec::new();
    for r in [Reading::R1, Reading::R3] {
        let c = calibration::fit_reading(r, &s, title.clone(), source.clone()).map_err(invalid)?;
        let q = calibration::quality(&c, &s, folds).map_err(invalid)?;
        fitted.push((c, q));
    }
    let pick = match reading {
        "r1" => 0,
        "r3" => 1,
        "best" => usize::from(fitted[1].1.cv_mean_abs_rel < fitted[0].1.cv_mean_abs_rel),
        other => return Err(invalid(format!("--reading = {other}: one of r1, r3, best"))),
    };
    let other_q = fitted[1 - pick].1.clone();
    let (mut cal, q) = fitted.swap_remove(pick);
    cal.quality = q;
    cal.other_reading = Some(other_q);
    let mut text = String::new();
    if let Some(w) = worn {
        let (ws, _) = samples(w)?;
        calibration::fit_depth(&mut cal, &ws, folds).map_err(invalid)?;
        cal.source.push_str(&format!(
            "; depth correction: {} worn-flat impacts of {}",
            ws.len(),
            w.display()
        ));
    }
    let hold = match holdout {
        Some(h) => {
            let (hs, _) = samples(h)?;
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

fn positive(name: &str, v: Option<f64>, unit: &str) -> Result<f64> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(invalid(format!(
            "{name} = {x}: must be a positive number, {unit}"
        ))),
        None => Err(usage(format!("{name} is required (or --input cases.csv)"))),
    }
}

fn case_of(
    speed_kmh: f64,
    length_mm: f64,
    depth_mm: Option<f64>,
    relation: &str,
    radius_m: f64,
    load_kn: f64,
    psi: f64,
) -> Result<ImpactInput> {
    let (l, r) = (length_mm * 1e-3, radius_m);
    if !(0.2..=1.0).contains(&r) {
        return Err(invalid(format!("radius = {r} m: allowed 0.2–1.0 m")));
    }
    if l.is_nan() || l >= r {
        return Err(invalid(format!(
            "flat length = {length_mm} mm: must be shorter than the radius ({} mm)",
            r * 1e3
        )));
    }
    if !psi.is_finite() || psi.abs() > 0.2 {
        return Err(invalid(format!("psi = {psi} rad: allowed −0.2–0.2 rad")));
    }
    let chord = vtrack_core::flat::chord_depth(l, r);
    let depth = match depth_mm {
        Some(d) if d.is_finite() && d > 0.0 => {
            if d * 1e-3 > chord * (1.0 + 1e-9) {
                return Err(invalid(format!(
                    "depth = {d} mm: deeper than the chord of a {length_mm} mm flat ({:.4} mm)",
                    chord * 1e3
                )));
            }
            d * 1e-3
        }
        Some(d) => return Err(invalid(format!("depth = {d} mm: must be positive"))),
        None => match relation {
            "chord" => chord,
            "rounded" => vtrack_core::flat::zhu_rounded_depth(l, r),
            "sagitta" => vtrack_core::flat::sagitta_depth(l, r).min(chord),
            other => {
                return Err(invalid(format!(
                    "--relation = {other}: one of chord, rounded, sagitta"
                )))
            }
        },
    };
    Ok(ImpactInput {
        speed: speed_kmh / 3.6,
        flat_length: l,
        flat_depth: depth,
        wheel_radius: r,
        static_load: load_kn * 1e3,
        psi,
    })
}

/// The methods to evaluate and the reference parameters they need.
struct Methods {
    list: Vec<Method>,
    cal: Calibration,
    mass: f64,
    track: JenkinsTrack,
    steel: f64,
}

impl Methods {
    fn force(&self, m: Method, c: &ImpactInput) -> f64 {
        let ch = 4.0 / 3.0 * self.steel * c.wheel_radius.sqrt();
        match m {
            Method::Kam => self.cal.curve(c).f_max,
            Method::HertzDrop => {
                methods::hertz_drop(ch, self.mass, methods::drop_velocity(c, self.mass, false))
            }
            Method::HertzDropCapped => {
                methods::hertz_drop(ch, self.mass, methods::drop_velocity(c, self.mass, true))
            }
            Method::JenkinsP1 => methods::jenkins_p1(c, self.mass, ch, &self.track),
            Method::JenkinsP2 => methods::jenkins_p2(c, self.mass, &self.track),
        }
    }
}

/// Peak impact force (and KAM's curve) of one case, or of every row of a CSV batch.
pub fn predict(p: &PredictOptions) -> Result<Report> {
    let mut cal = load_calibration(p.calibration.as_deref())?;
    if let Some(l) = p.lambda {
        if !(l.is_finite() && l > 0.0) {
            return Err(invalid(format!("--lambda = {l}: must be positive")));
        }
        let Some(r1) = cal.r1.as_mut() else {
            return Err(invalid(
                "--lambda applies to reading r1; this calibration is r3",
            ));
        };
        r1.lambda = l;
    }
    let list = if p.method == "all" {
        Method::ALL.iter().map(|m| m.1).collect()
    } else {
        vec![Method::parse(&p.method).map_err(invalid)?]
    };
    let reference = Config::default();
    let mass = match p.mass_kg {
        Some(m) if m.is_finite() && m > 0.0 => m,
        Some(m) => return Err(invalid(format!("--mass-kg = {m}: must be positive"))),
        None => vtrack_impact::unsprung_mass(&reference),
    };
    let track = match &p.track {
        Some(t) if t.iter().all(|x| x.is_finite() && *x >= 0.0) && t[0] > 0.0 => JenkinsTrack {
            stiffness: t[0],
            damping: t[1],
            mass: t[2],
            rail_mass: t[3],
        },
        Some(t) => {
            return Err(invalid(format!(
                "--track = {t:?}: four non-negative numbers, stiffness > 0"
            )))
        }
        None => JenkinsTrack::from_config(&reference).map_err(invalid)?,
    };
    let m = Methods {
        list,
        cal,
        mass,
        track,
        steel: vtrack_impact::kam::STEEL_CONTACT_MODULUS,
    };
    match &p.input {
        Some(path) => predict_batch(p, &m, path),
        None => predict_one(p, &m),
    }
}

fn predict_one(p: &PredictOptions, m: &Methods) -> Result<Report> {
    let c = case_of(
        positive("--speed-kmh", p.speed_kmh, "km/h")?,
        positive("--flat-length-mm", p.flat_length_mm, "mm")?,
        p.depth_mm,
        &p.relation,
        p.radius_m,
        positive("--load-kn", Some(p.load_kn), "kN")?,
        p.psi_rad,
    )?;
    let mut text = String::new();
    let outside = m.cal.domain.violations(&c);
    if m.list.contains(&Method::Kam) && !outside.is_empty() {
        if !p.extrapolate {
            return Err(invalid(format!(
                "outside the calibrated domain ({}): {}; use --extrapolate to predict anyway",
                m.cal.domain.describe(),
                outside.join("; ")
            )));
        }
        let _ = writeln!(text, "warning: extrapolating KAM: {}", outside.join("; "));
    }
    let _ = writeln!(
        text,
        "case: V {:.1} km/h, L_F {:.1} mm, depth {:.3} mm ({:.0} % of the chord's), R_W {} m, P0 {:.1} kN, psi {} rad",
        c.speed * 3.6,
        c.flat_length * 1e3,
        c.flat_depth * 1e3,
        100.0 * c.depth_ratio(),
        c.wheel_radius,
        c.static_load * 1e-3,
        c.psi
    );
    for &method in &m.list {
        let f = m.force(method, &c);
        let _ = writeln!(
            text,
            "  {:<18} F_max {:>9.1} kN above static, {:>9.1} kN with it",
            method.name(),
            f * 1e-3,
            (f + c.static_load) * 1e-3
        );
    }
    if m.list.contains(&Method::Kam) {
        let k = m.cal.curve(&c);
        let _ = writeln!(
            text,
            "  KAM curve: impact duration {:.3} ms (L0 {:.1} mm), peak at xi_C {:.3}, n1 {:.3}, n2 {:.3}; reading {:?}",
            k.duration(c.speed) * 1e3,
            k.l0 * 1e3,
            k.xi_c,
            k.n1,
            k.n2,
            m.cal.reading
        );
        let _ = writeln!(text, "  valid for {}", m.cal.domain.describe());
        let _ = writeln!(
            text,
            "  worn flats: {}",
            match &m.cal.depth_quality {
                Some(d) => format!(
                    "depth correction fitted on {} full-model impacts (cross-validated mean error {:.1} %, max {:.1} %)",
                    d.cases,
                    100.0 * d.cv_mean_abs_rel,
                    100.0 * d.cv_max_rel
                ),
                None => "scaled by Δ/Δ_F (S.3.3)".to_string(),
            }
        );
        let q = &m.cal.quality;
        let _ = writeln!(
            text,
            "  calibration error against the full model: mean {:.1} %, max {:.1} % (cross-validated {:.1} % / {:.1} %)",
            100.0 * q.mean_abs_rel,
            100.0 * q.max_rel,
            100.0 * q.cv_mean_abs_rel,
            100.0 * q.cv_max_rel
        );
        // The curve F(t), static part included.
        let n = 401;
        let t_end = k.duration(c.speed);
        let mut csv = String::from("time_s,xi,dynamic_force_n,contact_force_n\n");
        let (mut ts, mut fs) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let xi = i as f64 / (n - 1) as f64;
            let f = k.force(xi);
            let _ = writeln!(
                csv,
                "{:.9e},{xi:.6},{f:.6e},{:.6e}",
                xi * t_end,
                f + c.static_load
            );
            ts.push(xi * t_end * 1e3);
            fs.push((f + c.static_load) * 1e-3);
        }
        std::fs::create_dir_all(&p.out)
            .map_err(|e| usage(format!("cannot create {}: {e}", p.out.display())))?;
        write_atomic(&p.out, "curve.csv", csv.as_bytes()).map_err(Error::from)?;
        let fig = Figure::new(
            "KAM contact force over the impact",
            "time from the start of the impact, ms",
            "contact force, kN",
        )
        .line("KAM F_stat + F_dinam", ts, fs);
        write_figure(&p.out, "curve", &fig).map_err(Error::from)?;
        let _ = writeln!(text, "  curve.csv and curve.svg/png in {}", p.out.display());
    }
    Ok(Report {
        text,
        files: if m.list.contains(&Method::Kam) {
            vec![p.out.join("curve.csv")]
        } else {
            Vec::new()
        },
    })
}

fn predict_batch(p: &PredictOptions, m: &Methods, path: &Path) -> Result<Report> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| usage(format!("cannot read {}: {e}", path.display())))?;
    let f = Frame::from_csv(&text, &path.display().to_string()).map_err(invalid)?;
    let need = |n: &str| {
        f.numbers(n).ok_or_else(|| {
            invalid(format!(
                "{}: no numeric column {n} (columns: speed_kmh, flat_length_mm, radius_m, load_kn, optional depth_mm, psi_rad)",
                path.display()
            ))
        })
    };
    let (v, l, r, w) = (
        need("speed_kmh")?,
        need("flat_length_mm")?,
        need("radius_m")?,
        need("load_kn")?,
    );
    let (d, psi) = (f.numbers("depth_mm"), f.numbers("psi_rad"));
    let mut cases = Vec::with_capacity(f.rows());
    let mut bad = Vec::new();
    let mut outside = Vec::new();
    for i in 0..f.rows() {
        let depth = d.map(|d| d[i]).filter(|x| !x.is_nan());
        let c = case_of(
            v[i],
            l[i],
            depth,
            &p.relation,
            r[i],
            w[i],
            psi.map_or(0.0, |p| p[i]),
        )
        .and_then(|c| {
            if c.speed > 0.0 && c.static_load > 0.0 && c.flat_length > 0.0 {
                Ok(c)
            } else {
                Err(invalid("speed, length and load must be positive"))
            }
        });
        match c {
            Ok(c) => {
                let o = m.cal.domain.violations(&c);
                if !o.is_empty() {
                    outside.push(format!("line {}: {}", i + 2, o.join("; ")));
                }
                cases.push(Some(c));
            }
            Err(e) => {
                bad.push(format!("line {}: {e}", i + 2));
                cases.push(None);
            }
        }
    }
    if !bad.is_empty() {
        return Err(invalid(format!(
            "{}: {} bad rows:\n  {}",
            path.display(),
            bad.len(),
            bad.join("\n  ")
        )));
    }
    if m.list.contains(&Method::Kam) && !outside.is_empty() && !p.extrapolate {
        return Err(invalid(format!(
            "{} rows outside the calibrated domain ({}); use --extrapolate to predict anyway:\n  {}",
            outside.len(),
            m.cal.domain.describe(),
            outside.iter().take(20).cloned().collect::<Vec<_>>().join("\n  ")
        )));
    }
    let mut csv = String::from("speed_kmh,flat_length_mm,depth_mm,radius_m,load_kn,psi_rad");
    for method in &m.list {
        let _ = write!(csv, ",{}_n", method.name().replace('-', "_"));
    }
    csv.push_str(",kam_duration_s,in_domain\n");
    let rows: Vec<ImpactInput> = cases.into_iter().flatten().collect();
    for c in &rows {
        let _ = write!(
            csv,
            "{},{},{:.6},{},{},{}",
            c.speed * 3.6,
            c.flat_length * 1e3,
            c.flat_depth * 1e3,
            c.wheel_radius,
            c.static_load * 1e-3,
            c.psi
        );
        for &method in &m.list {
            let _ = write!(csv, ",{:.6e}", m.force(method, c));
        }
        let k = m.cal.curve(c);
        let _ = writeln!(
            csv,
            ",{:.6e},{}",
            k.duration(c.speed),
            u8::from(m.cal.domain.violations(c).is_empty())
        );
    }
    std::fs::create_dir_all(&p.out)
        .map_err(|e| usage(format!("cannot create {}: {e}", p.out.display())))?;
    write_atomic(&p.out, "predictions.csv", csv.as_bytes()).map_err(Error::from)?;
    let mut text = format!(
        "vtrack kam predict: {} cases of {} -> {}\n  valid for {}\n",
        rows.len(),
        path.display(),
        p.out.join("predictions.csv").display(),
        m.cal.domain.describe()
    );
    if !outside.is_empty() {
        let _ = writeln!(
            text,
            "warning: {} rows extrapolated (in_domain = 0)",
            outside.len()
        );
    }
    Ok(Report {
        text,
        files: vec![p.out.join("predictions.csv")],
    })
}

/// KAM's curve over each impact of a finished run (`out`: default RUN_DIR/kam).
pub fn compare(dir: &Path, calibration: Option<&Path>, out: Option<PathBuf>) -> Result<Report> {
    let cal = load_calibration(calibration)?;
    let (r, config_text) = vtrack_io::run_dir::read_run(dir)?;
    let cfg: Config = vtrack_io::load::config_from_toml(&config_text, &dir.join("config.toml"))
        .map_err(|e| invalid(e.to_string()))?;
    let c = ImpactInput::from_config(&cfg).ok_or_else(|| {
        invalid(format!(
            "{}: the run has no parametric wheel flat to compare",
            dir.display()
        ))
    })?;
    let t = r.series.column("time_s").unwrap_or_default();
    let f = r.series.column("contact_force_n").unwrap_or_default();
    if t.len() < 4 {
        return Err(invalid(format!(
            "{}: the time series is too short",
            dir.display()
        )));
    }
    let dt = t[1] - t[0];
    let fs = r.summary.static_contact_force_n;
    let out = out.unwrap_or_else(|| dir.join("kam"));
    std::fs::create_dir_all(&out)
        .map_err(|e| usage(format!("cannot create {}: {e}", out.display())))?;
    let k = cal.curve(&c);
    let mut text = format!(
        "vtrack kam compare: {} impacts of {} against KAM (reading {:?}; {})\n",
        r.summary.impacts.len(),
        dir.display(),
        cal.reading,
        if cal.domain.violations(&c).is_empty() {
            "in its domain".to_string()
        } else {
            format!(
                "outside its domain: {}",
                cal.domain.violations(&c).join("; ")
            )
        }
    );
    let mut csv = String::from("impact,time_s,full_model_f_max_n,kam_f_max_n,relative_error,full_model_pulse_ms,kam_duration_ms\n");
    for (n, imp) in r
        .summary
        .impacts
        .iter()
        .filter(|i| i.wheel == 0)
        .enumerate()
    {
        let peak = t
            .iter()
            .position(|&x| x >= imp.time_s - 0.5 * dt)
            .unwrap_or(0);
        let lo = peak.saturating_sub((0.002 / dt) as usize);
        let hi = (peak + (0.002 / dt) as usize + 1).min(f.len());
        let peak = (lo..hi)
            .max_by(|&a, &b| f[a].total_cmp(&f[b]))
            .unwrap_or(peak);
        let Some(shape) = vtrack_impact::shape::fit_pulse(&f, dt, fs, c.speed, peak) else {
            continue;
        };
        let t0 = shape.t_start;
        let w0 = ((t0 - 0.003) / dt).max(0.0) as usize;
        let w1 =
            (((t0 + 2.0 * k.duration(c.speed).max(shape.curve.duration(c.speed)) + 0.003) / dt)
                as usize)
                .min(f.len());
        let ts: Vec<f64> = (w0..w1).map(|i| (t[i] - t0) * 1e3).collect();
        let full: Vec<f64> = (w0..w1).map(|i| f[i] * 1e-3).collect();
        let kam: Vec<f64> = (w0..w1)
            .map(|i| (fs + k.force_at(t[i] - t0, c.speed)) * 1e-3)
            .collect();
        let fig = Figure::new(
            &format!(
                "impact {} at {:.4} s: full model and KAM",
                n + 1,
                imp.time_s
            ),
            "time from the pulse start, ms",
            "contact force, kN",
        )
        .line("full model", ts.clone(), full)
        .line("KAM (aligned at the pulse start)", ts, kam);
        write_figure(&out, &format!("impact_{}", n + 1), &fig).map_err(Error::from)?;
        let fm = shape.curve.f_max;
        let _ = writeln!(
            csv,
            "{},{:.6},{:.6e},{:.6e},{:.6},{:.6},{:.6}",
            n + 1,
            imp.time_s,
            fm,
            k.f_max,
            k.f_max / fm - 1.0,
            shape.curve.duration(c.speed) * 1e3,
            k.duration(c.speed) * 1e3
        );
        let _ = writeln!(
            text,
            "  impact {} at {:.4} s: full model {:.1} kN above static, KAM {:.1} kN ({:+.1} %); pulse {:.3} ms, KAM {:.3} ms",
            n + 1,
            imp.time_s,
            fm * 1e-3,
            k.f_max * 1e-3,
            100.0 * (k.f_max / fm - 1.0),
            shape.curve.duration(c.speed) * 1e3,
            k.duration(c.speed) * 1e3
        );
    }
    write_atomic(&out, "kam_compare.csv", csv.as_bytes()).map_err(Error::from)?;
    let _ = writeln!(text, "  plots and kam_compare.csv in {}", out.display());
    Ok(Report {
        text,
        files: vec![out.join("kam_compare.csv")],
    })
}
