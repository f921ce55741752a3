//! The simplified methods KAM is compared with (MODEL.md §9, seed chapter 4).
//!
//! - Hertz drop impact: the mass μ on a Hertz spring C_H δ^(3/2) struck at v0 stores
//!   ½ μ v0² = (2/5) C_H δ^(5/2), so F_max = C_H^(2/5) (5 μ v0²/4)^(3/5) (static load excluded,
//!   as in the seed's comparisons); v0 = V sin θ_F, or capped by the free fall √(2 (P0/μ) Δ).
//! - Jenkins et al. (1974, Railway Gazette International): for a dip of total angle 2α,
//!   P1 = P0 + 2αV √(K_H m_e / (1 + m_e/m_u)) (the unsprung mass m_u and an effective rail mass
//!   m_e on the linearised Hertz spring K_H), and
//!   P2 = P0 + 2αV √(m_u/(m_u+M_t)) [1 − π C_t/(4 √(K_t (m_u+M_t)))] √(K_t m_u)
//!   (the unsprung and track masses together on the track spring K_t and damper C_t). A chord
//!   flat's rigid-wheel trajectory kinks by 2θ_F at the flat's centre, so 2α = 2θ_F (times
//!   Δ/Δ_F for a shallower flat).
//! - Zhu's contact method cannot be identified from the seed summary; only his depth–length
//!   relations are (chord, rounded L²/16R: `vtrack flat`, and the sweeps' `flat_relation`).

use crate::ImpactInput;
use vtrack_core::config::{Config, TrackModel};

/// Hertz drop impact force above static, N.
pub fn hertz_drop(hertz_constant: f64, mass: f64, approach_velocity: f64) -> f64 {
    hertz_constant.powf(0.4) * (1.25 * mass * approach_velocity * approach_velocity).powf(0.6)
}

/// The approach velocity of the Hertz drop: V sin θ_F, or its minimum with the free fall
/// √(2 (P0/μ) Δ) when `capped`, m/s.
pub fn drop_velocity(c: &ImpactInput, mass: f64, capped: bool) -> f64 {
    let vk = c.speed * (c.theta() + c.psi).sin() * c.depth_ratio();
    if capped {
        vk.min((2.0 * c.static_load / mass * c.flat_depth).sqrt())
    } else {
        vk
    }
}

/// The track of Jenkins' formulae (UK values of Jenkins et al. 1974 by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JenkinsTrack {
    /// Track stiffness K_t, N/m.
    pub stiffness: f64,
    /// Track damping C_t, N s/m.
    pub damping: f64,
    /// Track mass M_t taking part in P2, kg.
    pub mass: f64,
    /// Effective rail mass m_e taking part in P1, kg.
    pub rail_mass: f64,
}

impl JenkinsTrack {
    /// Jenkins et al. (1974): K_t 150 MN/m, C_t 55.1 kN s/m, M_t 245 kg. The P1 rail mass m_e
    /// is not among these values: 35 kg (about half a metre of rail) is vtrack's assumption;
    /// [`JenkinsTrack::from_config`] derives it from a configured track instead.
    pub const UK: JenkinsTrack = JenkinsTrack {
        stiffness: 150e6,
        damping: 55.1e3,
        mass: 245.0,
        rail_mass: 35.0,
    };

