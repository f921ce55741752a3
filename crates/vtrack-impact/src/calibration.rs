//! A KAM calibration: the fitted parameters, the domain they were fitted on, and how well
//! they reproduce the full model (MODEL.md §9). Two readings:
//! - **R1**: [`R1`]'s effective (k, n, μ, cap exponent p) fitted by least squares to the
//!   logarithm of the full model's F_max (peak minus static contact force); λ from the median
//!   unloading exponent n2 of the per-impact curve fits ((n+1)/(n2+1)), κ_L from the median
//!   L0/L_F (k rescaled so that F_max is unchanged by λ, which it cannot see);
//! - **R3**: every impact's own curve (see [`crate::shape`]), then a regression of ln F_max,
//!   ξ_C, ln(1 + n1), ln(1 + n2) and ln(L0/L_F) on logarithms of V, L_F, R_W and P0.
//!
//! Both apply the depth scaling Δ/Δ_F of S.3.3 on top. Ψ enters R1 through its formula; the
//! calibration sweeps have Ψ = 0 by construction (their Ψ is what the full model's rail does,
//! absorbed into the effective parameters), so Ψ is the seed's, not a fitted, dependence.

use crate::fit::{self, Fit};
use crate::kam::{KamCurve, R1};
use crate::ImpactInput;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The calibration that ships with vtrack (reference track; see its `source`).
pub const REFERENCE_TOML: &str = include_str!("../calibration/reference.toml");

/// Which reading of KAM a calibration uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reading {
    R1,
    R3,
}

/// A regression of one curve parameter on [`features`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Regression {
    pub coefficients: Vec<f64>,
    pub std_errors: Vec<f64>,
}

impl From<Fit> for Regression {
    fn from(f: Fit) -> Self {
        Self {
            coefficients: f.params,
            std_errors: f.std_errors,
        }
    }
}

impl Regression {
    fn eval(&self, x: &[f64]) -> f64 {
        self.coefficients.iter().zip(x).map(|(a, b)| a * b).sum()
    }
}

/// R3: the regressions of the curve parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct R3 {
    /// ln F_max on the full feature set.
    pub ln_f_max: Regression,
    /// ξ_C, ln(1 + n1), ln(1 + n2), ln(L0/L_F) on the first five features.
    pub xi_c: Regression,
    pub ln_n1: Regression,
    pub ln_n2: Regression,
    pub ln_l0: Regression,
}

/// Names of the R3 features, in order.
pub const FEATURES: [&str; 13] = [
    "1",
    "ln(V/27.78 m/s)",
    "ln(L_F/0.1 m)",
    "ln(R_W/0.5 m)",
    "ln(P0/100 kN)",
    "ln(V)^2",
    "ln(V) ln(L_F)",
    "ln(V) ln(P0)",
    "phi = ln(1 + (2a/L_F)^2), a the static Hertz half-length (steel)",
    "phi ln(V)",
    "ln(L_F)^2",
    "ln(L_F) ln(P0)",
    "ln(P0)^2",
];

/// Names of the depth-correction terms (each vanishes for a new flat, Δ = Δ_F).
pub const DEPTH_FEATURES: [&str; 8] = [
    "q = ln(D/D_F)",
    "q ln(V)",
    "q ln(L_F)",
    "q ln(P0)",
    "q^2",
    "q ln(V)^2",
    "q ln(R_W)",
    "q phi",
];

/// The depth-correction terms of a case (logarithms as in [`features`]).
pub fn depth_features(c: &ImpactInput) -> [f64; 8] {
    depth_terms(&features(c), c)
}

fn depth_terms(x: &[f64; 13], c: &ImpactInput) -> [f64; 8] {
    let q = c.depth_ratio().ln();
    let (v, l, r, p, phi) = (x[1], x[2], x[3], x[4], x[8]);
    [q, q * v, q * l, q * p, q * q, q * v * v, q * r, q * phi]
}

/// The same case with a new flat's depth (Δ = Δ_F).
pub fn as_new_flat(c: &ImpactInput) -> ImpactInput {
    ImpactInput {
        flat_depth: crate::chord_depth(c.flat_length, c.wheel_radius),
        ..*c
    }
}

/// Number of features of the shape regressions.
const SHAPE_FEATURES: usize = 5;

