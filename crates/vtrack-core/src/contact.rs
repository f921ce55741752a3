//! The multi-point wheel–rail contact (MODEL.md §6; seed S.2.2–S.2.3).
//!
//! A window of NP points at fixed offsets s_k ahead of the wheel centre. At each point
//! δ_k = w_R(x_k) + ΔZ(x_k) − z1 + (h_k − R0) and δ̇_k = ẇ_R + V ∂w_R/∂x + V ΔZ' − ż1 + ḣ_k.
//! The `winkler` law makes each point a linear bedding spring k_w Δs with
//! k_w = C_H / ((4/3) sqrt(2 R0)) = E*/√2, so that for a round wheel Σ F_k = C_H δ0^{3/2}
//! (Pieringer, Kropp & Nielsen, Wear 314, 2014); flats act only through the geometry h_k.
//! Lankarani–Nikravesh damping D = 1 + (3/4)(1 − e²) δ̇/δ̇_max, F ≥ 0.
//!
//! Work per step is proportional to the points that can touch: a rigorous bound on the
//! rail-top height and the largest tread radius limits the evaluated points to a central range.

use crate::rail::{element_polynomial, timoshenko_coefficients, timoshenko_n_dn};
use crate::tread::Tread;
use crate::unevenness::RailTop;

/// Circular Hertz constant C_H = (4/3) E* sqrt(R) with 1/E* = (1−ν_w²)/E_w + (1−ν_r²)/E_r.
pub fn hertz_constant(radius: f64, e_wheel: f64, nu_wheel: f64, e_rail: f64, nu_rail: f64) -> f64 {
    crate::hertz::circular(
        crate::hertz::contact_modulus(e_wheel, nu_wheel, e_rail, nu_rail),
        radius,
    )
}

/// How the point penetrations make the contact force (MODEL.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PatchLaw {
    /// Every point a linear bedding spring k_w Δs; Σ = Hertz for a round wheel.
    Winkler,
    /// Per-point Hertz (16/3π)(1/N_c) C_H(R_k) δ_k^{3/2}: the summary's literal law, made
    /// independent of NP by the weights.
    SeedLiteral,
    /// One Hertz spring at the point where the rigid-rail trajectory of the wheel touches.
    HertzTrajectory,
    /// One Hertz spring under the wheel centre with the tread deviation as rail unevenness.
    HertzProfile,
    /// The `HertzTrajectory` spring linearised about the preload P0:
    /// F = P0 + k_H (δ − δ0), δ0 = (P0/C_H)^(2/3), k_H = (3/2) C_H δ0^(1/2); bilateral (F may be
    /// negative, the wheel never leaves the rail), undamped (MODEL.md §9, Nielsen & Igeland 1995).
    HertzLinearised,
}

impl PatchLaw {
    /// Laws that pull as well as push: the wheel never leaves the rail.
    pub fn bilateral(self) -> bool {
        self == PatchLaw::HertzLinearised
    }

    /// Laws with one spring at one point of the window.
    fn single_spring(self) -> bool {
        matches!(
            self,
            PatchLaw::HertzTrajectory | PatchLaw::HertzProfile | PatchLaw::HertzLinearised
        )
    }
}

/// Contact law parameters.
#[derive(Clone, Copy, Debug)]
pub struct ContactLaw {
    pub model: PatchLaw,
    /// Hertz constant C_H, N/m^1.5.
    pub hertz: f64,
    /// c in D = 1 + c δ̇/δ̇_max: (3/4)(1 − e²) Lankarani–Nikravesh, (3/2)(1 − e) Hunt–Crossley,
    /// 0 without damping.
    pub damping_factor: f64,
    pub min_approach_velocity: f64,
    pub static_approach_velocity: f64,
    /// Force about which `HertzLinearised` is linearised (the static wheel load), N.
    pub preload: f64,
}

impl ContactLaw {
    /// Lankarani–Nikravesh factor for restitution e.
    pub fn lankarani_nikravesh(e: f64) -> f64 {
        0.75 * (1.0 - e * e)
    }
    /// Hunt–Crossley factor (Marhefka & Orin form) for restitution e.
    pub fn hunt_crossley(e: f64) -> f64 {
        1.5 * (1.0 - e)
    }
}

/// Longitudinal quantities of the patch (outputs only: the wheel rotation is prescribed).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Longitudinal {
    /// Force-weighted mean sliding velocity (wheel surface minus rail surface), m/s.
    pub sliding_velocity: f64,
    /// Force-weighted mean creepage (sliding velocity / V).
    pub creepage: f64,
    /// Total friction force on the wheel, N (positive along +x).
    pub friction_force: f64,
    /// Torque of the friction forces about the axle, N m (positive spins the wheel up).
    pub friction_torque: f64,
    /// Moment of the normal forces about the wheel centre, N m (positive: resultant ahead).
    pub normal_moment: f64,
}

/// Friction law for the longitudinal outputs.
#[derive(Clone, Copy, Debug)]
pub enum Friction {
    Coulomb { mu: f64, v_reg: f64 },
    Kalker { mu: f64, creep_coefficient: f64 },
}

/// Widest contact block (DOFs) whose tangent gets the local compliance's rank-one term (a
/// wider one converges on the plain tangent, a little slower).
const RANK_ONE_MAX: usize = 96;