    /// The configured discretely supported track as a beam on an elastic foundation: K_t the
    /// static point stiffness under the wheel (from the full model's statics, P0 / rail
    /// deflection), β from K_t = 8 EI β³, and the Rayleigh masses and damping of the static
    /// deflection shape e^(−β|x|)(cos βx + sin β|x|): M_t = (3/(2β)) (m_rail + m_sleeper/a),
    /// C_t = (3/(2β)) c_ballast/a; m_e = (3/(2β_p)) m_rail with β_p of the rail on its pads
    /// alone (the rail mass that moves before the sleepers do).
    pub fn from_config(cfg: &Config) -> Result<Self, String> {
        let mut c = cfg.clone();
        c.wheel.defects.clear();
        c.rail_geometry = Default::default();
        if cfg.track.model != TrackModel::Discrete {
            return Err(format!(
                "Jenkins' track parameters are derived for track.model = \"discrete\" (this one is {:?}); give them with --track-stiffness etc.",
                cfg.track.model
            ));
        }
        let valid = c.validate().map_err(|e| e.to_string())?;
        let sim = vtrack_core::Simulation::new(&valid).map_err(|e| e.to_string())?;
        let w = -sim.view().rail_deflection();
        if w <= 0.0 {
            return Err("the rail does not deflect under the static load".into());
        }
        let kt = cfg.vehicle.static_wheel_load / w;
        let sec = cfg.rail.section();
        let ei = sec.youngs_modulus * sec.inertia;
        let a = cfg.track.sleeper_spacing;
        let beta = (kt / (8.0 * ei)).cbrt();
        let len = 1.5 / beta;
        let beta_p = (cfg.track.pad_stiffness / a / (4.0 * ei)).powf(0.25);
        Ok(Self {
            stiffness: kt,
            damping: len * cfg.track.ballast_damping / a,
            mass: len * (sec.mass_per_length + cfg.track.sleeper_mass / a),
            rail_mass: 1.5 / beta_p * sec.mass_per_length,
        })
    }
}

/// Linearised Hertz stiffness about the static load, K_H = (3/2) C_H^(2/3) P0^(1/3), N/m.
pub fn hertz_linear_stiffness(hertz_constant: f64, static_load: f64) -> f64 {
    1.5 * hertz_constant.powf(2.0 / 3.0) * static_load.cbrt()
}

/// The dip angle 2α of Jenkins' formulae for a flat: 2θ_F scaled by Δ/Δ_F, rad.
pub fn dip_angle(c: &ImpactInput) -> f64 {
    2.0 * (c.theta() + c.psi) * c.depth_ratio()
}

/// Jenkins P1 minus P0, N.
pub fn jenkins_p1(c: &ImpactInput, unsprung: f64, hertz_constant: f64, t: &JenkinsTrack) -> f64 {
    let kh = hertz_linear_stiffness(hertz_constant, c.static_load);
    dip_angle(c) * c.speed * (kh * t.rail_mass / (1.0 + t.rail_mass / unsprung)).sqrt()
}

