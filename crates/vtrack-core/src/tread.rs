//! Wheel tread geometry: the radius R(ψ) as a function of the material angle ψ (MODEL.md §4).
//!
//! Defects (chord flat, haversine flat, partly worn flat) are combined by adding their radius
//! deviations. The profile is evaluated either exactly or through its Fourier series with NH
//! harmonics (seed: NH = 401), which rounds the flat edges; the series is tabulated once
//! (2¹⁶ nodes, values and slopes by inverse FFT) and interpolated with cubic Hermite
//! polynomials, so a lookup costs a few flops and stays far below the truncation error.

use crate::flat::chord_depth;
use crate::interp::cubic_hermite;
use rustfft::{num_complex::Complex64, FftPlanner};
use std::f64::consts::{PI, TAU};

/// One radius-deviation defect, centred at material angle `centre` (rad).
#[derive(Clone, Debug, PartialEq)]
pub enum Defect {
    /// New flat: a chord of length `length` (the flat's ends lie on the nominal circle).
    ChordFlat { length: f64, centre: f64 },
    /// Rounded (worn) flat: −(Δ/2)(1 − cos 2πx/L) along the arc x ∈ [0, L].
    HaversineFlat {
        length: f64,
        depth: f64,
        centre: f64,
    },
    /// A chord flat of length `length` worn to `depth` below its geometric maximum: the chord
    /// deviation scaled by Δ/Δ_chord (the assumption behind seed S.3.3).
    ShallowFlat {
        length: f64,
        depth: f64,
        centre: f64,
    },
    /// A measured tread: radius deviation at material angles over the whole circumference,
    /// interpolated periodically by cubic Hermite polynomials.
    Measured(MeasuredTread),
}

/// Radius deviation samples (angle in [0, 2π), increasing) of a measured tread.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredTread {
    angle: Vec<f64>,
    dev: Vec<f64>,
    slope: Vec<f64>,
}

impl MeasuredTread {
    /// `points` = (angle rad, deviation m), angles increasing within one revolution.
    pub fn new(points: &[[f64; 2]]) -> Self {
        let n = points.len();
        let angle: Vec<f64> = points.iter().map(|p| p[0].rem_euclid(TAU)).collect();
        let dev: Vec<f64> = points.iter().map(|p| p[1]).collect();
        // Periodic central differences.
        let slope = (0..n)
            .map(|i| {
                let (a, b) = ((i + n - 1) % n, (i + 1) % n);
                let mut dx = angle[b] - angle[a];
                if dx <= 0.0 {
                    dx += TAU;
                }
                (dev[b] - dev[a]) / dx
            })
            .collect();
        Self { angle, dev, slope }
    }

    fn eval(&self, psi: f64) -> (f64, f64) {
        let n = self.angle.len();
        let p = psi.rem_euclid(TAU);
        // Interval [i, i+1) containing p, wrapping past the last sample.
        let k = self.angle.partition_point(|&a| a <= p);
        let i = (k + n - 1) % n;
        let j = (i + 1) % n;
        let mut h = self.angle[j] - self.angle[i];
        if h <= 0.0 {
            h += TAU;
        }
        let mut u = p - self.angle[i];
        if u < 0.0 {
            u += TAU;
        }
        let (v, d) = cubic_hermite(
            u / h,
            self.dev[i],
            self.slope[i] * h,
            self.dev[j],
            self.slope[j] * h,
        );
        (v, d / h)
    }
}

impl Defect {
    /// Material angle of the defect's centre (0 for a measured tread).
    pub fn centre(&self) -> f64 {
        match *self {
            Defect::ChordFlat { centre, .. }
            | Defect::HaversineFlat { centre, .. }
            | Defect::ShallowFlat { centre, .. } => centre,
            Defect::Measured(_) => 0.0,
        }
    }

    /// Half-width of the defect in angle.
    fn half_angle(&self, r0: f64) -> f64 {
        match *self {
            Defect::ChordFlat { length, .. } | Defect::ShallowFlat { length, .. } => {
                (length / (2.0 * r0)).asin()
            }
            Defect::HaversineFlat { length, .. } => length / (2.0 * r0),
            Defect::Measured(_) => PI,
        }
    }

