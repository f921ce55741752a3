//! The travelling track window (issue 26) against the full-length track on the same run: the
//! contact force's peak and RMS within 0.5 %, each passed sleeper's largest pad force within
//! 1 % (the tolerances), on short versions of the reference flat case and of a random
//! FRA-4 run. The full-length comparisons (0.56 s reference, 200 m random) are in the README.

use vtrack_core::config::TrackWindow;
use vtrack_core::observer::Silent;
use vtrack_core::results::RunResults;
use vtrack_core::{presets, simulate, Config, RunOptions};

fn run(c: &Config) -> RunResults {
    simulate(&c.validate().unwrap(), &RunOptions::default(), &mut Silent).unwrap()
}

/// The run on the full track, then in a window of `bays` bays (None: the default), compared;
/// returns the windowed run.
fn against_full_track(mut c: Config, bays: Option<usize>, what: &str) -> RunResults {
    let full = run(&c);
    c.track.window = Some(TrackWindow {
        bays,
        ..TrackWindow::default()
    });
    let win = run(&c);
    compare(&full, &win, what);
    win
}

/// A case at Δt 1e-5 s and NP 201 (the reference discretisation's step, coarser points).
fn coarse(mut c: Config) -> Config {
    c.simulation.time_step = 1e-5;
    c.contact.points = 201;
    c
}

fn force(r: &RunResults) -> Vec<f64> {
    r.series.column("contact_force_n").unwrap()
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// RMS of the force about its mean (the dynamic part, what a window could get wrong).
fn dynamic_rms(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Compares a windowed run with the full track: returns the worst relative error of the
/// sleepers the wheels passed over (their largest pad force).
fn compare(full: &RunResults, win: &RunResults, what: &str) -> f64 {
    let (ff, fw) = (force(full), force(win));
    assert_eq!(ff.len(), fw.len());
    let peak = |x: &[f64]| x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let e_peak = peak(&fw) / peak(&ff) - 1.0;
    let e_rms = rms(&fw) / rms(&ff) - 1.0;
    let e_dyn = dynamic_rms(&fw) / dynamic_rms(&ff) - 1.0;
    assert!(e_peak.abs() < 5e-3, "{what}: peak {e_peak:e}");
    assert!(e_rms.abs() < 5e-3, "{what}: RMS {e_rms:e}");
    assert!(e_dyn.abs() < 5e-3, "{what}: dynamic RMS {e_dyn:e}");
    let w = win.summary.window.as_ref().expect("a window summary");
    assert!(w.shifts > 5, "{what}: the window moved {} bays", w.shifts);
    // The sleepers under the wheels' travel, away from the ends of the full track (whose held
    // ends shape their own neighbourhood).
    let x: Vec<f64> = full.series.column("wheel_position_m").unwrap();
    let (x0, x1) = (x[0], x[x.len() - 1]);
    let mut worst: f64 = 0.0;
    for s in &full.summary.sleepers {
        if s.x_m < x0 || s.x_m > x1 {
            continue;
        }
        let t = win
            .summary
            .sleepers
            .iter()
            .find(|p| p.index == s.index)
            .unwrap_or_else(|| panic!("{what}: sleeper {} missing", s.index));
        assert_eq!(t.x_m, s.x_m);
        worst = worst.max((t.peak_pad_force_n / s.peak_pad_force_n - 1.0).abs());
    }
    assert!(worst < 1e-2, "{what}: sleeper peak pad force {worst:e}");
    worst
}

/// The reference flat case (shortened to two flat impacts, Δt 1e-5 s, NP 201) on its 40-bay
/// track, and in a 30-bay window that moves along it.
#[test]
fn the_window_reproduces_the_full_track_under_a_flat() {
    let win = against_full_track(coarse(presets::zygiene2015()), Some(30), "reference flat");
    // Every sleeper the window held has its static force and peak.
    assert!(win
        .summary
        .sleepers
        .iter()
        .all(|s| s.peak_pad_force_n.is_finite()));
}

/// Voided sleepers (`hanging-sleepers`: 1.5 mm ballast gaps under sleepers 19–21, where the
/// largest impact lands) enter the window with their own gaps: the moves that bring them in
/// change the operator and refactorise, and the result is the full track's.
#[test]
fn sleepers_with_their_own_properties_enter_the_window_with_them() {
    let c = coarse(presets::preset("hanging-sleepers").unwrap());
    let win = against_full_track(c, Some(30), "hanging sleepers");
    assert!(win.summary.window.unwrap().shift_refactorisations > 0);
}

/// A round wheel on FRA class 4 at 100 km/h over 100 bays (54 m, 28 m of travel), in the
/// default window (45 bays for 40 dB); the same seed, hence the same profile, on both.
#[test]
fn the_window_reproduces_the_full_track_on_random_irregularity() {
    let mut c = coarse(presets::random_track());
    c.simulation.time_step = 2e-5;
    c.simulation.duration = 1.0;
    c.track.bays = 100;
    let win = against_full_track(c, None, "FRA 4");
    // A uniform track: no move changes the operator (no refactorisation on a shift).
    let w = win.summary.window.unwrap();
    assert_eq!(w.shift_refactorisations, 0, "{w:?}");
    assert!(w.bays < 100, "{w:?}");
}

/// Bays beyond what the full model may hold are refused without a window and accepted with
/// one; the model then has the window's DOFs whatever the track's length.
#[test]
fn a_long_track_needs_a_window_and_then_costs_the_window() {
    let mut c = presets::random_track();
    c.track.bays = 20_000;
    c.simulation.duration = 1e-4;
    c.simulation.time_step = 1e-5;
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("track.bays") && e.contains("track.window"),
        "{e}"
    );
    c.track.window = Some(TrackWindow {
        bays: Some(40),
        ..TrackWindow::default()
    });
    let r = run(&c);
    let short = {
        let mut s = presets::random_track();
        s.simulation.duration = 1e-4;
        s.simulation.time_step = 1e-5;
        run(&s)
    };
    assert_eq!(r.summary.dofs, short.summary.dofs);
}

/// A measured rail profile beyond the old bound of 10⁶ points (2·10⁶ points 1 mm apart over
/// 2 km of track) is accepted, held compactly, and shapes the run in the window.
#[test]
fn a_long_measured_profile_runs_in_the_window() {
    let mut c = presets::zygiene2015_smooth();
    c.track.bays = 3700;
    c.track.window = Some(TrackWindow {
        bays: Some(24),
        ..TrackWindow::default()
    });
    c.simulation.time_step = 2e-5;
    c.simulation.duration = 0.05;
    c.contact.points = 201;
    c.vehicle.start_position = Some(1000.0);
    let smooth = run(&c);
    // A 1 mm-deep undulation of 0.5 m wavelength.
    c.rail_geometry.points = (0..2_000_001)
        .map(|i| {
            let x = i as f64 * 1e-3;
            [x, 0.5e-3 * (std::f64::consts::TAU * x / 0.5).sin()]
        })
        .collect();
    let wavy = run(&c);
    let peak = |r: &RunResults| force(r).iter().cloned().fold(0.0, f64::max);
    // 1.4 m of travel over 1 mm of corrugation at 100 km/h (55 Hz): the force swings.
    assert!(
        peak(&wavy) > 1.3 * peak(&smooth),
        "{} vs {}",
        peak(&wavy),
        peak(&smooth)
    );
}
