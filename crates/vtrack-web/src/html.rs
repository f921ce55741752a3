//! The pages: plain HTML with inline CSS and the project's own SVG plots, no script, every
//! text from the store escaped.

use crate::routes::{ORDERS, RULES};
use std::fmt::Write as _;
use vtrack_app::fleet::{self, Stations, WheelDetail, WheelRow, WheelsQuery};
use vtrack_wayside::fleet::time;
use vtrack_wayside::store::Status;

const STYLE: &str = "body{font-family:DejaVu Sans,Arial,sans-serif;margin:1.2em;color:#222}\
table{border-collapse:collapse;font-size:13px}td,th{border-bottom:1px solid #ddd;padding:3px 8px;text-align:right}\
td.l,th.l{text-align:left}th a{color:#222}.status{color:#555;font-size:12px;margin-bottom:1em}\
.alarm{color:#b00;font-weight:bold}.unused{color:#999}nav a{margin-right:1em}form{margin:0.8em 0}\
form label{margin-right:0.8em}figure{margin:0.8em 0}";

/// Text for HTML: `&`, `<`, `>`, `"` and `'` escaped.
pub fn esc_text(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// A path segment or query value, percent-encoded.
pub fn enc(s: &str) -> String {
    let mut o = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~:".contains(&b) {
            o.push(b as char);
        } else {
            let _ = write!(o, "%{b:02X}");
        }
    }
    o
}

fn page(title: &str, status: Option<&Status>, body: &str) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{} — vtrack</title><style>{STYLE}</style></head><body>\n<nav><a href=\"/\">wheels</a><a href=\"/stations\">stations</a></nav>\n",
        esc_text(title)
    );
    if let Some(st) = status {
        let _ = writeln!(
            s,
            "<div class=\"status\" id=\"status\">{} passages, {} wheels ({} estimated), {} workshop events; last ingest: {}</div>",
            st.passages,
            st.wheels,
            st.estimated,
            st.events,
            st.last_ingest
                .as_ref()
                .map_or("none".to_string(), |(f, at)| format!(
                    "{} at {}",
                    esc_text(f),
                    time::format(*at)
                ))
        );
    }
    let _ = write!(s, "<h1>{}</h1>\n{body}</body></html>\n", esc_text(title));
    s
}

/// An error page.
pub fn error_page(code: u16, message: &str) -> String {
    page(
        &format!("{code}"),
        None,
        &format!("<p>{}</p>", esc_text(message)),
    )
}

fn mm(v: Option<f64>) -> String {
    v.map_or("–".into(), |x| format!("{x:.0}"))
}

/// The query string of the ranked wheels with some parameters changed.
fn link(q: &WheelsQuery, order: &str, offset: usize) -> String {
    let mut s = format!("/?order={}&limit={}&offset={offset}", enc(order), q.limit);
    for (k, v) in [
        ("station", &q.station),
        ("vehicle", &q.vehicle),
        ("rule", &q.rule),
    ] {
        if let Some(v) = v {
            let _ = write!(s, "&{k}={}", enc(v));
        }
    }
    if q.min_p_flat > 0.0 {
        let _ = write!(s, "&min_p_flat={}", q.min_p_flat);
    }
    esc_text(&s)
}

/// The ranked wheels.
pub fn ranked_page(q: &WheelsQuery, rows: &[WheelRow], total: usize, st: &Status) -> String {
    let mut b = String::new();
    // The filters (a GET form: the page is its own URL).
    let opt = |name: &str, v: &Option<String>| {
        format!(
            "<label>{name} <input name=\"{name}\" value=\"{}\" size=\"10\"></label>",
            esc_text(v.as_deref().unwrap_or(""))
        )
    };
    let _ = writeln!(
        b,
        "<form method=\"get\" action=\"/\">{}{}<label>rule <select name=\"rule\"><option value=\"\">any</option>{}</select></label><label>P(flat) ≥ <input name=\"min_p_flat\" value=\"{}\" size=\"4\"></label><label>order <select name=\"order\">{}</select></label><input type=\"hidden\" name=\"limit\" value=\"{}\"><button type=\"submit\">show</button></form>",
        opt("station", &q.station),
        opt("vehicle", &q.vehicle),
        RULES
            .iter()
            .map(|r| format!(
                "<option{}>{r}</option>",
                if q.rule.as_deref() == Some(r) { " selected" } else { "" }
            ))
            .collect::<String>(),
        q.min_p_flat,
        ORDERS
            .iter()
            .map(|o| format!(
                "<option{}>{o}</option>",
                if q.order == *o { " selected" } else { "" }
            ))
            .collect::<String>(),
        q.limit
    );
    let from = if rows.is_empty() { 0 } else { q.offset + 1 };
    let _ = writeln!(
        b,
        "<p id=\"count\">wheels {from}–{} of {total}, by {}</p>",
        q.offset + rows.len(),
        esc_text(&q.order)
    );
    let sort = |label: &str, order: &str| format!("<a href=\"{}\">{label}</a>", link(q, order, 0));
    let _ = writeln!(
        b,
        "<table id=\"wheels\"><thead><tr><th>rank</th><th class=\"l\">wheel</th><th>{}</th><th>{}</th><th>90 %, mm</th><th>{}</th><th>{}</th><th>P(growing)</th><th>passages</th><th>stations</th><th class=\"l\">{}</th><th class=\"l\">alarms</th></tr></thead><tbody>",
        sort("P(flat)", "p_flat"),
        sort("length, mm", "median"),
        sort("P(&gt; 63.5 mm)", "p_cfr"),
        sort("P(&gt; limit)", "p_limit"),
        sort("last seen", "last_seen"),
    );
    for r in rows {
        let _ = writeln!(
            b,
            "<tr><td>{}</td><td class=\"l\"><a class=\"wheel\" href=\"/wheel/{}\">{}</a></td><td>{:.3}</td><td>{}</td><td>{}–{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.2}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td><td class=\"l alarm\">{}</td></tr>",
            r.rank,
            enc(&r.wheel),
            esc_text(&r.wheel),
            r.p_flat,
            mm(r.median_mm),
            mm(r.lo_mm),
            mm(r.hi_mm),
            r.p_cfr,
            r.p_limit,
            r.p_growing,
            r.passages,
            r.stations,
            esc_text(&r.last_seen[..10.min(r.last_seen.len())]),
            esc_text(&r.alarms)
        );
    }
    b.push_str("</tbody></table>\n<p>");
    if q.offset > 0 {
        let _ = write!(
            b,
            "<a id=\"prev\" href=\"{}\">previous {}</a> ",
            link(q, &q.order, q.offset.saturating_sub(q.limit)),
            q.limit
        );
    }
    if q.offset + rows.len() < total {
        let _ = write!(
            b,
            "<a id=\"next\" href=\"{}\">next {}</a>",
            link(q, &q.order, q.offset + q.limit),
            q.limit
        );
    }
    b.push_str("</p>\n<p>JSON: <code>/api/wheels</code> with the same parameters.</p>\n");
    page("The fleet's wheels", Some(st), &b)
}

