//! Sizing on a full-model sweep table: the dynamic force F(V, L) the full model gave on a grid
//! of speeds and flat lengths (e.g. `vtrack sweep --preset fig-s43`) at one wheel radius and
//! static load per group, interpolated instead of KAM where it covers a record.
//!
//! At a record's speed V between two speed levels Va ≤ V ≤ Vb, the force at each flat length
//! is linear in V between the levels' monotone cubic (PCHIP, [`vtrack_core::interp`]) curves
//! in L; the curve in L through those values is PCHIP again, made non-decreasing by the
//! running maximum first (as the KAM sizer: the inverse is the lowest length that reaches a
//! force). A record is covered when a group's radius and load are within 1 % and 2 % of the
//! record's (a 2 % load change moves the dynamic force by < 2 %, inside the measurement
//! uncertainty) and its speed lies within the group's speed levels; never extrapolated.
//!
//! The interpolation's own error is measured on the table: leave-one-out over the interior
//! nodes, in L (PCHIP without the node) and in V (linear between the neighbouring levels).
//! Leaving a node out doubles the spacing there, so the RMS is an upper estimate; it is the
//! model uncertainty of a table sizing (KAM's is its calibration RMS).

use vtrack_core::flat::DepthRelation as Relation;
use vtrack_core::interp::{pchip_eval, pchip_slopes};
use vtrack_io::frame::{Column, Frame};

/// Relative radius and load tolerances of coverage (module doc).
const RADIUS_TOLERANCE: f64 = 0.01;
const LOAD_TOLERANCE: f64 = 0.02;
/// Lengths per speed level for a curve (PCHIP's end slopes need three).
const MIN_LENGTHS: usize = 3;

/// One speed level: flat lengths (m, ascending) and dynamic forces (N).
#[derive(Clone, Debug, PartialEq)]
struct Level {
    speed: f64,
    length: Vec<f64>,
    force: Vec<f64>,
    slope: Vec<f64>,
}

impl Level {
    /// The level of the distinct lengths among `nodes`, if there are at least
    /// [`MIN_LENGTHS`] of them (PCHIP's end slopes need three).
    fn new(speed: f64, mut nodes: Vec<(f64, f64)>) -> Option<Self> {
        nodes.sort_by(|a, b| a.0.total_cmp(&b.0));
        nodes.dedup_by(|a, b| a.0 == b.0);
        if nodes.len() < MIN_LENGTHS {
            return None;
        }
        let (length, force): (Vec<f64>, Vec<f64>) = nodes.into_iter().unzip();
        let mut slope = vec![0.0; length.len()];
        pchip_slopes(&length, &force, &mut slope);
        Some(Self {
            speed,
            length,
            force,
            slope,
        })
    }

    fn at(&self, l: f64) -> f64 {
        pchip_eval(&self.length, &self.force, &self.slope, l)
    }

    fn range(&self) -> (f64, f64) {
        (self.length[0], self.length[self.length.len() - 1])
    }
}

/// The sweep's cases at one wheel radius and static load.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceTable {
    /// m.
    pub wheel_radius: f64,
    /// N.
    pub static_load: f64,
    levels: Vec<Level>,
    /// Leave-one-out relative RMS of the interpolation in L and in V.
    pub loo_length: f64,
    pub loo_speed: f64,
    /// Mean bay fraction of the impacts (0.5 = mid-span, what the position spread assumes).
    pub impact_bay_fraction: f64,
}

/// A monotone curve F(L) at one record's speed, and its inverse.
#[derive(Clone, Debug, PartialEq)]
pub struct TableCurve {
    pub length: Vec<f64>,
    pub force: Vec<f64>,
    slope: Vec<f64>,
}

impl TableCurve {
    pub fn at(&self, l: f64) -> f64 {
        pchip_eval(&self.length, &self.force, &self.slope, l)
    }

