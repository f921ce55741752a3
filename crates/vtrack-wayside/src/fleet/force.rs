//! The dynamic force the fleet estimate takes for a flat of length L at mid-span: KAM's, or a
//! full-model sweep table's at the fleet's conditions (FLEET.md: "take it from a sweep table
//! where one covers the case, else from KAM").
//!
//! A table is one full-model sweep of speed × flat length × static load (impact mode, impact
//! at mid-span, one wheel radius), run once for the fleet on the reference track; the
//! stations' own tracks are then their factors. It is read from the sweep's `cases.csv` and
//! projected once onto the estimate's length grid: ln F is a monotone cubic (PCHIP) in ln L
//! along each (speed, load) row — the force follows a power of the length closely, so the
//! logarithms make the curve nearly straight — and bilinear in (speed, ln load) between rows.
//! A passage is covered when its speed lies within the table's levels, its static force within
//! them or up to 10 % beyond (extrapolated along ln P: a detector's static reading carries its
//! gain) and its wheel radius within 1 % of the table's; any other passage takes KAM.
//!
//! The table's own error (its σ_m) is measured on it by leaving one node out: each interior
//! length of a row from the row without it, each interior speed and load level from its
//! neighbours. Leaving a node out doubles the spacing there, so the RMS is an upper estimate.

use super::history::Passage;
use vtrack_core::interp::{pchip_eval, pchip_slopes};
use vtrack_io::frame::{Column, Frame};

/// Relative radius tolerance of a table's coverage.
const RADIUS_TOLERANCE: f64 = 0.01;
/// How far beyond the table's loads a passage's static force is extrapolated (relative).
const LOAD_MARGIN: f64 = 0.1;

/// A full-model sweep table of the dynamic force above static at mid-span.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepTable {
    /// What it was read from.
    pub source: String,
    /// m.
    pub radius: f64,
    /// km/h, ascending.
    pub speeds: Vec<f64>,
    /// m, ascending.
    pub lengths: Vec<f64>,
    /// N, ascending.
    pub loads: Vec<f64>,
    /// ln F, [speed][load][length].
    ln_f: Vec<f64>,
    /// The leave-one-out RMS of ln F (module doc).
    pub error: f64,
}

fn levels(v: &[f64]) -> Vec<f64> {
    let mut a: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    a.sort_by(f64::total_cmp);
    a.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * y.abs().max(1e-12));
    a
}

fn index(levels: &[f64], x: f64) -> Option<usize> {
    levels
        .iter()
        .position(|y| (y - x).abs() <= 1e-9 * y.abs().max(1e-12))
}

/// (lower index, upper index, weight of the upper) of x among ascending levels (None
/// outside them).
fn bracket(a: &[f64], x: f64) -> Option<(usize, usize, f64)> {
    if a.len() == 1 {
        return ((x - a[0]).abs() <= 1e-9 * a[0].abs()).then_some((0, 0, 0.0));
    }
    if !(x >= a[0] && x <= a[a.len() - 1]) {
        return None;
    }
    let j = a.partition_point(|&v| v <= x).clamp(1, a.len() - 1);
    Some((j - 1, j, (x - a[j - 1]) / (a[j] - a[j - 1])))
}