/// The contact window and its per-step and per-iteration state.
#[derive(Clone, Debug)]
pub struct ContactPatch {
    law: ContactLaw,
    speed: f64,
    /// Shear parameter of the rail elements (deflection interpolation, 0 = Hermite).
    shear_parameter: f64,
    /// Shear rigidity κGA of the rail (N; 0 for Euler–Bernoulli): the local shear deflection
    /// under the patch that the element interpolation does not carry (see `evaluate`).
    shear_rigidity: f64,
    element_length: f64,
    /// x along the track of the rail's first node (a travelling window's origin, else 0).
    rail_origin: f64,
    /// Position of each point in its element (0..1) and its shear coefficient c_k (m/N).
    xi: Vec<f64>,
    shear_c: Vec<f64>,
    delta0: Vec<f64>,
    r0: f64,
    ds: f64,
    kw_ds: f64,
    s: Vec<f64>,
    phi0: Vec<f64>,
    h0: Vec<f64>,
    // Geometry of the current step for points lo..hi.
    lo: usize,
    hi: usize,
    elem: Vec<usize>,
    /// Monomial coefficients in ξ of the element's shape functions and their x-derivatives
    /// (`rail::timoshenko_coefficients`).
    shape: [[f64; 4]; 4],
    shape_dx: [[f64; 3]; 4],
    g: Vec<f64>,
    gdot: Vec<f64>,
    h: Vec<f64>,
    e_first: usize,
    e_last: usize,
    /// (w_bound − z1) used for the candidate range, and the safety margin.
    reach: f64,
    safety: f64,
    // Results of the last evaluation.
    force: Vec<f64>,
    rate: Vec<f64>,
    /// sqrt(R_k / R0) of the tread at each point (seed-literal law).
    radius_scale: Vec<f64>,
    zones: Vec<(f64, f64)>,
    total: f64,
    max_delta: f64,
    energy: f64,
    approach: f64,
    new_episode: bool,
}

/// One element's rail deflection w, velocity ẇ and slope ∂w/∂x as polynomials in ξ
/// (coefficients of ξ^0..), with its first local DOF j in the block.
#[derive(Clone, Copy)]
struct ElementField {
    e: usize,
    j: usize,
    w: [f64; 4],
    wd: [f64; 4],
    wx: [f64; 3],
}

impl Default for ElementField {
    fn default() -> Self {
        Self {
            e: usize::MAX,
            j: 0,
            w: [0.0; 4],
            wd: [0.0; 4],
            wx: [0.0; 3],
        }
    }
}

/// Sums over the loaded points of one element of a × ξ^m, b × ξ^m, F × ξ^m and α × ξ^m: the
/// element's force vector and tangent are these contracted with the shape polynomials.
#[derive(Clone, Copy, Default)]
struct Moments {
    a: [f64; 8],
    b: [f64; 8],
    f: [f64; 4],
    alpha: [f64; 4],
}

/// Per-iteration inputs: local displacements and velocities of the contact block.
pub struct BlockState<'a> {
    /// [w, θ] of nodes e_first..=e_last+1, then z1.
    pub q: &'a [f64],
    pub qd: &'a [f64],
    /// ∂q̇/∂q of the integrator (γ/(βΔt)); 0 in statics.
    pub rate_gain: f64,
    /// Whether velocities count (false in statics: δ̇ = 0, D = 1).
    pub dynamic: bool,
}

impl ContactPatch {
    pub fn new(law: ContactLaw, r0: f64, window: f64, points: usize) -> Self {
        let ds = window / (points - 1) as f64;
        let s: Vec<f64> = (0..points).map(|k| -0.5 * window + k as f64 * ds).collect();
        let phi0 = s.iter().map(|&x| (x / r0).asin()).collect();
        let h0 = s.iter().map(|&x| (r0 * r0 - x * x).sqrt()).collect();
        let kw = law.hertz / (4.0 / 3.0 * (2.0 * r0).sqrt());
        Self {
            law,
            speed: 0.0,
            shear_parameter: 0.0,
            rail_origin: 0.0,
            shear_rigidity: 0.0,
            element_length: 1.0,
            xi: vec![0.0; points],
            shear_c: vec![0.0; points],
            delta0: vec![0.0; points],
            r0,
            ds,
            kw_ds: kw * ds,
            s,
            phi0,
            h0,
            lo: 0,
            hi: 0,
            elem: vec![0; points],
            shape: [[0.0; 4]; 4],
            shape_dx: [[0.0; 3]; 4],
            g: vec![0.0; points],
            gdot: vec![0.0; points],
            h: vec![0.0; points],
            e_first: 0,
            e_last: 0,
            reach: 0.0,
            safety: 0.0,
            force: vec![0.0; points],
            rate: vec![0.0; points],
            radius_scale: vec![1.0; points],
            zones: Vec::with_capacity(8),
            total: 0.0,
            max_delta: 0.0,
            energy: 0.0,
            approach: law.static_approach_velocity,
            new_episode: false,
        }
    }

    /// The rail's shear rigidity κGA (N) for the local shear deflection under the patch.
    pub fn set_shear_rigidity(&mut self, kga: f64) {
        self.shear_rigidity = kga;
    }

    /// Places the rail's first node at x along the track (a travelling window's origin): the
    /// rail top is read at the track's x, the elements at x − origin.
    pub fn set_rail_origin(&mut self, x: f64) {
        self.rail_origin = x;
    }

    /// Uses the shear-deformable (Timoshenko) deflection interpolation of parameter φ.
    pub fn set_shear_parameter(&mut self, phi: f64) {
        self.shear_parameter = phi;
    }

    pub fn points(&self) -> usize {
        self.s.len()
    }

    pub fn spacing(&self) -> f64 {
        self.ds
    }

    /// First and last element touched by candidate points (None when no point can touch).
    pub fn elements(&self) -> Option<(usize, usize)> {
        (self.hi > self.lo).then_some((self.e_first, self.e_last))
    }

