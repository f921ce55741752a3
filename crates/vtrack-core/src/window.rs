//! The travelling track window (issue 26): the finite-element track spans a fixed number of
//! bays around the wheels and moves with them, one bay at a time, along a track of any length.
//!
//! **Sizing.** A wave leaving the wheel travels to a window end and back; the window is long
//! enough when the least-attenuated wave has decayed by `attenuation_db` on that round trip.
//! The decay rate is that of the rail on a continuous support with the same dynamic stiffness
//! per metre as the discrete chain pad → sleeper → ballast → sub-ballast → soil → base
//! (s(ω) = K_seat(ω) / a): the bending wavenumber of EI k⁴ = m′ω² − s(ω) has decay rate
//! Δ = 20 log₁₀(e) |Im k| dB/m (Thompson, Railway Noise and Vibration, 2009, §3.4–3.6, where
//! the same continuous model reproduces measured track decay rates away from pinned-pinned).
//! The least Δ over 20–2000 Hz (the band the run's spectra are judged in) sets the distance d
//! from the outer wheels to each end: 2 d Δ_min ≥ attenuation_db.
//!
//! **Ends.** Each window end carries a vertical and a rotational dashpot matched to a bending
//! wave of that least-decaying frequency ω* in the free rail (the travelling-wave impedance of
//! a semi-infinite Euler–Bernoulli beam: shear force / velocity = m′ω/k, moment / rotation rate
//! = EI k/ω, k = (m′ω²/EI)^{1/4}; Graff, Wave Motion in Elastic Solids, 1975, §3.2): the wave
//! that decays least is absorbed rather than reflected, the rest has decayed anyway. The ends
//! are otherwise free on their sleepers (no end hold: a held end reflects every wave).
//!
//! **Travel.** When the middle of the wheel group passes half a bay beyond the window's
//! centre, the rear bay leaves and a bay enters at the front (see `Simulation::travel`).

use crate::config::{Config, TrackModel};
use rustfft::num_complex::Complex64;
use std::f64::consts::TAU;

/// Lower and upper ends of the band whose least decay rate sizes the window, Hz.
pub const SIZING_BAND_HZ: (f64, f64) = (20.0, 2000.0);
/// Fewest bays of a window (the contact window and three bays either side).
pub const MIN_BAYS: usize = 12;

/// How a configuration's window is laid out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowPlan {
    /// Bays of the window.
    pub bays: usize,
    /// Least decay rate over [`SIZING_BAND_HZ`], dB/m, and where it is, Hz.
    pub decay_db_per_m: f64,
    pub design_frequency_hz: f64,
    /// End dashpots: vertical (N s/m) and rotational (N m s/rad).
    pub end_damping: [f64; 2],
}

/// Dynamic stiffness of one rail seat's support chain at angular frequency ω, N/m (the chain of
/// `model::build`: pad, sleeper, ballast, sub-ballast, soil masses, base to ground).
pub fn seat_stiffness(cfg: &Config, omega: f64) -> Complex64 {
    let t = &cfg.track;
    let k = |k: f64, c: f64| Complex64::new(k, omega * c);
    let series = |a: Complex64, b: Complex64| a * b / (a + b);
    let w2 = omega * omega;
    let soil = k(t.base_stiffness, t.base_damping) - t.soil_mass * w2;
    let subballast = series(k(t.soil_stiffness, t.soil_damping), soil) - t.subballast_mass * w2;
    let ballast =
        series(k(t.subballast_stiffness, t.subballast_damping), subballast) - t.ballast_mass * w2;
    let sleeper = series(k(t.ballast_stiffness, t.ballast_damping), ballast) - t.sleeper_mass * w2;
    series(k(t.pad_stiffness, t.pad_damping), sleeper)
}

/// The bending wavenumber of the least-attenuated wave of the continuously supported rail at
/// angular frequency ω: (Re k, |Im k|), rad/m.
pub fn wavenumber(cfg: &Config, omega: f64) -> (f64, f64) {
    // The four roots are q · iⁿ: their imaginary parts are ±r sin φ and ±r cos φ.
    let k1 = root(cfg, omega);
    let (re, im) = (k1.re.abs(), k1.im.abs());
    if im <= re {
        (re, im)
    } else {
        (im, re)
    }
}

/// The principal fourth root q of λ = (m′ω² − s(ω)) / EI: the least-attenuated wave is
/// e^{i(ωt − qx)} (decay |Im q|), its near field e^{qx}.
fn root(cfg: &Config, omega: f64) -> Complex64 {
    let sec = cfg.rail.section();
    let s = seat_stiffness(cfg, omega) / cfg.track.sleeper_spacing;
    ((Complex64::new(sec.mass_per_length * omega * omega, 0.0) - s) / sec.bending_stiffness())
        .powf(0.25)
}

