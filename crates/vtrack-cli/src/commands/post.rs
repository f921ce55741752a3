//! `vtrack spectrum DIR` and `vtrack compare DIR...`: working with finished runs.

use std::path::{Path, PathBuf};
use vtrack_app::post::{compare, spectrum};
use vtrack_app::Result;
use vtrack_core::spectrum::Window;

/// A data window, as chosen on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum WindowChoice {
    Hann,
    Rectangular,
}

/// What to analyse (the options of `vtrack spectrum`).
#[derive(Clone, Debug, clap::Args)]
pub struct Request {
    /// A time-series column (contact_force_n, a1_m_s2, rail_deflection_m, ...) or a
    /// sleeper's pad force sleeper_J_n.
    #[arg(long, default_value = "contact_force_n")]
    pub channel: String,
    /// Start of the time window, s (default: the start of the run).
    #[arg(long = "from-s")]
    pub from_s: Option<f64>,
    /// End of the time window, s (default: the end of the run).
    #[arg(long = "to-s")]
    pub to_s: Option<f64>,
    /// Data window.
    #[arg(long, value_enum, default_value = "hann")]
    pub window: WindowChoice,
    /// Welch PSD with segments of this length, s, overlapping by half (instead of the
    /// amplitude spectrum in the table and plot).
    #[arg(long = "welch-segment-s")]
    pub welch_segment_s: Option<f64>,
    /// Highest frequency plotted and searched for peaks, Hz.
    #[arg(long = "max-hz", default_value_t = 3000.0)]
    pub max_hz: f64,
    /// Number of peaks printed.
    #[arg(long, default_value_t = 5)]
    pub peaks: usize,
    /// Smallest distance between two listed peaks, octaves (0: every local maximum; the
    /// default, a third of an octave, lists one line per resonance).
    #[arg(long = "peak-separation-octaves", default_value_t = 1.0 / 3.0)]
    pub peak_separation_octaves: f64,
}

/// `vtrack spectrum DIR`.
pub fn spectrum(dir: &Path, q: &Request) -> Result<()> {
    let request = spectrum::Request {
        channel: q.channel.clone(),
        from_s: q.from_s,
        to_s: q.to_s,
        window: match q.window {
            WindowChoice::Hann => Window::Hann,
            WindowChoice::Rectangular => Window::Rectangular,
        },
        welch_segment_s: q.welch_segment_s,
        max_hz: q.max_hz,
        peaks: q.peaks,
        peak_separation_octaves: q.peak_separation_octaves,
    };
    out!("{}", spectrum::run(dir, &request)?);
    Ok(())
}

/// `vtrack compare DIR...`.
pub fn compare(dirs: &[PathBuf], labels: Option<&str>, out: &Path) -> Result<()> {
    out!("{}", compare::run(dirs, labels, out)?);
    Ok(())
}
