//! The pictures of a sweep folder: each output against the first numeric axis with one line
//! per value of the others, and a self-contained `report.html` (the cases table, failed
//! cases, the definition).

use super::plot::{esc, Figure};
use super::STYLE;
use crate::error::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;
use vtrack_io::frame::{Column, Frame};
use vtrack_io::run_dir::write_atomic;
use vtrack_sweep::definition::Definition;

/// Outputs drawn when the definition names none.
const DEFAULT_PLOTS: &[&str] = &[
    "peak_contact_force_n",
    "dynamic_factor",
    "largest_pad_force_n",
];

/// Most lines in one dependency plot.
const MAX_LINES: usize = 12;

/// Draws the plots and report of a sweep folder from its files; returns the plot files.
pub fn draw(dir: &Path) -> Result<Vec<String>> {
    let def_path = dir.join("sweep.toml");
    let def_text = std::fs::read_to_string(&def_path).map_err(|e| Error::read(&def_path, e))?;
    let d = Definition::from_toml(&def_text, "sweep.toml").map_err(Error::usage)?;
    let csv = dir.join("cases.csv");
    let text = std::fs::read_to_string(&csv).map_err(|e| Error::read(&csv, e))?;
    let frame = Frame::from_csv(&text, &csv.display().to_string()).map_err(Error::usage)?;
    let figures = figures(&d, &frame);
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(|e| Error::create(&plots, e))?;
    let mut names = Vec::new();
    for (stem, f) in &figures {
        super::write_figure(&plots, stem, f)?;
        names.push(format!("plots/{stem}.svg"));
        names.push(format!("plots/{stem}.png"));
    }
    write_atomic(dir, "report.html", html(&d, &frame, &figures).as_bytes())?;
    Ok(names)
}

/// How an output is shown: scale and unit from its name's suffix.
fn shown(name: &str) -> (f64, String) {
    if let Some(q) = name.strip_suffix("_n") {
        (1e-3, format!("{}, kN", q.replace('_', " ")))
    } else if let Some(q) = name.strip_suffix("_m") {
        if name.contains("displacement") || name.contains("depth") {
            (1e3, format!("{}, mm", q.replace('_', " ")))
        } else {
            (1.0, format!("{}, m", q.replace('_', " ")))
        }
    } else if let Some(q) = name.strip_suffix("_hz") {
        (1.0, format!("{}, Hz", q.replace('_', " ")))
    } else if let Some(q) = name.strip_suffix("_n_s") {
        (1.0, format!("{}, N s", q.replace('_', " ")))
    } else if let Some(q) = name.strip_suffix("_s") {
        (1e3, format!("{}, ms", q.replace('_', " ")))
    } else {
        (1.0, name.replace('_', " "))
    }
}

