//! `vtrack run`, `vtrack config`, `vtrack presets`, `vtrack plot`, `vtrack flat`.

use crate::progress::Bar;
use std::path::PathBuf;
use vtrack_app::run::{self, Case};
use vtrack_app::Result;
use vtrack_io::run_dir::TableFormat;

/// `--format` as clap lists it.
#[derive(Clone, Copy, Default, clap::ValueEnum)]
pub enum FormatArg {
    #[default]
    Csv,
    Parquet,
    Both,
}

impl From<FormatArg> for TableFormat {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Csv => TableFormat::Csv,
            FormatArg::Parquet => TableFormat::Parquet,
            FormatArg::Both => TableFormat::Both,
        }
    }
}

/// Where a configuration comes from: a file or a preset, with overrides.
#[derive(clap::Args, Clone, Default)]
pub struct Configuration {
    /// TOML configuration file (default: the preset).
    pub config: Option<PathBuf>,
    /// Built-in case (default zygiene2015 when no CONFIG is given).
    #[arg(long)]
    pub preset: Option<String>,
    /// Override any configuration key, e.g. --set vehicle.speed_kmh=60 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
}

impl Configuration {
    pub fn case(&self) -> Result<Case> {
        Case::load(self.config.as_deref(), self.preset.as_deref(), &self.sets)
    }
}

#[derive(clap::Args, Clone, Default)]
pub struct Run {
    #[command(flatten)]
    pub configuration: Configuration,
    /// Output folder.
    #[arg(long, default_value = "vtrack-out")]
    pub out: PathBuf,
    /// No progress bar and no table (errors only).
    #[arg(long, short)]
    pub quiet: bool,
    /// File format of the time series and pad forces.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: FormatArg,
}

/// Runs a case into its folder; Ok(false) when a signal stopped it (partial results).
pub fn run(a: &Run) -> Result<bool> {
    let case = a.configuration.case()?;
    for w in case.warnings() {
        errln!("vtrack: warning: {w}");
    }
    if !a.quiet {
        errln!("vtrack: {}", case.plan());
    }
    let bar = Bar::new(a.quiet);
    let fin = run::run_into(
        &case,
        &a.out,
        a.format.into(),
        Some(crate::stop_flag()),
        &|p| bar.show(p),
    )?;
    if !a.quiet {
        out!("{fin}");
    }
    if !fin.completed() {
        errln!(
            "vtrack: interrupted at t = {:.5} s; partial results in {}",
            fin.results.summary.duration_s,
            a.out.display()
        );
    }
    Ok(fin.completed())
}

/// `vtrack config`: the complete, commented configuration of a preset.
pub fn config(preset: &str, sets: &[String]) -> Result<()> {
    let case = Case::load(None, Some(preset), sets)?;
    out!("{}", vtrack_io::load::commented_toml(&case.config, preset));
    Ok(())
}

/// `vtrack presets`.
pub fn presets() {
    for p in vtrack_core::presets::PRESETS {
        outln!("{:<20} {}", p.name, p.description);
    }
}

/// `vtrack plot DIR`.
pub fn plot(dir: &std::path::Path) -> Result<()> {
    out!("{}", run::redraw(dir)?);
    Ok(())
}

/// `vtrack flat`.
pub fn flat(length_mm: f64, radius_m: f64, depth_mm: Option<f64>) -> Result<()> {
    out!(
        "{}",
        vtrack_app::flat::FlatTable::new(length_mm, radius_m, depth_mm)?
    );
    Ok(())
}
