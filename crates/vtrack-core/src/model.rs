//! Assembly of the Vehicle–Track system (MODEL.md §1–§3, §7): DOF numbering along the track,
//! the constant mass, damping and stiffness bands, the gravity load, and the support links.
//!
//! Numbering: for each rail node in x order its deflection w and slope θ, followed, at a
//! sleeper node, by sleeper, ballast, sub-ballast and soil; the vehicle DOFs come last
//! (they couple to the rail only through the contact, which the solver condenses). The
//! half-bandwidth is then 7 whatever the track length.

use crate::band::{BandLdlt, SymBand};
use crate::config::TrackModel;
use crate::config::{
    BeamTheory, Config, PadLaw, RailDefect, RailEnds, TreadAbscissa, TreadRepresentation,
    WheelDefect,
};
use crate::rail::{self, RailSection};
use crate::tread::{Defect, MeasuredTread, Representation, Tread};
use crate::unevenness::{CosineDip, HermiteProfile, RailTop, RampStep};
use crate::vehicle::VehicleLayout;

/// Stiffness of the ties of a point track, N/m.
const POINT_TRACK_TIE: f64 = 1e14;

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
    /// Deflection and slope DOF of each rail node.
    pub rail_w: Vec<usize>,
    pub rail_theta: Vec<usize>,
    pub sleepers: Vec<SleeperDofs>,
    /// x of each sleeper.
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
    /// Builds the model of a validated configuration.
    pub fn build(cfg: &Config) -> Model {
        if matches!(cfg.track.model, TrackModel::Rigid | TrackModel::Lumped) {
            return Self::build_point_track(cfg);
        }
        let t = &cfg.track;
        let sec = cfg.rail.section();
        let ne_bay = cfg.rail.elements_per_bay;
        let a = t.sleeper_spacing;
        let le = a / ne_bay as f64;
        let n_el = t.bays * ne_bay;
        let n_nodes = n_el + 1;
        let g = cfg.simulation.gravity;

        // Numbering.
        let mut next = 0usize;
        let mut rail_w = Vec::with_capacity(n_nodes);
        let mut rail_theta = Vec::with_capacity(n_nodes);
        let mut sleepers = Vec::with_capacity(t.bays + 1);
        // A Winkler track is the rail alone on its foundation: no sleeper blocks.
        let winkler = t.model == TrackModel::Winkler;
        for i in 0..n_nodes {
            rail_w.push(next);
            rail_theta.push(next + 1);
            next += 2;
            if i % ne_bay == 0 && !winkler {
                sleepers.push(SleeperDofs {
                    sleeper: next,
                    ballast: next + 1,
                    subballast: next + 2,
                    soil: next + 3,
                });
                next += 4;
            }
        }
        let layout = VehicleLayout::from_config(cfg);
        let vehicle_dofs: Vec<usize> = (next..next + layout.dofs()).collect();
        let n = next + layout.dofs();
        // w_i .. θ_{i+1} across a sleeper block; ballast shear couples ballast masses a whole
        // bay of rail DOFs apart.
        let hb = if t.ballast_shear.is_some() {
            2 * ne_bay + 4
        } else {
            2 + 4 + 1
        };

        let mut mass = SymBand::zeros(n, hb);
        let mut k_rail = SymBand::zeros(n, hb);
        let mut stiffness = SymBand::zeros(n, hb);
        let mut damping = SymBand::zeros(n, hb);
        let mut load = vec![0.0; n];

        // Rail elements.
        let axial = rail::thermal_axial_force(
            &sec,
            cfg.rail.thermal_expansion,
            cfg.rail.temperature_change,
        );
        let phi = match cfg.rail.beam {
            BeamTheory::EulerBernoulli => 0.0,
            BeamTheory::Timoshenko => rail::shear_parameter(&sec, cfg.rail.shear_coefficient, le),
        };
        let (me, ke) = if phi > 0.0 {
            let rho_i = sec.mass_per_length / sec.area * sec.inertia;
            (
                rail::timoshenko_mass(sec.mass_per_length, rho_i, le, phi),
                rail::timoshenko_stiffness(sec.bending_stiffness(), le, phi),
            )
        } else {
            (
                rail::element_mass(sec.mass_per_length, le),
                rail::element_stiffness(sec.bending_stiffness(), le),
            )
        };
        let kg = rail::element_geometric_stiffness(axial, le);
        let q = -sec.mass_per_length * g;
        let fe = [
            q * le / 2.0,
            q * le * le / 12.0,
            q * le / 2.0,
            -q * le * le / 12.0,
        ];
        // Continuous foundation: ∫ Nᵀ k N dx and ∫ Nᵀ c N dx, the consistent "mass" matrix of
        // the element with k (or c) in place of the mass per length.
        let (kf, cf) = if winkler {
            (
                rail::element_mass(t.winkler.stiffness, le),
                rail::element_mass(t.winkler.damping, le),
            )
        } else {
            ([[0.0; 4]; 4], [[0.0; 4]; 4])
        };
        for e in 0..n_el {
            let d = [rail_w[e], rail_theta[e], rail_w[e + 1], rail_theta[e + 1]];
            mass.add_element(&d, &me);
            k_rail.add_element(&d, &ke);
            stiffness.add_element(&d, &ke);
            stiffness.add_element(&d, &kg);
            if winkler {
                stiffness.add_element(&d, &kf);
                damping.add_element(&d, &cf);
            }
            for j in 0..4 {
                load[d[j]] += fe[j];
            }
        }
        let (alpha, beta) = rail::rayleigh_coefficients(
            cfg.rail.damping_ratio,
            cfg.rail.damping_f1,
            cfg.rail.damping_f2,
        );
        damping.add_scaled(alpha, &mass);
        damping.add_scaled(beta, &k_rail);

        // Initial deformation: nodal vector q0 and imperfection load −K_G q0.
        let w0 = (!cfg.rail.initial_deformation.is_empty())
            .then(|| HermiteProfile::new(&cfg.rail.initial_deformation));
        let mut initial_shape = vec![0.0; n];
        if let Some(p) = &w0 {
            for i in 0..n_nodes {
                let (w, dw) = p.eval(i as f64 * le);
                initial_shape[rail_w[i]] = w;
                initial_shape[rail_theta[i]] = dw;
            }
            let mut kg_band = SymBand::zeros(n, hb);
            for e in 0..n_el {
                let d = [rail_w[e], rail_theta[e], rail_w[e + 1], rail_theta[e + 1]];
                kg_band.add_element(&d, &kg);
            }
            let mut f = vec![0.0; n];
            kg_band.mul_into(&initial_shape, &mut f);
            for (l, fi) in load.iter_mut().zip(&f) {
                *l -= fi;
            }
        }

        // Supports.
        let mut one_sided = Vec::new();
        let mut two_sided = Vec::new();
        let mut pad_link = Vec::new();
        let mut ballast_link = Vec::new();
        let mut clip_link = Vec::new();
        let mut sleeper_x = Vec::new();
        for (j, sd) in sleepers.iter().enumerate() {
            let node = j * ne_bay;
            let x = node as f64 * le;
            sleeper_x.push(x);
            let ov = t.sleeper_overrides.iter().rfind(|o| o.index == j);
            let pad_gap = ov.map_or(0.0, |o| o.pad_gap);
            let ballast_gap = ov.map_or(0.0, |o| o.ballast_gap);
            let kp = ov.and_then(|o| o.pad_stiffness).unwrap_or(t.pad_stiffness);
            let kb = ov
                .and_then(|o| o.ballast_stiffness)
                .unwrap_or(t.ballast_stiffness);
            for (dof, m) in [
                (sd.sleeper, t.sleeper_mass),
                (sd.ballast, t.ballast_mass),
                (sd.subballast, t.subballast_mass),
                (sd.soil, t.soil_mass),
            ] {
                mass.add(dof, dof, m);
                load[dof] -= m * g;
            }
            // With clips the pad is one-sided and pre-compressed by P_c / k_p; the clip is a
            // two-sided spring, and the toe load a constant pair (rail down, sleeper up).
            let preload = t.fastening.as_ref().map_or(0.0, |f| f.clip_preload);
            let pad = Link {
                kind: LinkKind::Pad(j),
                dofs: [sd.sleeper, rail_w[node], 0],
                coef: [1.0, -1.0, 0.0],
                len: 2,
                stiffness: kp,
                damping: t.pad_damping,
                offset: pad_gap + initial_shape[rail_w[node]] - preload / kp,
                one_sided: t.pads == PadLaw::OneSided || pad_gap > 0.0 || t.fastening.is_some(),
                banded: true,
            };
            clip_link.push(t.fastening.as_ref().map(|_| two_sided.len()));
            if let Some(f) = &t.fastening {
                load[rail_w[node]] -= f.clip_preload;
                load[sd.sleeper] += f.clip_preload;
                let mut clip = Link::spring(
                    LinkKind::Clip(j),
                    &[(sd.sleeper, 1.0), (rail_w[node], -1.0)],
                    f.clip_stiffness,
                    0.0,
                );
                clip.offset = initial_shape[rail_w[node]];
                two_sided.push(clip);
            }
            let ballast = Link {
                kind: LinkKind::Ballast(j),
                dofs: [sd.ballast, sd.sleeper, 0],
                coef: [1.0, -1.0, 0.0],
                len: 2,
                stiffness: kb,
                damping: t.ballast_damping,
                offset: ballast_gap,
                one_sided: true,
                banded: true,
            };
            for (link, slot) in [(pad, &mut pad_link), (ballast, &mut ballast_link)] {
                if link.one_sided {
                    slot.push((true, one_sided.len()));
                    one_sided.push(link);
                } else {
                    slot.push((false, two_sided.len()));
                    two_sided.push(link);
                }
            }
            for (lo, hi, k, c) in [
                (
                    sd.subballast,
                    Some(sd.ballast),
                    t.subballast_stiffness,
                    t.subballast_damping,
                ),
                (
                    sd.soil,
                    Some(sd.subballast),
                    t.soil_stiffness,
                    t.soil_damping,
                ),
                (usize::MAX, Some(sd.soil), t.base_stiffness, t.base_damping),
            ] {
                let hi = hi.unwrap();
                let terms: &[(usize, f64)] = if lo == usize::MAX {
                    &[(hi, -1.0)]
                } else {
                    &[(lo, 1.0), (hi, -1.0)]
                };
                two_sided.push(Link::spring(LinkKind::Subgrade(j), terms, k, c));
            }
        }
        if let Some(bs) = &t.ballast_shear {
            for j in 0..t.bays {
                let terms = [(sleepers[j].ballast, 1.0), (sleepers[j + 1].ballast, -1.0)];
                two_sided.push(Link::spring(
                    LinkKind::Subgrade(j),
                    &terms,
                    bs.stiffness,
                    bs.damping,
                ));
            }
        }
        let mc = &t.midspan_contact;
        if mc.enabled && ne_bay >= 2 {
            for j in 0..t.bays {
                let node = j * ne_bay + ne_bay / 2;
                one_sided.push(Link {
                    kind: LinkKind::Midspan(j),
                    dofs: [sleepers[j].ballast, sleepers[j + 1].ballast, rail_w[node]],
                    coef: [0.5, 0.5, -1.0],
                    len: 3,
                    stiffness: mc.stiffness,
                    damping: mc.damping,
                    offset: mc.gap + initial_shape[rail_w[node]],
                    one_sided: true,
                    banded: false,
                });
            }
        }

        add_vehicle(&layout, &vehicle_dofs, &mut mass, &mut load, &mut two_sided);
        for l in &two_sided {
            l.assemble(&mut stiffness, &mut damping, &mut load);
        }

        let wheels = rail_wheels(cfg, &layout, &vehicle_dofs);
        let (rail_top_grid_points, dips, steps) = rail_geometry(cfg);
        let mut rail_top_grid = rail_top_grid_points;
        // The contact sees the rail top w0 + ΔZ; merge the two gridded shapes on the union of
        // their abscissae (both are Hermite interpolants, so sampling at the union is exact at
        // the nodes and close between them).
        if let Some(p) = &w0 {
            let mut xs: Vec<f64> = rail_top_grid
                .iter()
                .map(|p| p[0])
                .chain(cfg.rail.initial_deformation.iter().map(|p| p[0]))
                .collect();
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            let dz = (!rail_top_grid.is_empty()).then(|| HermiteProfile::new(&rail_top_grid));
            rail_top_grid = xs
                .iter()
                .map(|&x| [x, p.eval(x).0 + dz.as_ref().map_or(0.0, |d| d.eval(x).0)])
                .collect();
        }
        let rail_top = RailTop::with_steps(
            (!rail_top_grid.is_empty()).then(|| HermiteProfile::new(&rail_top_grid)),
            dips,
            steps,
        );

        let mut model = Model {
            n,
            half_bandwidth: hb,
            element_length: le,
            shear_parameter: phi,
            elements_per_bay: ne_bay,
            sleeper_spacing: a,
            rail_w,
            rail_theta,
            sleepers,
            sleeper_x,
            vehicle_dofs,
            static_wheel_load: layout.weight() / layout.wheels.len() as f64,
            vehicle: layout,
            wheels,
            mass,
            damping,
            stiffness,
            load,
            initial_shape,
            one_sided,
            two_sided,
            pad_link,
            ballast_link,
            clip_link,
            clip_preload: t.fastening.as_ref().map_or(0.0, |f| f.clip_preload),
            section: sec,
            axial_force: axial,
            gravity: g,
            rail_top,
            initial_deformation: w0,
            speed: cfg.vehicle.speed(),
            angular_velocity: cfg.vehicle.speed() / cfg.wheel.nominal_radius,
            start_position: cfg.start_position(),
            track_length: cfg.track_length(),
        };
        if cfg.rail.ends != RailEnds::Free {
            model.hold_ends(cfg.rail.ends == RailEnds::Clamped);
        }
        model
    }

    /// A track that is one point under the wheel (MODEL.md §3, benchmark papers): a single
    /// element over the whole rail whose two end deflections are tied together and whose
    /// slopes are held at zero, so that the deflection under every contact point is one DOF
    /// (N1 + N3 = 1). `rigid`: that DOF is held at zero; `lumped`: it is a mass on a spring and
    /// damper to ground. Stiff ties (1e14 N/m) leave nanometres under the largest impacts.
    fn build_point_track(cfg: &Config) -> Model {
        let layout = VehicleLayout::from_config(cfg);
        let vehicle_dofs: Vec<usize> = (4..4 + layout.dofs()).collect();
        let n = 4 + layout.dofs();
        let hb = 7;
        let g = cfg.simulation.gravity;
        let mut mass = SymBand::zeros(n, hb);
        let mut stiffness = SymBand::zeros(n, hb);
        let mut damping = SymBand::zeros(n, hb);
        let mut load = vec![0.0; n];
        let mut two_sided = Vec::new();
        let tie = |terms: &[(usize, f64)], k: f64, c: f64| Link::spring(LinkKind::End, terms, k, c);
        // w1 = w0, both slopes zero.
        two_sided.push(tie(&[(0, 1.0), (2, -1.0)], POINT_TRACK_TIE, 0.0));
        // Slopes act through N2·L and N4·L on the deflection: their ties scale with L².
        let k_slope = POINT_TRACK_TIE * cfg.track_length().powi(2);
        two_sided.push(tie(&[(1, 1.0)], k_slope, 0.0));
        two_sided.push(tie(&[(3, 1.0)], k_slope, 0.0));
        match cfg.track.model {
            TrackModel::Rigid => two_sided.push(tie(&[(0, -1.0)], POINT_TRACK_TIE, 0.0)),
            TrackModel::Lumped => {
                let l = &cfg.track.lumped;
                mass.add(0, 0, l.mass);
                load[0] -= l.mass * g;
                two_sided.push(tie(&[(0, -1.0)], l.stiffness, l.damping));
            }
            TrackModel::Discrete | TrackModel::Winkler => {
                unreachable!("FE rails are built by `build`")
            }
        }
        add_vehicle(&layout, &vehicle_dofs, &mut mass, &mut load, &mut two_sided);
        for l in &two_sided {
            l.assemble(&mut stiffness, &mut damping, &mut load);
        }
        let (grid, dips, steps) = rail_geometry(cfg);
        let rail_top = RailTop::with_steps(
            (!grid.is_empty()).then(|| HermiteProfile::new(&grid)),
            dips,
            steps,
        );
        let sec = cfg.rail.section();
        Model {
            n,
            half_bandwidth: hb,
            element_length: cfg.track_length(),
            shear_parameter: 0.0,
            elements_per_bay: 1,
            sleeper_spacing: cfg.track.sleeper_spacing,
            rail_w: vec![0, 2],
            rail_theta: vec![1, 3],
            sleepers: Vec::new(),
            sleeper_x: Vec::new(),
            wheels: rail_wheels(cfg, &layout, &vehicle_dofs),
            static_wheel_load: layout.weight() / layout.wheels.len() as f64,
            vehicle_dofs,
            vehicle: layout,
            mass,
            damping,
            stiffness,
            load,
            initial_shape: vec![0.0; n],
            one_sided: Vec::new(),
            two_sided,
            pad_link: Vec::new(),
            ballast_link: Vec::new(),
            clip_link: Vec::new(),
            clip_preload: 0.0,
            section: sec,
            axial_force: 0.0,
            gravity: g,
            rail_top,
            initial_deformation: None,
            speed: cfg.vehicle.speed(),
            angular_velocity: cfg.vehicle.speed() / cfg.wheel.nominal_radius,
            start_position: cfg.start_position(),
            track_length: cfg.track_length(),
        }
    }

    /// Pins (or clamps) the rail ends at the level the track settles to under its own weight:
    /// stiff springs whose rest position is that level (pinning at the unloaded level would
    /// lift the rail off the end pads).
    fn hold_ends(&mut self, clamp: bool) {
        let settled = self.track_settlement();
        let k_end = 1e4 * self.section.bending_stiffness() / self.element_length.powi(3);
        let last = self.rail_w.len() - 1;
        let mut dofs = vec![self.rail_w[0], self.rail_w[last]];
        if clamp {
            dofs.push(self.rail_theta[0]);
            dofs.push(self.rail_theta[last]);
        }
        for d in dofs {
            let mut l = Link::spring(LinkKind::End, &[(d, -1.0)], k_end, 0.0);
            l.offset = -settled[d];
            l.assemble(&mut self.stiffness, &mut self.damping, &mut self.load);
            self.two_sided.push(l);
        }
    }

    /// Static displacement of the track alone under gravity (no wheel), every one-sided link
    /// closed (used for the end conditions; gravity closes the default zero gaps).
    pub fn track_settlement(&self) -> Vec<f64> {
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
        let fac = BandLdlt::factor(&k).expect("track stiffness is positive definite");
        fac.solve_in_place(&mut f);
        f
    }

    pub fn rail_nodes(&self) -> usize {
        self.rail_w.len()
    }

    pub fn elements(&self) -> usize {
        self.rail_w.len() - 1
    }

    /// Rail deflection (elastic, without w0) and slope at x from the nodal vector q.
    pub fn rail_deflection(&self, q: &[f64], x: f64) -> (f64, f64) {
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

/// The wheels with their treads (the trailing wheel of a bogie has its own defects).
fn rail_wheels(cfg: &Config, layout: &VehicleLayout, vehicle_dofs: &[usize]) -> Vec<RailWheel> {
    layout
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| RailWheel {
            dof: vehicle_dofs[w.dof],
            offset: w.offset,
            tread: build_tread(
                cfg,
                if i == 0 {
                    &cfg.wheel.defects
                } else {
                    &cfg.wheel.trailing_defects
                },
            ),
        })
        .collect()
}

