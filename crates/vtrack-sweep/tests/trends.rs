//! The seed's trends (conclusions 3–4) on the full model, through the sweep engine (impact at
//! mid-span, coarse Δt 2e-5 s and NP 201 to keep the test short; the peak then differs from
//! the fine one by a few per cent, the same way for every case).

use std::collections::BTreeMap;
use vtrack_sweep::{Definition, Options, Sweep};

fn run() -> Vec<BTreeMap<String, Option<f64>>> {
    let d = Definition::from_toml(
        r#"
        preset = "zygiene2015"
        mode = "impact"
        impact_bay_fraction = 0.5
        zip = [["vehicle.speed_kmh", "flat.length_mm", "wheel.nominal_radius", "vehicle.static_wheel_load_kn"]]
        [[axis]]
        key = "vehicle.speed_kmh"
        values = [20, 40, 100, 80, 80, 80, 80, 100]
        [[axis]]
        key = "flat.length_mm"
        values = [100, 100, 100, 40, 100, 100, 100, 100]
        [[axis]]
        key = "wheel.nominal_radius"
        values = [0.495, 0.495, 0.495, 0.495, 0.495, 0.42, 0.6, 0.495]
        [[axis]]
        key = "vehicle.static_wheel_load_kn"
        values = [100, 100, 100, 100, 100, 100, 100, 50]
        "#,
        "trends",
    )
    .unwrap();
    let mut base = vtrack_core::presets::zygiene2015();
    base.simulation.time_step = 2e-5;
    base.contact.points = 201;
    let s = Sweep::new(d, base).unwrap();
    let dir = std::env::temp_dir().join(format!("vtrack-trends-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = Options {
        jobs: 2,
        ..Options::default()
    };
    vtrack_sweep::run(&s, &dir, &opts, &|_| {}).unwrap();
    let rows = vtrack_sweep::exec::rows(&s, &dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(rows.iter().all(|r| r.status == "ok"));
    rows.into_iter().map(|r| r.outputs).collect()
}

#[test]
fn full_model_follows_the_seed_trends() {
    let r = run();
    let f = |i: usize| r[i]["impact_force_above_static_n"].unwrap();
    let amp = |i: usize| r[i]["m1_displacement_amplitude_m"].unwrap();
    let freq = |i: usize| r[i]["m1_dominant_frequency_hz"].unwrap();
    for (i, x) in r.iter().enumerate() {
        eprintln!(
            "case {i}: F {:.1} kN, m1 amplitude {:.3} mm, m1 frequency {:.1} Hz",
            f(i) * 1e-3,
            amp(i) * 1e3,
            freq(i)
        );
        assert!(x["kam_xi_c"].is_some(), "the pulse is fitted");
    }
    // For the 100 mm chord flat F_dinam rises with V from 20 to 40 km/h (measured +10 %),
    // then flattens once the wheel flies over the flat: at 100 km/h within 15 % of 40 km/h
    // (measured −4 %), not the seed's steady rise.
    assert!(f(1) > 1.05 * f(0), "V below fly-over: {} vs {}", f(1), f(0));
    assert!(
        (f(2) / f(1) - 1.0).abs() < 0.15,
        "V above fly-over: {} vs {}",
        f(2),
        f(1)
    );
    // It rises with L_F (40 → 100 mm) and as R_W falls (0.6 → 0.42 m), as the seed says.
    assert!(f(4) > 1.5 * f(3), "L_F: {} vs {}", f(4), f(3));
    assert!(f(5) > f(6), "R_W: {} vs {}", f(5), f(6));
    // The seed: a larger V and a smaller P0 give a larger m1 displacement amplitude and
    // frequency. The full model agrees on the frequency with V (31.9 → 47.0 Hz from 40 to
    // 100 km/h) but its amplitude after the flat falls with V (0.64 → 0.23 mm: at 40 km/h the
    // wheel drops into the flat, at 100 km/h it flies over it) and falls with P0 halved
    // (0.23 → 0.14 mm): both opposite to the seed.
    assert!(
        freq(2) > freq(1),
        "m1 frequency with V: {} vs {}",
        freq(2),
        freq(1)
    );
    assert!(
        amp(2) < amp(1),
        "m1 amplitude with V: {} vs {}",
        amp(2),
        amp(1)
    );
    assert!(
        amp(7) < amp(2),
        "m1 amplitude with P0: {} vs {}",
        amp(7),
        amp(2)
    );
}
