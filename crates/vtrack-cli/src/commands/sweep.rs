//! `vtrack sweep [FILE | --preset NAME]`, `vtrack sweep --list`, `vtrack sweep merge`.

use crate::progress::Bar;
use std::path::PathBuf;
use vtrack_app::sweep::{self, Options};
use vtrack_app::Result;

#[derive(clap::Subcommand)]
pub enum SweepAction {
    /// Join the folders of a sharded sweep into one table.
    Merge {
        /// Folders of the parts (two or more).
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Folder of the joined sweep.
        #[arg(long, default_value = "vtrack-sweep")]
        out: PathBuf,
        /// Merge an incomplete set (shards or cases missing), saying what is missing.
        #[arg(long = "allow-missing")]
        allow_missing: bool,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Sweep {
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// Sweep definition (TOML; see `vtrack sweep --list` for the built-in ones).
    pub file: Option<PathBuf>,
    /// Built-in sweep to run.
    #[arg(long)]
    pub preset: Option<String>,
    /// List the built-in sweeps.
    #[arg(long)]
    pub list: bool,
    /// Output folder (default: vtrack-sweep, or vtrack-sweep-K-of-N for a shard).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Cases a worker steps together (default 4; 1: one at a time). Cases on one track and
    /// time step share each step's banded sweep; the results are the same to the bit.
    #[arg(long, value_name = "N")]
    pub lockstep: Option<usize>,
    /// Run only part K of N (e.g. 2/4) into its own folder; join with `vtrack sweep merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
}

/// Runs the command; Ok(false) when a signal stopped the sweep (run it again to go on).
pub fn run(a: &Sweep) -> Result<bool> {
    if a.list {
        for (name, description) in sweep::presets() {
            outln!("{name:<20} {description}");
        }
        return Ok(true);
    }
    let defaults = Options::default();
    let options = Options {
        jobs: a.jobs.unwrap_or(defaults.jobs),
        lockstep: a.lockstep.unwrap_or(defaults.lockstep),
        stop: crate::stop_flag(),
        ..defaults
    };
    options.check()?;
    if let Some(SweepAction::Merge {
        dirs,
        out,
        allow_missing,
    }) = &a.action
    {
        out!("{}", sweep::merge(dirs, out, *allow_missing)?);
        return Ok(true);
    }
    let shard = a.shard.as_deref().map(sweep::parse_shard).transpose()?;
    let s = sweep::load(a.file.as_deref(), a.preset.as_deref())?;
    for w in s.invalid() {
        errln!("vtrack: invalid {w}");
    }
    let out = a.out.clone().unwrap_or_else(|| sweep::default_out(shard));
    let bar = Bar::new(false);
    let report = sweep::run(&s, &out, &Options { shard, ..options }, &|p| bar.show(p))?;
    out!("{report}");
    Ok(!report.stopped)
}
