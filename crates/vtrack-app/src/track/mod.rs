//! The track at rest (`vtrack receptance`, `vtrack modes`; `vtrack_core::receptance`): point
//! and transfer receptances with their resonances and anti-resonances labelled, the track
//! decay rate in third-octave bands, a hammer blow in the time domain checked against the
//! receptance, the lowest natural modes with what moves in each; alone or with the vehicle
//! standing on it.

use crate::error::{Error, Result};
use crate::report::{write_figure, Figure};
use crate::run::Case;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use vtrack_core::model::Model;
use vtrack_core::receptance::{third_octaves, TrackAtRest, DECAY_POSITIONS};
use vtrack_io::run_dir::write_atomic;

/// `vtrack receptance`: where to strike, which frequencies, which analyses.
#[derive(Clone, Debug)]
pub struct ReceptanceOptions {
    /// Force position on the rail, m (default: above the sleeper nearest the middle and at
    /// the mid-span after it, each its own point receptance).
    pub at: Option<f64>,
    /// Further response positions for transfer receptances, m (with `at`).
    pub response: Vec<f64>,
    pub from_hz: f64,
    pub to_hz: f64,
    /// Frequencies, log-spaced (default 600).
    pub points: Option<usize>,
    /// A linear frequency step instead, Hz.
    pub step_hz: Option<f64>,
    /// Also the track decay rate in third-octave bands (force at mid-span).
    pub decay: bool,
    /// A lower limit curve for the decay rate (CSV `band_hz,limit_db_per_m`).
    pub decay_limit: Option<PathBuf>,
    /// Also a hammer blow in the time domain at the first force position.
    pub hammer: bool,
    /// The vehicle standing (round wheels) with its wheel over each force position.
    pub with_vehicle: bool,
    /// Output folder.
    pub out: PathBuf,
    /// Raised to stop before anything is written.
    pub stop: Arc<AtomicBool>,
}

