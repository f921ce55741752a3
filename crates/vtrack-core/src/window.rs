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
    let sec = cfg.rail.section();
    let s = seat_stiffness(cfg, omega) / cfg.track.sleeper_spacing;
    let lambda =
        (Complex64::new(sec.mass_per_length * omega * omega, 0.0) - s) / sec.bending_stiffness();
    // The four roots are k1 · iⁿ: their imaginary parts are ±r sin φ and ±r cos φ.
    let k1 = lambda.powf(0.25);
    let (re, im) = (k1.re.abs(), k1.im.abs());
    if im <= re {
        (re, im)
    } else {
        (im, re)
    }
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
    let bays = w.bays.unwrap_or_else(|| {
        let reach = w.attenuation_db / (2.0 * decay.max(1e-6));
        let span = cfg.vehicle_span() + cfg.window_length();
        ((2.0 * reach + span) / a).ceil() as usize + 1
    });
    let bays = bays.clamp(MIN_BAYS, cfg.track.bays);
    let sec = cfg.rail.section();
    let omega = TAU * f;
    let k = (sec.mass_per_length * omega * omega / sec.bending_stiffness()).powf(0.25);
    Some(WindowPlan {
        bays,
        decay_db_per_m: decay,
        design_frequency_hz: f,
        end_damping: [
            sec.mass_per_length * omega / k,
            sec.bending_stiffness() * k / omega,
        ],
    })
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
        let t = &mut c.track;
        for d in [
            &mut t.pad_damping,
            &mut t.ballast_damping,
            &mut t.subballast_damping,
            &mut t.soil_damping,
            &mut t.base_damping,
        ] {
            *d = 0.0;
        }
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
        let reach = 40.0 / (2.0 * d);
        assert!(p.bays as f64 * c.track.sleeper_spacing >= 2.0 * reach);
        assert!(p.end_damping[0] > 0.0 && p.end_damping[1] > 0.0);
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
