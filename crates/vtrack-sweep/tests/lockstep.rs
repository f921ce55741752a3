//! A sweep run in lockstep (`Options::lockstep`) commits the rows it commits one case at a
//! time: the same cases, statuses, errors and outputs bit for bit (wall time and the count of
//! shared steps aside), through the rounds of a peak-placed sweep (pilot, then own run),
//! invalid cases (done before any round) and a last batch shorter than the others; and the
//! cases of one track do share their sweeps.

use std::path::PathBuf;
use vtrack_sweep::{Definition, Options, Sweep};

fn run(s: &Sweep, jobs: usize, lockstep: usize) -> Vec<vtrack_sweep::exec::Row> {
    let dir: PathBuf = std::env::temp_dir().join(format!(
        "vtrack-lockstep-{}-{jobs}-{lockstep}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = Options {
        jobs,
        lockstep,
        ..Options::default()
    };
    vtrack_sweep::run(s, &dir, &opts, &|_| {}).unwrap();
    let rows = vtrack_sweep::exec::rows(s, &dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    rows
}

#[test]
fn a_sweep_in_lockstep_commits_the_rows_of_one_case_at_a_time() {
    let d = Definition::from_toml(
        r#"
        preset = "zygiene2015"
        mode = "impact"
        impact_position = "peak"
        impact_bay_fraction = 0.25
        [[axis]]
        key = "vehicle.speed_kmh"
        values = [-10, 40, 80, 120]
        [[axis]]
        key = "flat.length_mm"
        values = [60, 100]
        "#,
        "test",
    )
    .unwrap();
    let mut base = vtrack_core::presets::zygiene2015();
    base.simulation.time_step = 2e-5;
    base.contact.points = 201;
    let s = Sweep::new(d, base).unwrap();
    assert_eq!(s.invalid().len(), 2, "the two cases at -10 km/h");
    let alone = run(&s, 1, 1);
    // Batches of three: 8 cases make batches of 3, 3 and 2.
    let together = run(&s, 2, 3);
    assert_eq!(alone.len(), 8);
    assert_eq!(together.len(), 8);
    let bookkeeping = ["wall_time_s", "lockstep_steps"];
    let mut shared = 0.0;
    for (a, b) in alone.iter().zip(&together) {
        assert_eq!(
            (&a.id, &a.status, &a.error, &a.inputs),
            (&b.id, &b.status, &b.error, &b.inputs)
        );
        assert_eq!(a.outputs.len(), b.outputs.len());
        for (k, x) in &a.outputs {
            if bookkeeping.contains(&k.as_str()) {
                continue;
            }
            let y = &b.outputs[k];
            assert_eq!(
                x.map(f64::to_bits),
                y.map(f64::to_bits),
                "case {} output {k}: {x:?} against {y:?}",
                a.index
            );
        }
        if a.status == "ok" {
            assert_eq!(a.outputs["lockstep_steps"], Some(0.0), "one at a time");
            shared += b.outputs["lockstep_steps"].unwrap();
        }
    }
    assert!(shared > 0.0, "no case shared a sweep in lockstep");
    // Every valid case made its pilot and its own run, each in a round of the batch.
    let runs: Vec<f64> = together
        .iter()
        .filter_map(|r| r.outputs.get("placement_runs").copied().flatten())
        .collect();
    assert!(
        runs.len() == 6 && runs.iter().all(|&r| r >= 2.0),
        "{runs:?}"
    );
}
