//! Regression tests of the second hardening round: one test per defect of the campaign
//! against the surfaces added since the first (sweep files and merges, kam, wayside,
//! receptance), named after it (eNN), each reproducing the reported case with its own inputs.

mod common;
use common::{ok, scratch, vtrack};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write(d: &Path, name: &str, text: &str) {
    std::fs::write(d.join(name), text).unwrap();
}

/// The data rows of a CSV file, read strictly (every row as wide as the header).
fn csv_rows(p: &Path) -> Vec<csv::StringRecord> {
    let mut r = csv::ReaderBuilder::new()
        .flexible(false)
        .from_path(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    r.records()
        .map(|x| x.unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .collect()
}

/// Ten coarse impact cases (5 speeds × 2 flats): about a tenth of a second each.
const TEN: &str = r#"
preset = "zygiene2015"
set = ["simulation.time_step=2e-5", "contact.points=201"]
mode = "impact"
impact_position = "flat"
[[axis]]
key = "vehicle.speed_kmh"
values = [40, 60, 80, 100, 120]
[[axis]]
key = "flat.length_mm"
values = [60, 100]
"#;

#[test]
fn e01_a_value_added_in_front_or_repeated_keeps_every_case_under_its_index() {
    let d = scratch("e01");
    let one = TEN
        .replace("[40, 60, 80, 100, 120]", "[60]")
        .replace("[60, 100]", "[60]");
    write(&d, "a.toml", &one);
    ok(&vtrack(
        &["sweep", "a.toml", "--out", "s", "--jobs", "1"],
        &d,
    ));
    // A value added in front: the old case is reused and renumbered, the new one runs.
    write(
        &d,
        "b.toml",
        &one.replace("values = [60]\n[[axis]]", "values = [100, 60]\n[[axis]]"),
    );
    let t = ok(&vtrack(
        &["sweep", "b.toml", "--out", "s", "--jobs", "1"],
        &d,
    ));
    assert!(t.contains("2 cases (1 run now, 1 resumed"), "{t}");
    let rows = csv_rows(&d.join("s/cases.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!((&rows[0][0], &rows[1][0]), ("0", "1"));
    // A repeated value: three planned cases, three rows, two computed configurations.
    write(
        &d,
        "c.toml",
        &one.replace(
            "values = [60]\n[[axis]]",
            "values = [60, 60, 100]\n[[axis]]",
        ),
    );
    let t = ok(&vtrack(
        &["sweep", "c.toml", "--out", "s", "--jobs", "1"],
        &d,
    ));
    assert!(t.contains("3 cases (0 run now, 3 resumed"), "{t}");
    assert_eq!(csv_rows(&d.join("s/cases.csv")).len(), 3);
}

#[test]
fn e02_merge_refuses_missing_repeated_or_mismatched_shards_and_reads_every_part_first() {
    let d = scratch("e02");
    write(&d, "ten.toml", TEN);
    for k in 1..=3 {
        ok(&vtrack(
            &[
                "sweep",
                "ten.toml",
                "--shard",
                &format!("{k}/3"),
                "--out",
                &format!("s{k}"),
            ],
            &d,
        ));
    }
    ok(&vtrack(
        &["sweep", "ten.toml", "--shard", "2/2", "--out", "h2"],
        &d,
    ));
    for (parts, want) in [
        (vec!["s1", "s2"], "shard 3 of 3 not given"),
        (vec!["s1", "s1"], "holds shard 1/3 again"),
        (vec!["s1", "h2"], "different shardings"),
        (vec!["s1"], "not given"),
    ] {
        let mut a = vec!["sweep", "merge"];
        a.extend(&parts);
        a.extend(["--out", "m"]);
        let o = vtrack(&a, &d);
        assert_eq!(o.status.code(), Some(2), "{parts:?}: {}", err(&o));
        assert!(err(&o).contains(want), "{parts:?}: {}", err(&o));
        assert!(!d.join("m").exists(), "{parts:?}: nothing written");
    }
    // Told to, it merges what there is and says what is missing.
    let t = ok(&vtrack(
        &[
            "sweep",
            "merge",
            "s1",
            "s2",
            "--out",
            "m",
            "--allow-missing",
        ],
        &d,
    ));
    assert!(
        t.contains("7 of 10 planned cases") && t.contains("missing 3"),
        "{t}"
    );
    assert_eq!(csv_rows(&d.join("m/cases.csv")).len(), 7);
    // A damaged part refuses the merge before anything is written.
    let f = std::fs::read_dir(d.join("s2/cases"))
        .unwrap()
        .flatten()
        .next()
        .unwrap()
        .path();
    let text = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, &text[..40]).unwrap();
    let o = vtrack(&["sweep", "merge", "s1", "s2", "s3", "--out", "m2"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("not a committed case"), "{}", err(&o));
    assert!(!d.join("m2").exists());
    // The whole set merges to the ten cases.
    std::fs::write(&f, text).unwrap();
    let t = ok(&vtrack(
        &["sweep", "merge", "s1", "s2", "s3", "--out", "m3"],
        &d,
    ));
    assert!(t.contains("10 of 10 planned cases"), "{t}");
}

/// A sweep table with one successful case (one flat length at its speed).
const ONE_ROW: &str = "case_index,status,speed_kmh,wheel_radius_m,static_wheel_load_n,flat_length_m,flat_depth_m,impact_force_above_static_n,impact_bay_fraction\n0,ok,60,0.46,100000,0.06,0.000978,150000,0.5\n";

#[test]
fn e03_a_table_with_one_length_at_a_speed_is_refused_not_a_panic() {
    let d = scratch("e03");
    write(&d, "t.csv", ONE_ROW);
    write(&d, "r.csv", "speed_kmh,peak_kn,static_kn\n60,300,100\n");
    let o = vtrack(
        &["wayside", "size", "r.csv", "--table", "t.csv", "--out", "o"],
        &d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("no speed with at least 3 flat lengths"),
        "{}",
        err(&o)
    );
}

#[test]
fn e04_a_huge_axis_is_refused_before_anything_is_allocated() {
    let d = scratch("e04");
    for count in ["1000000000000", "10000000"] {
        write(
            &d,
            "big.toml",
            &format!("preset = \"zygiene2015\"\n[[axis]]\nkey = \"vehicle.speed_kmh\"\nfrom = 60\nto = 100\ncount = {count}\n"),
        );
        let t0 = Instant::now();
        let o = vtrack(&["sweep", "big.toml", "--out", "o"], &d);
        assert_eq!(o.status.code(), Some(1), "{}", err(&o));
        assert!(
            err(&o).contains("allowed at most 1000000 cases"),
            "{}",
            err(&o)
        );
        assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    }
}

/// A sweep folder whose table is `csv` (what `kam fit` reads).
fn sweep_folder(d: &Path, name: &str, csv: &str) {
    std::fs::create_dir_all(d.join(name)).unwrap();
    write(&d.join(name), "cases.csv", csv);
}

/// Impacts of a smooth law F = 2e6 L (V/20)^0.6 (R/0.46)^-0.3 (P/1e5)^0.4 with 1 % of
/// deterministic scatter on a 4 × 3 × 3 × 3 grid (chord flats: three values of each input
/// determine R3's squares), with `bad` appended.
fn fit_table(bad: &str) -> String {
    // With a curve per impact (ξ_C, n1, n2, L0) as R3 needs.
    let mut s = String::from("status,speed_kmh,flat_length_m,flat_depth_m,wheel_radius_m,static_wheel_load_n,impact_force_above_static_n,kam_xi_c,kam_n1,kam_n2,kam_l0_m\n");
    for v in [30.0, 60.0, 90.0, 120.0] {
        for l in [0.03, 0.06, 0.1] {
            for r in [0.43, 0.5, 0.6] {
                for p in [60e3, 100e3, 140e3] {
                    let k = (v * 7.0 + l * 1e3 + r * 100.0 + p * 1e-3) as u64;
                    let scatter = 1.0 + 0.01 * ((k * 2654435761 % 1000) as f64 / 500.0 - 1.0);
                    let f = scatter
                        * 2e6
                        * l
                        * (v / 3.6f64 / 20.0).powf(0.6)
                        * (r / 0.46f64).powf(-0.3)
                        * (p / 1e5f64).powf(0.4);
                    let dep = vtrack_core::flat::chord_depth(l, r);
                    let xi = 0.3 + 0.001 * v;
                    s.push_str(&format!(
                        "ok,{v},{l},{dep},{r},{p},{f},{xi},0.5,1.0,{}\n",
                        0.6 * l
                    ));
                }
            }
        }
    }
    s.push_str(bad);
    s
}

#[test]
fn e05_kam_fit_leaves_bad_rows_out_by_line_and_never_writes_a_nan() {
    let d = scratch("e05");
    sweep_folder(
        &d,
        "s",
        &fit_table("ok,0,0.06,0.00098,0.46,100000,150000,0.3,0.5,1.0,0.036\n"),
    );
    let t = ok(&vtrack(
        &["kam", "fit", "s", "--out", "k.toml", "--folds", "4"],
        &d,
    ));
    assert!(
        t.contains("left out 1 rows") && t.contains("line 110, column speed_kmh = 0"),
        "{t}"
    );
    let cal = std::fs::read_to_string(d.join("k.toml")).unwrap();
    assert!(
        !cal.to_lowercase().contains("nan") && !cal.contains("inf"),
        "{cal}"
    );
    // Worn flats that are all new: no depth to fit, and no calibration written.
    sweep_folder(&d, "w", &fit_table(""));
    let o = vtrack(
        &[
            "kam", "fit", "s", "--worn", "w", "--out", "k2.toml", "--folds", "4",
        ],
        &d,
    );
    assert_ne!(o.status.code(), Some(0), "{}", err(&o));
    assert!(!d.join("k2.toml").exists());
    // --folds 2 on few impacts names the flag.
    let o = vtrack(&["kam", "fit", "s", "--out", "k3.toml", "--folds", "2"], &d);
    if !o.status.success() {
        assert!(err(&o).contains("--folds 2"), "{}", err(&o));
    }
}

#[test]
fn e06_every_csv_with_text_cells_is_valid_rfc_4180() {
    let d = scratch("e06");
    write(
        &d,
        "r.csv",
        "station,train,speed_kmh,peak_kn,static_kn\n\"KAI, north\",\"T \"\"1\"\"\",60,300,100\n\"line\nbreak\",T2,60,430,100\nS3,T3,80,90,100\n",
    );
    ok(&vtrack(&["wayside", "size", "r.csv", "--out", "o"], &d));
    for f in ["sized.csv", "alarms.csv", "bad_rows.csv"] {
        let rows = csv_rows(&d.join("o").join(f));
        assert!(!rows.is_empty(), "{f}");
    }
    let sized = csv_rows(&d.join("o/sized.csv"));
    assert_eq!(&sized[0][1], "KAI, north");
    assert_eq!(&sized[1][1], "line\nbreak");
    ok(&vtrack(&["receptance", "--points", "5", "--out", "rc"], &d));
    assert_eq!(csv_rows(&d.join("rc/curves.csv")).len(), 2);
}

#[test]
fn e08_a_damaged_calibration_is_refused_naming_file_and_key() {
    let d = scratch("e08");
    let good = vtrack_impact::Calibration::reference().to_toml();
    write(
        &d,
        "empty.toml",
        &good.replacen("coefficients = [", "coefficients = [] #", 1),
    );
    write(
        &d,
        "reversed.toml",
        &good.replace(
            "speed_kmh = [15.367, 124.865]",
            "speed_kmh = [124.865, 15.367]",
        ),
    );
    for (f, key) in [
        ("empty.toml", "r3.ln_f_max.coefficients"),
        ("reversed.toml", "domain.speed_kmh"),
    ] {
        let o = vtrack(
            &[
                "kam",
                "predict",
                "--speed-kmh",
                "100",
                "--flat-length-mm",
                "100",
                "--calibration",
                f,
            ],
            &d,
        );
        assert_eq!(o.status.code(), Some(2), "{f}");
        assert!(err(&o).contains(f) && err(&o).contains(key), "{}", err(&o));
    }
}

#[test]
fn e09_refusals_leave_no_output_behind() {
    let d = scratch("e09");
    // Constant measured peaks: the reason says so, and no comparison.csv is left.
    write(
        &d,
        "c.csv",
        "speed_kmh,peak_kn,static_kn,flat_length_mm\n60,300,100,60\n70,300,100,60\n80,300,100,60\n",
    );
    let o = vtrack(&["wayside", "compare", "c.csv", "--out", "w"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("all equal"), "{}", err(&o));
    assert!(!d.join("w/comparison.csv").exists());
    // A decay rate with no third-octave band in range: refused before any file.
    let o = vtrack(
        &[
            "receptance",
            "--decay",
            "--from-hz",
            "20000",
            "--to-hz",
            "20010",
            "--out",
            "r",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(!d.join("r/receptance.csv").exists());
}

#[test]
fn e10_a_signal_while_the_results_are_written_exits_by_whether_they_are_complete() {
    let d = scratch("e10");
    for (k, ms) in [150u64, 400, 700].iter().enumerate() {
        let out = format!("o{k}");
        let mut c = Command::new(env!("CARGO_BIN_EXE_vtrack"))
            .args([
                "run",
                "-q",
                "--out",
                &out,
                "--set",
                "simulation.duration=0.05",
                "--set",
                "simulation.time_step=1e-5",
                "--set",
                "contact.points=201",
            ])
            .current_dir(&d)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(*ms));
        let _ = Command::new("kill")
            .args(["-TERM", &c.id().to_string()])
            .status();
        let s = c.wait().unwrap();
        let summary = d.join(&out).join("summary.json");
        if !summary.exists() {
            // Stopped before the first step was written: nothing claims to be complete.
            assert_ne!(s.code(), Some(0));
            continue;
        }
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
        let completed = v["completed"].as_bool().unwrap();
        // 0 exactly when the results are complete, 130 exactly when they are partial.
        assert_eq!(
            s.code(),
            Some(if completed { 0 } else { 130 }),
            "after {ms} ms"
        );
    }
}

#[test]
fn e11_batch_messages_name_the_line_and_semicolon_files_are_read() {
    let d = scratch("e11");
    write(
        &d,
        "t.csv",
        "speed_kmh,flat_length_mm,radius_m,load_kn\n60,60,0.5,100\nsixty,60,0.5,100\n",
    );
    let o = vtrack(&["kam", "predict", "--input", "t.csv"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("line 3, column speed_kmh: 'sixty' is not a number"),
        "{}",
        err(&o)
    );
    write(
        &d,
        "s.csv",
        "speed_kmh;flat_length_mm;radius_m;load_kn\n60;60;0.5;100\n",
    );
    assert!(ok(&vtrack(&["kam", "predict", "--input", "s.csv"], &d)).contains("1 cases"));
}

#[test]
fn e12_inputs_that_would_give_non_finite_results_are_refused() {
    let d = scratch("e12");
    let o = vtrack(
        &[
            "kam",
            "predict",
            "--speed-kmh",
            "100",
            "--flat-length-mm",
            "100",
            "--method",
            "jenkins-p1",
            "--track",
            "1e308",
            "1e308",
            "1e308",
            "1e308",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    let o = vtrack(
        &[
            "receptance",
            "--from-hz",
            "1e-308",
            "--points",
            "40",
            "--out",
            "r",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("--from-hz = 1e-308"), "{}", err(&o));
    assert!(!d.join("r").exists());
}

#[test]
fn e13_side_file_values_are_named_by_file_and_line() {
    let d = scratch("e13");
    write(&d, "dup.csv", "x_m,dz_m\n0,0\n2,0.001\n2,0.002\n21,0\n");
    write(&d, "c.toml", "[rail_geometry]\ncsv = \"dup.csv\"\n");
    let o = vtrack(
        &[
            "run",
            "c.toml",
            "--out",
            "o",
            "--set",
            "simulation.duration=0.001",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("rail_geometry.csv, ./dup.csv:4") || err(&o).contains("dup.csv:4"),
        "{}",
        err(&o)
    );
}

/// Every CSV file below `dir`.
fn csv_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            csv_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "csv") {
            out.push(p);
        }
    }
}

#[test]
fn e06b_every_csv_the_project_writes_reads_back_strictly() {
    let d = scratch("e06b");
    let short = [
        "--set",
        "simulation.duration=0.06",
        "--set",
        "simulation.time_step=2e-5",
        "--set",
        "contact.points=201",
    ];
    let with = |head: &[&str], tail: &[&str]| -> Vec<String> {
        head.iter().chain(tail).map(|s| s.to_string()).collect()
    };
    let zones = [
        "--set", "wayside.zones=[{type = \"shear\", start = 9.5, length = 0.3}, {type = \"seat\", sleeper = 18}]",
        "--set", "rail_geometry.dips=[{start = 9.0, length = 0.5, depth = 0.0005}]",
    ];
    let mut run1 = with(&["run", "-q", "--out", "run1", "--format", "both"], &short);
    run1.extend(zones.iter().map(|s| s.to_string()));
    write(&d, "records.csv", "station,train,speed_kmh,peak_kn,static_kn,flat_length_mm\n\"A, 1\",T1,60,300,100,60\nB,\"T \"\"2\"\"\",70,350,100,70\nC,T3,80,380,100,80\nD,T4,x,1,1,1\n");
    write(
        &d,
        "cases.csv",
        "speed_kmh,flat_length_mm,radius_m,load_kn\n50,60,0.46,100\n",
    );
    write(
        &d,
        "s.toml",
        &TEN.replace("[40, 60, 80, 100, 120]", "[60, 80]"),
    );
    let commands: Vec<Vec<String>> = vec![
        run1,
        with(
            &[
                "run",
                "-q",
                "--out",
                "run2",
                "--set",
                "vehicle.speed_kmh=60",
            ],
            &short,
        ),
        with(
            &["spectrum", "run1", "--from-s", "0.04", "--to-s", "0.06"],
            &[],
        ),
        with(
            &[
                "spectrum",
                "run1",
                "--channel",
                "sleeper_20_n",
                "--welch-segment-s",
                "0.01",
            ],
            &[],
        ),
        with(
            &[
                "compare",
                "run1",
                "run2",
                "--labels",
                "a \"1\",b; 2",
                "--out",
                "cmp",
            ],
            &[],
        ),
        with(&["sweep", "s.toml", "--out", "sw"], &[]),
        with(
            &[
                "kam",
                "predict",
                "--speed-kmh",
                "80",
                "--flat-length-mm",
                "60",
                "--method",
                "all",
                "--out",
                "kp",
            ],
            &[],
        ),
        with(
            &[
                "kam",
                "predict",
                "--input",
                "cases.csv",
                "--method",
                "all",
                "--out",
                "kb",
            ],
            &[],
        ),
        with(&["kam", "compare", "run1"], &[]),
        with(&["wayside", "size", "records.csv", "--out", "ws"], &[]),
        with(&["wayside", "compare", "records.csv", "--out", "wc"], &[]),
        with(
            &["wayside", "synth", "--passages", "3", "--out", "syn"],
            &[],
        ),
        with(
            &[
                "receptance",
                "--points",
                "60",
                "--decay",
                "--hammer",
                "--out",
                "rc",
            ],
            &[],
        ),
        with(
            &[
                "receptance",
                "--at",
                "10",
                "--response",
                "10.5",
                "--points",
                "20",
                "--out",
                "rc2",
            ],
            &[],
        ),
        with(&["modes", "--count", "4", "--out", "md"], &[]),
    ];
    for c in &commands {
        let a: Vec<&str> = c.iter().map(String::as_str).collect();
        ok(&vtrack(&a, &d));
    }
    let mut files = Vec::new();
    csv_files(&d, &mut files);
    // Every table but the two inputs written above.
    let inputs = [d.join("records.csv"), d.join("cases.csv")];
    let written: Vec<_> = files.iter().filter(|p| !inputs.contains(p)).collect();
    assert!(written.len() >= 25, "{} tables: {written:?}", written.len());
    for p in written {
        csv_rows(p);
    }
}