    /// Arc length of the defect along the tread, m.
    /// Whether the defect is local (a flat: one impact per passage) rather than a whole tread.
    pub fn is_local(&self) -> bool {
        !matches!(self, Defect::Measured(_))
    }

    pub fn length(&self, r0: f64) -> f64 {
        match *self {
            Defect::ChordFlat { length, .. }
            | Defect::HaversineFlat { length, .. }
            | Defect::ShallowFlat { length, .. } => length,
            Defect::Measured(_) => TAU * r0,
        }
    }

    /// Deepest radius reduction, m.
    pub fn depth(&self, r0: f64) -> f64 {
        if let Defect::Measured(m) = self {
            return -m.dev.iter().cloned().fold(0.0, f64::min);
        }
        match *self {
            Defect::ChordFlat { length, .. } => chord_depth(length, r0),
            Defect::HaversineFlat { depth, .. } | Defect::ShallowFlat { depth, .. } => depth,
            Defect::Measured(_) => unreachable!("measured treads return above"),
        }
    }

    /// Radius deviation and its derivative at angular offset `u` from the centre.
    fn deviation(&self, u: f64, r0: f64) -> (f64, f64) {
        if let Defect::Measured(m) = self {
            return m.eval(u);
        }
        let ha = self.half_angle(r0);
        if u.abs() >= ha {
            return (0.0, 0.0);
        }
        match *self {
            Defect::ChordFlat { .. } => chord_deviation(u, ha, r0),
            Defect::ShallowFlat { length, depth, .. } => {
                let s = depth / chord_depth(length, r0);
                let (d, dd) = chord_deviation(u, ha, r0);
                (s * d, s * dd)
            }
            Defect::HaversineFlat { depth, .. } => {
                let a = PI * u / ha;
                (
                    -0.5 * depth * (1.0 + a.cos()),
                    0.5 * depth * (PI / ha) * a.sin(),
                )
            }
            Defect::Measured(_) => unreachable!("measured treads return above"),
        }
    }
}

/// R0 cos θF / cos u − R0 and its derivative: the polar equation of the chord.
fn chord_deviation(u: f64, ha: f64, r0: f64) -> (f64, f64) {
    let c = u.cos();
    let p = r0 * ha.cos();
    (p / c - r0, p * u.sin() / (c * c))
}

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let mut x = a.rem_euclid(TAU);
    if x > PI {
        x -= TAU;
    }
    x
}

const TABLE_BITS: u32 = 16;
const TABLE_N: usize = 1 << TABLE_BITS;

/// How the tread radius is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Representation {
    Exact,
    Fourier { harmonics: usize },
}

/// The wheel tread R(ψ).
#[derive(Clone, Debug)]
pub struct Tread {
    r0: f64,
    defects: Vec<Defect>,
    /// Fourier table: per node of TABLE_N equally spaced angles, the deviation and its slope
    /// times the node spacing (what the cubic Hermite interpolant takes), side by side so that
    /// one lookup reads one pair.
    table: Option<Vec<[f64; 2]>>,
    /// Angular intervals (centre, half-width) outside which the deviation is negligible for the
    /// contact geometry (exact: the defect supports; Fourier: widened by three shortest waves).
    zones: Vec<(f64, f64)>,
    r_max: f64,
}

