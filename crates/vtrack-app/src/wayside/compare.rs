//! `vtrack wayside compare`: records with workshop-measured flats, KAM's predicted peaks
//! against the measured ones — relative deviations, the F-test of the variances, the paired
//! t-test and Bland–Altman limits (`vtrack_wayside::stats`), plots and a page.

use super::{bad_rows_text, read_rows, unit_of, Input, RecordsOptions};
use crate::error::{Error, Result};
use crate::progress::OnProgress;
use crate::report::{write_figure, Figure};
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};
use vtrack_impact::{Calibration, ImpactInput};
use vtrack_wayside::records::Row;
use vtrack_wayside::stats;

/// What `vtrack wayside compare` found.
pub struct CompareReport {
    pub records: PathBuf,
    pub out: PathBuf,
    /// The agreement statistics (KAM against measured, inside the calibrated domain).
    pub agreement: stats::Agreement,
    text: String,
}

impl fmt::Display for CompareReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// Compares KAM with every record that has a measured flat; writes `comparison.csv`, the
/// plots and `report.html`.
pub fn compare(c: &RecordsOptions, progress: OnProgress<'_>) -> Result<CompareReport> {
    let o = c.check_file()?;
    let mut meas = Vec::new();
    let mut pred = Vec::new();
    let mut speeds = Vec::new();
    std::fs::create_dir_all(&c.out).map_err(|e| Error::create(&c.out, e))?;
    let input = Input::File(&c.records);
    let unit = unit_of(&input);
    let mut rows: Vec<[String; 9]> = Vec::new();
    let mut outside = 0u64;
    let mut without = 0u64;
    let mut unseen = 0u64;
    let r = read_rows(input, &o.mapping, c.strict, progress, |row| {
        let Row::Good(rec) = row else { return };
        let Some(l) = rec.flat_length else {
            without += 1;
            return;
        };
        if rec.seen == Some(false) {
            // A labelled passage whose impact no zone saw: its reading is not the impact's.
            unseen += 1;
            return;
        }
        let rad = rec.diameter.map_or(c.radius_m, |d| 0.5 * d);
        let p0 = rec.static_force.unwrap_or(c.load_kn * 1e3);
        let depth = rec.flat_depth.unwrap_or_else(|| o.relation.depth(l, rad));
        let input = ImpactInput {
            speed: rec.speed,
            flat_length: l,
            flat_depth: depth,
            wheel_radius: rad,
            static_load: p0,
            psi: 0.0,
        };
        let inside = o.cal.domain.violations(&input).is_empty();
        if !inside {
            outside += 1;
        }
        let p = p0 + o.cal.f_max(&input);
        rows.push([
            rec.line.to_string(),
            format!("{:.3}", rec.speed * 3.6),
            format!("{:.3}", p0 * 1e-3),
            format!("{:.3}", l * 1e3),
            format!("{:.4}", depth * 1e3),
            format!("{:.3}", rec.peak * 1e-3),
            format!("{:.3}", p * 1e-3),
            format!("{:.5}", p / rec.peak - 1.0),
            u8::from(inside).to_string(),
        ]);
        if inside {
            meas.push(rec.peak);
            pred.push(p);
            speeds.push(rec.speed * 3.6);
        }
    })?;
    let mut text = format!("vtrack wayside compare: {}\n", c.records.display());
    text.push_str(&bad_rows_text(&r));
    let _ = writeln!(text, "  {} with a measured flat inside KAM's domain, {outside} outside it (not in the statistics), {without} without a measured flat, {unseen} labelled not seen by a zone (left out)", meas.len());
    let Some(a) = stats::agreement(&pred, &meas) else {
        let why = stats::why_no_agreement(&pred, &meas).unwrap_or_default();
        return Err(Error::invalid(format!(
            "{}: no comparison with the records that have a measured flat inside the calibrated domain ({}): {why}",
            c.records.display(),
            o.cal.domain.describe()
        )));
    };
    // Written only once the statistics exist: a refusal leaves no table behind.
    let head = [
        unit,
        "speed_kmh",
        "static_kn",
        "flat_length_mm",
        "flat_depth_mm",
        "measured_peak_kn",
        "kam_peak_kn",
        "relative_deviation",
        "in_domain",
    ];
    vtrack_io::run_dir::write_atomic(
        &c.out,
        "comparison.csv",
        vtrack_io::csv_out::to_csv(&head, &rows).as_bytes(),
    )?;
    let _ = writeln!(
        text,
        "  relative deviation (KAM − measured)/measured: mean {:+.2} %, variance {:.5}",
        100.0 * a.rel_mean,
        a.rel_variance
    );
    let _ = writeln!(
        text,
        "  F-test of the variances: F = {:.4}, p = {:.4} ({} pairs)",
        a.f, a.f_p, a.pairs
    );
    let _ = writeln!(
        text,
        "  paired t-test: t = {:.4}, df = {}, p = {:.4}",
        a.t, a.t_df, a.t_p
    );
    let _ = writeln!(
        text,
        "  Bland–Altman: bias {:+.2} kN, 95 % limits of agreement {:+.2} … {:+.2} kN",
        a.bias * 1e-3,
        a.limits.0 * 1e-3,
        a.limits.1 * 1e-3
    );
    let kn = |v: &[f64]| v.iter().map(|x| x * 1e-3).collect::<Vec<_>>();
    let hi = meas.iter().chain(&pred).fold(0.0f64, |m, &x| m.max(x)) * 1e-3;
    let lo = meas
        .iter()
        .chain(&pred)
        .fold(f64::INFINITY, |m, &x| m.min(x))
        * 1e-3;
    let (speed_lo, speed_hi) = speeds
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let dev: Vec<f64> = pred
        .iter()
        .zip(&meas)
        .map(|(p, m)| 100.0 * (p / m - 1.0))
        .collect();
    let figs = [
        (
            "measured_vs_kam",
            Figure::new(
                "KAM against the detector: peak vertical force",
                "measured peak, kN",
                "KAM peak, kN",
            )
            .line("identity", vec![lo, hi], vec![lo, hi])
            .scatter("records", kn(&meas), kn(&pred)),
        ),
        (
            "deviation_vs_speed",
            Figure::new(
                "relative deviation against speed",
                "speed, km/h",
                "(KAM − measured)/measured, %",
            )
            .line("0", vec![speed_lo, speed_hi], vec![0.0, 0.0])
            .scatter("records", speeds.clone(), dev.clone()),
        ),
        ("deviation_histogram", histogram(&dev)),
    ];
    for (stem, f) in &figs {
        write_figure(&c.out, stem, f)?;
    }
    let page = report_page(&c.records, &o.cal, &a, outside, without, &figs);
    vtrack_io::run_dir::write_atomic(&c.out, "report.html", page.as_bytes())?;
    let _ = writeln!(
        text,
        "  comparison.csv, plots and report.html in {}",
        c.out.display()
    );
    Ok(CompareReport {
        records: c.records.clone(),
        out: c.out.clone(),
        agreement: a,
        text,
    })
}

