//! Physics checks of the assembled model against closed-form results (MODEL.md §2–§7).

mod common;
use vtrack_core::band::{BandLdlt, SymBand};
use vtrack_core::config::{Config, SleeperOverride, TreadRepresentation};
use vtrack_core::presets;
use vtrack_core::rail::{self, RailSection};
use vtrack_core::samples::{moving_load_factor, point_track, smooth, undamped, winkler_track};
use vtrack_core::solver::{Newmark, RunError, Simulation};

/// Stiffness per rail seat of the support chain pad–ballast–sub-ballast–soil–base in series.
fn seat_stiffness(c: &Config) -> f64 {
    let t = &c.track;
    1.0 / (1.0 / t.pad_stiffness
        + 1.0 / t.ballast_stiffness
        + 1.0 / t.subballast_stiffness
        + 1.0 / t.soil_stiffness
        + 1.0 / t.base_stiffness)
}

/// Closely spaced sleepers (0.2 m) and the wheel standing over sleeper `at`.
fn close_supports() -> (Config, usize) {
    let mut c = smooth();
    c.track.sleeper_spacing = 0.2;
    c.track.bays = 80;
    c.rail.elements_per_bay = 4;
    c.vehicle.speed_kmh = 0.0;
    let at = 40;
    c.vehicle.start_position = Some(at as f64 * 0.2);
    c.validate().unwrap();
    (c, at)
}

#[test]
fn static_deflection_matches_the_winkler_beam() {
    // Beam on an elastic foundation of modulus k = k_seat / a under a point load P:
    // w0 = P β / (2k), β = (k / 4EI)^{1/4} (Hetényi). βa ≈ 0.2 here, so the discrete supports
    // act as a continuous foundation to within ~1 %.
    let (c, at) = close_supports();
    let sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let m = &sim.model;
    let gravity_only = m.track_settlement().unwrap();
    let x = c.start_position();
    let (w_total, _) = m.rail_deflection(&sim.u, x);
    let (w_grav, _) = m.rail_deflection(&gravity_only, x);
    let p = c.vehicle.static_wheel_load;
    let k = seat_stiffness(&c) / c.track.sleeper_spacing;
    let beta = (k / (4.0 * RailSection::R65.bending_stiffness())).powf(0.25);
    let w0 = p * beta / (2.0 * k);
    let w = w_grav - w_total;
    assert!(
        (w / w0 - 1.0).abs() < 0.02,
        "deflection {w:e} vs Winkler {w0:e}"
    );

    // The sleeper under the load carries k_seat · w0 · ... = P β a / 2 of it.
    let pad_static = sim.view().pad_forces[at];
    let pad_grav = {
        let (one, i) = m.pad_link[at];
        assert!(!one);
        let l = &m.two_sided[i];
        l.force(l.compression(&gravity_only), 0.0)
    };
    let share = (pad_static - pad_grav) / p;
    let expect = beta * c.track.sleeper_spacing / 2.0;
    assert!(
        (share / expect - 1.0).abs() < 0.03,
        "pad share {share} vs Pβa/2P = {expect}"
    );
}

#[test]
fn reference_track_static_pad_forces_balance_the_loads() {
    // Σ pad forces = wheel load + rail weight (the sleepers carry the rail and the wheel).
    let c = smooth();
    let sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let step = sim.view();
    let sum: f64 = step.pad_forces.iter().sum();
    let rail_weight = RailSection::R65.mass_per_length * c.track_length() * c.simulation.gravity;
    let expect = c.vehicle.static_wheel_load + rail_weight;
    assert!((sum / expect - 1.0).abs() < 1e-9, "{sum} vs {expect}");
    assert!((step.contact_force / c.vehicle.static_wheel_load - 1.0).abs() < 1e-9);
}