/// Each output against the first numeric axis (with more than one value), one line per
/// combination of the other axes.
pub fn figures(d: &Definition, f: &Frame) -> Vec<(String, Figure)> {
    let axis_cols: Vec<String> = d
        .axes
        .iter()
        .map(|a| vtrack_sweep::table::axis_column(&a.key))
        .collect();
    let distinct = |c: &str| -> usize {
        match f.column(c) {
            Some(Column::Num(v)) => {
                let mut u: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
                u.sort();
                u.dedup();
                u.len()
            }
            Some(Column::Text(v)) => {
                let mut u = v.clone();
                u.sort();
                u.dedup();
                u.len()
            }
            None => 0,
        }
    };
    let Some(x_col) = axis_cols
        .iter()
        .find(|c| f.numbers(c).is_some() && distinct(c) > 1)
        .cloned()
    else {
        return Vec::new();
    };
    let others: Vec<&String> = axis_cols
        .iter()
        .filter(|c| **c != x_col && distinct(c) > 1)
        .collect();
    let xs = f.numbers(&x_col).unwrap_or(&[]);
    let ok: Vec<bool> = match f.column("status") {
        Some(Column::Text(s)) => s.iter().map(|s| s == "ok").collect(),
        _ => vec![true; f.rows()],
    };
    let label_of = |i: usize| -> String {
        others
            .iter()
            .map(|c| match f.column(c) {
                Some(Column::Num(v)) => format!("{c} = {}", v[i]),
                Some(Column::Text(v)) => format!("{c} = {}", v[i]),
                None => String::new(),
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for i in 0..f.rows() {
        if !ok[i] {
            continue;
        }
        let l = label_of(i);
        match groups.iter_mut().find(|g| g.0 == l) {
            Some(g) => g.1.push(i),
            None => groups.push((l, vec![i])),
        }
    }
    groups.truncate(MAX_LINES);
    let plots: Vec<String> = if d.plots.is_empty() {
        DEFAULT_PLOTS.iter().map(|s| s.to_string()).collect()
    } else {
        d.plots.clone()
    };
    let xlabel = x_col.clone();
    let mut out = Vec::new();
    for spec in plots {
        // "a+b+c": several outputs on one chart (e.g. every method against the full model).
        let cols: Vec<&str> = spec.split('+').collect();
        let Some(first) = cols.iter().find(|c| f.numbers(c).is_some()) else {
            continue;
        };
        let (ys_scale, ylabel) = shown(first);
        let quantity = if cols.len() > 1 {
            ylabel
                .split(", ")
                .nth(1)
                .map_or("outputs".to_string(), |u| format!("force ({u})"))
        } else {
            ylabel.split(", ").next().unwrap_or(&ylabel).to_string()
        };
        let ylabel = if cols.len() > 1 {
            quantity.clone()
        } else {
            ylabel
        };
        let mut fig = Figure::new(&format!("{quantity} against {x_col}"), &xlabel, &ylabel);
        let mut drawn: Vec<Vec<(f64, f64)>> = Vec::new();
        for col in &cols {
            let Some(ys) = f.numbers(col) else {
                continue;
            };
            for (label, idx) in &groups {
                let mut pts: Vec<(f64, f64)> = idx
                    .iter()
                    .filter(|&&i| ys[i].is_finite() && xs[i].is_finite())
                    .map(|&i| (xs[i], ys[i] * ys_scale))
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                // A line identical to one drawn (an output that does not depend on this
                // group's axis) is drawn once.
                if pts.is_empty() || drawn.contains(&pts) {
                    continue;
                }
                drawn.push(pts.clone());
                let name = match (cols.len() > 1, label.is_empty()) {
                    (false, true) => "all cases".to_string(),
                    (false, false) => label.clone(),
                    (true, true) => col.to_string(),
                    (true, false) => format!("{col}, {label}"),
                };
                let (x, y) = pts.into_iter().unzip();
                fig = fig.line(&name, x, y);
            }
        }
        if !fig.series.is_empty() {
            let stem = if cols.len() > 1 {
                format!("{}_and_others", cols[0])
            } else {
                cols[0].to_string()
            };
            out.push((format!("{stem}_vs_{}", x_col.replace('.', "_")), fig));
        }
    }
    out
}

/// Most rows shown in the report's table (the whole table is cases.csv).
const REPORT_ROWS: usize = 500;

fn html(d: &Definition, f: &Frame, figures: &[(String, Figure)]) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>vtrack sweep</title>\n");
    h.push_str(STYLE);
    h.push_str("</head><body>\n");
    let _ = writeln!(h, "<h1>vtrack sweep</h1>\n<p>{}</p>", esc(&d.title));
    let status = match f.column("status") {
        Some(Column::Text(s)) => s.clone(),
        _ => Vec::new(),
    };
    let count = |k: &str| status.iter().filter(|s| *s == k).count();
    let _ = writeln!(
        h,
        "<p>{} cases: {} ok, {} failed, {} invalid.</p>",
        status.len(),
        count("ok"),
        count("failed"),
        count("invalid")
    );
    for n in &d.notes {
        let _ = writeln!(h, "<p><strong>Note:</strong> {}</p>", esc(n));
    }
    h.push_str("<h2>Dependencies</h2>\n");
    for (stem, fig) in figures {
        let _ = writeln!(h, "<figure id=\"{stem}\">{}</figure>", fig.to_svg());
    }
    // The table scrolls on its own: the page keeps the window's width.
    h.push_str("<h2>Cases</h2>\n<div style=\"overflow-x:auto\"><table>\n<tr>");
    let shown_cols: Vec<&(String, Column)> = f
        .columns
        .iter()
        .filter(|(n, _)| n != "case_id" && n != "error")
        .take(14)
        .collect();
    for (n, _) in &shown_cols {
        let _ = write!(h, "<th>{}</th>", esc(n));
    }
    h.push_str("</tr>\n");
    for i in 0..f.rows().min(REPORT_ROWS) {
        h.push_str("<tr>");
        for (_, c) in &shown_cols {
            let cell = match c {
                Column::Num(v) if v[i].is_nan() => "–".to_string(),
                Column::Num(v) => format!("{:.6}", v[i])
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string(),
                Column::Text(v) => v[i].clone(),
            };
            let _ = write!(h, "<td>{}</td>", esc(&cell));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table></div>\n");
    if f.rows() > REPORT_ROWS {
        let _ = writeln!(
            h,
            "<p>The first {REPORT_ROWS} of {} cases; all are in cases.csv.</p>",
            f.rows()
        );
    }
    let errors: Vec<(String, String)> = match (f.column("case_index"), f.column("error")) {
        (Some(Column::Num(ix)), Some(Column::Text(e))) => ix
            .iter()
            .zip(e)
            .filter(|(_, e)| !e.is_empty())
            .map(|(i, e)| (format!("{i}"), e.clone()))
            .collect(),
        _ => Vec::new(),
    };
    if !errors.is_empty() {
        h.push_str(
            "<h2>Failed and invalid cases</h2>\n<table><tr><th>case</th><th>error</th></tr>\n",
        );
        for (i, e) in errors.iter().take(REPORT_ROWS) {
            let _ = writeln!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(i), esc(e));
        }
        h.push_str("</table>\n");
    }
    let _ = writeln!(
        h,
        "<h2>Sweep definition</h2>\n<pre>{}</pre>",
        esc(&d.to_toml())
    );
    h.push_str("</body></html>\n");
    h
}
