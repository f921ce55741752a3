//! `vtrack compare DIR1 DIR2 ...`: several finished runs on shared axes — contact force over
//! the run, each run's largest impact (time from its peak), the amplitude spectra of contact
//! force (whole run and impact window) and of the wheel acceleration — and their summaries side
//! by side (printed, `summary.csv`, and a self-contained `compare.html`).

use crate::error::{Error, Result};
use crate::report::{esc, Figure};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtrack_core::results::RunResults;
use vtrack_core::spectrum::Spectrum;
use vtrack_io::run_dir::{read_run, write_atomic};

/// Half-width of the impact overlay, s (as the single-run zoom).
const ZOOM: f64 = 0.005;
/// Highest frequency plotted, Hz.
const SPECTRUM_MAX_HZ: f64 = 3000.0;

/// One run to compare: its label and results.
pub struct Run {
    pub label: String,
    pub results: RunResults,
}

/// Reads the runs; labels default to the folder names (made unique by their position).
pub fn load(dirs: &[PathBuf], labels: Option<&str>) -> Result<Vec<Run>> {
    if dirs.len() < 2 {
        return Err(Error::usage(format!(
            "compare needs at least two run folders, got {}",
            dirs.len()
        )));
    }
    let given: Vec<String> = labels
        .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
        .unwrap_or_default();
    if labels.is_some() && given.len() != dirs.len() {
        return Err(Error::usage(format!(
            "--labels has {} names for {} runs",
            given.len(),
            dirs.len()
        )));
    }
    let mut runs = Vec::new();
    for (i, d) in dirs.iter().enumerate() {
        let (results, _) = read_run(d)?;
        let mut label = given.get(i).cloned().unwrap_or_else(|| folder_name(d));
        if given.is_empty() && runs.iter().any(|r: &Run| r.label == label) {
            label = format!("{label} ({})", i + 1);
        }
        runs.push(Run { label, results });
    }
    Ok(runs)
}

fn folder_name(d: &Path) -> String {
    d.canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_else(|| d.display().to_string())
}

fn spectrum_line(f: Figure, label: &str, s: &Spectrum, k: f64) -> Figure {
    let (x, y): (Vec<f64>, Vec<f64>) = s
        .frequency
        .iter()
        .zip(&s.amplitude)
        .filter(|(f, _)| **f <= SPECTRUM_MAX_HZ)
        .map(|(f, a)| (*f, a * k))
        .unzip();
    f.line(label, x, y)
}

/// The comparison figures, as (file stem, figure).
pub fn figures(runs: &[Run]) -> Vec<(&'static str, Figure)> {
    let mut force = Figure::new(
        "Contact force of the compared runs",
        "time, s",
        "contact force, kN",
    );
    let mut zoom = Figure::new(
        "Largest impact of each run",
        "time from the run's largest impact, ms",
        "contact force, kN",
    );
    let mut spec = Figure::new(
        "Amplitude spectrum of the contact force, whole run",
        "frequency, Hz",
        "amplitude, kN",
    );
    let mut ispec = Figure::new(
        "Amplitude spectrum of the contact force around the largest impact",
        "frequency, Hz",
        "amplitude, kN",
    );
    let mut aspec = Figure::new(
        "Amplitude spectrum of the wheel (m1) acceleration, whole run",
        "frequency, Hz",
        "amplitude, m/s²",
    );
    for r in runs {
        let res = &r.results;
        let t = res.series.column("time_s").unwrap_or_default();
        let f = res.series.column("contact_force_n").unwrap_or_default();
        force = force.line(&r.label, t.clone(), f.iter().map(|v| v * 1e-3).collect());
        let s = &res.summary;
        let tc = s
            .largest_impact()
            .map_or(s.peak_contact_force_time_s, |i| i.time_s);
        let (zx, zy): (Vec<f64>, Vec<f64>) = t
            .iter()
            .zip(&f)
            .filter(|(x, _)| (**x - tc).abs() <= ZOOM)
            .map(|(x, v)| ((x - tc) * 1e3, v * 1e-3))
            .unzip();
        zoom = zoom.line(&r.label, zx, zy);
        spec = spectrum_line(spec, &r.label, &res.spectrum_force, 1e-3);
        ispec = spectrum_line(ispec, &r.label, &res.impact_spectrum_force, 1e-3);
        aspec = spectrum_line(aspec, &r.label, &res.spectrum_acceleration, 1.0);
    }
    vec![
        ("contact_force", force),
        ("impact_zoom", zoom),
        ("spectrum_force", spec),
        ("impact_spectrum_force", ispec),
        ("spectrum_acceleration", aspec),
    ]
}

