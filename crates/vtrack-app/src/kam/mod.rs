//! `vtrack kam fit | predict | compare`: the closed-form impact force (MODEL.md §9) from the
//! shell: calibrations fitted on sweep tables, predictions with their validity range, and the
//! KAM curve over a full-model run's force history.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use vtrack_impact::Calibration;

/// `kam fit`: what to fit.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// Folder of a finished impact-mode sweep (cases.csv).
    pub dir: PathBuf,
    /// A second sweep the fit does not see, to report the held-out error.
    pub holdout: Option<PathBuf>,
    /// A sweep of worn (shallow) flats: fits the depth correction on top (else worn flats
    /// are scaled by S.3.3's Δ/Δ_F).
    pub worn: Option<PathBuf>,
    /// r1, r3 or best (lower cross-validated mean error).
    pub reading: String,
    /// Folds of the cross-validation.
    pub folds: usize,
    /// The calibration file to write; its plots go to `STEM-plots/` beside it.
    pub out: PathBuf,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            dir: PathBuf::new(),
            holdout: None,
            worn: None,
            reading: "best".into(),
            folds: 5,
            out: PathBuf::from("kam.toml"),
        }
    }
}

/// `kam predict`: one case (speed, length, ...) or a CSV batch (`input`).
#[derive(Clone, Debug)]
pub struct PredictOptions {
    pub speed_kmh: Option<f64>,
    pub flat_length_mm: Option<f64>,
    /// Flat depth, mm (default: by `relation` from the length).
    pub depth_mm: Option<f64>,
    /// chord (new flat), rounded (Zhu, L²/16R) or sagitta (L²/8R).
    pub relation: String,
    pub radius_m: f64,
    pub load_kn: f64,
    /// Deviation angle of the deflected rail, rad.
    pub psi_rad: f64,
    /// Work ratio of the zones (R1 only; default: the calibration's).
    pub lambda: Option<f64>,
    /// Calibration file (default: the shipped one).
    pub calibration: Option<PathBuf>,
    /// kam, hertz-drop, hertz-drop-capped, jenkins-p1, jenkins-p2, or all.
    pub method: String,
    /// Unsprung mass for Hertz drop and Jenkins, kg (default: the reference m1 + m2).
    pub mass_kg: Option<f64>,
    /// Jenkins' track: stiffness N/m, damping N s/m, mass kg, rail mass kg (default: derived
    /// from the reference track).
    pub track: Option<Vec<f64>>,
    /// A CSV of cases: speed_kmh, flat_length_mm, radius_m, load_kn [, depth_mm, psi_rad].
    pub input: Option<PathBuf>,
    /// Predict outside the calibrated domain (with a warning) instead of refusing.
    pub extrapolate: bool,
    /// Folder for curve.csv and its plot (one case) or predictions.csv (batch).
    pub out: PathBuf,
}

impl Default for PredictOptions {
    fn default() -> Self {
        PredictOptions {
            speed_kmh: None,
            flat_length_mm: None,
            depth_mm: None,
            relation: "chord".into(),
            radius_m: 0.495,
            load_kn: 100.0,
            psi_rad: 0.0,
            lambda: None,
            calibration: None,
            method: "kam".into(),
            mass_kg: None,
            track: None,
            input: None,
            extrapolate: false,
            out: PathBuf::from("kam-predict"),
        }
    }
}

/// What a `kam` workflow did: its printed report and the files it wrote.
#[derive(Clone, Debug)]
pub struct Report {
    pub text: String,
    pub files: Vec<PathBuf>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

mod compare;
mod fit;
mod predict;

pub use compare::compare;
pub use fit::fit;
pub use predict::{impact_case, kam_cases, predict, CaseArgs, KamRow, KAM_COLUMNS};

/// A calibration file written by `kam fit`, or the shipped one.
pub fn load_calibration(path: Option<&Path>) -> Result<Calibration> {
    match path {
        None => Ok(Calibration::reference()),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| Error::read(p, e))?;
            Calibration::from_toml(&text)
                .map_err(|e| Error::invalid(format!("{}: {e}", p.display())))
        }
    }
}
