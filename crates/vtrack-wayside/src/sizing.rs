//! The inverse: the flat length that explains a measured peak (seed conclusions: "flat sizes
//! can be identified from the ATLAS-LG peaks and KAM").
//!
//! The dynamic force d = peak − P0 (P0 the record's static force, or the one given) is what a
//! KAM calibration predicts for an impact at mid-span. The impact position in the bay is
//! unknown: over the `impact-position` sweep the peak is lowest at mid-span and up to s(V)
//! higher elsewhere (s = 0.8 % at 40 km/h, 3.1 % at 80, 7.3 % at 120; linear between, constant
//! outside). With the track-stiffness uncertainty u_t, the measurement's u_m and KAM's own
//! error u_k (relative, stated per run), the mid-span force lies in
//! [d / ((1+s)(1+u_t)(1+u_m)(1+u_k)), d / ((1−u_t)(1−u_m)(1−u_k))]; each end is inverted for
//! the flat length on KAM's F(L), which rises with L (tested), bracketed on a 9-point
//! logarithmic grid and solved by the Illinois variant of regula falsi on ln F against ln L
//! (a handful of evaluations per end). The depth follows from the length by the relation.
//!
//! A peak below what the shortest calibrated flat gives is "no flat indicated"; one above the
//! longest is "beyond range"; a speed, radius or load outside the calibration is "outside
//! calibration": none is extrapolated.
//!
//! With a full-model sweep table ([`crate::table`]) the same inverse runs on the table's
//! interpolated F(L) wherever the table covers the record (its interpolation error is then
//! u_k), and on KAM elsewhere; each sizing says which ([`Source`]).

use crate::records::Record;
use vtrack_impact::{Calibration, ImpactInput};

/// Peak spread with the impact position, relative to mid-span: (km/h, fraction) measured by
/// `vtrack sweep --preset impact-position` (README, Parametric studies).
const POSITION_SPREAD: [(f64, f64); 3] = [(40.0, 0.008), (80.0, 0.031), (120.0, 0.073)];

/// The spread s(V) of the module doc.
pub fn position_spread(speed_kmh: f64) -> f64 {
    let t = &POSITION_SPREAD;
    if speed_kmh <= t[0].0 {
        return t[0].1;
    }
    for w in t.windows(2) {
        if speed_kmh <= w[1].0 {
            let f = (speed_kmh - w[0].0) / (w[1].0 - w[0].0);
            return w[0].1 + f * (w[1].1 - w[0].1);
        }
    }
    t[2].1
}

/// How the depth follows from the length: the core's one relation (chord, rounded, sagitta).
pub use vtrack_core::flat::DepthRelation as Relation;

/// The stated uncertainties (relative, each ≥ 0 and < 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uncertainty {
    pub track: f64,
    pub measurement: f64,
    pub model: f64,
}

/// What the sizing found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Sized: length interval (lo, best, hi), m; `lo_clamped`/`hi_clamped` when an end is the
    /// calibrated range's.
    Sized {
        lo: f64,
        best: f64,
        hi: f64,
        lo_clamped: bool,
        hi_clamped: bool,
    },
    NoFlat,
    /// A labelled (synthetic) record whose impact no zone saw: not sized.
    NotSeen,
    /// The peak needs a flat longer than the calibrated range; `at_least` is the length the
    /// interval's lower end gives where that end is still inside it, m.
    BeyondRange {
        at_least: Option<f64>,
    },
    OutsideCalibration,
}

impl Status {
    /// The length interval's (lower end, best, upper end), m, where known: all three when
    /// sized, the lower end alone when beyond range with one.
    pub fn lengths(&self) -> [Option<f64>; 3] {
        match *self {
            Status::Sized { lo, best, hi, .. } => [Some(lo), Some(best), Some(hi)],
            Status::BeyondRange { at_least } => [at_least, None, None],
            _ => [None; 3],
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Status::Sized { .. } => "sized",
            Status::NoFlat => "no flat indicated",
            Status::NotSeen => "not seen by a zone",
            Status::BeyondRange { .. } => "beyond range",
            Status::OutsideCalibration => "outside calibration",
        }
    }
}

/// A workshop limit on a sized flat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    pub name: &'static str,
    pub source: &'static str,
    /// Length above which, m (None: a depth limit).
    pub length: Option<f64>,
    /// Depth above which, m.
    pub depth: Option<f64>,
}