#[test]
fn a_sleeper_with_a_large_ballast_gap_carries_no_load() {
    // MODEL.md §3: a hanging sleeper (gap larger than its static deflection, ~1.5 mm here)
    // hangs from the rail: no ballast force, and the pad holds exactly the sleeper's weight.
    let mut c = smooth();
    c.vehicle.speed_kmh = 30.0;
    c.simulation.duration = 0.2;
    c.simulation.time_step = 2e-5;
    c.contact.points = 401;
    let x0 = c.start_position();
    let hanging = (x0 / c.track.sleeper_spacing).round() as usize + 4;
    c.track.sleeper_overrides.push(SleeperOverride {
        index: hanging,
        pad_gap: 0.0,
        ballast_gap: 5e-3,
        pad_stiffness: None,
        ballast_stiffness: None,
    });
    c.validate().unwrap();
    let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let weight = c.track.sleeper_mass * c.simulation.gravity;
    let v = sim.view();
    assert_eq!(v.ballast_forces[hanging], 0.0);
    assert!(
        (v.pad_forces[hanging] + weight).abs() < 1e-6 * weight,
        "{}",
        v.pad_forces[hanging]
    );
    // A 1 mm gap is smaller than the deflection under the wheel (~1.5 mm): that sleeper is
    // hanging while the wheel is far and touches the ballast when the wheel comes close.
    let mut c2 = c.clone();
    c2.track.sleeper_overrides[0].ballast_gap = 1e-3;
    let mut sim2 = Simulation::new(&c2.validate().unwrap()).unwrap();
    assert_eq!(sim2.view().ballast_forces[hanging], 0.0);
    let mut max_ballast = 0.0f64;
    let mut touched_at = None;
    for _ in 0..vtrack_core::step_count(&c2) {
        sim2.advance().unwrap();
        let v = sim2.view();
        if v.ballast_forces[hanging] > 0.0 && touched_at.is_none() {
            touched_at = Some(v.wheel_position);
        }
        max_ballast = max_ballast.max(v.ballast_forces[hanging]);
    }
    let xs = sim2.model.sleeper_x[hanging];
    let touch = touched_at.expect("the hanging sleeper closes its gap under the wheel");
    // Under the wheel the rail sinks ~2 mm; by the Winkler shape w0 e^{−βx}(cos βx + sin βx),
    // 1/β ≈ 0.96 m, it passes 1 mm within ~1.2 m: the gap closes 2–3 bays ahead, not earlier.
    let ahead = xs - touch;
    assert!(
        ahead > 0.0 && ahead < 3.0 * c.track.sleeper_spacing,
        "closed {ahead:.3} m before the sleeper"
    );
    assert!(max_ballast > 5e3, "{max_ballast}");
    // The 5 mm gap never closes.
    for _ in 0..vtrack_core::step_count(&c) {
        sim.advance().unwrap();
        assert_eq!(sim.view().ballast_forces[hanging], 0.0);
    }
}

/// Pinned–pinned span: first natural frequency by time integration of the FE model.
fn pinned_span_frequency(axial: f64) -> f64 {
    let sec = RailSection::R65;
    let (span, ne) = (2.0, 40);
    let le = span / ne as f64;
    let nd = 2 * (ne + 1);
    let (mut m, mut k) = (SymBand::zeros(nd, 3), SymBand::zeros(nd, 3));
    for e in 0..ne {
        let d = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
        m.add_element(&d, &rail::element_mass(sec.mass_per_length, le));
        k.add_element(&d, &rail::element_stiffness(sec.bending_stiffness(), le));
        k.add_element(&d, &rail::element_geometric_stiffness(axial, le));
    }
    // Pinned ends: w = 0 at both ends by a stiff spring.
    for d in [0, nd - 2] {
        k.add(d, d, 1e16);
    }
    let f_est = std::f64::consts::PI / (2.0 * span * span)
        * (sec.bending_stiffness() / sec.mass_per_length).sqrt();
    let dt = 1.0 / f_est / 400.0;
    let nm = Newmark::average_acceleration(dt);
    let mut a_eff = k.clone();
    a_eff.add_scaled(nm.a0(), &m);
    let fac = BandLdlt::factor(&a_eff).unwrap();
    // Start from the first mode shape w = sin(πx/L), at rest.
    let mut u = vec![0.0; nd];
    for i in 0..=ne {
        let x = i as f64 * le;
        u[2 * i] = (std::f64::consts::PI * x / span).sin();
        u[2 * i + 1] = std::f64::consts::PI / span * (std::f64::consts::PI * x / span).cos();
    }
    let mut v = vec![0.0; nd];
    let mut acc = vec![0.0; nd];
    let mut ku = vec![0.0; nd];
    k.mul_into(&u, &mut ku);
    // M a = −K u.
    {
        let mm = BandLdlt::factor(&m).unwrap();
        for (a, f) in acc.iter_mut().zip(&ku) {
            *a = -f;
        }
        mm.solve_in_place(&mut acc);
    }
    let mid = 2 * (ne / 2);
    let mut crossings = Vec::new();
    let mut prev = u[mid];
    let (mut p, mut r) = (vec![0.0; nd], vec![0.0; nd]);
    for step in 1..=4000 {
        for i in 0..nd {
            p[i] = nm.history(u[i], v[i], acc[i]).0;
        }
        m.mul_into(&p, &mut r);
        fac.solve_in_place(&mut r);
        for i in 0..nd {
            let (vi, ai) = nm.update(u[i], v[i], acc[i], r[i]);
            v[i] = vi;
            acc[i] = ai;
            u[i] = r[i];
        }
        if prev > 0.0 && u[mid] <= 0.0 || prev < 0.0 && u[mid] >= 0.0 {
            // Linear interpolation of the zero crossing.
            let t = (step as f64 - 1.0 + prev / (prev - u[mid])) * dt;
            crossings.push(t);
        }
        prev = u[mid];
    }
    let n = crossings.len() - 1;
    let half_period = (crossings[n] - crossings[0]) / n as f64;
    1.0 / (2.0 * half_period)
}

