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

mod compare;
mod figures;
mod kam;
mod output;
mod plot;
mod png;
mod profile;
mod progress;
mod receptance;
mod report;
mod spectra;
mod sweep;
mod wayside;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use vtrack_core::presets::PRESETS;
use vtrack_core::results::RunResults;
use vtrack_core::{simulate, step_count, RunError, RunOptions};
use vtrack_io::load::{commented_toml, load};
use vtrack_io::run_dir::{self, TableFormat};
use vtrack_io::{Error, Source};

/// Exit codes: 0 done, 1 usage or file error, 2 invalid configuration, 3 run diverged,
/// 130 interrupted (partial results written, summary.completed = false).
const EXIT_USAGE: u8 = 1;
const EXIT_CONFIG: u8 = 2;
const EXIT_DIVERGED: u8 = 3;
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

/// `--format` as clap lists it (`vtrack_io::run_dir::TableFormat` without the clap dependency).
#[derive(Clone, Copy, clap::ValueEnum)]
enum FormatArg {
    Csv,
    Parquet,
    Both,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Join the folders of a sharded sweep into one table.
    Merge {
        /// Folders of the parts (two or more).
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Folder of the joined sweep.
        #[arg(long, default_value = "vtrack-sweep")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Run a simulation and write its results.
    Run {
        /// TOML configuration file (default: the preset).
        config: Option<PathBuf>,
        /// Built-in case to run (default zygiene2015 when no CONFIG is given).
        #[arg(long)]
        preset: Option<String>,
        /// Output folder.
        #[arg(long, default_value = "vtrack-out")]
        out: PathBuf,
        /// Override any configuration key, e.g. --set vehicle.speed_kmh=60 (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// No progress bar and no table (errors only).
        #[arg(long, short)]
        quiet: bool,
        /// File format of the time series and pad forces.
        #[arg(long, value_enum, default_value = "csv")]
        format: FormatArg,
    },
    /// Spectrum of one channel of a finished run over a time window (amplitude, or Welch PSD).
    Spectrum {
        /// Output folder of a finished run.
        dir: PathBuf,
        #[command(flatten)]
        request: spectra::Request,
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
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        /// Sweep definition (TOML; see `vtrack sweep --list` for the built-in ones).
        file: Option<PathBuf>,
        /// Built-in sweep to run.
        #[arg(long)]
        preset: Option<String>,
        /// List the built-in sweeps.
        #[arg(long)]
        list: bool,
        /// Output folder (default: vtrack-sweep, or vtrack-sweep-K-of-N for a shard).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Cases a worker steps together (default 4; 1: one at a time). Cases on one track and
        /// time step share each step's banded sweep; the results are the same to the bit.
        #[arg(long, value_name = "N")]
        lockstep: Option<usize>,
        /// Run only part K of N (e.g. 2/4) into its own folder; join with `vtrack sweep merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
    },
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
    Receptance(receptance::Receptance),
    /// The lowest natural modes of the track at rest: frequencies, what moves, rail shapes.
    Modes(receptance::Modes),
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
    let code = command();
    if stop_flag().load(Ordering::SeqCst) && code == ExitCode::SUCCESS {
        return ExitCode::from(EXIT_INTERRUPTED);
    }
    code
}

fn command() -> ExitCode {
    // clap would exit with 2 on a bad flag, the code of an invalid configuration here.
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(EXIT_USAGE)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match cli.command.unwrap_or(Command::Run {
        config: None,
        preset: None,
        out: PathBuf::from("vtrack-out"),
        sets: Vec::new(),
        quiet: false,
        format: FormatArg::Csv,
    }) {
        Command::Presets => {
            for p in PRESETS {
                outln!("{:<20} {}", p.name, p.description);
            }
            ExitCode::SUCCESS
        }
        Command::Config { preset, sets } => match load(Source::Preset(&preset), &sets) {
            Ok(l) => {
                out!("{}", commented_toml(&l.config, &preset));
                ExitCode::SUCCESS
            }
            Err(e) => fail_io(&e),
        },
        Command::Run {
            config,
            preset,
            out,
            sets,
            quiet,
            format,
        } => run(config, preset, out, sets, quiet, format),
        Command::Plot { dir } => redraw(&dir),
        Command::Sweep {
            action,
            file,
            preset,
            list,
            out,
            jobs,
            lockstep,
            shard,
        } => run_sweep(action, file, preset, list, out, jobs, lockstep, shard),
        Command::Compare { dirs, labels, out } => {
            match compare::run(&dirs, labels.as_deref(), &out) {
                Ok(text) => {
                    out!("{text}");
                    outln!("plots, summary.csv and compare.html in {}", out.display());
                    ExitCode::SUCCESS
                }
                Err(e) => fail(EXIT_USAGE, &e),
            }
        }
        Command::Spectrum { dir, request } => match spectra::run(&dir, &request) {
            Ok(text) => {
                out!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => fail(EXIT_USAGE, &e),
        },
        Command::Flat {
            length_mm,
            radius_m,
            depth_mm,
        } => flat_table(length_mm, radius_m, depth_mm),
        Command::Wayside { action } => match wayside::run(action) {
            Ok(text) => {
                out!("{text}");
                ExitCode::SUCCESS
            }
            Err(kam::Failure(code, e)) => fail(code, &e),
        },
        Command::Receptance(a) => match receptance::configuration(&a) {
            Err(e) => fail_io(&e),
            Ok(loaded) => match receptance::run(&a, loaded) {
                Ok(text) => {
                    out!("{text}");
                    ExitCode::SUCCESS
                }
                Err(kam::Failure(code, e)) => fail(code, &e),
            },
        },
        Command::Modes(a) => match receptance::modes_configuration(&a) {
            Err(e) => fail_io(&e),
            Ok(loaded) => match receptance::modes(&a, loaded) {
                Ok(text) => {
                    out!("{text}");
                    ExitCode::SUCCESS
                }
                Err(kam::Failure(code, e)) => fail(code, &e),
            },
        },
        Command::Kam { action } => match kam::run(action) {
            Ok(text) => {
                out!("{text}");
                ExitCode::SUCCESS
            }
            Err(kam::Failure(code, e)) => fail(code, &e),
        },
    }
}

fn flat_table(length_mm: f64, radius_m: f64, depth_mm: Option<f64>) -> ExitCode {
    use vtrack_core::flat;
    if !(radius_m.is_finite() && (0.2..=1.0).contains(&radius_m)) {
        return fail(
            EXIT_CONFIG,
            &format!("--radius-m = {radius_m}: allowed [0.2, 1.0] m"),
        );
    }
    if !(length_mm.is_finite() && length_mm > 0.0 && length_mm <= 500.0 * radius_m) {
        return fail(
            EXIT_CONFIG,
            &format!(
                "--length-mm = {length_mm}: allowed (0, {}] mm (half the wheel radius)",
                500.0 * radius_m
            ),
        );
    }
    let (l, r) = (length_mm * 1e-3, radius_m);
    let chord = flat::chord_depth(l, r);
    let d = depth_mm.map_or(chord, |d| d * 1e-3);
    if let Some(dm) = depth_mm {
        if !(dm.is_finite() && dm > 0.0 && d < r) {
            return fail(
                EXIT_CONFIG,
                &format!("--depth-mm = {dm}: allowed (0, {}) mm", r * 1e3),
            );
        }
    }
    outln!("flat of length {length_mm} mm on a wheel of radius {radius_m} m");
    let row = |name: &str, v: f64| outln!("  {name:<58} {:>9.4} mm", v * 1e3);
    row("depth, chord (new flat): R(1 - sqrt(1 - (L/2R)^2))", chord);
    row(
        "depth, Pieringer / Wu / Steenbergen: L^2/(8R)",
        flat::sagitta_depth(l, r),
    );
    row(
        "depth, Zhu (rounded flat): L^2/(16R)",
        flat::zhu_rounded_depth(l, r),
    );
    row(
        "length, Sladkovskij 2 sqrt(2RD - D^2) at the chord depth",
        flat::sladkovskij_length(chord, r),
    );
    if let Some(dm) = depth_mm {
        row(
            &format!("length, Sladkovskij for a {dm} mm deep flat"),
            flat::sladkovskij_length(d, r),
        );
    }
    outln!(
        "  Uzzal (haversine): R0 - (D/2)(1 - cos(2 pi x/L)) with D = {:.4} mm: {:.4} mm deep at x = L/4, {:.4} mm at L/2",
        d * 1e3,
        -flat::haversine_deviation(0.25 * l, l, d) * 1e3,
        -flat::haversine_deviation(0.5 * l, l, d) * 1e3
    );
    ExitCode::SUCCESS
}

fn fail(code: u8, msg: &str) -> ExitCode {
    errln!("vtrack: {}", msg.trim_end());
    ExitCode::from(code)
}

/// Exit code of a file or configuration error.
fn fail_io(e: &Error) -> ExitCode {
    let code = match e {
        Error::Syntax { .. } | Error::Csv { .. } | Error::Config(_) => EXIT_CONFIG,
        Error::Usage(_)
        | Error::Read { .. }
        | Error::Write { .. }
        | Error::Format { .. }
        | Error::NotARun { .. } => EXIT_USAGE,
    };
    fail(code, &e.to_string())
}

fn run(
    config: Option<PathBuf>,
    preset: Option<String>,
    out: PathBuf,
    sets: Vec<String>,
    quiet: bool,
    format: FormatArg,
) -> ExitCode {
    let format = match format {
        FormatArg::Csv => TableFormat::Csv,
        FormatArg::Parquet => TableFormat::Parquet,
        FormatArg::Both => TableFormat::Both,
    };
    let loaded = match Source::from_args(config.as_deref(), preset.as_deref())
        .and_then(|source| load(source, &sets))
    {
        Ok(l) => l,
        Err(e) => return fail_io(&e),
    };
    let cfg = loaded.config;
    for w in cfg.warnings() {
        errln!("vtrack: warning: {w}");
    }
    // The output folder is checked before the run spends its time.
    if let Err(e) = run_dir::prepare(&out) {
        return fail_io(&e);
    }
    // A second signal while results are written is ignored: the writes are atomic anyway.
    let stop = stop_flag();
    if !quiet {
        errln!(
            "vtrack: {} steps of {:.1e} s, {} contact points, wheel {:.3} -> {:.3} m on a {:.2} m rail",
            step_count(&cfg),
            cfg.simulation.time_step,
            cfg.contact.points,
            cfg.start_position(),
            cfg.start_position() + cfg.vehicle.speed() * cfg.simulation.duration,
            cfg.track_length()
        );
    }
    // The time series and pad tables go to disk as the run goes (memory bounded for any
    // duration); the results keep a thinned copy for the plots (every row below 100 000).
    let options = RunOptions {
        stop: Some(stop.clone()),
        label: loaded.preset.clone(),
        record: vtrack_core::results::Record::Thinned,
    };
    let mut stream = vtrack_io::stream::TableStream::new(
        &out,
        format,
        vtrack_core::results::output_decimation(&cfg),
        run_dir::parquet_metadata(loaded.preset.as_deref()),
    );
    let mut progress = progress::Progress::new(step_count(&cfg), cfg.simulation.duration, quiet);
    // Measuring zones of [wayside]: a detector observer beside the progress bar.
    let mut detector =
        vtrack_wayside::detector::Detector::new(vtrack_wayside::detector::zones_of(cfg.config()));
    let outcome = simulate(
        &cfg,
        &options,
        &mut (&mut progress, (&mut detector, &mut stream)),
    );
    if let Some(e) = stream.error() {
        // The tables could not be written (disk full, folder removed): the run was stopped.
        return fail_io(e);
    }
    let results = match outcome {
        Ok(r) => r,
        Err(e) => {
            let code = match e {
                RunError::Build(_) => EXIT_CONFIG,
                _ => EXIT_DIVERGED,
            };
            return fail(
                code,
                &format!("{e}\nno output was written to {}", out.display()),
            );
        }
    };
    let completed = results.summary.completed;
    let toml_text = commented_toml(&cfg, loaded.preset.as_deref().unwrap_or("from file"));
    let written = run_dir::begin(&out)
        .and_then(|_| output::draw(&out, &results, &toml_text))
        .and_then(|_| {
            if detector.zones.is_empty() {
                return Ok(());
            }
            run_dir::write_atomic(
                &out,
                "wayside.csv",
                vtrack_wayside::detector::readings_csv(&detector).as_bytes(),
            )
            .and_then(|_| run_dir::record(&out, &["wayside.csv".to_string()]))
        })
        .and_then(|_| {
            if !profile::has_profile(&cfg) {
                return Ok(());
            }
            // Recorded before written: a rerun removes them whatever happens in between.
            let names: Vec<String> = profile::FILES.iter().map(|s| s.to_string()).collect();
            run_dir::record(&out, &names).and_then(|_| profile::write(&out, &cfg))
        })
        .and_then(|_| run_dir::record(&out, &stream.names()))
        .and_then(|_| stream.commit())
        .and_then(|_| run_dir::write_results_streamed(&out, &results, &toml_text, format));
    if let Err(e) = written {
        return fail_io(&e);
    }
    if !quiet {
        print_table(&results, &out);
        if !detector.zones.is_empty() {
            print_detector(&detector, &results);
        }
    }
    if completed {
        ExitCode::SUCCESS
    } else {
        errln!(
            "vtrack: interrupted at t = {:.5} s; partial results in {}",
            results.summary.duration_s,
            out.display()
        );
        ExitCode::from(EXIT_INTERRUPTED)
    }
}

/// What each measuring zone of [wayside] read, and whether the largest impact struck inside one.
fn print_detector(d: &vtrack_wayside::detector::Detector, r: &RunResults) {
    use vtrack_wayside::detector::Zone;
    outln!("wayside detector ({} zones, wayside.csv):", d.zones.len());
    let n = d.wheels();
    for (k, z) in d.zones.iter().enumerate() {
        let what = match *z {
            Zone::Shear { x0, x1 } => format!("shear {x0:.3}–{x1:.3} m"),
            Zone::Sleeper { index } => format!("seat of sleeper {index}"),
        };
        for w in 0..n {
            let rd = d.reading(k, w);
            let who = if n > 1 {
                format!(" {:<8}", vtrack_wayside::detector::wheel_name(w, n))
            } else {
                String::new()
            };
            outln!(
                "  zone {k}: {what:<28}{who} peak {:>8.1} kN at {:.4} s (wheel at {:.3} m)",
                rd.peak * 1e-3,
                rd.time,
                rd.wheel_x
            );
        }
    }
    if let Some(big) = r.summary.largest_impact() {
        let hit = d.zones.iter().position(|z| match *z {
            Zone::Shear { x0, x1 } => big.x_m >= x0 && big.x_m <= x1,
            Zone::Sleeper { .. } => false,
        });
        match hit {
            Some(k) => outln!(
                "  the largest impact ({:.1} kN at x = {:.3} m) struck inside zone {k}",
                big.peak_contact_force_n * 1e-3,
                big.x_m
            ),
            None => outln!(
                "  the largest impact ({:.1} kN at x = {:.3} m) struck outside every shear zone: a detector with these zones does not see it",
                big.peak_contact_force_n * 1e-3,
                big.x_m
            ),
        }
    }
}

// One argument per flag of `vtrack sweep`, as clap parsed them.
#[allow(clippy::too_many_arguments)]
fn run_sweep(
    action: Option<SweepAction>,
    file: Option<PathBuf>,
    preset: Option<String>,
    list: bool,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    lockstep: Option<usize>,
    shard: Option<String>,
) -> ExitCode {
    if list {
        for (name, description, _) in vtrack_sweep::definition::PRESETS {
            outln!("{name:<20} {description}");
        }
        return ExitCode::SUCCESS;
    }
    if lockstep == Some(0) {
        return fail(
            EXIT_USAGE,
            "--lockstep 0: allowed 1 or more (cases a worker steps together; 1 = one at a time)",
        );
    }
    if let Some(SweepAction::Merge { dirs, out }) = action {
        let text = match std::fs::read_to_string(dirs[0].join("sweep.toml")) {
            Ok(t) => t,
            Err(e) => {
                return fail(
                    EXIT_USAGE,
                    &format!("cannot read {}: {e}", dirs[0].join("sweep.toml").display()),
                )
            }
        };
        for d in &dirs[1..] {
            if std::fs::read_to_string(d.join("sweep.toml"))
                .ok()
                .as_deref()
                != Some(text.as_str())
            {
                return fail(
                    EXIT_USAGE,
                    &format!(
                        "{} is not a part of the same sweep as {}",
                        d.display(),
                        dirs[0].display()
                    ),
                );
            }
        }
        let prepared = vtrack_sweep::Definition::from_toml(&text, "sweep.toml")
            .map_err(Error::Usage)
            .and_then(|d| sweep::prepare(d, &dirs[0]));
        let s = match prepared {
            Ok(s) => s,
            Err(e) => return fail_io(&e),
        };
        return match vtrack_sweep::merge(&s, &dirs, &out).and_then(|n| sweep::draw(&out).map(|_| n))
        {
            Ok(n) => {
                outln!(
                    "vtrack sweep merge: {n} cases from {} folders into {}",
                    dirs.len(),
                    out.display()
                );
                ExitCode::SUCCESS
            }
            Err(e) => fail(EXIT_USAGE, &e),
        };
    }
    let shard = match shard.as_deref().map(parse_shard).transpose() {
        Ok(s) => s,
        Err(e) => return fail(EXIT_USAGE, &e),
    };
    let (d, dir) = match sweep::definition(file.as_deref(), preset.as_deref()) {
        Ok(x) => x,
        Err(e) => return fail(EXIT_USAGE, &e),
    };
    let s = match sweep::prepare(d, &dir) {
        Ok(s) => s,
        Err(e) => return fail_io(&e),
    };
    for w in s.invalid() {
        errln!("vtrack: invalid {w}");
    }
    let out = out.unwrap_or_else(|| match shard {
        Some((k, n)) => PathBuf::from(format!("vtrack-sweep-{k}-of-{n}")),
        None => PathBuf::from("vtrack-sweep"),
    });
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let lockstep = lockstep.unwrap_or(vtrack_core::lockstep::LANES);
    match sweep::run(&s, &out, jobs, lockstep, shard, stop_flag()) {
        Ok((text, stopped)) => {
            out!("{text}");
            if stopped {
                ExitCode::from(EXIT_INTERRUPTED)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => fail(EXIT_USAGE, &e),
    }
}

/// `K/N` with 1 ≤ K ≤ N.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard {s}: expected K/N with 1 <= K <= N, e.g. 2/4");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

fn redraw(dir: &std::path::Path) -> ExitCode {
    if dir.join("sweep.toml").exists() {
        return match sweep::draw(dir) {
            Ok(names) => {
                outln!(
                    "vtrack: redrew {} sweep plots and report.html in {}",
                    names.len() / 2,
                    dir.display()
                );
                ExitCode::SUCCESS
            }
            Err(e) => fail(EXIT_USAGE, &e),
        };
    }
    let (r, config) = match run_dir::read_run(dir) {
        Ok(x) => x,
        Err(e) => return fail_io(&e),
    };
    match output::draw(dir, &r, &config) {
        Ok(names) => {
            outln!("vtrack: redrew {} files in {}", names.len(), dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => fail_io(&e),
    }
}

fn print_table(r: &RunResults, out: &std::path::Path) {
    outln!("vtrack results ({})", out.display());
    for m in r.summary.metrics() {
        outln!("  {:<46} {:>14}", m.label, m.shown_with_unit());
    }
}
