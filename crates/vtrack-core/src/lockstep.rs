//! Cases in lockstep (issue 14, item 4): simulations stepped together so that those with the
//! same linear operator share the banded sweep of each step.
//!
//! A step's predictor y = A⁻¹ (f + M p + C q) (MODEL.md §7; [`crate::solver`]) depends on the
//! case only through its history (p, q): A = K + M/(βΔt²) + γ/(βΔt) C, the pair band (M, C)
//! and the load f are the same for every case of one track, one time step and one support base
//! state — a sweep over speeds or flat sizes on one track. Such cases form a class; up to four
//! members of a class make their predictors in one sweep
//! ([`crate::band::BandLdlt::solve_product_lanes`]), where one case alone waits on the latency
//! of the recurrence. Contact, Newton, supports and the Newmark update stay each case's own.
//!
//! Membership is decided by comparing the operators bit for bit, not by configuration: a case
//! that refactorises (its supports change their base state) is classified again, and may join
//! another class or run alone. Each lane of the sweep gives the bits of its own solve, so every
//! case gets exactly the results it gets stepped alone.

use crate::solver::{RunError, Simulation};

/// Cases stepped together, at most this many per sweep (the lanes of a 4-wide register).
pub const LANES: usize = 4;

/// Marks a member whose class is unknown or that has stopped.
const UNKNOWN: usize = usize::MAX;

/// The bookkeeping of a set of simulations stepped together; the simulations stay the
/// caller's (each with its own observer and end).
pub struct Lockstep {
    /// Each member's factorisation count when it was classified ([`UNKNOWN`] before, and
    /// once it has stopped).
    generation: Vec<usize>,
    /// The representative (lowest running member) of each member's class.
    class: Vec<usize>,
    /// The running members, grouped by class.
    order: Vec<usize>,
    /// The interleaved scratch of the 4-wide sweep, and outputs for unused lanes.
    y4: Vec<f64>,
    spare: Vec<Vec<f64>>,
}

impl Lockstep {
    /// Bookkeeping for `sims` (sizes the scratch once, so steps do not allocate).
    pub fn new(sims: &[Simulation]) -> Self {
        let k = sims.len();
        let n = sims.iter().map(|s| s.model.n).max().unwrap_or(0);
        Lockstep {
            generation: vec![UNKNOWN; k],
            class: vec![UNKNOWN; k],
            order: Vec::with_capacity(k),
            y4: vec![0.0; LANES * n],
            spare: (0..LANES - 1).map(|_| vec![0.0; n]).collect(),
        }
    }

    /// Advances every member with `running[i]` by one step, the result in `out[i]` (members
    /// not running are left alone). A member whose step failed should stop running.
    pub fn advance(
        &mut self,
        sims: &mut [Simulation],
        running: &[bool],
        out: &mut [Result<(), RunError>],
    ) {
        assert!(sims.len() == self.class.len() && running.len() == sims.len());
        assert!(out.len() == sims.len());
        // Travelling windows move on before the predictor (a move may change the operator).
        for (i, sim) in sims.iter_mut().enumerate() {
            if running[i] {
                out[i] = sim.travel();
            }
        }
        let changed = (0..sims.len()).any(|i| {
            let known = if running[i] {
                sims[i].operator_generation()
            } else {
                UNKNOWN
            };
            known != self.generation[i] || (running[i] && self.class[i] == UNKNOWN)
        });
        if changed {
            self.classify(sims, running);
        }
        let mut a = 0;
        while a < self.order.len() {
            let rep = self.class[self.order[a]];
            let mut b = a + 1;
            while b < self.order.len() && b - a < LANES && self.class[self.order[b]] == rep {
                b += 1;
            }
            let mut group = [0usize; LANES];
            group[..b - a].copy_from_slice(&self.order[a..b]);
            if b - a == 1 {
                sims[group[0]].predict();
            } else {
                self.predict_together(sims, &group[..b - a]);
            }
            a = b;
        }
        for (i, sim) in sims.iter_mut().enumerate() {
            if running[i] && out[i].is_ok() {
                out[i] = sim.correct();
            }
        }
    }

    /// Groups the running members by bit-equal operators (each compared with the
    /// representatives found before it).
    fn classify(&mut self, sims: &[Simulation], running: &[bool]) {
        self.order.clear();
        for i in 0..sims.len() {
            if !running[i] {
                self.generation[i] = UNKNOWN;
                self.class[i] = UNKNOWN;
                continue;
            }
            self.generation[i] = sims[i].operator_generation();
            self.class[i] = i;
            for &j in &self.order {
                if self.class[j] == j && sims[i].shares_predictor(&sims[j]) {
                    self.class[i] = j;
                    break;
                }
            }
            self.order.push(i);
        }
        let class = &self.class;
        self.order.sort_unstable_by_key(|&i| (class[i], i));
    }

    /// One sweep for the predictors of `group` (2 to 4 members of one class).
    fn predict_together(&mut self, sims: &mut [Simulation], group: &[usize]) {
        let k = group.len();
        debug_assert!((2..=LANES).contains(&k));
        let mut ys: [Vec<f64>; LANES] = std::array::from_fn(|c| {
            if c < k {
                sims[group[c]].lend_predictor()
            } else {
                std::mem::take(&mut self.spare[c - 1])
            }
        });
        {
            let (fac, mc, load, _) = sims[group[0]].predictor_parts();
            // Unused lanes: any input (the first member's), a spare output.
            let xz =
                std::array::from_fn(|c| sims[group[if c < k { c } else { 0 }]].predictor_parts().3);
            let [y0, y1, y2, y3] = &mut ys;
            fac.solve_product_lanes(mc, xz, k, load, [y0, y1, y2, y3], &mut self.y4);
        }
        for (c, y) in ys.iter_mut().enumerate() {
            let y = std::mem::take(y);
            if c < k {
                sims[group[c]].return_predictor(y);
                sims[group[c]].count_lockstep_step();
            } else {
                self.spare[c - 1] = y;
            }
        }
    }
}
