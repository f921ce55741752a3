//! Fuzzing on the stable toolchain (proptest): the configuration path (TOML text, `--set`,
//! validation, model build), the CSV side-file reader and the run-folder reader of
//! `vtrack plot`, fed mutated inputs. Only a panic fails a case: errors are what bad input
//! should give. `VTRACK_FUZZ_CASES` sets the number of cases per target (64 in `cargo test`;
//! `.ci/run` runs more). The corpus in `fuzz-corpus/` (the campaign's reproducers and anything
//! a fuzz run found) is replayed every time; proptest keeps its own failures in
//! `proptest-regressions/`.

use proptest::prelude::*;
mod edits;
use edits::{apply, edit, ALPHABET};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use vtrack_core::config::fields::FIELDS;
use vtrack_core::model::Model;
use vtrack_core::presets::PRESETS;
use vtrack_io::load::{apply_sets, commented_toml, config_from_toml, read_side_files};
use vtrack_io::points::parse_points;
use vtrack_io::run_dir;

fn cases() -> u32 {
    std::env::var("VTRACK_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

/// The whole configuration path; Err(message) only for a panic.
fn config_path(text: &str, sets: &[String]) -> Result<(), String> {
    catch_unwind(AssertUnwindSafe(|| {
        let run = || -> Result<(), vtrack_io::Error> {
            let mut cfg = config_from_toml(text, Path::new("fuzz.toml"))?;
            apply_sets(&mut cfg, sets)?;
            read_side_files(&mut cfg, Path::new("/nonexistent-vtrack-dir"))?;
            let valid = cfg.validate()?;
            // The saved form of a valid configuration reads back to the same configuration.
            let again = config_from_toml(&commented_toml(&valid, "fuzz"), Path::new("saved"))?;
            assert_eq!(&again, valid.config(), "saved configuration differs");
            let _ = Model::build(&valid);
            Ok(())
        };
        let _ = run();
    }))
    .map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

fn points(text: &str) -> Result<(), String> {
    catch_unwind(|| {
        let _ = parse_points(text, Path::new("p.csv"), "rail_geometry.csv");
    })
    .map_err(|_| format!("panic on {text:?}"))
}

/// Values that probe the edges of the ranges and types.
const VALUES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "0",
    "1e308",
    "-1e308",
    "1e-308",
    "18446744073709551615",
    "-1",
    "\"x\"",
    "[]",
    "{}",
    "[[0.0, 0.0], [1.0, 1e300]]",
    "true",
    "\"fra-4\"",
    "0.5",
    "{ spectrum = \"fra-1\" }",
    "[{ type = \"chord-flat\", length = 0.1, centre_angle = 0.0 }]",
];

fn set_strategy() -> impl Strategy<Value = String> {
    (
        prop::sample::select(FIELDS.iter().map(|f| f.path).collect::<Vec<_>>()),
        prop::sample::select(VALUES),
        any::<bool>(),
    )
        .prop_map(|(p, v, typo)| {
            if typo {
                format!("{p}x={v}")
            } else {
                format!("{p}={v}")
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn fuzz_configuration_path(
        preset in 0..PRESETS.len(),
        edits in prop::collection::vec(edit(), 0..12),
        sets in prop::collection::vec(set_strategy(), 0..4),
    ) {
        let base = toml::to_string(&(PRESETS[preset].build)()).unwrap();
        let text = apply(&base, &edits);
        prop_assert!(config_path(&text, &sets).is_ok(), "panic: {:?}\n{text}\n{sets:?}", config_path(&text, &sets));
    }

    #[test]
    fn fuzz_points_reader(chars in prop::collection::vec(prop::sample::select(ALPHABET), 0..200)) {
        let text: String = chars.into_iter().collect();
        prop_assert!(points(&text).is_ok(), "{text:?}");
    }

    #[test]
    fn fuzz_run_folder_reader(
        file in 0..RUN_FILES.len(),
        cut in any::<usize>(),
        noise in prop::collection::vec((any::<usize>(), any::<u8>()), 0..16),
    ) {
        let dir = damaged_copy(RUN_FILES[file], cut, &noise);
        let r = catch_unwind(|| { let _ = run_dir::read_run(&dir); });
        let _ = std::fs::remove_dir_all(&dir);
        prop_assert!(r.is_ok(), "read_run panicked on a damaged {}", RUN_FILES[file]);
    }
}

/// The files of a run folder that `vtrack plot` reads.
const RUN_FILES: &[&str] = &[
    "summary.json",
    "timeseries.csv",
    "timeseries.parquet",
    "pad_forces.parquet",
    "spectrum.csv",
    "impact_spectrum.csv",
    "config.toml",
];

/// The files of a small finished run (CSV and Parquet tables), made once per test process and
/// held in memory (its folder is removed once read).
fn sample_run() -> &'static [(std::ffi::OsString, Vec<u8>)] {
    static FILES: std::sync::OnceLock<Vec<(std::ffi::OsString, Vec<u8>)>> =
        std::sync::OnceLock::new();
    FILES.get_or_init(|| {
        let dir = scratch_base().with_extension("sample");
        let mut c = vtrack_core::presets::preset("rigid-rail").unwrap();
        c.simulation.duration = 0.002;
        c.simulation.time_step = 1e-5;
        c.contact.points = 101;
        let valid = c.validate().unwrap();
        let r = vtrack_core::simulate(
            &valid,
            &vtrack_core::RunOptions::default(),
            &mut vtrack_core::observer::Silent,
        )
        .unwrap();
        run_dir::begin(&dir).unwrap();
        let toml = commented_toml(&valid, "fuzz");
        run_dir::write_results(&dir, &r, &toml, run_dir::TableFormat::Both).unwrap();
        let files = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| e.path().is_file())
            .map(|e| (e.file_name(), std::fs::read(e.path()).unwrap()))
            .collect();
        std::fs::remove_dir_all(&dir).unwrap();
        files
    })
}

/// The stem of this process's scratch folders.
fn scratch_base() -> PathBuf {
    std::env::temp_dir().join(format!("vtrack-fuzz-run-{}", std::process::id()))
}

/// A copy of the sample run with one file cut short at `cut` and bytes overwritten.
fn damaged_copy(name: &str, cut: usize, noise: &[(usize, u8)]) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let dst = scratch_base().with_extension(format!("case{}", N.fetch_add(1, Ordering::Relaxed)));
    std::fs::create_dir_all(&dst).unwrap();
    for (file, bytes) in sample_run() {
        std::fs::write(dst.join(file), bytes).unwrap();
    }
    let p = dst.join(name);
    let mut bytes = std::fs::read(&p).unwrap();
    if !bytes.is_empty() {
        for &(i, b) in noise {
            let k = i % bytes.len();
            bytes[k] = b;
        }
        // Half the cases keep the length (damage inside), half are cut short.
        if cut % 2 == 1 {
            bytes.truncate(cut % bytes.len());
        }
    }
    std::fs::write(&p, bytes).unwrap();
    dst
}

#[test]
fn the_corpus_replays_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz-corpus");
    let mut n = 0;
    for e in std::fs::read_dir(root.join("config")).unwrap().flatten() {
        let text = String::from_utf8_lossy(&std::fs::read(e.path()).unwrap()).into_owned();
        config_path(&text, &[]).unwrap_or_else(|m| panic!("{}: {m}", e.path().display()));
        n += 1;
    }
    for e in std::fs::read_dir(root.join("points")).unwrap().flatten() {
        let text = String::from_utf8_lossy(&std::fs::read(e.path()).unwrap()).into_owned();
        points(&text).unwrap_or_else(|m| panic!("{}: {m}", e.path().display()));
        n += 1;
    }
    assert!(n >= 18, "{n} corpus files");
}
