//! The fleet's store under the conditions of a real railway's data (issue 24): the same file
//! twice and overlapping files never duplicate a passage; an ingest killed with SIGKILL leaves
//! the store as it was; a second reader during an ingest sees the store before or after it,
//! never between; a store of a newer schema, an event naming an unknown wheel, events out of
//! order and every malformed record kind give a clear message and change nothing.

mod common;
use common::{ok, scratch, vtrack};
use std::fmt::Write as _;
use std::path::Path;
use vtrack_wayside::store::Store;

const HEADER: &str =
    "station,time,vehicle,axle,side,speed_kmh,peak_kn,static_kn,wheel_diameter_mm\n";

/// Records `from..to`: vehicle k/8, axle and side from k, a passage a minute.
fn records(from: usize, to: usize) -> String {
    let mut t = String::from(HEADER);
    for k in from..to {
        let (v, w) = (k / 8, k % 8);
        let minute = k / 8;
        let _ = writeln!(
            t,
            "S{},2026-01-{:02}T{:02}:{:02}:00Z,V{v:06},{},{},{:.1},{:.1},100.0,920",
            1 + v % 3,
            1 + (minute / 1440) % 28,
            (minute / 60) % 24,
            minute % 60,
            w / 2 + 1,
            if w % 2 == 0 { "L" } else { "R" },
            40.0 + (k % 70) as f64,
            102.0 + (k % 13) as f64
        );
    }
    t
}

/// `vtrack wayside ingest FILES --db f.sqlite --no-estimate` in `d`, which must succeed: its
/// report.
fn ingest(d: &Path, files: &[&str]) -> String {
    let mut args = vec!["wayside", "ingest"];
    args.extend_from_slice(files);
    args.extend_from_slice(&["--db", "f.sqlite", "--no-estimate"]);
    ok(&vtrack(&args, d))
}

/// The same ingest of one file as a process to watch or kill.
fn ingest_command(d: &Path, file: &str) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_vtrack"));
    c.args([
        "wayside",
        "ingest",
        file,
        "--db",
        "f.sqlite",
        "--no-estimate",
    ])
    .current_dir(d);
    c
}

fn status(db: &Path) -> (u64, u64) {
    let s = Store::open_read_only(db).unwrap().status().unwrap();
    (s.passages, s.events)
}

/// Every passage of the store as text, in a fixed order.
fn content(db: &Path) -> String {
    let s = Store::open_read_only(db).unwrap();
    let mut v: Vec<String> = s
        .passages()
        .unwrap()
        .iter()
        .map(|p| {
            format!(
                "{}|{}|{}|{}|{}",
                p.wheel, p.station, p.time, p.peak, p.static_force
            )
        })
        .collect();
    v.sort();
    v.join("\n")
}

#[test]
fn the_same_file_twice_or_overlapping_files_never_duplicate_a_passage() {
    let d = scratch("fleet-idem");
    std::fs::write(d.join("a.csv"), records(0, 1000)).unwrap();
    std::fs::write(d.join("b.csv"), records(500, 1500)).unwrap();
    let out = ingest(&d, &["a.csv"]);
    assert!(out.contains("1000 passages added, 0 already"), "{out}");
    let once = content(&d.join("f.sqlite"));
    let out = ingest(&d, &["a.csv"]);
    assert!(
        out.contains("0 passages added, 1000 already in the store"),
        "{out}"
    );
    assert_eq!(content(&d.join("f.sqlite")), once);
    let out = ingest(&d, &["b.csv", "a.csv"]);
    assert!(out.contains("500 passages added, 500 already"), "{out}");
    assert_eq!(status(&d.join("f.sqlite")).0, 1500);
}

/// The size of the store's write-ahead log (where an open transaction's pages go).
fn wal_bytes(db: &Path) -> u64 {
    std::fs::metadata(format!("{}-wal", db.display())).map_or(0, |m| m.len())
}

#[test]
fn an_ingest_killed_with_sigkill_leaves_the_store_as_it_was_and_a_reader_never_sees_half() {
    let d = scratch("fleet-kill");
    let db = d.join("f.sqlite");
    std::fs::write(d.join("base.csv"), records(0, 1000)).unwrap();
    ingest(&d, &["base.csv"]);
    let before = content(&db);
    // 600 000 more records: seconds of inserting in one transaction.
    std::fs::write(d.join("big.csv"), records(1000, 601_000)).unwrap();
    let mut child = ingest_command(&d, "big.csv")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once the transaction is writing (its pages reach the log), reading beside it
    // meanwhile: a reader sees the 1000 passages of before.
    let t0 = std::time::Instant::now();
    let mut reads = 0;
    while wal_bytes(&db) < 4 << 20 {
        assert!(
            t0.elapsed().as_secs() < 120,
            "the ingest never reached its transaction"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the ingest ended before it could be killed"
        );
        assert_eq!(status(&db).0, 1000, "a reader saw a half-done ingest");
        reads += 1;
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(reads > 0);
    // The store opens (its log rolled back), sound, and equal to the store before.
    let s = Store::open(&db).unwrap();
    assert_eq!(s.integrity().unwrap(), "ok");
    drop(s);
    assert_eq!(content(&db), before);
    // The same ingest run to its end adds every passage: the kill left nothing behind.
    let out = ingest(&d, &["big.csv"]);
    assert!(out.contains("600000 passages added, 0 already"), "{out}");
}

#[test]
fn a_reader_during_an_ingest_sees_the_store_before_or_after_it() {
    let d = scratch("fleet-reader");
    let db = d.join("f.sqlite");
    std::fs::write(d.join("base.csv"), records(0, 800)).unwrap();
    ingest(&d, &["base.csv"]);
    std::fs::write(d.join("more.csv"), records(800, 200_800)).unwrap();
    let mut child = ingest_command(&d, "more.csv")
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut seen = std::collections::BTreeSet::new();
    while child.try_wait().unwrap().is_none() {
        seen.insert(status(&db).0);
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    assert!(child.wait().unwrap().success());
    seen.insert(status(&db).0);
    assert!(seen.iter().all(|n| *n == 800 || *n == 200_800), "{seen:?}");
    assert!(seen.contains(&200_800));
}

#[test]
fn a_store_of_a_newer_schema_is_refused_untouched() {
    let d = scratch("fleet-newer");
    let db = d.join("f.sqlite");
    std::fs::write(d.join("a.csv"), records(0, 80)).unwrap();
    ingest(&d, &["a.csv"]);
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute(
            "UPDATE meta SET value = '99' WHERE key = 'schema_version'",
            [],
        )
        .unwrap();
        c.execute_batch("PRAGMA wal_checkpoint(TRUNCATE);").unwrap();
    }
    let bytes = std::fs::read(&db).unwrap();
    for args in [
        vec!["wayside", "ingest", "a.csv", "--db", "f.sqlite"],
        vec!["wayside", "wheels", "--db", "f.sqlite"],
        vec!["wayside", "stations", "--db", "f.sqlite"],
    ] {
        let o = vtrack(&args, &d);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("schema version 99"), "{args:?}: {e}");
    }
    assert_eq!(std::fs::read(&db).unwrap(), bytes);
}

