//! `vtrack kam`: predictions with their domain, batches, fits and the overlay on a run.

mod common;
use common::{ok, scratch, short_run, vtrack};

#[test]
fn predict_names_its_domain_and_refuses_outside_it() {
    let d = scratch("kam-predict");
    let o = vtrack(
        &[
            "kam",
            "predict",
            "--speed-kmh",
            "100",
            "--flat-length-mm",
            "100",
            "--method",
            "all",
        ],
        &d,
    );
    let text = ok(&o);
    for m in [
        "kam",
        "hertz-drop",
        "hertz-drop-capped",
        "jenkins-p1",
        "jenkins-p2",
        "valid for V",
    ] {
        assert!(text.contains(m), "{m} missing: {text}");
    }
    let curve = std::fs::read_to_string(d.join("kam-predict/curve.csv")).unwrap();
    assert_eq!(curve.lines().count(), 402, "header + 401 points");
    assert!(d.join("kam-predict/curve.svg").exists() && d.join("kam-predict/curve.png").exists());
    // 200 km/h lies outside the shipped calibration: exit 2 with the range, unless asked.
    let o = vtrack(
        &[
            "kam",
            "predict",
            "--speed-kmh",
            "200",
            "--flat-length-mm",
            "100",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("speed = 200") && e.contains("--extrapolate"),
        "{e}"
    );
    let o = vtrack(
        &[
            "kam",
            "predict",
            "--speed-kmh",
            "200",
            "--flat-length-mm",
            "100",
            "--extrapolate",
        ],
        &d,
    );
    assert!(ok(&o).contains("warning: extrapolating"));
    // Nonsense inputs are refused with the field.
    let o = vtrack(
        &[
            "kam",
            "predict",
            "--speed-kmh=-5",
            "--flat-length-mm",
            "100",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--speed-kmh = -5"));
    let o = vtrack(
        &[
            "kam",
            "predict",
            "--speed-kmh",
            "60",
            "--flat-length-mm",
            "50",
            "--depth-mm",
            "9",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("deeper than the chord"));
}

#[test]
fn batch_predicts_every_row_or_names_the_bad_ones() {
    let d = scratch("kam-batch");
    std::fs::write(
        d.join("cases.csv"),
        "speed_kmh,flat_length_mm,radius_m,load_kn\n50,60,0.46,100\n90,30,0.6,80\n",
    )
    .unwrap();
    let o = vtrack(
        &["kam", "predict", "--input", "cases.csv", "--method", "all"],
        &d,
    );
    assert!(ok(&o).contains("2 cases"));
    let p = std::fs::read_to_string(d.join("kam-predict/predictions.csv")).unwrap();
    assert_eq!(p.lines().count(), 3);
    assert!(p.lines().next().unwrap().contains("kam_n,hertz_drop_n"));
    std::fs::write(
        d.join("bad.csv"),
        "speed_kmh,flat_length_mm,radius_m,load_kn\n50,60,0.46,100\n50,x,0.46,100\n",
    )
    .unwrap();
    let o = vtrack(&["kam", "predict", "--input", "bad.csv"], &d);
    assert_ne!(o.status.code(), Some(0));
}

#[test]
fn compare_overlays_kam_on_a_run() {
    let d = scratch("kam-compare");
    short_run(&d, "run", &[]);
    let o = vtrack(&["kam", "compare", "run"], &d);
    let text = ok(&o);
    assert!(text.contains("impact 1"), "{text}");
    let csv = std::fs::read_to_string(d.join("run/kam/kam_compare.csv")).unwrap();
    assert!(csv.lines().count() >= 2);
    assert!(d.join("run/kam/impact_1.svg").exists());
    // Not a run: exit 1 or 2 with the reason, no panic.
    let o = vtrack(&["kam", "compare", "nowhere"], &d);
    assert!(matches!(o.status.code(), Some(1) | Some(2)));
}
