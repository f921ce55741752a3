//! The fleet at scale (issue 24, item 6), on one core: 10⁶ detector records read from CSV
//! text and ingested into an SQLite store (one transaction), and the whole fleet's estimate
//! (10⁵ wheels × 10 passages: every posterior, the station factors with their bootstrap, the
//! drift watch and the second estimate it may call for), with KAM and with a full-model table.
//! Run: `cargo bench -p vtrack-wayside --bench fleet_store`.

use std::time::Instant;
use vtrack_wayside::fleet::drift::DriftOptions;
use vtrack_wayside::fleet::history::{passage, Identity};
use vtrack_wayside::fleet::{assess, histories, FleetOptions, Method, Passage, SweepTable};
use vtrack_wayside::records::{read_csv, Mapping};
use vtrack_wayside::store::Store;

fn main() {
    let cal = vtrack_impact::Calibration::reference();
    // 10⁵ wheels (12 500 vehicles of 8) × 10 passages at 5 stations over 90 days; the
    // dynamic force of a seen flat from KAM at mid-span (the bench times the estimate, not
    // its accuracy: the tests do that).
    let (text, n) = vtrack_wayside::fleet::synth::scale_records(100_000, 10, 0.0);
    // Ingest: read, key every wheel, one transaction.
    let dir = std::env::temp_dir().join(format!("vtrack-bench-fleet-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("fleet.sqlite");
    let t = Instant::now();
    let id = Identity::default();
    let mut rows = Vec::with_capacity(n);
    read_csv(text.as_bytes(), b',', &Mapping::default(), false, |rec| {
        if let Ok(p) = passage(rec, &id, 100e3, 0.46) {
            rows.push((p, rec.line));
        }
    })
    .unwrap();
    let t_read = t.elapsed().as_secs_f64();
    let mut store = Store::open(&db).unwrap();
    let done = store
        .ingest(vec![("bench.csv".into(), rows, 0)], &[])
        .unwrap();
    let t_ingest = t.elapsed().as_secs_f64();
    println!(
        "ingest: {n} records read and keyed in {t_read:.2} s, into the store in {t_ingest:.2} s in all ({:.2} M records a minute; {} passages added)",
        n as f64 / t_ingest * 60.0 / 1e6,
        done.files[0].added
    );
    // The whole fleet's estimate, from the store.
    let t = Instant::now();
    let passages: Vec<Passage> = store.passages().unwrap();
    let hs = histories(&passages, &[], 90.0);
    let t_load = t.elapsed().as_secs_f64();
    println!(
        "{} wheels, {} passages loaded and grouped in {t_load:.2} s",
        hs.len(),
        passages.len()
    );
    let o = FleetOptions::default();
    let t = Instant::now();
    let a = assess(
        &passages,
        &hs,
        Method::kam(&cal),
        &o,
        &DriftOptions::default(),
    )
    .unwrap();
    let t_kam = t.elapsed().as_secs_f64();
    let flagged = a.fleet.wheels.iter().filter(|w| w.p_cfr > 0.5).count();
    println!(
        "estimate with KAM: {t_kam:.2} s ({:.1} µs a wheel; {flagged} wheels with P(length > 63.5 mm) > 0.5, {} drift alarms)",
        1e6 * t_kam / hs.len() as f64,
        a.alarms.len()
    );
    let table_csv = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../vtrack-app/tests/data/fleet/method.csv"),
    )
    .unwrap();
    let table = SweepTable::from_frame(
        &vtrack_io::frame::Frame::from_csv(&table_csv, "method.csv").unwrap(),
        "method.csv",
    )
    .unwrap();
    let t = Instant::now();
    let a = assess(
        &passages,
        &hs,
        Method {
            kam: &cal,
            table: Some(&table),
        },
        &o,
        &DriftOptions::default(),
    )
    .unwrap();
    let t_table = t.elapsed().as_secs_f64();
    println!(
        "estimate with the full-model table: {t_table:.2} s ({:.1} µs a wheel; {} drift alarms)",
        1e6 * t_table / hs.len() as f64,
        a.alarms.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
