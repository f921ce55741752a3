//! Random vertical rail irregularity from a power spectral density (MODEL.md §5).
//!
//! **Convention.** S(Ω) is the one-sided PSD of the vertical profile in m²/(rad/m), with the
//! wavenumber Ω = 2π/λ in rad/m, so that the mean square over a band is ∫ S(Ω) dΩ there.
//! A profile is generated as z(x) = Σ_k sqrt(2 S(Ω_k) ΔΩ_k) cos(Ω_k x + φ_k) with φ_k uniform
//! random (spectral representation, Shinozuka): its mean square is Σ S ΔΩ, the band integral.
//!
//! Spectra:
//! - FRA track classes 1–6 (US Federal Railroad Administration; Hamid & Yang 1981, as tabled in
//!   Zhai, Vehicle–Track Coupled Dynamics, 2020): S = k A_v Ω_c² / (Ω² (Ω² + Ω_c²)), k = 0.25,
//!   Ω_c = 0.8245 rad/m, A_v = 1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339 cm²·rad/m.
//! - German track spectra (ORE B176): S = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)), Ω_c = 0.8246,
//!   Ω_r = 0.0206 rad/m, A_v = 4.032e-7 (low disturbance) and 1.080e-6 m·rad (high).
//! - ISO 3095:2013 rail roughness limit (Figure 2; the same values in EN 15610:2009 Annex
//!   B.9.2): one-third-octave roughness levels L = 20 log10(r_rms / 1 µm) from λ = 40 cm
//!   (17.1 dB) to 0.315 cm (−11.0 dB); each band's mean square r² is spread evenly over its
//!   wavenumber band.

use std::f64::consts::TAU;

/// A vertical irregularity spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IrregularitySpectrum {
    Fra { class: u8 },
    GermanLow,
    GermanHigh,
    Iso3095Limit,
}

const FRA_AV_CM2: [f64; 6] = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];
const FRA_OMEGA_C: f64 = 0.8245;
const GERMAN_OMEGA_C: f64 = 0.8246;
const GERMAN_OMEGA_R: f64 = 0.0206;

/// ISO 3095:2013 Figure 2: one-third-octave centre wavelength (m) and limit level (dB re 1 µm).
pub const ISO3095_LIMIT: [(f64, f64); 22] = [
    (0.40, 17.1),
    (0.315, 15.0),
    (0.25, 13.0),
    (0.20, 11.0),
    (0.16, 9.0),
    (0.125, 7.0),
    (0.10, 4.9),
    (0.08, 2.9),
    (0.063, 0.9),
    (0.05, -1.1),
    (0.04, -3.2),
    (0.0315, -5.0),
    (0.025, -5.6),
    (0.02, -6.2),
    (0.016, -6.8),
    (0.0125, -7.4),
    (0.01, -8.0),
    (0.008, -8.6),
    (0.0063, -9.2),
    (0.005, -9.8),
    (0.004, -10.4),
    (0.00315, -11.0),
];

/// Ratio of the edges of a base-10 one-third-octave band to its centre: 10^{±1/20}.
const THIRD_OCTAVE_EDGE: f64 = 1.122_018_454_301_963;

/// Exact base-10 one-third-octave centre 10^{n/10} m of a nominal wavelength (the nominal
/// values 0.125, 0.063, … do not tile the axis; the exact centres do).
fn exact_centre(nominal: f64) -> f64 {
    10f64.powf((10.0 * nominal.log10()).round() / 10.0)
}

impl IrregularitySpectrum {
    /// One-sided PSD at wavenumber Ω (rad/m), m²/(rad/m).
    pub fn psd(&self, omega: f64) -> f64 {
        match *self {
            IrregularitySpectrum::Fra { class } => {
                let av = FRA_AV_CM2[(class.clamp(1, 6) - 1) as usize] * 1e-4;
                let oc2 = FRA_OMEGA_C * FRA_OMEGA_C;
                0.25 * av * oc2 / (omega * omega * (omega * omega + oc2))
            }
            IrregularitySpectrum::GermanLow | IrregularitySpectrum::GermanHigh => {
                let av = if *self == IrregularitySpectrum::GermanLow {
                    4.032e-7
                } else {
                    1.080e-6
                };
                let (oc2, or2) = (
                    GERMAN_OMEGA_C * GERMAN_OMEGA_C,
                    GERMAN_OMEGA_R * GERMAN_OMEGA_R,
                );
                av * oc2 / ((omega * omega + or2) * (omega * omega + oc2))
            }
            IrregularitySpectrum::Iso3095Limit => {
                let lambda = TAU / omega;
                for &(nominal, level) in &ISO3095_LIMIT {
                    let lc = exact_centre(nominal);
                    let (l_lo, l_hi) = (lc / THIRD_OCTAVE_EDGE, lc * THIRD_OCTAVE_EDGE);
                    if lambda > l_lo && lambda <= l_hi {
                        let r = 1e-6 * 10f64.powf(level / 20.0);
                        let band = TAU / l_lo - TAU / l_hi;
                        return r * r / band;
                    }
                }
                0.0
            }
        }
    }

