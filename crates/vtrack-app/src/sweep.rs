//! Parametric studies into a folder (`vtrack sweep`, `vtrack.sweep`): a sweep file or a
//! built-in definition, its cases on worker threads through the sweep engine
//! (`vtrack_sweep::run`: lockstep batches, atomic commits, resume after any stop), the cases
//! table, and the plots and report; shards joined by [`merge`].

use crate::error::{Error, Result};
use crate::progress::{OnProgress, Progress};
use crate::report;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use vtrack_sweep::definition::{self, Definition};
use vtrack_sweep::Sweep;

pub use report::sweep::draw;

/// The built-in sweeps: (name, description).
pub fn presets() -> Vec<(&'static str, &'static str)> {
    definition::PRESETS.iter().map(|p| (p.0, p.1)).collect()
}

/// A built-in sweep's definition.
pub fn preset(name: &str) -> Result<Definition> {
    definition::preset(name).ok_or_else(|| {
        let names: Vec<&str> = definition::PRESETS.iter().map(|p| p.0).collect();
        Error::usage(format!(
            "unknown sweep preset '{name}'; available: {}",
            names.join(", ")
        ))
    })
}

/// The definition from a file or a preset, and the folder its `config` is relative to.
pub fn definition(file: Option<&Path>, preset_name: Option<&str>) -> Result<(Definition, PathBuf)> {
    match (file, preset_name) {
        (Some(_), Some(_)) => Err(Error::usage(
            "give either a SWEEP file or --preset, not both",
        )),
        (Some(f), None) => {
            let text = std::fs::read_to_string(f).map_err(|e| Error::read(f, e))?;
            let d = Definition::from_toml(&text, &f.display().to_string()).map_err(Error::usage)?;
            Ok((d, f.parent().map(Path::to_path_buf).unwrap_or_default()))
        }
        (None, Some(p)) => Ok((preset(p)?, PathBuf::from("."))),
        (None, None) => Err(Error::usage(
            "give a SWEEP file or --preset (vtrack sweep --list shows the presets)",
        )),
    }
}

/// A definition given as a value tree (Python's dict, `axis` a list of dicts).
pub fn definition_from_tree(v: serde_value::Value) -> Result<Definition> {
    use serde::Deserialize;
    Definition::deserialize(serde_value::ValueDeserializer::<
        serde_value::DeserializerError,
    >::new(v))
    .map_err(|e| Error::usage(format!("sweep definition: {e}")))
}

/// A definition given as TOML text (Python) whose `config` is relative to `base_dir`.
pub fn from_toml(text: &str, base_dir: &Path) -> Result<Sweep> {
    let d = Definition::from_toml(text, "sweep").map_err(Error::usage)?;
    Ok(Sweep::load(d, base_dir)?)
}

/// The sweep of a file or a preset: base case loaded and validated, every case prepared.
pub fn load(file: Option<&Path>, preset_name: Option<&str>) -> Result<Sweep> {
    let (d, dir) = definition(file, preset_name)?;
    Ok(Sweep::load(d, &dir)?)
}

/// `K/N` with 1 ≤ K ≤ N.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::usage(format!(
            "--shard {s}: expected K/N with 1 <= K <= N, e.g. 2/4"
        ))
    };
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

/// How to run a sweep.
#[derive(Clone, Debug)]
pub struct Options {
    /// Worker threads.
    pub jobs: usize,
    /// Cases a worker steps together (1: one at a time; the same results).
    pub lockstep: usize,
    /// Only part K of N.
    pub shard: Option<(usize, usize)>,
    /// Only these case indices (a batch of a distributed sweep).
    pub indices: Option<Vec<usize>>,
    /// Assemble cases.csv/parquet and draw the plots at the end.
    pub write_tables: bool,
    /// Raised to stop after the running cases.
    pub stop: Arc<AtomicBool>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            lockstep: vtrack_core::lockstep::LANES,
            shard: None,
            indices: None,
            write_tables: true,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }
}

impl Options {
    /// Checks the options (before anything is read or run).
    pub fn check(&self) -> Result<()> {
        if self.lockstep == 0 {
            return Err(Error::option("lockstep", 0, "1 or more")
                .because("cases a worker steps together; 1 = one at a time")
                .with_kind(crate::Kind::Usage)
                .as_typed());
        }
        Ok(())
    }
}