impl Tread {
    pub fn new(r0: f64, defects: Vec<Defect>, repr: Representation) -> Self {
        // A whole-circumference tread is everywhere "in zone" (an infinite half-width, so the
        // per-step offset test never excludes the far side of the window).
        let mut zones: Vec<(f64, f64)> = defects
            .iter()
            .map(|d| {
                (
                    d.centre(),
                    if d.is_local() {
                        d.half_angle(r0)
                    } else {
                        f64::INFINITY
                    },
                )
            })
            .collect();
        let mut table = None;
        // A measured tread may stand proud of R0: bound R by its largest sample (plus the
        // Hermite overshoot, ≤ 4/27 of a slope step, covered by 10 µm).
        let mut r_max = r0
            + defects
                .iter()
                .filter_map(|d| match d {
                    Defect::Measured(m) => Some(m.dev.iter().cloned().fold(0.0, f64::max) + 1e-5),
                    _ => None,
                })
                .fold(0.0, f64::max);
        if let Representation::Fourier { harmonics } = repr {
            let (a, b) = fourier_coefficients(r0, &defects, harmonics);
            let (val, der) = tabulate(&a, &b);
            r_max = r0 + val.iter().cloned().fold(0.0, f64::max) + 1e-9;
            let h = TAU / TABLE_N as f64;
            let t: Vec<[f64; 2]> = val.iter().zip(&der).map(|(v, d)| [*v, d * h]).collect();
            let widen = 3.0 * TAU / harmonics.max(1) as f64;
            for z in &mut zones {
                z.1 += widen;
            }
            table = Some(t);
        }
        Self {
            r0,
            defects,
            table,
            zones,
            r_max,
        }
    }

    /// A round wheel.
    pub fn round(r0: f64) -> Self {
        Self::new(r0, Vec::new(), Representation::Exact)
    }

    pub fn nominal_radius(&self) -> f64 {
        self.r0
    }

    pub fn defects(&self) -> &[Defect] {
        &self.defects
    }

    /// An upper bound of R(ψ) over the whole wheel.
    pub fn max_radius(&self) -> f64 {
        self.r_max
    }

    /// Radius deviation R(ψ) − R0 and dR/dψ.
    #[inline(always)]
    pub fn deviation(&self, psi: f64) -> (f64, f64) {
        // One turn of correction covers the angles of a contact window around a wrapped ψ_b;
        // anything else takes the general path.
        let p = if (0.0..TAU).contains(&psi) {
            psi
        } else if (-TAU..0.0).contains(&psi) {
            psi + TAU
        } else if (TAU..2.0 * TAU).contains(&psi) {
            psi - TAU
        } else {
            psi.rem_euclid(TAU)
        };
        self.deviation_wrapped(p)
    }

    /// `deviation` for ψ already in [0, 2π).
    #[inline(always)]
    fn deviation_wrapped(&self, psi: f64) -> (f64, f64) {
        match &self.table {
            Some(table) => {
                // Products with the reciprocal spacing, not quotients (no division per point).
                const NODES_PER_RADIAN: f64 = TABLE_N as f64 / TAU;
                let x = psi * NODES_PER_RADIAN;
                let i = (x as usize).min(TABLE_N - 1);
                let t = x - i as f64;
                let j = (i + 1) & (TABLE_N - 1);
                let ([v0, m0], [v1, m1]) = (table[i], table[j]);
                let (val, dt) = cubic_hermite(t, v0, m0, v1, m1);
                (val, dt * NODES_PER_RADIAN)
            }
            None => self.exact_deviation(psi),
        }
    }

    /// The exact (not Fourier) deviation, whatever the representation.
    pub fn exact_deviation(&self, psi: f64) -> (f64, f64) {
        let mut s = (0.0, 0.0);
        for d in &self.defects {
            let (a, b) = d.deviation(wrap_angle(psi - d.centre()), self.r0);
            s.0 += a;
            s.1 += b;
        }
        s
    }

    /// Whether ψ lies where the deviation may matter for the contact geometry.
    #[inline]
    pub fn in_defect_zone(&self, psi: f64) -> bool {
        self.zones
            .iter()
            .any(|&(c, hw)| wrap_angle(psi - c).abs() < hw)
    }

    /// Fixes the wheel angle for a step: returns ψ_b wrapped to [0, 2π) and writes, per defect
    /// zone, (ψ_b − centre wrapped to (−π, π], half-width) so that a point at ray angle φ0 is in
    /// the zone when |offset + φ0| < half-width (no angle wrapping per point).
    pub fn at_bottom(&self, psi_b: f64, zones: &mut Vec<(f64, f64)>) -> f64 {
        zones.clear();
        for &(c, hw) in &self.zones {
            zones.push((wrap_angle(psi_b - c), hw));
        }
        psi_b.rem_euclid(TAU)
    }

