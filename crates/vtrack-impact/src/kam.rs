//! KAM, the simplified impact-force method (MODEL.md §9; seed S.3.1–S.3.3).
//!
//! The dynamic force over the interaction, ξ = (X − X0)/L0 ∈ [0, 1]:
//! F_dinam(ξ) = a1 (L0 ξ)^n1 on [0, ξ_C] and a2 L0^n2 (1 − ξ)^n2 on [ξ_C, 1], continuous at the
//! peak: a1 = F_max/(L0 ξ_C)^n1, a2 = F_max/(L0 (1 − ξ_C))^n2; F = F_stat + F_dinam. A flat
//! shallower than its chord scales F_dinam by Δ/Δ_F (S.3.3).
//!
//! [`R1`] is the reconstruction of MODEL.md §9 with the quantities the summary names: the
//! approach velocity v0 = V sin(θ_F + Ψ) of an effective mass μ, its energy split E1 : E2 =
//! 1 : λ between loading and unloading, an effective contact law F = k δ^n over the
//! interference δ = X tan(θ_F + Ψ), L0 = κ_L L_F. The optional free-fall cap (MODEL.md §9,
//! step 1) limits v0 by the velocity √(2 (P0/μ) Δ_F) the wheel reaches when it falls the flat's
//! depth under its static load, through a smooth minimum (v_kin^−p + v_ff^−p)^(−1/p): above the
//! contact-loss speed the wheel flies over the flat and lands with the fall velocity.
//!
//! One factor is not in the seed: the full model's contact patch (half-length
//! a = √(R_W δ0), δ0 = (P0/C_H)^(2/3), 5–9 mm) averages the tread over its length, so a flat
//! not much longer than the patch strikes less than its chord angle says. [`PatchFilter`]
//! multiplies F_max by L_F^q / (L_F^q + (c a)^q) with fitted c and q; without it R1 misses
//! the full model's short flats by up to a factor of two (measured on the calibration sweep).

use crate::ImpactInput;
use serde::{Deserialize, Serialize};

/// The two-zone force curve of one impact (MODEL.md §9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KamCurve {
    /// Peak of the dynamic force (above static), N.
    pub f_max: f64,
    /// Where the peak is reached, as a fraction of the interaction length.
    pub xi_c: f64,
    /// Exponents of the loading and unloading zones.
    pub n1: f64,
    pub n2: f64,
    /// Interaction length L0, m.
    pub l0: f64,
}

impl KamCurve {
    /// a1 = F_max / (L0 ξ_C)^n1 (continuity at the peak), N/m^n1.
    pub fn a1(&self) -> f64 {
        self.f_max / (self.l0 * self.xi_c).powf(self.n1)
    }

    /// a2 = F_max / (L0 (1 − ξ_C))^n2, N/m^n2.
    pub fn a2(&self) -> f64 {
        self.f_max / (self.l0 * (1.0 - self.xi_c)).powf(self.n2)
    }

    /// F_dinam at ξ (0 outside the interaction), N.
    pub fn force(&self, xi: f64) -> f64 {
        if !(0.0..=1.0).contains(&xi) {
            0.0
        } else if xi <= self.xi_c {
            // a1 (L0 ξ)^n1 written as F_max (ξ/ξ_C)^n1: the same, without the large a1.
            self.f_max * (xi / self.xi_c).powf(self.n1)
        } else {
            self.f_max * ((1.0 - xi) / (1.0 - self.xi_c)).powf(self.n2)
        }
    }

    /// F_dinam a time t after the interaction starts at speed V, N.
    pub fn force_at(&self, t: f64, speed: f64) -> f64 {
        self.force(t * speed / self.l0)
    }

    /// Duration of the interaction L0/V, s.
    pub fn duration(&self, speed: f64) -> f64 {
        self.l0 / speed
    }

    /// Zone impulses J1 = F_max L0 ξ_C/((n1+1)V), J2 = F_max L0 (1−ξ_C)/((n2+1)V), N s.
    pub fn impulses(&self, speed: f64) -> (f64, f64) {
        let t = self.duration(speed);
        (
            self.f_max * t * self.xi_c / (self.n1 + 1.0),
            self.f_max * t * (1.0 - self.xi_c) / (self.n2 + 1.0),
        )
    }

    /// The curve sampled at `out.len()` equal steps over the interaction (ξ from 0 to 1).
    pub fn sample(&self, out: &mut [f64]) {
        let n = out.len().max(2) - 1;
        for (i, f) in out.iter_mut().enumerate() {
            *f = self.force(i as f64 / n as f64);
        }
    }
}

