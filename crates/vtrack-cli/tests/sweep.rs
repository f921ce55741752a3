//! `vtrack sweep` end to end: the table, resuming after SIGKILL without recomputing, a failing
//! case recorded, shards merged into the whole, `--jobs 1` equal to `--jobs 2` and
//! `--lockstep 1` (one case at a time) equal to the default four in lockstep.

mod common;
use common::{ok, scratch, vtrack};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Six coarse impact cases, two of them invalid (no speed: impact mode needs a moving wheel).
const SWEEP: &str = r#"
title = "test sweep"
preset = "zygiene2015"
set = ["simulation.time_step=2e-5", "contact.points=201"]
mode = "impact"
[[axis]]
key = "vehicle.speed_kmh"
values = [0, 60, 100]
[[axis]]
key = "flat.length_mm"
values = [60, 100]
"#;

/// The table without its two bookkeeping columns, the wall time and the steps shared in
/// lockstep (the outputs that depend on how the cases were run, not on the cases).
fn table(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("cases.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let n = header.len();
    assert_eq!(&header[n - 2..], ["wall_time_s", "lockstep_steps"]);
    text.lines()
        .map(|l| {
            // Errors are quoted and may hold commas: compare whole lines minus the last two
            // fields.
            let mut parts = l.rsplitn(3, ',');
            let (_, _) = (parts.next(), parts.next());
            parts.next().unwrap_or(l).to_string()
        })
        .collect()
}

fn write_sweep(d: &Path) {
    std::fs::write(d.join("s.toml"), SWEEP).unwrap();
}

/// Twelve cases at the sweep time step: long enough to be killed in the middle.
const SWEEP_LONG: &str = r#"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401"]
mode = "impact"
[[axis]]
key = "vehicle.speed_kmh"
values = [40, 80, 120]
[[axis]]
key = "flat.length_mm"
values = [40, 60, 80, 100]
"#;

fn committed_json(cases: &Path) -> usize {
    std::fs::read_dir(cases).map_or(0, |r| {
        r.flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.ends_with(".json") && !n.starts_with('.')
            })
            .count()
    })
}

#[test]
fn a_sweep_writes_one_row_per_case_and_records_the_failing_one() {
    let d = scratch("sweep-basic");
    write_sweep(&d);
    let o = vtrack(&["sweep", "s.toml", "--out", "a", "--jobs", "2"], &d);
    let text = ok(&o);
    assert!(
        text.contains("6 cases") && text.contains("2 failed"),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("vehicle.speed_kmh = 0"));
    let t = table(&d.join("a"));
    assert_eq!(t.len(), 7, "header and six rows");
    assert!(t[0].starts_with("case_index,case_id,status,error,vehicle.speed_kmh,flat.length_mm,"));
    let invalid: Vec<&String> = t.iter().filter(|l| l.contains(",invalid,")).collect();
    assert_eq!(invalid.len(), 2, "{t:?}");
    assert!(invalid[0].contains("moving wheel"));
    // The impact lands where it was asked (mid-span) within 2 % of a bay.
    let text = std::fs::read_to_string(d.join("a/cases.csv")).unwrap();
    let mut r = csv_rows(&text);
    let h = r.remove(0);
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    for row in r.iter().filter(|row| row[col("status")] == "ok") {
        let f: f64 = row[col("impact_bay_fraction")].parse().unwrap();
        assert!((f - 0.5).abs() < 0.02, "{f}");
        let peak: f64 = row[col("peak_contact_force_n")].parse().unwrap();
        assert!(peak > 1.5e5 && peak < 5e5, "{peak}");
    }
    assert!(d.join("a/report.html").exists() && d.join("a/cases.parquet").exists());
    assert!(std::fs::read_dir(d.join("a/plots")).unwrap().count() >= 2);
    // pandas reads the Parquet table (CI insists).
    let require = std::env::var("VTRACK_REQUIRE_PANDAS").is_ok_and(|v| v == "1");
    let script = "import sys, pandas as pd\n\
        df = pd.read_parquet(sys.argv[1])\n\
        assert len(df) == 6 and (df['status'] == 'ok').sum() == 4, df\n\
        print(df['peak_contact_force_n'].max())\n";
    match Command::new("python3")
        .args(["-c", script, "a/cases.parquet"])
        .current_dir(&d)
        .output()
    {
        Ok(o) if o.status.success() => {}
        other => assert!(!require, "pandas could not read cases.parquet: {other:?}"),
    }
    // The same sweep on one thread gives the same table, bit for bit.
    ok(&vtrack(
        &["sweep", "s.toml", "--out", "b", "--jobs", "1"],
        &d,
    ));
    assert_eq!(table(&d.join("a")), table(&d.join("b")));
    // One case at a time instead of four in lockstep: the same table, bit for bit.
    ok(&vtrack(
        &["sweep", "s.toml", "--out", "c", "--lockstep", "1"],
        &d,
    ));
    assert_eq!(table(&d.join("a")), table(&d.join("c")));
    let zero = vtrack(&["sweep", "s.toml", "--out", "z", "--lockstep", "0"], &d);
    assert_eq!(zero.status.code(), Some(1), "usage error");
    assert!(String::from_utf8_lossy(&zero.stderr).contains("--lockstep 0: allowed 1 or more"));
    // Shards merged equal the whole.
    ok(&vtrack(
        &["sweep", "s.toml", "--shard", "1/2", "--out", "p1"],
        &d,
    ));
    ok(&vtrack(
        &["sweep", "s.toml", "--shard", "2/2", "--out", "p2"],
        &d,
    ));
    assert_eq!(table(&d.join("p1")).len(), 4);
    ok(&vtrack(&["sweep", "merge", "p1", "p2", "--out", "m"], &d));
    assert_eq!(table(&d.join("a")), table(&d.join("m")));
}