impl SweepTable {
    /// The table of a sweep's cases: columns `speed_kmh`, `flat_length_m`,
    /// `static_wheel_load_n`, `wheel_radius_m`, `impact_force_above_static_n` (and, if
    /// present, `impact_bay_fraction`: only mid-span rows are taken; `status`: only `ok`).
    /// Every (speed, load, length) node must be there.
    pub fn from_frame(f: &Frame, source: &str) -> Result<Self, String> {
        let col = |c: &str| {
            f.numbers(c).ok_or_else(|| {
                format!("{source}: no numeric column {c} (the cases.csv of a vtrack sweep in impact mode?)")
            })
        };
        let (v, l, p, r, d) = (
            col("speed_kmh")?,
            col("flat_length_m")?,
            col("static_wheel_load_n")?,
            col("wheel_radius_m")?,
            col("impact_force_above_static_n")?,
        );
        let fraction = f.numbers("impact_bay_fraction");
        let ok = |i: usize| match f.column("status") {
            Some(Column::Text(s)) => s[i] == "ok",
            _ => true,
        };
        let rows: Vec<usize> = (0..f.rows())
            .filter(|&i| ok(i) && fraction.is_none_or(|x| (x[i] - 0.5).abs() < 1e-9))
            .collect();
        if rows.is_empty() {
            return Err(format!("{source}: no successful mid-span case"));
        }
        let radii = levels(&rows.iter().map(|&i| r[i]).collect::<Vec<_>>());
        if radii.len() != 1 {
            return Err(format!(
                "{source}: wheel_radius_m takes {} values: a table for the fleet has one radius",
                radii.len()
            ));
        }
        let pick = |c: &[f64]| levels(&rows.iter().map(|&i| c[i]).collect::<Vec<_>>());
        let (speeds, lengths, loads) = (pick(v), pick(l), pick(p));
        if lengths.len() < 3 {
            return Err(format!(
                "{source}: {} flat lengths: at least 3 for the curve in L",
                lengths.len()
            ));
        }
        let (nv, np, nl) = (speeds.len(), loads.len(), lengths.len());
        let mut ln_f = vec![f64::NAN; nv * np * nl];
        for &i in &rows {
            if let (Some(a), Some(b), Some(c)) = (
                index(&speeds, v[i]),
                index(&loads, p[i]),
                index(&lengths, l[i]),
            ) {
                if d[i] > 0.0 {
                    ln_f[(a * np + b) * nl + c] = d[i].ln();
                }
            }
        }
        if let Some(k) = ln_f.iter().position(|x| !x.is_finite()) {
            let (a, rest) = (k / (np * nl), k % (np * nl));
            return Err(format!(
                "{source}: no successful case with a positive force at {} km/h, {} kN, {} mm: a table for the fleet needs every node",
                speeds[a],
                loads[rest / nl] * 1e-3,
                lengths[rest % nl] * 1e3
            ));
        }
        let mut t = SweepTable {
            source: source.to_string(),
            radius: radii[0],
            speeds,
            lengths,
            loads,
            ln_f,
            error: 0.0,
        };
        t.error = t.leave_one_out();
        Ok(t)
    }

    /// The table's nodes as CSV (the columns [`SweepTable::from_frame`] reads).
    pub fn to_csv(&self) -> String {
        let mut rows = Vec::new();
        for (a, v) in self.speeds.iter().enumerate() {
            for (b, p) in self.loads.iter().enumerate() {
                for (c, l) in self.lengths.iter().enumerate() {
                    rows.push([
                        "ok".to_string(),
                        format!("{v}"),
                        format!("{l:e}"),
                        format!("{p}"),
                        format!("{:e}", self.radius),
                        format!("{:e}", self.row(a, b)[c].exp()),
                    ]);
                }
            }
        }
        vtrack_io::csv_out::to_csv(
            &[
                "status",
                "speed_kmh",
                "flat_length_m",
                "static_wheel_load_n",
                "wheel_radius_m",
                "impact_force_above_static_n",
            ],
            &rows,
        )
    }

    fn row(&self, a: usize, b: usize) -> &[f64] {
        let nl = self.lengths.len();
        &self.ln_f[(a * self.loads.len() + b) * nl..][..nl]
    }

    /// ln F along a row at ln L (PCHIP in ln L).
    fn curve(x: &[f64], y: &[f64], at: f64) -> f64 {
        let mut m = vec![0.0; x.len()];
        pchip_slopes(x, y, &mut m);
        pchip_eval(x, y, &m, at)
    }

    /// The leave-one-out RMS of ln F (module doc).
    fn leave_one_out(&self) -> f64 {
        let (nv, np, nl) = (self.speeds.len(), self.loads.len(), self.lengths.len());
        let ln_l: Vec<f64> = self.lengths.iter().map(|l| l.ln()).collect();
        let mut sq = Vec::new();
        for a in 0..nv {
            for b in 0..np {
                let y = self.row(a, b);
                for k in 1..nl - 1 {
                    if nl < 4 {
                        break;
                    }
                    let xs: Vec<f64> = (0..nl).filter(|&j| j != k).map(|j| ln_l[j]).collect();
                    let ys: Vec<f64> = (0..nl).filter(|&j| j != k).map(|j| y[j]).collect();
                    sq.push((Self::curve(&xs, &ys, ln_l[k]) - y[k]).powi(2));
                }
            }
        }
        for c in 0..nl {
            for a in 1..nv.saturating_sub(1) {
                for b in 0..np {
                    let f = (self.speeds[a] - self.speeds[a - 1])
                        / (self.speeds[a + 1] - self.speeds[a - 1]);
                    let guess = self.row(a - 1, b)[c] * (1.0 - f) + self.row(a + 1, b)[c] * f;
                    sq.push((guess - self.row(a, b)[c]).powi(2));
                }
            }
            for b in 1..np.saturating_sub(1) {
                for a in 0..nv {
                    let f = (self.loads[b] / self.loads[b - 1]).ln()
                        / (self.loads[b + 1] / self.loads[b - 1]).ln();
                    let guess = self.row(a, b - 1)[c] * (1.0 - f) + self.row(a, b + 1)[c] * f;
                    sq.push((guess - self.row(a, b)[c]).powi(2));
                }
            }
        }
        if sq.is_empty() {
            return 0.05;
        }
        (sq.iter().sum::<f64>() / sq.len() as f64).sqrt()
    }

