//! Fuzzing the inputs added since the first hardening round (proptest, stable toolchain): a
//! sweep definition (TOML text through the plan and every case's preparation), a records
//! file (CSV text through the reader, the mapping and the sizing), a calibration file (TOML
//! through the loader and a prediction). Only a panic fails a case: errors are what bad input
//! should give. `VTRACK_FUZZ_CASES` sets the number of cases per target (32 in `cargo test`;
//! `.ci/run` runs more).

use proptest::prelude::*;
#[path = "../../vtrack-io/tests/edits/mod.rs"]
mod edits;
use edits::{apply, edit};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use vtrack_app::wayside::size::{size_rows, SizeOptions};
use vtrack_impact::{Calibration, ImpactInput};

fn cases() -> u32 {
    std::env::var("VTRACK_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(32)
}

/// Ok unless `f` panicked (the panic's message).
fn no_panic(f: impl FnOnce()) -> Result<(), String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

/// A small sweep definition with every kind of field (the smoke preset's shape).
const SWEEP: &str = r#"title = "fuzz"
preset = "zygiene2015"
set = ["simulation.time_step=2e-5", "contact.points=201"]
mode = "impact"
impact_position = "flat"
flat_relation = "chord"
sampling = "grid"
[[axis]]
key = "vehicle.speed_kmh"
values = [40, 80]
[[axis]]
key = "flat.length_mm"
from = 40
to = 100
count = 3
scale = "log"
"#;

/// Records with every schema column.
const RECORDS: &str = "station,time,train,vehicle,axle,side,speed_kmh,peak_kn,static_kn,wheel_diameter_mm,flat_length_mm,flat_depth_mm,flat2_length_mm,seen
KAI,2026-01-01,T1,V1,1,L,60,300,100,920,60,0.9,,1
KAI,2026-01-01,T1,V1,2,R,80,150,100,920,,,,
";

/// The plan and every case's preparation of a definition's text (nothing runs).
fn sweep_path(text: &str) -> Result<(), String> {
    no_panic(|| {
        if let Ok(s) = vtrack_app::sweep::from_toml(text, Path::new(".")) {
            let _ = s.invalid();
        }
    })
}

fn records_path(text: &str) -> Result<(), String> {
    no_panic(|| {
        let _ = size_rows(&SizeOptions::default(), text.as_bytes());
    })
}

fn calibration_path(text: &str) -> Result<(), String> {
    no_panic(|| {
        if let Ok(c) = Calibration::from_toml(text) {
            let case = ImpactInput::chord(80.0 / 3.6, 0.06, 0.46, 100e3);
            let f = c.f_max(&case);
            let k = c.curve(&case);
            let _ = (f, k.duration(case.speed), c.domain.violations(&case));
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn fuzz_sweep_definition(edits in prop::collection::vec(edit(), 0..10)) {
        let text = apply(SWEEP, &edits);
        prop_assert!(sweep_path(&text).is_ok(), "panic: {:?}\n{text}", sweep_path(&text));
    }

    #[test]
    fn fuzz_records_reader(edits in prop::collection::vec(edit(), 0..16)) {
        let text = apply(RECORDS, &edits);
        prop_assert!(records_path(&text).is_ok(), "panic: {:?}\n{text}", records_path(&text));
    }

    #[test]
    fn fuzz_calibration_loader(edits in prop::collection::vec(edit(), 0..10)) {
        let text = apply(&Calibration::reference().to_toml(), &edits);
        prop_assert!(calibration_path(&text).is_ok(), "panic: {:?}\n{text}", calibration_path(&text));
    }
}