/// Reconstruction R1 of KAM with its effective parameters (MODEL.md §9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct R1 {
    /// Effective stiffness k of F = k δ^n, N/m^n.
    pub k: f64,
    /// Effective exponent n of the contact law.
    pub n: f64,
    /// Effective mass μ, kg.
    pub mass: f64,
    /// Ratio λ of the unloading zone's work to the loading zone's.
    pub lambda: f64,
    /// L0 = κ_L L_F.
    pub kappa_l: f64,
    /// Exponent p of the free-fall cap's smooth minimum (absent: no cap, as in the seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cap: Option<f64>,
    /// Contact-patch filter of short flats (absent: none, as in the seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patch: Option<PatchFilter>,
    /// β of the depth scaling (Δ/Δ_F)^β (absent: 1, the seed's S.3.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_exponent: Option<f64>,
}

/// F_max × L_F^q / (L_F^q + (c a)^q), a = √(R_W δ0) the Hertz half-length at the static load.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchFilter {
    pub scale: f64,
    pub exponent: f64,
    /// Contact modulus E* of the wheel and rail steels, Pa (C_H = (4/3) E* √R_W).
    pub contact_modulus: f64,
}

/// E* of steel on steel, E 210 GPa, ν 0.3: E / (2 (1 − ν²)).
pub const STEEL_CONTACT_MODULUS: f64 = 2.1e11 / (2.0 * 0.91);

impl PatchFilter {
    /// Hertz half-length of the static contact, a = √(R δ0), δ0 = (P0/C_H)^(2/3), m.
    pub fn half_length(contact_modulus: f64, radius: f64, load: f64) -> f64 {
        let ch = 4.0 / 3.0 * contact_modulus * radius.sqrt();
        (radius * (load / ch).powf(2.0 / 3.0)).sqrt()
    }

    pub fn factor(&self, c: &ImpactInput) -> f64 {
        let a = self.scale * Self::half_length(self.contact_modulus, c.wheel_radius, c.static_load);
        let lq = c.flat_length.powf(self.exponent);
        lq / (lq + a.powf(self.exponent))
    }
}

impl R1 {
    /// The rigid-rail Hertz form of MODEL.md §9's test vector: k = C_H of R 0.495 m steel on
    /// steel, n 1.5, μ 600 kg, λ 1, κ_L 1, no cap.
    pub fn rigid_hertz(hertz_constant: f64, mass: f64) -> Self {
        Self {
            k: hertz_constant,
            n: 1.5,
            mass,
            lambda: 1.0,
            kappa_l: 1.0,
            cap: None,
            patch: None,
            depth_exponent: None,
        }
    }

    /// sin(θ_F + Ψ) and cos(θ_F + Ψ) of a case.
    fn angle(c: &ImpactInput) -> (f64, f64, f64) {
        let s = (0.5 * c.flat_length / c.wheel_radius).clamp(-1.0, 1.0);
        let co = (1.0 - s * s).sqrt();
        let depth = c.wheel_radius * s * s / (1.0 + co);
        if c.psi == 0.0 {
            (s, co, depth)
        } else {
            let (sp, cp) = c.psi.sin_cos();
            (s * cp + co * sp, co * cp - s * sp, depth)
        }
    }

    /// The kinematic approach velocity V sin(θ_F + Ψ) and the free-fall velocity
    /// √(2 (P0/μ) Δ) + V sin Ψ through the flat's depth Δ (Δ_F for a new flat), m/s.
    pub fn velocities(&self, c: &ImpactInput) -> (f64, f64) {
        let (s, _, depth) = Self::angle(c);
        let fall = c.flat_depth.min(depth);
        let ff = (2.0 * c.static_load / self.mass * fall).sqrt() + c.speed * c.psi.sin();
        (c.speed * s, ff)
    }

    /// v0 of the case: kinematic, capped by free fall when `cap` is set, m/s.
    pub fn approach_velocity(&self, c: &ImpactInput) -> f64 {
        let (vk, vf) = self.velocities(c);
        match self.cap {
            None => vk,
            Some(p) if p.is_infinite() => vk.min(vf),
            Some(p) => (vk.powf(-p) + vf.powf(-p)).powf(-1.0 / p),
        }
    }

