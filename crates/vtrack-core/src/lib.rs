//! vtrack-core: vertical dynamics of a damaged railway wheel on an uneven, discretely
//! supported rail (Žygienė 2015; specification in MODEL.md).
//!
//! The crate is the model and nothing else: configuration as plain data ([`config`]), the
//! physics ([`rail`], [`tread`], [`unevenness`], [`contact`], [`vehicle`]), the model builder
//! ([`model`]), the integrator ([`solver`]) and the results ([`results`], [`spectrum`]). It
//! reads no files and spawns no threads; front ends (the `vtrack` CLI, sweeps, Python) read
//! files, print and plot, and all of them run the model through [`simulate`].
//!
//! ```no_run
//! use vtrack_core::{presets, simulate, RunOptions, observer::Silent};
//! let cfg = presets::zygiene2015().validate().unwrap();
//! let out = simulate(&cfg, &RunOptions::default(), &mut Silent).unwrap();
//! println!("peak contact force {:.1} kN", out.summary.peak_contact_force_n / 1e3);
//! ```

// Index loops are the readable form of the linear algebra and element assembly here.
#![allow(clippy::needless_range_loop)]

pub mod band;
pub mod config;
pub mod contact;
pub mod dense;
pub mod flat;
mod flexibility;
pub mod hertz;
pub mod interp;
pub mod irregularity;
pub mod lockstep;
pub mod model;
pub mod newmark;
pub mod observer;
pub mod presets;
pub mod rail;
pub mod receptance;
pub mod results;
pub mod samples;
pub mod solver;
pub mod spectrum;
pub mod tread;
pub mod unevenness;
pub mod vehicle;
pub mod window;

pub use config::{Config, ConfigError, Valid};
pub use observer::{Flow, Observer, RunEnd, RunStart, Step};
pub use results::{Record, RunResults};
pub use solver::{RunError, Simulation};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

impl Simulation {
    /// Builds the model of a validated configuration and finds its static equilibrium
    /// (MODEL.md §0): the model from `model::build`, the solver on top of it.
    pub fn new(cfg: &Valid) -> Result<Simulation, RunError> {
        let model = model::Model::build(cfg)?;
        let mut sim = Simulation::from_model(model, model::solver_settings(cfg))?;
        sim.set_window(cfg.config());
        Ok(sim)
    }
}

/// Number of time steps of a configuration.
pub fn step_count(cfg: &Config) -> usize {
    (cfg.simulation.duration / cfg.simulation.time_step).round() as usize
}

/// How a run is driven: what it records, what it is called, and a flag that stops it.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Set to true (from any thread, a signal handler, Python) to stop the run after the
    /// current step; the results then cover the steps taken, with `completed: false`.
    pub stop: Option<Arc<AtomicBool>>,
    /// Tables kept besides the summary.
    pub record: Record,
    /// Name of the case in the summary (e.g. the preset).
    pub label: Option<String>,
}

/// Returns `Stop` once the flag is set.
struct StopFlag<'a>(Option<&'a AtomicBool>);

impl Observer for StopFlag<'_> {
    fn observe(&mut self, _step: &Step<'_>) -> Flow {
        match self.0 {
            Some(f) if f.load(Ordering::Relaxed) => Flow::Stop,
            _ => Flow::Continue,
        }
    }
}

/// The one run entry: builds the model of a validated configuration, finds the static state,
/// steps to the end (or until the stop flag or the observer stops it), handing every step to
/// `observer`, and returns the results. Every front end runs the model through here (or
/// through [`simulate_lockstep`], the same run for several cases at once).
pub fn simulate(
    cfg: &Valid,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunResults, RunError> {
    simulate_lockstep(&[(cfg, options)], &mut [observer])
        .pop()
        .expect("one result per case")
}

/// A case of [`simulate_lockstep`] between its static state and its end (its simulation
/// kept apart, in the slice the lockstep steps).
struct Running<'c> {
    steps: usize,
    taken: usize,
    collector: results::ResultsCollector,
    stop: Option<&'c AtomicBool>,
    t0: std::time::Instant,
}

