//! What the benchmarks share: the fixed yardstick solve and a timed stepping loop
//! that counts each chunk of steps in yardstick solves measured next to it (this machine is
//! shared and its speed drifts over seconds; a ratio measured side by side does not).

// Each benchmark uses its own part of this module.
#![allow(dead_code)]

use std::hint::black_box;
use std::time::Instant;
use vtrack_core::band::{BandLdlt, SymBand};
use vtrack_core::observer::Observer;
use vtrack_core::Simulation;

/// Median time of `reps` calls of `f`, seconds.
pub fn median_time(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// The yardstick: one solve of a 1000-DOF system of half-bandwidth 8 by the plain
/// substitutions (`BandLdlt::solve_textbook`, which does not follow the solver's kernels).
pub struct Yardstick {
    factor: BandLdlt,
    rhs: Vec<f64>,
}

impl Yardstick {
    pub fn new() -> Self {
        let mut a = SymBand::zeros(1000, 8);
        for i in 0..1000 {
            a.add(i, i, 20.0);
            for k in 1..=8 {
                if i + k < 1000 {
                    a.add(i, i + k, 1.0 / (1.0 + k as f64));
                }
            }
        }
        Self {
            factor: BandLdlt::factor(&a).unwrap(),
            rhs: vec![1.0; 1000],
        }
    }

    /// One solve, seconds (median of `reps`).
    pub fn time(&mut self, reps: usize) -> f64 {
        let (f, y) = (&self.factor, &mut self.rhs);
        median_time(reps, || f.solve_textbook(black_box(y)))
    }
}

/// Stepping measured against the yardstick.
pub struct Stepping {
    /// Wall time of the steps, s.
    pub seconds: f64,
    /// Time per step in yardstick solves (each chunk against solves timed right after it).
    pub ratio: f64,
    /// The same against one solve with the model's own factor.
    pub own_ratio: f64,
    /// Median yardstick and own solve, s.
    pub yardstick: f64,
    pub own_solve: f64,
}

/// Runs `steps` steps in chunks of `chunk`, timing the yardstick and the model's own solve
/// (median of 15 each) after every chunk.
pub fn step_against_yardstick(
    sim: &mut Simulation,
    steps: usize,
    chunk: usize,
    observer: &mut dyn Observer,
    yard: &mut Yardstick,
) -> Stepping {
    let mut x: Vec<f64> = (0..sim.model.n).map(|i| (i as f64).sin()).collect();
    let (mut seconds, mut done) = (0.0, 0);
    let (mut units, mut own_units, mut ys, mut os) = (0.0, 0.0, vec![], vec![]);
    while done < steps {
        let k = chunk.min(steps - done);
        let t = Instant::now();
        sim.run(k, observer).expect("benchmark run");
        let dt = t.elapsed().as_secs_f64();
        seconds += dt;
        done += k;
        let y = yard.time(15);
        let o = median_time(15, || sim.factor().solve_in_place(black_box(&mut x)));
        units += dt / y;
        own_units += dt / o;
        ys.push(y);
        os.push(o);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Stepping {
        seconds,
        ratio: units / steps as f64,
        own_ratio: own_units / steps as f64,
        yardstick: median(&mut ys),
        own_solve: median(&mut os),
    }
}