    /// Depth h of the tread below the wheel centre at horizontal offset `s` ahead of the
    /// centre, and ∂h/∂ψ_b, when the material angle at the bottom is `psi_b`.
    ///
    /// `phi0 = asin(s/R0)` and `h0 = sqrt(R0² − s²)` are the round-wheel values, precomputed per
    /// contact point. Inside a defect zone the ray angle φ with R(ψ_b+φ) sin φ = s is found by
    /// fixed-point iteration and h = R cos φ, ∂h/∂ψ_b = R R'/(R' sin φ + R cos φ) (implicit
    /// differentiation of the constraint); elsewhere the first-order form h = h0 + ε/cos φ0 is
    /// exact to O(ε ε') (sub-nanometre for Fourier ripple).
    #[inline]
    pub fn depth_below_centre(&self, psi_b: f64, s: f64, phi0: f64, h0: f64) -> (f64, f64) {
        if self.defects.is_empty() {
            return (h0, 0.0);
        }
        let in_zone = self.in_defect_zone(psi_b + phi0);
        self.depth_in(psi_b, in_zone, s, phi0, h0)
    }

    /// [`Tread::depth_below_centre`] with ψ_b wrapped and the zone membership known (from
    /// [`Tread::at_bottom`]), as the contact's inner loop uses it.
    #[inline(always)]
    pub fn depth_in(&self, psi_b: f64, in_zone: bool, s: f64, phi0: f64, h0: f64) -> (f64, f64) {
        if self.defects.is_empty() {
            return (h0, 0.0);
        }
        let psi = psi_b + phi0;
        if !in_zone {
            if self.table.is_none() {
                return (h0, 0.0);
            }
            // ε / cos φ0 with cos φ0 = h0/R0.
            let sec0 = self.r0 / h0;
            let (e, de) = self.deviation(psi);
            return (h0 + e * sec0, de * sec0);
        }
        let mut phi = phi0;
        for _ in 0..3 {
            let r = self.r0 + self.deviation(psi_b + phi).0;
            phi = fast_asin(s / r);
        }
        let (e, de) = self.deviation(psi_b + phi);
        let r = self.r0 + e;
        let (sp, cp) = phi.sin_cos();
        (r * cp, r * de / (de * sp + r * cp))
    }
}

/// asin for the small arguments of a contact window (|x| < 0.3), by its Taylor series (error
/// below 1e-9 rad at 0.3), falling back to the library function elsewhere.
#[inline]
pub fn fast_asin(x: f64) -> f64 {
    if x.abs() < 0.3 {
        let x2 = x * x;
        x * (1.0
            + x2 * (1.0 / 6.0
                + x2 * (3.0 / 40.0
                    + x2 * (15.0 / 336.0
                        + x2 * (105.0 / 3456.0
                            + x2 * (945.0 / 42240.0 + x2 * (10395.0 / 599040.0)))))))
    } else {
        x.asin()
    }
}

/// Fourier coefficients (a_j, b_j), j = 0..=NH, of the total deviation: a_0 is the mean (the
/// series is a_0 + Σ a_j cos jψ + b_j sin jψ). MODEL.md §4 writes the series without a mean; we
/// keep it, or the round part of a flatted wheel would sit ~54 µm proud of R0 (reference flat).
/// The integrals run over each defect's support only (composite Simpson, fine enough for NH).
pub fn fourier_coefficients(r0: f64, defects: &[Defect], nh: usize) -> (Vec<f64>, Vec<f64>) {
    let mut a = vec![0.0; nh + 1];
    let mut b = vec![0.0; nh + 1];
    for d in defects {
        let ha = d.half_angle(r0);
        // At least 4096 panels, and the highest harmonic advances ≤ 0.02 rad per panel.
        let panels = ((2.0 * ha * nh as f64 / 0.02).ceil() as usize)
            .max(4096)
            .next_multiple_of(2);
        let c = d.centre();
        let h = 2.0 * ha / panels as f64;
        for p in 0..=panels {
            let u = -ha + p as f64 * h;
            let w = if p == 0 || p == panels {
                1.0
            } else if p % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / 3.0;
            let (dev, _) = d.deviation(u.clamp(-ha, ha), r0);
            if dev == 0.0 {
                continue;
            }
            let psi = c + u;
            a[0] += w * dev / TAU;
            // cos(jψ), sin(jψ) by rotation recurrence.
            let (s1, c1) = psi.sin_cos();
            let (mut sj, mut cj) = (0.0, 1.0);
            for j in 1..=nh {
                let cn = cj * c1 - sj * s1;
                sj = sj * c1 + cj * s1;
                cj = cn;
                a[j] += w * dev * cj / PI;
                b[j] += w * dev * sj / PI;
            }
        }
    }
    (a, b)
}

