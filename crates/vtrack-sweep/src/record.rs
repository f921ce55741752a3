//! The outputs of one case: what the summary gives, and what the sweep's recorder (an
//! [`Observer`]) measures from every step (impulse, displacement amplitudes and frequencies).

use crate::case::{flat_size, Case};
use std::collections::BTreeMap;
use vtrack_core::results::RunResults;
use vtrack_core::spectrum::amplitude_spectrum;
use vtrack_core::{Flow, Observer, RunStart, Step};

/// Records, at every step, the leading wheel's contact force, the m1 and m2 displacements and
/// the rail slope under the wheel.
#[derive(Default)]
pub struct Recorder {
    pub dt: f64,
    pub force: Vec<f64>,
    pub z1: Vec<f64>,
    pub z2: Vec<f64>,
    pub slope: Vec<f64>,
}

impl Observer for Recorder {
    fn start(&mut self, run: &RunStart<'_>) {
        // Reserved once: the time loop stays allocation-free.
        self.dt = run.time_step;
        for v in [&mut self.force, &mut self.z1, &mut self.z2, &mut self.slope] {
            v.clear();
            v.reserve(run.steps + 1);
        }
    }

    fn observe(&mut self, s: &Step<'_>) -> Flow {
        self.force.push(s.contact_force);
        self.z1.push(s.vehicle_displacement[0]);
        self.z2.push(s.vehicle_displacement[1]);
        self.slope.push(s.rail_slope());
        Flow::Continue
    }
}

/// The output columns of a case, in table order, with their meaning.
pub const OUTPUTS: &[(&str, &str)] = &[
    ("speed_kmh", "running speed"),
    ("wheel_radius_m", "nominal wheel radius"),
    ("static_wheel_load_n", "static wheel load P0"),
    ("flat_length_m", "length of the first flat"),
    (
        "flat_depth_m",
        "depth of the first flat (the chord's for a new flat)",
    ),
    (
        "static_contact_force_n",
        "contact force in static equilibrium",
    ),
    ("peak_contact_force_n", "largest contact force of the run"),
    ("min_contact_force_n", "smallest contact force of the run"),
    ("dynamic_factor", "peak / static contact force"),
    (
        "impact_force_above_static_n",
        "peak minus static contact force",
    ),
    ("impact_time_s", "time of the largest impact"),
    ("impact_x_m", "wheel position at the largest impact"),
    (
        "impact_bay_fraction",
        "where the largest impact struck: bays from the sleeper before it",
    ),
    (
        "impact_impulse_n_s",
        "impulse of the force above static over the largest impact's window",
    ),
    ("contact_loss_count", "contact losses"),
    (
        "loss_duration_total_s",
        "total duration of the contact losses",
    ),
    ("loss_duration_max_s", "longest contact loss"),
    ("largest_pad_force_n", "largest force through a rail pad"),
    (
        "largest_pad_force_sleeper",
        "sleeper of the largest pad force",
    ),
    (
        "largest_ballast_force_n",
        "largest force of a sleeper on the ballast",
    ),
    (
        "largest_ballast_force_sleeper",
        "sleeper of the largest ballast force",
    ),
    (
        "m1_displacement_amplitude_m",
        "half the peak-to-peak displacement of m1 after the flat's arrival",
    ),
    (
        "m2_displacement_amplitude_m",
        "half the peak-to-peak displacement of m2 after the flat's arrival",
    ),
    (
        "m1_dominant_frequency_hz",
        "peak of the m1 displacement spectrum above 20 Hz (resolution 1/duration)",
    ),
    (
        "m2_dominant_frequency_hz",
        "peak of the m2 displacement spectrum above 20 Hz (resolution 1/duration)",
    ),
    (
        "force_spectrum_peak_hz",
        "contact-force spectrum peak, whole run",
    ),
    (
        "impact_spectrum_peak_hz",
        "contact-force spectrum peak, impact window",
    ),
    (
        "m1_acceleration_spectrum_peak_hz",
        "m1 acceleration spectrum peak",
    ),
    (
        "psi_rad",
        "rail slope under the wheel where the largest impact's pulse starts (KAM's Ψ, rising ahead > 0)",
    ),
    (
        "kam_xi_c",
        "KAM curve fitted to the largest impact's pulse (force above static): peak position ξ_C",
    ),
    ("kam_n1", "fitted loading exponent n1 (zone impulse)"),
    ("kam_n2", "fitted unloading exponent n2 (zone impulse)"),
    ("kam_l0_m", "fitted interaction length L0 = V × pulse duration"),
    (
        "kam_pulse_rms",
        "RMS of the fitted curve against the pulse, relative to its peak",
    ),
    (
        "kam_f_max_n",
        "KAM with the shipped calibration: peak force above static",
    ),
    (
        "kam_in_domain",
        "1 where the case lies in the shipped calibration's domain",
    ),
    (
        "hertz_drop_n",
        "Hertz drop impact of the unsprung mass at V sin θ_F",
    ),
    (
        "hertz_drop_capped_n",
        "Hertz drop impact with the free-fall cap",
    ),
    ("jenkins_p1_n", "Jenkins P1 − P0 (track derived from the configuration)"),
    ("jenkins_p2_n", "Jenkins P2 − P0 (track derived from the configuration)"),
    ("newton_iterations_mean", "Newton iterations per step"),
    ("newton_iterations_max", "most Newton iterations in a step"),
    ("refactorisations", "factorisations of the system matrix"),
    ("steps", "time steps"),
    (
        "placement_runs",
        "runs to place the peak at the requested bay fraction",
    ),
    ("wall_time_s", "wall time of the case"),
    (
        "lockstep_steps",
        "time steps whose banded sweep was shared with other cases (lockstep)",
    ),
];

