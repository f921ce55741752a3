//! Static equilibrium and implicit time stepping (MODEL.md §7; seed S.2.4–S.2.6).
//!
//! Newmark (β = 1/4, γ = 1/2) turns each step into A q = r + (nonlinear forces), where
//! A = K + M/(βΔt²) + γ/(βΔt) C is constant: it is assembled and factorised once (banded LDLᵀ).
//! The nonlinear forces (contact, and one-sided supports whose state differs from the one
//! built into A) act on a small set S of DOFs. With y = A⁻¹ r and G = Sᵀ A⁻¹ S the step reduces
//! to x_S + G f(x_S) = y_S, solved by Newton on |S| ≈ 10 unknowns; then q = y − A⁻¹ S f.
//! Columns A⁻¹ e_j are computed once per DOF and cached, so a step costs one banded solve, a
//! matrix–vector product and a few small dense solves, without allocation.
//! When many supports have changed state the base state is updated and A refactorised.

use crate::band::{BandLdlt, PairBand, SymBand};
use crate::contact::{BlockState, ContactPatch};
use crate::dense::DenseLu;
use crate::flexibility::{ColumnCache, NONE};
use crate::model::{BuildError, Model};
use crate::observer::{Flow, Observer, Step};
use std::fmt;

pub use crate::newmark::Newmark;

mod travel;

pub use crate::model::SolverSettings;

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// The solution blew up or Newton failed: time, state and a hint.
    Diverged {
        time: f64,
        step: usize,
        state: String,
        hint: String,
    },
    /// The linear system is not positive definite (e.g. axial force above buckling).
    Singular { detail: String },
    /// The model could not be built from the configuration.
    Build(BuildError),
}