/// Values and slopes of the series at TABLE_N equally spaced angles, by two inverse FFTs.
fn tabulate(a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = TABLE_N;
    let nh = a.len() - 1;
    assert!(nh < n / 2, "too many harmonics for the table");
    let mut val = vec![Complex64::new(0.0, 0.0); n];
    let mut der = vec![Complex64::new(0.0, 0.0); n];
    val[0] = Complex64::new(a[0], 0.0);
    for j in 1..=nh {
        let c = Complex64::new(a[j], -b[j]);
        val[j] = c;
        der[j] = c * Complex64::new(0.0, j as f64);
    }
    let fft = FftPlanner::new().plan_fft_inverse(n);
    fft.process(&mut val);
    fft.process(&mut der);
    (
        val.iter().map(|c| c.re).collect(),
        der.iter().map(|c| c.re).collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const R0: f64 = 0.495;

    fn reference_flat(repr: Representation) -> Tread {
        Tread::new(
            R0,
            vec![Defect::ChordFlat {
                length: 0.1,
                centre: 0.0,
            }],
            repr,
        )
    }

    #[test]
    fn exact_chord_flat_has_the_chord_depth_and_round_ends() {
        let t = reference_flat(Representation::Exact);
        let (d, s) = t.deviation(0.0);
        assert!((d + chord_depth(0.1, R0)).abs() < 1e-15);
        assert_eq!(s, 0.0);
        // The flat ends, at ±asin(L/2R), lie on the nominal circle.
        let edge = (0.05f64 / R0).asin();
        assert!(t.deviation(edge - 1e-12).0.abs() < 1e-12);
        assert_eq!(t.deviation(edge + 1e-9).0, 0.0);
    }

    #[test]
    fn fourier_401_reproduces_the_central_depth_within_a_micrometre() {
        // MODEL.md §4 / issue: NH = 401 gives the 2.532 mm central depth within 1 µm.
        let t = reference_flat(Representation::Fourier { harmonics: 401 });
        let d = -t.deviation(0.0).0;
        assert!((d - 2.532e-3).abs() < 1e-6, "central depth {d}");
        // The round part far from the flat stays at R0 (mean term kept): ripple below 1 µm.
        for psi in [1.0, 2.0, 3.0, -2.5] {
            assert!(t.deviation(psi).0.abs() < 1e-6);
        }
    }

    #[test]
    fn fourier_series_converges_to_the_exact_profile() {
        // Truncation error decays with NH (the slope jumps at the flat ends give O(1/NH)).
        let exact = reference_flat(Representation::Exact);
        let err = |nh| {
            let t = reference_flat(Representation::Fourier { harmonics: nh });
            (0..400)
                .map(|i| {
                    let psi = -0.15 + 0.3 * i as f64 / 400.0;
                    (t.deviation(psi).0 - exact.deviation(psi).0).abs()
                })
                .fold(0.0, f64::max)
        };
        let (e100, e400) = (err(100), err(400));
        assert!(e400 < e100 / 2.5, "{e100} {e400}");
        // Near a slope jump J = 2 R0 tan θF ≈ 0.1 m/rad the truncation error is ~J/(π² NH)
        // ≈ 2.5e-5 m at NH = 400; allow 2×.
        assert!(e400 < 5e-5, "{e400}");
    }

    #[test]
    fn depth_below_centre_is_the_chord_line_over_a_flat() {
        // Over the chord every surface point is at depth R0 cos θF below the centre.
        let t = reference_flat(Representation::Exact);
        let flat_depth = R0 * (0.05f64 / R0).asin().cos();
        for s in [-0.04, -0.01, 0.0, 0.02, 0.045] {
            let phi0 = (s / R0).asin();
            let h0 = (R0 * R0 - s * s).sqrt();
            let (h, _) = t.depth_below_centre(0.0, s, phi0, h0);
            assert!(
                (h - flat_depth).abs() < 1e-9,
                "s = {s}: {h} vs {flat_depth}"
            );
        }
    }

    #[test]
    fn depth_rate_matches_finite_difference() {
        let t = Tread::new(
            R0,
            vec![Defect::HaversineFlat {
                length: 0.08,
                depth: 1e-3,
                centre: 0.0,
            }],
            Representation::Exact,
        );
        let s = 0.01;
        let (phi0, h0) = ((s / R0).asin(), (R0 * R0 - s * s).sqrt());
        let eps = 1e-7;
        for psi_b in [-0.05, -0.02, 0.03] {
            let (_, dh) = t.depth_below_centre(psi_b, s, phi0, h0);
            let fd = (t.depth_below_centre(psi_b + eps, s, phi0, h0).0
                - t.depth_below_centre(psi_b - eps, s, phi0, h0).0)
                / (2.0 * eps);
            assert!((dh - fd).abs() < 1e-6 * (1.0 + fd.abs()), "{dh} vs {fd}");
        }
    }

    #[test]
    fn a_measured_tread_reproduces_the_profile_it_samples() {
        // 2000 samples of a haversine flat centred on ψ = 0 (so it straddles the wrap at 2π):
        // the periodic Hermite interpolant follows it within (Δψ R)⁴-order error, and its depth
        // under the centre matches the analytic flat's.
        let flat = Defect::HaversineFlat {
            length: 0.08,
            depth: 1e-3,
            centre: 0.0,
        };
        let n = 2000;
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let psi = i as f64 * TAU / n as f64;
                [psi, flat.deviation(wrap_angle(psi), R0).0]
            })
            .collect();
        let measured = Tread::new(
            R0,
            vec![Defect::Measured(MeasuredTread::new(&pts))],
            Representation::Exact,
        );
        let exact = Tread::new(R0, vec![flat], Representation::Exact);
        for psi in [-0.07, -0.03, -0.001, 0.0, 0.02, 0.05, 1.0, 3.0] {
            let (a, b) = (measured.deviation(psi).0, exact.deviation(psi).0);
            assert!((a - b).abs() < 2e-7, "ψ {psi}: {a} vs {b}");
        }
        let s = 0.012;
        let (phi0, h0) = ((s / R0).asin(), (R0 * R0 - s * s).sqrt());
        let (hm, _) = measured.depth_below_centre(0.01, s, phi0, h0);
        let (he, _) = exact.depth_below_centre(0.01, s, phi0, h0);
        assert!((hm - he).abs() < 2e-7);
        assert!((measured.defects()[0].depth(R0) - 1e-3).abs() < 1e-6);
    }

    #[test]
    fn a_measured_tread_in_fourier_form_matches_the_flat_in_fourier_form() {
        // The same flat, once as a defect and once as a measured tread over 2π: their Fourier
        // series (NH = 401) must agree, which needs a quadrature fine enough over the whole turn.
        let flat = Defect::HaversineFlat {
            length: 0.08,
            depth: 1e-3,
            centre: 0.5,
        };
        let n = 4000;
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let psi = i as f64 * TAU / n as f64;
                [psi, flat.deviation(wrap_angle(psi - 0.5), R0).0]
            })
            .collect();
        let repr = Representation::Fourier { harmonics: 401 };
        let a = Tread::new(R0, vec![flat], repr);
        let b = Tread::new(R0, vec![Defect::Measured(MeasuredTread::new(&pts))], repr);
        for psi in [0.45, 0.5, 0.55, 2.0] {
            assert!(
                (a.deviation(psi).0 - b.deviation(psi).0).abs() < 1e-7,
                "ψ {psi}"
            );
        }
    }

    #[test]
    fn fast_asin_is_accurate() {
        for i in 0..100 {
            let x = -0.299 + 0.598 * i as f64 / 99.0;
            assert!((fast_asin(x) - x.asin()).abs() < 1e-9);
        }
    }
}