    /// The table projected onto a length grid (every grid length within the table's).
    pub fn project(&self, grid: &[f64]) -> Result<Projected, String> {
        let (lo, hi) = (self.lengths[0], self.lengths[self.lengths.len() - 1]);
        if grid[0] < lo * (1.0 - 1e-9) || grid[grid.len() - 1] > hi * (1.0 + 1e-9) {
            return Err(format!(
                "lengths = {:.1}–{:.1} mm: the table {} covers {:.1}–{:.1} mm; set the estimate's lengths inside it",
                grid[0] * 1e3,
                grid[grid.len() - 1] * 1e3,
                self.source,
                lo * 1e3,
                hi * 1e3
            ));
        }
        let ln_l: Vec<f64> = self.lengths.iter().map(|l| l.ln()).collect();
        let (nv, np) = (self.speeds.len(), self.loads.len());
        let mut ln_f = Vec::with_capacity(nv * np * grid.len());
        let mut m = vec![0.0; ln_l.len()];
        for a in 0..nv {
            for b in 0..np {
                let y = self.row(a, b);
                pchip_slopes(&ln_l, y, &mut m);
                ln_f.extend(grid.iter().map(|l| {
                    pchip_eval(&ln_l, y, &m, l.ln().clamp(ln_l[0], ln_l[ln_l.len() - 1]))
                }));
            }
        }
        Ok(Projected {
            radius: self.radius,
            speeds: self.speeds.clone(),
            ln_loads: self.loads.iter().map(|p| p.ln()).collect(),
            nl: grid.len(),
            ln_f,
        })
    }
}

/// A table on the estimate's length grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Projected {
    radius: f64,
    speeds: Vec<f64>,
    ln_loads: Vec<f64>,
    nl: usize,
    /// [speed][load][grid length].
    ln_f: Vec<f64>,
}

