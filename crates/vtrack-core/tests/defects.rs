//! Wheel and rail defects through the whole model (MODEL.md §4–§5), on the reference track at a
//! test-friendly discretisation (Δt = 1e-5 s, NP = 401) over the first flat impact.

use std::f64::consts::PI;
use vtrack_core::config::{Config, Dip, TreadRepresentation, WheelDefect};
use vtrack_core::flat::chord_depth;
mod common;
use common::simulate;
use vtrack_core::presets;

fn case(defects: Vec<WheelDefect>, repr: TreadRepresentation) -> Config {
    let mut c = presets::zygiene2015();
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.075;
    c.simulation.output_interval = 1e-4;
    c.contact.points = 401;
    c.wheel.defects = defects;
    c.wheel.representation = repr;
    c.validate().unwrap();
    c
}

fn peak(c: &Config) -> f64 {
    simulate(c, None).unwrap().summary.peak_contact_force_n
}

#[test]
fn flat_shapes_order_their_impacts() {
    let depth = chord_depth(0.1, 0.495);
    let chord = peak(&case(
        vec![WheelDefect::ChordFlat {
            length: 0.1,
            centre_angle: PI,
        }],
        TreadRepresentation::Exact,
    ));
    let half = peak(&case(
        vec![WheelDefect::ShallowFlat {
            length: 0.1,
            depth: 0.5 * depth,
            centre_angle: PI,
        }],
        TreadRepresentation::Exact,
    ));
    let rounded = peak(&case(
        vec![WheelDefect::HaversineFlat {
            length: 0.1,
            depth,
            centre_angle: PI,
        }],
        TreadRepresentation::Exact,
    ));
    let fourier = peak(&case(
        vec![WheelDefect::ChordFlat {
            length: 0.1,
            centre_angle: PI,
        }],
        TreadRepresentation::Fourier,
    ));
    // A shallower flat of the same length hits less hard, but at 100 km/h only a little (the
    // wheel flies over most of either flat): far from the F ∝ Δ of seed S.3.3.
    assert!(
        half < chord && half > 1.3e5,
        "half-depth {half} vs chord {chord}"
    );
    // The haversine flat of the same length and depth has no edges: it is gentler at 100 km/h.
    assert!(rounded < chord, "haversine {rounded} vs chord {chord}");
    // NH = 401 rounds the flat edges over 2πR/401 = 7.8 mm: a few per cent on the peak.
    assert!(
        (fourier / chord - 1.0).abs() < 0.1,
        "Fourier {fourier} vs exact {chord}"
    );
}

#[test]
fn two_flats_give_two_impacts_per_revolution() {
    let mut c = case(
        vec![
            WheelDefect::ChordFlat {
                length: 0.1,
                centre_angle: PI,
            },
            WheelDefect::ChordFlat {
                length: 0.06,
                centre_angle: 0.5 * PI,
            },
        ],
        TreadRepresentation::Exact,
    );
    c.simulation.duration = 0.12;
    c.validate().unwrap();
    let s = simulate(&c, None).unwrap().summary;
    let defects: Vec<usize> = s.impacts.iter().map(|i| i.defect).collect();
    // ψ_b = Ω t with Ω = 56.1 rad/s: the flat at π/2 passes at 0.028 s (and again at 0.140 s,
    // after the run), the one at π at 0.056 s.
    assert_eq!(defects, vec![1, 0], "{:?}", s.impacts);
    assert!(
        (s.impacts[0].time_s - 0.028).abs() < 0.003 && (s.impacts[1].time_s - 0.056).abs() < 0.003
    );
}

#[test]
fn a_rail_dip_excites_a_smooth_wheel_and_gridded_points_match_the_formula() {
    let mut dip = presets::zygiene2015_smooth();
    dip.simulation.time_step = 1e-5;
    dip.simulation.duration = 0.05;
    dip.simulation.output_interval = 1e-4;
    dip.contact.points = 401;
    let x0 = dip.start_position() + 0.5;
    let (len, depth) = (0.4, 1.5e-3);
    dip.rail_geometry.dips = vec![Dip {
        start: x0,
        length: len,
        depth,
    }];
    dip.validate().unwrap();
    let analytic = peak(&dip);
    assert!(
        analytic > 1.15e5,
        "a 1.5 mm dip at 100 km/h loads the wheel: {analytic}"
    );
    // The same dip given as points 5 mm apart, interpolated by cubic Hermite polynomials.
    let mut grid = dip.clone();
    grid.rail_geometry.dips.clear();
    grid.rail_geometry.points = (0..=80)
        .map(|i| {
            let u = i as f64 * len / 80.0;
            [x0 + u, -0.5 * depth * (1.0 - (2.0 * PI * u / len).cos())]
        })
        .collect();
    grid.validate().unwrap();
    let gridded = peak(&grid);
    assert!(
        (gridded / analytic - 1.0).abs() < 0.01,
        "{gridded} vs {analytic}"
    );
}