    /// The lowest length whose force is `target` (None outside the curve's forces).
    pub fn invert(&self, target: f64) -> Option<f64> {
        let (f, l) = (&self.force, &self.length);
        if !(target >= f[0] && target <= f[f.len() - 1]) {
            return None;
        }
        let k = f.windows(2).position(|w| target <= w[1])?;
        if target <= f[k] {
            return Some(l[k]);
        }
        // Bisection: each PCHIP piece is monotone between its nodes.
        let (mut a, mut b) = (l[k], l[k + 1]);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if self.at(m) < target {
                a = m;
            } else {
                b = m;
            }
            if b - a < 1e-12 * b {
                break;
            }
        }
        Some(0.5 * (a + b))
    }
}

impl ForceTable {
    /// Speed levels, m/s.
    pub fn speeds(&self) -> Vec<f64> {
        self.levels.iter().map(|l| l.speed).collect()
    }

    /// Flat lengths common to all levels' ranges, m.
    pub fn length_range(&self) -> (f64, f64) {
        self.levels.iter().fold((0.0, f64::INFINITY), |acc, l| {
            let (a, b) = l.range();
            (acc.0.max(a), acc.1.min(b))
        })
    }

    fn covers(&self, v: f64, r: f64, p0: f64) -> bool {
        let (lo, hi) = (
            self.levels[0].speed,
            self.levels[self.levels.len() - 1].speed,
        );
        (r - self.wheel_radius).abs() <= RADIUS_TOLERANCE * self.wheel_radius
            && (p0 - self.static_load).abs() <= LOAD_TOLERANCE * self.static_load
            && v >= lo * (1.0 - 1e-9)
            && v <= hi * (1.0 + 1e-9)
    }

    /// The model uncertainty of a sizing on this table: √(loo_L² + loo_V²).
    pub fn uncertainty(&self) -> f64 {
        self.loo_length.hypot(self.loo_speed)
    }

    /// The curve F(L) at speed v (m/s), inside the speed levels.
    pub fn curve(&self, v: f64) -> Option<TableCurve> {
        let lv = &self.levels;
        let j = lv.partition_point(|l| l.speed < v).min(lv.len() - 1);
        let (a, b) = if j == 0 { (0, 0) } else { (j - 1, j) };
        let (a, b) = if (lv[b].speed - v).abs() <= 1e-9 * v {
            (b, b)
        } else {
            (a, b)
        };
        let w = if a == b {
            0.0
        } else {
            (v - lv[a].speed) / (lv[b].speed - lv[a].speed)
        };
        let (ra, rb) = (lv[a].range(), lv[b].range());
        let (l0, l1) = (ra.0.max(rb.0), ra.1.min(rb.1));
        if l1 <= l0 {
            return None;
        }
        let mut length: Vec<f64> = lv[a]
            .length
            .iter()
            .chain(&lv[b].length)
            .copied()
            .filter(|&l| l >= l0 && l <= l1)
            .collect();
        length.sort_by(f64::total_cmp);
        length.dedup_by(|x, y| (*x - *y).abs() <= 1e-12 * *y);
        if length.len() < 2 {
            return None;
        }
        let mut force: Vec<f64> = length
            .iter()
            .map(|&l| (1.0 - w) * lv[a].at(l) + w * lv[b].at(l))
            .collect();
        for i in 1..force.len() {
            force[i] = force[i].max(force[i - 1]);
        }
        let mut slope = vec![0.0; length.len()];
        pchip_slopes(&length, &force, &mut slope);
        Some(TableCurve {
            length,
            force,
            slope,
        })
    }

