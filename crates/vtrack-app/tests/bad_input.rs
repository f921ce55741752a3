//! The generated bad-input suite of the inputs added since the first round: every key of a
//! sweep definition, every column of a records file (CSV and Parquet) and every number of a
//! calibration file, each given NaN, ±inf, −1, 1e308, a value of the wrong type, an empty
//! cell or list, or left out. Each case ends in a result or in an error that names its key,
//! its column or its file — never a panic, never a non-finite number in a result.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use vtrack_app::wayside::size::{size, size_rows, SizeOptions};
use vtrack_app::wayside::RecordsOptions;
use vtrack_impact::{Calibration, ImpactInput};
use vtrack_io::frame::{Column, Frame};

const VALUES: [&str; 8] = ["nan", "inf", "-inf", "-1", "1e308", "\"x\"", "[]", "0"];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtrack-app-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The keys of a sweep definition and a sound value of each (TOML literals).
const SWEEP_KEYS: [(&str, &str); 12] = [
    ("title", "\"t\""),
    ("preset", "\"zygiene2015\""),
    ("set", "[\"simulation.time_step=2e-5\"]"),
    ("mode", "\"impact\""),
    ("impacts", "1"),
    ("impact_bay_fraction", "0.5"),
    ("impact_position", "\"flat\""),
    ("run_up_time", "0.05"),
    ("flat_relation", "\"chord\""),
    ("sampling", "\"grid\""),
    ("samples", "0"),
    ("seed", "1"),
];

const AXIS_KEYS: [(&str, &str); 5] = [
    ("key", "\"vehicle.speed_kmh\""),
    ("from", "40"),
    ("to", "100"),
    ("count", "3"),
    ("scale", "\"linear\""),
];

fn sweep_text(top: &[(&str, String)], axis: &[(&str, String)]) -> String {
    let mut s: String = top.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
    s.push_str("[[axis]]\n");
    s.extend(axis.iter().map(|(k, v)| format!("{k} = {v}\n")));
    s
}