#[test]
fn pinned_span_vibrates_at_the_euler_bernoulli_frequency() {
    // f1 = (π / 2L²) sqrt(EI / ρA); with axial force N: f1 sqrt(1 + N L² / (π² EI)).
    let sec = RailSection::R65;
    let span = 2.0;
    let f1 = std::f64::consts::PI / (2.0 * span * span)
        * (sec.bending_stiffness() / sec.mass_per_length).sqrt();
    let f = pinned_span_frequency(0.0);
    assert!((f / f1 - 1.0).abs() < 2e-3, "{f} vs {f1}");
    // A 40 K temperature rise compresses CWR by E A α ΔT ≈ 819 kN and lowers f1.
    let n = rail::thermal_axial_force(&sec, 1.18e-5, 40.0);
    let expect = f1
        * (1.0 + n * span * span / (std::f64::consts::PI.powi(2) * sec.bending_stiffness())).sqrt();
    let f_hot = pinned_span_frequency(n);
    assert!((f_hot / expect - 1.0).abs() < 2e-3, "{f_hot} vs {expect}");
    // N L² / (π² EI) = −0.045 for this 2 m span: 2.3 % lower.
    assert!(f_hot < 0.99 * f1);
}

#[test]
fn energy_is_conserved_without_damping() {
    // A wheel at rest on the track, all damping off, given a 0.05 m/s kick: kinetic + elastic +
    // gravity + contact energy stays constant (trapezoidal rule, error O(Δt²)).
    let mut c = undamped();
    c.vehicle.speed_kmh = 0.0;
    c.simulation.time_step = 5e-6;
    c.contact.points = 401;
    c.wheel.representation = TreadRepresentation::Exact;
    c.validate().unwrap();
    let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let e_static = sim.energy();
    let z1 = sim.model.wheels[0].dof;
    sim.set_velocity(z1, -0.05);
    let e0 = sim.energy();
    let kick = 0.5 * c.vehicle.m1 * 0.05 * 0.05;
    assert!((e0 - e_static - kick).abs() < 1e-9 * kick);
    let mut drift = 0.0f64;
    for _ in 0..4000 {
        sim.advance().unwrap();
        drift = drift.max((sim.energy() - e0).abs());
    }
    assert!(
        drift < 5e-3 * kick,
        "energy drift {drift:e} J of a {kick:e} J kick"
    );
}

