//! Assembly of the Vehicle–Track system (MODEL.md §1–§3, §7): DOF numbering along the track,
//! the constant mass, damping and stiffness bands, the gravity load, and the support links.
//!
//! Numbering: for each rail node in x order its deflection w and slope θ, followed, at a
//! sleeper node, by sleeper, ballast, sub-ballast and soil; the vehicle DOFs come last
//! (they couple to the rail only through the contact, which the solver condenses). The
//! half-bandwidth is then 7 whatever the track length.
//!
//! This module holds the assembled model and what can be asked of it; its `build` module is the one
//! place where a validated configuration is mapped to physics objects.

mod build;

pub(crate) use build::Span;
pub use build::{solver_settings, BuildError};

/// Time step and Newton controls (MODEL.md §7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSettings {
    /// Newmark time step, s.
    pub time_step: f64,
    /// Newton stops when the largest displacement update is below this, m.
    pub newton_tolerance: f64,
    /// Newton iterations per step before the step is declared diverged.
    pub max_newton_iterations: usize,
}

use crate::band::{BandLdlt, SymBand};
use crate::contact::{ContactLaw, Friction};
use crate::rail::{self, RailSection};
use crate::tread::Tread;
use crate::unevenness::{HermiteProfile, RailTop};
use crate::vehicle::VehicleLayout;

/// Which physical connection a link is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkKind {
    /// Rail pad at sleeper i (rail ↔ sleeper).
    Pad(usize),
    /// Rail clips of the fastening at sleeper i (rail ↔ sleeper).
    Clip(usize),
    /// Sleeper i on the ballast.
    Ballast(usize),
    /// Ballast ↔ sub-ballast, sub-ballast ↔ soil, soil ↔ base at sleeper i.
    Subgrade(usize),
    /// Rail ↔ roadbed at the middle of bay i.
    Midspan(usize),
    /// Vehicle suspension between masses (i, i+1).
    Suspension(usize),
    /// End condition holding a rail end at its settled level.
    End,
}

/// A spring–dashpot whose compression is a linear function of up to three DOFs:
/// u = Σ c_j q_j − offset; force k u + c u̇ (one-sided: max(0, ·) for u > 0, else 0).
#[derive(Clone, Debug)]
pub struct Link {
    pub kind: LinkKind,
    pub dofs: [usize; 3],
    pub coef: [f64; 3],
    pub len: usize,
    pub stiffness: f64,
    pub damping: f64,
    pub offset: f64,
    pub one_sided: bool,
    /// Whether the link may be part of the banded matrix (false for long-range couplings).
    pub banded: bool,
}

impl Link {
    /// A two-sided spring–dashpot with compression Σ coef·q over `terms` (≤ 3 DOFs), no offset.
    pub fn spring(kind: LinkKind, terms: &[(usize, f64)], stiffness: f64, damping: f64) -> Link {
        let mut dofs = [0; 3];
        let mut coef = [0.0; 3];
        for (k, &(d, c)) in terms.iter().enumerate() {
            dofs[k] = d;
            coef[k] = c;
        }
        Link {
            kind,
            dofs,
            coef,
            len: terms.len(),
            stiffness,
            damping,
            offset: 0.0,
            one_sided: false,
            banded: true,
        }
    }

    #[inline]
    pub fn compression(&self, q: &[f64]) -> f64 {
        let mut s = -self.offset;
        for j in 0..self.len {
            s += self.coef[j] * q[self.dofs[j]];
        }
        s
    }

    #[inline]
    pub fn rate(&self, v: &[f64]) -> f64 {
        let mut s = 0.0;
        for j in 0..self.len {
            s += self.coef[j] * v[self.dofs[j]];
        }
        s
    }

    /// The force the link carries (compression positive).
    #[inline]
    pub fn force(&self, u: f64, du: f64) -> f64 {
        let f = self.stiffness * u + self.damping * du;
        if self.one_sided {
            if u > 0.0 {
                f.max(0.0)
            } else {
                0.0
            }
        } else {
            f
        }
    }

