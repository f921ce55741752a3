//! Convergence of the reference case in the time step and the number of contact points
//! (issue "full simulator", Done when): peak contact force and contact-loss durations at
//! (Δt, NP) = (1e-5 s, 1001), (1e-6 s, 1001), (1e-6 s, 401) over the whole 0.56 s.
//!
//! `cargo run --release -p vtrack-core --example convergence` (about a minute).

use vtrack_core::{observer::Silent, presets, simulate, RunOptions};

fn main() {
    let cases = [(1e-5, 1001), (1e-6, 1001), (1e-6, 401)];
    let mut rows = Vec::new();
    println!(
        "{:>8} {:>6} {:>14} {:>7} {:>16} {:>9}",
        "dt_s", "NP", "peak_force_kN", "losses", "mean_loss_ms", "wall_s"
    );
    for (dt, np) in cases {
        let mut c = presets::zygiene2015();
        c.simulation.time_step = dt;
        c.contact.points = np;
        c.validate().expect("valid");
        let s = simulate(
            &c.validate().expect("valid"),
            &RunOptions {
                label: Some("zygiene2015".into()),
                ..RunOptions::default()
            },
            &mut Silent,
        )
        .expect("run")
        .summary;
        let mean = s.contact_losses.iter().map(|l| l.duration_s).sum::<f64>()
            / s.contact_loss_count.max(1) as f64;
        println!(
            "{:>8.0e} {:>6} {:>14.2} {:>7} {:>16.4} {:>9.1}",
            dt,
            np,
            s.peak_contact_force_n / 1e3,
            s.contact_loss_count,
            mean * 1e3,
            s.wall_time_s
        );
        rows.push((
            s.peak_contact_force_n,
            s.contact_losses
                .iter()
                .map(|l| l.duration_s)
                .collect::<Vec<_>>(),
        ));
    }
    let rel = |a: f64, b: f64| 100.0 * (a / b - 1.0).abs();
    let worst_loss = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| rel(*x, *y))
            .fold(0.0, f64::max)
    };
    println!(
        "dt 1e-5 -> 1e-6 (NP 1001): peak {:.2} %, loss durations {:.2} % (limits 1 %, 5 %)",
        rel(rows[0].0, rows[1].0),
        worst_loss(&rows[0].1, &rows[1].1)
    );
    println!(
        "NP 401 -> 1001 (dt 1e-6): peak {:.2} % (limit 1 %)",
        rel(rows[2].0, rows[1].0)
    );
}