impl From<BuildError> for RunError {
    fn from(e: BuildError) -> Self {
        RunError::Build(e)
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Diverged {
                time,
                step,
                state,
                hint,
            } => {
                write!(
                    f,
                    "run diverged at t = {time:.7} s (step {step}): {state}. Hint: {hint}"
                )
            }
            RunError::Singular { detail } => write!(f, "the system matrix is singular: {detail}"),
            RunError::Build(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RunError {}

/// Counters of the solver's work, for the summary and the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolverStats {
    pub steps: usize,
    pub newton_iterations: usize,
    pub max_newton_iterations: usize,
    pub refactorisations: usize,
    pub column_solves: usize,
    /// Rows of those columns that the recovery walks (see `flexibility::NEGLIGIBLE`), summed.
    pub column_rows: usize,
    pub active_set_passes: usize,
    /// Steps accepted with an update below 1000× the tolerance after the last iteration
    /// (Newton cycling between contact-point sets; the force error is below ~0.1 N).
    pub loose_steps: usize,
    /// Steps whose predictor was made in a sweep shared with other cases ([`crate::lockstep`]).
    pub lockstep_steps: usize,
    /// Bays a travelling window moved on, and how many of those moves changed the operator.
    pub window_shifts: usize,
    pub window_refactorisations: usize,
}

const REBASE_LINKS: usize = 12;
/// Stiffness of the temporary spring under each wheel in statics, N/m (of the order of the
/// contact stiffness, so A stays well conditioned; Newton removes its force exactly).
const STATIC_GROUND_STIFFNESS: f64 = 1e9;
/// Steps after which a link still differing from the base state triggers a refactorisation.
const REBASE_AGE_STEPS: usize = 2000;
/// See [`SolverStats::loose_steps`].
const LOOSE_TOLERANCE_FACTOR: f64 = 1e3;
/// Relative stiffness of an open one-sided link in statics (see `newton`).
const STATIC_OPEN_STIFFNESS: f64 = 1e-9;
const CACHE_COLUMNS: usize = 96;

/// A simulation in progress: the model, the integrator state and the solver workspaces.
pub struct Simulation {
    pub model: Model,
    nm: Newmark,
    tol: f64,
    max_iter: usize,
    // Linear part in the current base state.
    base_closed: Vec<bool>,
    k_eff: SymBand,
    c_eff: SymBand,
    a_eff: SymBand,
    /// M and C_eff fused for the right-hand side, and the interleaved history vector (p, q).
    mc: PairBand,
    history: Vec<f64>,
    ext_load: Vec<f64>,
    fac: BandLdlt,
    dscratch: Vec<f64>,
    // State.
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    time: f64,
    step_index: usize,
    // Workspaces.
    y: Vec<f64>,
    u_new: Vec<f64>,
    /// One contact patch per wheel (leading first).
    contacts: Vec<ContactPatch>,
    s_dofs: Vec<usize>,
    local_of: Vec<u32>,
    s_links: Vec<usize>,
    /// Step at which each one-sided link last entered `s_links`.
    link_since: Vec<usize>,
    /// Link states frozen late in a Newton solve (see `newton`).
    frozen_active: Vec<bool>,
    /// (start, length) in S of each wheel's contact block (rail DOFs, then the wheel DOF).
    blocks: Vec<(usize, usize)>,
    cache: ColumnCache,
    xs: Vec<f64>,
    xds: Vec<f64>,
    us: Vec<f64>,
    vhs: Vec<f64>,
    ys: Vec<f64>,
    fs: Vec<f64>,
    ts: Vec<f64>,
    gs: Vec<f64>,
    rs: Vec<f64>,
    lu: DenseLu,
    pad_forces: Vec<f64>,
    ballast_forces: Vec<f64>,
    /// Each sleeper's pad force in the static state, or as it entered a travelling window.
    static_pad_forces: Vec<f64>,
    had_contact: Vec<bool>,
    wheel_forces: Vec<f64>,
    last_iterations: usize,
    stats: SolverStats,
    /// Monomial coefficients of the rail element's shape functions (for `reach_at`).
    shape: [[f64; 4]; 4],
    /// The travelling window, when the track has one ([`crate::window`]).
    window: Option<Box<Travel>>,
}

/// What a travelling window needs to build its next span: the configuration and its plan.
struct Travel {
    cfg: crate::config::Config,
    plan: crate::window::WindowPlan,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Static,
    Dynamic,
}

impl Simulation {
    /// Takes a built model and finds its static equilibrium (MODEL.md §0).
    pub fn from_model(model: Model, settings: SolverSettings) -> Result<Self, RunError> {
        let n = model.n;
        let hb = model.half_bandwidth;
        let setup = model.contact;
        let contacts: Vec<ContactPatch> = model
            .wheels
            .iter()
            .map(|_| {
                let mut p = ContactPatch::new(
                    setup.law,
                    setup.nominal_radius,
                    setup.window_length,
                    setup.points,
                );
                p.set_shear_parameter(model.shear_parameter);
                p.set_rail_origin(model.rail_origin);
                if model.shear_parameter > 0.0 {
                    // κGA = 12 EI / (φ L²).
                    let le = model.element_length;
                    p.set_shear_rigidity(
                        12.0 * model.section.bending_stiffness()
                            / (model.shear_parameter * le * le),
                    );
                }
                p
            })
            .collect();
        let n_wheels = model.wheels.len();
        let n_sleepers = model.sleepers.len();
        let base_closed = model.one_sided.iter().map(|l| l.banded).collect();
        let dummy = {
            let mut m = SymBand::zeros(1, 0);
            m.add(0, 0, 1.0);
            BandLdlt::factor(&m).unwrap()
        };
        let mut sim = Self {
            nm: Newmark::average_acceleration(settings.time_step),
            tol: settings.newton_tolerance,
            max_iter: settings.max_newton_iterations,
            base_closed,
            k_eff: SymBand::zeros(n, hb),
            c_eff: SymBand::zeros(n, hb),
            a_eff: SymBand::zeros(n, hb),
            mc: PairBand::new(&SymBand::zeros(n, hb), &SymBand::zeros(n, hb)),
            history: Vec::new(),
            ext_load: vec![0.0; n],
            fac: dummy,
            dscratch: vec![0.0; n],
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            time: 0.0,
            step_index: 0,
            y: vec![0.0; n],
            u_new: vec![0.0; n],
            contacts,
            s_dofs: Vec::with_capacity(64),
            local_of: vec![NONE; n],
            s_links: Vec::with_capacity(64),
            link_since: vec![0; model.one_sided.len()],
            frozen_active: vec![false; model.one_sided.len()],
            blocks: Vec::with_capacity(n_wheels),
            cache: ColumnCache::new(n, CACHE_COLUMNS),
            xs: Vec::with_capacity(64),
            xds: Vec::with_capacity(64),
            us: Vec::with_capacity(64),
            vhs: Vec::with_capacity(64),
            ys: Vec::with_capacity(64),
            fs: Vec::with_capacity(64),
            ts: Vec::with_capacity(64 * 64),
            gs: Vec::with_capacity(64 * 64),
            rs: Vec::with_capacity(64),
            lu: DenseLu::with_capacity(64),
            pad_forces: vec![0.0; n_sleepers],
            ballast_forces: vec![0.0; n_sleepers],
            static_pad_forces: vec![0.0; n_sleepers],
            had_contact: vec![true; n_wheels],
            wheel_forces: vec![0.0; n_wheels],
            last_iterations: 0,
            stats: SolverStats::default(),
            shape: crate::rail::timoshenko_coefficients(
                model.element_length,
                model.shear_parameter,
            )
            .0,
            model,
            window: None,
        };
        sim.solve_static()?;
        Ok(sim)
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn time_step(&self) -> f64 {
        self.nm.dt
    }

    pub fn stats(&self) -> SolverStats {
        let mut s = self.stats;
        s.column_solves = self.cache.solves;
        s.column_rows = self.cache.rows;
        s
    }

    pub fn wheel_position(&self) -> f64 {
        self.model.start_position + self.model.speed * self.time
    }

    /// Material angle of the tread at the bottom (contact) point.
    pub fn wheel_angle(&self) -> f64 {
        self.model.angular_velocity * self.time
    }

    /// Sets the velocity of one DOF (an initial condition on top of the static state), keeping
    /// the integrator history consistent.
    pub fn set_velocity(&mut self, dof: usize, value: f64) {
        self.v[dof] = value;
        self.store_history(dof);
    }

    /// Replaces the displacement of one DOF (fault injection in tests, perturbations).
    pub fn set_displacement(&mut self, dof: usize, value: f64) {
        self.u[dof] = value;
        self.store_history(dof);
    }

    /// Writes the Newmark history terms (p, q) of DOF i for the next right-hand side.
    #[inline]
    fn store_history(&mut self, i: usize) {
        let (p, q) = self.nm.history(self.u[i], self.v[i], self.a[i]);
        let k = self.mc.slot(i);
        self.history[k] = p;
        self.history[k + 1] = q;
    }

    /// The banded linear operator A of the current base state (for benchmarks).
    pub fn factor(&self) -> &BandLdlt {
        &self.fac
    }

    /// Rebuilds K, C and the load of the base state, and A = K + a0 M + a1 C (or K in statics).
    fn rebuild(&mut self, mode: Mode) -> Result<(), RunError> {
        let m = &self.model;
        self.k_eff.clone_from(&m.stiffness);
        self.c_eff.clone_from(&m.damping);
        self.ext_load.clone_from(&m.load);
        for (l, &closed) in m.one_sided.iter().zip(&self.base_closed) {
            if closed {
                l.assemble(&mut self.k_eff, &mut self.c_eff, &mut self.ext_load);
            }
        }
        self.a_eff.clone_from(&self.k_eff);
        self.mc.refill(&m.mass, &self.c_eff);
        self.history.resize(self.mc.input_len(), 0.0);
        match mode {
            Mode::Dynamic => {
                self.a_eff.add_scaled(self.nm.a0(), &m.mass);
                self.a_eff.add_scaled(self.nm.a1(), &self.c_eff);
            }
            Mode::Static => {
                // Without the contact the vehicle floats: a temporary spring under each wheel
                // makes A definite, and Newton removes its force exactly (see `newton`).
                for w in &m.wheels {
                    self.a_eff.add(w.dof, w.dof, STATIC_GROUND_STIFFNESS);
                }
            }
        }
        let stage = if mode == Mode::Static {
            "before the first step, in the static equilibrium"
        } else {
            "during the run"
        };
        let singular = |e: crate::band::NotPositiveDefinite| {
            let (what, fields) = m.describe_dof(e.row);
            RunError::Singular {
                detail: format!(
                    "{stage}: pivot {:.3e} at DOF {} ({what}); check {fields}",
                    e.pivot, e.row
                ),
            }
        };
        if self.fac.n() != m.n {
            self.fac = BandLdlt::factor(&self.a_eff).map_err(singular)?;
        } else {
            self.fac
                .refactor(&self.a_eff, &mut self.dscratch)
                .map_err(singular)?;
        }
        self.cache.clear();
        self.stats.refactorisations += 1;
        Ok(())
    }

    fn wheel_position_at(&self, t: f64) -> f64 {
        self.model.start_position + self.model.speed * t
    }

    #[inline(always)]
    fn prepare_contact(&mut self, c: usize, t: f64, reach: f64, safety: f64) {
        let x = self.wheel_position_at(t) + self.model.wheels[c].offset;
        let m = &self.model;
        let w = &m.wheels[c];

        self.contacts[c].prepare(
            x,
            m.angular_velocity * t,
            m.speed,
            m.angular_velocity,
            m.element_length,
            m.elements(),
            &w.tread,
            &m.rail_top,
            reach,
            safety,
        );
    }

    /// Builds S: one contact block per wheel (rail DOFs of the touched elements, then the
    /// wheel's DOF; in statics the wheel DOF is always there), then the DOFs of the links in
    /// `s_links`.
    #[inline(always)]
    fn build_set(&mut self, mode: Mode) {
        for &d in &self.s_dofs {
            self.local_of[d] = NONE;
        }
        self.s_dofs.clear();
        self.blocks.clear();
        let m = &self.model;
        for (c, w) in m.wheels.iter().enumerate() {
            let start = self.s_dofs.len();
            if let Some((e0, e1)) = self.contacts[c].elements() {
                for node in e0..=e1 + 1 {
                    for d in [m.rail_w[node], m.rail_theta[node]] {
                        assert_eq!(
                            self.local_of[d], NONE,
                            "contact windows of two wheels overlap"
                        );
                        self.local_of[d] = self.s_dofs.len() as u32;
                        self.s_dofs.push(d);
                    }
                }
            }
            if self.s_dofs.len() > start || mode == Mode::Static {
                self.local_of[w.dof] = self.s_dofs.len() as u32;
                self.s_dofs.push(w.dof);
            }
            self.blocks.push((start, self.s_dofs.len() - start));
        }
        for &li in &self.s_links {
            let l = &m.one_sided[li];
            for j in 0..l.len {
                let d = l.dofs[j];
                if self.local_of[d] == NONE {
                    self.local_of[d] = self.s_dofs.len() as u32;
                    self.s_dofs.push(d);
                }
            }
        }
        let s = self.s_dofs.len();
        self.lu.reserve(s);
        for &d in &self.s_dofs {
            self.cache.ensure(d, &self.fac, &self.local_of);
        }
        self.gs.clear();
        for &da in &self.s_dofs {
            for &db in &self.s_dofs {
                self.gs.push(self.cache.col(db)[da]);
            }
        }
    }

    /// Newton on the condensed system. `xs` holds the initial guess; on return the solution.
    #[inline(always)]
    fn newton(&mut self, mode: Mode) -> Result<usize, String> {
        let s = self.s_dofs.len();
        let gain = if mode == Mode::Dynamic {
            self.nm.a1()
        } else {
            0.0
        };
        let mut last_norm = f64::INFINITY;
        let freeze_after = self.max_iter / 2;
        for it in 1..=self.max_iter {
            self.fs.clear();
            self.fs.resize(s, 0.0);
            self.ts.clear();
            self.ts.resize(s * s, 0.0);
            self.xds.clear();
            for i in 0..s {
                self.xds
                    .push(gain * (self.xs[i] - self.us[i]) + self.vhs[i]);
            }
            for (c, &(start, len)) in self.blocks.iter().enumerate() {
                if len > 1 {
                    let st = BlockState {
                        q: &self.xs[start..start + len],
                        qd: &self.xds[start..start + len],
                        rate_gain: gain,
                        dynamic: mode == Mode::Dynamic,
                    };
                    self.contacts[c].evaluate(&st, &mut self.fs, &mut self.ts, s, start);
                } else {
                    self.contacts[c].clear();
                }
                if mode == Mode::Static && len > 0 {
                    // Remove the temporary ground spring of `rebuild`.
                    let z = start + len - 1;
                    self.fs[z] -= STATIC_GROUND_STIFFNESS * self.xs[z];
                    self.ts[z * s + z] -= STATIC_GROUND_STIFFNESS;
                }
            }
            // One-sided links whose state differs from the base: force correction and tangent.
            for &li in &self.s_links {
                let l = &self.model.one_sided[li];
                let mut comp = -l.offset;
                let mut rate = 0.0;
                for j in 0..l.len {
                    let loc = self.local_of[l.dofs[j]] as usize;
                    comp += l.coef[j] * self.xs[loc];
                    rate += l.coef[j] * self.xds[loc];
                }
                let rate = if mode == Mode::Dynamic { rate } else { 0.0 };
                let damping = if mode == Mode::Dynamic {
                    l.damping
                } else {
                    0.0
                };
                let lin = l.stiffness * comp + damping * rate;
                // Links sitting at their threshold can make Newton cycle between open and
                // closed: after half the allowed iterations their states are frozen at the
                // current iterate, which leaves a smooth problem (the error is the cycling
                // amplitude, newtons at most; such steps count as loose).
                let active = if it > freeze_after {
                    if it == freeze_after + 1 {
                        self.frozen_active[li] = comp > 0.0 && lin > 0.0;
                    }
                    self.frozen_active[li]
                } else {
                    comp > 0.0 && lin > 0.0
                };
                let k_lin = l.stiffness + damping * gain;
                // In statics a body whose links are all open would float (no mass term): open
                // links keep a vanishing stiffness there, 1e-9 of the closed one.
                let (f_act, k_act) = if active {
                    (lin, k_lin)
                } else if mode == Mode::Static {
                    (
                        STATIC_OPEN_STIFFNESS * l.stiffness * comp,
                        STATIC_OPEN_STIFFNESS * l.stiffness,
                    )
                } else {
                    (0.0, 0.0)
                };
                let (f_base, k_base) = if self.base_closed[li] {
                    (lin, k_lin)
                } else {
                    (0.0, 0.0)
                };
                let corr = f_act - f_base;
                let tan = k_act - k_base;
                for a in 0..l.len {
                    let ra = self.local_of[l.dofs[a]] as usize;
                    self.fs[ra] += l.coef[a] * corr;
                    if tan != 0.0 {
                        for b in 0..l.len {
                            let cb = self.local_of[l.dofs[b]] as usize;
                            self.ts[ra * s + cb] += tan * l.coef[a] * l.coef[b];
                        }
                    }
                }
            }
            // R = x − y + G f ; J = I + G T.
            self.rs.clear();
            for i in 0..s {
                let mut r = self.xs[i] - self.ys[i];
                let gi = &self.gs[i * s..(i + 1) * s];
                for (gij, fj) in gi.iter().zip(&self.fs) {
                    r += gij * fj;
                }
                self.rs.push(-r);
            }
            let jm = self.lu.matrix_mut(s);
            for i in 0..s {
                for j in 0..s {
                    let mut v = if i == j { 1.0 } else { 0.0 };
                    for k in 0..s {
                        v += self.gs[i * s + k] * self.ts[k * s + j];
                    }
                    jm[i * s + j] = v;
                }
            }
            if !self.lu.solve(s, &mut self.rs) {
                return Err("singular Newton matrix".into());
            }
            // Contact points entering and leaving the patch make the forces piecewise smooth:
            // Newton can cycle between two point sets. When an update does not halve the
            // previous one, relax it.
            let mut norm = 0.0f64;
            for r in &self.rs[..s] {
                norm = norm.max(r.abs());
            }
            if !norm.is_finite() {
                return Err("the Newton update is not finite".into());
            }
            let relax = if it > 4 && norm > 0.5 * last_norm {
                0.5
            } else {
                1.0
            };
            for i in 0..s {
                self.xs[i] += relax * self.rs[i];
            }
            if norm < self.tol {
                return Ok(it);
            }
            last_norm = norm;
        }
        if last_norm < LOOSE_TOLERANCE_FACTOR * self.tol {
            self.stats.loose_steps += 1;
            return Ok(self.max_iter);
        }
        Err(format!(
            "Newton did not converge in {} iterations (last update {:.3e} m)",
            self.max_iter, last_norm
        ))
    }

    /// Recovers the full state u_new = y − A⁻¹ S f and checks the links outside S.
    /// Returns true when every link outside S agrees with the base state.
    #[inline(always)]
    fn recover_and_check(&mut self, mode: Mode) -> bool {
        self.u_new.copy_from_slice(&self.y);
        for (i, &d) in self.s_dofs.iter().enumerate() {
            let f = self.fs[i];
            if f != 0.0 {
                let (lo, col) = self.cache.col_support(d);
                for (u, c) in self.u_new[lo..].iter_mut().zip(col) {
                    *u -= f * c;
                }
            }
        }
        for (i, &d) in self.s_dofs.iter().enumerate() {
            self.u_new[d] = self.xs[i];
        }
        let mut consistent = true;
        for (li, l) in self.model.one_sided.iter().enumerate() {
            if self.local_in_s(li) {
                continue;
            }
            let comp = l.compression(&self.u_new);
            let mut rate = 0.0;
            if mode == Mode::Dynamic {
                for j in 0..l.len {
                    let d = l.dofs[j];
                    rate += l.coef[j]
                        * self
                            .nm
                            .update(self.u[d], self.v[d], self.a[d], self.u_new[d])
                            .0;
                }
            }
            let damping = if mode == Mode::Dynamic {
                l.damping
            } else {
                0.0
            };
            let active = comp > 0.0 && l.stiffness * comp + damping * rate > 0.0;
            if active != self.base_closed[li] {
                self.s_links.push(li);
                self.link_since[li] = self.step_index;
                consistent = false;
            }
        }
        consistent
    }

    fn local_in_s(&self, li: usize) -> bool {
        self.s_links.contains(&li)
    }

    #[inline(always)]
    fn load_set_state(&mut self, mode: Mode) {
        let s = self.s_dofs.len();
        self.us.clear();
        self.vhs.clear();
        self.ys.clear();
        for i in 0..s {
            let d = self.s_dofs[i];
            self.us.push(self.u[d]);
            self.vhs.push(if mode == Mode::Dynamic {
                self.nm.velocity_history(self.v[d], self.a[d])
            } else {
                0.0
            });
            self.ys.push(self.y[d]);
        }
    }

    /// Static equilibrium under gravity and the wheel loads, by Newton with an active set.
    fn solve_static(&mut self) -> Result<(), RunError> {
        self.rebuild(Mode::Static)?;
        self.y.clone_from(&self.ext_load);
        self.fac.solve_in_place(&mut self.y);
        let delta0 = (self.model.static_wheel_load / self.contacts[0].hertz()).powf(2.0 / 3.0);
        // Initial guess: the rail under gravity, each wheel pressed in by the Hertz approach.
        self.u.clone_from(&self.y);
        for c in 0..self.model.wheels.len() {
            let w = &self.model.wheels[c];
            let x = self.wheel_position_at(0.0) + w.offset;
            let (w_rail, _) = self.model.rail_deflection(&self.y, x);
            let (rz, _) = self.model.rail_top.eval(x);
            let (dev, _) = w.tread.deviation(0.0);
            self.u[w.dof] = w_rail + rz + dev - delta0;
        }
        let mut passes = 0;
        loop {
            passes += 1;
            for c in 0..self.contacts.len() {
                let reach = self.reach_at(c, 0.0, &self.u);
                self.prepare_contact(c, 0.0, reach, 2.0 * delta0 + 1e-3);
                let v = self.contacts[c].static_approach_velocity();
                self.contacts[c].set_approach(v);
            }
            self.build_set(Mode::Static);
            self.load_set_state(Mode::Static);
            self.xs.clear();
            for &d in &self.s_dofs {
                self.xs.push(self.u[d]);
            }
            self.newton(Mode::Static).map_err(|e| RunError::Diverged {
                time: 0.0,
                step: 0,
                state: format!("static equilibrium failed: {e}"),
                hint: "check the wheel load, the support stiffnesses and the gaps".into(),
            })?;
            let ok = self.recover_and_check(Mode::Static);
            self.u.clone_from(&self.u_new);
            let covered = (0..self.contacts.len())
                .all(|c| self.contacts[c].covers(self.reach_at(c, 0.0, &self.u)));
            if ok && covered {
                break;
            }
            if passes > 50 {
                return Err(RunError::Diverged {
                    time: 0.0,
                    step: 0,
                    state: "the support states of the static equilibrium do not settle".into(),
                    hint: "check the sleeper gaps".into(),
                });
            }
        }
        self.v.fill(0.0);
        self.a.fill(0.0);
        // Base state of the dynamics = the static support states.
        for &li in &self.s_links.clone() {
            let l = &self.model.one_sided[li];
            let comp = l.compression(&self.u);
            self.base_closed[li] = l.banded && comp > 0.0;
        }
        for (li, l) in self.model.one_sided.iter().enumerate() {
            if !l.banded {
                self.base_closed[li] = false;
            }
        }
        self.s_links.retain(|&li| {
            let l = &self.model.one_sided[li];
            (l.compression(&self.u) > 0.0) != self.base_closed[li]
        });
        self.rebuild(Mode::Dynamic)?;
        for i in 0..self.model.n {
            self.store_history(i);
        }
        for c in 0..self.contacts.len() {
            let v = self.contacts[c].static_approach_velocity();
            self.contacts[c].set_approach(v);
            self.had_contact[c] = self.contacts[c].total_force() > 0.0;
            self.wheel_forces[c] = self.contacts[c].total_force();
        }
        self.fill_support_forces();
        self.static_pad_forces.copy_from_slice(&self.pad_forces);
        Ok(())
    }

    #[inline(always)]
    fn fill_support_forces(&mut self) {
        for j in 0..self.model.sleepers.len() {
            self.pad_forces[j] = self.model.pad_force(j, &self.u, &self.v);
            self.ballast_forces[j] = self.model.ballast_force(j, &self.u, &self.v);
        }
    }

    /// Advances one time step (moving a travelling window on first when the wheels have
    /// passed its centre).
    pub fn advance(&mut self) -> Result<(), RunError> {
        self.travel()?;
        self.predict();
        self.correct()
    }

    /// The step's linear predictor y = A⁻¹ (f + M p + C q), the part of a step that cases in
    /// lockstep share ([`crate::lockstep`]).
    #[inline]
    pub(crate) fn predict(&mut self) {
        self.fac
            .solve_product(&self.mc, &self.history, &self.ext_load, &mut self.y);
    }

    /// The rest of the step once `y` holds the predictor: contact, condensed Newton, supports,
    /// recovery and the Newmark update (each case's own).
    pub(crate) fn correct(&mut self) -> Result<(), RunError> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { self.correct_avx2() };
        }
        self.correct_body()
    }

    /// The step compiled for AVX2 (wider element-wise loops, rounding instructions instead of
    /// library calls). The arithmetic is the same operation by operation: no contraction into
    /// fused multiply–adds happens without an explicit `mul_add`, so both builds give the same
    /// results.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA (checked by the caller).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn correct_avx2(&mut self) -> Result<(), RunError> {
        self.correct_body()
    }