/// The folder a sweep writes by default: `vtrack-sweep`, or `vtrack-sweep-K-of-N`.
pub fn default_out(shard: Option<(usize, usize)>) -> PathBuf {
    match shard {
        Some((k, n)) => PathBuf::from(format!("vtrack-sweep-{k}-of-{n}")),
        None => PathBuf::from("vtrack-sweep"),
    }
}

/// What a sweep did.
pub struct Report {
    pub out: PathBuf,
    pub status: vtrack_sweep::Status,
    /// Stopped before the end: the same call goes on.
    pub stopped: bool,
    /// The plot files drawn.
    pub plots: Vec<String>,
    pub notes: Vec<String>,
    /// Files in `cases/` that were not committed cases (those cases ran again).
    pub warnings: Vec<String>,
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.status;
        writeln!(
            f,
            "vtrack sweep: {} cases ({} run now, {} resumed, {} failed) in {:.1} s; {}",
            s.total,
            s.done,
            s.resumed,
            s.failed,
            s.elapsed.as_secs_f64(),
            if self.stopped {
                "stopped before the end: run the same command again to go on"
            } else {
                "complete"
            }
        )?;
        writeln!(
            f,
            "  cases.csv, cases.parquet, {} plots and report.html in {}",
            self.plots.len() / 2,
            self.out.display()
        )?;
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        for w in &self.warnings {
            writeln!(f, "  warning: {w}")?;
        }
        Ok(())
    }
}

/// Runs the sweep into `out` (resuming what is committed there) and draws its plots and
/// report.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    options: &Options,
    progress: OnProgress<'_>,
) -> Result<Report> {
    options.check()?;
    let engine = vtrack_sweep::Options {
        jobs: options.jobs.max(1),
        lockstep: options.lockstep,
        shard: options.shard,
        indices: options.indices.clone(),
        write_tables: options.write_tables,
        stop: options.stop.clone(),
    };
    let outcome = vtrack_sweep::run(sweep, out, &engine, &|s| progress(&Progress::Cases(s)))
        .map_err(Error::usage)?;
    progress(&Progress::Done);
    let plots = if options.write_tables {
        draw(out)?
    } else {
        Vec::new()
    };
    Ok(Report {
        out: out.to_path_buf(),
        status: outcome.status,
        stopped: outcome.stopped,
        plots,
        notes: sweep.definition.notes.clone(),
        warnings: outcome.warnings,
    })
}

/// What a merge did.
pub struct Merged {
    pub merged: vtrack_sweep::exec::Merged,
    pub parts: usize,
    pub out: PathBuf,
}

impl fmt::Display for Merged {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = &self.merged;
        writeln!(
            f,
            "vtrack sweep merge: {} of {} planned cases from {} folders into {}",
            m.found,
            m.planned,
            self.parts,
            self.out.display()
        )?;
        if !m.missing.is_empty() {
            let list: Vec<String> = m.missing.iter().take(20).map(|i| i.to_string()).collect();
            writeln!(
                f,
                "  missing {} (allowed by --allow-missing): cases {}{}",
                m.missing.len(),
                list.join(", "),
                if m.missing.len() > 20 { ", …" } else { "" }
            )?;
        }
        Ok(())
    }
}

/// Joins the folders of a sharded sweep into `out` (its table, plots and report): every part
/// read before anything is written; an incomplete set refused unless `allow_missing`.
pub fn merge(dirs: &[PathBuf], out: &Path, allow_missing: bool) -> Result<Merged> {
    let first = dirs
        .first()
        .ok_or_else(|| Error::usage("sweep merge needs the folders of the parts"))?;
    let def_path = first.join("sweep.toml");
    let text = std::fs::read_to_string(&def_path).map_err(|e| Error::read(&def_path, e))?;
    for d in &dirs[1..] {
        if std::fs::read_to_string(d.join("sweep.toml"))
            .ok()
            .as_deref()
            != Some(text.as_str())
        {
            return Err(Error::usage(format!(
                "{} is not a part of the same sweep as {}",
                d.display(),
                first.display()
            )));
        }
    }
    let d = Definition::from_toml(&text, "sweep.toml").map_err(Error::usage)?;
    let s = Sweep::load(d, first)?;
    let merged = vtrack_sweep::merge(&s, dirs, out, allow_missing).map_err(Error::invalid)?;
    draw(out)?;
    Ok(Merged {
        merged,
        parts: dirs.len(),
        out: out.to_path_buf(),
    })
}