impl Projected {
    /// ln F at every grid length for this passage into `out`, if the table covers it.
    pub fn fill(&self, p: &Passage, out: &mut [f64]) -> bool {
        if (p.radius / self.radius - 1.0).abs() > RADIUS_TOLERANCE {
            return false;
        }
        // A load up to 10 % beyond the table's is extrapolated along ln P (the force changes
        // little and smoothly with the load; a detector's static reading carries its gain).
        let (lo, hi) = (self.ln_loads[0], self.ln_loads[self.ln_loads.len() - 1]);
        let ln_p = p.static_force.ln();
        let margin = LOAD_MARGIN.ln_1p();
        if !(ln_p >= lo - margin && ln_p <= hi + margin) {
            return false;
        }
        let (Some((a0, a1, fa)), Some((b0, b1, fb))) = (bracket(&self.speeds, p.speed * 3.6), {
            let n = self.ln_loads.len();
            if n == 1 {
                Some((0, 0, 0.0))
            } else if ln_p < lo {
                Some((0, 1, (ln_p - lo) / (self.ln_loads[1] - lo)))
            } else if ln_p > hi {
                Some((
                    n - 2,
                    n - 1,
                    (ln_p - self.ln_loads[n - 2]) / (hi - self.ln_loads[n - 2]),
                ))
            } else {
                bracket(&self.ln_loads, ln_p)
            }
        }) else {
            return false;
        };
        let np = self.ln_loads.len();
        let row = |a: usize, b: usize| &self.ln_f[(a * np + b) * self.nl..][..self.nl];
        let (r00, r01, r10, r11) = (row(a0, b0), row(a0, b1), row(a1, b0), row(a1, b1));
        for (j, o) in out.iter_mut().enumerate().take(self.nl) {
            *o = (1.0 - fa) * ((1.0 - fb) * r00[j] + fb * r01[j])
                + fa * ((1.0 - fb) * r10[j] + fb * r11[j]);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table of F = c V^0.5 L^1.2 P^0.3 (a power law: exact in the logarithms).
    fn power_table(extra: &str) -> Frame {
        let mut text = String::from("status,speed_kmh,flat_length_m,static_wheel_load_n,wheel_radius_m,impact_force_above_static_n\n");
        for v in [30.0f64, 60.0, 90.0] {
            for l in [0.02f64, 0.04, 0.08, 0.12] {
                for p in [6e4f64, 1.1e5] {
                    let f: f64 = 50.0 * v.powf(0.5) * (l * 1e3).powf(1.2) * (p * 1e-3).powf(0.3);
                    text.push_str(&format!("ok,{v},{l},{p},0.46,{f}\n"));
                }
            }
        }
        text.push_str(extra);
        Frame::from_csv(&text, "t").unwrap()
    }

    #[test]
    fn a_power_law_table_is_interpolated_exactly_in_the_logarithms() {
        let t = SweepTable::from_frame(&power_table(""), "t").unwrap();
        // ln F is linear in ln L and ln P; in V it is not (√V, interpolated linearly in V), so
        // the speed term has a leave-one-out error: ln √60 − mean(ln √30, ln √90) = 0.0719 at
        // the 8 length-load pairs of the middle speed, beside 12 exact length residuals (two
        // loads give no load residual): RMS = 0.0719 √(8/20) = 0.0455.
        assert!((t.error - 0.0455).abs() < 5e-4, "{}", t.error);
        let grid = [0.02, 0.03, 0.05, 0.1, 0.12];
        let pr = t.project(&grid).unwrap();
        let mut out = [0.0; 5];
        let pass = |v: f64, p: f64| Passage {
            wheel: "w".into(),
            station: "s".into(),
            time: 0.0,
            speed: v / 3.6,
            peak: 0.0,
            static_force: p,
            radius: 0.46,
        };
        assert!(pr.fill(&pass(60.0, 8e4), &mut out));
        for (j, l) in grid.iter().enumerate() {
            let want = (50.0 * 60f64.powf(0.5) * (l * 1e3).powf(1.2) * 80f64.powf(0.3)).ln();
            assert!((out[j] - want).abs() < 1e-9, "{} vs {want}", out[j]);
        }
        // Its nodes as CSV read back the same table.
        let again =
            SweepTable::from_frame(&Frame::from_csv(&t.to_csv(), "t").unwrap(), "t").unwrap();
        assert_eq!(again.speeds, t.speeds);
        assert!(again
            .ln_f
            .iter()
            .zip(&t.ln_f)
            .all(|(a, b)| (a - b).abs() < 1e-12));
        // A load 5 % beyond the table's is extrapolated along ln P: still exact for a power law.
        assert!(pr.fill(&pass(60.0, 1.155e5), &mut out));
        let want = (50.0 * 60f64.powf(0.5) * 20f64.powf(1.2) * 115.5f64.powf(0.3)).ln();
        assert!((out[0] - want).abs() < 1e-9, "{} vs {want}", out[0]);
        // Outside the speeds, more than 10 % beyond the loads, or at another radius: not
        // covered.
        assert!(!pr.fill(&pass(120.0, 8e4), &mut out));
        assert!(!pr.fill(&pass(60.0, 1.25e5), &mut out));
        assert!(!pr.fill(&pass(60.0, 5.2e4), &mut out));
        let mut other = pass(60.0, 8e4);
        other.radius = 0.5;
        assert!(!pr.fill(&other, &mut out));
        // A grid beyond the table's lengths is refused with both ranges.
        let e = t.project(&[0.01, 0.05]).unwrap_err();
        assert!(
            e.contains("10.0–50.0 mm") && e.contains("20.0–120.0 mm"),
            "{e}"
        );
    }

    #[test]
    fn a_table_missing_a_node_or_with_two_radii_is_refused() {
        let f = power_table("ok,120,0.02,60000,0.46,1000\n");
        let e = SweepTable::from_frame(&f, "t").unwrap_err();
        assert!(e.contains("at 120 km/h") && e.contains("every node"), "{e}");
        let f = power_table("ok,30,0.02,60000,0.5,1000\n");
        assert!(SweepTable::from_frame(&f, "t")
            .unwrap_err()
            .contains("one radius"));
        // A failed case does not count as a node.
        let f = power_table("failed,120,0.02,60000,0.46,1000\n");
        assert!(SweepTable::from_frame(&f, "t").is_ok());
    }
}