    /// The parts of the predictor of cases in lockstep: the factor, the right-hand side's pair
    /// band and load (which [`Simulation::shares_predictor`] compares), and this case's history.
    pub(crate) fn predictor_parts(&self) -> (&BandLdlt, &PairBand, &[f64], &[f64]) {
        (&self.fac, &self.mc, &self.ext_load, &self.history)
    }

    /// The predictor's output vector, lent to a lockstep sweep (returned by `return_predictor`).
    pub(crate) fn lend_predictor(&mut self) -> Vec<f64> {
        std::mem::take(&mut self.y)
    }

    pub(crate) fn return_predictor(&mut self, y: Vec<f64>) {
        debug_assert_eq!(y.len(), self.model.n);
        self.y = y;
    }

    /// Whether `other` makes the bits of this case's predictor from the same history: the same
    /// factor, pair band and load, compared bit for bit (same track, time step and support
    /// base state).
    pub(crate) fn shares_predictor(&self, other: &Simulation) -> bool {
        self.model.n == other.model.n
            && self.fac.same_bits(&other.fac)
            && self.mc.same_bits(&other.mc)
            && crate::band::same_bits(&self.ext_load, &other.ext_load)
    }

    pub(crate) fn count_lockstep_step(&mut self) {
        self.stats.lockstep_steps += 1;
    }