    fn measure_interpolation(&mut self) {
        let rms = |e: &[f64]| {
            if e.is_empty() {
                0.0
            } else {
                (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
            }
        };
        let mut el = Vec::new();
        for lv in &self.levels {
            let n = lv.length.len();
            if n < 4 {
                continue;
            }
            for i in 1..n - 1 {
                let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
                    .filter(|&k| k != i)
                    .map(|k| (lv.length[k], lv.force[k]))
                    .unzip();
                let mut m = vec![0.0; x.len()];
                pchip_slopes(&x, &y, &mut m);
                if lv.force[i] > 0.0 {
                    el.push(pchip_eval(&x, &y, &m, lv.length[i]) / lv.force[i] - 1.0);
                }
            }
        }
        let mut ev = Vec::new();
        for j in 1..self.levels.len().saturating_sub(1) {
            let (a, c, b) = (&self.levels[j - 1], &self.levels[j], &self.levels[j + 1]);
            let w = (c.speed - a.speed) / (b.speed - a.speed);
            let (l0, l1) = (a.range().0.max(b.range().0), a.range().1.min(b.range().1));
            for (k, &l) in c.length.iter().enumerate() {
                if l >= l0 && l <= l1 && c.force[k] > 0.0 {
                    ev.push(((1.0 - w) * a.at(l) + w * b.at(l)) / c.force[k] - 1.0);
                }
            }
        }
        self.loo_length = rms(&el);
        self.loo_speed = rms(&ev);
    }
}

/// Every group of a sweep table.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceTables {
    pub source: String,
    pub tables: Vec<ForceTable>,
    /// Rows used and skipped (failed cases, no flat, too few lengths at their speed).
    pub rows_used: usize,
    pub rows_skipped: usize,
}

impl ForceTables {
    /// The groups of a sweep's `cases` table (columns `status`, `speed_kmh`, `wheel_radius_m`,
    /// `static_wheel_load_n`, `flat_length_m`, `flat_depth_m`, `impact_force_above_static_n`,
    /// `impact_bay_fraction`). The flats must follow `relation` (depth within 2 % of it).
    pub fn from_frame(f: &Frame, relation: Relation, source: &str) -> Result<Self, String> {
        let num = |c: &str| {
            f.numbers(c).ok_or_else(|| {
                format!("{source}: no numeric column '{c}' (is it a vtrack sweep's cases table?)")
            })
        };
        let v = num("speed_kmh")?;
        let r = num("wheel_radius_m")?;
        let p = num("static_wheel_load_n")?;
        let l = num("flat_length_m")?;
        let dep = num("flat_depth_m")?;
        let fd = num("impact_force_above_static_n")?;
        let frac = f.numbers("impact_bay_fraction");
        let ok: Vec<bool> = match f.column("status") {
            Some(Column::Text(s)) => s.iter().map(|x| x == "ok").collect(),
            _ => vec![true; f.rows()],
        };
        // (radius, load, [(speed, length, force, bay fraction)]).
        type Group = (f64, f64, Vec<(f64, f64, f64, f64)>);
        let mut groups: Vec<Group> = Vec::new();
        let mut skipped = 0;
        for i in 0..f.rows() {
            let good = ok[i]
                && [v[i], r[i], p[i], l[i], dep[i], fd[i]]
                    .iter()
                    .all(|x| x.is_finite())
                && l[i] > 0.0
                && v[i] > 0.0;
            if !good {
                skipped += 1;
                continue;
            }
            let want = relation.depth(l[i], r[i]);
            if (dep[i] - want).abs() > 0.02 * want {
                return Err(format!(
                    "{source}, case {i}: the {:.1} mm flat is {:.3} mm deep, the relation gives {:.3} mm: the table's flats do not follow the chosen --relation",
                    l[i] * 1e3,
                    dep[i] * 1e3,
                    want * 1e3
                ));
            }
            let fr = frac.map_or(0.5, |x| x[i]);
            let node = (v[i] / 3.6, l[i], fd[i], fr);
            match groups.iter_mut().find(|g| g.0 == r[i] && g.1 == p[i]) {
                Some(g) => g.2.push(node),
                None => groups.push((r[i], p[i], vec![node])),
            }
        }
        let mut tables = Vec::new();
        let mut used = 0;
        for (radius, load, mut rows) in groups {
            rows.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut levels = Vec::new();
            let mut fr_sum = (0.0, 0usize);
            let mut i = 0;
            while i < rows.len() {
                let mut k = i;
                while k < rows.len() && (rows[k].0 - rows[i].0).abs() <= 1e-9 * rows[i].0 {
                    k += 1;
                }
                let nodes: Vec<(f64, f64)> = rows[i..k].iter().map(|x| (x.1, x.2)).collect();
                if let Some(level) = Level::new(rows[i].0, nodes) {
                    used += k - i;
                    rows[i..k].iter().for_each(|x| {
                        if x.3.is_finite() {
                            fr_sum.0 += x.3;
                            fr_sum.1 += 1;
                        }
                    });
                    levels.push(level);
                } else {
                    skipped += k - i;
                }
                i = k;
            }
            if levels.is_empty() {
                continue;
            }
            let mut t = ForceTable {
                wheel_radius: radius,
                static_load: load,
                levels,
                loo_length: 0.0,
                loo_speed: 0.0,
                impact_bay_fraction: fr_sum.0 / fr_sum.1.max(1) as f64,
            };
            t.measure_interpolation();
            tables.push(t);
        }
        if tables.is_empty() {
            return Err(format!(
                "{source}: no speed with at least {MIN_LENGTHS} flat lengths among the successful cases: not a sizing table (sweep speeds × flat lengths, e.g. --preset fig-s43)"
            ));
        }
        Ok(Self {
            source: source.to_string(),
            tables,
            rows_used: used,
            rows_skipped: skipped,
        })
    }