impl Default for ReceptanceOptions {
    fn default() -> Self {
        ReceptanceOptions {
            at: None,
            response: Vec::new(),
            from_hz: 10.0,
            to_hz: 3000.0,
            points: None,
            step_hz: None,
            decay: false,
            decay_limit: None,
            hammer: false,
            with_vehicle: false,
            out: PathBuf::from("vtrack-receptance"),
            stop: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// `vtrack modes`: how many modes, with or without the vehicle.
#[derive(Clone, Debug)]
pub struct ModesOptions {
    /// Modes to find, lowest first.
    pub count: usize,
    /// The coupled vehicle–track at the static point.
    pub with_vehicle: bool,
    /// Output folder.
    pub out: PathBuf,
}

impl Default for ModesOptions {
    fn default() -> Self {
        ModesOptions {
            count: 12,
            with_vehicle: false,
            out: PathBuf::from("vtrack-modes"),
        }
    }
}

/// What a track analysis did: its printed report and the files it wrote.
#[derive(Clone, Debug)]
pub struct Report {
    pub text: String,
    pub out: PathBuf,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

/// The linearised vehicle–track of a simulation's static state, every wheel on the rail.
fn standing_track(sim: &vtrack_core::Simulation, kh: f64) -> Result<TrackAtRest<'_>> {
    let view = sim.view();
    let xs: Vec<f64> = view
        .model
        .wheels
        .iter()
        .map(|w| view.wheel_position + w.offset)
        .collect();
    TrackAtRest::with_vehicle(view.model, view.u, &xs, kh).map_err(|e| invalid(e.to_string()))
}

/// The configuration with the vehicle standing (round wheels, a short run) with its leading
/// wheel at `x`, and the contact's tangent stiffness 1.5 C_H^⅔ P0^⅓ (MODEL.md §6), N/m.
fn standing_at(cfg: &vtrack_core::Valid, x: f64) -> Result<(vtrack_core::Valid, f64)> {
    let mut c = cfg.config().clone();
    c.wheel.defects.clear();
    c.wheel.trailing_defects.clear();
    c.vehicle.start_position = Some(x);
    c.simulation.duration = 1e-4;
    let v = c.validate().map_err(|e| {
        invalid(format!(
            "--with-vehicle: the vehicle cannot stand at x = {x:.3} m: {e}"
        ))
    })?;
    let k = 1.5 * c.hertz_constant().powf(2.0 / 3.0) * c.vehicle.static_wheel_load.cbrt();
    Ok((v, k))
}

fn invalid(m: impl Into<String>) -> Error {
    Error::invalid(m)
}

/// One curve: its label, force and response positions.
struct Curve {
    label: String,
    at: f64,
    response: f64,
}

/// (frequency, Hz; |α|, m/N).
pub type Extremum = (f64, f64);

/// Resonances (maxima) and anti-resonances (minima) of |α| that stand out by at least 1 dB
/// from the lower of their two flanks, at most `keep` of each, strongest first; the
/// frequency refined by a parabola through the three points around it in log–log.
pub fn extrema(f: &[f64], mag: &[f64], keep: usize) -> (Vec<Extremum>, Vec<Extremum>) {
    let n = mag.len();
    let mut out = (Vec::new(), Vec::new());
    for (sign, list) in [(1.0, &mut out.0), (-1.0, &mut out.1)] {
        let v: Vec<f64> = mag.iter().map(|m| sign * m.ln()).collect();
        let mut found: Vec<(f64, f64, f64)> = Vec::new();
        for i in 1..n.saturating_sub(1) {
            if !(v[i] > v[i - 1] && v[i] >= v[i + 1]) {
                continue;
            }
            // Prominence: descend each side until a higher point or the end.
            let flank = |it: &mut dyn Iterator<Item = usize>| {
                let mut low = v[i];
                for j in it {
                    if v[j] > v[i] {
                        break;
                    }
                    low = low.min(v[j]);
                }
                low
            };
            let left = flank(&mut (0..i).rev());
            let right = flank(&mut (i + 1..n));
            let prom = v[i] - left.max(right);
            if prom < 0.115 {
                continue; // 1 dB = ln(10^(1/20)) = 0.115
            }
            let (x0, x1, x2) = (f[i - 1].ln(), f[i].ln(), f[i + 1].ln());
            let (y0, y1, y2) = (v[i - 1], v[i], v[i + 1]);
            let den = (x0 - x1) * (x0 - x2) * (x1 - x2);
            let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den;
            let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den;
            let xv = if a < 0.0 { -b / (2.0 * a) } else { x1 };
            found.push((prom, xv.clamp(x0, x2).exp(), mag[i]));
        }
        found.sort_by(|a, b| b.0.total_cmp(&a.0));
        list.extend(found.into_iter().take(keep).map(|(_, f, m)| (f, m)));
        list.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// The receptances (and on request the decay rate and a hammer blow) of the case's track.
pub fn receptance(a: &ReceptanceOptions, loaded: &Case) -> Result<Report> {
    let model = Model::build(&loaded.config).map_err(|e| invalid(e.to_string()))?;
    if !(a.from_hz.is_finite() && a.from_hz > 0.0 && a.to_hz.is_finite() && a.to_hz > a.from_hz) {
        return Err(invalid(format!(
            "--from-hz {} --to-hz {}: need 0 < from < to",
            a.from_hz, a.to_hz
        )));
    }
    // Below 0.1 Hz the track at rest answers as a static spring (its static deflection).
    if a.from_hz < 0.1 {
        return Err(Error::option("from_hz", a.from_hz, "≥ 0.1 Hz")
            .because("below it the track answers as a static spring"));
    }
    if a.to_hz > 20_000.0 {
        return Err(invalid(format!(
            "--to-hz = {}: allowed up to 20000 Hz (the rail elements do not resolve more)",
            a.to_hz
        )));
    }
    let freqs: Vec<f64> = match (a.step_hz, a.points) {
        (Some(_), Some(_)) => return Err(invalid("--points or --step-hz, not both")),
        (Some(s), None) => {
            if !(s.is_finite() && s > 0.0 && (a.to_hz - a.from_hz) / s <= 200_000.0) {
                return Err(invalid(format!(
                    "--step-hz = {s}: positive, at most 200000 frequencies"
                )));
            }
            let k = ((a.to_hz - a.from_hz) / s).floor() as usize;
            (0..=k).map(|i| a.from_hz + s * i as f64).collect()
        }
        (None, p) => {
            let p = p.unwrap_or(600);
            if !(2..=200_000).contains(&p) {
                return Err(invalid(format!("--points = {p}: allowed 2–200000")));
            }
            (0..p)
                .map(|i| a.from_hz * (a.to_hz / a.from_hz).powf(i as f64 / (p - 1) as f64))
                .collect()
        }
    };
    let length = model.track_length;
    let on_rail = |name: &str, x: f64| {
        if x.is_finite() && (0.0..=length).contains(&x) {
            Ok(())
        } else {
            Err(invalid(format!(
                "{name} = {x} m: allowed 0–{length:.3} m (the rail)"
            )))
        }
    };
    let spacing = loaded.config.config().track.sleeper_spacing;
    let middle_sleeper = model.sleeper_x.iter().copied().min_by(|p, q| {
        (p - 0.5 * length)
            .abs()
            .total_cmp(&(q - 0.5 * length).abs())
    });
    let mut curves = Vec::new();
    match a.at {
        Some(x) => {
            on_rail("--at", x)?;
            curves.push(Curve {
                label: format!("point, x = {x:.3} m"),
                at: x,
                response: x,
            });
            for &r in &a.response {
                on_rail("--response", r)?;
                curves.push(Curve {
                    label: format!("transfer {x:.3} → {r:.3} m"),
                    at: x,
                    response: r,
                });
            }
        }
        None => {
            if !a.response.is_empty() {
                return Err(invalid("--response needs --at"));
            }
            let xs = middle_sleeper.unwrap_or(0.5 * length);
            let mid = if model.sleeper_x.is_empty() {
                xs
            } else {
                xs + 0.5 * spacing
            };
            curves.push(Curve {
                label: if model.sleeper_x.is_empty() {
                    format!("rail, x = {xs:.3} m")
                } else {
                    format!("above a sleeper, x = {xs:.3} m")
                },
                at: xs,
                response: xs,
            });
            if mid != xs {
                curves.push(Curve {
                    label: format!("mid-span, x = {mid:.3} m"),
                    at: mid,
                    response: mid,
                });
            }
        }
    }
    let limit = read_limit(a)?;
    if a.hammer && freqs.iter().filter(|&&f| f <= HAMMER_MAX_HZ).count() < 3 {
        return Err(invalid(format!(
            "--hammer: needs at least 3 frequencies up to {HAMMER_MAX_HZ} Hz (the pulse's spectrum)"
        )));
    }
    let decay_at = if a.decay {
        Some(decay_setup(&model, spacing, a)?)
    } else {
        None
    };
    if limit.is_some() && !a.decay {
        return Err(invalid("--decay-limit needs --decay"));
    }
    if a.with_vehicle && a.hammer {
        return Err(invalid(
            "--hammer strikes the track alone: leave out --with-vehicle",
        ));
    }
    let track = TrackAtRest::new(&model).map_err(|e| invalid(e.to_string()))?;
    let stop = &a.stop;
    std::fs::create_dir_all(&a.out).map_err(|e| Error::create(&a.out, e))?;
    // One solve per frequency and force position; every response read from it.
    let mut values = vec![Vec::new(); curves.len()];
    for (k, c) in curves.iter().enumerate() {
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            return Err(Error::interrupted("interrupted: nothing written"));
        }
        let r = if a.with_vehicle {
            let (v, kh) = standing_at(&loaded.config, c.at)?;
            let sim = vtrack_core::Simulation::new(&v).map_err(|e| invalid(e.to_string()))?;
            let coupled = standing_track(&sim, kh)?;
            coupled.receptance(c.at, &[c.response], &freqs)
        } else {
            track.receptance(c.at, &[c.response], &freqs)
        };
        values[k] = r.into_iter().map(|r| r[0]).collect::<Vec<_>>();
    }
    let mut csv = String::from("frequency_hz");
    for k in 0..curves.len() {
        let _ = write!(
            csv,
            ",c{k}_magnitude_m_per_n,c{k}_phase_deg,c{k}_real_m_per_n,c{k}_imag_m_per_n"
        );
    }
    csv.push('\n');
    for (i, f) in freqs.iter().enumerate() {
        let _ = write!(csv, "{f:.6}");
        for v in &values {
            let z = v[i];
            let _ = write!(
                csv,
                ",{:.6e},{:.3},{:.6e},{:.6e}",
                z.norm(),
                z.arg().to_degrees(),
                z.re,
                z.im
            );
        }
        csv.push('\n');
    }
    let mut text = format!(
        "vtrack receptance: {} ({} DOFs of track at rest; supports closed {} of {}; {})\n",
        loaded.preset.as_deref().unwrap_or("from file"),
        track.n,
        track.closed.iter().filter(|c| **c).count(),
        track.closed.len(),
        if a.with_vehicle {
            "the vehicle standing on round wheels over each force position, on the contact's Hertz tangent"
        } else {
            "the vehicle left out"
        }
    );
    let mut fig = Figure::new(
        "Track receptance at rest",
        "frequency, Hz",
        "|receptance|, m/N",
    )
    .log_log();
    let mut phase = Figure::new("Track receptance: phase", "frequency, Hz", "phase, deg");
    phase.log_x = true;
    let mut legend: Vec<[String; 2]> = Vec::new();
    for (k, (c, v)) in curves.iter().zip(&values).enumerate() {
        let mag: Vec<f64> = v.iter().map(|z| z.norm()).collect();
        let (peaks, dips) = extrema(&freqs, &mag, 4);
        legend.push([format!("c{k}"), c.label.clone()]);
        let _ = writeln!(text, "  c{k} {}:", c.label);
        let near = |f0: f64| {
            let j = freqs.partition_point(|&f| f < f0).min(freqs.len() - 1);
            mag[j]
        };
        // A label once per frequency (curves share most resonances).
        let mut mark = |f: f64, label: String| {
            if !fig.markers.iter().any(|m| (m.0 / f - 1.0).abs() < 0.01) {
                fig.markers.push((f, near(f), label));
            }
        };
        for &(f, m) in &peaks {
            let _ = writeln!(text, "    resonance      {f:>8.1} Hz  |α| {m:.3e} m/N");
            mark(f, format!("{f:.0} Hz"));
        }
        for &(f, m) in &dips {
            let _ = writeln!(text, "    anti-resonance {f:>8.1} Hz  |α| {m:.3e} m/N");
            mark(f, format!("{f:.0} Hz (anti)"));
        }
        let low = mag[0];
        let _ = writeln!(
            text,
            "    |α| at {:.0} Hz {low:.3e} m/N (dynamic stiffness {:.1} MN/m)",
            freqs[0],
            1e-6 / low
        );
        fig = fig.line(&c.label, freqs.clone(), mag);
        phase = phase.line(
            &c.label,
            freqs.clone(),
            v.iter().map(|z| z.arg().to_degrees()).collect(),
        );
    }
    let mut files = vec![
        "receptance.csv",
        "curves.csv",
        "receptance.svg/png",
        "receptance_phase.svg/png",
    ];
    write_atomic(&a.out, "receptance.csv", csv.as_bytes()).map_err(io)?;
    write_atomic(
        &a.out,
        "curves.csv",
        vtrack_io::csv_out::to_csv(&["curve", "label"], &legend).as_bytes(),
    )
    .map_err(io)?;
    write_figure(&a.out, "receptance", &fig).map_err(io)?;
    write_figure(&a.out, "receptance_phase", &phase).map_err(io)?;
    if let Some(s) = &decay_at {
        decay(&track, s, a, limit.as_deref(), &mut text)?;
        files.extend(["decay_rate.csv", "decay_rate.svg/png"]);
    }
    if a.hammer {
        hammer(&track, &curves[0], &freqs, &values[0], &a.out, &mut text)?;
        files.extend(["hammer.csv", "hammer_frf.svg/png"]);
    }
    let _ = writeln!(text, "  {} in {}", files.join(", "), a.out.display());
    Ok(Report {
        text,
        out: a.out.clone(),
    })
}

/// `vtrack modes`: the lowest natural modes of the track at rest, each with the share of its
/// kinetic energy in the rail and in each support layer (what moves), the rail's shapes.
pub fn modes(a: &ModesOptions, loaded: &Case) -> Result<Report> {
    if !(1..=500).contains(&a.count) {
        return Err(invalid(format!("--count = {}: allowed 1–500", a.count)));
    }
    let model = Model::build(&loaded.config).map_err(|e| invalid(e.to_string()))?;
    let standing = if a.with_vehicle {
        let x = loaded.config.config().start_position();
        let (v, kh) = standing_at(&loaded.config, x)?;
        Some((
            vtrack_core::Simulation::new(&v).map_err(|e| invalid(e.to_string()))?,
            kh,
        ))
    } else {
        None
    };
    let track = match &standing {
        None => TrackAtRest::new(&model).map_err(|e| invalid(e.to_string()))?,
        Some((sim, kh)) => standing_track(sim, *kh)?,
    };
    std::fs::create_dir_all(&a.out).map_err(|e| Error::create(&a.out, e))?;
    let found = track.modes(a.count);
    // DOF groups for the energy shares.
    let mut group = vec![0usize; track.n];
    for s in &model.sleepers {
        group[s.sleeper] = 1;
        group[s.ballast] = 2;
        group[s.subballast] = 3;
        group[s.soil] = 4;
    }
    for &d in model.vehicle_dofs.iter().filter(|&&d| d < track.n) {
        group[d] = 5;
    }
    const NAMES: [&str; 6] = [
        "rail",
        "sleepers",
        "ballast",
        "sub-ballast",
        "soil",
        "vehicle",
    ];
    let mut csv = String::from(
        "mode,frequency_hz,rail_energy_share,sleeper_energy_share,ballast_energy_share,subballast_energy_share,soil_energy_share,vehicle_energy_share\n",
    );
    let mut text = format!(
        "vtrack modes: {} ({} DOFs, undamped, supports as in their static state; {})\n",
        loaded.preset.as_deref().unwrap_or("from file"),
        track.n,
        if a.with_vehicle {
            "the vehicle standing on the rail, on the contact's Hertz tangent"
        } else {
            "the track alone"
        }
    );
    let mut y = vec![0.0; track.n];
    for (k, md) in found.iter().enumerate() {
        track.mass_product(&md.shape, &mut y);
        let mut share = [0.0; 6];
        for i in 0..track.n {
            share[group[i]] += md.shape[i] * y[i];
        }
        let total: f64 = share.iter().sum();
        share.iter_mut().for_each(|v| *v /= total);
        let top = (0..6)
            .max_by(|&p, &q| share[p].total_cmp(&share[q]))
            .unwrap_or(0);
        let _ = write!(csv, "{},{:.6}", k + 1, md.frequency_hz);
        for v in share {
            let _ = write!(csv, ",{v:.4}");
        }
        csv.push('\n');
        let _ = writeln!(
            text,
            "  mode {:>3}  {:>9.2} Hz  mostly {} ({:.0} % of its kinetic energy; rail {:.0} %)",
            k + 1,
            md.frequency_hz,
            NAMES[top],
            100.0 * share[top],
            100.0 * share[0]
        );
    }
    if found.is_empty() {
        let _ = writeln!(
            text,
            "  no mode at a finite frequency (a rail that does not move has none)"
        );
    }
    let shown = found.len().min(6);
    let mut shapes = String::from("x_m");
    for k in 0..found.len() {
        let _ = write!(shapes, ",mode_{}", k + 1);
    }
    shapes.push('\n');
    let lines: Vec<Vec<(f64, f64)>> = found.iter().map(|m| track.rail_line(&m.shape)).collect();
    let scale: Vec<f64> = lines
        .iter()
        .map(|l| l.iter().map(|p| p.1.abs()).fold(0.0, f64::max).max(1e-300))
        .collect();
    for i in 0..lines.first().map_or(0, Vec::len) {
        let _ = write!(shapes, "{:.6}", lines[0][i].0);
        for (l, sc) in lines.iter().zip(&scale) {
            let _ = write!(shapes, ",{:.6}", l[i].1 / sc);
        }
        shapes.push('\n');
    }
    let mut fig = Figure::new(
        "Track modes: rail deflection (each scaled to its largest)",
        "x along the rail, m",
        "w / max |w|",
    );
    for k in 0..shown {
        fig = fig.line(
            &format!("mode {} ({:.1} Hz)", k + 1, found[k].frequency_hz),
            lines[k].iter().map(|p| p.0).collect(),
            lines[k].iter().map(|p| p.1 / scale[k]).collect(),
        );
    }
    write_atomic(&a.out, "modes.csv", csv.as_bytes()).map_err(io)?;
    write_atomic(&a.out, "mode_shapes.csv", shapes.as_bytes()).map_err(io)?;
    write_figure(&a.out, "mode_shapes", &fig).map_err(io)?;
    let _ = writeln!(
        text,
        "  modes.csv, mode_shapes.csv (rail deflection at the nodes) and mode_shapes.svg/png in {}",
        a.out.display()
    );
    Ok(Report {
        text,
        out: a.out.clone(),
    })
}

/// The `--decay-limit` curve: (band, dB/m) pairs, read before anything is written.
fn read_limit(a: &ReceptanceOptions) -> Result<Option<Vec<(f64, f64)>>, Error> {
    Ok(match &a.decay_limit {
        None => None,
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| Error::read(p, e))?;
            let mut v = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') || (i == 0 && line.starts_with("band"))
                {
                    continue;
                }
                let cells: Vec<&str> = line.split([',', ';']).map(str::trim).collect();
                let parse = |c: Option<&&str>| {
                    c.and_then(|x| x.parse::<f64>().ok())
                        .filter(|x| x.is_finite() && *x > 0.0)
                };
                match (parse(cells.first()), parse(cells.get(1)), cells.len()) {
                    (Some(f), Some(l), 2) => v.push((f, l)),
                    _ => {
                        return Err(invalid(format!(
                        "{}, line {}: '{line}': expected band_hz,limit_db_per_m (both positive)",
                        p.display(),
                        i + 1
                    )))
                    }
                }
            }
            if v.is_empty() {
                return Err(invalid(format!("{}: no limit values", p.display())));
            }
            Some(v)
        }
    })
}

fn io(e: vtrack_io::Error) -> Error {
    Error::from(e)
}

/// Where the decay rate is measured: the force at the mid-span nearest the middle, the
/// positions of `DECAY_POSITIONS` (in sleeper spacings) that stay two bays inside the rail
/// end, and the third-octave bands between the frequency limits. Checked before anything is
/// written.
struct DecaySetup {
    at: f64,
    positions: Vec<f64>,
    bands: Vec<f64>,
}

fn decay_setup(model: &Model, spacing: f64, a: &ReceptanceOptions) -> Result<DecaySetup> {
    let length = model.track_length;
    let xs = model
        .sleeper_x
        .iter()
        .copied()
        .min_by(|p, q| {
            (p - 0.5 * length)
                .abs()
                .total_cmp(&(q - 0.5 * length).abs())
        })
        .unwrap_or(0.5 * length);
    let at = if model.sleeper_x.is_empty() {
        xs
    } else {
        xs + 0.5 * spacing
    };
    let reach = length - at - 2.0 * spacing;
    let d: Vec<f64> = DECAY_POSITIONS
        .iter()
        .map(|p| p * spacing)
        .filter(|&x| x <= reach)
        .collect();
    if d.len() < 4 {
        return Err(invalid(format!(
            "--decay: the rail reaches {reach:.2} m past the force, too short for a decay rate; use more track.bays"
        )));
    }
    let bands = third_octaves(a.from_hz.max(50.0), a.to_hz.min(10_000.0));
    if bands.is_empty() {
        return Err(invalid(format!(
            "--decay: no third-octave band between --from-hz {} and --to-hz {} (the bands run from 50 Hz to 10 kHz)",
            a.from_hz, a.to_hz
        )));
    }
    Ok(DecaySetup {
        at,
        positions: d,
        bands,
    })
}

/// The decay rates of `s`, their table, plot and report lines.
fn decay(
    track: &TrackAtRest<'_>,
    s: &DecaySetup,
    a: &ReceptanceOptions,
    limit: Option<&[(f64, f64)]>,
    text: &mut String,
) -> Result<()> {
    let (at, d, bands) = (s.at, &s.positions, &s.bands);
    let dr = track.decay_rates(at, d, bands, 8);
    let mut csv = String::from("band_hz,decay_rate_db_per_m\n");
    let _ = writeln!(
        text,
        "  decay rate (force at mid-span x = {at:.3} m, {} positions to {:.1} m):",
        d.len(),
        d[d.len() - 1]
    );
    for (b, r) in bands.iter().zip(&dr) {
        let _ = writeln!(csv, "{b},{r:.4}");
        let _ = writeln!(text, "    {b:>7.0} Hz  {r:>7.2} dB/m");
    }
    let mut fig = Figure::new(
        "Track decay rate (third-octave bands, EN 15461 definition)",
        "band centre frequency, Hz",
        "decay rate, dB/m",
    )
    .log_log()
    .line("vertical decay rate", bands.clone(), dr.clone());
    if let Some(lim) = limit {
        let below: Vec<String> = bands
            .iter()
            .zip(&dr)
            .filter_map(|(b, r)| {
                let l = lim.iter().find(|p| (p.0 / b - 1.0).abs() < 0.02)?.1;
                (*r < l).then(|| format!("{b:.0} Hz ({r:.2} < {l} dB/m)"))
            })
            .collect();
        let _ = writeln!(
            text,
            "    below the limit of {}: {}",
            a.decay_limit
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            if below.is_empty() {
                "none".to_string()
            } else {
                below.join(", ")
            }
        );
        fig = fig.line(
            "lower limit (given)",
            lim.iter().map(|p| p.0).collect(),
            lim.iter().map(|p| p.1).collect(),
        );
    }
    write_atomic(&a.out, "decay_rate.csv", csv.as_bytes()).map_err(io)?;
    write_figure(&a.out, "decay_rate", &fig).map_err(io)?;
    Ok(())
}

/// Highest frequency of the hammer's FRF, Hz: the 0.5 ms pulse's spectrum falls to half at
/// ≈ 1.2/pulse.
const HAMMER_MAX_HZ: f64 = 700.0;

/// A 1 kN, 0.5 ms half-sine hammer blow at the curve's force position, 2 s of Newmark at
/// 40 µs on the same matrices; its FRF (DFT of response over DFT of force) beside the
/// receptance, and their strongest resonance compared.
fn hammer(
    track: &TrackAtRest<'_>,
    c: &Curve,
    freqs: &[f64],
    rec: &[vtrack_core::receptance::Complex64],
    out: &Path,
    text: &mut String,
) -> Result<()> {
    use vtrack_core::receptance::Complex64;
    let (dt, pulse) = (4e-5, 5e-4);
    let (time, force, resp) = track.hammer(c.at, &[c.response], 1e3, pulse, dt, 2.0);
    let fmax = HAMMER_MAX_HZ;
    let sel: Vec<usize> = (0..freqs.len()).filter(|&i| freqs[i] <= fmax).collect();
    if sel.len() < 3 {
        return Err(invalid("--hammer: needs frequencies below 700 Hz"));
    }
    let dft = |y: &[f64], f: f64| -> Complex64 {
        let w = Complex64::from_polar(1.0, -std::f64::consts::TAU * f * dt);
        let mut z = Complex64::new(1.0, 0.0);
        let mut s = Complex64::new(0.0, 0.0);
        for &v in y {
            s += v * z;
            z *= w;
        }
        s
    };
    let f: Vec<f64> = sel.iter().map(|&i| freqs[i]).collect();
    let h: Vec<f64> = f
        .iter()
        .map(|&fi| (dft(&resp[0], fi) / dft(&force, fi)).norm())
        .collect();
    let r: Vec<f64> = sel.iter().map(|&i| rec[i].norm()).collect();
    let mut csv = String::from("time_s,force_n,deflection_m\n");
    for i in 0..time.len() {
        let _ = writeln!(csv, "{:.6},{:.6e},{:.6e}", time[i], force[i], resp[0][i]);
    }
    write_atomic(out, "hammer.csv", csv.as_bytes()).map_err(io)?;
    let fig = Figure::new(
        "Hammer blow (time domain) against the receptance",
        "frequency, Hz",
        "|receptance|, m/N",
    )
    .log_log()
    .line("receptance (frequency domain)", f.clone(), r.clone())
    .line("hammer FRF (Newmark, 40 µs)", f.clone(), h.clone());
    write_figure(out, "hammer_frf", &fig).map_err(io)?;
    let max_dev = h
        .iter()
        .zip(&r)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    // Every resonance of the receptance below 700 Hz beside the hammer FRF's nearest one.
    let (pr, _) = extrema(&f, &r, 6);
    let (ph, _) = extrema(&f, &h, 12);
    let mut worst: f64 = 0.0;
    let mut pairs = Vec::new();
    for &(fr, _) in &pr {
        if let Some(&(fh, _)) = ph
            .iter()
            .min_by(|a, b| (a.0 / fr - 1.0).abs().total_cmp(&(b.0 / fr - 1.0).abs()))
        {
            worst = worst.max((fh / fr - 1.0).abs());
            pairs.push(format!("{fh:.1}/{fr:.1}"));
        }
    }
    let _ = writeln!(
        text,
        "  hammer at x = {:.3} m: resonances (time domain/receptance, Hz) {}; largest difference {:.2} %; |FRF| within {:.2} % of |α| up to {fmax:.0} Hz",
        c.at,
        if pairs.is_empty() { "none".to_string() } else { pairs.join(", ") },
        100.0 * worst,
        100.0 * max_dev
    );
    Ok(())
}
