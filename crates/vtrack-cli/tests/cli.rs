//! The `vtrack` binary as a user drives it: presets, configs, runs, bad input.

mod common;

use common::{scratch, vtrack};
use std::path::Path;

fn summary_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const SHORT: &[&str] = &[
    "--set",
    "simulation.duration=0.01",
    "--set",
    "simulation.time_step=1e-5",
    "--set",
    "contact.points=201",
    "-q",
];

#[test]
fn presets_are_listed_with_a_description() {
    let o = vtrack(&["presets"], &std::env::temp_dir());
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for name in ["zygiene2015", "uic60", "zygiene2015-smooth"] {
        assert!(
            text.lines()
                .any(|l| l.starts_with(name) && l.len() > name.len() + 10),
            "{text}"
        );
    }
}

#[test]
fn a_printed_config_runs_from_a_file_after_editing() {
    let d = scratch("config");
    let o = vtrack(&["config", "--preset", "zygiene2015"], &d);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("# [km/h]") && text.contains("[[wheel.defects]]"));
    let edited = text.replace("speed_kmh = 100.0", "speed_kmh = 60.0");
    assert_ne!(edited, text, "the speed line is editable");
    std::fs::write(d.join("case.toml"), edited).unwrap();
    let mut args = vec!["run", "case.toml", "--out", "res"];
    args.extend_from_slice(SHORT);
    let o = vtrack(&args, &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(d.join("res/summary.json")).unwrap();
    assert!(summary.contains("\"preset\": null"));
    let used = std::fs::read_to_string(d.join("res/config.toml")).unwrap();
    assert!(used.contains("speed_kmh = 60.0"));
}

