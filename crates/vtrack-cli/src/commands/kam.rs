//! `vtrack kam fit | predict | compare`: KAM, the closed-form impact force (MODEL.md §9).

use std::path::PathBuf;
use vtrack_app::kam::{self, FitOptions, PredictOptions};
use vtrack_app::Result;

#[derive(clap::Subcommand)]
pub enum KamAction {
    /// Fit a calibration to a sweep's table (both readings; the better by cross-validation
    /// unless --reading), report it, plot its residuals and write it as TOML.
    Fit {
        /// Folder of a finished impact-mode sweep (cases.csv).
        dir: PathBuf,
        /// A second sweep the fit does not see, to report the held-out error.
        #[arg(long)]
        holdout: Option<PathBuf>,
        /// A sweep of worn (shallow) flats: fits the depth correction on top (else worn flats
        /// are scaled by S.3.3's Δ/Δ_F).
        #[arg(long)]
        worn: Option<PathBuf>,
        /// r1, r3 or best (lower cross-validated mean error).
        #[arg(long, default_value = "best")]
        reading: String,
        /// Folds of the cross-validation.
        #[arg(long, default_value_t = 5)]
        folds: usize,
        /// The calibration file to write; its plots go to `STEM-plots/` beside it.
        #[arg(long, default_value = "kam.toml")]
        out: PathBuf,
    },
    /// Peak impact force and its curve for one case, or a CSV batch of cases.
    Predict(Predict),
    /// Overlay the KAM curve on each impact of a finished run.
    Compare {
        /// Output folder of a finished run.
        dir: PathBuf,
        /// Calibration file (default: the shipped one).
        #[arg(long)]
        calibration: Option<PathBuf>,
        /// Folder for the plots and kam_compare.csv (default: RUN_DIR/kam).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(clap::Args)]
pub struct Predict {
    #[arg(long = "speed-kmh")]
    speed_kmh: Option<f64>,
    #[arg(long = "flat-length-mm")]
    flat_length_mm: Option<f64>,
    /// Flat depth, mm (default: by --relation from the length).
    #[arg(long = "depth-mm", conflicts_with = "relation")]
    depth_mm: Option<f64>,
    /// chord (new flat), rounded (Zhu, L²/16R) or sagitta (L²/8R).
    #[arg(long, default_value = "chord")]
    relation: String,
    #[arg(long = "radius-m", default_value_t = 0.495)]
    radius_m: f64,
    #[arg(long = "load-kn", default_value_t = 100.0)]
    load_kn: f64,
    /// Deviation angle of the deflected rail, rad.
    #[arg(long = "psi-rad", default_value_t = 0.0)]
    psi_rad: f64,
    /// Work ratio of the zones (R1 only; default: the calibration's).
    #[arg(long)]
    lambda: Option<f64>,
    /// Calibration file (default: the shipped one).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// kam, hertz-drop, hertz-drop-capped, jenkins-p1, jenkins-p2, or all.
    #[arg(long, default_value = "kam")]
    method: String,
    /// Unsprung mass for Hertz drop and Jenkins, kg (default: the reference m1 + m2).
    #[arg(long = "mass-kg")]
    mass_kg: Option<f64>,
    /// Jenkins' track: stiffness N/m, damping N s/m, mass kg, rail mass kg (default: derived
    /// from the reference track).
    #[arg(
        long = "track",
        value_name = "KT,CT,MT,ME",
        value_delimiter = ',',
        num_args = 4
    )]
    track: Option<Vec<f64>>,
    /// A CSV of cases: speed_kmh, flat_length_mm, radius_m, load_kn [, depth_mm, psi_rad].
    #[arg(long)]
    input: Option<PathBuf>,
    /// Predict outside the calibrated domain (with a warning) instead of refusing.
    #[arg(long)]
    extrapolate: bool,
    /// Folder for curve.csv and its plot (one case) or predictions.csv (batch).
    #[arg(long, default_value = "kam-predict")]
    out: PathBuf,
}

pub fn run(action: KamAction) -> Result<()> {
    let report = match action {
        KamAction::Fit {
            dir,
            holdout,
            worn,
            reading,
            folds,
            out,
        } => kam::fit(&FitOptions {
            dir,
            holdout,
            worn,
            reading,
            folds,
            out,
        })?,
        KamAction::Predict(p) => kam::predict(&PredictOptions {
            speed_kmh: p.speed_kmh,
            flat_length_mm: p.flat_length_mm,
            depth_mm: p.depth_mm,
            relation: p.relation,
            radius_m: p.radius_m,
            load_kn: p.load_kn,
            psi_rad: p.psi_rad,
            lambda: p.lambda,
            calibration: p.calibration,
            method: p.method,
            mass_kg: p.mass_kg,
            track: p.track,
            input: p.input,
            extrapolate: p.extrapolate,
            out: p.out,
        })?,
        KamAction::Compare {
            dir,
            calibration,
            out,
        } => kam::compare(&dir, calibration.as_deref(), out)?,
    };
    out!("{report}");
    Ok(())
}