#[test]
fn a_nan_in_the_state_stops_the_run_with_time_and_hint() {
    let mut c = smooth();
    c.simulation.time_step = 1e-5;
    c.contact.points = 201;
    let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
    for _ in 0..10 {
        sim.advance().unwrap();
    }
    let dof = sim.model.rail_w[3];
    sim.set_displacement(dof, f64::NAN);
    match sim.advance() {
        Err(RunError::Diverged {
            time, state, hint, ..
        }) => {
            assert!((time - 11e-5).abs() < 1e-12, "{time}");
            assert!(
                state.contains("not finite") || state.contains("Newton"),
                "{state}"
            );
            assert!(hint.contains("time_step"), "{hint}");
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn pinned_and_clamped_ends_hold_the_settled_level() {
    // MODEL.md §2: held ends sit at the gravity-settled level, so under gravity alone they
    // change nothing; under the wheel they hold the end nodes there.
    use vtrack_core::config::RailEnds;
    let mut free = smooth();
    free.vehicle.start_position = Some(6.0);
    // Statics only: a short run keeps the travel from x = 6 m on the rail (validation).
    free.simulation.duration = 0.1;
    let base = Simulation::new(&free.validate().unwrap()).unwrap();
    for ends in [RailEnds::Pinned, RailEnds::Clamped] {
        let mut c = free.clone();
        c.rail.ends = ends;
        let sim = Simulation::new(&c.validate().unwrap()).unwrap();
        let m = &sim.model;
        let settled = m.track_settlement().unwrap();
        let last = m.rail_nodes() - 1;
        for node in [0, last] {
            let d = m.rail_w[node];
            assert!(
                (sim.u[d] - settled[d]).abs() < 2e-9,
                "{ends:?} end {node}: {} vs {}",
                sim.u[d],
                settled[d]
            );
        }
        // Far from the ends the wheel sees the same track (within 1 %).
        let f = (sim.view().rail_deflection() / base.view().rail_deflection() - 1.0).abs();
        assert!(f < 0.01, "{ends:?}: {f}");
    }
}

#[test]
fn a_uniform_initial_deformation_is_a_rigid_shift_of_the_stress_free_rail() {
    // A stress-free shape w0 = c (constant) on fastened pads is pulled down onto the pads: the
    // rail ends where it was with w0 = 0, so the contact and pad forces do not change.
    let base = smooth();
    let mut c = base.clone();
    c.rail.initial_deformation = vec![[0.0, 2e-3], [c.track_length(), 2e-3]];
    let a = Simulation::new(&base.validate().unwrap()).unwrap();
    let b = Simulation::new(&c.validate().unwrap()).unwrap();
    let (va, vb) = (a.view(), b.view());
    assert!((va.contact_force - vb.contact_force).abs() < 1e-6 * va.contact_force);
    assert!(
        (va.rail_deflection() - vb.rail_deflection()).abs() < 1e-9,
        "{} vs {}",
        va.rail_deflection(),
        vb.rail_deflection()
    );
    for (pa, pb) in va.pad_forces.iter().zip(vb.pad_forces) {
        assert!((pa - pb).abs() < 1e-3, "{pa} vs {pb}");
    }
}

#[test]
fn midspan_roadbed_contact_acts_only_when_its_gap_closes() {
    // MODEL.md §3 (seed): a one-sided rail–roadbed spring at mid-bay. With the default 5 mm gap
    // the 2 mm deflection never closes it; with no gap it stiffens the track under the wheel.
    let base = smooth();
    let mut open = base.clone();
    open.track.midspan_contact.enabled = true;
    let mut closed = open.clone();
    closed.track.midspan_contact.gap = 0.0;
    let w = |c: &Config| {
        Simulation::new(&c.validate().unwrap())
            .unwrap()
            .view()
            .rail_deflection()
    };
    let (w_base, w_open, w_closed) = (w(&base), w(&open), w(&closed));
    assert_eq!(w_base, w_open);
    assert!(
        w_closed > w_base * 0.9 && w_closed > w_base,
        "{w_closed} vs {w_base} (down is negative)"
    );
}

#[test]
fn one_sided_pads_let_the_rail_lift_and_fastened_pads_hold_it() {
    // With one-sided pads the negative lobe of the rail deflection lifts the rail off distant
    // pads (zero force); fastened pads carry tension there instead.
    use vtrack_core::config::PadLaw;
    let mut c = smooth();
    c.track.pads = PadLaw::OneSided;
    let sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let v = sim.view();
    assert!(v.pad_forces.iter().all(|&f| f >= 0.0));
    let fastened = Simulation::new(&smooth().validate().unwrap()).unwrap();
    assert!(fastened.view().pad_forces.iter().any(|&f| f < 0.0));
    let total: f64 = v.pad_forces.iter().sum();
    let expect = c.vehicle.static_wheel_load
        + RailSection::R65.mass_per_length * c.track_length() * c.simulation.gravity;
    // Open links keep 1e-9 of their stiffness in statics (solver): ~1e-3 N in all.
    assert!(
        (total / expect - 1.0).abs() < 1e-7,
        "{total} vs {expect}: {:?}",
        v.pad_forces
    );
}

#[test]
fn a_rolling_wheel_gains_exactly_the_work_of_the_moving_contact() {
    // All damping off, round wheel, straight rail, V = 100 km/h. The contact potential depends
    // on time through the wheel position X = X0 + Vt, so dE/dt = ∂V_c/∂t = Σ F_k V ∂w/∂x(x_k)
    // = F V ∂w/∂x at the patch centroid (w_x is linear over a 2 cm patch). The rail slope under
    // the wheel oscillates as it passes sleepers: E changes, and the balance must close.
    let mut c = undamped();
    c.simulation.time_step = 2e-6;
    c.contact.points = 1001;
    c.validate().unwrap();
    let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let v = c.vehicle.speed();
    let drive_power = |sim: &Simulation| {
        let s = sim.view();
        if s.contact_force <= 0.0 {
            return 0.0;
        }
        let centroid = s.wheel_position + s.longitudinal().normal_moment / s.contact_force;
        s.contact_force * v * sim.model.rail_deflection(&sim.u, centroid).1
    };
    let e0 = sim.energy();
    let mut work = 0.0;
    let mut p_prev = drive_power(&sim);
    let mut swing = 0.0f64;
    for _ in 0..10_000 {
        sim.advance().unwrap();
        let p = drive_power(&sim);
        work += 0.5 * (p + p_prev) * c.simulation.time_step;
        p_prev = p;
        swing = swing.max(work.abs());
    }
    let de = sim.energy() - e0;
    assert!(
        swing > 0.05,
        "the moving load does measurable work: {swing} J"
    );
    // Measured: ΔE and the work agree to 1.5e-5 of the 4.6 J exchanged; the trapezoidal rule
    // on a piecewise-linear contact leaves O(Δt²).
    assert!(
        (de - work).abs() < 1e-3 * swing,
        "ΔE = {de:.5} J vs drive work {work:.5} J (swing {swing:.4} J)"
    );
}

#[test]
fn a_timoshenko_rail_is_a_little_softer_under_the_wheel() {
    // Shear adds compliance: the static deflection under the 100 kN wheel grows by the shear
    // share of a beam on an elastic foundation, a few per cent for R65 (κ = 0.4).
    use vtrack_core::config::BeamTheory;
    let eb = Simulation::new(&smooth().validate().unwrap())
        .unwrap()
        .view()
        .rail_deflection();
    let mut c = smooth();
    c.rail.beam = BeamTheory::Timoshenko;
    c.validate().unwrap();
    let t = Simulation::new(&c.validate().unwrap())
        .unwrap()
        .view()
        .rail_deflection();
    let more = t / eb - 1.0;
    assert!(
        more > 0.005 && more < 0.06,
        "Timoshenko {t:e} vs Euler–Bernoulli {eb:e}: {more}"
    );
}

#[test]
fn clip_preload_keeps_the_rail_on_its_pads_until_the_uplift_exceeds_it() {
    // The negative lobe of the deflection lifts distant rail seats by ~1 kN net (the sleeper
    // weight and rail weight hold them down): a 20 kN toe load keeps every pad compressed, a
    // 50 N one lets the rail lift off some pads, where only the clips hold it.
    use vtrack_core::config::Fastening;
    let pads_open = |preload: f64| {
        let mut c = smooth();
        c.track.fastening = Some(Fastening {
            clip_preload: preload,
            clip_stiffness: 1e6,
        });
        c.validate().unwrap();
        let sim = Simulation::new(&c.validate().unwrap()).unwrap();
        let m = &sim.model;
        let open = (0..m.sleepers.len())
            .filter(|&j| m.pad_only_force(j, &sim.u, &sim.v) <= 0.0)
            .count();
        // The net rail-seat forces still carry the wheel and the rail.
        let total: f64 = sim.view().pad_forces.iter().sum();
        let expect = c.vehicle.static_wheel_load
            + RailSection::R65.mass_per_length * c.track_length() * c.simulation.gravity;
        assert!((total / expect - 1.0).abs() < 1e-6, "{total} vs {expect}");
        open
    };
    assert_eq!(pads_open(20e3), 0);
    assert!(pads_open(50.0) > 0);
}

#[test]
fn ballast_shear_spreads_the_load_over_more_sleepers() {
    // Zhai's shear springs between ballast masses stiffen the subgrade and spread the wheel
    // load: the most loaded sleeper's ballast carries less, the static deflection is smaller.
    use vtrack_core::config::BallastShear;
    let plain = Simulation::new(&smooth().validate().unwrap()).unwrap();
    let mut c = smooth();
    c.track.ballast_shear = Some(BallastShear {
        stiffness: 7.84e7,
        damping: 8.0e4,
    });
    c.validate().unwrap();
    let sheared = Simulation::new(&c.validate().unwrap()).unwrap();
    assert_eq!(sheared.model.half_bandwidth, 2 * 14 + 4);
    let (a, b) = (plain.view(), sheared.view());
    // Deflections are negative (down): a stiffer track deflects less.
    assert!(
        b.rail_deflection() > a.rail_deflection(),
        "less deflection: {} vs {}",
        b.rail_deflection(),
        a.rail_deflection()
    );
    // Below the ballast the shear springs hand part of the load to the neighbours: the
    // largest ballast → sub-ballast force drops (a stiffer foundation concentrates the rail-seat
    // forces above it, so that is where the spreading shows).
    let subgrade_max = |sim: &Simulation| {
        let m = &sim.model;
        m.sleepers
            .iter()
            .map(|sd| c.track.subballast_stiffness * (sim.u[sd.subballast] - sim.u[sd.ballast]))
            .fold(0.0, f64::max)
    };
    assert!(
        subgrade_max(&sheared) < 0.95 * subgrade_max(&plain),
        "{} vs {}",
        subgrade_max(&sheared),
        subgrade_max(&plain)
    );
    let total = |v: &[f64]| v.iter().sum::<f64>();
    assert!((total(b.pad_forces) / total(a.pad_forces) - 1.0).abs() < 1e-9);
}

#[test]
fn a_lumped_track_compresses_and_vibrates_as_the_two_mass_system() {
    use vtrack_core::config::TrackModel;
    use vtrack_core::spectrum::amplitude_spectrum;
    let c = point_track(TrackModel::Lumped);
    let (m1, mt, kt) = (c.vehicle.m1, c.track.lumped.mass, c.track.lumped.stiffness);
    let p0 = c.vehicle.static_wheel_load;
    let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
    // Static compression of the track spring: (P0 + m_t g) / k_t.
    let w = sim.view().rail_deflection();
    // The 1e14 N/m ties of the point track leave nanometres.
    assert!((w + (p0 + mt * 9.81) / kt).abs() < 1e-8, "{w}");
    // Linearised Hertz spring k_H = 1.5 C_H δ0^{1/2}; m1 on k_H on m_t on k_t:
    // m1 m_t λ² − (k_H m_t + (k_H + k_t) m1) λ + k_H k_t = 0, λ = ω².
    let ch = c.hertz_constant();
    let kh = 1.5 * ch * (p0 / ch).powf(1.0 / 3.0);
    let (a, b, cc) = (m1 * mt, -(kh * mt + (kh + kt) * m1), kh * kt);
    let disc = (b * b - 4.0 * a * cc).sqrt();
    let f = |l: f64| l.sqrt() / std::f64::consts::TAU;
    let (f_low, f_high) = (f((-b - disc) / (2.0 * a)), f((-b + disc) / (2.0 * a)));
    // A small kick keeps the Hertz spring near its linearisation (±1 % of δ0).
    let z1 = sim.model.wheels[0].dof;
    sim.set_velocity(z1, -0.002);
    sim.set_velocity(0, 0.001);
    let mut z = Vec::new();
    for _ in 0..50_000 {
        sim.advance().unwrap();
        z.push(sim.u[z1]);
    }
    let s = amplitude_spectrum(&z, c.simulation.time_step);
    // The two largest local maxima, refined by a parabola through the peak bin.
    let mut peaks: Vec<(f64, f64)> = (1..s.amplitude.len() - 1)
        .filter(|&i| s.amplitude[i] > s.amplitude[i - 1] && s.amplitude[i] >= s.amplitude[i + 1])
        .map(|i| {
            let (y0, y1, y2) = (s.amplitude[i - 1], s.amplitude[i], s.amplitude[i + 1]);
            let d = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
            (s.frequency[i] + d * (s.frequency[1] - s.frequency[0]), y1)
        })
        .collect();
    peaks.sort_by(|x, y| y.1.total_cmp(&x.1));
    let mut two = [peaks[0].0, peaks[1].0];
    two.sort_by(f64::total_cmp);
    assert!(
        (two[0] / f_low - 1.0).abs() < 0.01,
        "low mode {} vs {f_low}",
        two[0]
    );
    assert!(
        (two[1] / f_high - 1.0).abs() < 0.01,
        "high mode {} vs {f_high}",
        two[1]
    );
}

#[test]
fn a_rigid_track_does_not_move() {
    let c = point_track(vtrack_core::config::TrackModel::Rigid);
    let sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let v = sim.view();
    assert!(v.rail_deflection().abs() < 1e-8, "{}", v.rail_deflection());
    assert!((v.contact_force / c.vehicle.static_wheel_load - 1.0).abs() < 1e-9);
    // The wheel sits the Hertz approach below the rail top.
    let delta = (c.vehicle.static_wheel_load / c.hertz_constant()).powf(2.0 / 3.0);
    assert!((v.vehicle_displacement[0] + delta).abs() < 1e-3 * delta);
}

#[test]
fn links_at_their_threshold_do_not_stall_newton() {
    // With a zero gap the mid-span roadbed springs sit exactly at contact: during the flat's
    // impact Newton used to cycle between their open and closed states. The run must go
    // through the impact (freezing the link states late in Newton).
    let mut c = presets::zygiene2015();
    c.track.midspan_contact.enabled = true;
    c.track.midspan_contact.gap = 0.0;
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.07;
    c.contact.points = 401;
    c.validate().unwrap();
    let s = common::simulate(&c, None).unwrap().summary;
    assert_eq!(s.contact_loss_count, 1);
    assert!(s.peak_contact_force_n > 2e5);
}

#[test]
fn a_winkler_rail_deflects_as_the_infinite_beam_on_an_elastic_foundation() {
    // Hetényi: under a point load P, w(x) = (Pβ/2k) e^{−β|x|} (cos β|x| + sin β|x|) with
    // β = (k/4EI)^{1/4}; the rail's own weight μg on a free rail sinks it uniformly by μg/k.
    let c = winkler_track();
    let sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let m = &sim.model;
    assert!(m.sleepers.is_empty());
    let k = c.track.winkler.stiffness;
    let ei = RailSection::R65.bending_stiffness();
    let beta = (k / (4.0 * ei)).powf(0.25);
    let p = c.vehicle.static_wheel_load;
    let w0 = p * beta / (2.0 * k);
    let grav = m.track_settlement().unwrap();
    let x0 = c.start_position();
    let mu_g = RailSection::R65.mass_per_length * c.simulation.gravity;
    for x in [2.0, x0, c.track_length() - 2.0] {
        let (wg, _) = m.rail_deflection(&grav, x);
        // A uniform load on a free beam on a foundation is a rigid sinking: exact.
        assert!((wg + mu_g / k).abs() < 1e-9 * mu_g / k, "{wg} at {x}");
    }
    for r in [0.0, 0.5, 1.0, 1.5, 2.0, 3.0] {
        let br = beta * r;
        let expect = w0 * (-br).exp() * (br.cos() + br.sin());
        for x in [x0 - r, x0 + r] {
            let w = m.rail_deflection(&grav, x).0 - m.rail_deflection(&sim.u, x).0;
            // Cubic Hermite elements (βl = 0.07) and the 18 mm contact patch instead of a
            // point: both effects are ~1e-4 of w0.
            assert!(
                (w - expect).abs() < 2e-3 * w0,
                "w({r} m) = {w:e}, Hetényi {expect:e} (w0 = {w0:e})"
            );
        }
    }
}

#[test]
fn a_load_moving_on_a_winkler_rail_deflects_it_more_towards_the_critical_speed() {
    // A constant load moving on a beam on a Winkler foundation sinks it more than at rest,
    // increasingly towards the critical speed v_cr = (4kEI/μ²)^{1/4} (`moving_load_factor`).
    // A heavy, slender rail on a soft foundation brings v_cr down to 76 m/s: at 200 km/h
    // α = 0.73 and the undamped factor is 1.46. With a round wheel the rail under it stays at
    // one level in steady state, so the contact force is the static load.
    let mut c = winkler_track();
    c.vehicle = presets::single_mass().vehicle;
    c.rail.profile = vtrack_core::config::RailProfileName::Custom;
    c.rail.section = RailSection {
        inertia: 1e-6,
        mass_per_length: 500.0,
        ..RailSection::R65
    };
    c.rail.damping_ratio = 0.0;
    c.track.winkler.stiffness = 1e7;
    // 10 % of the critical damping 2√(kμ) of the rail on its foundation, so that the start
    // transient (the wheel bouncing at ~20 Hz, waves near the 22 Hz cut-on) dies out within
    // the run; the theory includes it.
    let zeta = 0.1;
    c.track.winkler.damping = zeta * 2.0 * (1e7_f64 * 500.0).sqrt();
    c.track.bays = 70;
    c.simulation.duration = 0.3;
    c.simulation.time_step = 5e-5;
    let (k, ei, mu): (f64, f64, f64) = (1e7, 2.1e11 * 1e-6, 500.0);
    let v_cr = (4.0 * k * ei / (mu * mu)).powf(0.25);
    let static_w = {
        let sim = Simulation::new(&c.validate().unwrap()).unwrap();
        let g = sim.model.track_settlement().unwrap();
        let x = c.start_position();
        sim.model.rail_deflection(&g, x).0 - sim.model.rail_deflection(&sim.u, x).0
    };
    let beta = (k / (4.0 * ei)).powf(0.25);
    assert!((static_w / (1e5 * beta / (2.0 * k)) - 1.0).abs() < 3e-3);
    for speed_kmh in [100.0, 200.0] {
        c.vehicle.speed_kmh = speed_kmh;
        c.validate().unwrap();
        let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
        let grav = sim.model.track_settlement().unwrap();
        let steps = (c.simulation.duration / c.simulation.time_step).round() as usize;
        let mut sum = 0.0;
        let mut count = 0;
        for i in 0..steps {
            sim.advance().unwrap();
            // The last third of the run: the start transient has gone.
            if i > 2 * steps / 3 {
                let x = sim.view().wheel_position;
                sum +=
                    sim.model.rail_deflection(&grav, x).0 - sim.model.rail_deflection(&sim.u, x).0;
                count += 1;
            }
        }
        let ratio = sum / count as f64 / static_w;
        let v = speed_kmh / 3.6;
        let alpha = v / v_cr;
        let expect = moving_load_factor(ei, mu, k, c.track.winkler.damping, v);
        let undamped = 1.0 / (1.0 - alpha * alpha).sqrt();
        assert!(
            (moving_load_factor(ei, mu, k, 0.0, v) / undamped - 1.0).abs() < 1e-6,
            "the quadrature reproduces the undamped closed form"
        );
        // Measured: 1.0686 against 1.0718 at 100 km/h, 1.4266 against 1.4288 at 200 km/h
        // (0.30 % and 0.15 %; the wheel's residual bounce is ±1.5 % of the load).
        assert!(
            (ratio / expect - 1.0).abs() < 0.006,
            "{speed_kmh} km/h: w/w_static = {ratio}, theory {expect} (undamped {undamped}, α = {alpha})"
        );
    }
}