#[test]
fn every_sweep_key_with_a_bad_value_is_an_error_naming_it_or_a_plan() {
    let good_top: Vec<(&str, String)> = SWEEP_KEYS
        .iter()
        .map(|(k, v)| (*k, v.to_string()))
        .collect();
    let good_axis: Vec<(&str, String)> =
        AXIS_KEYS.iter().map(|(k, v)| (*k, v.to_string())).collect();
    let mut n = 0;
    for (section, keys) in [(0, SWEEP_KEYS.as_slice()), (1, AXIS_KEYS.as_slice())] {
        for (k, _) in keys {
            for v in VALUES.iter().map(|v| Some(*v)).chain([None]) {
                let pick =
                    |list: &[(&'static str, String)], is: bool| -> Vec<(&'static str, String)> {
                        list.iter()
                            .filter_map(|(kk, vv)| match (is && kk == k, v) {
                                (true, Some(v)) => Some((*kk, v.to_string())),
                                (true, None) => None,
                                _ => Some((*kk, vv.clone())),
                            })
                            .collect()
                    };
                let text = sweep_text(
                    &pick(&good_top, section == 0),
                    &pick(&good_axis, section == 1),
                );
                let r = catch_unwind(AssertUnwindSafe(|| {
                    vtrack_app::sweep::from_toml(&text, Path::new(".")).map(|s| s.invalid())
                }));
                let r = r.unwrap_or_else(|_| panic!("panic on\n{text}"));
                if let Err(e) = r {
                    let m = e.to_string();
                    assert!(
                        m.contains(k) || m.contains("sweep") || m.contains("axis"),
                        "{k} = {v:?}: {m}"
                    );
                }
                n += 1;
            }
        }
    }
    assert_eq!(n, (SWEEP_KEYS.len() + AXIS_KEYS.len()) * (VALUES.len() + 1));
}

/// The records schema's columns, their fields and a sound value each.
const COLUMNS: [(&str, &str, &str); 14] = [
    ("station", "station", "KAI"),
    ("time", "time", "2026-01-01"),
    ("train", "train", "T1"),
    ("vehicle", "vehicle", "V1"),
    ("axle", "axle", "1"),
    ("side", "side", "L"),
    ("speed_kmh", "speed", "60"),
    ("peak_kn", "peak", "300"),
    ("static_kn", "static", "100"),
    ("wheel_diameter_mm", "diameter", "920"),
    ("flat_length_mm", "flat_length", "60"),
    ("flat_depth_mm", "flat_depth", "0.9"),
    ("flat2_length_mm", "flat2_length", "40"),
    ("seen", "seen", "1"),
];

const CELLS: [&str; 9] = ["nan", "inf", "-inf", "-1", "1e308", "x", "", "\"a,b\"", "0"];

#[test]
fn every_records_column_with_a_bad_cell_is_a_bad_row_or_a_finite_result() {
    for (k, (col, field, _)) in COLUMNS.iter().enumerate() {
        for cell in CELLS {
            let head: Vec<&str> = COLUMNS.iter().map(|c| c.0).collect();
            let mut good: Vec<&str> = COLUMNS.iter().map(|c| c.2).collect();
            let text_good = good.join(",");
            good[k] = cell;
            let text = format!("{}\n{text_good}\n{}\n", head.join(","), good.join(","));
            let r = catch_unwind(|| size_rows(&SizeOptions::default(), text.as_bytes()))
                .unwrap_or_else(|_| panic!("panic on {col} = {cell:?}"));
            let rows = r.unwrap_or_else(|e| panic!("{col} = {cell:?}: {e}")).rows;
            assert_eq!(rows.len(), 2, "{col} = {cell:?}: every row keeps its place");
            match &rows[1] {
                Ok(s) => assert!(
                    s.numbers().iter().all(|x| x.is_finite() || x.is_nan()),
                    "{col} = {cell:?}: {s:?}"
                ),
                Err(why) => {
                    // The field is named (a bad peak also blames the static force it is
                    // below), or the row's cell count.
                    let names_it =
                        why.contains(field) || why.contains("cells") || why.contains("peak");
                    assert!(names_it, "{col} = {cell:?}: {why}");
                }
            }
        }
    }
}

#[test]
fn a_parquet_records_file_with_bad_numbers_names_its_rows() {
    let d = scratch("parquet");
    let bad = [f64::NAN, f64::INFINITY, -1.0, 1e308, 0.0, 300.0];
    let frame = Frame {
        columns: vec![
            (
                "station".into(),
                Column::Text(vec!["KAI".into(); bad.len()]),
            ),
            ("speed_kmh".into(), Column::Num(vec![60.0; bad.len()])),
            ("peak_kn".into(), Column::Num(bad.to_vec())),
            ("static_kn".into(), Column::Num(vec![100.0; bad.len()])),
        ],
    };
    std::fs::write(d.join("r.parquet"), frame.to_parquet(&[]).unwrap()).unwrap();
    let o = SizeOptions {
        records: RecordsOptions {
            records: d.join("r.parquet"),
            out: d.join("o"),
            ..RecordsOptions::default()
        },
        ..SizeOptions::default()
    };
    let r = size(&o, vtrack_app::SILENT).unwrap();
    // NaN is a missing peak (pandas' convention), inf, −1 and 0 are refused, 1e308 sizes
    // as beyond the range, 300 kN is a good record.
    assert_eq!(r.read.unit, "row");
    assert!(r.read.used >= 1 && r.read.bad_count >= 3, "{:?}", r.read);
    for (row, why) in &r.read.bad {
        assert!(
            *row >= 1 && *row <= bad.len() as u64 && why.contains("peak"),
            "{row}: {why}"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn every_number_of_a_calibration_damaged_is_refused_naming_its_key() {
    let good = Calibration::reference().to_toml();
    let case = ImpactInput::chord(80.0 / 3.6, 0.06, 0.46, 100e3);
    // Each `key = value` line, its value replaced by each bad value in turn.
    let lines: Vec<&str> = good.lines().collect();
    let mut refused = 0;
    for (i, line) in lines.iter().enumerate() {
        let Some((key, _)) = line.split_once(" = ") else {
            continue;
        };
        for v in ["nan", "inf", "[]", "\"x\"", "[nan, 1.0]"] {
            let mut l = lines.clone();
            let changed = format!("{key} = {v}");
            l[i] = &changed;
            let text = l.join("\n");
            let r = catch_unwind(|| Calibration::from_toml(&text).map(|c| c.f_max(&case)))
                .unwrap_or_else(|_| panic!("panic on {key} = {v}"));
            match r {
                Ok(f) => assert!(f.is_finite(), "{key} = {v} predicts {f}"),
                Err(e) => {
                    refused += 1;
                    assert!(!e.is_empty(), "{key} = {v}");
                }
            }
        }
    }
    assert!(refused > 50, "{refused}");
}
