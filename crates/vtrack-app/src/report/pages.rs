//! `report.html`: one self-contained page per run (no network, no script): the run, the
//! summary, the contact losses and impacts, every plot inline as SVG, and the configuration.

use crate::report::plot::{esc, Figure};
use std::fmt::Write as _;
use vtrack_core::results::RunResults;

/// The pages' style sheet (inline: the pages load nothing).
pub const STYLE: &str = "<style>body{font-family:DejaVu Sans,Arial,sans-serif;margin:2em;max-width:1000px}table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}pre{background:#f8f8f8;padding:1em;overflow-x:auto;font-size:11px}figure{margin:1em 0}</style>\n";

/// A sleeper-related cell, or a dash on a track without sleepers.
fn sleeper_cell(s: &vtrack_core::results::Summary, text: String) -> String {
    if s.sleepers.is_empty() {
        "–".into()
    } else {
        text
    }
}

/// The page; `figures` are the run's plots (file stem, figure), `config_toml` the configuration.
pub fn html(r: &RunResults, figures: &[(&'static str, Figure)], config_toml: &str) -> String {
    let s = &r.summary;
    let mut h = String::with_capacity(400_000);
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>vtrack run</title>\n");
    h.push_str(STYLE);
    h.push_str("</head><body>\n");
    let _ = writeln!(
        h,
        "<h1>vtrack run{}</h1>",
        s.preset
            .as_deref()
            .map_or(String::new(), |p| format!(": {}", esc(p)))
    );
    if !s.completed {
        h.push_str(
            "<p><strong>Interrupted:</strong> these results cover only part of the run.</p>\n",
        );
    }
    let rows: Vec<(String, String)> = s
        .metrics()
        .iter()
        .map(|m| (m.label.to_string(), m.shown_with_unit()))
        .collect();
    h.push_str("<h2>Summary</h2>\n<table>\n");
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(&k), esc(&v));
    }
    h.push_str("</table>\n<h2>Contact losses</h2>\n");
    if s.contact_losses.is_empty() {
        h.push_str("<p>None: the wheel stayed on the rail.</p>\n");
    } else {
        h.push_str("<table><tr><th>#</th><th>start, s</th><th>end, s</th><th>duration, ms</th><th>wheel at, m</th><th>flat</th></tr>\n");
        for (i, l) in s.contact_losses.iter().enumerate() {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{:.5}</td><td>{:.5}</td><td>{:.3}</td><td>{:.3}</td><td>{}</td></tr>",
                i + 1,
                l.start_s,
                l.end_s,
                l.duration_s * 1e3,
                l.wheel_position_m,
                l.defect.map_or("–".into(), |d| d.to_string())
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Impacts</h2>\n");
    if s.impacts.is_empty() {
        h.push_str("<p>No flat passed the contact.</p>\n");
    } else {
        h.push_str("<table><tr><th>#</th><th>time, s</th><th>position, m</th><th>peak, kN</th><th>nearest sleeper</th><th>offset, m</th><th>fraction of bay</th><th>wheel / flat</th><th>largest pad-force rise, kN</th></tr>\n");
        for (i, im) in s.impacts.iter().enumerate() {
            let top = im
                .sleeper_force_increase
                .iter()
                .max_by(|a, b| a.increase_n.total_cmp(&b.increase_n));
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{:.5}</td><td>{:.3}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td><td>{}</td></tr>",
                i + 1,
                im.time_s,
                im.x_m,
                im.peak_contact_force_n / 1e3,
                sleeper_cell(s, im.nearest_sleeper.to_string()),
                sleeper_cell(s, format!("{:+.3}", im.offset_from_sleeper_m)),
                sleeper_cell(s, format!("{:+.2}", im.bay_fraction)),
                im.wheel,
                im.defect,
                top.map_or("–".into(), |t| format!("{:.1} (sleeper {})", t.increase_n / 1e3, t.index))
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Plots</h2>\n");
    for (stem, f) in figures {
        let _ = writeln!(h, "<figure id=\"{stem}\">{}</figure>", f.to_svg());
    }
    h.push_str("<h2>Configuration</h2>\n<pre>");
    h.push_str(&esc(config_toml));
    h.push_str("</pre>\n<p>Written by vtrack. All values in SI units unless a column says otherwise.</p>\n</body></html>\n");
    h
}