    /// Counts the factorisations: changes whenever the predictor's operator may have changed.
    pub(crate) fn operator_generation(&self) -> usize {
        self.stats.refactorisations
    }

    #[inline(always)]
    fn correct_body(&mut self) -> Result<(), RunError> {
        let t1 = self.time + self.nm.dt;
        let n = self.model.n;
        let mut safety = 5e-5 + 5.0 * self.nm.dt;
        for c in 0..self.contacts.len() {
            self.contacts[c].begin_step(self.had_contact[c]);
            let reach = self.reach_at(c, t1, &self.u);
            self.prepare_contact(c, t1, reach, safety);
        }
        let mut passes = 0;
        let iterations;
        loop {
            passes += 1;
            self.stats.active_set_passes += 1;
            self.build_set(Mode::Dynamic);
            self.load_set_state(Mode::Dynamic);
            self.xs.clear();
            for &d in &self.s_dofs {
                let dt = self.nm.dt;
                self.xs
                    .push(self.u[d] + dt * self.v[d] + 0.5 * dt * dt * self.a[d]);
            }
            let it = match self.newton(Mode::Dynamic) {
                Ok(it) => it,
                Err(e) => return Err(self.diverged(t1, &e)),
            };
            let consistent = self.recover_and_check(Mode::Dynamic);
            let mut covered = true;
            for c in 0..self.contacts.len() {
                let new_reach = self.reach_at(c, t1, &self.u_new);
                if !self.contacts[c].covers(new_reach) {
                    // Widen the candidate range of this wheel and redo the step.
                    covered = false;
                    safety *= 4.0;
                    let reach = self.reach_at(c, t1, &self.u);
                    self.prepare_contact(c, t1, reach, safety.max(new_reach - reach + safety));
                }
            }
            if consistent && covered {
                iterations = it;
                break;
            }
            if passes > 20 {
                return Err(self.diverged(
                    t1,
                    "the contact and support states do not settle within the step",
                ));
            }
        }
        // Velocities, accelerations and the next step's history (p, q) as `PairBand::slot`
        // lays them out, in one pass.
        let check = self.nm.accept(
            &self.u[..n],
            &self.u_new[..n],
            &mut self.v[..n],
            &mut self.a[..n],
            &mut self.history[..2 * n],
        );
        std::mem::swap(&mut self.u, &mut self.u_new);
        self.time = t1;
        self.step_index += 1;
        for c in 0..self.contacts.len() {
            let f = self.contacts[c].total_force();
            self.had_contact[c] = f > 0.0;
            self.wheel_forces[c] = f;
        }
        self.last_iterations = iterations;
        self.stats.steps += 1;
        self.stats.newton_iterations += iterations;
        self.stats.max_newton_iterations = self.stats.max_newton_iterations.max(iterations);
        if !check.is_finite() {
            return Err(self.diverged(t1, "the state is not finite"));
        }
        let max_pen = self.max_penetration();
        if max_pen > 0.01 {
            return Err(self.diverged(
                t1,
                &format!("runaway penetration of {:.2} mm", max_pen * 1e3),
            ));
        }
        self.fill_support_forces();
        self.settle_links()?;
        Ok(())
    }

