//! Cases stepped in lockstep (`simulate_lockstep`, issue 14 item 4) get exactly the bits they
//! get one at a time: the summary, every time-series row and every pad force, for a mix of
//! cases that share a track (five, so one sweep of four and one alone), a case on another
//! track, a case whose hanging sleeper changes its support base state (refactorisation and
//! reclassification inside the loop), a shorter case, a case its observer stops and one that
//! diverges inside the loop.

use vtrack_core::config::{SleeperOverride, WheelDefect};
use vtrack_core::observer::Silent;
use vtrack_core::{
    presets, simulate, simulate_lockstep, Config, Flow, Observer, RunError, RunOptions, RunResults,
    Step, Valid,
};

fn case(speed_kmh: f64, flat_length: f64) -> Config {
    let mut c = presets::zygiene2015();
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.03;
    c.contact.points = 201;
    c.vehicle.speed_kmh = speed_kmh;
    // The flat reaches the rail after ~0.14 m of rolling, inside the run at every speed here.
    c.wheel.defects = vec![WheelDefect::ChordFlat {
        length: flat_length,
        centre_angle: 0.3,
    }];
    c
}

/// Stops its run after a number of steps.
struct StopAfter(usize);

impl Observer for StopAfter {
    fn observe(&mut self, step: &Step<'_>) -> Flow {
        if step.index >= self.0 {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

fn assert_same_bits(alone: &RunResults, together: &RunResults, what: &str) {
    let mut a = alone.summary.clone();
    let mut b = together.summary.clone();
    // Bookkeeping, not results: the wall time and the count of shared sweeps.
    a.wall_time_s = 0.0;
    b.wall_time_s = 0.0;
    a.lockstep_steps = 0;
    b.lockstep_steps = 0;
    // The summaries compared as their debug text: every f64 in its shortest round-trip
    // digits (so bit for bit, signed zeros included).
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}: summary");
    assert_eq!(
        alone.series.rows.len(),
        together.series.rows.len(),
        "{what}"
    );
    for (k, (ra, rb)) in alone
        .series
        .rows
        .iter()
        .zip(&together.series.rows)
        .enumerate()
    {
        for (x, y) in ra.iter().zip(rb) {
            assert_eq!(x.to_bits(), y.to_bits(), "{what}: series row {k}");
        }
    }
    assert_eq!(alone.pad_forces.len(), together.pad_forces.len(), "{what}");
    for (x, y) in alone.pad_forces.iter().zip(&together.pad_forces) {
        assert_eq!(x.to_bits(), y.to_bits(), "{what}: pad forces");
    }
}

#[test]
fn cases_in_lockstep_get_the_bits_of_cases_run_alone() {
    let mut cfgs = vec![
        case(60.0, 0.10),
        case(80.0, 0.06),
        case(40.0, 0.12),
        case(100.0, 0.08),
        case(70.0, 0.10),
    ];
    // Another track: stiffer pads.
    let mut other = case(60.0, 0.10);
    other.track.pad_stiffness *= 1.5;
    cfgs.push(other);
    // A sleeper with a 1 mm ballast gap under the wheel's path: its link closes as the wheel
    // comes and the case refactorises inside the loop (as in `no_alloc`).
    let mut hanging = case(60.0, 0.10);
    let j = (hanging.start_position() / hanging.track.sleeper_spacing).round() as usize + 1;
    hanging.track.sleeper_overrides.push(SleeperOverride {
        index: j,
        pad_gap: 0.0,
        ballast_gap: 1e-3,
        pad_stiffness: None,
        ballast_stiffness: None,
    });
    cfgs.push(hanging);
    // A shorter case on the shared track: the lockstep goes on without it.
    let mut short = case(90.0, 0.10);
    short.simulation.duration = 0.012;
    cfgs.push(short);
    // A case its observer stops after 700 steps.
    cfgs.push(case(50.0, 0.10));
    let stopped = cfgs.len() - 1;
    // A case on the shared track that diverges inside the loop, at the flat's impact (three
    // Newton iterations cannot reach 1e-19 m there; statics and the rolling before can): it
    // ends with its error, the others go on.
    let mut failing = case(65.0, 0.10);
    failing.simulation.newton_tolerance = 1e-19;
    failing.simulation.max_newton_iterations = 3;
    cfgs.push(failing);
    let failed = cfgs.len() - 1;

    let valid: Vec<Valid> = cfgs.iter().map(|c| c.validate().unwrap()).collect();
    let options = RunOptions::default();
    let alone: Vec<Result<RunResults, RunError>> = valid
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if i == stopped {
                simulate(v, &options, &mut StopAfter(700))
            } else {
                simulate(v, &options, &mut Silent)
            }
        })
        .collect();

    let cases: Vec<(&Valid, &RunOptions)> = valid.iter().map(|v| (v, &options)).collect();
    let mut silents: Vec<Silent> = (0..valid.len()).map(|_| Silent).collect();
    let mut stop = StopAfter(700);
    let mut observers: Vec<&mut dyn Observer> =
        silents.iter_mut().map(|s| s as &mut dyn Observer).collect();
    observers[stopped] = &mut stop;
    let together = simulate_lockstep(&cases, &mut observers);

    // The failing case fails the same way, at the same step.
    let (Err(a), Err(b)) = (&alone[failed], &together[failed]) else {
        panic!("case {failed} should diverge alone and in lockstep");
    };
    assert_eq!(a.to_string(), b.to_string());
    assert!(
        matches!(b, RunError::Diverged { step, .. } if *step > 100),
        "{b}"
    );
    let alone: Vec<RunResults> = alone.into_iter().filter_map(Result::ok).collect();
    let together: Vec<RunResults> = together.into_iter().filter_map(Result::ok).collect();
    assert_eq!(alone.len(), valid.len() - 1);
    assert_eq!(together.len(), valid.len() - 1);
    for (i, (a, b)) in alone.iter().zip(&together).enumerate() {
        assert_same_bits(a, b, &format!("case {i}"));
    }
    // The run passed impacts (so the comparison covers the contact's hard part) ...
    assert!(together[0].summary.contact_loss_count > 0);
    // ... the hanging sleeper refactorised inside the loop (two factorisations before it) ...
    assert!(together[6].summary.refactorisations > 2);
    // ... the stopped case stopped ...
    assert!(!together[stopped].summary.completed && together[stopped].summary.steps == 700);
    // ... and the cases of the shared track did share their sweeps, the others did not.
    for i in [0, 1, 2, 3, 4, 7, 8] {
        assert!(together[i].summary.lockstep_steps > 0, "case {i}");
    }
    for (i, r) in together.iter().enumerate() {
        assert!(r.summary.lockstep_steps <= r.summary.steps, "case {i}");
    }
    assert_eq!(together[5].summary.lockstep_steps, 0, "a track of its own");
    assert!(alone.iter().all(|r| r.summary.lockstep_steps == 0));
}
