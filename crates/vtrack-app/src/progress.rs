//! Progress of long workflows, as events to a callback: the CLI draws a bar on the terminal,
//! Python checks for Ctrl-C. The workflows call it from their worker threads (it is `Sync`)
//! and not more often than every few thousand steps or records; a front end throttles its
//! drawing by time itself.

use vtrack_core::{Flow, Observer, RunEnd, RunStart, Step};

/// What a workflow reports while it works.
#[derive(Clone, Copy, Debug)]
pub enum Progress<'a> {
    /// A run is set up: its degrees of freedom (the static equilibrium is found).
    RunStart { dofs: usize },
    /// A run at step `index` of `steps`, simulated time `time_s` of `duration_s`.
    Step {
        index: usize,
        steps: usize,
        time_s: f64,
        duration_s: f64,
        contact_force_n: f64,
    },
    /// A run has ended (completed or stopped).
    RunEnd,
    /// Records read: the fraction of the input, the records so far.
    Records { fraction: f64, records: u64 },
    /// A sweep's cases.
    Cases(&'a vtrack_sweep::Status),
    /// Simulated passages of a synthetic record set.
    Passages { done: usize, total: usize },
    /// A long phase has ended (the bar may be cleared).
    Done,
}

/// The callback every long workflow takes.
pub type OnProgress<'a> = &'a (dyn Fn(&Progress<'_>) + Sync);

/// A callback that ignores every event.
pub const SILENT: OnProgress<'static> = &|_| {};

/// Steps between two `Progress::Step` events.
pub const STEP_EVERY: usize = 256;

/// An observer of a run that passes its progress on (every [`STEP_EVERY`] steps).
pub struct RunWatch<'a> {
    pub on: OnProgress<'a>,
    pub steps: usize,
    pub duration_s: f64,
}

impl Observer for RunWatch<'_> {
    fn start(&mut self, run: &RunStart<'_>) {
        (self.on)(&Progress::RunStart { dofs: run.model.n });
    }

    fn observe(&mut self, s: &Step<'_>) -> Flow {
        if s.index.is_multiple_of(STEP_EVERY) {
            (self.on)(&Progress::Step {
                index: s.index,
                steps: self.steps,
                time_s: s.time,
                duration_s: self.duration_s,
                contact_force_n: s.contact_force,
            });
        }
        Flow::Continue
    }

    fn finish(&mut self, _end: RunEnd) {
        (self.on)(&Progress::RunEnd);
    }
}