/// Rows of the side-by-side summary: (quantity with unit, value per run).
pub fn summary_rows(runs: &[Run]) -> Vec<(String, Vec<String>)> {
    let mut rows = vec![
        (
            "preset".to_string(),
            runs.iter()
                .map(|r| {
                    r.results
                        .summary
                        .preset
                        .clone()
                        .unwrap_or_else(|| "-".into())
                })
                .collect(),
        ),
        (
            "completed".to_string(),
            runs.iter()
                .map(|r| r.results.summary.completed.to_string())
                .collect(),
        ),
    ];
    let per_run: Vec<_> = runs.iter().map(|r| r.results.summary.metrics()).collect();
    for (k, m) in per_run[0].iter().enumerate() {
        rows.push((
            m.label_with_unit(),
            per_run.iter().map(|ms| ms[k].shown()).collect(),
        ));
    }
    rows
}

/// The summaries as an aligned text table.
pub fn summary_text(runs: &[Run]) -> String {
    let rows = summary_rows(runs);
    let w0 = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
    let widths: Vec<usize> = (0..runs.len())
        .map(|j| {
            rows.iter()
                .map(|r| r.1[j].chars().count())
                .chain(std::iter::once(runs[j].label.chars().count()))
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut s = format!("{:<w0$}", "");
    for (j, r) in runs.iter().enumerate() {
        let _ = write!(s, "  {:>w$}", r.label, w = widths[j]);
    }
    s.push('\n');
    for (name, cells) in &rows {
        let _ = write!(s, "{name:<w0$}");
        for (j, c) in cells.iter().enumerate() {
            let _ = write!(s, "  {c:>w$}", w = widths[j]);
        }
        s.push('\n');
    }
    s
}

/// The summaries as CSV: a quantity per row, a run per column (labels quoted as needed).
pub fn summary_csv(runs: &[Run]) -> String {
    let mut head = vec!["quantity"];
    head.extend(runs.iter().map(|r| r.label.as_str()));
    vtrack_io::csv_out::to_csv(
        &head,
        summary_rows(runs)
            .into_iter()
            .map(|(name, cells)| std::iter::once(name).chain(cells).collect::<Vec<_>>()),
    )
}

fn html(runs: &[Run], figures: &[(&'static str, Figure)], dirs: &[PathBuf]) -> String {
    let mut h = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>vtrack comparison</title>\n");
    h.push_str(crate::report::STYLE);
    h.push_str("</head><body>\n<h1>vtrack: comparison of runs</h1>\n<ul>\n");
    for (r, d) in runs.iter().zip(dirs) {
        let _ = writeln!(
            h,
            "<li><strong>{}</strong>: {}</li>",
            esc(&r.label),
            esc(&d.display().to_string())
        );
    }
    h.push_str("</ul>\n<h2>Summaries</h2>\n<table><tr><th>quantity</th>");
    for r in runs {
        let _ = write!(h, "<th>{}</th>", esc(&r.label));
    }
    h.push_str("</tr>\n");
    for (name, cells) in summary_rows(runs) {
        let _ = write!(h, "<tr><td>{}</td>", esc(&name));
        for c in cells {
            let _ = write!(h, "<td>{}</td>", esc(&c));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n<h2>Plots</h2>\n");
    for (stem, f) in figures {
        let _ = writeln!(h, "<figure id=\"{stem}\">{}</figure>", f.to_svg());
    }
    h.push_str("<p>Written by vtrack compare.</p>\n</body></html>\n");
    h
}

/// Runs compared: their summaries side by side (`Display`) and the folder written.
pub struct Compared {
    pub runs: Vec<Run>,
    pub out: PathBuf,
}

impl std::fmt::Display for Compared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&summary_text(&self.runs))?;
        writeln!(
            f,
            "plots, summary.csv and compare.html in {}",
            self.out.display()
        )
    }
}

/// Compares the runs in `dirs` and writes the plots, `summary.csv` and `compare.html` into
/// `out`.
pub fn run(dirs: &[PathBuf], labels: Option<&str>, out: &Path) -> Result<Compared> {
    let runs = load(dirs, labels)?;
    std::fs::create_dir_all(out).map_err(|e| Error::create(out, e))?;
    let figs = figures(&runs);
    for (stem, f) in &figs {
        crate::report::write_figure(out, stem, f)?;
    }
    write_atomic(out, "summary.csv", summary_csv(&runs).as_bytes())?;
    write_atomic(out, "compare.html", html(&runs, &figs, dirs).as_bytes())?;
    Ok(Compared {
        runs,
        out: out.to_path_buf(),
    })
}
