//! Regression tests of the hardening issue: one test per defect of the adversarial campaign,
//! named after it (dNN), each reproducing the reported case.

mod common;
use common::{scratch, vtrack};
use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// A short run of the reference case (the campaign's `S`).
const S: &[&str] = &[
    "--set",
    "simulation.duration=0.005",
    "--set",
    "simulation.time_step=1e-5",
    "--set",
    "contact.points=201",
];

fn args<'a>(head: &[&'a str], tail: &[&'a str]) -> Vec<&'a str> {
    head.iter().chain(tail).copied().collect()
}

fn spawn(args: &[&str], dir: &Path, stdout: Stdio, stderr: Stdio) -> Child {
    Command::new(env!("CARGO_BIN_EXE_vtrack"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .expect("vtrack starts")
}

/// Waits at most `limit` for the child; kills it and fails the test on a hang.
fn wait(mut child: Child, limit: Duration) -> ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("vtrack hung for more than {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name}");
}

fn stderr_of(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn temporaries(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for sub in ["", "plots", "spectra"] {
        if let Ok(rd) = std::fs::read_dir(dir.join(sub)) {
            for e in rd.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if n.ends_with(".tmp") {
                    found.push(n);
                }
            }
        }
    }
    found
}

#[test]
fn d01_a_standing_wheel_plots_without_hanging() {
    let d = scratch("d01");
    let a = args(
        &[
            "run",
            "--preset",
            "rigid-rail",
            "--set",
            "vehicle.speed_kmh=0",
            "--out",
            "o",
            "-q",
        ],
        S,
    );
    let s = wait(
        spawn(&a, &d, Stdio::null(), Stdio::null()),
        Duration::from_secs(120),
    );
    assert!(s.success(), "{s:?}");
    assert!(d.join("o/plots/contact_force.svg").exists());
}

#[test]
fn d02_a_reader_that_has_gone_is_not_a_panic() {
    let d = scratch("d02");
    // stdout closed at once: `vtrack presets | head -0`.
    for a in [
        vec!["presets"],
        vec!["config"],
        args(&["run", "--out", "o"], S),
    ] {
        let mut c = spawn(&a, &d, Stdio::piped(), Stdio::piped());
        drop(c.stdout.take());
        let mut err = String::new();
        let mut e = c.stderr.take().unwrap();
        let s = wait(c, Duration::from_secs(120));
        e.read_to_string(&mut err).unwrap();
        assert_ne!(s.code(), Some(101), "{a:?} panicked: {err}");
        assert!(s.success(), "{a:?}: {s:?} {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(summary(&d.join("o"))["completed"].as_bool().unwrap());
    // stderr closed too: the run still writes its outputs.
    let _ = std::fs::remove_dir_all(d.join("o2"));
    let mut c = spawn(
        &args(&["run", "--out", "o2"], S),
        &d,
        Stdio::piped(),
        Stdio::piped(),
    );
    drop(c.stdout.take());
    drop(c.stderr.take());
    let s = wait(c, Duration::from_secs(120));
    assert!(s.success(), "{s:?}");
    assert!(summary(&d.join("o2"))["completed"].as_bool().unwrap());
}

/// Starts the full-length reference run (tens of seconds) and signals it once it steps.
fn interrupted_run(d: &Path, out: &str, sig: &str, after: Duration) -> ExitStatus {
    let c = spawn(
        &["run", "--out", out, "-q", "--set", "contact.points=201"],
        d,
        Stdio::null(),
        Stdio::null(),
    );
    std::thread::sleep(after);
    signal(&c, sig);
    wait(c, Duration::from_secs(120))
}

#[test]
fn d03_sigterm_and_sighup_stop_a_run_with_partial_results() {
    let d = scratch("d03");
    for sig in ["TERM", "HUP"] {
        let out = format!("o-{sig}");
        let s = interrupted_run(&d, &out, sig, Duration::from_millis(1500));
        assert_eq!(s.code(), Some(130), "SIG{sig}: {s:?}");
        let v = summary(&d.join(&out));
        assert!(!v["completed"].as_bool().unwrap(), "SIG{sig}");
        assert!(d.join(&out).join("timeseries.csv").exists());
    }
}

#[test]
fn d04_a_decimal_comma_csv_is_refused_with_file_line_and_column() {
    let d = scratch("d04");
    std::fs::write(d.join("rail.csv"), "x_m;dz_m\n10,5;0,001\n11,0;0\n").unwrap();
    std::fs::write(d.join("case.toml"), "[rail_geometry]\ncsv = \"rail.csv\"\n").unwrap();
    let o = vtrack(&args(&["run", "case.toml", "--out", "o"], S), &d);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr_of(&o);
    assert!(
        e.contains("rail_geometry.csv") && e.contains("rail.csv:2, column x_m"),
        "{e}"
    );
    assert!(e.contains("decimal comma"), "{e}");
    assert!(!d.join("o").exists());
    // Three cells on a row of a two-column file.
    std::fs::write(d.join("rail.csv"), "x_m,dz_m\n10,0,1\n11,0\n").unwrap();
    let o = vtrack(&args(&["run", "case.toml", "--out", "o"], S), &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr_of(&o).contains("rail.csv:2"), "{}", stderr_of(&o));
}

#[test]
fn d05_a_bom_without_header_keeps_the_first_row() {
    let d = scratch("d05");
    std::fs::write(d.join("rail.csv"), "\u{feff}9.0,0\n9.5,-0.001\n10.0,0\n").unwrap();
    std::fs::write(d.join("case.toml"), "[rail_geometry]\ncsv = \"rail.csv\"\n").unwrap();
    common::ok(&vtrack(
        &args(&["run", "case.toml", "--out", "o", "-q"], S),
        &d,
    ));
    let used = std::fs::read_to_string(d.join("o/config.toml")).unwrap();
    assert!(
        used.contains("points = [[9.0, 0.0], [9.5, -0.001], [10.0, 0.0]]"),
        "{used}"
    );
}

#[test]
fn d06_nan_and_infinities_are_refused_naming_the_field() {
    let d = scratch("d06");
    for (key, v) in [
        ("vehicle.start_position", "nan"),
        ("contact.hertz_constant", "inf"),
        ("contact.window_length", "-inf"),
        ("track.lumped.stiffness", "nan"),
    ] {
        let set = format!("{key}={v}");
        let o = vtrack(&args(&["run", "--out", "o", "--set", &set], S), &d);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr_of(&o));
        assert!(stderr_of(&o).contains(key), "{set}: {}", stderr_of(&o));
    }
    assert!(!d.join("o").exists());
}

#[test]
fn d07_toml_syntax_errors_keep_line_column_and_key() {
    let d = scratch("d07");
    for (text, needle) in [
        ("[vehicle]\nm1 = 1e309\n", "m1 = 1e309"),
        ("[vehicle]\nm1 = 90.0\n[vehicle]\nm2 = 1.0\n", "vehicle"),
        ("[vehicle]\nm1 = 9\u{0}0\n", "line 2"),
    ] {
        std::fs::write(d.join("bad.toml"), text).unwrap();
        let o = vtrack(&["run", "bad.toml", "--out", "o"], &d);
        assert_eq!(o.status.code(), Some(2), "{text:?}");
        let e = stderr_of(&o);
        assert!(e.contains("line ") && e.contains(needle), "{text:?}: {e}");
    }
}

#[test]
fn d08_a_rerun_removes_the_files_of_the_previous_run() {
    let d = scratch("d08");
    common::ok(&vtrack(&args(&["run", "--out", "o", "-q"], S), &d));
    common::ok(&vtrack(&["spectrum", "o", "--channel", "a1_m_s2"], &d));
    assert!(
        d.join("o/spectra/a1_m_s2.csv").exists()
            || std::fs::read_dir(d.join("o/spectra")).unwrap().count() > 0
    );
    std::fs::write(d.join("o/notes.txt"), "mine").unwrap();
    let a = args(&["run", "--preset", "rigid-rail", "--out", "o", "-q"], S);
    common::ok(&vtrack(&a, &d));
    assert_eq!(
        std::fs::read_dir(d.join("o/spectra")).unwrap().count(),
        0,
        "spectra of the old run"
    );
    assert!(
        !d.join("o/plots/pad_forces.svg").exists(),
        "pad forces of the old track"
    );
    assert!(d.join("o/notes.txt").exists(), "a user's file is kept");
}

#[test]
fn d09_documented_spectrum_names_are_accepted() {
    let d = scratch("d09");
    for name in ["fra-4", "fra4"] {
        let set = format!("rail_geometry.random = {{ spectrum = \"{name}\" }}");
        let o = vtrack(&args(&["config", "--set", &set], &[]), &d);
        assert!(o.status.success(), "{name}: {}", stderr_of(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("spectrum = \"fra-4\""));
    }
}

#[test]
fn d10_type_errors_name_the_key_the_range_and_the_unit() {
    let d = scratch("d10");
    std::fs::write(
        d.join("flat.toml"),
        "[[wheel.defects]]\ntype = \"chord-flat\"\nlength = \"long\"\ncentre_angle = 3.1\n",
    )
    .unwrap();
    let o = vtrack(&["run", "flat.toml", "--out", "o"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr_of(&o).contains("wheel.defects[0].length"),
        "{}",
        stderr_of(&o)
    );
    let o = vtrack(
        &["run", "--out", "o", "--set", "vehicle.speed_kmh=fast"],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    let e = stderr_of(&o);
    assert!(
        e.contains("vehicle.speed_kmh") && e.contains("a number in [0, 500] km/h"),
        "{e}"
    );
    let o = vtrack(&["run", "--out", "o", "--set", "vehicle.model=1"], &d);
    let e = stderr_of(&o);
    assert!(e.contains("one of four-mass | single-mass | bogie"), "{e}");
}

#[test]
fn d11_d12_csv_errors_name_file_line_and_field_and_comments_may_precede_the_header() {
    let d = scratch("d11");
    std::fs::write(d.join("case.toml"), "[rail_geometry]\ncsv = \"rail.csv\"\n").unwrap();
    std::fs::write(d.join("rail.csv"), "x_m,dz_m\n9,0\n9.5,nan\n10,0\n").unwrap();
    let o = vtrack(&args(&["run", "case.toml", "--out", "o"], S), &d);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr_of(&o);
    assert!(
        e.contains("rail_geometry.csv: ") && e.contains("rail.csv:3, column dz_m"),
        "{e}"
    );
    std::fs::write(
        d.join("rail.csv"),
        "# surveyed 2026-11\n# metres\nx_m,dz_m\n9,0\n10,0\n",
    )
    .unwrap();
    common::ok(&vtrack(
        &args(&["run", "case.toml", "--out", "o", "-q"], S),
        &d,
    ));
}

#[test]
fn d13_a_huge_peak_count_is_refused() {
    let d = scratch("d13");
    common::ok(&vtrack(&args(&["run", "--out", "o", "-q"], S), &d));
    let o = vtrack(&["spectrum", "o", "--peaks", "18446744073709551615"], &d);
    assert_eq!(o.status.code(), Some(1), "{}", stderr_of(&o));
    assert!(stderr_of(&o).contains("--peaks"));
}

#[test]
fn d14_unevenness_and_initial_deformation_are_range_checked() {
    let d = scratch("d14");
    for set in [
        "rail_geometry.points=[[0.0,0.0],[10.0,1e300]]",
        "rail.initial_deformation=[[-1e308,0.0],[1e308,0.0]]",
    ] {
        let o = vtrack(&args(&["run", "--out", "o", "--set", set], S), &d);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr_of(&o));
        let key = set.split('=').next().unwrap();
        assert!(
            stderr_of(&o).contains(&format!("{key}[")),
            "{}",
            stderr_of(&o)
        );
    }
}

#[test]
fn d15_a_failure_before_the_first_step_says_so_and_names_the_fields() {
    let d = scratch("d15");
    let o = vtrack(
        &args(&["run", "--out", "o", "--set", "vehicle.k12=1e-308"], S),
        &d,
    );
    assert_eq!(o.status.code(), Some(3));
    let e = stderr_of(&o);
    assert!(
        e.contains("before the first step") && e.contains("vehicle.k12"),
        "{e}"
    );
    assert!(!e.contains("buckling?"), "{e}");
}

#[test]
fn d16_an_output_path_that_is_a_file_fails_before_the_run() {
    let d = scratch("d16");
    std::fs::write(d.join("taken"), "x").unwrap();
    let t0 = Instant::now();
    // The full reference run would take tens of seconds: the check comes first.
    let o = vtrack(&["run", "--out", "taken"], &d);
    assert_eq!(o.status.code(), Some(1));
    assert!(t0.elapsed() < Duration::from_secs(10));
    assert!(stderr_of(&o).contains("taken"), "{}", stderr_of(&o));
}

#[test]
fn d17_a_table_given_as_an_array_is_refused() {
    let d = scratch("d17");
    for text in ["vehicle = [\"single-mass\", 60.0]\n", "simulation = []\n"] {
        std::fs::write(d.join("arr.toml"), text).unwrap();
        let o = vtrack(&["run", "arr.toml", "--out", "o"], &d);
        assert_eq!(o.status.code(), Some(2), "{text}");
        assert!(stderr_of(&o).contains("a table"), "{}", stderr_of(&o));
    }
}

#[test]
fn d18_sections_the_model_does_not_use_are_validated() {
    let d = scratch("d18");
    let o = vtrack(
        &args(&["run", "--out", "o", "--set", "track.lumped.mass=nan"], S),
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr_of(&o).contains("track.lumped.mass = NaN"),
        "{}",
        stderr_of(&o)
    );
    assert!(!d.join("o").exists());
}

#[test]
fn d19_a_signal_in_the_first_milliseconds_leaves_no_temporaries() {
    let d = scratch("d19");
    // From 20 ms on: a signal that arrives while the kernel is still loading the program
    // (the first millisecond or two) reaches no code of ours, so nothing can catch it; the
    // handler is the first thing `main` installs.
    for (k, ms) in [20u64, 50, 120, 300].iter().enumerate() {
        let out = format!("o{k}");
        let s = interrupted_run(&d, &out, "INT", Duration::from_millis(*ms));
        // Stopped (130) with its partial results, never killed by the signal.
        assert_eq!(s.code(), Some(130), "after {ms} ms: {s:?}");
        assert!(
            temporaries(&d.join(&out)).is_empty(),
            "{:?}",
            temporaries(&d.join(&out))
        );
    }
}

#[test]
fn d20_many_links_changing_together_do_not_overflow_the_column_cache() {
    let d = scratch("d20");
    let a = args(
        &[
            "run",
            "--preset",
            "uic60",
            "--set",
            "rail.elements_per_bay=10",
            "--set",
            "simulation.gravity=0.01",
            "--out",
            "o",
            "-q",
        ],
        &[
            "--set",
            "simulation.duration=0.05",
            "--set",
            "simulation.time_step=1e-5",
        ],
    );
    let o = vtrack(&a, &d);
    assert_ne!(o.status.code(), Some(101), "{}", stderr_of(&o));
    assert!(!stderr_of(&o).contains("panicked"), "{}", stderr_of(&o));
}

#[test]
fn a_time_step_coarser_than_the_contact_resolves_is_warned_about() {
    let d = scratch("dt");
    let o = vtrack(
        &[
            "run",
            "--out",
            "o",
            "-q",
            "--set",
            "simulation.time_step=1e-3",
            "--set",
            "simulation.duration=0.01",
        ],
        &d,
    );
    assert!(
        stderr_of(&o).contains("coarser than a tenth of the contact period"),
        "{}",
        stderr_of(&o)
    );
}

#[test]
fn a_random_profile_is_generated_fast_or_refused_for_memory_naming_the_field() {
    // 20,000 components every 62.5 µm over 21.7 m: refused before issue 26 (4e9 terms of a
    // sum of cosines); by inverse FFT it is a 2^19-point transform.
    let d = scratch("random");
    let set = "rail_geometry.random={spectrum=\"fra-4\", components=20000, wavelength_min=0.001}";
    let t0 = Instant::now();
    let o = vtrack(&args(&["run", "--out", "o", "--set", set], S), &d);
    assert_eq!(o.status.code(), Some(0), "{}", stderr_of(&o));
    assert!(t0.elapsed() < Duration::from_secs(20));
    // 3.8 km of λ_min/16 knots at 1 mm: 6.1e7 knots, beyond the 5e7 that memory allows.
    let o = vtrack(
        &args(
            &[
                "run",
                "--out",
                "o2",
                "--set",
                set,
                "--set",
                "track.bays=7000",
                "--set",
                "track.window.bays=40",
            ],
            S,
        ),
        &d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr_of(&o));
    assert!(
        stderr_of(&o).contains("rail_geometry.random.wavelength_min")
            && stderr_of(&o).contains("knots"),
        "{}",
        stderr_of(&o)
    );
}
