//! Sweep throughput: the `fig-s43` preset (72 impact cases) one at a time and in lockstep
//! (issue 14 item 4), with one worker and with all cores, as cases per minute (per core), the
//! lockstep gain and the parallel speed-up, the tables checked identical; and where a case's
//! time goes (set-up and statics against stepping), measured on one case of each speed.
//! `cargo bench -p vtrack-sweep` (set VTRACK_BENCH_PRESET to bench another preset).

use std::time::Instant;
use vtrack_sweep::{definition, Options, Sweep};

fn main() {
    let name = std::env::var("VTRACK_BENCH_PRESET").unwrap_or_else(|_| "fig-s43".into());
    let d = definition::preset(&name).expect("preset");
    let mut base = vtrack_core::presets::zygiene2015();
    vtrack_io::load::apply_sets(&mut base, &d.set).expect("sets");
    let sweep = Sweep::new(d, base).expect("sweep");
    let n = sweep.cases.len();
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    // One at a time (lockstep 1) and in lockstep (4 cases a worker), with one worker and with
    // every core; the rows of the two compared output by output.
    let mut rates = Vec::new();
    let mut tables = Vec::new();
    for jobs in [1, cores] {
        for lockstep in [1, vtrack_core::lockstep::LANES] {
            let dir = std::env::temp_dir().join(format!(
                "vtrack-bench-{}-{jobs}-{lockstep}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            let opts = Options {
                jobs,
                lockstep,
                ..Options::default()
            };
            let t0 = Instant::now();
            let out = vtrack_sweep::run(&sweep, &dir, &opts, &|_| {}).expect("run");
            let s = t0.elapsed().as_secs_f64();
            let per_min = n as f64 / s * 60.0;
            let rows = vtrack_sweep::exec::rows(&sweep, &dir).expect("rows");
            let shared: f64 = rows
                .iter()
                .filter_map(|r| r.outputs.get("lockstep_steps").copied().flatten())
                .sum();
            let steps: f64 = rows
                .iter()
                .filter_map(|r| r.outputs.get("steps").copied().flatten())
                .sum();
            println!(
                "{name}: {n} cases, --jobs {jobs} --lockstep {lockstep}: {s:.1} s, {per_min:.0} cases/min, \
                 {:.0} cases/min per core ({} failed, {:.0} % of steps in shared sweeps)",
                per_min / jobs as f64,
                out.status.failed,
                100.0 * shared / steps.max(1.0)
            );
            rates.push((jobs, lockstep, per_min));
            tables.push(rows);
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
    let rate = |j: usize, l: usize| {
        rates
            .iter()
            .find(|r| r.0 == j && r.1 == l)
            .map_or(f64::NAN, |r| r.2)
    };
    let lanes = vtrack_core::lockstep::LANES;
    println!(
        "lockstep gain (cases per second per core, in lockstep against one at a time): {:.2} with one worker, {:.2} with {cores}",
        rate(1, lanes) / rate(1, 1),
        rate(cores, lanes) / rate(cores, 1)
    );
    if cores > 1 {
        println!(
            "parallel speed-up {:.2} on {cores} cores (one at a time), {:.2} (lockstep)",
            rate(cores, 1) / rate(1, 1),
            rate(cores, lanes) / rate(1, lanes)
        );
    }
    // Identical results: every output of every case, bit for bit, but the wall time and the
    // count of shared steps.
    let bookkeeping = ["wall_time_s", "lockstep_steps"];
    let mut compared = 0;
    for rows in &tables[1..] {
        for (a, b) in tables[0].iter().zip(rows) {
            assert_eq!((&a.id, &a.status), (&b.id, &b.status));
            for (k, x) in &a.outputs {
                if !bookkeeping.contains(&k.as_str()) {
                    assert_eq!(
                        x.map(f64::to_bits),
                        b.outputs[k].map(f64::to_bits),
                        "case {} output {k}",
                        a.index
                    );
                    compared += 1;
                }
            }
        }
    }
    println!(
        "results: the {} runs' tables identical bit for bit ({compared} outputs compared)",
        tables.len()
    );
    // Where the time of a case goes: set-up (model build, tread tabulation, factorisation,
    // statics) against the whole simulate call, for the slowest and fastest speed.
    let first_at = |v: f64| {
        sweep
            .cases
            .iter()
            .flatten()
            .find(|c| c.config.vehicle.speed_kmh == v)
    };
    for c in [10.0, 120.0].into_iter().filter_map(first_at) {
        let t0 = Instant::now();
        let sim = vtrack_core::Simulation::new(&c.config).expect("statics");
        let setup = t0.elapsed().as_secs_f64();
        drop(sim);
        let t1 = Instant::now();
        let r = vtrack_core::simulate(
            &c.config,
            &vtrack_core::RunOptions {
                record: vtrack_core::Record::Summary,
                ..Default::default()
            },
            &mut vtrack_core::observer::Silent,
        )
        .expect("run");
        let total = t1.elapsed().as_secs_f64();
        println!(
            "case at {} km/h: {} steps, set-up and statics {:.1} ms ({:.0} %), stepping {:.1} ms, {:.2} µs/step",
            c.config.vehicle.speed_kmh,
            r.summary.steps,
            setup * 1e3,
            100.0 * setup / total,
            (total - setup) * 1e3,
            (total - setup) / r.summary.steps.max(1) as f64 * 1e6
        );
    }
}
