//! Cost of a step against the size of the problem (issue 14, item 2), and the set-up and
//! result costs a short sweep case pays once (item 5).
//!
//! Each row runs the reference case (`zygiene2015`, Δt = 1e-6 s) with one thing changed, for
//! `VTRACK_SCALING_STEPS` steps (default 6000, rolling on the round part of the wheel before
//! the flat arrives, so that every row does the same physics), and reports µs per step and the
//! step in units of the fixed yardstick solve (1000 DOF, half-bandwidth 8, plain LDLᵀ) timed
//! next to each chunk of steps. Each group is fitted by a line in its work measure (DOFs for
//! the track and mesh rows, contact points for the NP rows) and every row's distance from the
//! line is printed: a linear cost keeps them all small.
//!
//! `cargo bench -p vtrack-core --bench scaling`

mod common;

use common::{step_against_yardstick, Yardstick};
use std::time::Instant;
use vtrack_core::config::Config;
use vtrack_core::{presets, results::ResultsCollector, Simulation};

struct Row {
    label: String,
    dofs: usize,
    half_bandwidth: usize,
    us_per_step: f64,
    ratio: f64,
    setup_ms: f64,
    finish_ms: f64,
    newton: f64,
}

fn measure(label: &str, cfg: Config, steps: usize, yard: &mut Yardstick) -> Row {
    measure_at(label, cfg, steps, 1e-6, yard)
}

fn measure_at(label: &str, mut cfg: Config, steps: usize, dt: f64, yard: &mut Yardstick) -> Row {
    cfg.simulation.time_step = dt;
    cfg.simulation.duration = steps as f64 * dt;
    let valid = cfg.validate().unwrap_or_else(|e| panic!("{label}: {e}"));
    let t0 = Instant::now();
    let mut sim = Simulation::new(&valid).expect("static equilibrium");
    let setup = t0.elapsed().as_secs_f64();
    let mut res = ResultsCollector::new(&valid, &sim.model, None);
    let st = step_against_yardstick(&mut sim, steps, 1000, &mut res, yard);
    let t1 = Instant::now();
    let out = res.finish(sim.stats(), st.seconds, true);
    let finish = t1.elapsed().as_secs_f64();
    std::hint::black_box(out);
    Row {
        label: label.to_string(),
        dofs: sim.model.n,
        half_bandwidth: sim.model.half_bandwidth,
        us_per_step: st.seconds / steps as f64 * 1e6,
        ratio: st.ratio,
        setup_ms: setup * 1e3,
        finish_ms: finish * 1e3,
        newton: sim.stats().newton_iterations as f64 / steps as f64,
    }
}

/// Prints a group with the least-squares line ratio = α + β·work over its rows and each
/// row's distance from it: a cost linear in the work keeps every row close to the line.
fn print_group(title: &str, unit: &str, rows: &[Row], work: &[f64]) {
    let m = rows.len() as f64;
    let (sx, sy) = (
        work.iter().sum::<f64>(),
        rows.iter().map(|r| r.ratio).sum::<f64>(),
    );
    let sxx: f64 = work.iter().map(|w| w * w).sum();
    let sxy: f64 = rows.iter().zip(work).map(|(r, w)| r.ratio * w).sum();
    let beta = (m * sxy - sx * sy) / (m * sxx - sx * sx);
    let alpha = (sy - beta * sx) / m;
    println!("\n{title}: ratio = {alpha:.3} + {beta:.3e} x {unit}");
    println!(
        "  {:<24} {:>6} {:>3} {:>9} {:>8} {:>8} {:>7} {:>7} {:>9} {:>9}",
        "case", "DOFs", "hb", "us/step", "ratio", "line", "off", "Newton", "setup ms", "finish ms"
    );
    let mut worst = 0.0f64;
    for (r, w) in rows.iter().zip(work) {
        let line = alpha + beta * w;
        let off = r.ratio / line - 1.0;
        worst = worst.max(off.abs());
        println!(
            "  {:<24} {:>6} {:>3} {:>9.2} {:>8.3} {:>8.3} {:>6.1}% {:>7.3} {:>9.2} {:>9.2}",
            r.label,
            r.dofs,
            r.half_bandwidth,
            r.us_per_step,
            r.ratio,
            line,
            off * 100.0,
            r.newton,
            r.setup_ms,
            r.finish_ms
        );
    }
    println!("  every row within {:.0} % of the line", worst * 100.0);
}