    /// The wavelength band in which the spectrum is defined or customarily used, m.
    pub fn default_band(&self) -> (f64, f64) {
        match self {
            // FRA and German spectra describe track geometry: 1–50 m is the usual band for
            // vertical dynamics (shorter waves are roughness, longer ones vehicle-body motion).
            IrregularitySpectrum::Fra { .. }
            | IrregularitySpectrum::GermanLow
            | IrregularitySpectrum::GermanHigh => (1.0, 50.0),
            IrregularitySpectrum::Iso3095Limit => {
                let (lo, hi) = (
                    exact_centre(ISO3095_LIMIT[21].0),
                    exact_centre(ISO3095_LIMIT[0].0),
                );
                (lo / THIRD_OCTAVE_EDGE, hi * THIRD_OCTAVE_EDGE)
            }
        }
    }

    /// ∫ S dΩ over the wavelength band [λ_min, λ_max] (trapezoid on a fine log grid).
    pub fn mean_square(&self, lambda_min: f64, lambda_max: f64) -> f64 {
        let (o1, o2) = (TAU / lambda_max, TAU / lambda_min);
        let n = 200_000;
        let r = (o2 / o1).ln();
        let mut s = 0.0;
        for i in 0..n {
            // Midpoint rule in ln Ω: dΩ = Ω d(ln Ω).
            let o = o1 * ((i as f64 + 0.5) / n as f64 * r).exp();
            s += self.psd(o) * o * r / n as f64;
        }
        s
    }
}

/// Deterministic pseudo-random numbers (SplitMix64): the same seed gives the same profile on
/// every machine.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Samples per shortest wavelength of a generated rail profile in the model: with exact
/// slopes the knots' content lies 16 Ω_max and beyond, and far below the band (tested).
pub const SAMPLES_PER_SHORTEST_WAVE: f64 = 16.0;

/// A generated profile: (x, z, dz/dx) samples every `spacing` from `x0` over `length`, the
/// slope exact (the cosine sum's derivative).
/// A cubic Hermite interpolant through exact slopes errs by O((Ωh)⁴) instead of the O((Ωh)²)
/// of finite-difference slopes, so the knot-periodic kinks that put spurious content far
/// outside the band (at the sample-passing frequency and its images) shrink accordingly.
pub fn generate(
    spectrum: IrregularitySpectrum,
    band: (f64, f64),
    x0: f64,
    length: f64,
    spacing: f64,
    components: usize,
    seed: u64,
) -> Vec<[f64; 3]> {
    let (lambda_min, lambda_max) = band;
    let (o1, o2) = (TAU / lambda_max, TAU / lambda_min);
    let mut rng = SplitMix64::new(seed);
    // Components evenly spaced in ln Ω (a wide band spans decades), each with the mean square
    // of its slice of the band.
    let r = (o2 / o1).ln();
    let comps: Vec<(f64, f64, f64)> = (0..components)
        .map(|i| {
            let (a, b) = (
                o1 * (i as f64 / components as f64 * r).exp(),
                o1 * ((i + 1) as f64 / components as f64 * r).exp(),
            );
            // Mean square of the slice by a 16-point midpoint rule in ln Ω.
            let mut ms = 0.0;
            for j in 0..16 {
                let o = a * ((j as f64 + 0.5) / 16.0 * (b / a).ln()).exp();
                ms += spectrum.psd(o) * o * (b / a).ln() / 16.0;
            }
            // Jitter the frequency inside its slice so the profile does not repeat.
            let o = a + (b - a) * rng.next_f64();
            (o, (2.0 * ms).sqrt(), TAU * rng.next_f64())
        })
        .collect();
    let n = (length / spacing).ceil() as usize + 1;
    (0..n)
        .map(|i| {
            let x = x0 + i as f64 * spacing;
            let (mut z, mut dz) = (0.0, 0.0);
            for &(o, a, p) in &comps {
                let (sn, cs) = (o * x + p).sin_cos();
                z += a * cs;
                dz -= a * o * sn;
            }
            [x, z, dz]
        })
        .collect()
}