/// Gridded points (user points plus the random irregularity, resampled on the union of their
/// abscissae), cosine dips (dips, dipped joints, squats, welds) and steps of the rail top.
fn rail_geometry(cfg: &Config) -> (Vec<[f64; 2]>, Vec<CosineDip>, Vec<RampStep>) {
    let g = &cfg.rail_geometry;
    let mut dips: Vec<CosineDip> = g
        .dips
        .iter()
        .map(|d| CosineDip {
            start: d.start,
            length: d.length,
            depth: d.depth,
        })
        .collect();
    let mut steps = Vec::new();
    for d in &g.defects {
        match *d {
            RailDefect::DippedJoint {
                position,
                length,
                depth,
            }
            | RailDefect::Squat {
                position,
                length,
                depth,
            } => dips.push(CosineDip {
                start: position - 0.5 * length,
                length,
                depth,
            }),
            RailDefect::Weld {
                position,
                length,
                height,
            } => dips.push(CosineDip {
                start: position - 0.5 * length,
                length,
                depth: -height,
            }),
            RailDefect::StepJoint {
                position,
                height,
                ramp_length,
            } => steps.push(RampStep {
                start: position - 0.5 * ramp_length,
                ramp: ramp_length,
                height,
            }),
        }
    }
    let mut points = g.points.clone();
    if let Some(r) = &g.random {
        let band = r.band();
        // Eight samples per shortest wave, over the whole rail.
        let spacing = band.0 / 8.0;
        let random = crate::irregularity::generate(
            r.spectrum(),
            band,
            0.0,
            cfg.track_length(),
            spacing,
            r.components,
            r.seed,
        );
        points = if points.is_empty() {
            random
        } else {
            let user = HermiteProfile::new(&points);
            let gen = HermiteProfile::new(&random);
            let mut xs: Vec<f64> = points.iter().chain(random.iter()).map(|p| p[0]).collect();
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            xs.iter()
                .map(|&x| [x, user.eval(x).0 + gen.eval(x).0])
                .collect()
        };
    }
    (points, dips, steps)
}