fn csv_rows(text: &str) -> Vec<Vec<String>> {
    // A minimal CSV split that honours quotes (the error column).
    text.lines()
        .map(|l| {
            let mut out = Vec::new();
            let (mut cur, mut q) = (String::new(), false);
            for ch in l.chars() {
                match ch {
                    '"' => q = !q,
                    ',' if !q => out.push(std::mem::take(&mut cur)),
                    c => cur.push(c),
                }
            }
            out.push(cur);
            out
        })
        .collect()
}

#[test]
fn a_sweep_killed_with_sigkill_resumes_without_recomputing_a_finished_case() {
    let d = scratch("sweep-kill");
    std::fs::write(d.join("s.toml"), SWEEP_LONG).unwrap();
    ok(&vtrack(
        &["sweep", "s.toml", "--out", "whole", "--jobs", "1"],
        &d,
    ));
    let mut c = Command::new(env!("CARGO_BIN_EXE_vtrack"))
        .args(["sweep", "s.toml", "--out", "k", "--jobs", "1"])
        .current_dir(&d)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let cases = d.join("k/cases");
    let t0 = Instant::now();
    // Wait for three cases to be committed, then kill in the middle of the fourth.
    while committed_json(&cases) < 3 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no case committed");
        std::thread::sleep(Duration::from_millis(10));
    }
    c.kill().unwrap(); // SIGKILL
    c.wait().unwrap();
    let before: Vec<(String, std::time::SystemTime)> = std::fs::read_dir(&cases)
        .unwrap()
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.ends_with(".json") && !n.starts_with('.')
        })
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                e.metadata().unwrap().modified().unwrap(),
            )
        })
        .collect();
    assert!(before.len() >= 3 && before.len() < 12, "{}", before.len());
    let text = ok(&vtrack(
        &["sweep", "s.toml", "--out", "k", "--jobs", "1"],
        &d,
    ));
    assert!(
        text.contains(&format!("{} resumed", before.len())),
        "{text}"
    );
    for (name, t) in &before {
        let now = std::fs::metadata(cases.join(name))
            .unwrap()
            .modified()
            .unwrap();
        assert_eq!(&now, t, "{name} was recomputed");
    }
    assert_eq!(table(&d.join("whole")), table(&d.join("k")));
}