/// A profile generated on a uniform grid by inverse FFT (issue 26): knots every `spacing` from
/// 0 over `length`, values z and exact slopes dz/dx, in O(N log N) for N knots.
///
/// The spectral representation of [`generate`] with its lines on the FFT's uniform wavenumber
/// grid Ω_k = k ΔΩ, ΔΩ = 2π / (N_fft h): z_j = Re Σ_k A_k e^{i φ_k} e^{2πi kj/N_fft}, and the
/// slope the same sum with i Ω_k A_k (Shinozuka & Deodatis, Appl. Mech. Rev. 44, 1991, §4:
/// the FFT form of the spectral representation). A_k² / 2 is the integral of S over the line's
/// slice of the band (a 16-point midpoint rule in ln Ω), so the band's mean square is exact.
/// The record N_fft h is at least the profile's length (the profile does not repeat along the
/// track) and holds at least `components` lines in the band.
pub fn generate_fft(
    spectrum: IrregularitySpectrum,
    band: (f64, f64),
    length: f64,
    spacing: f64,
    components: usize,
    seed: u64,
) -> (Vec<f64>, Vec<f64>) {
    use rustfft::{num_complex::Complex64, FftPlanner};
    let (lambda_min, lambda_max) = band;
    let (o1, o2) = (TAU / lambda_max, TAU / lambda_min);
    let knots = (length / spacing).ceil() as usize + 1;
    let for_lines = (components as f64 * TAU / ((o2 - o1) * spacing)).ceil() as usize;
    let n = knots.max(for_lines).max(2).next_power_of_two();
    let d_omega = TAU / (n as f64 * spacing);
    let mut rng = SplitMix64::new(seed);
    let mut zc = vec![Complex64::new(0.0, 0.0); n];
    let mut mc = vec![Complex64::new(0.0, 0.0); n];
    let k_lo = ((o1 / d_omega - 0.5).floor().max(1.0)) as usize;
    let k_hi = ((o2 / d_omega + 0.5).ceil() as usize).min(n / 2 - 1);
    for k in k_lo..=k_hi {
        let omega = k as f64 * d_omega;
        let (a, b) = (
            (omega - 0.5 * d_omega).max(o1),
            (omega + 0.5 * d_omega).min(o2),
        );
        let phase = TAU * rng.next_f64();
        if b <= a {
            continue;
        }
        let r = (b / a).ln();
        let mut ms = 0.0;
        for j in 0..16 {
            let o = a * ((j as f64 + 0.5) / 16.0 * r).exp();
            ms += spectrum.psd(o) * o * r / 16.0;
        }
        let c = Complex64::from_polar((2.0 * ms).sqrt(), phase);
        zc[k] = c;
        mc[k] = Complex64::new(0.0, omega) * c;
    }
    let fft = FftPlanner::new().plan_fft_inverse(n);
    fft.process(&mut zc);
    fft.process(&mut mc);
    let z = zc[..knots].iter().map(|c| c.re).collect();
    let m = mc[..knots].iter().map(|c| c.re).collect();
    (z, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rms(p: &[[f64; 3]]) -> f64 {
        let mean = p.iter().map(|q| q[1]).sum::<f64>() / p.len() as f64;
        (p.iter().map(|q| (q[1] - mean).powi(2)).sum::<f64>() / p.len() as f64).sqrt()
    }

    #[test]
    fn generated_rms_matches_the_psd_integral_over_the_band() {
        // σ² = ∫ S dΩ over the band; over a record much longer than the longest wave the
        // sample RMS is within a few per cent of it.
        for (spec, band, len, dx) in [
            (
                IrregularitySpectrum::Fra { class: 5 },
                (1.0, 50.0),
                2000.0,
                0.25,
            ),
            (IrregularitySpectrum::GermanHigh, (1.0, 50.0), 2000.0, 0.25),
            (
                IrregularitySpectrum::Iso3095Limit,
                IrregularitySpectrum::Iso3095Limit.default_band(),
                20.0,
                5e-4,
            ),
        ] {
            let target = spec.mean_square(band.0, band.1).sqrt();
            let p = generate(spec, band, 0.0, len, dx, 600, 7);
            let got = rms(&p);
            assert!(
                (got / target - 1.0).abs() < 0.05,
                "{spec:?}: RMS {got:e} vs {target:e}"
            );
        }
    }

    /// The interpolated profile's PSD outside the band (2 Ω_max to 40 Ω_max, where the
    /// sample-passing lines of the knots lie) against the band's lowest level S(Ω_max), FRA 4
    /// over 1–50 m. Before: samples every λ_min/8 with finite-difference slopes, a kink at
    /// every sample, 41 dB below; now λ_min/16 with exact slopes, at least 80 dB below.
    #[test]
    fn interpolated_random_profile_stays_inside_its_band() {
        use crate::spectrum::{welch_psd, Window};
        use crate::unevenness::HermiteProfile;
        let spec = IrregularitySpectrum::Fra { class: 4 };
        let band = (1.0, 50.0);
        let profile = |per_wave: f64| generate(spec, band, 0.0, 1200.0, band.0 / per_wave, 400, 3);
        let old = profile(8.0);
        let fd = HermiteProfile::new(&old.iter().map(|p| [p[0], p[1]]).collect::<Vec<_>>());
        let exact = HermiteProfile::with_slopes(&profile(SAMPLES_PER_SHORTEST_WAVE));
        let dx = band.0 / 256.0;
        let margin = |prof: &HermiteProfile| {
            let z: Vec<f64> = (0..(1100.0 / dx) as usize)
                .map(|i| prof.eval(50.0 + i as f64 * dx).0)
                .collect();
            let psd = welch_psd(&z, dx, 1 << 16, Window::Hann);
            let om_max = TAU / band.0;
            let worst = psd
                .frequency
                .iter()
                .zip(&psd.amplitude)
                .filter(|(f, _)| TAU * **f >= 2.0 * om_max && TAU * **f <= 40.0 * om_max)
                .map(|(_, s)| s / TAU)
                .fold(0.0, f64::max);
            10.0 * (spec.psd(om_max) / worst).log10()
        };
        let (m_exact, m_fd) = (margin(&exact), margin(&fd));
        assert!(
            m_exact >= 80.0,
            "exact slopes: {m_exact:.1} dB below the band"
        );
        // Measured: 92 dB now, 41 dB before.
        assert!(m_fd < 50.0, "the old interpolation: {m_fd:.1} dB");
    }

    /// The FFT profile has the band's mean square (the ISO 3095 case of issue 26 among them),
    /// its slope is the derivative of its values, and it is reproducible by seed.
    #[test]
    fn fft_profile_has_the_band_rms_and_exact_slopes() {
        for (spec, band, len, dx) in [
            (
                IrregularitySpectrum::Fra { class: 4 },
                (1.0, 50.0),
                2000.0,
                1.0 / 16.0,
            ),
            (
                IrregularitySpectrum::Iso3095Limit,
                IrregularitySpectrum::Iso3095Limit.default_band(),
                183.0,
                IrregularitySpectrum::Iso3095Limit.default_band().0 / 16.0,
            ),
        ] {
            let target = spec.mean_square(band.0, band.1).sqrt();
            let (z, m) = generate_fft(spec, band, len, dx, 400, 7);
            assert_eq!(z.len(), (len / dx).ceil() as usize + 1);
            let p: Vec<[f64; 3]> = z.iter().map(|&v| [0.0, v, 0.0]).collect();
            let got = rms(&p);
            // Over many longest waves the sample RMS is within a few per cent of the target.
            assert!(
                (got / target - 1.0).abs() < 0.05,
                "{spec:?}: RMS {got:e} vs {target:e}"
            );
            // Central differences of z against the exact slope, at a knot in the middle.
            let i = z.len() / 2;
            let fd = (z[i + 1] - z[i - 1]) / (2.0 * dx);
            let scale = m.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!((fd - m[i]).abs() < 0.05 * scale, "{fd} vs {}", m[i]);
            let (z2, _) = generate_fft(spec, band, len, dx, 400, 7);
            assert_eq!(z, z2);
        }
    }

    #[test]
    fn same_seed_same_profile_other_seed_other_profile() {
        let s = IrregularitySpectrum::Fra { class: 4 };
        let a = generate(s, (1.0, 50.0), 0.0, 30.0, 0.25, 200, 42);
        let b = generate(s, (1.0, 50.0), 0.0, 30.0, 0.25, 200, 42);
        let c = generate(s, (1.0, 50.0), 0.0, 30.0, 0.25, 200, 43);
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn spectra_have_their_textbook_values() {
        // FRA class 6 at Ω = Ω_c: k A_v / (2 Ω_c²) = 0.25 · 0.0339e-4 / (2 · 0.8245²).
        let s6 = IrregularitySpectrum::Fra { class: 6 }.psd(FRA_OMEGA_C);
        assert!((s6 / (0.25 * 0.0339e-4 / (2.0 * FRA_OMEGA_C * FRA_OMEGA_C)) - 1.0).abs() < 1e-12);
        // Better classes are smoother: class 6 (best) below class 1 everywhere.
        for o in [0.2, 1.0, 5.0] {
            assert!(
                IrregularitySpectrum::Fra { class: 6 }.psd(o)
                    < IrregularitySpectrum::Fra { class: 1 }.psd(o)
            );
            assert!(
                IrregularitySpectrum::GermanLow.psd(o) < IrregularitySpectrum::GermanHigh.psd(o)
            );
        }
        // ISO 3095 at 10 cm: band RMS 10^{4.9/20} µm = 1.758 µm.
        let (lo, hi) = (0.1 / THIRD_OCTAVE_EDGE, 0.1 * THIRD_OCTAVE_EDGE);
        let ms = IrregularitySpectrum::Iso3095Limit.mean_square(lo * 1.0001, hi * 0.9999);
        assert!((ms.sqrt() / 1.758e-6 - 1.0).abs() < 1e-3, "{}", ms.sqrt());
    }
}
