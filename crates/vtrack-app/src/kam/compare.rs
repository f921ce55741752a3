//! `kam compare`: KAM's curve over each impact of a finished run.

use super::{load_calibration, Report};
use crate::error::{Error, Result};
use crate::report::{write_figure, Figure};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtrack_core::config::Config;
use vtrack_impact::ImpactInput;
use vtrack_io::run_dir::write_atomic;

fn usage(m: impl Into<String>) -> Error {
    Error::usage(m)
}
fn invalid(m: impl Into<String>) -> Error {
    Error::invalid(m)
}

/// KAM's curve over each impact of a finished run (`out`: default RUN_DIR/kam).
pub fn compare(dir: &Path, calibration: Option<&Path>, out: Option<PathBuf>) -> Result<Report> {
    let cal = load_calibration(calibration)?;
    let (r, config_text) = vtrack_io::run_dir::read_run(dir)?;
    let cfg: Config = vtrack_io::load::config_from_toml(&config_text, &dir.join("config.toml"))
        .map_err(|e| invalid(e.to_string()))?;
    let c = ImpactInput::from_config(&cfg).ok_or_else(|| {
        invalid(format!(
            "{}: the run has no parametric wheel flat to compare",
            dir.display()
        ))
    })?;
    let t = r.series.column("time_s").unwrap_or_default();
    let f = r.series.column("contact_force_n").unwrap_or_default();
    if let Some(i) = f.iter().position(|x| !x.is_finite()) {
        return Err(invalid(format!(
            "{}: the contact force is not a finite number at t = {} s (row {} of the time series): not a run vtrack wrote",
            dir.display(),
            t.get(i).copied().unwrap_or(f64::NAN),
            i + 1
        )));
    }
    if t.len() < 4 {
        return Err(invalid(format!(
            "{}: the time series is too short",
            dir.display()
        )));
    }
    let dt = t[1] - t[0];
    let fs = r.summary.static_contact_force_n;
    let out = out.unwrap_or_else(|| dir.join("kam"));
    std::fs::create_dir_all(&out)
        .map_err(|e| usage(format!("cannot create {}: {e}", out.display())))?;
    let k = cal.curve(&c);
    let mut text = format!(
        "vtrack kam compare: {} impacts of {} against KAM (reading {:?}; {})\n",
        r.summary.impacts.len(),
        dir.display(),
        cal.reading,
        if cal.domain.violations(&c).is_empty() {
            "in its domain".to_string()
        } else {
            format!(
                "outside its domain: {}",
                cal.domain.violations(&c).join("; ")
            )
        }
    );
    let mut csv = String::from("impact,time_s,full_model_f_max_n,kam_f_max_n,relative_error,full_model_pulse_ms,kam_duration_ms\n");
    for (n, imp) in r
        .summary
        .impacts
        .iter()
        .filter(|i| i.wheel == 0)
        .enumerate()
    {
        let peak = t
            .iter()
            .position(|&x| x >= imp.time_s - 0.5 * dt)
            .unwrap_or(0);
        let lo = peak.saturating_sub((0.002 / dt) as usize);
        let hi = (peak + (0.002 / dt) as usize + 1).min(f.len());
        let peak = (lo..hi)
            .max_by(|&a, &b| f[a].total_cmp(&f[b]))
            .unwrap_or(peak);
        let Some(shape) = vtrack_impact::shape::fit_pulse(&f, dt, fs, c.speed, peak) else {
            continue;
        };
        let t0 = shape.t_start;
        let w0 = ((t0 - 0.003) / dt).max(0.0) as usize;
        let w1 =
            (((t0 + 2.0 * k.duration(c.speed).max(shape.curve.duration(c.speed)) + 0.003) / dt)
                as usize)
                .min(f.len());
        let ts: Vec<f64> = (w0..w1).map(|i| (t[i] - t0) * 1e3).collect();
        let full: Vec<f64> = (w0..w1).map(|i| f[i] * 1e-3).collect();
        let kam: Vec<f64> = (w0..w1)
            .map(|i| (fs + k.force_at(t[i] - t0, c.speed)) * 1e-3)
            .collect();
        let fig = Figure::new(
            &format!(
                "impact {} at {:.4} s: full model and KAM",
                n + 1,
                imp.time_s
            ),
            "time from the pulse start, ms",
            "contact force, kN",
        )
        .line("full model", ts.clone(), full)
        .line("KAM (aligned at the pulse start)", ts, kam);
        write_figure(&out, &format!("impact_{}", n + 1), &fig).map_err(Error::from)?;
        let fm = shape.curve.f_max;
        let _ = writeln!(
            csv,
            "{},{:.6},{:.6e},{:.6e},{:.6},{:.6},{:.6}",
            n + 1,
            imp.time_s,
            fm,
            k.f_max,
            k.f_max / fm - 1.0,
            shape.curve.duration(c.speed) * 1e3,
            k.duration(c.speed) * 1e3
        );
        let _ = writeln!(
            text,
            "  impact {} at {:.4} s: full model {:.1} kN above static, KAM {:.1} kN ({:+.1} %); pulse {:.3} ms, KAM {:.3} ms",
            n + 1,
            imp.time_s,
            fm * 1e-3,
            k.f_max * 1e-3,
            100.0 * (k.f_max / fm - 1.0),
            shape.curve.duration(c.speed) * 1e3,
            k.duration(c.speed) * 1e3
        );
    }
    write_atomic(&out, "kam_compare.csv", csv.as_bytes()).map_err(Error::from)?;
    let _ = writeln!(text, "  plots and kam_compare.csv in {}", out.display());
    Ok(Report {
        text,
        files: vec![out.join("kam_compare.csv")],
    })
}