    /// Largest elastic rail deflection under the contact window at time t, minus z1: the
    /// maximum of each element's deflection polynomial over its part under the window (the
    /// model's own interpolation, so the bound is exact).
    #[inline(always)]
    fn reach_at(&self, c: usize, t: f64, u: &[f64]) -> f64 {
        let m = &self.model;
        let x = self.wheel_position_at(t) + m.wheels[c].offset - m.rail_origin;
        let patch = &self.contacts[c];
        let half = 0.5 * (patch.points() - 1) as f64 * patch.spacing();
        let le = m.element_length;
        let n0 = (((x - half) / le).floor().max(0.0) as usize).min(m.rail_nodes() - 1);
        let n1 = (((x + half) / le).ceil().max(0.0) as usize).min(m.rail_nodes() - 1);
        // Each element's maximum over its part under the window, [x − half, x + half] (the
        // whole element inside it).
        let (a, b) = ((x - half) / le, (x + half) / le);
        let mut wmax = if n1 > n0 {
            f64::NEG_INFINITY
        } else {
            u[m.rail_w[n0]]
        };
        for e in n0..n1 {
            let q = [
                u[m.rail_w[e]],
                u[m.rail_theta[e]],
                u[m.rail_w[e + 1]],
                u[m.rail_theta[e + 1]],
            ];
            let lo = (a - e as f64).clamp(0.0, 1.0);
            let hi = (b - e as f64).clamp(lo, 1.0);
            wmax = wmax.max(crate::rail::element_maximum_within(&self.shape, &q, lo, hi));
        }
        wmax - u[m.wheels[c].dof]
    }