#[test]
fn a_run_writes_every_output_and_no_temporary_file() {
    let d = scratch("run");
    let mut args = vec!["run", "--preset", "zygiene2015", "--out", "out"];
    args.extend_from_slice(SHORT);
    let o = vtrack(&args, &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = d.join("out");
    for (file, header) in [
        ("timeseries.csv", "time_s,wheel_position_m,contact_force_n,"),
        (
            "sleepers.csv",
            "index,x_m,static_pad_force_n,peak_pad_force_n,peak_time_s,peak_ballast_force_n",
        ),
        ("pad_forces.csv", "time_s,sleeper_0_n,sleeper_1_n"),
        (
            "spectrum.csv",
            "frequency_hz,contact_force_amplitude_n,wheel_acceleration_amplitude_m_s2",
        ),
        ("impact_spectrum.csv", "frequency_hz,"),
        ("summary.json", "{"),
        ("config.toml", "# vtrack configuration"),
    ] {
        let text =
            std::fs::read_to_string(out.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(
            text.starts_with(header),
            "{file} starts with {:?}",
            &text[..80.min(text.len())]
        );
    }
    let v = summary_json(&out.join("summary.json"));
    for key in [
        "preset",
        "dofs",
        "steps",
        "dt_s",
        "duration_s",
        "wall_time_s",
        "static_contact_force_n",
        "peak_contact_force_n",
        "peak_contact_force_time_s",
        "min_contact_force_n",
        "dynamic_factor",
        "contact_losses",
        "contact_loss_count",
        "sleepers",
        "impacts",
        "contact_force_spectrum_peak_hz",
        "contact_force_spectrum_peak_n",
        "wheel_acceleration_spectrum_peak_hz",
        "impact_spectrum_peak_hz",
        "impact_spectrum_peak_n",
    ] {
        assert!(v.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(v["steps"], 1000);
    assert!((v["static_contact_force_n"].as_f64().unwrap() - 1e5).abs() < 1e-3);
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
    // 0.01 s at the 1e-5 s default output interval: 1001 rows + header.
    assert_eq!(
        std::fs::read_to_string(out.join("timeseries.csv"))
            .unwrap()
            .lines()
            .count(),
        1002
    );
}

#[test]
fn invalid_fields_are_named_and_nothing_is_written() {
    let d = scratch("bad");
    let o = vtrack(
        &[
            "run",
            "--out",
            "out",
            "--set",
            "vehicle.speed_kmh=-10",
            "--set",
            "track.pad_stiffness=0",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("vehicle.speed_kmh = -10: allowed [0, 500] km/h"),
        "{err}"
    );
    assert!(
        err.contains("track.pad_stiffness = 0: allowed (0, 1e11] N/m"),
        "{err}"
    );
    assert!(!d.join("out").exists());
    let o = vtrack(
        &["run", "--out", "out", "--set", "vehicle.speeed_kmh=10"],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8(o.stderr).unwrap().contains("speeed_kmh"));
    std::fs::write(d.join("broken.toml"), "[vehicle]\nspeed_kmh = \"fast\"\n").unwrap();
    let o = vtrack(&["run", "broken.toml", "--out", "out"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8(o.stderr).unwrap().contains("speed_kmh"));
    let o = vtrack(&["run", "missing.toml"], &d);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn a_diverging_run_stops_with_time_and_hint_and_writes_nothing() {
    let d = scratch("diverge");
    // A Newton tolerance no iteration can reach makes the first step fail.
    let mut args = vec![
        "run",
        "--out",
        "out",
        "--set",
        "simulation.newton_tolerance=1e-300",
        "--set",
        "simulation.max_newton_iterations=3",
    ];
    args.extend_from_slice(SHORT);
    let o = vtrack(&args, &d);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("diverged at t = ") && err.contains("Hint:"),
        "{err}"
    );
    assert!(!d.join("out").exists() || std::fs::read_dir(d.join("out")).unwrap().next().is_none());
}

#[test]
fn rail_unevenness_is_read_from_a_csv_beside_the_config() {
    let d = scratch("csv");
    // A 1 mm cosine dip 0.4 m long, 0.5 m ahead of the wheel, as points 10 mm apart.
    let mut csv = String::from("x_m,dz_m\n");
    for i in 0..=40 {
        let u = i as f64 * 0.01;
        csv.push_str(&format!(
            "{},{}\n",
            4.1 + u,
            -0.5e-3 * (1.0 - (2.0 * std::f64::consts::PI * u / 0.4).cos())
        ));
    }
    std::fs::write(d.join("dip.csv"), csv).unwrap();
    let cfg = String::from_utf8(vtrack(&["config", "--preset", "zygiene2015-smooth"], &d).stdout)
        .unwrap();
    let cfg = cfg.replace("[rail_geometry]", "[rail_geometry]\ncsv = \"dip.csv\"");
    std::fs::write(d.join("case.toml"), cfg).unwrap();
    let o = vtrack(
        &[
            "run",
            "case.toml",
            "--out",
            "o",
            "--set",
            "vehicle.start_position=3.6",
            "--set",
            "simulation.duration=0.05",
            "--set",
            "simulation.time_step=1e-5",
            "--set",
            "contact.points=201",
            "-q",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = summary_json(&d.join("o/summary.json"));
    // The dip unloads the wheel as it enters and loads it as it leaves (±50 % and more at
    // 100 km/h: 2πV/L = 437 rad/s makes the wheel follow with ~0.5 mm·m ω² ≫ its load share).
    assert!(v["peak_contact_force_n"].as_f64().unwrap() > 1.5e5);
    assert!(v["min_contact_force_n"].as_f64().unwrap() < 0.7e5);
    // The saved configuration holds the points and no longer names the CSV.
    let used = std::fs::read_to_string(d.join("o/config.toml")).unwrap();
    assert!(!used.contains("dip.csv") && used.contains("points = [[4.1"));
    std::fs::write(d.join("dip.csv"), "x_m,dz_m\n1.0,abc\n").unwrap();
    let o = vtrack(&["run", "case.toml", "--out", "o2"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8(o.stderr).unwrap().contains("dip.csv:2"));
}

#[test]
fn flat_prints_every_relation() {
    let o = vtrack(
        &[
            "flat",
            "--length-mm",
            "100",
            "--radius-m",
            "0.495",
            "--depth-mm",
            "1.56",
        ],
        &std::env::temp_dir(),
    );
    assert!(o.status.success());
    let t = String::from_utf8(o.stdout).unwrap();
    // Chord 2.5317 mm (MODEL.md §4), L²/8R = 2.5253, L²/16R = 1.2626, Sladkovskij at the chord
    // returns the 100 mm; for 1.56 mm: 2 sqrt(2·495·1.56 − 1.56²) = 78.57 mm.
    for needle in [
        "2.5317 mm",
        "2.5253 mm",
        "1.2626 mm",
        "100.0000 mm",
        "78.5",
        "Uzzal",
    ] {
        assert!(t.contains(needle), "{needle} missing in\n{t}");
    }
    // An out-of-range value is an invalid input (2) that names the flag and the range; a
    // malformed command line is a usage error (1).
    let o = vtrack(&["flat", "--length-mm=-3"], &std::env::temp_dir());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--length-mm = -3: allowed (0, 247.5] mm"));
    let o = vtrack(&["flat", "--length-mm", "-3"], &std::env::temp_dir());
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn a_measured_tread_is_read_from_a_csv() {
    let d = scratch("tread");
    // A 1 mm haversine flat 80 mm long at the top of a 0.495 m wheel, sampled every 1 mm of arc.
    let (r0, l, depth) = (0.495f64, 0.08f64, 1e-3f64);
    let circ = 2.0 * std::f64::consts::PI * r0;
    let centre = 0.5 * circ;
    let mut csv = String::from("arc_m,deviation_m\n");
    let n = (circ / 1e-3) as usize;
    for i in 0..n {
        let arc = i as f64 * circ / n as f64;
        let u = arc - (centre - 0.5 * l);
        let dev = if (0.0..l).contains(&u) {
            -0.5 * depth * (1.0 - (2.0 * std::f64::consts::PI * u / l).cos())
        } else {
            0.0
        };
        csv.push_str(&format!("{arc},{dev}\n"));
    }
    std::fs::write(d.join("tread.csv"), csv).unwrap();
    std::fs::write(
        d.join("case.toml"),
        "[wheel]\nrepresentation = \"exact\"\n\n[[wheel.defects]]\ntype = \"measured\"\ncsv = \"tread.csv\"\nabscissa = \"arc-length\"\n",
    )
    .unwrap();
    let o = vtrack(
        &[
            "run",
            "case.toml",
            "--out",
            "o",
            "--set",
            "simulation.duration=0.075",
            "--set",
            "simulation.time_step=1e-5",
            "--set",
            "contact.points=401",
            "-q",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = summary_json(&d.join("o/summary.json"));
    // The measured flat passes the contact at 0.056 s and loads the wheel well above 100 kN.
    assert!(
        v["peak_contact_force_n"].as_f64().unwrap() > 1.3e5,
        "{}",
        v["peak_contact_force_n"]
    );
    let used = std::fs::read_to_string(d.join("o/config.toml")).unwrap();
    assert!(
        !used.contains("tread.csv"),
        "points are inlined in the saved configuration"
    );
}

#[test]
fn every_run_draws_its_plots_with_units() {
    let d = scratch("plots");
    let mut args = vec!["run", "--preset", "zygiene2015", "--out", "out"];
    args.extend_from_slice(SHORT);
    let o = vtrack(&args, &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (file, units) in [
        ("contact_force.svg", &["time, s", "contact force, kN"][..]),
        (
            "impact_zoom.svg",
            &["time from the impact, ms", "contact force, kN"][..],
        ),
        ("displacements.svg", &["vertical displacement, mm"][..]),
        ("pad_forces.svg", &["pad force, kN", "sleeper "][..]),
        (
            "sleeper_peaks.svg",
            &["position along the rail, m", "pad force, kN"][..],
        ),
        (
            "spectrum_force.svg",
            &["frequency, Hz", "amplitude, kN"][..],
        ),
        (
            "spectrum_acceleration.svg",
            &[
                "frequency, Hz",
                "amplitude, m/s²",
                "contact mass m1",
                "wheelset m2",
            ][..],
        ),
        ("sliding_velocity.svg", &["sliding velocity, m/s"][..]),
        ("creepage.svg", &["creepage"][..]),
        ("friction_force.svg", &["friction force, kN"][..]),
        ("friction_torque.svg", &["torque, kN m"][..]),
    ] {
        let png = std::fs::read(d.join("out/plots").join(file.replace(".svg", ".png"))).unwrap();
        assert!(
            png.starts_with(b"\x89PNG") && png.len() > 5000,
            "{file}: PNG of {} bytes",
            png.len()
        );
        let svg = std::fs::read_to_string(d.join("out/plots").join(file))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{file}"
        );
        assert!(svg.contains("<path d=\"M"), "{file} has a curve");
        for u in units {
            assert!(svg.contains(u), "{file} lacks {u:?}");
        }
    }
}

#[test]
fn the_report_is_one_self_contained_page() {
    let d = scratch("report");
    let mut args = vec!["run", "--preset", "zygiene2015", "--out", "out"];
    args.extend_from_slice(SHORT);
    let o = vtrack(&args, &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(d.join("out/report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    for section in [
        "<h2>Summary</h2>",
        "<h2>Contact losses</h2>",
        "<h2>Impacts</h2>",
        "<h2>Plots</h2>",
        "<h2>Configuration</h2>",
    ] {
        assert!(html.contains(section), "{section}");
    }
    // Every plot inline, nothing fetched from anywhere.
    assert_eq!(html.matches("<svg").count(), 11);
    let without_ns = html.replace("http://www.w3.org/2000/svg", "");
    for external in ["http://", "https://", "<script", "<link", "src="] {
        assert!(
            !without_ns.contains(external),
            "report refers to {external}"
        );
    }
    assert!(html.contains("static contact force") && html.contains("100.00 kN"));
}
