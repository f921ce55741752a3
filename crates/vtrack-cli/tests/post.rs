//! Working with finished runs: Parquet tables, `vtrack plot`, `vtrack spectrum`,
//! `vtrack compare`.

mod common;

use common::{ok, scratch, short_run, vtrack};
use std::path::Path;
use std::process::Command;

fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (names, rows)
}

#[test]
fn parquet_tables_hold_the_csv_values_with_units_in_the_names() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let d = scratch("parquet");
    short_run(&d, "out", &["--format", "both"]);
    for stem in ["timeseries", "pad_forces"] {
        let (names, rows) = csv(&d.join(format!("out/{stem}.csv")));
        let bytes = std::fs::read(d.join(format!("out/{stem}.parquet"))).unwrap();
        let reader = SerializedFileReader::new(bytes::Bytes::from(bytes)).unwrap();
        let meta = reader.metadata().file_metadata();
        assert_eq!(meta.num_rows() as usize, rows.len(), "{stem}");
        let cols: Vec<String> = meta
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        assert_eq!(cols, names, "{stem}: same columns, same order");
        let kv = meta.key_value_metadata().unwrap();
        assert!(kv.iter().any(|k| k.key == "vtrack.units"));
        // Row by row through the generic record API: what any reader sees.
        for (i, row) in reader.get_row_iter(None).unwrap().enumerate() {
            let row = row.unwrap();
            for (j, (_, field)) in row.get_column_iter().enumerate() {
                let v = match field {
                    parquet::record::Field::Double(v) => *v,
                    parquet::record::Field::Int(v) => *v as f64,
                    other => panic!("{stem}: column {} is {other:?}", names[j]),
                };
                // The CSV keeps ten significant digits; Parquet the double itself.
                let c = rows[i][j];
                assert!(
                    (v - c).abs() <= 5e-10 * c.abs(),
                    "{stem} row {i} {}: {v} vs {c}",
                    names[j]
                );
            }
        }
    }
    // Only the chosen format is written, and a rerun in another format removes the old table.
    short_run(&d, "out", &["--format", "parquet"]);
    assert!(!d.join("out/timeseries.csv").exists());
    assert!(d.join("out/timeseries.parquet").exists());
    let o = vtrack(&["run", "--format", "xlsx", "--out", "bad"], &d);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("[possible values: csv, parquet, both]"));
    assert!(!d.join("bad").exists());
    // pandas (pyarrow) reads it when Python has it; CI installs both and insists.
    let require = std::env::var("VTRACK_REQUIRE_PANDAS").is_ok_and(|v| v == "1");
    let script = "import sys, pandas as pd\n\
        df = pd.read_parquet(sys.argv[1])\n\
        assert df.shape[1] == 25, df.shape\n\
        assert str(df['contact_points'].dtype) == 'int32'\n\
        print(len(df), df['contact_force_n'].max())\n";
    match Command::new("python3")
        .args(["-c", script, "out/timeseries.parquet"])
        .current_dir(&d)
        .output()
    {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8(o.stdout).unwrap();
            let mut it = text.split_whitespace();
            assert_eq!(it.next(), Some("6001"), "{text}");
            let peak: f64 = it.next().unwrap().parse().unwrap();
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap())
                    .unwrap();
            // The table is decimated to the output interval, which here is the time step.
            assert_eq!(peak, v["peak_contact_force_n"].as_f64().unwrap());
        }
        other => {
            assert!(
                !require,
                "pandas could not read the Parquet file: {other:?}"
            );
            eprintln!("pandas not available: the pandas check was skipped");
        }
    }
}

#[test]
fn plot_redraws_the_same_pictures_from_the_files() {
    let d = scratch("redraw");
    short_run(&d, "csv", &[]);
    short_run(&d, "pq", &["--format", "parquet"]);
    for run in ["csv", "pq"] {
        let dir = d.join(run);
        let plots = dir.join("plots");
        let mut before = Vec::new();
        for e in std::fs::read_dir(&plots).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "svg") {
                before.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
        assert_eq!(before.len(), 11);
        let report = std::fs::read(dir.join("report.html")).unwrap();
        std::fs::remove_dir_all(&plots).unwrap();
        std::fs::remove_file(dir.join("report.html")).unwrap();
        let text = ok(&vtrack(&["plot", run], &d));
        assert!(text.contains("redrew 23 files"), "{text}");
        // Byte for byte: the plotter bins samples with a tolerance, so ten-digit CSV values
        // give the same picture as the doubles of the original run.
        for (p, svg) in &before {
            assert!(std::fs::read(p).unwrap() == *svg, "{} differs", p.display());
            assert!(p.with_extension("png").exists());
        }
        assert!(std::fs::read(dir.join("report.html")).unwrap() == report);
    }
    // A folder that is not a finished run.
    let o = vtrack(&["plot", "nowhere"], &d);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no summary.json"));
}