/// Jenkins P2 minus P0, N.
pub fn jenkins_p2(c: &ImpactInput, unsprung: f64, t: &JenkinsTrack) -> f64 {
    let m = unsprung + t.mass;
    dip_angle(c)
        * c.speed
        * (unsprung / m).sqrt()
        * (1.0 - std::f64::consts::PI * t.damping / (4.0 * (t.stiffness * m).sqrt()))
        * (t.stiffness * unsprung).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Peak of f(x, v) = a·x + b·v over the free motion of m ẍ + c ẋ + k x = 0 from x = 0,
    /// ẋ = v0 (RK4): the force in the spring-damper (`with_damper`) or in the spring alone.
    fn peak_spring_force(m: f64, k: f64, c: f64, v0: f64, hertz: Option<f64>) -> f64 {
        let force = |x: f64| match hertz {
            Some(ch) => {
                if x > 0.0 {
                    ch * x.powf(1.5)
                } else {
                    0.0
                }
            }
            None => k * x,
        };
        let acc = |x: f64, v: f64| -(force(x) + c * v) / m;
        let period = match hertz {
            Some(_) => 1e-3,
            None => std::f64::consts::TAU * (m / k).sqrt(),
        };
        let dt = period / 20_000.0;
        let (mut x, mut v, mut best) = (0.0f64, v0, 0.0f64);
        for _ in 0..40_000 {
            let (k1x, k1v) = (v, acc(x, v));
            let (k2x, k2v) = (
                v + 0.5 * dt * k1v,
                acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v),
            );
            let (k3x, k3v) = (
                v + 0.5 * dt * k2v,
                acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v),
            );
            let (k4x, k4v) = (v + dt * k3v, acc(x + dt * k3x, v + dt * k3v));
            x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            best = best.max(force(x));
            if v < 0.0 && x < 0.0 {
                break;
            }
        }
        best
    }

    #[test]
    fn hertz_drop_equals_the_integrated_drop() {
        // 600 kg at 1.2 m/s onto C_H = 1.0824e11 N/m^1.5 (undamped): the energy balance gives
        // the closed form; RK4 of the same ODE agrees to its step error.
        let f = hertz_drop(1.0824e11, 600.0, 1.2);
        let num = peak_spring_force(600.0, 0.0, 0.0, 1.2, Some(1.0824e11));
        assert!((num / f - 1.0).abs() < 1e-6, "{num} vs {f}");
    }

    #[test]
    fn jenkins_p2_is_the_two_mass_model_it_comes_from() {
        // P2 is the first peak of the track spring's force K_t x when m_u + M_t moves on K_t, C_t
        // after the dip gives the unsprung mass 2αV, shared by momentum:
        // v = 2αV m_u/(m_u + M_t). Its closed form keeps the damping to first order,
        // x_max ≈ (v/ω)(1 − πζ/2), ζ = C_t/(2√(K_t M)); the exact first peak,
        // (v/ω) exp(−ζ atan(√(1−ζ²)/ζ)/√(1−ζ²)), differs by (1 + π²/8) ζ² + O(ζ³) ≈ 2.2 ζ².
        let mu = 1000.0;
        let t = JenkinsTrack::UK;
        let c = ImpactInput::chord(100.0 / 3.6, 0.06, 0.46, 1e5);
        let p2 = jenkins_p2(&c, mu, &t);
        let m = mu + t.mass;
        let v = dip_angle(&c) * c.speed * mu / m;
        let num = peak_spring_force(m, t.stiffness, t.damping, v, None);
        let zeta = t.damping / (2.0 * (t.stiffness * m).sqrt());
        assert!(zeta > 0.05 && zeta < 0.07, "{zeta}");
        assert!((num / p2 - 1.0).abs() < 2.5 * zeta * zeta, "{num} vs {p2}");
        // Undamped, the formula is exact.
        let t0 = JenkinsTrack { damping: 0.0, ..t };
        let num0 = peak_spring_force(m, t.stiffness, 0.0, v, None);
        assert!((num0 / jenkins_p2(&c, mu, &t0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn jenkins_p1_is_the_reduced_mass_on_the_contact_spring() {
        // P1: relative velocity 2αV between m_u and m_e on K_H; the peak spring force of the
        // reduced mass m_u m_e/(m_u + m_e) at that velocity.
        let c = ImpactInput::chord(20.0, 0.05, 0.46, 1e5);
        let t = JenkinsTrack::UK;
        let ch = 1e11;
        let kh = hertz_linear_stiffness(ch, c.static_load);
        let mr = 1000.0 * t.rail_mass / (1000.0 + t.rail_mass);
        let num = peak_spring_force(mr, kh, 0.0, dip_angle(&c) * c.speed, None);
        assert!((num / jenkins_p1(&c, 1000.0, ch, &t) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn reference_track_parameters_are_in_the_range_of_real_tracks() {
        let t = JenkinsTrack::from_config(&Config::default()).unwrap();
        // Reference supports (MODEL.md §10): 48 MN/m measured, within the 20–300 MN/m of
        // ballasted tracks; masses of a few hundred kilograms (Jenkins' UK 245 kg).
        assert!(t.stiffness > 2e7 && t.stiffness < 3e8, "{t:?}");
        assert!(t.mass > 100.0 && t.mass < 1500.0, "{t:?}");
        assert!(t.rail_mass > 5.0 && t.rail_mass < 200.0, "{t:?}");
    }
}