#[test]
fn events_naming_an_unknown_wheel_or_out_of_order_refuse_the_whole_ingest() {
    let d = scratch("fleet-events");
    let db = d.join("f.sqlite");
    std::fs::write(d.join("a.csv"), records(0, 160)).unwrap();
    std::fs::write(d.join("b.csv"), records(160, 320)).unwrap();
    std::fs::write(
        d.join("ok.csv"),
        "wheel,time,event\nV000001:1:L,2026-01-02T00:00:00Z,reprofiled\n",
    )
    .unwrap();
    ok(&vtrack(
        &[
            "wayside",
            "ingest",
            "a.csv",
            "--db",
            "f.sqlite",
            "--events",
            "ok.csv",
            "--no-estimate",
        ],
        &d,
    ));
    let before = (content(&db), status(&db));
    for (events, says) in [
        (
            "wheel,time,event\nV000001:2:L,2026-01-03T00:00:00Z,replaced\nNOPE:1:L,2026-01-03T00:00:00Z,reprofiled\n",
            "events line 3: wheel 'NOPE:1:L' has no passage",
        ),
        (
            "wheel,time,event\nV000002:1:L,2026-01-05T00:00:00Z,reprofiled\nV000002:1:L,2026-01-04T00:00:00Z,replaced\n",
            "events line 3: wheel 'V000002:1:L' has an event before its previous one",
        ),
        (
            "wheel,time,event\nV000001:1:L,2026-01-01T12:00:00Z,replaced\n",
            "events line 2: wheel 'V000001:1:L' has an event before the last one the store holds",
        ),
        ("wheel,time,event\nV000001:1:L,yesterday,reprofiled\n", "line 2"),
        ("wheel,time,event\nV000001:1:L,2026-01-09T00:00:00Z,painted\n", "reprofiled or replaced"),
    ] {
        std::fs::write(d.join("ev.csv"), events).unwrap();
        // The records of b.csv come with the events: they are refused with them.
        let o = vtrack(&["wayside", "ingest", "b.csv", "--db", "f.sqlite", "--events", "ev.csv"], &d);
        assert_eq!(o.status.code(), Some(2), "{events}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says), "{events}: {e}");
        assert_eq!((content(&db), status(&db)), before, "{events}");
    }
}

#[test]
fn every_malformed_record_is_reported_by_line_and_kept_out() {
    let d = scratch("fleet-bad");
    let db = d.join("f.sqlite");
    let mut t = records(0, 16);
    for bad in [
        "S1,2026-01-02T00:00:00Z,V9,1,L,fast,150,100,920",
        "S1,2026-01-02T00:00:00Z,V9,1,R,80,-5,100,920",
        "S1,2026-01-02T00:00:00Z,V9,2,L,80,90,100,920",
        "S1,2026-01-02T00:00:00Z,V9,2,R,80,nan,100,920",
        "S1,not a time,V9,3,L,80,150,100,920",
        "S1,2026-01-02T00:00:00Z,,,L,80,150,100,920",
        ",2026-01-02T00:00:00Z,V9,3,R,80,150,100,920",
        "S1,2026-01-02T00:00:00Z,V9,4,L,80,150,100,-920",
    ] {
        t.push_str(bad);
        t.push('\n');
    }
    std::fs::write(d.join("r.csv"), &t).unwrap();
    let out = ingest(&d, &["r.csv"]);
    assert!(
        out.contains("24 rows, 16 passages added, 0 already in the store, 8 bad rows"),
        "{out}"
    );
    for line in 18..=25 {
        assert!(
            out.contains(&format!("line {line}:")),
            "line {line} unreported: {out}"
        );
    }
    assert_eq!(status(&db).0, 16);
    // --strict refuses the file at its first bad row and writes nothing.
    let strict = d.join("s.sqlite");
    let o = vtrack(
        &["wayside", "ingest", "r.csv", "--db", "s.sqlite", "--strict"],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("line 18"));
    assert!(
        !strict.exists()
            || Store::open_read_only(&strict).map_or(true, |s| s.status().unwrap().passages == 0)
    );
}
