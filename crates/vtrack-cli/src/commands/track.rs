//! `vtrack receptance` and `vtrack modes`: the track at rest.

use super::run::Configuration;
use std::path::PathBuf;
use vtrack_app::track::{self, ModesOptions, ReceptanceOptions};
use vtrack_app::Result;

#[derive(clap::Args)]
pub struct Receptance {
    #[command(flatten)]
    configuration: Configuration,
    /// Force position on the rail, m (default: above the sleeper nearest the middle and at
    /// the mid-span after it, each its own point receptance).
    #[arg(long)]
    at: Option<f64>,
    /// Further response positions for transfer receptances, m (repeatable; with --at).
    #[arg(long)]
    response: Vec<f64>,
    #[arg(long = "from-hz", default_value_t = 10.0)]
    from_hz: f64,
    #[arg(long = "to-hz", default_value_t = 3000.0)]
    to_hz: f64,
    /// Frequencies, log-spaced (default 600).
    #[arg(long)]
    points: Option<usize>,
    /// A linear frequency step instead, Hz.
    #[arg(long = "step-hz")]
    step_hz: Option<f64>,
    /// Also the track decay rate in third-octave bands (force at mid-span).
    #[arg(long)]
    decay: bool,
    /// A lower limit curve for the decay rate (CSV `band_hz,limit_db_per_m`, e.g. the ISO
    /// 3095 / TSI Noise values, whose figures are the standard's): drawn, and the bands below
    /// it listed.
    #[arg(long = "decay-limit")]
    decay_limit: Option<PathBuf>,
    /// Also a hammer blow in the time domain at the first force position, its FRF checked
    /// against the receptance.
    #[arg(long)]
    hammer: bool,
    /// The vehicle standing (round wheels) with its wheel over each force position, on the
    /// contact's Hertz tangent stiffness: the coupled wheel–track receptance.
    #[arg(long = "with-vehicle")]
    with_vehicle: bool,
    /// Output folder.
    #[arg(long, default_value = "vtrack-receptance")]
    out: PathBuf,
}

#[derive(clap::Args)]
pub struct Modes {
    #[command(flatten)]
    configuration: Configuration,
    /// Modes to find, lowest first.
    #[arg(long, default_value_t = 12)]
    count: usize,
    /// The coupled vehicle–track at the static point: the vehicle standing (round wheels)
    /// at its start position, each wheel on the contact's Hertz tangent stiffness.
    #[arg(long = "with-vehicle")]
    with_vehicle: bool,
    /// Output folder.
    #[arg(long, default_value = "vtrack-modes")]
    out: PathBuf,
}

pub fn receptance(a: Receptance) -> Result<()> {
    let case = a.configuration.case()?;
    let o = ReceptanceOptions {
        at: a.at,
        response: a.response,
        from_hz: a.from_hz,
        to_hz: a.to_hz,
        points: a.points,
        step_hz: a.step_hz,
        decay: a.decay,
        decay_limit: a.decay_limit,
        hammer: a.hammer,
        with_vehicle: a.with_vehicle,
        out: a.out,
        stop: crate::stop_flag(),
    };
    out!("{}", track::receptance(&o, &case)?);
    Ok(())
}

pub fn modes(a: Modes) -> Result<()> {
    let case = a.configuration.case()?;
    let o = ModesOptions {
        count: a.count,
        with_vehicle: a.with_vehicle,
        out: a.out,
    };
    out!("{}", track::modes(&o, &case)?);
    Ok(())
}