    pub(crate) fn assemble(&self, k: &mut SymBand, c: &mut SymBand, load: &mut [f64]) {
        for a in 0..self.len {
            load[self.dofs[a]] += self.stiffness * self.offset * self.coef[a];
            for b in 0..self.len {
                // Each unordered pair once: SymBand::add fills both triangles.
                if a == b || self.dofs[a] < self.dofs[b] {
                    let w = self.coef[a] * self.coef[b];
                    k.add(self.dofs[a], self.dofs[b], self.stiffness * w);
                    c.add(self.dofs[a], self.dofs[b], self.damping * w);
                }
            }
        }
    }
}

/// DOF numbers of one sleeper's support chain.
#[derive(Clone, Copy, Debug)]
pub struct SleeperDofs {
    pub sleeper: usize,
    pub ballast: usize,
    pub subballast: usize,
    pub soil: usize,
}

/// The assembled model: everything that does not change during a run.
#[derive(Clone, Debug)]
pub struct Model {
    pub n: usize,
    pub half_bandwidth: usize,
    pub element_length: f64,
    /// Timoshenko shear parameter φ of the rail elements (0: Euler–Bernoulli).
    pub shear_parameter: f64,
    pub elements_per_bay: usize,
    pub sleeper_spacing: f64,
    /// x of the model's first rail node along the track (0 without a travelling window).
    pub rail_origin: f64,
    /// Track sleeper number of the model's sleeper 0, and the sleepers of the whole track.
    pub first_sleeper: usize,
    pub total_sleepers: usize,
    /// Whether the model is a travelling window of the track ([`crate::window`]).
    pub travelling: bool,
    /// Deflection and slope DOF of each rail node.
    pub rail_w: Vec<usize>,
    pub rail_theta: Vec<usize>,
    pub sleepers: Vec<SleeperDofs>,
    /// x of each sleeper (along the track).
    pub sleeper_x: Vec<f64>,
    /// Global DOF of each vehicle DOF (local numbering of `vehicle`).
    pub vehicle_dofs: Vec<usize>,
    pub vehicle: VehicleLayout,
    /// The wheels on this rail, leading first.
    pub wheels: Vec<RailWheel>,
    pub mass: SymBand,
    /// Damping and stiffness of everything except the one-sided links.
    pub damping: SymBand,
    pub stiffness: SymBand,
    /// Constant load: gravity, offsets of two-sided links, imperfection load −K_G q0.
    pub load: Vec<f64>,
    /// Vector of nodal initial deformation q0 (w0, w0') on the rail DOFs.
    pub initial_shape: Vec<f64>,
    /// One-sided links (handled by the solver's active set) ...
    pub one_sided: Vec<Link>,
    /// ... and the two-sided ones (already in `stiffness`/`damping`), kept for force outputs.
    pub two_sided: Vec<Link>,
    /// For each sleeper: the pad link and the sleeper–ballast link, as (one_sided?, index).
    pub pad_link: Vec<(bool, usize)>,
    pub ballast_link: Vec<(bool, usize)>,
    /// Index in `two_sided` of each sleeper's clip link, and the toe load, with a fastening.
    pub clip_link: Vec<Option<usize>>,
    pub clip_preload: f64,
    pub section: RailSection,
    pub axial_force: f64,
    pub gravity: f64,
    /// Rail-top geometry for the contact: unevenness plus the initial deformation w0.
    pub rail_top: RailTop,
    pub initial_deformation: Option<HermiteProfile>,
    pub speed: f64,
    pub angular_velocity: f64,
    /// Position of the leading wheel at t = 0.
    pub start_position: f64,
    /// Static load of each wheel, N.
    pub static_wheel_load: f64,
    pub track_length: f64,
    /// The contact patch of every wheel: law, window and its points.
    pub contact: ContactSetup,
    /// Longitudinal friction law (outputs only, MODEL.md §6).
    pub friction: Friction,
}

/// How each wheel's contact patch is set up (MODEL.md §6).
#[derive(Clone, Copy, Debug)]
pub struct ContactSetup {
    pub law: ContactLaw,
    /// Nominal rolling radius R_W0 of the wheels, m.
    pub nominal_radius: f64,
    /// Length of the contact window, m, and its number of points NP.
    pub window_length: f64,
    pub points: usize,
}