/// The R3 features of a case (logarithms about the reference case for conditioning; φ is
/// the contact-patch term of [`crate::kam::PatchFilter`] with c = 2, q = 2).
pub fn features(c: &ImpactInput) -> [f64; 13] {
    let (lv, ll, lr, lp) = (
        c.speed.ln(),
        c.flat_length.ln(),
        c.wheel_radius.ln(),
        c.static_load.ln(),
    );
    let v = lv - 27.78f64.ln();
    let l = ll - 0.1f64.ln();
    let r = lr - 0.5f64.ln();
    let p = lp - 1e5f64.ln();
    // (2a/L)² = 4 R δ0 / L², δ0 = (P0/C_H)^(2/3), C_H = (4/3) E* √R: from the logarithms
    // already taken (the same as PatchFilter::half_length, tested).
    let ln_ch = (4.0 / 3.0 * crate::kam::STEEL_CONTACT_MODULUS).ln() + 0.5 * lr;
    let phi = (4f64.ln() + lr + 2.0 / 3.0 * (lp - ln_ch) - 2.0 * ll)
        .exp()
        .ln_1p();
    [
        1.0,
        v,
        l,
        r,
        p,
        v * v,
        v * l,
        v * p,
        phi,
        phi * v,
        l * l,
        l * p,
        p * p,
    ]
}

/// The inputs the calibration saw, with a closed range each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub speed_kmh: [f64; 2],
    pub flat_length_mm: [f64; 2],
    pub wheel_radius_m: [f64; 2],
    pub static_load_kn: [f64; 2],
    /// |Ψ| the formula is trusted for, rad (the seed's dependence, not fitted).
    pub psi_rad: [f64; 2],
    /// Δ/Δ_F: depth against the chord depth of the same length (1 = a new flat).
    #[serde(default = "full_depth")]
    pub depth_fraction: [f64; 2],
}

fn full_depth() -> [f64; 2] {
    [1.0, 1.0]
}

impl Domain {
    /// The inputs of a case outside the domain, each named with its value and range.
    pub fn violations(&self, c: &ImpactInput) -> Vec<String> {
        let mut out = Vec::new();
        let mut check = |name: &str, x: f64, r: [f64; 2], unit: &str| {
            // A relative slack of 1e-9 keeps the domain's own corners inside.
            let tol = 1e-9 * r[1].abs().max(r[0].abs());
            if !(x >= r[0] - tol && x <= r[1] + tol) {
                out.push(format!(
                    "{name} = {x:.6} {unit} (calibrated {}–{} {unit})",
                    r[0], r[1]
                ));
            }
        };
        check("speed", c.speed * 3.6, self.speed_kmh, "km/h");
        check(
            "flat length",
            c.flat_length * 1e3,
            self.flat_length_mm,
            "mm",
        );
        check("wheel radius", c.wheel_radius, self.wheel_radius_m, "m");
        check(
            "static load",
            c.static_load * 1e-3,
            self.static_load_kn,
            "kN",
        );
        check("psi", c.psi, self.psi_rad, "rad");
        if c.depth_ratio() <= 0.0 {
            out.push("flat depth must be positive".into());
        } else {
            // Within 0.1 % of the range: a chord flat given by its rounded depth is a chord flat.
            let (d, r) = (c.depth_ratio(), self.depth_fraction);
            if d < r[0] - 1e-3 || d > r[1] + 1e-3 {
                out.push(format!(
                    "flat depth = {:.0} % of the chord's (calibrated {:.0}–{:.0} %)",
                    100.0 * d,
                    100.0 * r[0],
                    100.0 * r[1]
                ));
            }
        }
        out
    }

    /// One line naming the validity range.
    pub fn describe(&self) -> String {
        format!(
            "V {}–{} km/h, L_F {}–{} mm, R_W {}–{} m, P0 {}–{} kN, Ψ {}–{} rad, Δ/Δ_F {}–{}",
            self.speed_kmh[0],
            self.speed_kmh[1],
            self.flat_length_mm[0],
            self.flat_length_mm[1],
            self.wheel_radius_m[0],
            self.wheel_radius_m[1],
            self.static_load_kn[0],
            self.static_load_kn[1],
            self.psi_rad[0],
            self.psi_rad[1],
            self.depth_fraction[0],
            self.depth_fraction[1]
        )
    }
}

/// Agreement of a calibration with the full model (F_max relative errors).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quality {
    pub cases: usize,
    pub mean_abs_rel: f64,
    pub rms_rel: f64,
    pub max_rel: f64,
    /// k-fold cross-validation: folds, mean absolute and largest relative error.
    pub cv_folds: usize,
    pub cv_mean_abs_rel: f64,
    pub cv_max_rel: f64,
    /// On a held-out sweep the fit did not see (absent until checked).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout: Option<Holdout>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Holdout {
    pub source: String,
    pub cases: usize,
    pub mean_abs_rel: f64,
    pub max_rel: f64,
}

