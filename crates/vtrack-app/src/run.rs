//! One run of the full model into a folder — the workflow behind `vtrack run` and Python's
//! `vtrack.run(...).save(dir)`, written once: the configuration loaded and validated, the run
//! through the one entry `vtrack_core::simulate` with the `[wayside]` measuring zones
//! observing it, then the folder: plots and report, `wayside.csv`, the rail profile, the
//! tables and `summary.json` last (its presence marks a complete set).
//!
//! `vtrack run` streams the two large tables while the run goes ([`run_into`]: memory bounded
//! for any duration); Python keeps them in memory ([`simulate`]) and writes the same files
//! later ([`save`]).

use crate::error::{Error, Result};
use crate::profile;
use crate::progress::{OnProgress, RunWatch};
use crate::report;
use serde_value::Value;
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use vtrack_core::config::{path, Config};
use vtrack_core::results::{output_decimation, Record, RunResults};
use vtrack_core::{step_count, Observer, RunOptions, Valid};
use vtrack_io::load::{commented_toml, load, Loaded, Source};
use vtrack_io::run_dir::{self, TableFormat};
use vtrack_io::stream::TableStream;
use vtrack_wayside::detector::{self, Detector, Zone};

/// A validated case to run and where it came from.
#[derive(Clone, Debug)]
pub struct Case {
    pub config: Valid,
    /// The preset's name ("NAME (modified)" with overrides), or None for a file.
    pub preset: Option<String>,
}

impl From<Loaded> for Case {
    fn from(l: Loaded) -> Self {
        Case {
            config: l.config,
            preset: l.preset,
        }
    }
}

impl Case {
    /// A TOML file or a preset (the reference case when neither is given) with `path=value`
    /// overrides, validated.
    pub fn load(file: Option<&Path>, preset: Option<&str>, sets: &[String]) -> Result<Case> {
        let source = Source::from_args(file, preset)?;
        Ok(load(source, sets)?.into())
    }

    /// A preset, a TOML file or a value tree with `path = value` overrides given as values
    /// (Python's), labelled as [`Case::load`] labels (the preset's name, "NAME (modified)"
    /// with overrides) unless `label` is given.
    pub fn from_source(
        source: Source<'_>,
        tree: Option<Value>,
        sets: Vec<(String, Value)>,
        label: Option<String>,
    ) -> Result<Case> {
        let (root, base, preset) = match (tree, source) {
            (Some(v), _) => (v, PathBuf::from("."), None),
            (None, Source::Preset(name)) => (
                path::to_value(&vtrack_io::load::preset_config(name)?),
                PathBuf::from("."),
                Some(name.to_string()),
            ),
            (None, Source::File(f)) => {
                let text = std::fs::read_to_string(f).map_err(|e| Error::read(f, e))?;
                let cfg = vtrack_io::load::config_from_toml(&text, f)?;
                let base = f.parent().map(Path::to_path_buf).unwrap_or_default();
                (path::to_value(&cfg), base, None)
            }
        };
        let modified = !sets.is_empty();
        let mut case = Case::from_tree(root, sets, &base, None)?;
        case.preset = label.or_else(|| {
            preset.map(|p| {
                if modified {
                    format!("{p} (modified)")
                } else {
                    p
                }
            })
        });
        Ok(case)
    }

    /// A configuration given as a value tree (Python's dicts: any field may be NaN or
    /// infinite, and is then refused by its field's range), with `path = value` overrides
    /// through the same dotted paths as `--set` and its side files read from `base_dir`,
    /// validated.
    pub fn from_tree(
        root: Value,
        sets: Vec<(String, Value)>,
        base_dir: &Path,
        label: Option<String>,
    ) -> Result<Case> {
        let (cfg, traced) = configure_traced(root, sets, base_dir)?;
        let config = cfg
            .validate()
            .map_err(|e| vtrack_io::load::locate(e, &traced))?;
        Ok(Case {
            config,
            preset: label,
        })
    }

    /// What the configuration's checks advise (not errors).
    pub fn warnings(&self) -> Vec<String> {
        self.config.warnings()
    }

    /// One line: steps, time step, contact points and the wheel's way along the rail.
    pub fn plan(&self) -> String {
        let c = &self.config;
        format!(
            "{} steps of {:.1e} s, {} contact points, wheel {:.3} -> {:.3} m on a {:.2} m rail",
            step_count(c),
            c.simulation.time_step,
            c.contact.points,
            c.start_position(),
            c.start_position() + c.vehicle.speed() * c.simulation.duration,
            c.track_length()
        )
    }