impl Running<'_> {
    /// Hands the current step to the collector, the observer and the stop flag; false when
    /// one of them stops the run.
    fn observe(&mut self, sim: &Simulation, observer: &mut dyn Observer) -> bool {
        let mut chain = (&mut self.collector, (&mut *observer, StopFlag(self.stop)));
        chain.observe(&sim.view()) == Flow::Continue
    }

    fn finish(
        self,
        sim: &Simulation,
        observer: &mut dyn Observer,
        outcome: Result<usize, RunError>,
    ) -> Result<RunResults, RunError> {
        let end = match outcome {
            Ok(n) if n == self.steps => RunEnd::Completed,
            Ok(_) => RunEnd::Stopped,
            Err(_) => RunEnd::Failed,
        };
        observer.finish(end);
        outcome?;
        Ok(self.collector.finish(
            sim.stats(),
            self.t0.elapsed().as_secs_f64(),
            end == RunEnd::Completed,
        ))
    }
}

/// Runs several cases in lockstep (issue 14, item 4): each is built, brought to its static
/// state, observed and finished exactly as by [`simulate`], and the cases step together, so
/// that those with the same track, time step and support state share each step's banded sweep
/// ([`lockstep`]). Every case gets the bits it gets alone (only its `wall_time_s` differs);
/// a case that fails or is stopped ends on its own. Results in the order of `cases`, one
/// observer per case.
pub fn simulate_lockstep(
    cases: &[(&Valid, &RunOptions)],
    observers: &mut [&mut dyn Observer],
) -> Vec<Result<RunResults, RunError>> {
    assert_eq!(cases.len(), observers.len(), "one observer per case");
    let mut results: Vec<Option<Result<RunResults, RunError>>> =
        (0..cases.len()).map(|_| None).collect();
    // The cases that reach the time loop: their index, simulation and bookkeeping.
    let mut index = Vec::with_capacity(cases.len());
    let mut sims = Vec::with_capacity(cases.len());
    let mut runs = Vec::with_capacity(cases.len());
    for (i, &(cfg, options)) in cases.iter().enumerate() {
        let t0 = std::time::Instant::now();
        let sim = match Simulation::new(cfg) {
            Ok(s) => s,
            Err(e) => {
                results[i] = Some(Err(e));
                continue;
            }
        };
        let steps = step_count(cfg);
        let collector = results::ResultsCollector::with_record(
            cfg,
            &sim.model,
            options.label.as_deref(),
            options.record,
        );
        observers[i].start(&RunStart {
            model: &sim.model,
            steps,
            time_step: cfg.simulation.time_step,
            duration: cfg.simulation.duration,
        });
        let mut run = Running {
            steps,
            taken: 0,
            collector,
            stop: options.stop.as_deref(),
            t0,
        };
        // The static state is the first observed step.
        if !run.observe(&sim, &mut *observers[i]) || steps == 0 {
            results[i] = Some(run.finish(&sim, &mut *observers[i], Ok(0)));
        } else {
            index.push(i);
            sims.push(sim);
            runs.push(Some(run));
        }
    }
    let mut running = vec![true; sims.len()];
    let mut out: Vec<Result<(), RunError>> = (0..sims.len()).map(|_| Ok(())).collect();
    let mut group = lockstep::Lockstep::new(&sims);
    let mut left = sims.len();
    while left > 0 {
        group.advance(&mut sims, &running, &mut out);
        for (m, sim) in sims.iter().enumerate() {
            if !running[m] {
                continue;
            }
            let (i, run) = (index[m], runs[m].as_mut().expect("running"));
            let outcome = match std::mem::replace(&mut out[m], Ok(())) {
                Err(e) => Some(Err(e)),
                Ok(()) => {
                    run.taken += 1;
                    let go_on = run.observe(sim, &mut *observers[i]);
                    (!go_on || run.taken == run.steps).then_some(Ok(run.taken))
                }
            };
            if let Some(outcome) = outcome {
                let run = runs[m].take().expect("running");
                results[i] = Some(run.finish(sim, &mut *observers[i], outcome));
                running[m] = false;
                left -= 1;
            }
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every case ends"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::Model;

    /// Found by the fuzzer: ballast shear with one element per bay gave a half-bandwidth of
    /// 6, narrower than the sleeper block's 7, and the assembly panicked.
    #[test]
    fn ballast_shear_with_one_element_per_bay_builds_a_banded_model() {
        let mut c = crate::presets::preset("clip-fastening").unwrap();
        c.rail.elements_per_bay = 1;
        c.simulation.duration = 0.001;
        c.simulation.time_step = 1e-5;
        let m = Model::build(&c.validate().unwrap()).unwrap();
        assert!(m.half_bandwidth >= 7);
        let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
        sim.advance().unwrap();
    }
}
