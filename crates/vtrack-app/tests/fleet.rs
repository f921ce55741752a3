//! The fleet estimate against a synthetic fleet whose truth came from the full model, not from
//! the estimate (issue 24, "done when"): five stations, each with its own track (pad and
//! ballast stiffness drawn within ±20 %) and its full-model table (7 speeds × 6 lengths ×
//! 2 loads × 3 bay fractions, the committed `data/fleet/S*.csv`), 2400 wheels over 90 days,
//! ~24 000 passages, 12 % of the wheels with a flat, some growing, some reprofiled, one
//! detector (S3) drifting by 0.3 %/day from day 45. The estimate takes the dynamic force from
//! its own full-model table (`data/fleet/method.csv`: the reference track at mid-span, on
//! another grid), and every result goes through the store.
//!
//! Regenerate the tables (≈ 1500 full-model cases, a few minutes on two cores):
//! `vtrack wayside synth --fleet --out DIR` writes them to DIR/tables/*/cases.csv.

use std::path::{Path, PathBuf};
use vtrack_app::fleet::synth::{synth_fleet, SynthFleetOptions};
use vtrack_app::progress::SILENT;

fn tables() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fleet")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtrack-app-fleet-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn the_fleet_estimate_knows_a_synthetic_fleet_whose_truth_came_from_the_full_model() {
    let out = scratch("done-when");
    let o = SynthFleetOptions {
        tables: Some(tables()),
        out: out.clone(),
        jobs: 1,
        compare_kam: false,
        ..SynthFleetOptions::default()
    };
    let r = synth_fleet(&o, SILENT).unwrap();
    let c = &r.check;
    println!("{r}");
    // The fleet is as large as the issue asks: ≥ 2000 wheels, ≥ 5 stations, ≥ 20 000
    // passages, ≥ 10 % of the wheels with a flat, one drifting detector.
    let passages = r.fleet.records.lines().count() - 1;
    assert!(r.fleet.wheels.len() >= 2000 && r.fleet.stations.len() >= 5 && passages >= 20_000);
    assert!(
        c.flat_wheels * 10 >= c.flat_wheels + c.round_wheels,
        "{} flat",
        c.flat_wheels
    );
    // The 90 % intervals hold the true length of 85–95 % of the flat wheels: calibrated, not
    // merely wide.
    assert!(
        (0.85..=0.95).contains(&c.coverage),
        "coverage {}",
        c.coverage
    );
    // With 10 passages or more the median interval is at most half as wide as from one.
    assert!(c.many >= 50, "{} wheels with 10 passages", c.many);
    assert!(
        c.width_many <= 0.5 * c.width_one,
        "{} against {}",
        c.width_many,
        c.width_one
    );
    // P(length > 63.5 mm) is calibrated: every bin with 20 wheels or more within 0.1 of its
    // mean prediction; the few wheels between 0.1 and 0.9, pooled, within 0.1 plus twice the
    // binomial standard error of their count; the Brier score beats sizing each passage alone.
    for b in c.reliability.iter().filter(|b| b.n >= 20) {
        assert!((b.observed - b.predicted).abs() <= 0.1, "{b:?}");
    }
    let m = &c.middle;
    let se = (m.predicted * (1.0 - m.predicted) / m.n.max(1) as f64).sqrt();
    assert!((m.observed - m.predicted).abs() <= 0.1 + 2.0 * se, "{m:?}");
    assert!(
        c.brier < 0.5 * c.brier_single,
        "{} against {}",
        c.brier,
        c.brier_single
    );
    // Wheels without a flat: P(flat) below 0.1 in at least 95 % of them.
    assert!(c.round_quiet >= 0.95, "{}", c.round_quiet);
    // The station factors of the steady detectors lie within their stated intervals.
    for s in c.stations.iter().filter(|s| s.station != "S3") {
        assert!(s.inside, "{s:?}");
    }
    // The drifting detector, and no other, is flagged within 45 days of its start (day 45;
    // the watch sees it through the flats' dynamic force only: README, "The fleet").
    assert_eq!(c.alarms.len(), 1, "{:?}", c.alarms);
    let (station, start, flagged) = &c.alarms[0];
    assert_eq!(station, "S3");
    assert!(
        *flagged >= 45.0 && *flagged <= 90.0,
        "flagged day {flagged}"
    );
    assert!(*start >= 30.0 && *start <= *flagged, "start day {start}");
    // Growing flats: their length at the last passage held as well as the others', and told
    // from the steady ones.
    assert!(
        c.growing >= 10 && c.growing_coverage >= 0.7,
        "{} {}",
        c.growing,
        c.growing_coverage
    );
    assert!(c.p_growing_grew > 0.5 && c.p_growing_steady < 0.2);
    // A wheel's detail says which passages the estimate left out and why: the drifting
    // station's from its drift's start, and nothing else at the steady stations of its
    // current history.
    let store = vtrack_wayside::store::Store::open_read_only(&out.join("fleet.sqlite")).unwrap();
    let q = vtrack_app::fleet::WheelsQuery {
        station: Some("S3".into()),
        ..vtrack_app::fleet::WheelsQuery::default()
    };
    let (rows, _) = vtrack_app::fleet::wheels(&store, &q).unwrap();
    let mut drifting = 0;
    for r in rows.iter().take(8) {
        let d =
            vtrack_app::fleet::wheel(&store, &r.wheel, &Default::default(), &Default::default())
                .unwrap();
        assert_eq!(d.use_of.len(), d.passages.len());
        let mut s3_used_after_left_out = false;
        let mut left_out_at_s3 = false;
        for (p, u) in d.passages.iter().zip(&d.use_of) {
            if u.contains("drifting") {
                assert_eq!(p.station, "S3", "{u}");
                assert!(u.starts_with("S3 drifting from 2026-0"), "{u}");
                left_out_at_s3 = true;
                drifting += 1;
            } else if p.station == "S3" && u == "used" && left_out_at_s3 {
                s3_used_after_left_out = true;
            }
        }
        assert!(!s3_used_after_left_out, "{:?}", d.use_of);
    }
    assert!(drifting >= 5, "{drifting} passages left out at S3");
    drop(store);
    std::fs::remove_dir_all(&out).unwrap();
}