/// A folder with only a time series: 1 kN at 500 Hz plus 0.3 kN at 1500 Hz on a 20 kN mean,
/// 0.1 s at 10 kHz (bins every 10 Hz, both tones on bins).
fn synthetic(d: &Path) {
    let mut s = String::from("time_s,contact_force_n\n");
    for i in 0..1000 {
        let t = i as f64 * 1e-4;
        let f = 20e3
            + 1e3 * (std::f64::consts::TAU * 500.0 * t).sin()
            + 300.0 * (std::f64::consts::TAU * 1500.0 * t).cos();
        s.push_str(&format!("{t:.9e},{f:.12e}\n"));
    }
    std::fs::create_dir_all(d.join("syn")).unwrap();
    std::fs::write(d.join("syn/timeseries.csv"), s).unwrap();
}

#[test]
fn spectrum_of_a_synthetic_channel_gives_the_known_amplitudes_and_power() {
    let d = scratch("spectrum");
    synthetic(&d);
    for window in ["rectangular", "hann"] {
        let text = ok(&vtrack(&["spectrum", "syn", "--window", window], &d));
        // Printed peaks, largest first: 500 Hz with 1000 N, 1500 Hz with 300 N (on bins both
        // windows give the amplitude exactly, up to the 13 printed digits).
        let peaks: Vec<(f64, f64)> = text
            .lines()
            .filter(|l| l.contains(" Hz ") && l.trim_end().ends_with(" N"))
            .map(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                (w[0].parse().unwrap(), w[2].parse().unwrap())
            })
            .collect();
        assert_eq!(peaks.len(), 2, "{text}");
        assert_eq!(peaks[0].0, 500.0);
        assert!((peaks[0].1 - 1000.0).abs() < 1e-3, "{text}");
        assert_eq!(peaks[1].0, 1500.0);
        assert!((peaks[1].1 - 300.0).abs() < 1e-3, "{text}");
        let (names, rows) = csv(&d.join(format!(
            "syn/spectra/contact_force_n_0.0000-0.0999s_{window}.csv"
        )));
        assert_eq!(names, ["frequency_hz", "amplitude_n"]);
        let at = |f: f64| rows.iter().find(|r| (r[0] - f).abs() < 1e-6).unwrap()[1];
        assert!((at(500.0) - 1000.0).abs() < 1e-4);
        // The mean is removed.
        assert!(at(0.0).abs() < 1e-6);
        let svg = std::fs::read_to_string(d.join(format!(
            "syn/spectra/contact_force_n_0.0000-0.0999s_{window}.svg"
        )))
        .unwrap();
        assert!(svg.contains("amplitude, kN") && svg.contains("frequency, Hz"));
        assert!(
            svg.contains("500 Hz, 1.000 kN"),
            "the largest peak is labelled"
        );
    }
    // Welch PSD, 0.02 s Hann segments: Σ PSD·Δf is the signal's variance
    // (1000²/2 + 300²/2 = 545 000 N²) — exact for tones on the segment's bins.
    let text = ok(&vtrack(
        &["spectrum", "syn", "--welch-segment-s", "0.02"],
        &d,
    ));
    assert!(text.contains("wrote"), "{text}");
    let (names, rows) =
        csv(&d.join("syn/spectra/contact_force_n_0.0000-0.0999s_hann_welch200.csv"));
    assert_eq!(names, ["frequency_hz", "psd_n2_per_hz"]);
    let df = rows[1][0] - rows[0][0];
    assert!(
        (df - 50.0).abs() < 1e-9,
        "200 samples at 10 kHz: 50 Hz bins"
    );
    let power: f64 = rows.iter().map(|r| r[1] * df).sum();
    assert!((power / 545e3 - 1.0).abs() < 1e-6, "Σ PSD Δf = {power}");
    let svg = std::fs::read_to_string(
        d.join("syn/spectra/contact_force_n_0.0000-0.0999s_hann_welch200.svg"),
    )
    .unwrap();
    assert!(svg.contains("PSD, dB re 1 N²/Hz"));
    // A time window: the second half only.
    ok(&vtrack(
        &["spectrum", "syn", "--from-s", "0.05", "--to-s", "0.0999"],
        &d,
    ));
    assert!(d
        .join("syn/spectra/contact_force_n_0.0500-0.0999s_hann.csv")
        .exists());
    // Bad requests are refused with the field, the value and what is allowed.
    for (args, needle) in [
        (
            &["--channel", "speed"][..],
            "--channel = speed: no such column",
        ),
        (
            &["--from-s", "0.2"][..],
            "allowed 0 <= from < to <= 0.0999 s",
        ),
        (
            &["--window", "blackman"][..],
            "[possible values: hann, rectangular]",
        ),
        (
            &["--welch-segment-s", "1"][..],
            "--welch-segment-s = 1: allowed",
        ),
    ] {
        let mut a = vec!["spectrum", "syn"];
        a.extend_from_slice(args);
        let o = vtrack(&a, &d);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn spectrum_of_a_pad_force_channel() {
    let d = scratch("padspec");
    short_run(&d, "out", &[]);
    let text = ok(&vtrack(
        &[
            "spectrum",
            "out",
            "--channel",
            "sleeper_20_n",
            "--window",
            "rectangular",
        ],
        &d,
    ));
    assert!(text.contains("sleeper_20_n: 6001 samples"), "{text}");
    assert!(d
        .join("out/spectra/sleeper_20_n_0.0000-0.0600s_rectangular.png")
        .exists());
}

#[test]
fn compare_overlays_runs_and_prints_their_summaries_side_by_side() {
    let d = scratch("compare");
    short_run(&d, "v100", &[]);
    // Same speed (so the same start and impact time), a lighter wheel, Parquet tables.
    short_run(
        &d,
        "p80",
        &[
            "--set",
            "vehicle.static_wheel_load=80000",
            "--format",
            "parquet",
        ],
    );
    let text = ok(&vtrack(&["compare", "v100", "p80", "--out", "cmp"], &d));
    let peak = |run: &str| {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(run).join("summary.json")).unwrap(),
        )
        .unwrap();
        format!("{:.2}", v["peak_contact_force_n"].as_f64().unwrap() / 1e3)
    };
    let line = text
        .lines()
        .find(|l| l.starts_with("peak contact force, kN"))
        .unwrap_or_else(|| panic!("{text}"));
    let cells: Vec<&str> = line.split_whitespace().rev().take(2).collect();
    assert_eq!(cells, [peak("p80"), peak("v100")], "{line}");
    assert!(text.lines().next().unwrap().contains("v100"));
    for (file, units) in [
        ("contact_force.svg", &["time, s", "contact force, kN"][..]),
        (
            "impact_zoom.svg",
            &[
                "time from the run's largest impact, ms",
                "contact force, kN",
            ][..],
        ),
        (
            "spectrum_force.svg",
            &["frequency, Hz", "amplitude, kN"][..],
        ),
        (
            "impact_spectrum_force.svg",
            &["frequency, Hz", "amplitude, kN"][..],
        ),
        (
            "spectrum_acceleration.svg",
            &["frequency, Hz", "amplitude, m/s²"][..],
        ),
    ] {
        let svg = std::fs::read_to_string(d.join("cmp").join(file)).unwrap();
        for u in units.iter().chain(&[">v100<", ">p80<"]) {
            assert!(svg.contains(u), "{file} lacks {u}");
        }
        assert_eq!(
            svg.matches("<path d=\"M").count(),
            2,
            "{file}: one curve per run"
        );
        assert!(d.join("cmp").join(file.replace(".svg", ".png")).exists());
    }
    let csv = std::fs::read_to_string(d.join("cmp/summary.csv")).unwrap();
    assert!(csv.starts_with("quantity,v100,p80\n"));
    let html = std::fs::read_to_string(d.join("cmp/compare.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 5);
    // Labels, and refusals.
    let text = ok(&vtrack(
        &[
            "compare",
            "v100",
            "p80",
            "--labels",
            "100 kN,80 kN",
            "--out",
            "cmp2",
        ],
        &d,
    ));
    assert!(text.lines().next().unwrap().contains("100 kN"));
    let o = vtrack(&["compare", "v100", "p80", "--labels", "one"], &d);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--labels has 1 names for 2 runs"));
    let o = vtrack(&["compare", "v100", "missing"], &d);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing is not a finished vtrack run"));
}