fn figure(id: &str, svg: &str) -> String {
    format!("<figure id=\"{id}\">{svg}</figure>\n")
}

/// One wheel.
pub fn wheel_page(d: &WheelDetail, st: &Status) -> String {
    let mut b = String::new();
    if let Some(w) = d.current() {
        let _ = writeln!(
            b,
            "<p id=\"summary\">P(flat) {:.3}; given a flat {:.1} mm (90 % {:.1}–{:.1} mm), depth {:.3} mm; P(length &gt; 63.5 mm) {:.3}; P(growing) {:.2}; {} passages used at {} stations, {} – {}</p>",
            w.p_flat,
            w.median * 1e3,
            w.lo * 1e3,
            w.hi * 1e3,
            w.depth * 1e3,
            w.p_cfr,
            w.p_growing,
            w.passages,
            w.stations,
            time::date(w.first_seen),
            time::date(w.last_seen)
        );
    } else {
        b.push_str("<p id=\"summary\">no passage in its current history</p>\n");
    }
    if !d.alarms.is_empty() {
        let _ = writeln!(
            b,
            "<p class=\"alarm\" id=\"alarms\">alarms: {}</p>",
            esc_text(&d.alarms)
        );
    }
    for e in &d.events {
        let _ = writeln!(
            b,
            "<p class=\"event\">{} on {}</p>",
            e.kind.name(),
            time::format(e.time)
        );
    }
    b.push_str(&figure(
        "passages-time",
        &fleet::passages_figure(d, false).to_svg(),
    ));
    b.push_str(&figure(
        "passages-speed",
        &fleet::passages_figure(d, true).to_svg(),
    ));
    if !d.over_time.is_empty() {
        b.push_str(&figure("estimate", &fleet::estimate_figure(d).to_svg()));
    }
    b.push_str("<table id=\"passages\"><thead><tr><th class=\"l\">time</th><th class=\"l\">station</th><th>speed, km/h</th><th>peak, kN</th><th>static, kN</th><th class=\"l\">use</th></tr></thead><tbody>\n");
    for (p, u) in d.passages.iter().zip(&d.use_of) {
        let _ = writeln!(
            b,
            "<tr{}><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{:.1}</td><td>{:.1}</td><td>{:.1}</td><td class=\"l\">{}</td></tr>",
            if u == "used" { "" } else { " class=\"unused\"" },
            time::format(p.time),
            esc_text(&p.station),
            p.speed * 3.6,
            p.peak * 1e-3,
            p.static_force * 1e-3,
            esc_text(u)
        );
    }
    let _ = writeln!(
        b,
        "</tbody></table>\n<p>JSON: <code>/api/wheel/{}</code></p>",
        esc_text(&enc(&d.wheel))
    );
    page(&format!("wheel {}", d.wheel), Some(st), &b)
}

/// The stations.
pub fn stations_page(s: &Stations, st: &Status) -> String {
    let mut b = String::new();
    b.push_str("<table id=\"stations\"><thead><tr><th class=\"l\">station</th><th>factor</th><th>90 %</th><th>tying passages</th><th>round offset</th><th class=\"l\">drift</th></tr></thead><tbody>\n");
    for f in &s.factors {
        let alarm = s.alarms.iter().find(|a| a.station == f.station);
        let _ = writeln!(
            b,
            "<tr><td class=\"l\">{}</td><td>{:.3}</td><td>{:.3}–{:.3}</td><td>{}</td><td>{:+.4}</td><td class=\"l{}\">{}</td></tr>",
            esc_text(&f.station),
            f.factor,
            f.lo,
            f.hi,
            f.tied_passages,
            f.round_offset,
            if alarm.is_some() { " alarm" } else { "" },
            alarm.map_or(String::new(), |a| format!(
                "DETECTOR DRIFT {} from {}, flagged {}",
                a.direction,
                time::date(a.start),
                time::date(a.flagged)
            ))
        );
    }
    b.push_str("</tbody></table>\n");
    b.push_str(&figure("cusum", &fleet::cusum_figure(s).to_svg()));
    for f in &s.factors {
        b.push_str(&figure(
            &format!("factor-{}", enc(&f.station)),
            &fleet::factor_figure(s, &f.station).to_svg(),
        ));
    }
    b.push_str("<p>JSON: <code>/api/stations</code></p>\n");
    page("Stations", Some(st), &b)
}