#[test]
fn every_contact_model_gives_hertz_for_a_round_wheel_at_rest() {
    // Static wheel load P on a round wheel: every law must carry P with the Hertz approach
    // δ = (P/C_H)^{2/3} (winkler and the single springs exactly; seed-literal to its
    // quadrature of the mean of δ_k^{3/2}, 16/(3π)·(1/N)Σ → 1 as the points fill the patch).
    use vtrack_core::config::ContactModel;
    for (model, tol) in [
        (ContactModel::Winkler, 2e-3),
        (ContactModel::SeedLiteral, 1e-2),
        (ContactModel::HertzTrajectory, 1e-9),
        (ContactModel::HertzProfile, 1e-9),
        (ContactModel::HertzLinearised, 1e-9),
    ] {
        let mut c = presets::zygiene2015_smooth();
        c.contact.model = model;
        c.validate().unwrap();
        let sim = vtrack_core::Simulation::new(&c.validate().unwrap()).unwrap();
        let v = sim.view();
        assert!((v.contact_force / 1e5 - 1.0).abs() < 1e-9);
        let delta = v.rail_deflection() - v.vehicle_displacement[0];
        let hertz = (1e5 / c.hertz_constant()).powf(2.0 / 3.0);
        assert!(
            (delta / hertz - 1.0).abs() < tol,
            "{model:?}: δ = {delta:e} vs {hertz:e}"
        );
    }
}

fn smooth_short() -> Config {
    let mut c = presets::zygiene2015_smooth();
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.05;
    c.simulation.output_interval = 1e-4;
    c.contact.points = 401;
    c
}

#[test]
fn random_irregularity_is_reproducible_and_loads_the_wheel() {
    use vtrack_core::config::{RandomIrregularity, SpectrumName};
    let mut c = smooth_short();
    c.rail_geometry.random = Some(RandomIrregularity {
        spectrum: SpectrumName::GermanHigh,
        seed: 3,
        wavelength_min: None,
        wavelength_max: None,
        components: 300,
    });
    c.validate().unwrap();
    let a = simulate(&c, None).unwrap();
    let b = simulate(&c, None).unwrap();
    let f = a.series.column("contact_force_n").unwrap();
    assert_eq!(
        f,
        b.series.column("contact_force_n").unwrap(),
        "same seed, same run"
    );
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    let sd = (f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f.len() as f64).sqrt();
    // Metre-scale waves of a few mm at 27.8 m/s move the wheel: the force varies visibly but
    // stays around the static load.
    assert!(
        sd > 500.0 && (mean / 1e5 - 1.0).abs() < 0.05,
        "mean {mean}, sd {sd}"
    );
    c.rail_geometry.random.as_mut().unwrap().seed = 4;
    let other = simulate(&c, None)
        .unwrap()
        .series
        .column("contact_force_n")
        .unwrap();
    assert_ne!(f, other);
}

#[test]
fn a_step_joint_and_a_weld_hit_the_wheel() {
    use vtrack_core::config::RailDefect;
    let mut c = smooth_short();
    let x = c.start_position() + 0.5;
    c.rail_geometry.defects = vec![RailDefect::StepJoint {
        position: x,
        height: 0.5e-3,
        ramp_length: 0.005,
    }];
    c.validate().unwrap();
    let step = peak(&c);
    // A 0.5 mm step up over 5 mm at 100 km/h: the wheel is kicked upwards abruptly.
    assert!(step > 1.5e5, "{step}");
    c.rail_geometry.defects = vec![RailDefect::Weld {
        position: x,
        length: 0.05,
        height: 0.2e-3,
    }];
    c.validate().unwrap();
    let weld = peak(&c);
    assert!(weld > 1.1e5 && weld < step, "{weld} vs step {step}");
}

