//! The seed's trends (conclusions 3–4) on KAM: on the shipped calibration where the full
//! model shows them, and on R1's formula for Ψ and λ (which the calibration sweeps do not
//! vary: Ψ is not an input of the full model and λ is a parameter of the method).

use vtrack_impact::{Calibration, ImpactInput, R1};

fn f(cal: &Calibration, v_kmh: f64, l_mm: f64, r: f64, p_kn: f64) -> f64 {
    cal.curve(&ImpactInput::chord(v_kmh / 3.6, l_mm * 1e-3, r, p_kn * 1e3))
        .f_max
}

#[test]
fn shipped_kam_rises_with_flat_length_and_as_the_radius_falls() {
    let cal = Calibration::reference();
    for v in [30.0, 60.0, 100.0] {
        let mut last = 0.0;
        for l in [20.0, 40.0, 60.0, 80.0, 100.0, 120.0] {
            let x = f(&cal, v, l, 0.495, 100.0);
            assert!(x > last, "L_F {l} mm at {v} km/h: {x} after {last}");
            last = x;
        }
        let mut last = f64::INFINITY;
        for r in [0.42, 0.46, 0.5, 0.55, 0.6, 0.625] {
            let x = f(&cal, v, 100.0, r, 100.0);
            assert!(x < last, "R_W {r} m at {v} km/h: {x} after {last}");
            last = x;
        }
    }
}

#[test]
fn shipped_kam_follows_the_full_model_in_speed() {
    // The full model (crates/vtrack-sweep/tests/trends.rs): for long flats the force rises
    // with V only up to the fly-over speed and then flattens; for short flats it keeps rising.
    let cal = Calibration::reference();
    let short: Vec<f64> = [20.0, 40.0, 60.0, 80.0, 100.0, 120.0]
        .iter()
        .map(|&v| f(&cal, v, 30.0, 0.495, 100.0))
        .collect();
    assert!(short.windows(2).all(|w| w[1] > w[0]), "{short:?}");
    let long_40 = f(&cal, 40.0, 100.0, 0.495, 100.0);
    let long_100 = f(&cal, 100.0, 100.0, 0.495, 100.0);
    assert!(
        long_100 > long_40 && long_100 < 1.5 * long_40,
        "{long_40} {long_100}"
    );
}

#[test]
fn r1_rises_with_psi_and_falls_as_lambda_rises() {
    let r1 = R1::rigid_hertz(1.0824e11, 600.0);
    let mut c = ImpactInput::chord(100.0 / 3.6, 0.1, 0.495, 1e5);
    let flat = r1.f_max(&c);
    c.psi = 0.005;
    assert!(r1.f_max(&c) > flat);
    // The batch path and the curve agree with Ψ ≠ 0 too.
    assert!((r1.f_max(&c) / r1.curve(&c).f_max - 1.0).abs() < 1e-12);
    c.psi = 0.0;
    let stiffer = R1 { lambda: 2.0, ..r1 };
    assert!(stiffer.f_max(&c) < flat);
}
