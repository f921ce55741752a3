//! Benchmark of the reference case `zygiene2015` (MODEL.md §10) at the seed's discretisation
//! (Δt = 1e-6 s, NP = 1001, 0.56 s): wall time, time per step, and the ratio of a step to one
//! solve with the factorised banded matrix of the same model, both measured in this run.
//!
//! `cargo bench -p vtrack-core --bench reference` (set VTRACK_BENCH_DURATION=0.1 for a
//! shorter run).

mod common;

use common::{step_against_yardstick, Yardstick};
use std::time::Instant;
use vtrack_core::band::PairBand;
use vtrack_core::{results::ResultsCollector, step_count, Simulation};

fn main() {
    let mut cfg = vtrack_core::samples::reference();
    if let Ok(d) = std::env::var("VTRACK_BENCH_DURATION") {
        cfg.simulation.duration = d.parse().expect("VTRACK_BENCH_DURATION in seconds");
    }
    cfg.validate().expect("reference case is valid");
    let steps = step_count(&cfg);

    let t0 = Instant::now();
    let mut sim = Simulation::new(&cfg.validate().unwrap()).expect("static equilibrium");
    let setup = t0.elapsed().as_secs_f64();
    let mut res = ResultsCollector::new(&cfg, &sim.model, Some("zygiene2015"));

    // Each chunk of steps is counted in yardstick solves timed right after it (the machine's
    // speed drifts); the ratios are totals over the run.
    const CHUNK: usize = 2000;
    let mut yard = Yardstick::new();
    let st = step_against_yardstick(&mut sim, steps, CHUNK, &mut res, &mut yard);
    let (run, ratio, own_ratio) = (st.seconds, st.ratio, st.own_ratio);
    let (solve_1000, solve) = (st.yardstick, st.own_solve);
    let t2 = Instant::now();
    let out = res.finish(sim.stats(), run, true);
    let finish = t2.elapsed().as_secs_f64();
    let per_step = run / steps as f64;

    // Parts of a step timed alone: the right-hand side f + M p + C q (the sparse pair product)
    // next to the solve, on the model's own matrices.
    let n = sim.model.n;
    let mc = PairBand::new(&sim.model.mass, &sim.model.damping);
    let xz: Vec<f64> = (0..mc.input_len())
        .map(|i| (i as f64 * 0.1).sin())
        .collect();
    let mut y = vec![0.0; n];
    let product = common::median_time(20_001, || {
        mc.mul_add_into(std::hint::black_box(&xz), &sim.model.load, &mut y)
    });
    // The product and the solve as two passes, and fused in one (`BandLdlt::solve_product`).
    let fac = sim.factor();
    let two_passes = common::median_time(20_001, || {
        mc.mul_add_into(std::hint::black_box(&xz), &sim.model.load, &mut y);
        fac.solve_in_place(&mut y);
    });
    let fused = common::median_time(20_001, || {
        fac.solve_product(&mc, std::hint::black_box(&xz), &sim.model.load, &mut y)
    });
    // Four cases in lockstep on one factor: four fused product + solve passes against one
    // sweep with a lane per case (`BandLdlt::solve_product_lanes`).
    let histories: Vec<Vec<f64>> = (0..4)
        .map(|c| {
            (0..mc.input_len())
                .map(|i| ((i + 7 * c) as f64 * 0.01).cos())
                .collect()
        })
        .collect();
    let mut outs = vec![vec![0.0; n]; 4];
    let four_solves = common::median_time(20_001, || {
        for (h, o) in histories.iter().zip(outs.iter_mut()) {
            fac.solve_product(&mc, std::hint::black_box(h), &sim.model.load, o);
        }
    });
    let mut y4 = vec![0.0; 4 * n];
    let mut sweep_of = |lanes: usize| {
        common::median_time(20_001, || {
            let [o0, o1, o2, o3] = &mut outs[..] else {
                unreachable!()
            };
            fac.solve_product_lanes(
                &mc,
                std::array::from_fn(|c| std::hint::black_box(&histories[c][..])),
                lanes,
                &sim.model.load,
                [o0, o1, o2, o3],
                &mut y4,
            )
        })
    };
    let lockstep: Vec<f64> = (2..=4).map(&mut sweep_of).collect();

    let s = &out.summary;
    let st = sim.stats();
    println!(
        "vtrack reference benchmark (zygiene2015: dt = {:e} s, NP = {}, {} s)",
        cfg.simulation.time_step, cfg.contact.points, cfg.simulation.duration
    );
    println!(
        "  DOFs                               {n} (half-bandwidth {})",
        sim.model.half_bandwidth
    );
    println!("  steps                              {steps}");
    println!("  setup (model, Fourier tread, statics) {:.3} s", setup);
    println!("  time loop                          {:.3} s", run);
    println!("  results (spectra)                  {:.3} s", finish);
    println!(
        "  wall time                          {:.3} s",
        setup + run + finish
    );
    println!(
        "  time per step                      {:.2} us",
        per_step * 1e6
    );
    println!("  one banded solve (n = {n}, b = 7)  {:.2} us", solve * 1e6);
    println!(
        "  one banded solve (n = 1000, b = 8) {:.2} us",
        solve_1000 * 1e6
    );
    println!("  step / banded solve (same matrix)  {own_ratio:.2} (each chunk of {CHUNK} steps against solves timed next to it)");
    println!("  step / yardstick solve             {ratio:.2} (the same way; the issue's target: <= 1.2)");
    println!(
        "  right-hand side f + M p + C q      {:.2} us ({} stored pairs)",
        product * 1e6,
        mc.stored()
    );
    println!(
        "  product + solve: two passes, fused {:.2} us, {:.2} us",
        two_passes * 1e6,
        fused * 1e6
    );
    println!(
        "  cases in lockstep: fused solve alone {:.2} us a case; one sweep for 2, 3, 4 cases {:.2}, {:.2}, {:.2} us ({:.2}, {:.2}, {:.2} us a case)",
        four_solves / 4.0 * 1e6,
        lockstep[0] * 1e6,
        lockstep[1] * 1e6,
        lockstep[2] * 1e6,
        lockstep[0] / 2.0 * 1e6,
        lockstep[1] / 3.0 * 1e6,
        lockstep[2] / 4.0 * 1e6
    );
    println!(
        "  Newton iterations per step         {:.3} (max {})",
        st.newton_iterations as f64 / st.steps as f64,
        st.max_newton_iterations
    );
    println!(
        "  refactorisations                   {}",
        st.refactorisations
    );
    println!(
        "  cached A^-1 columns computed       {} (the recovery walks {:.0} of their {n} rows on average)",
        st.column_solves,
        st.column_rows as f64 / st.column_solves.max(1) as f64
    );
    println!(
        "  peak contact force                 {:.2} kN, {} contact losses",
        s.peak_contact_force_n / 1e3,
        s.contact_loss_count
    );
}