/// Dashpots that absorb the least-attenuated wave at ω entirely: the force and moment it
/// carries through a section, over the velocity and rotation rate there (for e^{−iqx}: EI q³/ω
/// and EI q/ω; their real parts, a dashpot being real).
pub fn matched_dashpots(cfg: &Config, omega: f64) -> [f64; 2] {
    let ei = cfg.rail.section().bending_stiffness();
    let q = root(cfg, omega);
    [(ei * q * q * q / omega).re.abs(), (ei * q / omega).re.abs()]
}

/// Magnitude of the reflection coefficient of a free end carrying dashpots [c_w, c_θ] for the
/// least-attenuated wave at ω on the continuously supported rail. The rail is x ≤ 0, the wave
/// w = e^{−iqx} + R e^{iqx} + N e^{qx}; at the end EI w″ = −iω c_θ w′ (moment) and
/// EI w‴ = iω c_w w (shear), from the boundary terms of the beam's virtual work with the
/// end loads −c ẇ, −c θ̇. A free end (c = 0) or a very stiff one reflects everything (|R| = 1
/// without damping), the matched dashpots nothing.
pub fn end_reflection(cfg: &Config, omega: f64, dashpots: [f64; 2]) -> f64 {
    let ei = cfg.rail.section().bending_stiffness();
    let q = root(cfg, omega);
    let i = Complex64::new(0.0, 1.0);
    let (cw, ct) = (i * omega * dashpots[0], i * omega * dashpots[1]);
    let (q2, q3) = (q * q, q * q * q);
    // Rows: the moment and the shear condition; columns: R, N; right side: the incident wave.
    let a11 = -ei * q2 + ct * (i * q);
    let a12 = ei * q2 + ct * q;
    let b1 = -(-ei * q2 + ct * (-i * q));
    let a21 = -i * ei * q3 - cw;
    let a22 = ei * q3 - cw;
    let b2 = -(i * ei * q3 - cw);
    let det = a11 * a22 - a12 * a21;
    ((b1 * a22 - a12 * b2) / det).norm()
}

/// Decay rate of the least-attenuated wave at frequency f, dB/m.
pub fn decay_rate(cfg: &Config, f_hz: f64) -> f64 {
    20.0 * std::f64::consts::LOG10_E * wavenumber(cfg, TAU * f_hz).1
}