fn print_rows(title: &str, rows: &[Row]) {
    println!("\n{title}");
    println!(
        "  {:<24} {:>6} {:>3} {:>9} {:>8} {:>7} {:>9} {:>9}",
        "case", "DOFs", "hb", "us/step", "ratio", "Newton", "setup ms", "finish ms"
    );
    for r in rows {
        println!(
            "  {:<24} {:>6} {:>3} {:>9.2} {:>8.3} {:>7.3} {:>9.2} {:>9.2}",
            r.label,
            r.dofs,
            r.half_bandwidth,
            r.us_per_step,
            r.ratio,
            r.newton,
            r.setup_ms,
            r.finish_ms
        );
    }
}

fn main() {
    let steps: usize = std::env::var("VTRACK_SCALING_STEPS")
        .ok()
        .map(|s| s.parse().expect("VTRACK_SCALING_STEPS: a step count"))
        .unwrap_or(6000);
    let mut yard = Yardstick::new();
    println!(
        "vtrack scaling benchmark: {steps} steps of 1e-6 s per row; yardstick solve {:.2} us",
        yard.time(2001) * 1e6
    );

    // Track length.
    let mut rows = vec![];
    for bays in [20, 40, 80, 160] {
        let mut c = presets::zygiene2015();
        c.track.bays = bays;
        rows.push(measure(&format!("{bays} bays"), c, steps, &mut yard));
    }
    let work: Vec<f64> = rows.iter().map(|r| r.dofs as f64).collect();
    print_group("track length (reference otherwise)", "DOFs", &rows, &work);

    // Elements per bay.
    let mut rows = vec![];
    for e in [1, 2, 4, 7, 14, 28] {
        let mut c = presets::zygiene2015();
        c.rail.elements_per_bay = e;
        let plural = if e == 1 { "" } else { "s" };
        rows.push(measure(
            &format!("{e} element{plural}/bay"),
            c,
            steps,
            &mut yard,
        ));
    }
    let work: Vec<f64> = rows.iter().map(|r| r.dofs as f64).collect();
    print_group(
        "rail mesh (reference: 14 elements per bay)",
        "DOFs",
        &rows,
        &work,
    );

    // Contact points.
    let mut rows = vec![];
    let nps = [101usize, 401, 1001, 4001];
    for np in nps {
        let mut c = presets::zygiene2015();
        c.contact.points = np;
        rows.push(measure(&format!("NP {np}"), c, steps, &mut yard));
    }
    let work: Vec<f64> = nps.iter().map(|&n| n as f64).collect();
    print_group("contact points (reference otherwise)", "NP", &rows, &work);

    // Long tracks at a sweep's time step: at Δt = 1e-5 s a flexibility column reaches further
    // along the track than at 1e-6 s, and the factor and the columns outgrow the cache.
    let mut rows = vec![];
    for bays in [160, 320, 580] {
        let mut c = presets::zygiene2015();
        c.track.bays = bays;
        rows.push(measure_at(
            &format!("{bays} bays, dt 1e-5 s"),
            c,
            steps / 2,
            1e-5,
            &mut yard,
        ));
    }
    let work: Vec<f64> = rows.iter().map(|r| r.dofs as f64).collect();
    print_group(
        "long tracks (dt = 1e-5 s, half the steps)",
        "DOFs",
        &rows,
        &work,
    );

    // Model families (no common work measure: the ratios side by side).
    let mut rows = vec![];
    let mut shear = presets::zygiene2015();
    shear.track.ballast_shear = Some(vtrack_core::config::BallastShear {
        stiffness: 7.84e7,
        damping: 8.0e4,
    });
    for (label, c) in [
        ("four-mass (reference)", presets::zygiene2015()),
        ("single mass", presets::single_mass()),
        ("bogie (two wheels)", presets::bogie()),
        ("Timoshenko rail", presets::timoshenko()),
        ("ballast shear", shear),
    ] {
        rows.push(measure(label, c, steps, &mut yard));
    }
    print_rows("model family (reference track)", &rows);
}