/// A KAM calibration (written by `vtrack kam fit`, read by `vtrack kam predict`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    pub reading: Reading,
    /// The track and vehicle the full model had.
    pub track: String,
    /// The sweep it was fitted on and the command that regenerates it.
    pub source: String,
    pub domain: Domain,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r1: Option<R1>,
    /// Standard errors of R1's fitted parameters (ln k, n, ln μ, p, ln c, q[, β]).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub r1_std_errors: BTreeMap<String, f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r3: Option<R3>,
    pub quality: Quality,
    /// Correction for worn flats, ln(F/F_new) on [`DEPTH_FEATURES`] (absent: S.3.3's Δ/Δ_F).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<Regression>,
    /// Its agreement with the full model on the worn flats it was fitted on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_quality: Option<Quality>,
    /// The other reading's quality on the same cases (which reading fits better).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub other_reading: Option<Quality>,
}

impl Calibration {
    /// The calibration that ships (reference track R65, 0.5435 m, reference supports).
    pub fn reference() -> Self {
        Self::from_toml(REFERENCE_TOML).expect("the shipped calibration parses (tested)")
    }

    /// A calibration file's text, checked ([`Calibration::check`]).
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let c: Calibration = toml::from_str(text).map_err(|e| e.to_string())?;
        c.check()?;
        Ok(c)
    }

    /// Whether every number a prediction uses is there and finite: the reading's table, each
    /// regression with one coefficient per feature (and as many standard errors, or none),
    /// each domain range finite with lo ≤ hi (lo < hi for speed, length, radius and load), the
    /// quality's errors finite and ≥ 0. The message names the key.
    pub fn check(&self) -> Result<(), String> {
        match self.reading {
            Reading::R1 if self.r1.is_none() => {
                return Err("reading = \"r1\" needs an [r1] table".into())
            }
            Reading::R3 if self.r3.is_none() => {
                return Err("reading = \"r3\" needs an [r3] table".into())
            }
            _ => {}
        }
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("{key} = {v}: must be a finite number"))
            }
        };
        let regression = |key: &str, r: &Regression, n: usize| -> Result<(), String> {
            if r.coefficients.len() != n {
                return Err(format!(
                    "{key}.coefficients: {} numbers, the reading needs {n}",
                    r.coefficients.len()
                ));
            }
            if !(r.std_errors.is_empty() || r.std_errors.len() == n) {
                return Err(format!(
                    "{key}.std_errors: {} numbers, {n} (or none) expected",
                    r.std_errors.len()
                ));
            }
            for (i, v) in r.coefficients.iter().enumerate() {
                finite(&format!("{key}.coefficients[{i}]"), *v)?;
            }
            for (i, v) in r.std_errors.iter().enumerate() {
                finite(&format!("{key}.std_errors[{i}]"), *v)?;
            }
            Ok(())
        };
        if let Some(r3) = &self.r3 {
            regression("r3.ln_f_max", &r3.ln_f_max, FEATURES.len())?;
            for (k, r) in [
                ("r3.xi_c", &r3.xi_c),
                ("r3.ln_n1", &r3.ln_n1),
                ("r3.ln_n2", &r3.ln_n2),
                ("r3.ln_l0", &r3.ln_l0),
            ] {
                regression(k, r, SHAPE_FEATURES)?;
            }
        }
        if let Some(r1) = &self.r1 {
            for (k, v) in [
                ("r1.k", r1.k),
                ("r1.n", r1.n),
                ("r1.mass", r1.mass),
                ("r1.lambda", r1.lambda),
                ("r1.kappa_l", r1.kappa_l),
            ] {
                finite(k, v)?;
                if v <= 0.0 {
                    return Err(format!("{k} = {v}: must be positive"));
                }
            }
            for (k, v) in [("r1.cap", r1.cap), ("r1.depth_exponent", r1.depth_exponent)] {
                if let Some(v) = v {
                    finite(k, v)?;
                }
            }
            if let Some(p) = &r1.patch {
                finite("r1.patch.scale", p.scale)?;
                finite("r1.patch.exponent", p.exponent)?;
                finite("r1.patch.contact_modulus", p.contact_modulus)?;
            }
        }
        for (k, v) in &self.r1_std_errors {
            finite(&format!("r1_std_errors.{k}"), *v)?;
        }
        if let Some(g) = &self.depth {
            regression("depth", g, DEPTH_FEATURES.len())?;
        }
        let d = &self.domain;
        for (k, r, strict) in [
            ("domain.speed_kmh", d.speed_kmh, true),
            ("domain.flat_length_mm", d.flat_length_mm, true),
            ("domain.wheel_radius_m", d.wheel_radius_m, true),
            ("domain.static_load_kn", d.static_load_kn, true),
            ("domain.psi_rad", d.psi_rad, false),
            ("domain.depth_fraction", d.depth_fraction, false),
        ] {
            let ordered = if strict { r[0] < r[1] } else { r[0] <= r[1] };
            if !(r[0].is_finite() && r[1].is_finite() && ordered) {
                return Err(format!(
                    "{k} = [{}, {}]: must be two finite numbers, low {} high",
                    r[0],
                    r[1],
                    if strict { "<" } else { "≤" }
                ));
            }
        }
        let q = &self.quality;
        for (k, v) in [
            ("quality.mean_abs_rel", q.mean_abs_rel),
            ("quality.rms_rel", q.rms_rel),
            ("quality.max_rel", q.max_rel),
            ("quality.cv_mean_abs_rel", q.cv_mean_abs_rel),
            ("quality.cv_max_rel", q.cv_max_rel),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{k} = {v}: must be a finite number ≥ 0"));
            }
        }
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a calibration serialises")
    }

    /// The KAM curve of a case (F_max above static, N).
    pub fn curve(&self, c: &ImpactInput) -> KamCurve {
        if let Some(g) = &self.depth {
            let mut k = self.new_flat_curve(&as_new_flat(c));
            k.f_max *= g.eval(&depth_features(c)).exp();
            return k;
        }
        self.new_flat_curve(c)
    }

    /// The curve of the base fit, worn flats by S.3.3.
    fn new_flat_curve(&self, c: &ImpactInput) -> KamCurve {
        match self.reading {
            Reading::R1 => self.r1.expect("checked on load").curve(c),
            Reading::R3 => {
                let r3 = self.r3.as_ref().expect("checked on load");
                let x = features(c);
                let xs = &x[..SHAPE_FEATURES];
                KamCurve {
                    f_max: r3.ln_f_max.eval(&x).exp() * c.depth_ratio(),
                    xi_c: r3.xi_c.eval(xs).clamp(1e-3, 0.999),
                    n1: (r3.ln_n1.eval(xs).exp() - 1.0).max(0.0),
                    n2: (r3.ln_n2.eval(xs).exp() - 1.0).max(0.0),
                    l0: r3.ln_l0.eval(xs).exp() * c.flat_length,
                }
            }
        }
    }

    /// F_max of one case, N (the batch path: no shape terms).
    pub fn f_max(&self, c: &ImpactInput) -> f64 {
        let mut out = [0.0];
        self.f_max_batch(std::slice::from_ref(c), &mut out);
        out[0]
    }

    /// F_max of every case into `out`, N (no allocation).
    pub fn f_max_batch(&self, cases: &[ImpactInput], out: &mut [f64]) {
        match (self.reading, &self.depth) {
            (Reading::R1, None) => self.r1.expect("checked on load").f_max_batch(cases, out),
            (Reading::R1, Some(g)) => {
                let r1 = self.r1.expect("checked on load");
                for (c, f) in cases.iter().zip(out.iter_mut()) {
                    *f = r1.f_max(&as_new_flat(c)) * g.eval(&depth_features(c)).exp();
                }
            }
            (Reading::R3, depth) => {
                let r = &self.r3.as_ref().expect("checked on load").ln_f_max;
                for (c, f) in cases.iter().zip(out.iter_mut()) {
                    let x = features(c);
                    *f = match depth {
                        // One exponential: ln F_new + the correction (features do not depend
                        // on the depth).
                        Some(g) => (r.eval(&x) + g.eval(&depth_terms(&x, c))).exp(),
                        None => r.eval(&x).exp() * c.depth_ratio(),
                    };
                }
            }
        }
    }
}