/// The least decay rate over [`SIZING_BAND_HZ`] on a logarithmic grid (200 points a decade),
/// and its frequency: (Hz, dB/m).
pub fn least_decay(cfg: &Config) -> (f64, f64) {
    let (lo, hi) = SIZING_BAND_HZ;
    let n = (200.0 * (hi / lo).log10()).ceil() as usize;
    (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .map(|f| (f, decay_rate(cfg, f)))
        .fold(
            (lo, f64::INFINITY),
            |best, x| if x.1 < best.1 { x } else { best },
        )
}

/// The window of a configuration with `track.window` set (None without one).
pub fn plan(cfg: &Config) -> Option<WindowPlan> {
    let w = cfg.track.window.as_ref()?;
    if cfg.track.model != TrackModel::Discrete {
        return None;
    }
    let a = cfg.track.sleeper_spacing;
    let (f, decay) = least_decay(cfg);
    let end_damping = matched_dashpots(cfg, TAU * f);
    let bays = w.bays.unwrap_or_else(|| {
        let reach = reach(cfg, w.attenuation_db, end_damping);
        let span = cfg.vehicle_span() + cfg.window_length();
        ((2.0 * reach + span) / a).ceil() as usize + 1
    });
    let bays = bays.clamp(MIN_BAYS, cfg.track.bays);
    Some(WindowPlan {
        bays,
        decay_db_per_m: decay,
        design_frequency_hz: f,
        end_damping,
    })
}

/// Distance from the outer wheels to each window end, m: the least d for which every
/// frequency of [`SIZING_BAND_HZ`] comes back attenuated by `db` (2 d Δ(f) along the way and
/// back, −20 log₁₀ |R(f)| at the end), and the static deflection basin under the wheel has
/// decayed by `db` (e^{−βd}, β = (k_seat / (4 EI a))^{1/4}: the beam on an elastic foundation,
/// Hetényi 1946).
pub fn reach(cfg: &Config, db: f64, dashpots: [f64; 2]) -> f64 {
    let (lo, hi) = SIZING_BAND_HZ;
    let n = (200.0 * (hi / lo).log10()).ceil() as usize;
    let dynamic = (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .map(|f| {
            let omega = TAU * f;
            let loss = -20.0 * end_reflection(cfg, omega, dashpots).log10();
            (db - loss).max(0.0) / (2.0 * decay_rate(cfg, f).max(1e-6))
        })
        .fold(0.0, f64::max);
    let ei = cfg.rail.section().bending_stiffness();
    let k = seat_stiffness(cfg, 0.0).re / cfg.track.sleeper_spacing;
    let beta = (k / (4.0 * ei)).powf(0.25);
    let basin = db / (20.0 * std::f64::consts::LOG10_E * beta);
    dynamic.max(basin)
}

/// First bay of a window of `bays` bays whose centre is nearest to `centre` (the middle of the
/// wheel group, m), kept on the track.
pub fn first_bay(cfg: &Config, bays: usize, centre: f64) -> usize {
    let a = cfg.track.sleeper_spacing;
    let ideal = (centre / a - 0.5 * bays as f64).round();
    (ideal.max(0.0) as usize).min(cfg.track.bays - bays)
}

/// Whether a window starting at `first` should move one bay on: the wheel group's middle is
/// more than half a bay ahead of the window centre, and the track goes on.
pub fn should_advance(cfg: &Config, bays: usize, first: usize, centre: f64) -> bool {
    let a = cfg.track.sleeper_spacing;
    first + bays < cfg.track.bays && centre - (first as f64 + 0.5 * bays as f64) * a > 0.5 * a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without supports the wave propagates unattenuated; with a lossless spring foundation
    /// above its cut-on the wavenumber is (m′ω² − k/a)^{1/4}/EI^{1/4} (Timoshenko 1953).
    #[test]
    fn wavenumber_of_the_free_and_the_elastically_supported_rail() {
        let mut c = Config::default();
        crate::samples::without_track_damping(&mut c);
        let t = &mut c.track;
        // Sleeper and layers very stiff and light: the seat is the pad spring alone.
        for k in [
            &mut t.ballast_stiffness,
            &mut t.subballast_stiffness,
            &mut t.soil_stiffness,
            &mut t.base_stiffness,
        ] {
            *k = 1e16;
        }
        for m in [
            &mut t.sleeper_mass,
            &mut t.ballast_mass,
            &mut t.subballast_mass,
            &mut t.soil_mass,
        ] {
            *m = 1e-9;
        }
        let sec = c.rail.section();
        let omega = TAU * 1000.0;
        let s = c.track.pad_stiffness / c.track.sleeper_spacing;
        let expect =
            ((sec.mass_per_length * omega * omega - s) / sec.bending_stiffness()).powf(0.25);
        let (re, im) = wavenumber(&c, omega);
        assert!((re / expect - 1.0).abs() < 1e-6, "{re} vs {expect}");
        assert!(im < 1e-6 * re, "lossless: no decay, {im}");
    }

    /// The reference track's least decay rate is of the order measured on ballasted track with
    /// stiff pads (Thompson 2009 Fig. 3.18: 1–3 dB/m between 300 Hz and 2 kHz), and it sizes a
    /// window of tens of bays.
    #[test]
    fn the_reference_track_decays_by_a_few_db_per_metre() {
        let mut c = Config::default();
        let (f, d) = least_decay(&c);
        assert!((0.3..10.0).contains(&d), "{d} dB/m at {f} Hz");
        c.track.bays = 5000;
        c.track.window = Some(crate::config::TrackWindow::default());
        let p = plan(&c).unwrap();
        let r = reach(&c, 40.0, p.end_damping);
        assert!(p.bays as f64 * c.track.sleeper_spacing >= 2.0 * r);
        assert!(p.end_damping[0] > 0.0 && p.end_damping[1] > 0.0);
        // The matched ends shorten the window against decay alone (40 / (2 Δ_min) each side).
        assert!(r < 40.0 / (2.0 * d), "{r} m");
    }

    /// The end's reflection: a free end and a nearly rigid one give everything back on an
    /// undamped track (|R| = 1); any dashpot takes energy out (|R| ≤ 1, the sign check of the
    /// boundary conditions); the matched pair takes nearly all of the design wave.
    #[test]
    fn end_dashpots_absorb_and_never_add_energy() {
        let mut c = Config::default();
        crate::samples::without_track_damping(&mut c);
        let omega = TAU * 800.0;
        let m = matched_dashpots(&c, omega);
        assert!((end_reflection(&c, omega, [0.0, 0.0]) - 1.0).abs() < 1e-9);
        assert!((end_reflection(&c, omega, [1e12 * m[0], 1e12 * m[1]]) - 1.0).abs() < 1e-6);
        for f in [0.1, 0.3, 1.0, 3.0, 10.0] {
            for g in [0.1, 1.0, 10.0] {
                let r = end_reflection(&c, omega, [f * m[0], g * m[1]]);
                assert!(r <= 1.0 + 1e-9, "{f} {g}: |R| = {r}");
            }
        }
        // Measured 0.0 (the matched pair is the wave's own impedance).
        assert!(end_reflection(&c, omega, m) < 1e-6);
    }

    #[test]
    fn the_window_advances_by_half_a_bay_beyond_its_centre() {
        let mut c = Config::default();
        c.track.bays = 100;
        let a = c.track.sleeper_spacing;
        let first = first_bay(&c, 20, 30.0 * a);
        assert_eq!(first, 20);
        assert!(!should_advance(&c, 20, first, 30.4 * a));
        assert!(should_advance(&c, 20, first, 30.6 * a));
        // Never beyond the track's end.
        assert_eq!(first_bay(&c, 20, 99.0 * a), 80);
        assert!(!should_advance(&c, 20, 80, 99.0 * a));
    }
}