    /// Prepares the geometry of a step: wheel centre at `x_wheel`, material angle at the
    /// bottom `psi_b`; `reach` = (upper bound of the elastic rail deflection over the window)
    /// − z1 at the current state, `safety` the margin that the step may change it by.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn prepare(
        &mut self,
        x_wheel: f64,
        psi_b: f64,
        speed: f64,
        omega: f64,
        element_length: f64,
        elements: usize,
        tread: &Tread,
        rail_top: &RailTop,
        reach: f64,
        safety: f64,
    ) {
        self.reach = reach;
        self.speed = speed;
        self.safety = safety;
        // The highest the rail top can be under the window, with the rail's rise.
        let np = self.s.len();
        let c = rail_top.max_height_within(x_wheel + self.s[0], x_wheel + self.s[np - 1])
            + reach
            + safety;
        let rmax = tread.max_radius();
        let base = self.r0 - c;
        let np = self.s.len();
        let bilateral = self.law.model.bilateral();
        if base >= rmax && !bilateral {
            self.lo = np / 2;
            self.hi = np / 2;
            return;
        }
        let s_lim = if base <= 0.0 || bilateral {
            f64::INFINITY
        } else {
            (rmax * rmax - base * base).sqrt()
        };
        let w = self.s[np - 1];
        let k_of = |s: f64| ((s + w) / self.ds).clamp(0.0, (np - 1) as f64);
        self.lo = k_of(-s_lim).floor() as usize;
        self.hi = (k_of(s_lim).ceil() as usize + 1).min(np);
        let mut e_first = usize::MAX;
        let mut e_last = 0;
        let psi_b = tread.at_bottom(psi_b, &mut self.zones);
        let inv_le = 1.0 / element_length;
        self.element_length = element_length;
        let flat_rail = rail_top.is_flat();
        for k in self.lo..self.hi {
            let x = x_wheel + self.s[k];
            let (rz, drz) = if flat_rail {
                (0.0, 0.0)
            } else {
                rail_top.eval(x)
            };
            let phi0 = self.phi0[k];
            let in_zone = self.zones.iter().any(|&(d, hw)| (d + phi0).abs() < hw);
            let (h, dh) = tread.depth_in(psi_b, in_zone, self.s[k], phi0, self.h0[k]);
            self.h[k] = h;
            self.g[k] = rz + h - self.r0;
            self.gdot[k] = speed * drz + omega * dh;
            if self.law.model == PatchLaw::SeedLiteral {
                self.radius_scale[k] = ((h * h + self.s[k] * self.s[k]).sqrt() / self.r0).sqrt();
            }
        }
        if !bilateral {
            // Points whose geometric gap exceeds what the rail can rise by (reach + safety)
            // cannot touch in this step: trim them from both ends of the candidate range (the
            // circle bound above uses the largest radius of the whole tread; this one the
            // tread at each point).
            let floor = -(reach + safety);
            while self.lo < self.hi && self.g[self.lo] <= floor {
                self.lo += 1;
            }
            while self.hi > self.lo && self.g[self.hi - 1] <= floor {
                self.hi -= 1;
            }
        }
        for k in self.lo..self.hi {
            let x = x_wheel + self.s[k] - self.rail_origin;
            let e = ((x * inv_le).floor().max(0.0) as usize).min(elements - 1);
            self.elem[k] = e;
            self.xi[k] = x * inv_le - e as f64;
            e_first = e_first.min(e);
            e_last = e_last.max(e);
        }
        self.e_first = e_first;
        self.e_last = e_last;
        if self.hi <= self.lo {
            return;
        }
        (self.shape, self.shape_dx) = timoshenko_coefficients(element_length, self.shear_parameter);
        match self.law.model {
            PatchLaw::Winkler | PatchLaw::SeedLiteral => {}
            PatchLaw::HertzTrajectory | PatchLaw::HertzLinearised => {
                // Over a rigid rail the wheel rests on the highest point of ΔZ + h − R0.
                let mut best = self.lo;
                for k in self.lo..self.hi {
                    if self.g[k] > self.g[best] {
                        best = k;
                    }
                }
                self.single_point(best);
            }
            PatchLaw::HertzProfile => {
                // Under the centre, the tread deviation at the bottom acts as rail unevenness.
                let np = self.s.len();
                let kc = ((0.5 * (np - 1) as f64).round() as usize).clamp(self.lo, self.hi - 1);
                let x = x_wheel + self.s[kc];
                let (rz, drz) = if flat_rail {
                    (0.0, 0.0)
                } else {
                    rail_top.eval(x)
                };
                let (dev, ddev) = tread.deviation(psi_b);
                self.g[kc] = rz + dev;
                self.gdot[kc] = speed * drz + omega * ddev;
                self.h[kc] = self.r0 + dev;
                self.single_point(kc);
            }
        }
    }

    /// The single contact point of the one-spring laws after `prepare`: its offset s from the
    /// wheel centre and its geometric penetration ΔZ + h − R0 (the rigid-rail trajectory
    /// height of the wheel centre is minus this).
    pub fn single(&self) -> Option<(f64, f64)> {
        match self.law.model {
            m if m.single_spring() && self.hi == self.lo + 1 => {
                Some((self.s[self.lo], self.g[self.lo]))
            }
            _ => None,
        }
    }

    /// Restricts the patch to point k (single-spring laws).
    fn single_point(&mut self, k: usize) {
        self.lo = k;
        self.hi = k + 1;
        self.e_first = self.elem[k];
        self.e_last = self.elem[k];
    }

    /// Whether a state with this `reach` is still covered by the prepared candidate range.
    pub fn covers(&self, reach: f64) -> bool {
        (self.lo == 0 && self.hi == self.s.len()) || reach - self.reach < self.safety
    }

    /// Marks the start of a step: a step after one without contact opens a new episode whose
    /// approach velocity is measured at first contact (MODEL.md §6).
    pub fn begin_step(&mut self, had_contact: bool) {
        self.new_episode = !had_contact;
    }

    /// Sets the approach velocity explicitly (the episode that starts from statics).
    pub fn set_approach(&mut self, v: f64) {
        self.approach = v;
        self.new_episode = false;
    }

    pub fn approach_velocity(&self) -> f64 {
        self.approach
    }

    /// The rail's w, ẇ and ∂w/∂x along element e of the block as polynomials in ξ (one
    /// contraction per element instead of one per point).
    #[inline]
    fn field(&self, e: usize, st: &BlockState) -> ElementField {
        let j = 2 * (e - self.e_first);
        let q: &[f64; 4] = st.q[j..j + 4].try_into().unwrap();
        let qd: &[f64; 4] = st.qd[j..j + 4].try_into().unwrap();
        ElementField {
            e,
            j,
            w: element_polynomial(&self.shape, q),
            wd: element_polynomial(&self.shape, qd),
            wx: element_polynomial(&self.shape_dx, q),
        }
    }

    /// Penetration δ_k and its rate at point k of the element described by `f`.
    #[inline]
    fn kinematics(&self, k: usize, f: &ElementField, st: &BlockState) -> (f64, f64) {
        let zi = st.q.len() - 1;
        let x = self.xi[k];
        let w = f.w[0] + x * (f.w[1] + x * (f.w[2] + x * f.w[3]));
        let delta = w - st.q[zi] + self.g[k];
        let mut rate = 0.0;
        if st.dynamic {
            let wd = f.wd[0] + x * (f.wd[1] + x * (f.wd[2] + x * f.wd[3]));
            let wx = f.wx[0] + x * (f.wx[1] + x * f.wx[2]);
            rate = wd + self.speed * wx - st.qd[zi] + self.gdot[k];
        }
        (delta, rate)
    }

    /// The field of point k's element, recomputed only when the element changes.
    #[inline]
    fn field_at(&self, k: usize, f: &mut ElementField, st: &BlockState) {
        if f.e != self.elem[k] {
            *f = self.field(self.elem[k], st);
        }
    }

    /// Evaluates the contact forces on the block DOFs (`f`, internal-force sign: +F N_i on the
    /// rail, −F on z1) and their tangent `t` (row-major, stride `stride`), both accumulated.
    /// Returns the total contact force.
    #[inline(always)]
    pub fn evaluate(
        &mut self,
        st: &BlockState,
        f: &mut [f64],
        t: &mut [f64],
        stride: usize,
        offset: usize,
    ) -> f64 {
        let zi = st.q.len() - 1;
        let bilateral = self.law.model.bilateral();
        let damping = self.law.damping_factor > 0.0 && st.dynamic && !bilateral;
        let count_points = self.law.model == PatchLaw::SeedLiteral;
        let mut in_contact = 0usize;
        if (damping && self.new_episode) || count_points {
            let mut vmax = 0.0f64;
            let mut fld = ElementField::default();
            for k in self.lo..self.hi {
                self.field_at(k, &mut fld, st);
                let (d, r) = self.kinematics(k, &fld, st);
                if d > 0.0 {
                    in_contact += 1;
                    vmax = vmax.max(r);
                }
            }
            if damping && self.new_episode && in_contact > 0 {
                self.approach = vmax.max(self.law.min_approach_velocity);
            }
        }
        let cd = if damping {
            self.law.damping_factor / self.approach
        } else {
            0.0
        };
        // Elastic force fe(δ), its slope and stored energy per point, by law.
        let hertz = self.law.hertz;
        let literal_weight = if in_contact > 0 {
            16.0 / (3.0 * std::f64::consts::PI) / in_contact as f64
        } else {
            0.0
        };
        let model = self.law.model;
        let kw_ds = self.kw_ds;
        let p0 = self.law.preload;
        let d0 = (p0 / hertz).powf(2.0 / 3.0);
        let k_lin = 1.5 * hertz * d0.sqrt();
        let elastic = |k: usize, delta: f64, scale: &[f64]| -> (f64, f64, f64) {
            match model {
                PatchLaw::Winkler => (kw_ds * delta, kw_ds, 0.5 * kw_ds * delta * delta),
                PatchLaw::SeedLiteral => {
                    let c = literal_weight * hertz * scale[k];
                    let r = delta.sqrt();
                    (c * delta * r, 1.5 * c * r, 0.4 * c * delta * delta * r)
                }
                PatchLaw::HertzTrajectory | PatchLaw::HertzProfile => {
                    let r = delta.sqrt();
                    (
                        hertz * delta * r,
                        1.5 * hertz * r,
                        0.4 * hertz * delta * delta * r,
                    )
                }
                PatchLaw::HertzLinearised => {
                    let e = delta - d0;
                    (
                        p0 + k_lin * e,
                        k_lin,
                        0.4 * p0 * d0 + p0 * e + 0.5 * k_lin * e * e,
                    )
                }
            }
        };
        // Local shear deflection under the patch (Timoshenko rail): inside an element the
        // rail also deflects by the shear-beam Green's function G(x, y) = min(x, y)(L −
        // max(x, y))/(κGA L) (the clamped Timoshenko element's exact excess over Euler–
        // Bernoulli to 0.02 %, `rail::shear_compliance`), which its interpolation does not
        // carry. Each point's penetration is less by s_k = Σ_j G(x_k, x_j) f_j over the
        // points of its element; with the forces in the proportions of this iterate's
        // uncorrected ones, s_k = c_k F, and F = Σ fe(δ_k⁰ − c_k F)·D_k is one increasing
        // scalar equation, solved by safeguarded Newton on [0, Σ f⁰].
        let shear_on = self.shear_rigidity > 0.0 && !bilateral && !count_points;
        let mut fsol = 0.0;
        if shear_on {
            let mut f0_total = 0.0;
            let mut fld = ElementField::default();
            for k in self.lo..self.hi {
                // Kept for the scalar solve: the kinematics once per point, not per pass.
                self.field_at(k, &mut fld, st);
                let (delta, rate) = self.kinematics(k, &fld, st);
                self.delta0[k] = delta;
                self.rate[k] = rate;
                let d = 1.0 + cd * rate;
                self.force[k] = if delta > 0.0 && d > 0.0 {
                    elastic(k, delta, &self.radius_scale).0 * d
                } else {
                    0.0
                };
                f0_total += self.force[k];
            }
            if f0_total > 0.0 {
                let l = self.element_length;
                let inv = 1.0 / (self.shear_rigidity * l * f0_total);
                let mut k = self.lo;
                while k < self.hi {
                    let e = self.elem[k];
                    let mut end = k;
                    while end < self.hi && self.elem[end] == e {
                        end += 1;
                    }
                    // c_k = [(L − x_k) Σ_{j≤k} x_j w_j + x_k Σ_{j>k} (L − x_j) w_j]/(κGA L).
                    let mut right: f64 = (k..end)
                        .map(|j| (1.0 - self.xi[j]) * l * self.force[j])
                        .sum();
                    let mut left = 0.0;
                    for j in k..end {
                        let x = self.xi[j] * l;
                        left += x * self.force[j];
                        right -= (l - x) * self.force[j];
                        self.shear_c[j] = ((l - x) * left + x * right) * inv;
                    }
                    k = end;
                }
                let sum_at = |fv: f64, me: &Self| -> (f64, f64) {
                    let (mut phi, mut slope) = (0.0, 0.0);
                    for k in me.lo..me.hi {
                        let dl = me.delta0[k] - me.shear_c[k] * fv;
                        let d = 1.0 + cd * me.rate[k];
                        if dl <= 0.0 || d <= 0.0 {
                            continue;
                        }
                        let (fe, dfe, _) = elastic(k, dl, &me.radius_scale);
                        phi += fe * d;
                        slope += dfe * d * me.shear_c[k];
                    }
                    (phi, slope)
                };
                let (mut lo, mut hi) = (0.0, f0_total);
                let mut fv = self.total.clamp(lo, hi);
                for _ in 0..60 {
                    let (phi, slope) = sum_at(fv, self);
                    let h = fv - phi;
                    if h.abs() <= 1e-12 * f0_total {
                        break;
                    }
                    if h < 0.0 {
                        lo = fv;
                    } else {
                        hi = fv;
                    }
                    let next = fv - h / (1.0 + slope);
                    fv = if next > lo && next < hi {
                        next
                    } else {
                        0.5 * (lo + hi)
                    };
                    if hi - lo <= 1e-14 * f0_total {
                        break;
                    }
                }
                fsol = fv;
            } else {
                for k in self.lo..self.hi {
                    self.shear_c[k] = 0.0;
                }
            }
        }
        let mut total = 0.0;
        let mut max_delta = 0.0f64;
        let mut energy = 0.0;
        // Rank-one part of the tangent from the shifts (c_k held): u = Σ α_k c_k g_k,
        // w = Σ ∂f_k/∂q (block indices), S = Σ α_k c_k; T −= u wᵀ/(1 + S).
        let width = zi + 1;
        let rank_one = shear_on && fsol > 0.0 && width <= RANK_ONE_MAX;
        let mut u1 = [0.0; RANK_ONE_MAX];
        let mut w1 = [0.0; RANK_ONE_MAX];
        let mut s_alpha = 0.0;
        // Points are sorted along x, so those of one element are consecutive: each point adds
        // its scalars times powers of ξ, and the element's 5-DOF force and tangent follow
        // from these moments once per element. With g = (N0..N3, −1) over the local DOFs
        // (j..j+4, zi) and dF_k/dq = a_k g + b_k (Nx, 0):
        //   f_r = Σ F_k g_r,  T_rc = Σ g_r (a_k g_c + b_k (Nx_c, 0)).
        let (shape, shape_dx) = (self.shape, self.shape_dx);
        let flush = |fld: &ElementField,
                     mo: &Moments,
                     f: &mut [f64],
                     t: &mut [f64],
                     u1: &mut [f64; RANK_ONE_MAX],
                     w1: &mut [f64; RANK_ONE_MAX]| {
            let j = fld.j;
            let idx = [
                offset + j,
                offset + j + 1,
                offset + j + 2,
                offset + j + 3,
                offset + zi,
            ];
            // h[c][m] = Σ_k ξ^m (a_k N_c + b_k Nx_c): the dv_c of a point, times ξ^m, summed.
            let mut h = [[0.0; 4]; 4];
            for c in 0..4 {
                for m in 0..4 {
                    let mut v = 0.0;
                    for n in 0..4 {
                        v += mo.a[m + n] * shape[c][n];
                    }
                    for n in 0..3 {
                        v += mo.b[m + n] * shape_dx[c][n];
                    }
                    h[c][m] = v;
                }
            }
            for r in 0..4 {
                let pr = &shape[r];
                let fr = pr[0] * mo.f[0] + pr[1] * mo.f[1] + pr[2] * mo.f[2] + pr[3] * mo.f[3];
                f[idx[r]] += fr;
                let row = idx[r] * stride;
                for c in 0..4 {
                    t[row + idx[c]] +=
                        pr[0] * h[c][0] + pr[1] * h[c][1] + pr[2] * h[c][2] + pr[3] * h[c][3];
                }
                let an = pr[0] * mo.a[0] + pr[1] * mo.a[1] + pr[2] * mo.a[2] + pr[3] * mo.a[3];
                t[row + idx[4]] -= an;
            }
            f[idx[4]] -= mo.f[0];
            let row = idx[4] * stride;
            for c in 0..4 {
                t[row + idx[c]] -= h[c][0];
            }
            t[row + idx[4]] += mo.a[0];
            if rank_one {
                for r in 0..4 {
                    let pr = &shape[r];
                    u1[j + r] += pr[0] * mo.alpha[0]
                        + pr[1] * mo.alpha[1]
                        + pr[2] * mo.alpha[2]
                        + pr[3] * mo.alpha[3];
                    w1[j + r] += h[r][0];
                }
                u1[zi] -= mo.alpha[0];
                w1[zi] -= mo.a[0];
            }
        };
        let mut fld = ElementField::default();
        let mut cur = ElementField::default();
        let mut mo = Moments::default();
        for k in self.lo..self.hi {
            self.field_at(k, &mut fld, st);
            let (delta, rate) = self.kinematics(k, &fld, st);
            let delta = if shear_on && fsol > 0.0 {
                delta - self.shear_c[k] * fsol
            } else {
                delta
            };
            self.rate[k] = rate;
            if delta <= 0.0 && !bilateral {
                self.force[k] = 0.0;
                continue;
            }
            let d = 1.0 + cd * rate;
            if d <= 0.0 {
                self.force[k] = 0.0;
                continue;
            }
            max_delta = max_delta.max(delta.max(0.0));
            let (fe, dfe, pot) = elastic(k, delta, &self.radius_scale);
            energy += pot;
            if fld.e != cur.e {
                if cur.e != usize::MAX {
                    flush(&cur, &mo, f, t, &mut u1, &mut w1);
                }
                cur = fld;
                mo = Moments::default();
            }
            let fk = fe * d;
            self.force[k] = fk;
            total += fk;
            let a = dfe * d + fe * cd * st.rate_gain;
            let b = fe * cd * self.speed;
            let x = self.xi[k];
            let x2 = x * x;
            let x4 = x2 * x2;
            let pw = [1.0, x, x2, x2 * x, x4, x4 * x, x4 * x2, 0.0];
            for m in 0..8 {
                mo.a[m] += a * pw[m];
                mo.b[m] += b * pw[m];
            }
            for m in 0..4 {
                mo.f[m] += fk * pw[m];
            }
            if rank_one {
                let alpha = dfe * d * self.shear_c[k];
                s_alpha += alpha;
                for m in 0..4 {
                    mo.alpha[m] += alpha * pw[m];
                }
            }
        }
        if cur.e != usize::MAX {
            flush(&cur, &mo, f, t, &mut u1, &mut w1);
        }
        if rank_one && s_alpha > 0.0 {
            let g = 1.0 / (1.0 + s_alpha);
            for r in 0..width {
                if u1[r] == 0.0 {
                    continue;
                }
                let row = (offset + r) * stride;
                for c in 0..width {
                    t[row + offset + c] -= g * u1[r] * w1[c];
                }
            }
        }
        // The local shear deflection stores ½ Σ s_k f_k beside the contact's own energy.
        if shear_on && fsol > 0.0 {
            for k in self.lo..self.hi {
                energy += 0.5 * self.shear_c[k] * fsol * self.force[k];
            }
        }
        self.total = total;
        self.max_delta = max_delta;
        self.energy = energy;
        total
    }

    /// Marks the patch as carrying no force (no candidate point this step).
    pub fn clear(&mut self) {
        self.total = 0.0;
        self.max_delta = 0.0;
        self.energy = 0.0;
        for k in self.lo..self.hi {
            self.force[k] = 0.0;
        }
    }

    /// Largest penetration of the last evaluation, m.
    pub fn max_penetration(&self) -> f64 {
        self.max_delta
    }

    /// Elastic energy stored in the bedding springs (undamped part), J.
    pub fn potential_energy(&self) -> f64 {
        self.energy
    }

    pub fn hertz(&self) -> f64 {
        self.law.hertz
    }

    pub fn static_approach_velocity(&self) -> f64 {
        self.law.static_approach_velocity
    }

    pub fn total_force(&self) -> f64 {
        self.total
    }

    /// Number of points in contact and the patch length (first to last loaded point).
    pub fn patch(&self) -> (usize, f64) {
        let mut count = 0;
        let (mut first, mut last) = (None, 0);
        for k in self.lo..self.hi {
            if self.force[k] > 0.0 {
                count += 1;
                first.get_or_insert(k);
                last = k;
            }
        }
        if self.law.model.single_spring() {
            // One spring: report the Hertz contact length 2 sqrt(R0 δ).
            return (
                count,
                if count > 0 {
                    2.0 * (self.r0 * self.max_delta).sqrt()
                } else {
                    0.0
                },
            );
        }
        (count, first.map_or(0.0, |f| (last - f) as f64 * self.ds))
    }

    /// Longitudinal quantities of the last evaluation; `qd(j)` is the converged velocity of
    /// entry j of the contact block (rail DOFs of the touched elements in order, w then θ).
    pub fn longitudinal(
        &self,
        qd: impl Fn(usize) -> f64,
        omega: f64,
        head_height: f64,
        friction: Friction,
    ) -> Longitudinal {
        let mut out = Longitudinal::default();
        if self.total <= 0.0 {
            return out;
        }
        let v = self.speed;
        for k in self.lo..self.hi {
            let fk = self.force[k];
            if fk <= 0.0 {
                continue;
            }
            let j = 2 * (self.elem[k] - self.e_first);
            let le = self.element_length;
            let (_, nx) = timoshenko_n_dn(self.xi[k], le, 1.0 / le, self.shear_parameter);
            let slope_rate: f64 = (0..4).map(|i| nx[i] * qd(j + i)).sum();
            let v_wheel = v - omega * self.h[k];
            let v_rail = -head_height * slope_rate;
            let vs = v_wheel - v_rail;
            let creep = if v > 0.0 { vs / v } else { 0.0 };
            let fr = match friction {
                Friction::Coulomb { mu, v_reg } => -mu * fk * (vs / v_reg).tanh(),
                Friction::Kalker {
                    mu,
                    creep_coefficient,
                } => -(creep_coefficient * creep.abs()).min(mu) * fk * creep.signum(),
            };
            out.sliding_velocity += fk * vs;
            out.creepage += fk * creep;
            out.friction_force += fr;
            out.friction_torque -= fr * self.h[k];
            out.normal_moment += fk * self.s[k];
        }
        out.sliding_velocity /= self.total;
        out.creepage /= self.total;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tread::Tread;

    fn patch(points: usize) -> ContactPatch {
        let law = ContactLaw {
            model: PatchLaw::Winkler,
            hertz: hertz_constant(0.495, 2.1e11, 0.3, 2.1e11, 0.3),
            damping_factor: 0.0,
            min_approach_velocity: 0.05,
            static_approach_velocity: 1.0,
            preload: 1e5,
        };
        ContactPatch::new(law, 0.495, 0.14, points)
    }

    /// Total force of a round wheel pressed `delta0` into a rigid, straight rail.
    fn force(p: &mut ContactPatch, delta0: f64) -> f64 {
        let tread = Tread::round(0.495);
        let top = RailTop::default();
        p.prepare(1.0, 0.0, 0.0, 0.0, 0.05, 100, &tread, &top, delta0, 1e-4);
        let (e0, e1) = p.elements().unwrap();
        let m = 2 * (e1 - e0 + 2) + 1;
        let mut q = vec![0.0; m];
        q[m - 1] = -delta0;
        let qd = vec![0.0; m];
        let st = BlockState {
            q: &q,
            qd: &qd,
            rate_gain: 0.0,
            dynamic: false,
        };
        let (mut f, mut t) = (vec![0.0; m], vec![0.0; m * m]);
        let total = p.evaluate(&st, &mut f, &mut t, m, 0);
        // The force on z1 is the reaction of the total.
        assert!((f[m - 1] + total).abs() < 1e-9 * total);
        total
    }

    #[test]
    fn winkler_reproduces_hertz_for_a_round_wheel_whatever_np() {
        // Σ k_w Δs (δ0 − s²/2R) = k_w (4/3) sqrt(2R) δ0^{3/2} = C_H δ0^{3/2} (MODEL.md §6.1).
        let ch = hertz_constant(0.495, 2.1e11, 0.3, 2.1e11, 0.3);
        for np in [401, 1001, 4001] {
            let mut p = patch(np);
            for delta0 in [2e-5, 9.5e-5, 3e-4] {
                let f = force(&mut p, delta0);
                let hertz = ch * delta0.powf(1.5);
                // Quadrature of a parabola cap by points Δs apart: error O(Δs / patch length).
                let tol = if np == 401 && delta0 < 5e-5 {
                    0.02
                } else {
                    0.005
                };
                assert!(
                    (f / hertz - 1.0).abs() < tol,
                    "NP {np}, δ0 {delta0}: {f} vs {hertz}"
                );
            }
        }
        // Independent of NP (issue: < 1 % between NP 401 and 1001 at the static load).
        let (f401, f1001) = (
            force(&mut patch(401), 9.5e-5),
            force(&mut patch(1001), 9.5e-5),
        );
        assert!((f401 / f1001 - 1.0).abs() < 0.005, "{f401} vs {f1001}");
    }

    #[test]
    fn rigid_rail_trajectory_over_a_chord_flat() {
        // Issue 3: over a rigid, straight rail a round wheel's centre stays at R0 (trajectory
        // flat); over a chord flat it follows two circular arcs (the wheel pivots on a flat
        // edge) whose lowest point is the chord depth 2.532 mm, reached with the flat centred.
        use crate::tread::{Defect, Representation};
        let mut law_patch = patch(2001);
        law_patch.law.model = PatchLaw::HertzTrajectory;
        let top = RailTop::default();
        let round = Tread::round(0.495);
        law_patch.prepare(1.0, 0.3, 0.0, 0.0, 0.05, 100, &round, &top, 1e-3, 1e-3);
        let (s, g) = law_patch.single().unwrap();
        assert!(
            s.abs() <= 0.5 * law_patch.spacing() + 1e-15 && g.abs() < 1e-12,
            "{s} {g}"
        );
        let flat = Tread::new(
            0.495,
            vec![Defect::ChordFlat {
                length: 0.1,
                centre: 0.0,
            }],
            Representation::Exact,
        );
        let depth = crate::flat::chord_depth(0.1, 0.495);
        let theta_f = (0.05f64 / 0.495).asin();
        let mut lowest = f64::INFINITY;
        let mut worst = 0.0f64;
        for i in 0..=400 {
            let psi_b = -1.2 * theta_f + 2.4 * theta_f * i as f64 / 400.0;
            // A reach of 3 mm puts the whole flat among the candidate points.
            law_patch.prepare(1.0, psi_b, 0.0, 0.0, 0.05, 100, &flat, &top, 3e-3, 1e-3);
            let (_, g) = law_patch.single().unwrap();
            lowest = lowest.min(g);
            // The wheel rests on the lower corner of the flat, at θF − |ψ_b| from the vertical:
            // the centre drops R0 (1 − cos(θF − |ψ_b|)), an arc about each corner in turn.
            let exact = if psi_b.abs() < theta_f {
                0.495 * (1.0 - (theta_f - psi_b.abs()).cos())
            } else {
                0.0
            };
            worst = worst.max((g + exact).abs());
        }
        assert!(worst < 2e-6, "trajectory off by {worst:e} m");
        assert!((lowest + depth).abs() < 2e-6, "lowest {lowest} vs −{depth}");
    }

    #[test]
    fn linearised_hertz_is_tangent_at_the_preload_and_pulls() {
        // Issue 11: F = P0 + k_H (δ − δ0) with δ0 = (P0/C_H)^(2/3), k_H = (3/2) C_H^(2/3) P0^(1/3):
        // equal to Hertz in force and slope at δ0; below δ0 − P0/k_H = δ0/3 it pulls.
        let mut p = patch(401);
        p.law.model = PatchLaw::HertzLinearised;
        let ch = p.law.hertz;
        let d0 = (1e5 / ch).powf(2.0 / 3.0);
        let kh = 1.5 * ch.powf(2.0 / 3.0) * 1e5f64.cbrt();
        let round = Tread::round(0.495);
        let top = RailTop::default();
        let at = |p: &mut ContactPatch, delta: f64| {
            p.prepare(1.0, 0.0, 0.0, 0.0, 0.05, 100, &round, &top, delta, 1e-4);
            let (e0, e1) = p.elements().unwrap();
            let nq = 2 * (e1 - e0 + 2) + 1;
            let mut q = vec![0.0; nq];
            q[nq - 1] = -delta;
            let st = BlockState {
                q: &q,
                qd: &vec![0.0; nq],
                rate_gain: 0.0,
                dynamic: false,
            };
            let mut f = vec![0.0; nq];
            let mut t = vec![0.0; nq * nq];
            let total = p.evaluate(&st, &mut f, &mut t, nq, 0);
            (total, t[(nq - 1) * nq + nq - 1])
        };
        let (f0, k0) = at(&mut p, d0);
        assert!((f0 / 1e5 - 1.0).abs() < 1e-9, "{f0}");
        assert!((k0 / kh - 1.0).abs() < 1e-9, "{k0} vs {kh}");
        // Hertz's own slope at δ0 is (3/2) C_H δ0^(1/2): the same k_H.
        assert!((1.5 * ch * d0.sqrt() / kh - 1.0).abs() < 1e-12);
        // Lifted 1 mm off the rail the spring still acts, in tension.
        let (f1, _) = at(&mut p, -1e-3);
        let expect = 1e5 + kh * (-1e-3 - d0);
        assert!(
            f1 < 0.0 && (f1 / expect - 1.0).abs() < 1e-9,
            "{f1} vs {expect}"
        );
    }

    #[test]
    fn hertz_constant_of_steel_on_steel() {
        // E* = E / (2(1 − ν²)) for equal materials; C_H = (4/3) E* sqrt(R).
        let ch = hertz_constant(0.495, 2.1e11, 0.3, 2.1e11, 0.3);
        let expect = 4.0 / 3.0 * 2.1e11 / (2.0 * 0.91) * 0.495f64.sqrt();
        assert!((ch / expect - 1.0).abs() < 1e-12);
    }

    #[test]
    fn tangent_matches_finite_differences() {
        let mut p = patch(1001);
        let tread = Tread::round(0.495);
        let top = RailTop::default();
        p.prepare(1.013, 0.0, 20.0, 40.0, 0.05, 100, &tread, &top, 1e-4, 1e-4);
        p.law.damping_factor = ContactLaw::lankarani_nikravesh(0.8);
        p.begin_step(true);
        p.set_approach(0.3);
        let (e0, e1) = p.elements().unwrap();
        let m = 2 * (e1 - e0 + 2) + 1;
        let mut q: Vec<f64> = (0..m - 1)
            .map(|i| -1e-3 + 1e-5 * (i as f64).sin())
            .collect();
        q.push(-1.09e-3);
        let gain = 2.0 / 1e-5;
        let base: Vec<f64> = q.iter().map(|x| x * 0.999).collect();
        let eval = |p: &mut ContactPatch, q: &[f64]| {
            let qd: Vec<f64> = q.iter().zip(&base).map(|(a, b)| gain * (a - b)).collect();
            let st = BlockState {
                q,
                qd: &qd,
                rate_gain: gain,
                dynamic: true,
            };
            let (mut f, mut t) = (vec![0.0; m], vec![0.0; m * m]);
            p.evaluate(&st, &mut f, &mut t, m, 0);
            (f, t)
        };
        let (f0, t0) = eval(&mut p, &q);
        let h = 1e-10;
        for c in [0, 3, m - 1] {
            let mut qp = q.clone();
            qp[c] += h;
            let (f1, _) = eval(&mut p, &qp);
            for r in 0..m {
                let fd = (f1[r] - f0[r]) / h;
                let an = t0[r * m + c];
                assert!(
                    (fd - an).abs() < 1e-4 * (an.abs() + 1e3),
                    "T[{r}][{c}] = {an} vs {fd}"
                );
            }
        }
    }
}
