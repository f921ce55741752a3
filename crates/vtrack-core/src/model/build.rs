//! The model builder: the one place where a validated configuration becomes physics objects
//! (rail elements, supports, vehicle, treads, rail top, contact law, solver settings).
//! Physics modules know nothing of the configuration.

use super::{
    add_vehicle, ContactSetup, Link, LinkKind, Model, RailWheel, SleeperDofs, SolverSettings,
};
use crate::band::SymBand;
use crate::config::{
    BeamTheory, Config, ContactDamping, ContactModel, FrictionLaw, PadLaw, RailDefect, RailEnds,
    TrackModel, TreadAbscissa, TreadRepresentation, Valid, VehicleModel, WheelDefect,
};
use crate::contact::{ContactLaw, Friction, PatchLaw};
use crate::rail;
use crate::tread::{Defect, MeasuredTread, Representation, Tread};
use crate::unevenness::{CosineDip, HermiteProfile, RailTop, RampStep};
use crate::vehicle::{Suspension, VehicleLayout, WheelSeat};
use std::fmt;

/// Which bays of the track a model spans: all of them, or a travelling window's (whose ends
/// then carry the absorbing dashpots of [`crate::window`] instead of the end hold).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Span {
    pub first_bay: usize,
    pub bays: usize,
    /// Vertical and rotational end dashpots of a window, N s/m and N m s/rad.
    pub end_damping: Option<[f64; 2]>,
}

/// Stiffness of the ties of a point track, N/m.
const POINT_TRACK_TIE: f64 = 1e14;

/// Why a valid configuration could not be built into a model (before the first step).
#[derive(Clone, Debug, PartialEq)]
pub struct BuildError {
    /// What was being built.
    pub stage: &'static str,
    pub detail: String,
    /// The fields most likely responsible, and what to try.
    pub hint: String,
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the model could not be built ({}), before the first step: {}. Hint: {}",
            self.stage, self.detail, self.hint
        )
    }
}

impl std::error::Error for BuildError {}

/// Time step and Newton controls of the configuration.
pub fn solver_settings(cfg: &Config) -> SolverSettings {
    SolverSettings {
        time_step: cfg.simulation.time_step,
        newton_tolerance: cfg.simulation.newton_tolerance,
        max_newton_iterations: cfg.simulation.max_newton_iterations as usize,
    }
}

/// The contact law, window and friction of the configuration (MODEL.md §6).
fn contact_setup(cfg: &Config) -> (ContactSetup, Friction) {
    let e = cfg.contact.restitution;
    let law = ContactLaw {
        model: match cfg.contact.model {
            ContactModel::Winkler => PatchLaw::Winkler,
            ContactModel::SeedLiteral => PatchLaw::SeedLiteral,
            ContactModel::HertzTrajectory => PatchLaw::HertzTrajectory,
            ContactModel::HertzProfile => PatchLaw::HertzProfile,
            ContactModel::HertzLinearised => PatchLaw::HertzLinearised,
        },
        preload: cfg.vehicle.static_wheel_load,
        hertz: cfg.hertz_constant(),
        damping_factor: match cfg.contact.damping {
            ContactDamping::None => 0.0,
            ContactDamping::LankaraniNikravesh => ContactLaw::lankarani_nikravesh(e),
            ContactDamping::HuntCrossley => ContactLaw::hunt_crossley(e),
        },
        min_approach_velocity: cfg.contact.min_approach_velocity,
        static_approach_velocity: cfg.contact.static_approach_velocity,
    };
    let friction = match cfg.contact.friction_law {
        FrictionLaw::Coulomb => Friction::Coulomb {
            mu: cfg.contact.friction_coefficient,
            v_reg: cfg.contact.slip_regularisation,
        },
        FrictionLaw::Kalker => Friction::Kalker {
            mu: cfg.contact.friction_coefficient,
            creep_coefficient: cfg.contact.creep_coefficient,
        },
    };
    let setup = ContactSetup {
        law,
        nominal_radius: cfg.wheel.nominal_radius,
        window_length: cfg.window_length(),
        points: cfg.contact.points,
    };
    (setup, friction)
}

