//! Checking the track model (issue 15): `vtrack receptance` (the track at rest in the
//! frequency domain, its decay rate, a hammer blow), `vtrack modes`, and the rail profile a
//! run writes; bad requests refused with the field and range, nothing written.

mod common;
use common::{ok, scratch, vtrack};

#[test]
fn receptance_decay_and_hammer_of_the_reference_track() {
    let d = scratch("receptance");
    let text = ok(&vtrack(
        &[
            "receptance",
            "--points",
            "200",
            "--to-hz",
            "2500",
            "--decay",
            "--hammer",
            "--out",
            "r",
        ],
        &d,
    ));
    assert!(
        text.contains("c0 above a sleeper") && text.contains("c1 mid-span"),
        "{text}"
    );
    // The pinned–pinned resonance at mid-span: Euler–Bernoulli R65 over 0.5435 m gives
    // (π/a)²√(EI/m)/2π = 1784 Hz; the discrete pads put it a few per cent away.
    let pp: Vec<f64> = text
        .lines()
        .skip_while(|l| !l.contains("c1 mid-span"))
        .filter(|l| l.contains("resonance") && !l.contains("anti"))
        .filter_map(|l| l.split_whitespace().nth(1)?.parse().ok())
        .filter(|f: &f64| *f > 1000.0)
        .collect();
    assert!(
        pp.iter().any(|f| (f / 1784.0 - 1.0).abs() < 0.05),
        "{pp:?}\n{text}"
    );
    assert!(text.contains("decay rate (force at mid-span"), "{text}");
    // A user's limit curve (made-up values here, not the standard's): bands under it listed.
    std::fs::write(
        d.join("lim.csv"),
        "band_hz,limit_db_per_m\n1000,6\n2000,1\n",
    )
    .unwrap();
    let l = ok(&vtrack(
        &[
            "receptance",
            "--points",
            "50",
            "--to-hz",
            "2500",
            "--decay",
            "--decay-limit",
            "lim.csv",
            "--out",
            "l",
        ],
        &d,
    ));
    assert!(l.contains("below the limit of lim.csv: 1000 Hz"), "{l}");
    std::fs::write(d.join("bad.csv"), "1000,x\n").unwrap();
    let o = vtrack(
        &[
            "receptance",
            "--decay",
            "--decay-limit",
            "bad.csv",
            "--out",
            "b",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.csv, line 1"));
    assert!(!d.join("b/receptance.csv").exists(), "nothing written");
    // The hammer's resonances within 1 % of the receptance's (the issue's criterion).
    let line = text.lines().find(|l| l.contains("hammer at")).unwrap();
    let pct: f64 = line
        .split("largest difference ")
        .nth(1)
        .unwrap()
        .split(" %")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        pct.abs() < 1.0 && !line.contains("resonances (time domain/receptance, Hz) none"),
        "{line}"
    );
    for f in [
        "receptance.csv",
        "receptance.svg",
        "receptance.png",
        "decay_rate.csv",
        "hammer.csv",
        "hammer_frf.svg",
    ] {
        assert!(d.join("r").join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(d.join("r/receptance.csv")).unwrap();
    assert_eq!(csv.lines().count(), 201);
    assert!(csv.starts_with("frequency_hz,c0_magnitude_m_per_n,c0_phase_deg"));
    // A transfer receptance with --at and --response.
    let t = ok(&vtrack(
        &[
            "receptance",
            "--at",
            "10.87",
            "--response",
            "12.0",
            "--points",
            "20",
            "--out",
            "t",
        ],
        &d,
    ));
    assert!(t.contains("transfer 10.870 → 12.000 m"), "{t}");
}

#[test]
fn bad_requests_are_refused_and_write_nothing() {
    let d = scratch("receptance-bad");
    for (args, want) in [
        (
            vec!["--from-hz", "100", "--to-hz", "50"],
            "need 0 < from < to",
        ),
        (vec!["--at", "99"], "--at = 99 m: allowed 0–21.740 m"),
        (vec!["--response", "3"], "--response needs --at"),
        (vec!["--points", "1"], "--points = 1: allowed 2–200000"),
        (vec!["--step-hz=-1"], "--step-hz = -1"),
        (vec!["--set", "track.bays=0"], "track.bays"),
    ] {
        let mut a = vec!["receptance", "--out", "x"];
        a.extend(args);
        let o = vtrack(&a, &d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(want), "{a:?}: {err}");
        assert!(!d.join("x/receptance.csv").exists());
    }
}

#[test]
fn modes_of_the_reference_track_match_its_receptance() {
    let d = scratch("modes");
    let text = ok(&vtrack(&["modes", "--count", "8", "--out", "m"], &d));
    let f1: f64 = text
        .lines()
        .find(|l| l.trim_start().starts_with("mode   1"))
        .and_then(|l| l.split_whitespace().nth(2)?.parse().ok())
        .unwrap();
    // The lowest mode (the ballast on the soil, all sleepers in phase) is the receptance's
    // first resonance (23.5 Hz, the lightly damped peak): within 1 %.
    let r = ok(&vtrack(
        &[
            "receptance",
            "--from-hz",
            "15",
            "--to-hz",
            "40",
            "--points",
            "400",
            "--out",
            "r",
        ],
        &d,
    ));
    let peak: f64 = r
        .lines()
        .find(|l| l.contains("resonance") && !l.contains("anti"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        .unwrap();
    assert!(
        (f1 / peak - 1.0).abs() < 0.01,
        "{f1} vs {peak}\n{text}\n{r}"
    );
    let csv = std::fs::read_to_string(d.join("m/modes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 9);
    assert!(d.join("m/mode_shapes.svg").exists());
    let o = vtrack(&["modes", "--count", "0", "--out", "x"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--count = 0: allowed 1–500"));
}

/// A run on a generated or given rail geometry writes the profile it used.
#[test]
fn a_run_writes_the_rail_profile_it_used() {
    let d = scratch("rail-profile");
    ok(&vtrack(
        &[
            "run",
            "--preset",
            "random-track",
            "--quiet",
            "--out",
            "r",
            "--set",
            "simulation.time_step=2e-5",
            "--set",
            "contact.points=201",
            "--set",
            "simulation.duration=0.1",
        ],
        &d,
    ));
    let csv = std::fs::read_to_string(d.join("r/rail_profile.csv")).unwrap();
    assert!(csv.starts_with("x_m,dz_m,slope\n"));
    let psd = std::fs::read_to_string(d.join("r/rail_profile_psd.csv")).unwrap();
    let rows: Vec<Vec<f64>> = psd
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    // In the band the generated PSD follows the target: over the bins of 2–5 rad/m (about
    // ten periodogram bins of a 22 m rail, 20 degrees of freedom) their mean within a factor
    // 5 (a single bin of one periodogram is exponentially distributed: one in ten falls below
    // a tenth of its mean, 1 − e^{−0.1}, so a per-bin bound tests the seed, not the
    // generator; seeds 1–7 give 0.41–2.5); at twice the band's top wavenumber and beyond it
    // is ≥ 40 dB below the band's floor.
    let top = std::f64::consts::TAU; // λ_min = 1 m
    let floor = rows
        .iter()
        .filter(|r| r[4] == 1.0)
        .map(|r| r[3])
        .fold(f64::INFINITY, f64::min);
    let mid: Vec<&Vec<f64>> = rows
        .iter()
        .filter(|r| r[4] == 1.0 && r[0] > 2.0 && r[0] < 5.0)
        .collect();
    assert!(mid.len() >= 8, "{} bins", mid.len());
    let ratio = mid.iter().map(|r| r[2]).sum::<f64>() / mid.iter().map(|r| r[3]).sum::<f64>();
    assert!(ratio > 0.2 && ratio < 5.0, "generated / target {ratio}");
    for r in &rows {
        if r[0] >= 2.0 * top {
            assert!(r[2] < 1e-4 * floor, "{r:?} vs floor {floor:e}");
        }
    }
    assert!(d.join("r/plots/rail_profile_psd.svg").exists());
    // A joint: the profile without a PSD, its dip 1 mm deep.
    ok(&vtrack(
        &[
            "run",
            "--preset",
            "rail-joint",
            "--quiet",
            "--out",
            "j",
            "--set",
            "simulation.time_step=2e-5",
            "--set",
            "contact.points=201",
            "--set",
            "simulation.duration=0.1",
        ],
        &d,
    ));
    let j = std::fs::read_to_string(d.join("j/rail_profile.csv")).unwrap();
    let low = j
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!((low + 1e-3).abs() < 1e-5, "{low}");
    assert!(!d.join("j/rail_profile_psd.csv").exists());
    // A rerun of the same folder on a plain track removes them (the manifest lists them).
    ok(&vtrack(
        &[
            "run",
            "--preset",
            "zygiene2015-smooth",
            "--quiet",
            "--out",
            "j",
            "--set",
            "simulation.time_step=2e-5",
            "--set",
            "contact.points=201",
            "--set",
            "simulation.duration=0.05",
        ],
        &d,
    ));
    assert!(!d.join("j/rail_profile.csv").exists());
}

#[test]
fn the_vehicle_can_stand_on_the_track() {
    let d = scratch("with-vehicle");
    let r = ok(&vtrack(
        &[
            "receptance",
            "--with-vehicle",
            "--points",
            "100",
            "--out",
            "r",
        ],
        &d,
    ));
    assert!(r.contains("the vehicle standing on round wheels"), "{r}");
    let m = ok(&vtrack(
        &["modes", "--with-vehicle", "--count", "3", "--out", "m"],
        &d,
    ));
    // The car body bouncing on its suspension is the lowest mode of the coupled system.
    let first = m.lines().find(|l| l.contains("mode   1")).unwrap();
    assert!(first.contains("mostly vehicle"), "{m}");
    let csv = std::fs::read_to_string(d.join("m/modes.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with("vehicle_energy_share"));
    let o = vtrack(
        &["receptance", "--with-vehicle", "--hammer", "--out", "x"],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--hammer strikes the track alone"));
}
