//! Line plots as SVG, written by hand so that they are deterministic and need no system
//! library: axes with 1–2–5 ticks, labels with units, a legend, shaded spans (contact losses)
//! and labelled markers (spectrum peaks). Long series are reduced to per-pixel min/max pairs,
//! which keeps every peak visible.

use std::fmt::Write as _;

const W: f64 = 900.0;
const H: f64 = 420.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;
const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
];

/// One curve.
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Drawn as unconnected points (a scatter of cases) instead of a line.
    pub points: bool,
}

/// A plot: title, axis labels (quantity and unit), curves, shaded x-spans and point labels.
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub spans: Vec<(f64, f64)>,
    pub span_label: Option<String>,
    pub markers: Vec<(f64, f64, String)>,
    /// Logarithmic axes (decade ticks; non-positive values are not drawn).
    pub log_x: bool,
    pub log_y: bool,
}

impl Figure {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            spans: Vec::new(),
            span_label: None,
            markers: Vec::new(),
            log_x: false,
            log_y: false,
        }
    }

    /// Both axes logarithmic (receptances, decay rates).
    pub fn log_log(mut self) -> Self {
        self.log_x = true;
        self.log_y = true;
        self
    }

    pub fn line(mut self, name: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        self.series.push(Series {
            name: name.into(),
            x,
            y,
            points: false,
        });
        self
    }

    /// Unconnected points (e.g. predicted against computed, one per case).
    pub fn scatter(mut self, name: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        self.series.push(Series {
            name: name.into(),
            x,
            y,
            points: true,
        });
        self
    }

    fn bounds(&self) -> (f64, f64, f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if !x0.is_finite() {
            return (0.0, 1.0, 0.0, 1.0);
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if y1 <= y0 {
            y0 -= 1.0;
            y1 += 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        (x0, x1, y0 - pad, y1 + pad)
    }

    /// The figure as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        if !(self.log_x || self.log_y) {
            return self.render(false, false);
        }
        // Draw the base-10 logarithms on linear axes, with ticks labelled by their values.
        let (lx, ly) = (self.log_x, self.log_y);
        let f = |v: f64, on: bool| {
            if !on {
                v
            } else if v > 0.0 {
                v.log10()
            } else {
                f64::NAN
            }
        };
        let t = Figure {
            title: self.title.clone(),
            x_label: self.x_label.clone(),
            y_label: self.y_label.clone(),
            series: self
                .series
                .iter()
                .map(|s| Series {
                    name: s.name.clone(),
                    x: s.x.iter().map(|&v| f(v, lx)).collect(),
                    y: s.y.iter().map(|&v| f(v, ly)).collect(),
                    points: s.points,
                })
                .collect(),
            spans: self
                .spans
                .iter()
                .map(|&(a, b)| (f(a, lx), f(b, lx)))
                .collect(),
            span_label: self.span_label.clone(),
            markers: self
                .markers
                .iter()
                .map(|(x, y, l)| (f(*x, lx), f(*y, ly), l.clone()))
                .collect(),
            log_x: false,
            log_y: false,
        };
        t.render(lx, ly)
    }

    fn render(&self, log_x: bool, log_y: bool) -> String {
        let (x0, x1, y0, y1) = self.bounds();
        let tick_list = |a: f64, b: f64, log: bool| {
            if log {
                let (lo, hi) = (a.ceil() as i32, b.floor() as i32);
                if hi >= lo {
                    return (lo..=hi).map(f64::from).collect();
                }
            }
            ticks(a, b)
        };
        let label = |t: f64, log: bool| {
            if log {
                fmt_tick(10f64.powf(t))
            } else {
                fmt_tick(t)
            }
        };
        let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
        let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| TOP + (1.0 - (y - y0) / (y1 - y0)) * ph;
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="DejaVu Sans, Arial, sans-serif" font-size="12">"#
        );
        let _ = write!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
        let _ = write!(
            s,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
            W / 2.0,
            esc(&self.title)
        );
        for &(a, b) in &self.spans {
            let (xa, xb) = (sx(a.max(x0)), sx(b.min(x1)));
            let _ = write!(
                s,
                r##"<rect x="{xa:.2}" y="{TOP}" width="{:.2}" height="{ph}" fill="#ffbb78" opacity="0.6"/>"##,
                (xb - xa).max(0.8)
            );
        }
        // Grid and ticks.
        for t in tick_list(x0, x1, log_x) {
            let x = sx(t);
            let _ = write!(
                s,
                r##"<line x1="{x:.2}" y1="{TOP}" x2="{x:.2}" y2="{}" stroke="#e0e0e0"/>"##,
                TOP + ph
            );
            let _ = write!(
                s,
                r#"<text x="{x:.2}" y="{}" text-anchor="middle">{}</text>"#,
                TOP + ph + 16.0,
                label(t, log_x)
            );
        }
        for t in tick_list(y0, y1, log_y) {
            let y = sy(t);
            let _ = write!(
                s,
                r##"<line x1="{LEFT}" y1="{y:.2}" x2="{}" y2="{y:.2}" stroke="#e0e0e0"/>"##,
                LEFT + pw
            );
            let _ = write!(
                s,
                r#"<text x="{}" y="{:.2}" text-anchor="end">{}</text>"#,
                LEFT - 6.0,
                y + 4.0,
                label(t, log_y)
            );
        }
        let _ = write!(
            s,
            r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            H - 18.0,
            esc(&self.x_label)
        );
        let _ = write!(
            s,
            r#"<text x="18" y="{}" text-anchor="middle" transform="rotate(-90 18 {})">{}</text>"#,
            TOP + ph / 2.0,
            TOP + ph / 2.0,
            esc(&self.y_label)
        );
        for (i, ser) in self.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            if ser.points {
                for (&x, &y) in ser.x.iter().zip(&ser.y) {
                    if x.is_finite() && y.is_finite() {
                        let _ = write!(
                            s,
                            r#"<circle cx="{:.2}" cy="{:.2}" r="2.5" fill="{color}" fill-opacity="0.7"/>"#,
                            sx(x),
                            sy(y)
                        );
                    }
                }
            }
            let pts = if ser.points {
                Vec::new()
            } else {
                reduce(&ser.x, &ser.y, x0, x1, pw as usize)
            };
            let mut d = String::new();
            for (k, (x, y)) in pts.iter().enumerate() {
                let _ = write!(
                    d,
                    "{}{:.2},{:.2}",
                    if k == 0 { "M" } else { "L" },
                    sx(*x),
                    sy(*y)
                );
            }
            if !ser.points {
                let _ = write!(
                    s,
                    r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.3"/>"#
                );
            }
            let ly = TOP + 16.0 + 16.0 * i as f64;
            let _ = write!(
                s,
                r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="2"/>"#,
                LEFT + pw - 290.0,
                LEFT + pw - 270.0
            );
            let _ = write!(
                s,
                r#"<text x="{}" y="{}">{}</text>"#,
                LEFT + pw - 265.0,
                ly + 4.0,
                esc(&ser.name)
            );
        }
        if let Some(l) = &self.span_label {
            if !self.spans.is_empty() {
                let ly = TOP + 16.0 + 16.0 * self.series.len() as f64;
                let _ = write!(
                    s,
                    r##"<rect x="{}" y="{}" width="20" height="10" fill="#ffbb78"/>"##,
                    LEFT + pw - 290.0,
                    ly - 5.0
                );
                let _ = write!(
                    s,
                    r#"<text x="{}" y="{}">{}</text>"#,
                    LEFT + pw - 265.0,
                    ly + 4.0,
                    esc(l)
                );
            }
        }
        for (x, y, label) in &self.markers {
            let (px, py) = (sx(*x), sy(*y));
            let _ = write!(
                s,
                r#"<circle cx="{px:.2}" cy="{py:.2}" r="3.5" fill="black"/>"#
            );
            let _ = write!(
                s,
                r#"<text x="{:.2}" y="{:.2}">{}</text>"#,
                px + 6.0,
                py - 6.0,
                esc(label)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Per-pixel min/max reduction of the points inside [x0, x1] (peaks survive).
fn reduce(x: &[f64], y: &[f64], x0: f64, x1: f64, pixels: usize) -> Vec<(f64, f64)> {
    if x.len() <= 2 * pixels {
        return x
            .iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (*a, *b))
            .collect();
    }
    let mut out = Vec::with_capacity(2 * pixels + 2);
    let width = (x1 - x0) / pixels as f64;
    // Samples that fall on a pixel boundary up to rounding go to the right-hand pixel, so that
    // a run redrawn from its ten-digit CSV gives the same picture as the original.
    let bin_of = |v: f64| ((v - x0) / width + 1e-6).floor();
    let mut i = 0;
    while i < x.len() {
        let bin = bin_of(x[i]);
        let (mut lo, mut hi) = ((x[i], y[i]), (x[i], y[i]));
        let mut j = i;
        while j < x.len() && bin_of(x[j]) == bin {
            if y[j] < lo.1 {
                lo = (x[j], y[j]);
            }
            if y[j] > hi.1 {
                hi = (x[j], y[j]);
            }
            j += 1;
        }
        if lo.0 <= hi.0 {
            out.push(lo);
            out.push(hi);
        } else {
            out.push(hi);
            out.push(lo);
        }
        i = j.max(i + 1);
    }
    out
}

/// Ticks at 1, 2 or 5 × 10^k, about six over the range.
/// Most ticks on an axis: a range a few rounding steps wide next to a huge offset (1e20 N
/// ± 8 kN) would otherwise ask for millions of ticks that do not advance.
const MAX_TICKS: usize = 50;

fn ticks(a: f64, b: f64) -> Vec<f64> {
    if !(a.is_finite() && b.is_finite()) {
        return Vec::new();
    }
    let raw = (b - a) / 6.0;
    if !(raw.is_finite() && raw > 0.0) {
        return vec![a];
    }
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        // The tolerance keeps the choice stable when the range is a round number give or
        // take rounding (a run of 0.06 s read back from ten-digit CSV).
        .find(|s| *s >= raw * (1.0 - 1e-6))
        .unwrap_or(10.0 * mag);
    let first = (a / step - 1e-6).ceil() * step;
    let mut out = Vec::new();
    // Ticks by count, not by repeated addition: t += step stops advancing when step is
    // below the rounding step of t.
    let mut t = first;
    while t <= b + 1e-9 * step && out.len() < MAX_TICKS {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        let next = t + step;
        if next <= t {
            break;
        }
        t = next;
    }
    out
}

fn fmt_tick(t: f64) -> String {
    let a = t.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{t:.1e}")
    } else {
        let s = format!("{t:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    }
}

/// Text escaped for XML and HTML content.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers_covering_the_range() {
        assert_eq!(
            ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        let t = ticks(-3.7, 112.0);
        assert!(t.first().unwrap() >= &-3.7 && t.last().unwrap() <= &112.0 && t.len() >= 4);
        assert_eq!(fmt_tick(0.6000000000000001), "0.6");
    }

    /// Defect 1 of the hardening issue: an axis a few rounding steps wide (a force column of
    /// 1e20 N ± 8 kN, or a constant one) hung in `ticks` while eating memory.
    #[test]
    fn ticks_of_a_range_a_few_rounding_steps_wide_end() {
        let t = ticks(1e20 - 8e3, 1e20 + 8e3);
        assert!(t.len() <= MAX_TICKS, "{}", t.len());
        assert!(ticks(5.0, 5.0).len() == 1 && ticks(f64::NAN, 1.0).is_empty());
        assert!(ticks(0.0, f64::INFINITY).is_empty());
    }

    #[test]
    fn reduction_keeps_the_peak() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        let mut y = vec![0.0; 100_000];
        y[54_321] = 7.0;
        let r = reduce(&x, &y, 0.0, 99_999.0, 800);
        assert!(r.len() <= 1602 && r.iter().any(|p| p.1 == 7.0));
    }

    #[test]
    fn a_figure_is_valid_svg_with_its_labels() {
        let f = Figure::new("t", "time, ms", "force, kN").line(
            "a",
            vec![0.0, 1.0, 2.0],
            vec![1.0, 3.0, 2.0],
        );
        let s = f.to_svg();
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert!(s.contains("time, ms") && s.contains("force, kN") && s.contains("<path d=\"M"));
    }
}