impl Model {
    /// Builds the model of a validated configuration: the whole track, or with `track.window`
    /// the window around the wheels at t = 0.
    pub fn build(cfg: &Valid) -> Result<Model, BuildError> {
        let cfg = cfg.config();
        if matches!(cfg.track.model, TrackModel::Rigid | TrackModel::Lumped) {
            return Ok(Self::build_point_track(cfg));
        }
        let span = match crate::window::plan(cfg) {
            None => Span {
                first_bay: 0,
                bays: cfg.track.bays,
                end_damping: None,
            },
            Some(p) => Span {
                first_bay: crate::window::first_bay(
                    cfg,
                    p.bays,
                    cfg.start_position() - 0.5 * cfg.vehicle_span(),
                ),
                bays: p.bays,
                end_damping: Some(p.end_damping),
            },
        };
        Self::build_span(cfg, span, None)
    }

    /// Builds bays `span.first_bay ..` of the track (all of them without a window), with the
    /// rail top given (a window's next span reuses it) or built from the configuration.
    pub(crate) fn build_span(
        cfg: &Config,
        span: Span,
        rail_top: Option<RailTop>,
    ) -> Result<Model, BuildError> {
        let t = &cfg.track;
        let sec = cfg.rail.section();
        let ne_bay = cfg.rail.elements_per_bay;
        let a = t.sleeper_spacing;
        let le = a / ne_bay as f64;
        let n_el = span.bays * ne_bay;
        // Absolute node number of the span's first node.
        let node0 = span.first_bay * ne_bay;
        let n_nodes = n_el + 1;
        let g = cfg.simulation.gravity;

        // Numbering.
        let mut next = 0usize;
        let mut rail_w = Vec::with_capacity(n_nodes);
        let mut rail_theta = Vec::with_capacity(n_nodes);
        let mut sleepers = Vec::with_capacity(span.bays + 1);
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
        let layout = vehicle_layout(cfg);
        let (contact, friction) = contact_setup(cfg);
        let vehicle_dofs: Vec<usize> = (next..next + layout.dofs()).collect();
        let n = next + layout.dofs();
        // w_i .. θ_{i+1} across a sleeper block; ballast shear couples ballast masses a whole
        // bay of rail DOFs apart.
        // (With one element per bay the ballast coupling, 6 apart, is inside the usual 7.)
        let hb = if t.ballast_shear.is_some() {
            (2 * ne_bay + 4).max(2 + 4 + 1)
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
                let (w, dw) = p.eval((node0 + i) as f64 * le);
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
            let x = (node0 + node) as f64 * le;
            sleeper_x.push(x);
            let ov = t
                .sleeper_overrides
                .iter()
                .rfind(|o| o.index == span.first_bay + j);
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
            for j in 0..span.bays {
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
            for j in 0..span.bays {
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

        // A window's ends inside the track absorb (crate::window): dashpots on w and θ of the
        // end node; an end that is the track's own keeps the track's end condition.
        let absorbing = [
            span.end_damping.is_some() && span.first_bay > 0,
            span.end_damping.is_some() && span.first_bay + span.bays < t.bays,
        ];
        if let Some([cw, ct]) = span.end_damping {
            for (side, node) in [(0, 0), (1, n_el)] {
                if absorbing[side] {
                    for (d, c) in [(rail_w[node], cw), (rail_theta[node], ct)] {
                        two_sided.push(Link::spring(LinkKind::End, &[(d, 1.0)], 0.0, c));
                    }
                }
            }
        }
        add_vehicle(&layout, &vehicle_dofs, &mut mass, &mut load, &mut two_sided);
        for l in &two_sided {
            l.assemble(&mut stiffness, &mut damping, &mut load);
        }

        let wheels = rail_wheels(cfg, &layout, &vehicle_dofs);
        let rail_top = match rail_top {
            Some(r) => r,
            None => rail_top_of(cfg, w0.as_ref()),
        };
        let total_sleepers = if winkler { 0 } else { t.bays + 1 };

        let mut model = Model {
            n,
            half_bandwidth: hb,
            element_length: le,
            shear_parameter: phi,
            elements_per_bay: ne_bay,
            sleeper_spacing: a,
            rail_origin: node0 as f64 * le,
            first_sleeper: span.first_bay,
            total_sleepers,
            travelling: span.end_damping.is_some(),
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
            contact,
            friction,
        };
        if cfg.rail.ends != RailEnds::Free && !(absorbing[0] && absorbing[1]) {
            model.hold_ends(
                cfg.rail.ends == RailEnds::Clamped,
                [!absorbing[0], !absorbing[1]],
            )?;
        }
        Ok(model)
    }
}

/// The sum of two Hermite profiles sampled, with their slopes, on the union of the abscissae
/// `xs` (exact at both profiles' knots, close between them).
fn sum_on_union(
    xs: impl Iterator<Item = f64>,
    a: &HermiteProfile,
    b: Option<&HermiteProfile>,
) -> HermiteProfile {
    let mut xs: Vec<f64> = xs.collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let merged: Vec<[f64; 3]> = xs
        .iter()
        .map(|&x| {
            let (p, q) = (a.eval(x), b.map_or((0.0, 0.0), |d| d.eval(x)));
            [x, p.0 + q.0, p.1 + q.1]
        })
        .collect();
    HermiteProfile::with_slopes(&merged)
}

/// The rail top the contact sees along the whole track: the unevenness and defects plus the
/// initial deformation w0.
fn rail_top_of(cfg: &Config, w0: Option<&HermiteProfile>) -> RailTop {
    let (grid, dips, steps) = rail_geometry(cfg);
    // The contact sees the rail top w0 + ΔZ; merge the two gridded shapes on the union of
    // their abscissae (both are Hermite interpolants, so sampling at the union is exact at
    // the nodes and close between them).
    let grid = match w0 {
        None => grid,
        Some(p) => {
            let nodes = grid.as_ref().map(HermiteProfile::nodes).unwrap_or_default();
            let xs = nodes
                .iter()
                .map(|p| p[0])
                .chain(cfg.rail.initial_deformation.iter().map(|p| p[0]));
            Some(sum_on_union(xs, p, grid.as_ref()))
        }
    };
    RailTop::with_steps(grid, dips, steps)
}

impl Model {
    /// A track that is one point under the wheel (MODEL.md §3, benchmark papers): a single
    /// element over the whole rail whose two end deflections are tied together and whose
    /// slopes are held at zero, so that the deflection under every contact point is one DOF
    /// (N1 + N3 = 1). `rigid`: that DOF is held at zero; `lumped`: it is a mass on a spring and
    /// damper to ground. Stiff ties (1e14 N/m) leave nanometres under the largest impacts.
    fn build_point_track(cfg: &Config) -> Model {
        let layout = vehicle_layout(cfg);
        let (contact, friction) = contact_setup(cfg);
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
        let rail_top = RailTop::with_steps(grid, dips, steps);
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
            rail_origin: 0.0,
            first_sleeper: 0,
            total_sleepers: 0,
            travelling: false,
            start_position: cfg.start_position(),
            track_length: cfg.track_length(),
            contact,
            friction,
        }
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
/// The rail-top profile as (x, ΔZ, dΔZ/dx) nodes of a cubic Hermite interpolant (user points
/// with finite-difference slopes, a generated profile with its exact ones), the dips, steps.
fn rail_geometry(cfg: &Config) -> (Option<HermiteProfile>, Vec<CosineDip>, Vec<RampStep>) {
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
    let points = &g.points;
    if let Some(r) = &g.random {
        let band = r.band();
        // Exact slopes at λ_min/16: the interpolant keeps the spectrum inside the band
        // (irregularity::SAMPLES_PER_SHORTEST_WAVE); the knots on a uniform grid along the
        // whole track, generated by inverse FFT.
        let spacing = band.0 / crate::irregularity::SAMPLES_PER_SHORTEST_WAVE;
        let (z, m) = crate::irregularity::generate_fft(
            r.spectrum(),
            band,
            cfg.track_length(),
            spacing,
            r.components,
            r.seed,
        );
        let gen = HermiteProfile::uniform(0.0, spacing, z, m);
        if points.is_empty() {
            return (Some(gen), dips, steps);
        }
        let user = HermiteProfile::new(points);
        let xs = points
            .iter()
            .map(|p| p[0])
            .chain((0..gen.len()).map(|i| i as f64 * spacing));
        return (Some(sum_on_union(xs, &user, Some(&gen))), dips, steps);
    }
    let grid = (!points.is_empty()).then(|| HermiteProfile::new(points));
    (grid, dips, steps)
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

/// The vehicle of the configuration in local DOFs (MODEL.md §1; see [`crate::vehicle`]).
fn vehicle_layout(cfg: &Config) -> VehicleLayout {
    let v = &cfg.vehicle;
    let g = cfg.simulation.gravity;
    match v.model {
        VehicleModel::FourMass => {
            let m = [v.m1, v.m2, v.m3, cfg.m4()];
            VehicleLayout {
                inertia: m.to_vec(),
                load: m.iter().map(|mi| -mi * g).collect(),
                suspensions: [(v.k12, v.c12), (v.k23, v.c23), (v.k34, v.c34)]
                    .iter()
                    .enumerate()
                    .map(|(i, &(k, c))| Suspension {
                        dofs: vec![i, i + 1],
                        coef: vec![1.0, -1.0],
                        stiffness: k,
                        damping: c,
                    })
                    .collect(),
                wheels: vec![WheelSeat {
                    dof: 0,
                    offset: 0.0,
                }],
                reported: [Some(0), Some(1), Some(2), Some(3)],
                names: vec!["m1", "m2", "m3", "m4"],
            }
        }
        VehicleModel::SingleMass => VehicleLayout {
            inertia: vec![v.m1],
            load: vec![-v.static_wheel_load],
            suspensions: Vec::new(),
            wheels: vec![WheelSeat {
                dof: 0,
                offset: 0.0,
            }],
            reported: [Some(0), None, None, None],
            names: vec!["m1"],
        },
        VehicleModel::Bogie => {
            // DOFs: 0 m1 leading, 1 m2 leading, 2 m1 trailing, 3 m2 trailing, 4 bogie bounce,
            // 5 bogie pitch (nose up +), 6 car body share.
            let half = 0.5 * v.wheelbase;
            let (mb, mc) = (2.0 * v.m3, 2.0 * cfg.m4());
            let inertia = vec![v.m1, v.m2, v.m1, v.m2, mb, v.bogie_pitch_inertia, mc];
            let mut load: Vec<f64> = inertia.iter().map(|mi| -mi * g).collect();
            load[5] = 0.0;
            let s = |dofs: Vec<usize>, coef: Vec<f64>, k: f64, c: f64| Suspension {
                dofs,
                coef,
                stiffness: k,
                damping: c,
            };
            VehicleLayout {
                inertia,
                load,
                suspensions: vec![
                    s(vec![0, 1], vec![1.0, -1.0], v.k12, v.c12),
                    s(vec![2, 3], vec![1.0, -1.0], v.k12, v.c12),
                    // Primary suspension under the bogie points at ±b/2: z_B + e φ_B.
                    s(vec![1, 4, 5], vec![1.0, -1.0, -half], v.k23, v.c23),
                    s(vec![3, 4, 5], vec![1.0, -1.0, half], v.k23, v.c23),
                    s(vec![4, 6], vec![1.0, -1.0], 2.0 * v.k34, 2.0 * v.c34),
                ],
                wheels: vec![
                    WheelSeat {
                        dof: 0,
                        offset: 0.0,
                    },
                    WheelSeat {
                        dof: 2,
                        offset: -v.wheelbase,
                    },
                ],
                reported: [Some(0), Some(1), Some(4), Some(6)],
                names: vec![
                    "m1 leading",
                    "m2 leading",
                    "m1 trailing",
                    "m2 trailing",
                    "bogie",
                    "bogie pitch",
                    "car body",
                ],
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn every_vehicle_puts_its_static_load_on_each_wheel() {
        for model in [
            VehicleModel::FourMass,
            VehicleModel::SingleMass,
            VehicleModel::Bogie,
        ] {
            let mut c = Config::default();
            c.vehicle.model = model;
            let l = vehicle_layout(&c);
            let per_wheel = l.weight() / l.wheels.len() as f64;
            assert!(
                (per_wheel / c.vehicle.static_wheel_load - 1.0).abs() < 1e-12,
                "{model:?}"
            );
        }
    }
}
