//! Reference problems with known answers, shared by the tests, the benchmarks and the examples:
//! each a configuration and, where one exists, the closed-form result it is checked against,
//! with its source.

use crate::config::{Config, ContactDamping, TrackModel, TreadRepresentation};
use crate::presets;

/// The dissertation's reference case (preset `zygiene2015`: 100 km/h, 100 kN, R65 on sleepers
/// 0.5435 m apart, R_W 0.495 m, a new 100 mm flat). Its published numbers: five contact
/// losses in 0.56 s, one per wheel revolution (Žygienė 2015, summary, Fig. S.4.1; MODEL.md §10).
pub fn reference() -> Config {
    presets::zygiene2015()
}

/// The reference case at the sweep time step (Δt = 1e-5 s, NP 401): the pinned summary of
/// the tests and the benchmarks' fast case.
pub fn reference_coarse() -> Config {
    let mut c = reference();
    c.simulation.time_step = 1e-5;
    c.contact.points = 401;
    c
}

/// A round wheel on the reference track.
pub fn smooth() -> Config {
    presets::zygiene2015_smooth()
}

/// The smooth reference case with every dashpot, the rail's Rayleigh damping and the contact
/// damping switched off: energy is conserved (Newmark's average acceleration is energy
/// conserving for linear systems; MODEL.md §7).
pub fn undamped() -> Config {
    let mut c = smooth();
    c.vehicle.c12 = 0.0;
    c.vehicle.c23 = 0.0;
    c.vehicle.c34 = 0.0;
    c.rail.damping_ratio = 0.0;
    without_track_damping(&mut c);
    c.contact.damping = ContactDamping::None;
    c
}

/// Switches off the dashpots of the track's support chain (pad, ballast, sub-ballast, soil,
/// base).
pub fn without_track_damping(c: &mut Config) {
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
}

/// A single 600 kg mass standing on a lumped (or rigid) track, all damping off: the
/// two-mass system of any vibrations text.
pub fn point_track(model: TrackModel) -> Config {
    let mut c = presets::single_mass();
    c.wheel.defects.clear();
    c.wheel.representation = TreadRepresentation::Exact;
    c.track.model = model;
    c.track.lumped.damping = 0.0;
    c.vehicle.speed_kmh = 0.0;
    c.contact.damping = ContactDamping::None;
    c.contact.points = 401;
    c.simulation.time_step = 2e-5;
    c
}

/// A round wheel standing on the R65 rail on the default continuous (Winkler) foundation,
/// eight elements a bay.
pub fn winkler_track() -> Config {
    let mut c = presets::winkler_rail();
    c.wheel.defects.clear();
    c.wheel.representation = TreadRepresentation::Exact;
    c.vehicle.speed_kmh = 0.0;
    c.rail.elements_per_bay = 8;
    c.contact.points = 401;
    c.simulation.time_step = 2e-5;
    c
}

/// Hetényi (Beams on elastic foundation, 1946, §II.8): the deflection of an infinite beam
/// EI on a foundation k, N/m², at distance `x` from a point load `p`:
/// w = (Pβ/2k) e^{−β|x|} (cos β|x| + sin β|x|), β = (k/4EI)^{1/4}.
pub fn winkler_deflection(p: f64, ei: f64, k: f64, x: f64) -> f64 {
    let beta = (k / (4.0 * ei)).powf(0.25);
    let b = beta * x.abs();
    p * beta / (2.0 * k) * (-b).exp() * (b.cos() + b.sin())
}

/// The first bending frequency of a pinned–pinned Euler–Bernoulli span of length `l`,
/// bending stiffness `ei` and mass per length `mu`: f = (π/2l²) √(EI/μ), Hz (Rao, Mechanical
/// Vibrations, 5th ed., Table 8.3).
pub fn pinned_span_frequency(ei: f64, mu: f64, l: f64) -> f64 {
    std::f64::consts::PI / (2.0 * l * l) * (ei / mu).sqrt()
}

/// Frýba (Vibration of solids and structures under moving loads, 1972, §8): the deflection
/// under a constant load moving at `v` on an infinite damped beam on a Winkler foundation
/// (EI, μ per length, foundation k and damping c per length), relative to the static one:
/// w(0) = −(P/π) ∫₀^∞ A/(A² + B²) dq with A = EIq⁴ − μv²q² + k, B = cvq. Undamped it is
/// 1/√(1 − (v/v_cr)²), v_cr = (4kEI/μ²)^{1/4}.
pub fn moving_load_factor(ei: f64, mu: f64, k: f64, c: f64, v: f64) -> f64 {
    let beta = (k / (4.0 * ei)).powf(0.25);
    let integral = |moving: bool| {
        // Trapezoid to 400β (the integrand is smooth, below v_cr A > 0), then the 1/(EIq⁴)
        // tail in closed form.
        let (q_max, n) = (400.0 * beta, 400_000);
        let h = q_max / n as f64;
        let f = |q: f64| {
            let (vv, cc) = if moving { (v, c) } else { (0.0, 0.0) };
            let a = ei * q.powi(4) - mu * vv * vv * q * q + k;
            let b = cc * vv * q;
            a / (a * a + b * b)
        };
        let mut s = 0.5 * (f(0.0) + f(q_max));
        for i in 1..n {
            s += f(i as f64 * h);
        }
        s * h + 1.0 / (3.0 * ei * q_max.powi(3))
    };
    integral(true) / integral(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sample_is_a_valid_configuration() {
        for c in [
            reference(),
            reference_coarse(),
            smooth(),
            undamped(),
            winkler_track(),
        ] {
            c.validate().unwrap();
        }
        for m in [TrackModel::Lumped, TrackModel::Rigid] {
            point_track(m).validate().unwrap();
        }
    }

    #[test]
    fn the_closed_forms_have_their_textbook_limits() {
        // Hetényi at the load: Pβ/2k; its first zero at βx = 3π/4.
        let (p, ei, k): (f64, f64, f64) = (1e5, 6.4e6, 6e7);
        let beta = (k / (4.0 * ei)).powf(0.25);
        assert!((winkler_deflection(p, ei, k, 0.0) - p * beta / (2.0 * k)).abs() < 1e-18);
        assert!(winkler_deflection(p, ei, k, 0.75 * std::f64::consts::PI / beta).abs() < 1e-15);
        // Frýba undamped at half the critical speed: 1/√(1 − 1/4).
        let mu = 60.0;
        let v_cr = (4.0 * k * ei / (mu * mu)).powf(0.25);
        let f = moving_load_factor(ei, mu, k, 0.0, 0.5 * v_cr);
        assert!((f - 1.0 / 0.75f64.sqrt()).abs() < 1e-4, "{f}");
    }
}
