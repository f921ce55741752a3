//! KAM predictions per second on one core, for a batch of 10⁶ cases (issue 11: target
//! ≥ 10⁷/s, since wayside sizing runs KAM over millions of records). Run: `cargo bench -p
//! vtrack-impact`. Reports the shipped calibration (R3) and an R1 with every factor on.

use std::hint::black_box;
use std::time::Instant;
use vtrack_impact::kam::{PatchFilter, R1, STEEL_CONTACT_MODULUS};
use vtrack_impact::{Calibration, ImpactInput};

fn cases(n: usize) -> Vec<ImpactInput> {
    // A deterministic spread over the calibrated domain.
    (0..n)
        .map(|i| {
            let u = |k: u64| ((i as u64).wrapping_mul(k) % 1000) as f64 / 1000.0;
            ImpactInput::chord(
                (20.0 + 100.0 * u(7919)) / 3.6,
                0.02 + 0.1 * u(104_729),
                0.42 + 0.2 * u(1_299_709),
                5e4 + 1e5 * u(15_485_863),
            )
        })
        .collect()
}

fn rate(name: &str, n: usize, mut f: impl FnMut()) {
    f();
    let reps = 5;
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    let s = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{name:<40} {:>8.2} ms per 10^6 cases, {:>7.2e} cases/s",
        s * 1e3 * 1e6 / n as f64,
        n as f64 / s
    );
}

fn main() {
    let n = 1_000_000;
    let c = cases(n);
    let mut out = vec![0.0; n];
    let cal = Calibration::reference();
    rate("shipped calibration (R3 + depth), F_max", n, || {
        cal.f_max_batch(black_box(&c), &mut out);
        black_box(&out);
    });
    let r1 = R1 {
        k: 2.5e8,
        n: 0.97,
        mass: 977.0,
        lambda: 1.0,
        kappa_l: 0.6,
        cap: Some(1.26),
        patch: Some(PatchFilter {
            scale: 3.97,
            exponent: 2.6,
            contact_modulus: STEEL_CONTACT_MODULUS,
        }),
        depth_exponent: None,
    };
    rate("R1 with free-fall cap and patch filter", n, || {
        r1.f_max_batch(black_box(&c), &mut out);
        black_box(&out);
    });
    let r1_seed = R1::rigid_hertz(1.0824e11, 600.0);
    rate("R1 as in the seed (no cap, no filter)", n, || {
        r1_seed.f_max_batch(black_box(&c), &mut out);
        black_box(&out);
    });
    rate("full curve (F_max, xi_C, n1, n2, L0), R3", n, || {
        for (x, o) in c.iter().zip(out.iter_mut()) {
            *o = cal.curve(black_box(x)).l0;
        }
        black_box(&out);
    });
}