/// A wheel rolling on the rail: its contact-mass DOF, its distance behind the leading wheel and
/// its tread.
#[derive(Clone, Debug)]
pub struct RailWheel {
    pub dof: usize,
    pub offset: f64,
    pub tread: Tread,
}

impl Model {
    /// Pins (or clamps) the rail ends at the level the track settles to under its own weight:
    /// stiff springs whose rest position is that level (pinning at the unloaded level would
    /// lift the rail off the end pads).
    /// `sides`: which of the first and the last node to hold (both but for a travelling window
    /// whose other end is inside the track).
    fn hold_ends(&mut self, clamp: bool, sides: [bool; 2]) -> Result<(), BuildError> {
        let settled = self.track_settlement()?;
        let k_end = 1e4 * self.section.bending_stiffness() / self.element_length.powi(3);
        let last = self.rail_w.len() - 1;
        let held = |node: usize| sides[usize::from(node != 0)];
        let mut dofs: Vec<usize> = [0, last]
            .into_iter()
            .filter(|&n| held(n))
            .map(|n| self.rail_w[n])
            .collect();
        if clamp {
            dofs.extend(
                [0, last]
                    .into_iter()
                    .filter(|&n| held(n))
                    .map(|n| self.rail_theta[n]),
            );
        }
        for d in dofs {
            let mut l = Link::spring(LinkKind::End, &[(d, -1.0)], k_end, 0.0);
            l.offset = -settled[d];
            l.assemble(&mut self.stiffness, &mut self.damping, &mut self.load);
            self.two_sided.push(l);
        }
        Ok(())
    }

    /// Static displacement of the track alone under gravity (no wheel), every one-sided link
    /// closed (used for the end conditions; gravity closes the default zero gaps).
    pub fn track_settlement(&self) -> Result<Vec<f64>, BuildError> {
        let mut k = self.stiffness.clone();
        for l in self.one_sided.iter().filter(|l| l.banded) {
            let mut c = SymBand::zeros(self.n, self.half_bandwidth);
            let mut scratch = vec![0.0; self.n];
            l.assemble(&mut k, &mut c, &mut scratch);
        }
        let mut f = self.load.clone();
        for l in self.one_sided.iter().filter(|l| l.banded) {
            for a in 0..l.len {
                f[l.dofs[a]] += l.stiffness * l.offset * l.coef[a];
            }
        }
        for &d in &self.vehicle_dofs {
            let kd = k.get(d, d);
            k.add(d, d, 1.0 - kd);
            for &e in &self.vehicle_dofs {
                if e != d && d.abs_diff(e) <= self.half_bandwidth && d < e {
                    let v = k.get(d, e);
                    k.add(d, e, -v);
                }
            }
            f[d] = 0.0;
        }
        let fac = BandLdlt::factor(&k).map_err(|e| BuildError {
            stage: "settling the track under its own weight",
            detail: format!("the track stiffness is not positive definite (pivot {:.3e} at DOF {})", e.pivot, e.row),
            hint: "the rail may be compressed beyond buckling (rail.temperature_change), or a support stiffness is too small against the others".into(),
        })?;
        fac.solve_in_place(&mut f);
        Ok(f)
    }

    /// What a DOF is, and the configuration fields most likely behind a singular matrix there
    /// (for messages of failures before or during the run).
    pub fn describe_dof(&self, dof: usize) -> (String, &'static str) {
        if let Some(k) = self.vehicle_dofs.iter().position(|&d| d == dof) {
            let name = self.vehicle.names.get(k).copied().unwrap_or("vehicle");
            return (
                format!("vehicle DOF {name}"),
                "vehicle.k12, vehicle.k23, vehicle.k34 (a suspension too soft against the rest) or the vehicle masses",
            );
        }
        if let Some(i) = self.rail_w.iter().position(|&d| d == dof) {
            return (
                format!(
                    "rail deflection at x = {:.3} m",
                    self.rail_origin + i as f64 * self.element_length
                ),
                "rail.temperature_change (compressed beyond buckling), rail.section, or track.pad_stiffness",
            );
        }
        if let Some(i) = self.rail_theta.iter().position(|&d| d == dof) {
            return (
                format!(
                    "rail slope at x = {:.3} m",
                    self.rail_origin + i as f64 * self.element_length
                ),
                "rail.temperature_change (compressed beyond buckling) or rail.section",
            );
        }
        for (j, s) in self.sleepers.iter().enumerate() {
            let part = if dof == s.sleeper {
                "sleeper"
            } else if dof == s.ballast {
                "ballast mass"
            } else if dof == s.subballast {
                "sub-ballast mass"
            } else if dof == s.soil {
                "soil mass"
            } else {
                continue;
            };
            return (
                format!("{part} of sleeper {j}"),
                "the track stiffnesses (track.*_stiffness) or masses of that layer, or track.sleeper_overrides",
            );
        }
        (format!("DOF {dof}"), "the stiffnesses of the model")
    }