/// One full-model impact: its inputs, its F_max above static, and its fitted curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub input: ImpactInput,
    pub f_max: f64,
    pub shape: Option<KamCurve>,
}

/// Relative errors of predictions against samples: (mean |e|, rms, max |e|).
pub fn errors(pred: &[f64], samples: &[Sample]) -> (f64, f64, f64) {
    let n = samples.len().max(1) as f64;
    let e: Vec<f64> = pred
        .iter()
        .zip(samples)
        .map(|(p, s)| p / s.f_max - 1.0)
        .collect();
    (
        e.iter().map(|x| x.abs()).sum::<f64>() / n,
        (e.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
        e.iter().fold(0.0f64, |a, x| a.max(x.abs())),
    )
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Fits R1 (see the module doc) and returns it with the standard errors of
/// (ln k, n, ln μ, p, ln c, q).
pub fn fit_r1(samples: &[Sample]) -> Result<(R1, Fit), String> {
    if samples.len() < 12 {
        return Err(format!(
            "R1 has 6 parameters: {} impacts are too few",
            samples.len()
        ));
    }
    // β of the depth scaling only where the samples have shallow flats (else it is not seen).
    let depths = samples.iter().map(|s| s.input.depth_ratio());
    let (dlo, dhi) = depths.fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let with_depth = dhi - dlo > 0.05;
    let model = |p: &[f64]| R1 {
        depth_exponent: with_depth.then(|| p[6]),
        k: p[0].exp(),
        n: p[1],
        mass: p[2].exp(),
        lambda: 1.0,
        kappa_l: 1.0,
        cap: Some(p[3]),
        patch: Some(crate::kam::PatchFilter {
            scale: p[4].exp(),
            exponent: p[5],
            contact_modulus: crate::kam::STEEL_CONTACT_MODULUS,
        }),
    };
    let inputs: Vec<ImpactInput> = samples.iter().map(|s| s.input).collect();
    let res = |p: &[f64], r: &mut [f64]| {
        model(p).f_max_batch(&inputs, r);
        for (x, s) in r.iter_mut().zip(samples) {
            *x = (*x / s.f_max).ln();
        }
    };
    // Start from k = 1e10, the unsprung mass of the reference vehicle, p = 2 (energies in
    // series) and the patch filter at c = 1, q = 2. Several n starts guard against the
    // shallow valley between k and n.
    // β starts at 1 (S.3.3).
    let mut bounds = vec![
        (10.0, 40.0),
        (0.3, 3.0),
        (3.0, 9.0),
        (1.0, 12.0),
        (-3.0, 3.0),
        (0.5, 8.0),
    ];
    if with_depth {
        bounds.push((0.0, 3.0));
    }
    let mut best: Option<Fit> = None;
    for n0 in [0.8, 1.2, 1.5] {
        let mut start = vec![(1e10f64).ln(), n0, 600f64.ln(), 2.0, 0.0, 2.0];
        if with_depth {
            start.push(1.0);
        }
        let f = fit::levenberg_marquardt(res, &start, &bounds, samples.len());
        if best.as_ref().is_none_or(|b| f.rms < b.rms) {
            best = Some(f);
        }
    }
    let f = best.expect("three starts");
    let mut r1 = model(&f.params);
    // Shape: λ from the unloading exponents, κ_L from the interaction lengths.
    let n2 = median(
        samples
            .iter()
            .filter_map(|s| s.shape.map(|c| c.n2))
            .collect(),
    );
    let kl = median(
        samples
            .iter()
            .filter_map(|s| s.shape.map(|c| c.l0 / s.input.flat_length))
            .collect(),
    );
    if let Some(n2) = n2 {
        let lambda = (r1.n + 1.0) / (n2 + 1.0);
        // F_max ∝ k^(1/(n+1)) (1+λ)^(−n/(n+1)): keep it while λ moves from 1.
        r1.k *= ((1.0 + lambda) / 2.0).powf(r1.n);
        r1.lambda = lambda;
    }
    if let Some(kl) = kl {
        r1.kappa_l = kl;
    }
    Ok((r1, f))
}

/// Fits R3 (see the module doc).
pub fn fit_r3(samples: &[Sample]) -> Result<R3, String> {
    if samples.len() < 2 * FEATURES.len() {
        return Err(format!(
            "R3 has {} features: {} impacts are too few",
            FEATURES.len(),
            samples.len()
        ));
    }
    let rows: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| features(&s.input).to_vec())
        .collect();
    // S.3.3 undone: the regression is of the new flat's force (worn flats are the depth
    // correction's business).
    let y: Vec<f64> = samples
        .iter()
        .map(|s| (s.f_max / s.input.depth_ratio()).ln())
        .collect();
    let fm = Regression::from(fit::linear(&rows, &y));
    let shaped: Vec<(Vec<f64>, KamCurve, f64)> = samples
        .iter()
        .filter_map(|s| {
            s.shape.map(|c| {
                (
                    features(&s.input)[..SHAPE_FEATURES].to_vec(),
                    c,
                    s.input.flat_length,
                )
            })
        })
        .collect();
    if shaped.len() < 2 * SHAPE_FEATURES {
        return Err(format!(
            "R3 needs the impacts' curve fits: {} of {} have one",
            shaped.len(),
            samples.len()
        ));
    }
    let xs: Vec<Vec<f64>> = shaped.iter().map(|s| s.0.clone()).collect();
    let on = |g: &dyn Fn(&KamCurve, f64) -> f64| {
        let y: Vec<f64> = shaped.iter().map(|(_, c, l)| g(c, *l)).collect();
        Regression::from(fit::linear(&xs, &y))
    };
    Ok(R3 {
        ln_f_max: fm,
        xi_c: on(&|c, _| c.xi_c),
        ln_n1: on(&|c, _| (1.0 + c.n1).ln()),
        ln_n2: on(&|c, _| (1.0 + c.n2).ln()),
        ln_l0: on(&|c, l| (c.l0 / l).ln()),
    })
}

/// Fits the depth correction of `cal` to worn-flat impacts (ln of the full model's force over
/// the calibration's new-flat force, on [`DEPTH_FEATURES`]), with its `k`-fold
/// cross-validation, and widens the domain's depth range to theirs.
pub fn fit_depth(cal: &mut Calibration, worn: &[Sample], k: usize) -> Result<(), String> {
    if worn.len() < 3 * DEPTH_FEATURES.len() {
        return Err(format!(
            "the depth correction has {} terms: {} worn-flat impacts are too few",
            DEPTH_FEATURES.len(),
            worn.len()
        ));
    }
    let base = Calibration {
        depth: None,
        ..cal.clone()
    };
    let rows: Vec<Vec<f64>> = worn
        .iter()
        .map(|s| depth_features(&s.input).to_vec())
        .collect();
    let y: Vec<f64> = worn
        .iter()
        .map(|s| (s.f_max / base.curve(&as_new_flat(&s.input)).f_max).ln())
        .collect();
    let fit_on = |idx: &[usize]| {
        let r: Vec<Vec<f64>> = idx.iter().map(|&i| rows[i].clone()).collect();
        let t: Vec<f64> = idx.iter().map(|&i| y[i]).collect();
        Regression::from(fit::linear(&r, &t))
    };
    let all: Vec<usize> = (0..worn.len()).collect();
    let g = fit_on(&all);
    let pred: Vec<f64> = worn
        .iter()
        .zip(&y)
        .zip(&rows)
        .map(|((s, yi), x)| s.f_max / yi.exp() * g.eval(x).exp())
        .collect();
    let folds = fit::folds(worn.len(), k, 13);
    let mut cv = vec![0.0; worn.len()];
    for fold in 0..k {
        let train: Vec<usize> = all.iter().copied().filter(|&i| folds[i] != fold).collect();
        let gf = fit_on(&train);
        for i in all.iter().copied().filter(|&i| folds[i] == fold) {
            cv[i] = worn[i].f_max / y[i].exp() * gf.eval(&rows[i]).exp();
        }
    }
    let lo = worn
        .iter()
        .map(|s| s.input.depth_ratio())
        .fold(1.0f64, f64::min);
    cal.domain.depth_fraction = [(lo * 1e3).floor() / 1e3, 1.0];
    cal.depth = Some(g);
    cal.depth_quality = Some(Quality::of(&pred, &cv, worn, k));
    Ok(())
}

impl Quality {
    /// From the fitted and the `k`-fold cross-validated predictions of the samples.
    fn of(pred: &[f64], cv: &[f64], samples: &[Sample], k: usize) -> Self {
        let (mean, rms, max) = errors(pred, samples);
        let (cv_mean, _, cv_max) = errors(cv, samples);
        Self {
            cases: samples.len(),
            mean_abs_rel: mean,
            rms_rel: rms,
            max_rel: max,
            cv_folds: k,
            cv_mean_abs_rel: cv_mean,
            cv_max_rel: cv_max,
            holdout: None,
        }
    }
}

/// The domain spanned by the samples (Ψ: ±0.01 rad, the seed's dependence).
pub fn domain_of(samples: &[Sample]) -> Domain {
    let span = |g: &dyn Fn(&ImpactInput) -> f64, digits: f64| {
        let (lo, hi) = samples
            .iter()
            .map(|s| g(&s.input))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        [
            (lo * digits).round() / digits,
            (hi * digits).round() / digits,
        ]
    };
    Domain {
        speed_kmh: span(&|c| c.speed * 3.6, 1e3),
        flat_length_mm: span(&|c| c.flat_length * 1e3, 1e3),
        wheel_radius_m: span(&|c| c.wheel_radius, 1e6),
        static_load_kn: span(&|c| c.static_load * 1e-3, 1e3),
        psi_rad: [-0.01, 0.01],
        depth_fraction: span(&|c| c.depth_ratio(), 1e3),
    }
}

/// Quality of a calibration on its own samples plus `k`-fold cross-validation by refitting
/// the same reading on k−1 folds.
pub fn quality(cal: &Calibration, samples: &[Sample], k: usize) -> Result<Quality, String> {
    let inputs: Vec<ImpactInput> = samples.iter().map(|s| s.input).collect();
    let mut pred = vec![0.0; samples.len()];
    cal.f_max_batch(&inputs, &mut pred);
    let folds = fit::folds(samples.len(), k, 11);
    let mut cv = vec![0.0; samples.len()];
    for fold in 0..k {
        let train: Vec<Sample> = samples
            .iter()
            .zip(&folds)
            .filter(|(_, &f)| f != fold)
            .map(|(s, _)| *s)
            .collect();
        let test: Vec<usize> = (0..samples.len()).filter(|&i| folds[i] == fold).collect();
        let c = fit_reading(cal.reading, &train, cal.track.clone(), cal.source.clone())?;
        for i in test {
            cv[i] = c.curve(&samples[i].input).f_max;
        }
    }
    Ok(Quality::of(&pred, &cv, samples, k))
}

/// Fits one reading and wraps it as a calibration (quality left empty).
pub fn fit_reading(
    reading: Reading,
    samples: &[Sample],
    track: String,
    source: String,
) -> Result<Calibration, String> {
    let domain = domain_of(samples);
    let mut cal = Calibration {
        reading,
        track,
        source,
        domain,
        r1: None,
        r1_std_errors: BTreeMap::new(),
        r3: None,
        quality: Quality::default(),
        depth: None,
        depth_quality: None,
        other_reading: None,
    };
    match reading {
        Reading::R1 => {
            let (r1, f) = fit_r1(samples)?;
            cal.r1 = Some(r1);
            for (name, s) in [
                "ln_k",
                "n",
                "ln_mass",
                "cap",
                "ln_patch_scale",
                "patch_exponent",
                "depth_exponent",
            ]
            .iter()
            .zip(&f.std_errors)
            {
                cal.r1_std_errors.insert(name.to_string(), *s);
            }
        }
        Reading::R3 => cal.r3 = Some(fit_r3(samples)?),
    }
    Ok(cal)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(truth: &R1) -> Vec<Sample> {
        let mut out = Vec::new();
        for i in 0..120 {
            let v = (20.0 + (i % 11) as f64 * 10.0) / 3.6;
            let l = 0.02 + ((i * 7) % 10) as f64 * 0.01;
            let r = 0.42 + ((i * 3) % 5) as f64 * 0.05;
            let p = 5e4 + ((i * 5) % 6) as f64 * 2e4;
            let mut input = ImpactInput::chord(v, l, r, p);
            // Every third flat is worn to 40–90 % of its chord depth.
            if i % 3 == 0 {
                input.flat_depth *= 0.4 + 0.1 * ((i / 3) % 6) as f64;
            }
            let curve = truth.curve(&input);
            out.push(Sample {
                input,
                f_max: curve.f_max,
                shape: Some(curve),
            });
        }
        out
    }

    #[test]
    fn r1_fit_recovers_known_parameters() {
        // Synthetic impacts from a known R1 (values of the size the full model gives): the
        // fit returns it (λ and κ_L from the curves, k through the λ rescaling).
        let truth = R1 {
            k: 2.0e9,
            n: 1.1,
            mass: 450.0,
            lambda: 0.7,
            kappa_l: 0.6,
            cap: Some(3.0),
            patch: Some(crate::kam::PatchFilter {
                scale: 1.5,
                exponent: 2.5,
                contact_modulus: crate::kam::STEEL_CONTACT_MODULUS,
            }),
            depth_exponent: Some(0.6),
        };
        let s = synthetic(&truth);
        let (r1, f) = fit_r1(&s).unwrap();
        let beta = r1.depth_exponent.unwrap();
        assert!((beta - 0.6).abs() < 1e-4, "β {beta}");
        assert!(f.rms < 1e-6, "{f:?}");
        for (got, want) in [
            (r1.k, truth.k),
            (r1.n, truth.n),
            (r1.mass, truth.mass),
            (r1.lambda, truth.lambda),
            (r1.kappa_l, truth.kappa_l),
            (r1.cap.unwrap(), 3.0),
            (r1.patch.unwrap().scale, 1.5),
        ] {
            assert!((got / want - 1.0).abs() < 1e-4, "{got} vs {want}");
        }
    }

    #[test]
    fn r3_fit_is_exact_on_its_own_form_and_cross_validates() {
        let truth = R1 {
            k: 2.0e9,
            n: 1.1,
            mass: 450.0,
            lambda: 0.7,
            kappa_l: 0.6,
            cap: None,
            patch: None,
            depth_exponent: None,
        };
        // Without the cap R1's ln F_max is linear in ln V and ln sin θ_F ≈ ln L_F − ln 2R:
        // the regression reproduces it to the small-angle error.
        let s = synthetic(&truth);
        let cal = fit_reading(Reading::R3, &s, "t".into(), "s".into()).unwrap();
        let q = quality(&cal, &s, 5).unwrap();
        assert!(q.max_rel < 0.01 && q.cv_max_rel < 0.01, "{q:?}");
        let text = cal.to_toml();
        assert_eq!(Calibration::from_toml(&text).unwrap(), cal);
    }

    #[test]
    fn patch_feature_is_the_hertz_half_length() {
        let c = ImpactInput::chord(20.0, 0.04, 0.46, 8e4);
        let a = crate::kam::PatchFilter::half_length(crate::kam::STEEL_CONTACT_MODULUS, 0.46, 8e4);
        let phi = (2.0 * a / 0.04f64).powi(2).ln_1p();
        assert!((features(&c)[8] / phi - 1.0).abs() < 1e-12);
        // Hertz: C_H = (4/3)(1.154e11)√0.46 = 1.043e11, δ0 = (8e4/C_H)^(2/3) = 0.0838 mm,
        // a = √(0.46 · 0.0838 mm) = 6.21 mm.
        assert!((a - 6.21e-3).abs() < 0.01e-3, "{a}");
    }

    #[test]
    fn depth_correction_recovers_a_known_depth_exponent() {
        // New flats fit the base; worn ones from the same R1 with F ∝ (Δ/Δ_F)^0.6 give
        // ln(F/F_new) = 0.6 q: the coefficient of q is 0.6, the rest 0.
        let truth = R1 {
            depth_exponent: Some(0.6),
            ..R1::rigid_hertz(2e9, 450.0)
        };
        let all = synthetic(&truth);
        let (new, worn): (Vec<Sample>, Vec<Sample>) =
            all.into_iter().partition(|s| s.input.depth_ratio() > 0.999);
        let mut cal = fit_reading(Reading::R3, &new, "t".into(), "s".into()).unwrap();
        fit_depth(&mut cal, &worn, 5).unwrap();
        let g = cal.depth.as_ref().unwrap();
        assert!((g.coefficients[0] - 0.6).abs() < 1e-9, "{g:?}");
        let q = cal.depth_quality.as_ref().unwrap();
        assert!(q.max_rel < 0.02 && q.cv_max_rel < 0.02, "{q:?}");
        assert_eq!(cal.domain.depth_fraction, [0.4, 1.0]);
        let inputs: Vec<ImpactInput> = worn.iter().map(|s| s.input).collect();
        let mut batch = vec![0.0; inputs.len()];
        cal.f_max_batch(&inputs, &mut batch);
        for (b, c) in batch.iter().zip(&inputs) {
            assert!((b / cal.curve(c).f_max - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn domain_names_what_is_outside() {
        let s = synthetic(&R1::rigid_hertz(1e11, 600.0));
        let d = domain_of(&s);
        assert_eq!(d.speed_kmh, [20.0, 120.0]);
        assert_eq!(d.depth_fraction, [0.4, 1.0]);
        assert!(d.violations(&s[0].input).is_empty());
        let mut c = s[0].input;
        c.speed = 200.0 / 3.6;
        let v = d.violations(&c);
        assert_eq!(v.len(), 1);
        assert!(
            v[0].contains("speed = 200") && v[0].contains("20–120 km/h"),
            "{v:?}"
        );
    }

    #[test]
    fn the_shipped_calibration_parses_and_names_its_domain() {
        let c = Calibration::reference();
        assert!(c.domain.speed_kmh[0] <= 20.0 && c.domain.speed_kmh[1] >= 120.0);
        assert!(c.source.contains("vtrack sweep"));
    }

    /// Hardening, defect 8: a calibration is checked on load, its shapes, numbers and ranges,
    /// and the message names the key.
    #[test]
    fn a_damaged_calibration_is_refused_naming_its_key() {
        let good = Calibration::reference().to_toml();
        let cases = [
            (
                good.replacen("coefficients = [", "coefficients = [] #", 1),
                "r3.ln_f_max.coefficients: 0 numbers",
            ),
            (
                good.replace(
                    "speed_kmh = [15.367, 124.865]",
                    "speed_kmh = [124.865, 15.367]",
                ),
                "domain.speed_kmh = [124.865, 15.367]",
            ),
            (
                good.replace(
                    "speed_kmh = [15.367, 124.865]",
                    "speed_kmh = [nan, 124.865]",
                ),
                "domain.speed_kmh = [NaN, 124.865]",
            ),
            (
                good.replace("rms_rel = ", "rms_rel = nan #"),
                "quality.rms_rel = NaN",
            ),
        ];
        for (text, want) in cases {
            let e = Calibration::from_toml(&text).unwrap_err();
            assert!(e.contains(want), "{want}: {e}");
        }
        assert!(Calibration::from_toml(&good).is_ok());
    }
}