    /// The energy of the loading zone E1 = ½ μ v0² / (1 + λ), J.
    pub fn loading_energy(&self, c: &ImpactInput) -> f64 {
        let v0 = self.approach_velocity(c);
        0.5 * self.mass * v0 * v0 / (1.0 + self.lambda)
    }

    /// Largest interference δ_max = ((n+1) E1 / k)^(1/(n+1)), m.
    pub fn delta_max(&self, c: &ImpactInput) -> f64 {
        ((self.n + 1.0) * self.loading_energy(c) / self.k).powf(1.0 / (self.n + 1.0))
    }

    /// The KAM curve of a case (F_max with the depth scaling of S.3.3).
    pub fn curve(&self, c: &ImpactInput) -> KamCurve {
        let (s, co, _) = Self::angle(c);
        let d = self.delta_max(c);
        let l0 = self.kappa_l * c.flat_length;
        let tan = s / co;
        let xi_c = if tan > 0.0 && l0 > 0.0 {
            (d / (l0 * tan)).clamp(1e-3, 0.999)
        } else {
            0.5
        };
        KamCurve {
            f_max: self.k
                * d.powf(self.n)
                * c.depth_ratio().powf(self.depth_exponent.unwrap_or(1.0))
                * self.patch.map_or(1.0, |p| p.factor(c)),
            xi_c,
            n1: self.n,
            n2: ((self.n + 1.0) / self.lambda - 1.0).max(0.0),
            l0,
        }
    }

    /// F_max of one case, N (the same as `curve(c).f_max`).
    pub fn f_max(&self, c: &ImpactInput) -> f64 {
        let mut out = [0.0];
        self.f_max_batch(std::slice::from_ref(c), &mut out);
        out[0]
    }

