//! The rail-top profile ΔZ(x) a run used (issue 15, item 5): `rail_profile.csv` (x, ΔZ and
//! slope, sampled finely enough for the shortest feature) and its plot; with a random
//! irregularity also the generated profile's PSD (Welch, Hann) beside the target spectrum,
//! in the module convention of `vtrack_core::irregularity` (one-sided, m²/(rad/m)).

use crate::report::plot::Figure;
use crate::report::write_figure;
use std::fmt::Write as _;
use std::path::Path;
use vtrack_core::model::Model;
use vtrack_core::spectrum::{welch_psd, Window};
use vtrack_core::Valid;
use vtrack_io::run_dir::write_atomic;
use vtrack_io::Error;

/// Whether the configuration shapes the rail top at all.
pub fn has_profile(cfg: &Valid) -> bool {
    let g = &cfg.config().rail_geometry;
    !(g.points.is_empty() && g.dips.is_empty() && g.defects.is_empty() && g.random.is_none())
}

/// Every file [`write()`] may write (for the folder's manifest, recorded before writing).
pub const FILES: [&str; 6] = [
    "rail_profile.csv",
    "rail_profile_psd.csv",
    "plots/rail_profile.svg",
    "plots/rail_profile.png",
    "plots/rail_profile_psd.svg",
    "plots/rail_profile_psd.png",
];

/// Writes the profile files into `dir`.
pub fn write(dir: &Path, cfg: &Valid) -> Result<(), Error> {
    let model = Model::build(cfg).map_err(|e| Error::Write {
        path: dir.join("rail_profile.csv"),
        message: e.to_string(),
    })?;
    let c = cfg.config();
    let length = model.track_length;
    let random = c.rail_geometry.random.as_ref();
    // A sample spacing that resolves the shortest feature: a sixteenth of the shortest random
    // wave, 1 mm otherwise; at most 400 000 samples.
    let dx = random
        .map_or(1e-3, |r| r.band().0 / 32.0)
        .max(length / 400_000.0);
    let n = (length / dx).floor() as usize + 1;
    let mut csv = String::from("x_m,dz_m,slope\n");
    let mut z = Vec::with_capacity(n);
    for i in 0..n {
        let x = i as f64 * dx;
        let (v, s) = model.rail_top.eval(x);
        z.push(v);
        let _ = writeln!(csv, "{x:.6},{v:.6e},{s:.6e}");
    }
    write_atomic(dir, "rail_profile.csv", csv.as_bytes())?;
    let xs: Vec<f64> = (0..n).map(|i| i as f64 * dx).collect();
    let fig = Figure::new(
        "Rail-top profile used by the run",
        "x along the rail, m",
        "ΔZ, mm",
    )
    .line("ΔZ (positive up)", xs, z.iter().map(|v| v * 1e3).collect());
    write_figure(&dir.join("plots"), "rail_profile", &fig)?;
    if let Some(r) = random {
        let spec = r.spectrum();
        let (l_min, l_max) = r.band();
        // Segments of four longest waves (or the whole rail), averaged: the PSD in m²/(c/m)
        // divided by 2π is m²/(rad/m).
        let seg = ((4.0 * l_max / dx) as usize).min(z.len()).max(16);
        let psd = welch_psd(&z, dx, seg, Window::Hann);
        let mut out = String::from("wavenumber_rad_per_m,wavelength_m,psd_generated_m2_per_rad_per_m,psd_target_m2_per_rad_per_m,in_band\n");
        let (mut om, mut got, mut want) = (Vec::new(), Vec::new(), Vec::new());
        for (f, s) in psd.frequency.iter().zip(&psd.amplitude).skip(1) {
            let o = std::f64::consts::TAU * f;
            let lam = 1.0 / f;
            let target = spec.psd(o);
            let inside = lam >= l_min && lam <= l_max;
            let _ = writeln!(
                out,
                "{o:.6},{lam:.6},{:.6e},{target:.6e},{}",
                s / std::f64::consts::TAU,
                u8::from(inside)
            );
            if o <= 8.0 * std::f64::consts::TAU / l_min {
                om.push(o);
                got.push(s / std::f64::consts::TAU);
                want.push(if inside { target } else { f64::NAN });
            }
        }
        write_atomic(dir, "rail_profile_psd.csv", out.as_bytes())?;
        let fig = Figure::new(
            &format!("Generated rail profile PSD against the target ({l_min}–{l_max} m band)"),
            "wavenumber Ω, rad/m",
            "PSD, m²/(rad/m)",
        )
        .log_log()
        .line("generated (Welch, Hann)", om.clone(), got)
        .line("target spectrum (in band)", om, want);
        write_figure(&dir.join("plots"), "rail_profile_psd", &fig)?;
    }
    Ok(())
}
