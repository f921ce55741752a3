//! Sweep throughput: the `fig-s43` preset (72 impact cases) with one worker and with all
//! cores, as cases per minute and the parallel efficiency; and where a case's time goes
//! (set-up and statics against stepping), measured on one case of each speed.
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
    let mut rates = Vec::new();
    for jobs in [1, cores] {
        let dir = std::env::temp_dir().join(format!("vtrack-bench-{}-{jobs}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let opts = Options {
            jobs,
            ..Options::default()
        };
        let t0 = Instant::now();
        let out = vtrack_sweep::run(&sweep, &dir, &opts, &|_| {}).expect("run");
        let s = t0.elapsed().as_secs_f64();
        let per_min = n as f64 / s * 60.0;
        println!(
            "{name}: {n} cases, --jobs {jobs}: {s:.1} s, {per_min:.0} cases/min ({} failed)",
            out.status.failed
        );
        rates.push(per_min);
        let _ = std::fs::remove_dir_all(&dir);
    }
    if rates.len() == 2 && cores > 1 {
        println!(
            "parallel speed-up {:.2} on {cores} cores, efficiency {:.0} %",
            rates[1] / rates[0],
            100.0 * rates[1] / rates[0] / cores as f64
        );
    }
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
