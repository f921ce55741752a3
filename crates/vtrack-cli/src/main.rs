//! `vtrack`: the command-line front end of the vtrack simulator.

/// `println!` that never panics: a reader that has gone (`vtrack presets | head -1`) is not an
/// error of the command, which goes on quietly (a run still writes its outputs).
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `print!` that never panics (see `outln!`).
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

/// `eprintln!` that never panics, also with stderr closed.
macro_rules! errln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

mod commands;
mod progress;

use clap::{Parser, Subcommand};
use commands::{kam, post, run, sweep, track, wayside};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Exit codes: 0 done (its results complete, also when a signal arrived while they were
/// written), 1 usage or file error, 2 invalid configuration or input, 3 run diverged, 130
/// stopped by a signal before the results were complete (a run's partial results written
/// with summary.completed = false; a sweep's finished cases committed); the kind of each
/// `vtrack_app::Error` decides which.
const EXIT_INTERRUPTED: u8 = 130;

#[derive(Parser)]
#[command(
    name = "vtrack",
    version,
    about = "Vertical impact of a damaged railway wheel on an uneven, discretely supported track",
    long_about = "vtrack simulates a wheel with a flat (or a rail defect) rolling over a ballasted track: \
contact force, contact losses, forces through each pad into each sleeper, spectra. \
Without a subcommand it runs the reference case (preset zygiene2015) into ./vtrack-out."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a simulation and write its results.
    Run(run::Run),
    /// Spectrum of one channel of a finished run over a time window (amplitude, or Welch PSD).
    Spectrum {
        /// Output folder of a finished run.
        dir: PathBuf,
        #[command(flatten)]
        request: post::Request,
    },
    /// Overlay the contact force and spectra of several finished runs and print their
    /// summaries side by side.
    Compare {
        /// Output folders of finished runs (two or more).
        #[arg(required = true, num_args = 2..)]
        dirs: Vec<PathBuf>,
        /// Names of the runs in the plots, comma-separated (default: the folder names).
        #[arg(long)]
        labels: Option<String>,
        /// Folder for the plots, summary.csv and compare.html.
        #[arg(long, default_value = "vtrack-compare")]
        out: PathBuf,
    },
    /// Redraw the plots and report.html of a finished run from its files (no rerun).
    Plot {
        /// Output folder of a finished run.
        dir: PathBuf,
    },
    /// Run a parametric study: a sweep file or a built-in sweep, cases on worker threads,
    /// resumable (run the same command again after any stop), one table of all cases.
    Sweep(sweep::Sweep),
    /// List the built-in cases.
    Presets,
    /// Depth of a wheel flat of a given length by every relation of the literature (MODEL.md §4).
    Flat {
        /// Flat length, mm.
        #[arg(long = "length-mm")]
        length_mm: f64,
        /// Wheel radius, m.
        #[arg(long = "radius-m", default_value_t = 0.495)]
        radius_m: f64,
        /// A measured depth, mm: adds Sladkovskij's length for it and the haversine profile.
        #[arg(long = "depth-mm")]
        depth_mm: Option<f64>,
    },
    /// KAM, the closed-form impact force: fit a calibration to a sweep, predict cases,
    /// compare with a run (MODEL.md §9).
    Kam {
        #[command(subcommand)]
        action: kam::KamAction,
    },
    /// Wayside detector records: alarm rules, the flat behind each peak, agreement with KAM.
    Wayside {
        #[command(subcommand)]
        action: wayside::WaysideAction,
    },
    /// The track at rest: point and transfer receptance (resonances labelled), decay rate in
    /// third-octave bands, a hammer blow checked against them.
    Receptance(track::Receptance),
    /// The lowest natural modes of the track at rest: frequencies, what moves, rail shapes.
    Modes(track::Modes),
    /// Print a complete, commented configuration to edit.
    Config {
        #[arg(long, default_value = "zygiene2015")]
        preset: String,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
    },
}

/// Raised by SIGINT, SIGTERM and SIGHUP (Ctrl-C, `timeout`, Slurm, container stops).
static STOP: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();

fn stop_flag() -> Arc<AtomicBool> {
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone()
}

fn main() -> ExitCode {
    // The handler first, before anything can be interrupted: it only raises the flag. A run
    // stops after its current step and writes what it has; the short commands finish their
    // (atomic) writes and then exit with 130, so no temporary file is left behind.
    {
        let stop = stop_flag();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    command()
}

fn command() -> ExitCode {
    // clap would exit with 2 on a bad flag, the code of an invalid configuration here.
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(vtrack_app::Kind::Usage.exit_code())
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    // `observes`: the command watches the stop flag itself and says whether its results are
    // complete (a run, a sweep, a synthetic set, a receptance); the others finish their
    // atomic writes and exit 130 when a signal arrived meanwhile.
    let (done, observes) = match cli.command.unwrap_or(Command::Run(run::Run::default())) {
        Command::Presets => {
            run::presets();
            (Ok(true), false)
        }
        Command::Config { preset, sets } => (run::config(&preset, &sets).map(|_| true), false),
        Command::Run(a) => (run::run(&a), true),
        Command::Plot { dir } => (run::plot(&dir).map(|_| true), false),
        Command::Sweep(a) => (sweep::run(&a), true),
        Command::Compare { dirs, labels, out } => (
            post::compare(&dirs, labels.as_deref(), &out).map(|_| true),
            false,
        ),
        Command::Spectrum { dir, request } => (post::spectrum(&dir, &request).map(|_| true), false),
        Command::Flat {
            length_mm,
            radius_m,
            depth_mm,
        } => (
            run::flat(length_mm, radius_m, depth_mm).map(|_| true),
            false,
        ),
        Command::Wayside { action } => {
            let watches = matches!(action, wayside::WaysideAction::Synth { .. });
            (wayside::run(action).map(|_| true), watches)
        }
        Command::Receptance(a) => (track::receptance(a).map(|_| true), true),
        Command::Modes(a) => (track::modes(a).map(|_| true), false),
        Command::Kam { action } => (kam::run(action).map(|_| true), false),
    };
    let signalled = !observes && stop_flag().load(Ordering::SeqCst);
    let done = done.map(|complete| complete && !signalled);
    match done {
        Ok(true) => ExitCode::SUCCESS,
        // Stopped by a signal with partial results written.
        Ok(false) => ExitCode::from(EXIT_INTERRUPTED),
        Err(e) => {
            errln!("vtrack: {}", e.to_string().trim_end());
            ExitCode::from(e.kind.exit_code())
        }
    }
}