    /// The groups of a sweep's `cases.csv` text.
    pub fn from_csv(text: &str, relation: Relation, source: &str) -> Result<Self, String> {
        let frame = Frame::from_csv(text, source)?;
        Self::from_frame(&frame, relation, source)
    }

    /// The covering group's curve at speed v for radius r and load p0, with its uncertainty.
    pub fn curve(&self, v: f64, r: f64, p0: f64) -> Option<(TableCurve, f64)> {
        let t = self.tables.iter().find(|t| t.covers(v, r, p0))?;
        Some((t.curve(v)?, t.uncertainty()))
    }

    /// What each group covers, one line each.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for t in &self.tables {
            let sp = t.speeds();
            let (l0, l1) = t.length_range();
            s.push_str(&format!(
                "R = {:.3} m, P0 = {:.1} kN: {} speeds {:.0}–{:.0} km/h, flats {:.0}–{:.0} mm, impacts at bay fraction {:.2}; leave-one-out interpolation RMS {:.1} % in L, {:.1} % in V\n",
                t.wheel_radius,
                t.static_load * 1e-3,
                sp.len(),
                sp[0] * 3.6,
                sp[sp.len() - 1] * 3.6,
                l0 * 1e3,
                l1 * 1e3,
                t.impact_bay_fraction,
                100.0 * t.loo_length,
                100.0 * t.loo_speed
            ));
        }
        s
    }
}

/// A full-model sweep table as an impact-force method: the interpolated force where a group
/// covers the case (radius within 1 %, load within 2 %, speed inside its levels, length inside
/// its curve), NaN elsewhere; its own error is the covering group's leave-one-out RMS.
impl vtrack_impact::ImpactMethod for ForceTables {
    fn name(&self) -> &str {
        "full-model table"
    }

    fn f_max(&self, c: &vtrack_impact::ImpactInput) -> f64 {
        match self.curve(c.speed, c.wheel_radius, c.static_load) {
            Some((k, _))
                if c.flat_length >= k.length[0]
                    && c.flat_length <= k.length[k.length.len() - 1] =>
            {
                k.at(c.flat_length)
            }
            _ => f64::NAN,
        }
    }

    fn violations(&self, c: &vtrack_impact::ImpactInput) -> Vec<String> {
        match self.curve(c.speed, c.wheel_radius, c.static_load) {
            None => vec![format!(
                "no group of {} covers V {:.1} km/h, R_W {:.3} m, P0 {:.1} kN",
                self.source,
                c.speed * 3.6,
                c.wheel_radius,
                c.static_load * 1e-3
            )],
            Some((k, _)) => {
                let (a, b) = (k.length[0], k.length[k.length.len() - 1]);
                if c.flat_length < a || c.flat_length > b {
                    vec![format!(
                        "flat length = {:.1} mm: the table holds {:.1}–{:.1} mm at this speed",
                        c.flat_length * 1e3,
                        a * 1e3,
                        b * 1e3
                    )]
                } else {
                    Vec::new()
                }
            }
        }
    }