fn build_tread(cfg: &Config, list: &[WheelDefect]) -> Tread {
    let w = &cfg.wheel;
    let defects = list
        .iter()
        .map(|d| match d {
            WheelDefect::Measured {
                points, abscissa, ..
            } => {
                let scale = match abscissa {
                    TreadAbscissa::Angle => 1.0,
                    TreadAbscissa::ArcLength => 1.0 / w.nominal_radius,
                };
                let pts: Vec<[f64; 2]> = points.iter().map(|p| [p[0] * scale, p[1]]).collect();
                Defect::Measured(MeasuredTread::new(&pts))
            }
            &WheelDefect::ChordFlat {
                length,
                centre_angle,
            } => Defect::ChordFlat {
                length,
                centre: centre_angle,
            },
            &WheelDefect::HaversineFlat {
                length,
                depth,
                centre_angle,
            } => Defect::HaversineFlat {
                length,
                depth,
                centre: centre_angle,
            },
            &WheelDefect::ShallowFlat {
                length,
                depth,
                centre_angle,
            } => Defect::ShallowFlat {
                length,
                depth,
                centre: centre_angle,
            },
        })
        .collect();
    let repr = match w.representation {
        TreadRepresentation::Exact => Representation::Exact,
        TreadRepresentation::Fourier => Representation::Fourier {
            harmonics: w.harmonics,
        },
    };
    Tread::new(w.nominal_radius, defects, repr)
}
