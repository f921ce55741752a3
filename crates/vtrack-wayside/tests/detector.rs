//! The detector emulation on full-model runs, and the synthetic set's reproducibility.

use std::sync::atomic::AtomicBool;
use vtrack_core::results::Record as Keep;
use vtrack_core::{simulate, RunOptions};
use vtrack_wayside::detector::{cribs, Detector, Zone};
use vtrack_wayside::synth::{generate, SynthSpec, HEADER};

#[test]
fn a_crib_zone_reads_the_wheel_force_while_the_wheel_is_in_it() {
    let mut c = vtrack_core::presets::zygiene2015_smooth();
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.06;
    c.contact.points = 201;
    let v = c.validate().unwrap();
    let x0 = vtrack_core::Simulation::new(&v)
        .unwrap()
        .view()
        .wheel_position;
    let a = c.track.sleeper_spacing;
    // The bay the wheel starts in and the next: zones from 10 to 90 % of each, plus the
    // instrumented seat of the sleeper nearest to the start.
    let model = vtrack_core::model::Model::build(&v).unwrap();
    let nearest = (0..model.sleeper_x.len())
        .min_by(|&i, &j| {
            (model.sleeper_x[i] - x0)
                .abs()
                .total_cmp(&(model.sleeper_x[j] - x0).abs())
        })
        .unwrap();
    let first = model
        .sleeper_x
        .iter()
        .copied()
        .filter(|&s| s <= x0)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut zones = cribs(first, a, 2, 0.1);
    zones.push(Zone::Sleeper { index: nearest });
    let mut det = Detector::new(zones);
    let opts = RunOptions {
        stop: None,
        record: Keep::Full,
        label: None,
    };
    let r = simulate(&v, &opts, &mut det).unwrap();
    let t = r.series.column("time_s").unwrap();
    let xw = r.series.column("wheel_position_m").unwrap();
    let f = r.series.column("contact_force_n").unwrap();
    for (k, z) in det.zones.iter().enumerate().take(2) {
        let Zone::Shear { x0, x1 } = *z else {
            unreachable!()
        };
        // At output times inside the zone the reading is at least the contact force there;
        // it never exceeds the run's peak (a crib has no sleeper to subtract).
        let in_zone: Vec<f64> = (0..t.len())
            .filter(|&i| xw[i] >= x0 && xw[i] <= x1)
            .map(|i| f[i])
            .collect();
        assert!(!in_zone.is_empty(), "zone {k} is passed");
        let best = in_zone.iter().cloned().fold(0.0, f64::max);
        let got = det.readings[k].peak;
        assert!(
            got >= best - 1e-6 && got <= r.summary.peak_contact_force_n + 1e-6,
            "zone {k}: {got} vs {best}"
        );
        // Smooth wheel at rest-state speed: the reading is the static wheel force within 2 %.
        assert!((got / 1e5 - 1.0).abs() < 0.02, "{got}");
    }
    // The seat under the wheel carries a large share of the wheel load (the pad cone: 30–60 %
    // of P0 on the reference supports), never more than it.
    let seat = det.readings[2].peak;
    assert!(seat > 2e4 && seat < 1e5, "{seat}");
}

#[test]
fn the_synthetic_set_is_labelled_and_reproducible() {
    let spec = SynthSpec {
        passages: 3,
        seed: 5,
        time_step: 2e-5,
        contact_points: 201,
        ..SynthSpec::default()
    };
    let base = vtrack_core::presets::zygiene2015();
    let stop = AtomicBool::new(false);
    let a = generate(&spec, &base, 2, &stop, &|_, _| {}).unwrap();
    let b = generate(&spec, &base, 1, &stop, &|_, _| {}).unwrap();
    assert_eq!(a, b, "same seed, same set, whatever the threads");
    let lines: Vec<&str> = a.lines().collect();
    assert_eq!(lines[0], HEADER);
    assert_eq!(lines.len(), 4);
    for l in &lines[1..] {
        assert!(
            l.starts_with("SYNTH,synthetic-") && l.ends_with(",1"),
            "{l}"
        );
    }
}
