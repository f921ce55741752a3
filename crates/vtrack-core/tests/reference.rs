//! The reference case `zygiene2015` against the claims of the dissertation summary as MODEL.md
//! §10 says this model class reproduces them, at a test-friendly discretisation (Δt = 1e-5 s,
//! NP = 401), and the convergence of the impact in Δt and NP.

mod common;
use common::simulate;
use vtrack_core::{presets, results::Summary, Config};

fn reference(dt: f64, np: usize, duration: f64) -> Config {
    let mut c = presets::zygiene2015();
    c.simulation.time_step = dt;
    c.contact.points = np;
    c.simulation.duration = duration;
    c.simulation.output_interval = 1e-4;
    c.validate().unwrap();
    c
}

fn c_ref() -> Config {
    reference(1e-5, 401, 0.56)
}

fn summary(c: &Config) -> Summary {
    simulate(c, None).unwrap().summary
}

#[test]
fn reference_case_reproduces_the_summary_claims() {
    let s = summary(&reference(1e-5, 401, 0.56));
    // One flat impact per revolution of 2π·0.495 m / 27.78 m/s = 0.112 s: 5 losses in 0.56 s.
    assert_eq!(s.contact_loss_count, 5, "{:?}", s.contact_losses);
    for (k, l) in s.contact_losses.iter().enumerate() {
        // The flat centre reaches the contact at (k + ½)·0.11197 s; the loss starts before it.
        let t_pass = (k as f64 + 0.5) * 2.0 * std::f64::consts::PI * 0.495 / (100.0 / 3.6);
        assert!(
            l.start_s < t_pass && l.end_s > t_pass - 1e-3,
            "{l:?} vs {t_pass}"
        );
        // MODEL.md §10: ~1.6 ms in this model class (the summary says 0.3 ms).
        assert!(l.duration_s > 1.0e-3 && l.duration_s < 2.5e-3, "{l:?}");
        // Each loss is caused by the flat, with the wheel where the flat passes then.
        assert_eq!(l.defect, Some(0));
        let x_pass = c_ref().start_position() + (100.0 / 3.6) * t_pass;
        assert!(
            (l.wheel_position_m - x_pass).abs() < 0.05,
            "{l:?} vs {x_pass}"
        );
    }
    assert_eq!(s.impacts.len(), 5);
    for i in &s.impacts {
        assert!(i.bay_fraction.abs() <= 0.5 + 1e-12);
        assert!((i.bay_fraction * 0.5435 - i.offset_from_sleeper_m).abs() < 1e-12);
    }
    // The largest impact loads a cone of sleepers: at least three consecutive sleepers on each
    // side of the most loaded one rise by ≥ 5 % of the largest rise (issue, Done when).
    let big = s
        .impacts
        .iter()
        .max_by(|a, b| a.peak_contact_force_n.total_cmp(&b.peak_contact_force_n))
        .unwrap();
    let inc = &big.sleeper_force_increase;
    let (imax, top) = inc
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.increase_n.total_cmp(&b.1.increase_n))
        .unwrap();
    let thr = 0.05 * top.increase_n;
    for side in [-1isize, 1] {
        for d in 1..=3isize {
            let j = imax as isize + side * d;
            assert!(
                j >= 0 && (j as usize) < inc.len(),
                "cone runs off the ±8 window"
            );
            assert!(
                inc[j as usize].increase_n >= thr,
                "sleeper {} rises {} < 5 % of {}",
                inc[j as usize].index,
                inc[j as usize].increase_n,
                top.increase_n
            );
        }
    }
    // m1 on the contact and rim springs: the acceleration spectrum peaks near the seed's 1006 Hz.
    let f = s.wheel_acceleration_spectrum_peak_hz.unwrap();
    assert!(
        (900.0..=1100.0).contains(&f),
        "m1 acceleration peak at {f} Hz"
    );
    // A 1-D bound: the whole-run one-sided amplitude spectrum cannot exceed (2/N)Σ|F − F̄|,
    // ≈ 17 kN here (MODEL.md §10), so the summary's 40 kN is not a whole-run amplitude.
    assert!(s.contact_force_spectrum_peak_n.unwrap() < 17e3);
    assert!(
        s.dynamic_factor > 2.0 && s.dynamic_factor < 5.0,
        "{}",
        s.dynamic_factor
    );
}

#[test]
fn impact_converges_in_time_step_and_contact_points() {
    // First impact only (flat passes at 0.056 s).
    let coarse = summary(&reference(1e-5, 401, 0.07));
    let fine = summary(&reference(5e-6, 401, 0.07));
    let dense = summary(&reference(1e-5, 1001, 0.07));
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(coarse.peak_contact_force_n, fine.peak_contact_force_n) < 0.01,
        "{} vs {}",
        coarse.peak_contact_force_n,
        fine.peak_contact_force_n
    );
    assert!(
        rel(coarse.peak_contact_force_n, dense.peak_contact_force_n) < 0.01,
        "{} vs {}",
        coarse.peak_contact_force_n,
        dense.peak_contact_force_n
    );
    assert_eq!(coarse.contact_loss_count, 1);
    assert_eq!(fine.contact_loss_count, 1);
    let (a, b) = (
        coarse.contact_losses[0].duration_s,
        fine.contact_losses[0].duration_s,
    );
    assert!(rel(a, b) < 0.05, "{a} vs {b}");
}

/// The reference case at the README's Δt = 1e-5 s with its own NP = 1001: the peak is pinned
/// (recorded before the "one house" refactor, which must change no result), and the
/// solver's counters are pinned to a band, so that a change making Newton or the active set
/// work harder fails here and not only in a benchmark (russell's practice).
#[test]
fn reference_summary_and_solver_counters_are_pinned() {
    let mut c = presets::zygiene2015();
    c.simulation.time_step = 1e-5;
    let s = summary(&c);
    // Pinned to the bit until the step kernels of issue 14 (fused multiply–adds, sums in
    // another order): since then equal within 1e-9 relative (the bound for a changed
    // arithmetic order; measured 1.4e-10), on any processor with or without FMA.
    let peak = s.peak_contact_force_n;
    assert!(
        (peak / 321790.974503944 - 1.0).abs() < 1e-9,
        "peak {peak} moved from the pinned 321790.974503944 N"
    );
    assert_eq!(s.steps, 56_000);
    assert_eq!(s.contact_loss_count, 5);
    // Measured 2.0000536 iterations per step, at most 3, 3 factorisations (statics, dynamics,
    // one rebase), no loose step; 1.99491 since the candidate points are trimmed by their own
    // gap (issue 14: fewer points entering and leaving the patch between iterations).
    assert!(
        (1.99..=2.01).contains(&s.newton_iterations_mean),
        "{}",
        s.newton_iterations_mean
    );
    assert!(s.newton_iterations_max <= 4, "{}", s.newton_iterations_max);
    assert!(
        (2..=6).contains(&s.refactorisations),
        "{}",
        s.refactorisations
    );
    assert_eq!(s.newton_loose_steps, 0);
}