/// Relative deviations as a histogram (a step line over 5 %-wide bins).
fn histogram(dev: &[f64]) -> Figure {
    let w = 5.0;
    let lo = (dev.iter().fold(f64::INFINITY, |a, &b| a.min(b)) / w).floor() * w;
    let hi = (dev.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) / w).floor() * w + w;
    let n = (((hi - lo) / w).round() as usize).clamp(1, 200);
    let mut count = vec![0.0; n];
    for d in dev {
        count[(((d - lo) / w) as usize).min(n - 1)] += 1.0;
    }
    let (mut x, mut y) = (vec![lo], vec![0.0]);
    for (k, c) in count.iter().enumerate() {
        let a = lo + k as f64 * w;
        x.extend([a, a + w]);
        y.extend([*c, *c]);
    }
    x.push(hi);
    y.push(0.0);
    Figure::new(
        "relative deviations",
        "(KAM − measured)/measured, % (5 % bins)",
        "records",
    )
    .line("count", x, y)
}

fn report_page(
    records: &Path,
    cal: &Calibration,
    a: &stats::Agreement,
    outside: u64,
    without: u64,
    figs: &[(&str, Figure)],
) -> String {
    let esc = crate::report::esc;
    let mut h = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>vtrack wayside compare</title>\n");
    h.push_str(crate::report::STYLE);
    h.push_str("</head><body>\n<h1>KAM against detector records</h1>\n");
    let _ = writeln!(
        h,
        "<p>{} — {} records with a measured flat inside KAM's domain ({} outside it, {} without a measured flat). KAM: reading {:?}, {}; valid for {}.</p>",
        esc(&records.display().to_string()),
        a.pairs,
        outside,
        without,
        cal.reading,
        esc(&cal.track),
        esc(&cal.domain.describe())
    );
    h.push_str("<table><tr><th>statistic</th><th>value</th><th>meaning</th></tr>\n");
    let rows = [
        (
            "relative deviation, mean",
            format!("{:+.2} %", 100.0 * a.rel_mean),
            "(KAM − measured)/measured",
        ),
        (
            "relative deviation, variance",
            format!("{:.5}", a.rel_variance),
            "sample variance",
        ),
        (
            "F = var(KAM)/var(measured)",
            format!("{:.4}", a.f),
            "variance ratio",
        ),
        (
            "F-test p (two-sided)",
            format!("{:.4}", a.f_p),
            "p ≥ 0.05: the variances differ insignificantly",
        ),
        (
            "paired t",
            format!("{:.4} (df {})", a.t, a.t_df),
            "mean difference over its standard error",
        ),
        (
            "paired t-test p (two-sided)",
            format!("{:.4}", a.t_p),
            "p ≥ 0.05: no significant bias",
        ),
        (
            "Bland–Altman bias",
            format!("{:+.2} kN", a.bias * 1e-3),
            "mean of KAM − measured",
        ),
        (
            "95 % limits of agreement",
            format!("{:+.2} … {:+.2} kN", a.limits.0 * 1e-3, a.limits.1 * 1e-3),
            "bias ± 1.96 sd",
        ),
    ];
    for (k, v, m) in rows {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(k),
            esc(&v),
            esc(m)
        );
    }
    h.push_str("</table>\n");
    for (stem, f) in figs {
        let _ = writeln!(h, "<figure id=\"{stem}\">{}</figure>", f.to_svg());
    }
    h.push_str("</body></html>\n");
    h
}
