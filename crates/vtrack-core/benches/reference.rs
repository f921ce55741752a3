//! Benchmark of the reference case `zygiene2015` (MODEL.md §10) at the seed's discretisation
//! (Δt = 1e-6 s, NP = 1001, 0.56 s): wall time, time per step, and the ratio of a step to one
//! solve with the factorised banded matrix of the same model, both measured in this run.
//!
//! `cargo bench -p vtrack-core --bench reference` (set VTRACK_BENCH_DURATION=0.1 for a
//! shorter run).

use std::hint::black_box;
use std::time::Instant;
use vtrack_core::band::{BandLdlt, SymBand};
use vtrack_core::{presets, results::ResultsCollector, step_count, Simulation};

/// Median time of `reps` calls of `f`, seconds.
fn median_time(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let mut cfg = presets::zygiene2015();
    if let Ok(d) = std::env::var("VTRACK_BENCH_DURATION") {
        cfg.simulation.duration = d.parse().expect("VTRACK_BENCH_DURATION in seconds");
    }
    cfg.validate().expect("reference case is valid");
    let steps = step_count(&cfg);

    let t0 = Instant::now();
    let mut sim = Simulation::new(&cfg.validate().unwrap()).expect("static equilibrium");
    let setup = t0.elapsed().as_secs_f64();
    let mut res = ResultsCollector::new(&cfg, &sim.model, Some("zygiene2015"));

    // The yardstick: a 1000-DOF system of half-bandwidth 8, solved by the plain
    // substitutions (fixed: it does not follow the solver's kernels).
    let mut a = SymBand::zeros(1000, 8);
    for i in 0..1000 {
        a.add(i, i, 20.0);
        for k in 1..=8 {
            if i + k < 1000 {
                a.add(i, i + k, 1.0 / (1.0 + k as f64));
            }
        }
    }
    let f = BandLdlt::factor(&a).unwrap();
    let mut y = vec![1.0; 1000];
    let n = sim.model.n;
    let mut x: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();

    // The run in chunks, each followed by a few yardstick and own solves: this machine is
    // shared and its speed drifts, so each chunk's time is counted in units of the solves
    // measured next to it (median of 15), and the ratio is the total over the run.
    const CHUNK: usize = 2000;
    let (mut run, mut done) = (0.0, 0);
    let (mut ratios, mut own_ratios, mut yard, mut own) = (vec![], vec![], vec![], vec![]);
    while done < steps {
        let k = CHUNK.min(steps - done);
        let t1 = Instant::now();
        sim.run(k, &mut res).expect("reference run");
        let dt = t1.elapsed().as_secs_f64();
        run += dt;
        done += k;
        let ys = median_time(15, || f.solve_textbook(black_box(&mut y)));
        let os = median_time(15, || sim.factor().solve_in_place(black_box(&mut x)));
        // Steps of this chunk in units of the solves measured next to it.
        ratios.push(dt / ys);
        own_ratios.push(dt / os);
        yard.push(ys);
        own.push(os);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let ratio = ratios.iter().sum::<f64>() / steps as f64;
    let own_ratio = own_ratios.iter().sum::<f64>() / steps as f64;
    let solve_1000 = median(&mut yard);
    let solve = median(&mut own);
    let t2 = Instant::now();
    let out = res.finish(sim.stats(), run, true);
    let finish = t2.elapsed().as_secs_f64();
    let per_step = run / steps as f64;

    let s = &out.summary;
    let st = sim.stats();
    println!(
        "vtrack reference benchmark (zygiene2015: dt = {:e} s, NP = {}, {} s)",
        cfg.simulation.time_step, cfg.contact.points, cfg.simulation.duration
    );
    println!("  DOFs                               {n}");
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
        "  Newton iterations per step         {:.3} (max {})",
        st.newton_iterations as f64 / st.steps as f64,
        st.max_newton_iterations
    );
    println!(
        "  refactorisations                   {}",
        st.refactorisations
    );
    println!("  cached A^-1 columns computed       {}", st.column_solves);
    println!(
        "  peak contact force                 {:.2} kN, {} contact losses",
        s.peak_contact_force_n / 1e3,
        s.contact_loss_count
    );
}
