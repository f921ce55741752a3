//! Resuming a sweep never loses or mislabels a case (hardening, second round, defect 1): for
//! random definitions, random kills (committed files deleted at random) and random edits of
//! the definition (values added in front or at the end, removed, reordered, repeated), the
//! table after the resume equals the table of an uninterrupted sweep of the final definition,
//! and every planned case appears once under its plan index. Also: an axis the mode overrides
//! (two planned cases, one configuration) gives two rows, and a damaged or foreign file in
//! `cases/` is not taken as committed.

use std::path::{Path, PathBuf};
use vtrack_sweep::exec::{read_committed, rows};
use vtrack_sweep::plan::SplitMix;
use vtrack_sweep::row::Row;
use vtrack_sweep::{Definition, Options, Sweep};

/// A sweep of short runs (2 ms of the smooth reference case): milliseconds a case.
fn sweep(speeds: &[u32], lengths: &[u32]) -> Sweep {
    let list = |v: &[u32]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let text = format!(
        r#"
        preset = "zygiene2015"
        mode = "run"
        set = ["simulation.duration=0.002", "simulation.time_step=2e-5", "contact.points=101", "track.bays=16"]
        [[axis]]
        key = "vehicle.speed_kmh"
        values = [{}]
        [[axis]]
        key = "wheel.defects[0].length"
        values = [{}]
        "#,
        list(speeds),
        lengths
            .iter()
            .map(|l| format!("{}", *l as f64 * 1e-3))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let d = Definition::from_toml(&text, "test").unwrap();
    Sweep::load(d, Path::new(".")).unwrap()
}

fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtrack-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(s: &Sweep, dir: &Path) -> vtrack_sweep::Outcome {
    let o = Options {
        jobs: 2,
        lockstep: 2,
        ..Options::default()
    };
    vtrack_sweep::run(s, dir, &o, &|_| {}).unwrap()
}

/// A row without what depends on how it ran (its wall time, its steps shared in lockstep).
fn comparable(r: &Row) -> Row {
    let mut r = r.clone();
    r.outputs.remove("wall_time_s");
    r.outputs.remove("lockstep_steps");
    r
}

fn table(s: &Sweep, dir: &Path) -> Vec<Row> {
    rows(s, dir).unwrap().iter().map(comparable).collect()
}

/// A random edit of a value list: add in front or at the end, remove, reorder, repeat.
fn edit(rng: &mut SplitMix, v: &[u32], pool: &[u32]) -> Vec<u32> {
    let mut out = v.to_vec();
    let pick = |rng: &mut SplitMix, n: usize| (rng.next_u64() % n as u64) as usize;
    match rng.next_u64() % 5 {
        0 => out.insert(0, pool[pick(rng, pool.len())]),
        1 => out.push(pool[pick(rng, pool.len())]),
        2 if out.len() > 1 => {
            let k = pick(rng, out.len());
            out.remove(k);
        }
        3 => out.reverse(),
        _ => {
            let k = pick(rng, out.len());
            out.insert(pick(rng, out.len() + 1), out[k]);
        }
    }
    out
}

#[test]
fn a_resumed_sweep_equals_an_uninterrupted_sweep_of_its_final_definition() {
    let mut rng = SplitMix(20261220);
    let (speed_pool, length_pool) = ([40, 60, 80, 100, 120], [40, 60, 100]);
    for trial in 0..8 {
        let pick = |rng: &mut SplitMix, pool: &[u32], n: usize| -> Vec<u32> {
            (0..n)
                .map(|_| pool[(rng.next_u64() % pool.len() as u64) as usize])
                .collect()
        };
        let n0 = 1 + (rng.next_u64() % 3) as usize;
        let (s0, l0) = (
            pick(&mut rng, &speed_pool, n0),
            pick(&mut rng, &length_pool, 1),
        );
        let first = sweep(&s0, &l0);
        let dir = folder(&format!("t{trial}"));
        run(&first, &dir);
        // A kill: committed files deleted at random (what a SIGKILL leaves is a subset).
        let files: Vec<PathBuf> = std::fs::read_dir(dir.join("cases"))
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .collect();
        for f in files {
            if rng.next_u64().is_multiple_of(2) {
                std::fs::remove_file(f).unwrap();
            }
        }
        let (s1, l1) = (
            edit(&mut rng, &s0, &speed_pool),
            edit(&mut rng, &l0, &length_pool),
        );
        let last = sweep(&s1, &l1);
        let outcome = run(&last, &dir);
        assert!(!outcome.stopped, "trial {trial}");
        let got = table(&last, &dir);
        let fresh = folder(&format!("t{trial}-fresh"));
        run(&last, &fresh);
        let want = table(&last, &fresh);
        let planned = last.cases.len();
        assert_eq!(
            got.len(),
            planned,
            "trial {trial}: {s0:?}×{l0:?} -> {s1:?}×{l1:?}"
        );
        assert_eq!(
            got.iter().map(|r| r.index).collect::<Vec<_>>(),
            (0..planned).collect::<Vec<_>>(),
            "trial {trial}: every planned case once, under its index"
        );
        assert_eq!(got, want, "trial {trial}: {s0:?}×{l0:?} -> {s1:?}×{l1:?}");
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::remove_dir_all(&fresh);
    }
}

#[test]
fn an_axis_the_mode_overrides_gives_a_row_per_planned_case() {
    // Impact mode sets the duration itself: both planned cases are one configuration.
    let d = Definition::from_toml(
        r#"
        preset = "zygiene2015"
        mode = "impact"
        impact_position = "flat"
        set = ["simulation.time_step=2e-5", "contact.points=201"]
        [[axis]]
        key = "simulation.duration"
        values = [0.1, 0.2]
        "#,
        "test",
    )
    .unwrap();
    let s = Sweep::load(d, Path::new(".")).unwrap();
    let dir = folder("override");
    let o = run(&s, &dir);
    assert_eq!((o.status.total, o.status.done), (2, 2));
    let t = table(&s, &dir);
    assert_eq!(t.len(), 2);
    assert_eq!(t[0].id, t[1].id, "one configuration");
    assert_eq!((t[0].index, t[1].index), (0, 1));
    assert_ne!(
        t[0].inputs, t[1].inputs,
        "each row shows its own axis value"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_damaged_or_foreign_case_file_is_not_committed_and_runs_again() {
    let s = sweep(&[60, 80], &[60]);
    let dir = folder("damaged");
    run(&s, &dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("cases"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    // One file cut short (a disk full), a stranger's file.
    let text = std::fs::read_to_string(&files[0]).unwrap();
    std::fs::write(&files[0], &text[..40]).unwrap();
    std::fs::write(dir.join("cases").join("notes.json"), "{\"hello\": 1}").unwrap();
    let c = read_committed(&dir);
    assert_eq!(c.rows.len(), 1);
    assert_eq!(c.warnings.len(), 2, "{:?}", c.warnings);
    let o = run(&s, &dir);
    assert_eq!(
        (o.status.resumed, o.status.done),
        (1, 1),
        "the damaged case ran again"
    );
    assert_eq!(o.warnings.len(), 2);
    assert_eq!(table(&s, &dir).len(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}