    /// F_max of every case into `out` (same length), N. No allocation; the constants of the
    /// parameters are hoisted: F_max = k^(1/(n+1)) ((n+1) E1)^(n/(n+1)) = A (v0²)^e.
    pub fn f_max_batch(&self, cases: &[ImpactInput], out: &mut [f64]) {
        assert_eq!(cases.len(), out.len(), "one output per case");
        let n1 = self.n + 1.0;
        let e = self.n / n1;
        let a = (self.k.ln() / n1 + e * (n1 * self.mass / (2.0 * (1.0 + self.lambda))).ln()).exp();
        let two_over_mass = 2.0 / self.mass;
        let cap = self.cap;
        let beta = self.depth_exponent.unwrap_or(1.0);
        for (c, f) in cases.iter().zip(out.iter_mut()) {
            let (s, _, depth) = Self::angle(c);
            let vk = c.speed * s;
            let v2 = match cap {
                None => vk * vk,
                Some(p) => {
                    let vf = (two_over_mass * c.static_load * c.flat_depth.min(depth)).sqrt()
                        + if c.psi == 0.0 {
                            0.0
                        } else {
                            c.speed * c.psi.sin()
                        };
                    if p.is_infinite() {
                        let v = vk.min(vf);
                        v * v
                    } else if p == 2.0 {
                        // Energies in series: 1/v0² = 1/v_kin² + 1/v_ff².
                        1.0 / (1.0 / (vk * vk) + 1.0 / (vf * vf))
                    } else {
                        (vk.powf(-p) + vf.powf(-p)).powf(-2.0 / p)
                    }
                }
            };
            // Δ/Δ_F against the chord depth of θ_F itself (Ψ tilts the approach, not the flat).
            let ratio = if depth > 0.0 {
                (c.flat_depth / depth).min(1.0)
            } else {
                0.0
            };
            let scale = if beta == 1.0 { ratio } else { ratio.powf(beta) };
            *f = a * v2.powf(e) * scale * self.patch.map_or(1.0, |p| p.factor(c));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_case() -> ImpactInput {
        ImpactInput::chord(100.0 / 3.6, 0.1, 0.495, 1e5)
    }

    #[test]
    fn r1_reproduces_the_test_vector_of_model_md() {
        // MODEL.md §9 / issue 11: V 27.778 m/s, R 0.495 m, L_F 0.1 m, Ψ 0, μ 600 kg,
        // k = C_H = 1.0824e11 N/m^1.5, n 1.5, λ 1, κ_L 1: θ_F 0.101183 rad, v0 2.8058 m/s,
        // δ_max 0.9426 mm, F_max 3.132 MN, ξ_C 0.0928 (rounded as printed).
        let r1 = R1::rigid_hertz(1.0824e11, 600.0);
        let c = seed_case();
        assert!((c.theta() - 0.101183).abs() < 5e-7, "{}", c.theta());
        let v0 = r1.approach_velocity(&c);
        assert!((v0 - 2.8058).abs() < 5e-5, "{v0}");
        let d = r1.delta_max(&c);
        assert!((d - 0.9426e-3).abs() < 5e-8, "{d}");
        let k = r1.curve(&c);
        assert!((k.f_max / 3.132e6 - 1.0).abs() < 2e-4, "{}", k.f_max);
        assert!((k.xi_c - 0.0928).abs() < 5e-5, "{}", k.xi_c);
        assert!((r1.f_max(&c) / k.f_max - 1.0).abs() < 1e-12);
        // λ = 1, n = 1.5: n2 = (n+1)/λ − 1 = 1.5.
        assert_eq!((k.n1, k.n2), (1.5, 1.5));
    }

    #[test]
    fn curve_is_continuous_and_its_impulses_match_the_integral() {
        let k = KamCurve {
            f_max: 2.5e5,
            xi_c: 0.3,
            n1: 1.7,
            n2: 0.6,
            l0: 0.08,
        };
        // Continuity at ξ_C in the printed form: a1 (L0 ξ_C)^n1 = a2 L0^n2 (1 − ξ_C)^n2 = F_max.
        let left = k.a1() * (k.l0 * k.xi_c).powf(k.n1);
        let right = k.a2() * k.l0.powf(k.n2) * (1.0 - k.xi_c).powf(k.n2);
        assert!((left / k.f_max - 1.0).abs() < 1e-12 && (right / k.f_max - 1.0).abs() < 1e-12);
        assert!((k.force(k.xi_c - 1e-12) / k.force(k.xi_c + 1e-12) - 1.0).abs() < 1e-9);
        assert_eq!((k.force(0.0), k.force(1.0), k.force(1.1)), (0.0, 0.0, 0.0));
        // Zone impulses against the midpoint rule over time at V = 20 m/s.
        let v = 20.0;
        let (j1, j2) = k.impulses(v);
        let t = k.duration(v);
        let steps = 200_000;
        let dt = t / steps as f64;
        let (mut i1, mut i2) = (0.0, 0.0);
        for i in 0..steps {
            let tm = (i as f64 + 0.5) * dt;
            let f = k.force_at(tm, v) * dt;
            if tm * v / k.l0 <= k.xi_c {
                i1 += f;
            } else {
                i2 += f;
            }
        }
        assert!((i1 / j1 - 1.0).abs() < 1e-5, "{i1} vs {j1}");
        assert!((i2 / j2 - 1.0).abs() < 1e-4, "{i2} vs {j2}");
    }

    #[test]
    fn work_ratio_of_the_zones_is_lambda() {
        // MODEL.md §9 step 4: zone 2 returns E2 = λ E1 with n2 = (n+1)/λ − 1, that is
        // (n1 + 1)/(n2 + 1) = λ.
        for lambda in [0.5, 1.0, 2.0] {
            let r1 = R1 {
                lambda,
                ..R1::rigid_hertz(1.0824e11, 600.0)
            };
            let k = r1.curve(&seed_case());
            assert!(((k.n1 + 1.0) / (k.n2 + 1.0) - lambda).abs() < 1e-12);
        }
    }

    #[test]
    fn depth_scaling_and_the_free_fall_cap() {
        let r1 = R1::rigid_hertz(1.0824e11, 600.0);
        let mut c = seed_case();
        let full = r1.f_max(&c);
        c.flat_depth *= 0.4;
        assert!((r1.f_max(&c) / full - 0.4).abs() < 1e-12, "S.3.3: F·Δ/Δ_F");
        let c = seed_case();
        let capped = R1 {
            cap: Some(f64::INFINITY),
            ..r1
        };
        // √(2 (P0/μ) Δ_F) = √(2 · 1e5/600 · 2.532 mm) = 0.919 m/s < 2.806 m/s.
        let v = capped.approach_velocity(&c);
        assert!((v - (2.0 * 1e5 / 600.0 * c.flat_depth).sqrt()).abs() < 1e-12);
        for p in [2.0, 3.0, f64::INFINITY] {
            let cp = R1 { cap: Some(p), ..r1 };
            let v0 = cp.approach_velocity(&c);
            let e = r1.n / (r1.n + 1.0);
            let expect = full * (v0 / r1.approach_velocity(&c)).powf(2.0 * e);
            assert!((cp.f_max(&c) / expect - 1.0).abs() < 1e-12, "p {p}");
        }
    }
}