    /// The complete, commented configuration that the folder keeps as `config.toml`.
    pub fn config_toml(&self) -> String {
        commented_toml(&self.config, self.preset.as_deref().unwrap_or("from file"))
    }
}

/// A configuration from a value tree with overrides and side files, not yet validated.
pub fn configure(root: Value, sets: Vec<(String, Value)>, base_dir: &Path) -> Result<Config> {
    configure_traced(root, sets, base_dir).map(|(c, _)| c)
}

/// [`configure`], with where each side file's points came from.
fn configure_traced(
    mut root: Value,
    sets: Vec<(String, Value)>,
    base_dir: &Path,
) -> Result<(Config, Vec<vtrack_io::load::SideFile>)> {
    for (k, v) in sets {
        path::set_in(&mut root, &k, v)?;
    }
    let mut cfg = path::from_value(root)?;
    let traced = vtrack_io::load::read_side_files_traced(&mut cfg, base_dir)?;
    Ok((cfg, traced))
}

/// A finished run: its results and what the measuring zones read.
pub struct Finished {
    pub case: Case,
    pub results: RunResults,
    pub detector: Detector,
    /// The folder written, if any.
    pub out: Option<PathBuf>,
}

impl Finished {
    /// Whether the run reached its end (else a signal stopped it: partial results).
    pub fn completed(&self) -> bool {
        self.results.summary.completed
    }
}

/// Runs `case` into the folder `out`, the time series and pad forces streamed in `format`
/// while the run goes; `stop` ends it early (the results so far are written,
/// `completed = false`). Nothing is written if the run diverges.
pub fn run_into(
    case: &Case,
    out: &Path,
    format: TableFormat,
    stop: Option<Arc<AtomicBool>>,
    progress: OnProgress<'_>,
) -> Result<Finished> {
    // The folder is checked before the run spends its time.
    run_dir::prepare(out)?;
    let cfg = &case.config;
    let options = RunOptions {
        stop,
        label: case.preset.clone(),
        // The results keep a thinned copy for the plots (every row below 100 000).
        record: Record::Thinned,
    };
    let mut stream = TableStream::new(
        out,
        format,
        output_decimation(cfg),
        run_dir::parquet_metadata(case.preset.as_deref()),
    );
    let mut watch = RunWatch {
        on: progress,
        steps: step_count(cfg),
        duration_s: cfg.simulation.duration,
    };
    let mut detector = Detector::new(detector::zones_of(cfg.config()));
    let outcome = vtrack_core::simulate(
        cfg,
        &options,
        &mut (&mut watch, (&mut detector, &mut stream)),
    );
    if let Some(e) = stream.error() {
        // The tables could not be written (disk full, folder removed): the run was stopped.
        return Err(Error::usage(e.to_string()));
    }
    let results = outcome.map_err(|e| {
        let mut err = Error::from(e);
        err.reason = format!("{}\nno output was written to {}", err.reason, out.display());
        err
    })?;
    let mut fin = Finished {
        case: case.clone(),
        results,
        detector,
        out: Some(out.to_path_buf()),
    };
    write_folder(&fin, out, format, Some(stream))?;
    fin.out = Some(out.to_path_buf());
    Ok(fin)
}

/// Runs `case` in memory (`record`: every row, a thinned copy or the summary only), with
/// `watch` beside the measuring zones (Python's Ctrl-C check).
pub fn simulate(
    case: &Case,
    record: Record,
    stop: Option<Arc<AtomicBool>>,
    watch: &mut dyn Observer,
) -> Result<Finished> {
    let options = RunOptions {
        stop,
        label: case.preset.clone(),
        record,
    };
    let mut detector = Detector::new(detector::zones_of(case.config.config()));
    let results = vtrack_core::simulate(&case.config, &options, &mut (watch, &mut detector))?;
    Ok(Finished {
        case: case.clone(),
        results,
        detector,
        out: None,
    })
}

/// Writes a run kept in memory into `out` as [`run_into`] does (the same files); returns the
/// names written.
pub fn save(fin: &Finished, out: &Path, format: TableFormat) -> Result<Vec<String>> {
    write_folder(fin, out, format, None)
}