    #[inline(always)]
    fn max_penetration(&self) -> f64 {
        self.contacts
            .iter()
            .map(|c| c.max_penetration())
            .fold(0.0, f64::max)
    }

    /// Drops links that agree with the base state again; refactorises when many differ.
    fn settle_links(&mut self) -> Result<(), RunError> {
        let m = &self.model;
        let (u, v) = (&self.u, &self.v);
        let base = &self.base_closed;
        self.s_links.retain(|&li| {
            let l = &m.one_sided[li];
            let comp = l.compression(u);
            let active = comp > 0.0 && l.stiffness * comp + l.damping * l.rate(v) > 0.0;
            active != base[li]
        });
        let banded_changes = self
            .s_links
            .iter()
            .filter(|&&li| m.one_sided[li].banded)
            .count();
        // A link that keeps its new state for long would enlarge every later step: take the
        // current states as the new base then, as when many links have changed.
        let oldest = self
            .s_links
            .iter()
            .filter(|&&li| m.one_sided[li].banded)
            .map(|&li| self.link_since[li])
            .min()
            .unwrap_or(self.step_index);
        if banded_changes > REBASE_LINKS || self.step_index - oldest > REBASE_AGE_STEPS {
            for k in 0..self.s_links.len() {
                let li = self.s_links[k];
                if self.model.one_sided[li].banded {
                    self.base_closed[li] = !self.base_closed[li];
                }
            }
            self.s_links.retain(|&li| !self.model.one_sided[li].banded);
            self.rebuild(Mode::Dynamic)?;
        }
        Ok(())
    }