#[test]
fn a_measured_tread_of_a_flat_hits_like_the_flat() {
    use vtrack_core::config::TreadAbscissa;
    // The chord flat at the top (ψ = π) sampled every 0.5 mm of arc as a measured tread: the
    // impact matches the analytic flat (the sampling rounds the edges over ~0.5 mm).
    let exact = case(
        vec![WheelDefect::ChordFlat {
            length: 0.1,
            centre_angle: PI,
        }],
        TreadRepresentation::Exact,
    );
    let r0 = exact.wheel.nominal_radius;
    let circumference = 2.0 * PI * r0;
    let tread = vtrack_core::tread::Tread::new(
        r0,
        vec![vtrack_core::tread::Defect::ChordFlat {
            length: 0.1,
            centre: PI,
        }],
        vtrack_core::tread::Representation::Exact,
    );
    let n = (circumference / 5e-4) as usize;
    let points: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let arc = i as f64 * circumference / n as f64;
            [arc, tread.exact_deviation(arc / r0).0]
        })
        .collect();
    let measured = case(
        vec![WheelDefect::Measured {
            points,
            csv: None,
            abscissa: TreadAbscissa::ArcLength,
        }],
        TreadRepresentation::Exact,
    );
    let (pe, pm) = (peak(&exact), peak(&measured));
    assert!((pm / pe - 1.0).abs() < 0.03, "measured {pm} vs exact {pe}");
    // A measured tread is not a local flat: no impact windows.
    assert!(simulate(&measured, None)
        .unwrap()
        .summary
        .impacts
        .is_empty());
}

#[test]
fn the_bogie_shares_the_load_and_each_wheel_has_its_own_flat() {
    use vtrack_core::config::VehicleModel;
    let mut c = presets::bogie();
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.12;
    c.simulation.output_interval = 1e-4;
    c.contact.points = 401;
    c.wheel.representation = TreadRepresentation::Exact;
    // The leading wheel's flat starts at the top (impact at 0.056 s); the trailing wheel's at
    // π/2 (impact at 0.028 s).
    c.wheel.trailing_defects = vec![WheelDefect::ChordFlat {
        length: 0.06,
        centre_angle: 0.5 * PI,
    }];
    c.validate().unwrap();
    assert_eq!(c.vehicle.model, VehicleModel::Bogie);
    let sim = vtrack_core::Simulation::new(&c.validate().unwrap()).unwrap();
    let v = sim.view();
    // Symmetric static state: each wheel carries P0 (to the track's asymmetry, < 0.1 %).
    assert_eq!(v.wheel_forces.len(), 2);
    for &f in v.wheel_forces {
        assert!((f / 1e5 - 1.0).abs() < 1e-3, "{f}");
    }
    let s = simulate(&c, None).unwrap().summary;
    let by_wheel: Vec<(usize, usize)> = s.impacts.iter().map(|i| (i.wheel, i.defect)).collect();
    assert_eq!(by_wheel, vec![(1, 0), (0, 0)], "{:?}", s.impacts);
    // The trailing wheel's impact lands a wheelbase behind the leading wheel's position.
    let (t_trail, x_trail) = (s.impacts[0].time_s, s.impacts[0].x_m);
    let leading_then = c.start_position() + c.vehicle.speed() * t_trail;
    assert!((leading_then - x_trail - 1.85).abs() < 1e-9);
}

#[test]
fn the_single_mass_vehicle_carries_its_load_statically() {
    let mut c = presets::single_mass();
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.075;
    c.contact.points = 401;
    c.validate().unwrap();
    let sim = vtrack_core::Simulation::new(&c.validate().unwrap()).unwrap();
    assert!((sim.view().contact_force / 1e5 - 1.0).abs() < 1e-9);
    let s = simulate(&c, None).unwrap().summary;
    assert_eq!(s.contact_loss_count, 1);
    // Without the rim spring and the sprung masses the flat hits harder than the four-mass
    // vehicle does (a stiffer path to the 100 kN), but stays of the same order.
    assert!(
        s.peak_contact_force_n > 2e5 && s.peak_contact_force_n < 8e5,
        "{}",
        s.peak_contact_force_n
    );
}

#[test]
fn linearised_contact_pulls_over_a_flat_where_hertz_loses_contact() {
    // Issue 11 (Nielsen & Igeland 1995): the reference flat (100 mm, 100 km/h) on a rigid rail
    // makes the non-linear Hertz wheel fly (contact losses); the linearised spring, bilateral,
    // carries tension instead and reports no loss. One passage only: undamped on a rigid rail,
    // each passage adds ~2θ_F V/ω ≈ 3.5 mm of amplitude to the linear oscillator, in phase or not.
    use vtrack_core::config::ContactModel;
    let run = |model| {
        let mut c = presets::rigid_rail();
        c.simulation.time_step = 1e-5;
        c.simulation.duration = 0.2;
        c.contact.points = 401;
        c.contact.model = model;
        common::simulate(&c, None).unwrap().summary
    };
    let hertz = run(ContactModel::HertzTrajectory);
    let linear = run(ContactModel::HertzLinearised);
    assert!(hertz.contact_loss_count > 0 && hertz.min_contact_force_n == 0.0);
    assert_eq!(linear.contact_loss_count, 0);
    assert!(
        linear.min_contact_force_n < -1e4,
        "{}",
        linear.min_contact_force_n
    );
}