/// The folder of a finished run: plots and report, detector readings, rail profile, tables
/// (streamed and committed now, or written from memory), the summary last.
fn write_folder(
    fin: &Finished,
    out: &Path,
    format: TableFormat,
    stream: Option<TableStream>,
) -> Result<Vec<String>> {
    let toml = fin.case.config_toml();
    let cfg = &fin.case.config;
    run_dir::begin(out)?;
    let mut names = report::draw(out, &fin.results, &toml)?;
    if !fin.detector.zones.is_empty() {
        run_dir::write_atomic(
            out,
            "wayside.csv",
            detector::readings_csv(&fin.detector).as_bytes(),
        )?;
        let n = vec!["wayside.csv".to_string()];
        run_dir::record(out, &n)?;
        names.extend(n);
    }
    if profile::has_profile(cfg) {
        // Recorded before written: a rerun removes them whatever happens in between.
        let n: Vec<String> = profile::FILES.iter().map(|s| s.to_string()).collect();
        run_dir::record(out, &n)?;
        profile::write(out, cfg)?;
        names.extend(n);
    }
    let written = match stream {
        Some(stream) => {
            run_dir::record(out, &stream.names())?;
            names.extend(stream.names());
            stream.commit()?;
            run_dir::write_results_streamed(out, &fin.results, &toml, format)?
        }
        None => run_dir::write_results(out, &fin.results, &toml, format)?,
    };
    for n in written {
        if !names.contains(&n) {
            names.push(n);
        }
    }
    Ok(names)
}

/// The summary table of a run (the named quantities of `Summary::metrics()`), and what the
/// measuring zones read with whether the largest impact struck inside one.
impl fmt::Display for Finished {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let shown = self
            .out
            .as_ref()
            .map_or("in memory".to_string(), |o| o.display().to_string());
        writeln!(f, "vtrack results ({shown})")?;
        for m in self.results.summary.metrics() {
            writeln!(f, "  {:<46} {:>14}", m.label, m.shown_with_unit())?;
        }
        if !self.detector.zones.is_empty() {
            f.write_str(&detector_text(&self.detector, &self.results))?;
        }
        Ok(())
    }
}

fn detector_text(d: &Detector, r: &RunResults) -> String {
    let mut s = format!("wayside detector ({} zones, wayside.csv):\n", d.zones.len());
    let n = d.wheels();
    for (k, z) in d.zones.iter().enumerate() {
        let what = match *z {
            Zone::Shear { x0, x1 } => format!("shear {x0:.3}–{x1:.3} m"),
            Zone::Sleeper { index } => format!("seat of sleeper {index}"),
        };
        for w in 0..n {
            let rd = d.reading(k, w);
            let who = if n > 1 {
                format!(" {:<8}", detector::wheel_name(w, n))
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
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
        let _ = match hit {
            Some(k) => writeln!(
                s,
                "  the largest impact ({:.1} kN at x = {:.3} m) struck inside zone {k}",
                big.peak_contact_force_n * 1e-3,
                big.x_m
            ),
            None => writeln!(
                s,
                "  the largest impact ({:.1} kN at x = {:.3} m) struck outside every shear zone: a detector with these zones does not see it",
                big.peak_contact_force_n * 1e-3,
                big.x_m
            ),
        };
    }
    s
}

/// What `vtrack plot` redrew.
pub struct Redrawn {
    pub dir: PathBuf,
    /// Files written (a run: plots and report; a sweep: its plots and report).
    pub files: Vec<String>,
    pub sweep: bool,
}

impl fmt::Display for Redrawn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.sweep {
            writeln!(
                f,
                "vtrack: redrew {} sweep plots and report.html in {}",
                self.files.len() / 2,
                self.dir.display()
            )
        } else {
            writeln!(
                f,
                "vtrack: redrew {} files in {}",
                self.files.len(),
                self.dir.display()
            )
        }
    }
}

/// Redraws the plots and report of a finished run (or sweep) folder from its files, without
/// rerunning it (byte for byte what the run drew).
pub fn redraw(dir: &Path) -> Result<Redrawn> {
    if dir.join("sweep.toml").exists() {
        let files = crate::sweep::draw(dir)?;
        return Ok(Redrawn {
            dir: dir.to_path_buf(),
            files,
            sweep: true,
        });
    }
    let (r, config) = run_dir::read_run(dir)?;
    let files = report::draw(dir, &r, &config)?;
    Ok(Redrawn {
        dir: dir.to_path_buf(),
        files,
        sweep: false,
    })
}