    fn diverged(&self, t: f64, what: &str) -> RunError {
        let m = &self.model;
        RunError::Diverged {
            time: t,
            step: self.step_index + 1,
            state: format!(
                "{what}; wheel at x = {:.4} m, z1 = {:.4e} m, contact force {:.1} kN before the step",
                self.wheel_position_at(t),
                self.u[m.wheels[0].dof],
                self.contacts[0].total_force() / 1e3
            ),
            hint: "reduce simulation.time_step, check the defect sizes and stiffnesses, or raise \
                   simulation.max_newton_iterations"
                .into(),
        }
    }

    /// The current step as observers see it.
    pub fn view(&self) -> Step<'_> {
        let m = &self.model;
        let r = m.vehicle.reported;
        let pick = |v: &[f64]| r.map(|d| d.map_or(0.0, |d| v[m.vehicle_dofs[d]]));
        Step {
            index: self.step_index,
            time: self.time,
            wheel_position: self.wheel_position(),
            contact_force: self.wheel_forces[0],
            wheel_forces: &self.wheel_forces,
            vehicle_displacement: pick(&self.u),
            vehicle_velocity: pick(&self.v),
            vehicle_acceleration: pick(&self.a),
            pad_forces: &self.pad_forces,
            ballast_forces: &self.ballast_forces,
            first_sleeper: m.first_sleeper,
            static_pad_forces: &self.static_pad_forces,
            newton_iterations: self.last_iterations,
            model: m,
            u: &self.u,
            v: &self.v,
            contacts: &self.contacts,
        }
    }

    /// Runs `steps` steps, handing each (and the static state first) to the observer.
    /// Returns the number of steps run (fewer when the observer stopped the run).
    pub fn run(&mut self, steps: usize, observer: &mut dyn Observer) -> Result<usize, RunError> {
        if self.step_index == 0 && observer.observe(&self.view()) == Flow::Stop {
            return Ok(0);
        }
        for i in 0..steps {
            self.advance()?;
            if observer.observe(&self.view()) == Flow::Stop {
                return Ok(i + 1);
            }
        }
        Ok(steps)
    }

    /// Total mechanical energy (kinetic + elastic + gravity + contact), J. With all damping off
    /// and the wheel at rest it is conserved.
    pub fn energy(&self) -> f64 {
        let m = &self.model;
        let kinetic = 0.5 * m.mass.quad(&self.v);
        let elastic_linear = 0.5 * self.model.stiffness.quad(&self.u);
        let mut work_load = 0.0;
        for (f, u) in m.load.iter().zip(&self.u) {
            work_load += f * u;
        }
        let mut links = 0.0;
        for l in &m.one_sided {
            let c = l.compression(&self.u);
            if !l.one_sided || c > 0.0 {
                links += 0.5 * l.stiffness * c * c;
            }
        }
        let contact: f64 = self.contacts.iter().map(|c| c.potential_energy()).sum();
        kinetic + elastic_linear - work_load + links + contact
    }
}