    /// x along the track of track sleeper j (the formula of the model's own `sleeper_x`).
    pub fn sleeper_position(&self, j: usize) -> f64 {
        (j * self.elements_per_bay) as f64 * self.element_length
    }

    pub fn rail_nodes(&self) -> usize {
        self.rail_w.len()
    }

    pub fn elements(&self) -> usize {
        self.rail_w.len() - 1
    }

    /// Rail deflection (elastic, without w0) and slope at x from the nodal vector q.
    pub fn rail_deflection(&self, q: &[f64], x: f64) -> (f64, f64) {
        let x = x - self.rail_origin;
        let le = self.element_length;
        let e = ((x / le).floor().max(0.0) as usize).min(self.elements() - 1);
        let xi = (x - e as f64 * le) / le;
        let (nn, dn) = rail::timoshenko_n_dn(xi, le, 1.0 / le, self.shear_parameter);
        let d = [
            self.rail_w[e],
            self.rail_theta[e],
            self.rail_w[e + 1],
            self.rail_theta[e + 1],
        ];
        let mut w = 0.0;
        let mut s = 0.0;
        for j in 0..4 {
            w += nn[j] * q[d[j]];
            s += dn[j] * q[d[j]];
        }
        (w, s)
    }

    /// Force from the rail into sleeper j through its rail seat (compression positive): the
    /// pad force, less the clips' pull (toe load and clip spring) where there is a fastening.
    pub fn pad_force(&self, j: usize, u: &[f64], v: &[f64]) -> f64 {
        let mut f = self.pad_only_force(j, u, v);
        if let Some(i) = self.clip_link[j] {
            let l = &self.two_sided[i];
            f += l.force(l.compression(u), l.rate(v)) - self.clip_preload;
        }
        f
    }

    /// Force in the pad of sleeper j alone (zero when the rail has lifted off it).
    pub fn pad_only_force(&self, j: usize, u: &[f64], v: &[f64]) -> f64 {
        let (one, i) = self.pad_link[j];
        let l = if one {
            &self.one_sided[i]
        } else {
            &self.two_sided[i]
        };
        l.force(l.compression(u), l.rate(v))
    }

    /// Force from sleeper j into the ballast.
    pub fn ballast_force(&self, j: usize, u: &[f64], v: &[f64]) -> f64 {
        let (one, i) = self.ballast_link[j];
        let l = if one {
            &self.one_sided[i]
        } else {
            &self.two_sided[i]
        };
        l.force(l.compression(u), l.rate(v))
    }
}

/// Adds the vehicle's masses, constant loads and suspensions (MODEL.md §1).
fn add_vehicle(
    layout: &VehicleLayout,
    vehicle_dofs: &[usize],
    mass: &mut SymBand,
    load: &mut [f64],
    two_sided: &mut Vec<Link>,
) {
    for (i, &m) in layout.inertia.iter().enumerate() {
        mass.add(vehicle_dofs[i], vehicle_dofs[i], m);
        load[vehicle_dofs[i]] += layout.load[i];
    }
    for (i, sp) in layout.suspensions.iter().enumerate() {
        let mut terms = [(0, 0.0); 3];
        for (k, (&d, &c)) in sp.dofs.iter().zip(&sp.coef).enumerate() {
            terms[k] = (vehicle_dofs[d], c);
        }
        two_sided.push(Link::spring(
            LinkKind::Suspension(i),
            &terms[..sp.dofs.len()],
            sp.stiffness,
            sp.damping,
        ));
    }
}