/// The shipped KAM calibration, parsed once per process.
fn kam_calibration() -> &'static vtrack_impact::Calibration {
    static CAL: std::sync::OnceLock<vtrack_impact::Calibration> = std::sync::OnceLock::new();
    CAL.get_or_init(vtrack_impact::Calibration::reference)
}

/// The outputs of a finished case (None where the run has no such quantity).
pub fn outputs(
    case: &Case,
    r: &RunResults,
    rec: &Recorder,
    runs: usize,
    wall: f64,
) -> BTreeMap<String, Option<f64>> {
    let s = &r.summary;
    let cfg = case.config.config();
    let big = s.largest_impact();
    let a = cfg.track.sleeper_spacing;
    let (flen, fdep) = flat_size(cfg).map_or((None, None), |(l, d)| (Some(l), Some(d)));
    let loss_total: f64 = s.contact_losses.iter().map(|l| l.duration_s).sum();
    let loss_max = s
        .contact_losses
        .iter()
        .map(|l| l.duration_s)
        .fold(f64::NAN, f64::max);
    let pad = s.largest_pad_force();
    let ballast = s
        .sleepers
        .iter()
        .max_by(|x, y| x.peak_ballast_force_n.total_cmp(&y.peak_ballast_force_n));
    let dt = rec.dt;
    let fs = s.static_contact_force_n;
    // The impulse over the largest impact's window: from one flat length before the peak to
    // one flat length plus 4 ms after (the collector's impact window).
    let impulse = big.zip(flen).map(|(i, l)| {
        let lt = l / cfg.vehicle.speed().max(1e-9);
        let (t0, t1) = (i.time_s - lt, i.time_s + lt + 0.004);
        let k0 = ((t0 / dt).floor().max(0.0)) as usize;
        let k1 = ((t1 / dt).ceil() as usize).min(rec.force.len());
        rec.force[k0.min(k1)..k1]
            .iter()
            .map(|f| (f - fs).max(0.0) * dt)
            .sum::<f64>()
    });
    // After the flat's arrival: from one flat length before the first impact on.
    let from = big
        .zip(flen)
        .map(|(i, l)| ((i.time_s - l / cfg.vehicle.speed().max(1e-9)) / dt).max(0.0) as usize)
        .unwrap_or(0);
    let amplitude = |z: &[f64]| {
        let z = &z[from.min(z.len())..];
        let (lo, hi) = z
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        (hi >= lo).then_some(0.5 * (hi - lo))
    };
    let frequency = |z: &[f64]| {
        let z = &z[from.min(z.len())..];
        (z.len() > 8)
            .then(|| amplitude_spectrum(z, dt).peak_above(20.0).map(|p| p.0))
            .flatten()
    };
    let bay_fraction = big.map(|i| {
        let f = i.x_m / a;
        f - f.floor()
    });
    // The KAM curve of the largest impact's pulse (MODEL.md §9, reading R3).
    let shape = big.and_then(|i| {
        let k = (i.time_s / dt).round() as usize;
        let w = (0.002 / dt) as usize;
        let (lo, hi) = (k.saturating_sub(w), (k + w + 1).min(rec.force.len()));
        let peak = (lo..hi).max_by(|&a, &b| rec.force[a].total_cmp(&rec.force[b]))?;
        vtrack_impact::shape::fit_pulse(&rec.force, dt, fs, cfg.vehicle.speed(), peak)
    });
    let psi = shape.and_then(|p| {
        let k = ((p.t_start / dt).round() as usize).min(rec.slope.len().checked_sub(1)?);
        Some(rec.slope[k].atan())
    });
    let methods = vtrack_impact::method_forces(cfg, kam_calibration());
    let v = |x: f64| Some(x);
    let pairs: Vec<(&str, Option<f64>)> = vec![
        ("speed_kmh", v(cfg.vehicle.speed_kmh)),
        ("wheel_radius_m", v(cfg.wheel.nominal_radius)),
        ("static_wheel_load_n", v(cfg.vehicle.static_wheel_load)),
        ("flat_length_m", flen),
        ("flat_depth_m", fdep),
        ("static_contact_force_n", v(fs)),
        ("peak_contact_force_n", v(s.peak_contact_force_n)),
        ("min_contact_force_n", v(s.min_contact_force_n)),
        ("dynamic_factor", v(s.dynamic_factor)),
        (
            "impact_force_above_static_n",
            v(s.peak_contact_force_n - fs),
        ),
        ("impact_time_s", big.map(|i| i.time_s)),
        ("impact_x_m", big.map(|i| i.x_m)),
        ("impact_bay_fraction", bay_fraction),
        ("impact_impulse_n_s", impulse),
        ("contact_loss_count", v(s.contact_loss_count as f64)),
        ("loss_duration_total_s", v(loss_total)),
        (
            "loss_duration_max_s",
            loss_max.is_finite().then_some(loss_max),
        ),
        ("largest_pad_force_n", pad.map(|p| p.peak_pad_force_n)),
        ("largest_pad_force_sleeper", pad.map(|p| p.index as f64)),
        (
            "largest_ballast_force_n",
            ballast.map(|p| p.peak_ballast_force_n),
        ),
        (
            "largest_ballast_force_sleeper",
            ballast.map(|p| p.index as f64),
        ),
        ("m1_displacement_amplitude_m", amplitude(&rec.z1)),
        ("m2_displacement_amplitude_m", amplitude(&rec.z2)),
        ("m1_dominant_frequency_hz", frequency(&rec.z1)),
        ("m2_dominant_frequency_hz", frequency(&rec.z2)),
        ("force_spectrum_peak_hz", s.contact_force_spectrum_peak_hz),
        ("impact_spectrum_peak_hz", s.impact_spectrum_peak_hz),
        (
            "m1_acceleration_spectrum_peak_hz",
            s.wheel_acceleration_spectrum_peak_hz,
        ),
        ("psi_rad", psi),
        ("kam_xi_c", shape.map(|p| p.curve.xi_c)),
        ("kam_n1", shape.map(|p| p.curve.n1)),
        ("kam_n2", shape.map(|p| p.curve.n2)),
        ("kam_l0_m", shape.map(|p| p.curve.l0)),
        ("kam_pulse_rms", shape.map(|p| p.rms)),
        ("kam_f_max_n", methods.map(|m| m.kam)),
        (
            "kam_in_domain",
            methods.map(|m| f64::from(u8::from(m.kam_in_domain))),
        ),
        ("hertz_drop_n", methods.map(|m| m.hertz_drop)),
        ("hertz_drop_capped_n", methods.map(|m| m.hertz_drop_capped)),
        ("jenkins_p1_n", methods.and_then(|m| m.jenkins_p1)),
        ("jenkins_p2_n", methods.and_then(|m| m.jenkins_p2)),
        ("newton_iterations_mean", v(s.newton_iterations_mean)),
        ("newton_iterations_max", v(s.newton_iterations_max as f64)),
        ("refactorisations", v(s.refactorisations as f64)),
        ("steps", v(s.steps as f64)),
        ("placement_runs", v(runs as f64)),
        ("wall_time_s", v(wall)),
        ("lockstep_steps", v(s.lockstep_steps as f64)),
    ];
    debug_assert_eq!(pairs.len(), OUTPUTS.len());
    pairs
        .into_iter()
        .map(|(k, x)| (k.to_string(), x.filter(|x| x.is_finite())))
        .collect()
}