    fn relative_error(&self, c: &vtrack_impact::ImpactInput) -> Option<f64> {
        self.curve(c.speed, c.wheel_radius, c.static_load)
            .map(|(_, u)| u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic sweep table: F = 2e6 · L · (V/20)^0.7 (N, L in m, V in m/s) on 5 speeds ×
    /// 6 chord flats at R = 0.46 m, 100 kN; one failed case.
    fn frame(f: impl Fn(f64, f64) -> f64) -> Frame {
        let mut cols: [Vec<f64>; 7] = Default::default();
        let mut status = Vec::new();
        for v in [20.0, 40.0, 60.0, 80.0, 100.0] {
            for l in [0.02, 0.04, 0.06, 0.08, 0.1, 0.12] {
                let row = [
                    v,
                    0.46,
                    100e3,
                    l,
                    vtrack_impact::chord_depth(l, 0.46),
                    f(v / 3.6, l),
                    0.5,
                ];
                for (c, x) in cols.iter_mut().zip(row) {
                    c.push(x);
                }
                status.push("ok".to_string());
            }
        }
        status[7] = "failed".into();
        cols[5][7] = f64::NAN;
        let names = [
            "speed_kmh",
            "wheel_radius_m",
            "static_wheel_load_n",
            "flat_length_m",
            "flat_depth_m",
            "impact_force_above_static_n",
            "impact_bay_fraction",
        ];
        let mut columns = vec![("status".to_string(), Column::Text(status))];
        columns.extend(
            names
                .iter()
                .zip(cols)
                .map(|(n, c)| (n.to_string(), Column::Num(c))),
        );
        Frame { columns }
    }

    fn smooth(v: f64, l: f64) -> f64 {
        2e6 * l * (v / 20.0).powf(0.7)
    }

    #[test]
    fn interpolates_and_inverts_inside_the_grid_only() {
        let t = ForceTables::from_frame(&frame(smooth), Relation::Chord, "t").unwrap();
        assert_eq!((t.rows_used, t.rows_skipped), (29, 1));
        // Linear in L: PCHIP is exact there, the inverse gives the length back to 1e-9.
        let v = 50.0 / 3.6;
        let (c, u) = t.curve(v, 0.462, 101e3).unwrap();
        let f = smooth(v, 0.07);
        // Linear interpolation of V^0.7 between 40 and 60 km/h: below the curve by < 1 %.
        let got = c.invert(f).unwrap();
        assert!((got / 0.07 - 1.0).abs() < 0.01, "{got}");
        // At a speed level the table's own force is inverted exactly.
        let (c, _) = t.curve(60.0 / 3.6, 0.46, 100e3).unwrap();
        assert!((c.invert(smooth(60.0 / 3.6, 0.07)).unwrap() - 0.07).abs() < 1e-9);
        // The leave-one-out error: 0 in L (linear), > 0 in V (concave V^0.7), both small.
        let g = &t.tables[0];
        assert!(g.loo_length < 1e-12, "{}", g.loo_length);
        assert!(g.loo_speed > 1e-4 && g.loo_speed < 0.05, "{}", g.loo_speed);
        assert!((u - g.uncertainty()).abs() < 1e-15);
        // Not covered: speed beyond the levels, another radius or load.
        assert!(t.curve(101.0 / 3.6, 0.46, 100e3).is_none());
        assert!(t.curve(50.0 / 3.6, 0.47, 100e3).is_none());
        assert!(t.curve(50.0 / 3.6, 0.46, 103e3).is_none());
        // Outside the forces: no length.
        assert!(c.invert(0.5 * smooth(60.0 / 3.6, 0.02)).is_none());
        assert!(c.invert(2.0 * smooth(60.0 / 3.6, 0.12)).is_none());
    }

    #[test]
    fn a_non_monotone_table_gives_the_lowest_length_and_a_wrong_relation_is_refused() {
        // A dip at 80 mm (a contact-loss regime): the running maximum makes the inverse the
        // lowest length reaching the force.
        let dip = |v: f64, l: f64| smooth(v, l) * if (l - 0.08).abs() < 1e-9 { 0.8 } else { 1.0 };
        let t = ForceTables::from_frame(&frame(dip), Relation::Chord, "t").unwrap();
        let (c, _) = t.curve(40.0 / 3.6, 0.46, 100e3).unwrap();
        let f6 = dip(40.0 / 3.6, 0.06);
        assert!((c.invert(f6).unwrap() - 0.06).abs() < 1e-9);
        for k in 0..=100 {
            let l = 0.02 + 0.1 * k as f64 / 100.0;
            assert!(c.at(l + 1e-4) >= c.at(l) - 1e-6);
        }
        let e = ForceTables::from_frame(&frame(smooth), Relation::Rounded, "t").unwrap_err();
        assert!(e.contains("do not follow the chosen --relation"), "{e}");
        let mut one = frame(smooth);
        one.columns.retain(|c| c.0 != "flat_depth_m");
        assert!(ForceTables::from_frame(&one, Relation::Chord, "t")
            .unwrap_err()
            .contains("no numeric column 'flat_depth_m'"));
    }

    #[test]
    fn the_table_as_an_impact_method_interpolates_where_it_covers_and_says_why_not() {
        use vtrack_impact::{ImpactInput, ImpactMethod};
        let t = ForceTables::from_frame(&frame(smooth), Relation::Chord, "t").unwrap();
        // At a node the table's own force (PCHIP interpolates its nodes).
        let c = ImpactInput::chord(60.0 / 3.6, 0.06, 0.46, 100e3);
        assert!((t.f_max(&c) / smooth(60.0 / 3.6, 0.06) - 1.0).abs() < 1e-12);
        assert!(t.violations(&c).is_empty());
        assert_eq!(t.relative_error(&c), Some(t.tables[0].uncertainty()));
        // Beyond its speeds or lengths: NaN and the reason.
        let fast = ImpactInput::chord(110.0 / 3.6, 0.06, 0.46, 100e3);
        assert!(t.f_max(&fast).is_nan());
        assert!(t.violations(&fast)[0].contains("no group"));
        let long = ImpactInput::chord(60.0 / 3.6, 0.15, 0.46, 100e3);
        assert!(t.f_max(&long).is_nan());
        assert!(t.violations(&long)[0].contains("flat length = 150.0 mm"));
    }

    /// Hardening, defect 3: a speed level with one flat length (the others failed) panicked
    /// in the PCHIP slopes before the minimum-lengths filter; a one-row table too.
    #[test]
    fn a_level_with_one_length_is_skipped_and_a_one_row_table_refused() {
        let mut f = frame(smooth);
        // Every case at 100 km/h but the 60 mm one failed.
        let Column::Num(v) = &f.columns[1].1 else {
            unreachable!()
        };
        let Column::Num(l) = &f.columns[4].1 else {
            unreachable!()
        };
        let fail: Vec<bool> = v
            .iter()
            .zip(l)
            .map(|(v, l)| *v == 100.0 && (*l - 0.06).abs() > 1e-9)
            .collect();
        if let Column::Text(s) = &mut f.columns[0].1 {
            for (s, bad) in s.iter_mut().zip(&fail) {
                if *bad {
                    *s = "failed".into();
                }
            }
        }
        let t = ForceTables::from_frame(&f, Relation::Chord, "t").unwrap();
        assert_eq!(
            t.tables[0].speeds().len(),
            4,
            "the 100 km/h level is left out"
        );
        assert!(t.curve(100.0 / 3.6, 0.46, 100e3).is_none());
        // One row: no level at all, a message instead of a panic.
        let mut one = frame(smooth);
        for (_, c) in &mut one.columns {
            match c {
                Column::Num(x) => x.truncate(1),
                Column::Text(x) => x.truncate(1),
            }
        }
        let e = ForceTables::from_frame(&one, Relation::Chord, "t").unwrap_err();
        assert!(e.contains("no speed with at least 3 flat lengths"), "{e}");
    }
}
