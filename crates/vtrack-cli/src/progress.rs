//! Progress of a run on the terminal (the stop flag is the run entry's, `RunOptions::stop`).

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};
use vtrack_core::{Flow, Observer, RunEnd, RunStart, Step};

/// Observer drawing a progress bar on stderr (only on a terminal, and not when quiet).
pub struct Progress {
    total_steps: usize,
    duration: f64,
    start: Instant,
    last: Instant,
    tty: bool,
    quiet: bool,
}

impl Progress {
    pub fn new(total_steps: usize, duration: f64, quiet: bool) -> Self {
        let now = Instant::now();
        Self {
            total_steps,
            duration,
            start: now,
            last: now,
            tty: std::io::stderr().is_terminal() && !quiet,
            quiet,
        }
    }
}

impl Observer for Progress {
    fn start(&mut self, run: &RunStart<'_>) {
        if !self.quiet {
            let _ = writeln!(
                std::io::stderr(),
                "vtrack: {} DOFs, static equilibrium found",
                run.model.n
            );
        }
        self.start = Instant::now();
    }

    fn finish(&mut self, _end: RunEnd) {
        if self.tty {
            let _ = write!(std::io::stderr(), "\r\x1b[2K");
        }
    }

    fn observe(&mut self, s: &Step<'_>) -> Flow {
        if self.tty && s.index.is_multiple_of(256) {
            let now = Instant::now();
            if now - self.last >= Duration::from_millis(200) {
                self.last = now;
                let done = s.index as f64 / self.total_steps.max(1) as f64;
                let el = (now - self.start).as_secs_f64();
                let rate = s.index as f64 / el.max(1e-9);
                let left =
                    (self.total_steps - s.index.min(self.total_steps)) as f64 / rate.max(1e-9);
                let w = 30;
                let fill = (done * w as f64) as usize;
                let _ = write!(
                    std::io::stderr(),
                    "\r[{}{}] t = {:.4}/{:.3} s  {:>7.0} steps/s  {:>5.1} s left  F = {:>6.1} kN ",
                    "#".repeat(fill.min(w)),
                    " ".repeat(w - fill.min(w)),
                    s.time,
                    self.duration,
                    rate,
                    left,
                    s.contact_force / 1e3
                );
                let _ = std::io::stderr().flush();
            }
        }
        Flow::Continue
    }
}