/// 49 CFR 215.103(f)(1): a flat longer than 2½ in (63.5 mm) condemns a freight car wheel (the
/// rule's second case, two adjoining flats each longer than 2 in, needs two flats: one peak
/// sizes one, so it is applied to workshop-measured flats only, [`cfr_215_103f`]); the
/// 1520 mm network rule: a flat deeper than 1 mm bars the wheel from service.
pub const LIMITS: [Limit; 2] = [
    Limit {
        name: "49 CFR 215.103(f): longer than 2.5 in",
        source: "US 49 CFR 215.103(f)",
        length: Some(CFR_SINGLE),
        depth: None,
    },
    Limit {
        name: "1520 mm: deeper than 1 mm",
        source: "1520 mm gauge railways' wheel rule",
        length: None,
        depth: Some(1e-3),
    },
];

/// 2 in and 2½ in, m (exact: 1 in = 25.4 mm).
pub const CFR_ADJOINING: f64 = 0.0508;
pub const CFR_SINGLE: f64 = 0.0635;

/// Which case of 49 CFR 215.103(f) measured flats meet: `Some(1)` one flat longer than
/// 2½ in, `Some(2)` two adjoining flats each longer than 2 in, None neither (boundaries
/// strict: exactly 2½ in passes, to 1 nm so that a length converted from inches is not
/// condemned by its last bit).
pub fn cfr_215_103f(first: f64, adjoining: Option<f64>) -> Option<u8> {
    let over = |l: f64, limit: f64| l > limit + 1e-9;
    if over(first, CFR_SINGLE) || adjoining.is_some_and(|l| over(l, CFR_SINGLE)) {
        Some(1)
    } else if over(first, CFR_ADJOINING) && adjoining.is_some_and(|l| over(l, CFR_ADJOINING)) {
        Some(2)
    } else {
        None
    }
}

/// Whether a limit is exceeded for certain (the whole interval) or possibly (its upper end).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Within,
    Possibly,
    Exceeded,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Within => "within",
            Verdict::Possibly => "possibly",
            Verdict::Exceeded => "exceeded",
        }
    }
}

/// What a sizing inverted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    Kam,
    /// The full-model sweep table.
    Table,
}

impl Source {
    pub fn name(self) -> &'static str {
        match self {
            Source::Kam => "kam",
            Source::Table => "full-model table",
        }
    }
}

/// One record sized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sizing {
    pub status: Status,
    pub source: Source,
    /// Dynamic force d = peak − P0, N.
    pub dynamic: f64,
    pub static_load: f64,
    pub wheel_radius: f64,
    /// Depth of the best length and of the interval's ends, m.
    pub depth: Option<(f64, f64, f64)>,
    pub limits: [Verdict; 2],
}

/// Sizes records with one calibration.
pub struct Sizer<'a> {
    pub cal: &'a Calibration,
    pub relation: Relation,
    pub uncertainty: Uncertainty,
    /// Used where the record has no wheel diameter / static force.
    pub default_radius: f64,
    pub default_static: f64,
    /// A full-model sweep table, used instead of KAM where it covers a record.
    pub table: Option<&'a crate::table::ForceTables>,
}

const GRID: usize = 9;

