//! Progress on the terminal: the callback every long workflow of `vtrack-app` takes, drawn as
//! a bar on stderr (on a terminal only, at most five times a second) and cleared at the end.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use vtrack_app::Progress;

/// A progress bar on stderr.
pub struct Bar {
    tty: bool,
    quiet: bool,
    state: Mutex<State>,
}

struct State {
    start: Instant,
    last: Instant,
    drawn: bool,
}

impl Bar {
    /// A bar drawn on a terminal; `quiet` also silences the run's set-up line.
    pub fn new(quiet: bool) -> Self {
        let now = Instant::now();
        Bar {
            tty: std::io::stderr().is_terminal() && !quiet,
            quiet,
            state: Mutex::new(State {
                start: now,
                last: now,
                drawn: false,
            }),
        }
    }

    /// The callback to hand to a workflow.
    pub fn show(&self, p: &Progress<'_>) {
        let Ok(mut s) = self.state.lock() else { return };
        match *p {
            Progress::RunStart { dofs } => {
                if !self.quiet {
                    errln!("vtrack: {dofs} DOFs, static equilibrium found");
                }
                s.start = Instant::now();
            }
            Progress::RunEnd | Progress::Done => {
                if s.drawn {
                    let _ = write!(std::io::stderr(), "\r\x1b[2K");
                    s.drawn = false;
                }
            }
            _ => {
                if !self.tty {
                    return;
                }
                let now = Instant::now();
                if now - s.last < Duration::from_millis(200) {
                    return;
                }
                s.last = now;
                s.drawn = true;
                let line = line(p, (now - s.start).as_secs_f64());
                let _ = write!(std::io::stderr(), "\r{line}");
                let _ = std::io::stderr().flush();
            }
        }
    }
}

fn bar(fraction: f64) -> String {
    let w = 30;
    let fill = ((fraction.clamp(0.0, 1.0) * w as f64) as usize).min(w);
    format!("[{}{}]", "#".repeat(fill), " ".repeat(w - fill))
}

/// The bar's line for one event, `el` seconds after the start.
fn line(p: &Progress<'_>, el: f64) -> String {
    match *p {
        Progress::Step {
            index,
            steps,
            time_s,
            duration_s,
            contact_force_n,
        } => {
            let done = index as f64 / steps.max(1) as f64;
            let rate = index as f64 / el.max(1e-9);
            let left = (steps - index.min(steps)) as f64 / rate.max(1e-9);
            format!(
                "{} t = {time_s:.4}/{duration_s:.3} s  {rate:>7.0} steps/s  {left:>5.1} s left  F = {:>6.1} kN ",
                bar(done),
                contact_force_n / 1e3
            )
        }
        Progress::Records { fraction, records } => {
            let left = if fraction > 0.0 {
                el * (1.0 - fraction) / fraction
            } else {
                f64::NAN
            };
            format!(
                "{} {:>5.1} %  {records} records  {el:.1} s, {left:.1} s left ",
                bar(fraction),
                100.0 * fraction
            )
        }
        Progress::Cases(s) => {
            let todo = s.total - s.resumed;
            let frac = if todo == 0 {
                1.0
            } else {
                s.done as f64 / todo as f64
            };
            let el = s.elapsed.as_secs_f64();
            let rate = s.done as f64 / el.max(1e-9);
            let left = if s.done > 0 {
                (todo - s.done) as f64 / rate
            } else {
                f64::NAN
            };
            format!(
                "{} {}/{} cases ({} resumed), {} failed, {rate:.2} cases/s, {left:.0} s left ",
                bar(frac),
                s.done + s.resumed,
                s.total,
                s.resumed,
                s.failed
            )
        }
        Progress::Passages { done, total } => {
            format!("  synthetic passages {done}/{total}, {el:.0} s")
        }
        Progress::RunStart { .. } | Progress::RunEnd | Progress::Done => String::new(),
    }
}
