//! The impact of an impact-mode case lands where it was asked: within 2 % of a bay of the
//! requested bay fraction (the issue's criterion), over a sleeper, at a quarter and at
//! three quarters of the bay, at a low and a high speed.

use std::path::PathBuf;
use vtrack_sweep::{Definition, Options, Sweep};

#[test]
fn the_peak_lands_within_two_percent_of_a_bay_of_the_requested_fraction() {
    let d = Definition::from_toml(
        r#"
        preset = "zygiene2015"
        mode = "impact"
        [[axis]]
        key = "impact_bay_fraction"
        values = [0.0, 0.25, 0.75]
        [[axis]]
        key = "vehicle.speed_kmh"
        values = [30, 120]
        "#,
        "test",
    )
    .unwrap();
    let mut base = vtrack_core::presets::zygiene2015();
    base.simulation.time_step = 2e-5;
    base.contact.points = 201;
    let s = Sweep::new(d, base).unwrap();
    assert!(s.invalid().is_empty(), "{:?}", s.invalid());
    let dir: PathBuf =
        std::env::temp_dir().join(format!("vtrack-placement-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = Options {
        jobs: 2,
        ..Options::default()
    };
    vtrack_sweep::run(&s, &dir, &opts, &|_| {}).unwrap();
    let rows = vtrack_sweep::exec::rows(&s, &dir).unwrap();
    assert_eq!(rows.len(), 6);
    for r in rows {
        assert_eq!(r.status, "ok", "{}", r.error);
        let want = match &r.inputs[0].1 {
            vtrack_sweep::exec::Input::Num(x) => *x,
            _ => unreachable!(),
        };
        let got = r.outputs["impact_bay_fraction"].unwrap();
        // Circular distance in bays: 0.99 is 0.01 from 0.
        let dist = ((got - want).rem_euclid(1.0)).min((want - got).rem_euclid(1.0));
        assert!(dist <= 0.02, "case {}: asked {want}, got {got}", r.index);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