impl Sizer<'_> {
    fn force(&self, v: f64, l: f64, r: f64, p0: f64) -> f64 {
        let c = ImpactInput {
            speed: v,
            flat_length: l,
            flat_depth: self.relation.depth(l, r),
            wheel_radius: r,
            static_load: p0,
            psi: 0.0,
        };
        self.cal.f_max(&c)
    }

    /// The length whose KAM force is `target` on the bracketing grid (None below the first or
    /// above the last point).
    fn invert(
        &self,
        grid: &[(f64, f64); GRID],
        target: f64,
        v: f64,
        r: f64,
        p0: f64,
    ) -> Option<f64> {
        if target < grid[0].1 || target > grid[GRID - 1].1 {
            return None;
        }
        let k = grid.windows(2).position(|w| target <= w[1].1)?;
        let lt = target.ln();
        let (mut a, mut b) = (grid[k].0.ln(), grid[k + 1].0.ln());
        let (mut fa, mut fb) = (grid[k].1.ln() - lt, grid[k + 1].1.ln() - lt);
        if fa >= 0.0 {
            return Some(grid[k].0);
        }
        // Illinois: regula falsi that halves the stale end's value, superlinear and bracketed.
        let mut side = 0;
        for _ in 0..60 {
            let m = if fb != fa {
                b - fb * (b - a) / (fb - fa)
            } else {
                0.5 * (a + b)
            };
            let fm = self.force(v, m.exp(), r, p0).ln() - lt;
            if fm.abs() < 1e-12 || (b - a).abs() < 1e-12 {
                return Some(m.exp());
            }
            if (fm < 0.0) == (fa < 0.0) {
                a = m;
                fa = fm;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            } else {
                b = m;
                fb = fm;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            }
        }
        Some((0.5 * (a + b)).exp())
    }

    pub fn size(&self, rec: &Record) -> Sizing {
        let r = rec.diameter.map_or(self.default_radius, |d| 0.5 * d);
        let p0 = rec.static_force.unwrap_or(self.default_static);
        let d = rec.peak - p0;
        let mut out = Sizing {
            status: Status::OutsideCalibration,
            source: Source::Kam,
            dynamic: d,
            static_load: p0,
            wheel_radius: r,
            depth: None,
            limits: [Verdict::Within; 2],
        };
        if rec.seen == Some(false) {
            out.status = Status::NotSeen;
            return out;
        }
        if let Some((curve, u)) = self.table.and_then(|t| t.curve(rec.speed, r, p0)) {
            out.source = Source::Table;
            let n = curve.length.len();
            let ends = (
                (curve.length[0], curve.force[0]),
                (curve.length[n - 1], curve.force[n - 1]),
            );
            return self.conclude(out, rec.speed, u, ends, &|f| curve.invert(f));
        }
        let dom = &self.cal.domain;
        let probe = ImpactInput {
            speed: rec.speed,
            flat_length: 1e-3 * dom.flat_length_mm[0],
            flat_depth: self.relation.depth(1e-3 * dom.flat_length_mm[0], r),
            wheel_radius: r,
            static_load: p0,
            psi: 0.0,
        };
        if !dom.violations(&probe).is_empty() {
            return out;
        }
        let (l0, l1) = (1e-3 * dom.flat_length_mm[0], 1e-3 * dom.flat_length_mm[1]);
        let mut grid = [(0.0, 0.0); GRID];
        for (i, g) in grid.iter_mut().enumerate() {
            let l = l0 * (l1 / l0).powf(i as f64 / (GRID - 1) as f64);
            *g = (l, self.force(rec.speed, l, r, p0));
        }
        // Running maximum: the inverse of the lowest length reaching each force.
        for i in 1..GRID {
            grid[i].1 = grid[i].1.max(grid[i - 1].1);
        }
        let ends = (grid[0], grid[GRID - 1]);
        let u = self.uncertainty.model;
        self.conclude(out, rec.speed, u, ends, &|f| {
            self.invert(&grid, f, rec.speed, r, p0)
        })
    }

    /// The interval, status, depths and limits from a non-decreasing F(L) known by its ends
    /// ((L, F) of the shortest and longest flat) and its inverse; `model` is the source's own
    /// relative error.
    fn conclude(
        &self,
        mut out: Sizing,
        speed: f64,
        model: f64,
        ends: ((f64, f64), (f64, f64)),
        invert: &dyn Fn(f64) -> Option<f64>,
    ) -> Sizing {
        let ((l0, f_first), (l1, f_last)) = ends;
        let (d, r) = (out.dynamic, out.wheel_radius);
        let u = &self.uncertainty;
        let s = position_spread(speed * 3.6);
        let lo_f = d / ((1.0 + s) * (1.0 + u.track) * (1.0 + u.measurement) * (1.0 + model));
        let hi_f = d / ((1.0 - u.track) * (1.0 - u.measurement) * (1.0 - model));
        if d <= 0.0 || hi_f < f_first {
            out.status = Status::NoFlat;
            return out;
        }
        if lo_f > f_last {
            out.status = Status::BeyondRange { at_least: None };
            return out;
        }
        let lo = invert(lo_f);
        if d > f_last {
            out.status = Status::BeyondRange {
                at_least: Some(lo.unwrap_or(l0)),
            };
            return out;
        }
        let best = invert(d.max(f_first));
        let hi = invert(hi_f);
        let (lo, lo_clamped) = lo.map_or((l0, true), |x| (x, false));
        let (hi, hi_clamped) = hi.map_or((l1, true), |x| (x, false));
        let best = best.unwrap_or(lo).clamp(lo, hi);
        out.status = Status::Sized {
            lo,
            best,
            hi,
            lo_clamped,
            hi_clamped,
        };
        let dep = |l: f64| self.relation.depth(l, r);
        out.depth = Some((dep(best), dep(lo), dep(hi)));
        for (v, lim) in out.limits.iter_mut().zip(&LIMITS) {
            let (x_lo, x_hi, limit) = match (lim.length, lim.depth) {
                (Some(l), _) => (lo, hi, l),
                (None, Some(dl)) => (dep(lo), dep(hi), dl),
                _ => continue,
            };
            *v = if x_lo > limit {
                Verdict::Exceeded
            } else if x_hi > limit {
                Verdict::Possibly
            } else {
                Verdict::Within
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sizer(cal: &Calibration) -> Sizer<'_> {
        Sizer {
            cal,
            relation: Relation::Chord,
            uncertainty: Uncertainty {
                track: 0.0,
                measurement: 0.0,
                model: 0.0,
            },
            default_radius: 0.46,
            default_static: 100e3,
            table: None,
        }
    }

    fn record(v_kmh: f64, peak: f64) -> Record {
        Record {
            speed: v_kmh / 3.6,
            peak,
            static_force: Some(100e3),
            ..Record::default()
        }
    }

    #[test]
    fn the_inverse_returns_the_flat_that_made_the_peak() {
        // KAM's own peak for 60 mm at 70 km/h, sized back: 60 mm, inside the interval that
        // the position spread alone opens (s(70) = 2.5 %).
        let cal = Calibration::reference();
        let s = sizer(&cal);
        let f = cal
            .curve(&ImpactInput::chord(70.0 / 3.6, 0.06, 0.46, 100e3))
            .f_max;
        let z = s.size(&record(70.0, 100e3 + f));
        let Status::Sized { lo, best, hi, .. } = z.status else {
            panic!("{z:?}")
        };
        assert!((best - 0.06).abs() < 1e-6, "{best}");
        assert!(lo < 0.06 && hi >= 0.06 - 1e-9, "{lo} {hi}");
        assert!((position_spread(70.0) - 0.025_25).abs() < 1e-12);
        // 60 mm > 2.5 in? No (63.5 mm); depth 0.98 mm < 1 mm.
        assert_eq!(z.limits, [Verdict::Within, Verdict::Within]);
        // A 100 mm flat exceeds both limits for certain.
        let f = cal
            .curve(&ImpactInput::chord(70.0 / 3.6, 0.1, 0.46, 100e3))
            .f_max;
        assert_eq!(
            s.size(&record(70.0, 100e3 + f)).limits,
            [Verdict::Exceeded, Verdict::Exceeded]
        );
    }

    #[test]
    fn cfr_215_103f_both_cases_at_their_boundaries() {
        let inch = 0.0254;
        assert_eq!(cfr_215_103f(2.5 * inch, None), None, "exactly 2½ in passes");
        assert_eq!(cfr_215_103f(2.5 * inch + 1e-6, None), Some(1));
        assert_eq!(cfr_215_103f(1.0 * inch, Some(2.6 * inch)), Some(1));
        assert_eq!(
            cfr_215_103f(2.0 * inch, Some(2.4 * inch)),
            None,
            "2 in passes"
        );
        assert_eq!(
            cfr_215_103f(2.0 * inch + 1e-6, Some(2.0 * inch + 1e-6)),
            Some(2)
        );
        assert_eq!(cfr_215_103f(2.4 * inch, Some(1.9 * inch)), None);
        assert_eq!(
            cfr_215_103f(2.4 * inch, None),
            None,
            "one flat of 2.4 in passes"
        );
    }

    #[test]
    fn small_peaks_large_peaks_and_odd_cases_are_named() {
        let cal = Calibration::reference();
        let s = sizer(&cal);
        assert_eq!(s.size(&record(70.0, 100.5e3)).status, Status::NoFlat);
        assert_eq!(s.size(&record(70.0, 100e3)).status, Status::NoFlat);
        assert_eq!(
            s.size(&record(70.0, 5e6)).status,
            Status::BeyondRange { at_least: None }
        );
        // Just above the longest calibrated flat's force: beyond range, at least ~the end.
        let top = cal
            .curve(&ImpactInput::chord(70.0 / 3.6, 0.1249, 0.46, 100e3))
            .f_max;
        let z = s.size(&record(70.0, 100e3 + 1.01 * top));
        assert!(
            matches!(z.status, Status::BeyondRange { at_least: Some(l) } if l > 0.12),
            "{z:?}"
        );
        assert_eq!(
            s.size(&record(200.0, 300e3)).status,
            Status::OutsideCalibration
        );
    }
}
