//! The figures of a run (issue 4, first part): contact force with losses, a zoom on the largest
//! impact, wheel and rail displacement under the wheel there, pad forces around it, peak pad
//! forces along the track, spectra with their peaks, and the longitudinal quantities. Axes in
//! the units engineers read: kN, mm, ms, Hz.

use crate::report::plot::Figure;
use vtrack_core::results::{RunResults, PEAK_SEARCH_MIN_HZ};
use vtrack_core::spectrum::amplitude_spectrum;

/// Half-width of the impact zoom, s.
const ZOOM: f64 = 0.005;
/// Highest frequency shown in the spectra, Hz.
const SPECTRUM_MAX_HZ: f64 = 3000.0;

fn column(r: &RunResults, name: &str) -> Vec<f64> {
    r.series.column(name).unwrap_or_default()
}

fn scaled(v: &[f64], k: f64) -> Vec<f64> {
    v.iter().map(|x| x * k).collect()
}

/// Samples of (x, y) with x in [a, b], x shifted by `shift` and scaled by `kx`.
fn window(
    x: &[f64],
    y: &[f64],
    a: f64,
    b: f64,
    shift: f64,
    kx: f64,
    ky: f64,
) -> (Vec<f64>, Vec<f64>) {
    x.iter()
        .zip(y)
        .filter(|(t, _)| **t >= a && **t <= b)
        .map(|(t, v)| ((t - shift) * kx, v * ky))
        .unzip()
}

/// Every figure of the run, as (file stem, figure).
pub fn figures(r: &RunResults) -> Vec<(&'static str, Figure)> {
    let s = &r.summary;
    let t = column(r, "time_s");
    let force = column(r, "contact_force_n");
    let mut out = Vec::new();

    let mut f = Figure::new("Contact force", "time, s", "contact force, kN").line(
        "leading wheel",
        t.clone(),
        scaled(&force, 1e-3),
    );
    let second = column(r, "contact_force_2_n");
    if second.iter().any(|v| *v != 0.0) {
        f = f.line("trailing wheel", t.clone(), scaled(&second, 1e-3));
    }
    f.spans = s
        .contact_losses
        .iter()
        .map(|l| (l.start_s, l.end_s))
        .collect();
    f.span_label = Some("contact loss".into());
    out.push(("contact_force", f));

    // Zoom on the largest impact (or the force peak without flats), time in ms from it.
    let tc = s
        .largest_impact()
        .map_or(s.peak_contact_force_time_s, |i| i.time_s);
    let (zx, zy) = window(&t, &force, tc - ZOOM, tc + ZOOM, tc, 1e3, 1e-3);
    let mut f = Figure::new(
        &format!("Largest impact, t = {tc:.4} s"),
        "time from the impact, ms",
        "contact force, kN",
    )
    .line("contact force", zx, zy);
    f.spans = s
        .contact_losses
        .iter()
        .filter(|l| l.end_s > tc - ZOOM && l.start_s < tc + ZOOM)
        .map(|l| ((l.start_s - tc) * 1e3, (l.end_s - tc) * 1e3))
        .collect();
    f.span_label = Some("contact loss".into());
    out.push(("impact_zoom", f));

    let z1 = column(r, "z1_m");
    let w = column(r, "rail_deflection_m");
    let (ax, az) = window(&t, &z1, tc - ZOOM, tc + ZOOM, tc, 1e3, 1e3);
    let (_, aw) = window(&t, &w, tc - ZOOM, tc + ZOOM, tc, 1e3, 1e3);
    out.push((
        "displacements",
        Figure::new(
            "Wheel and rail under the wheel at the largest impact",
            "time from the impact, ms",
            "vertical displacement, mm",
        )
        .line("wheel centre z1", ax.clone(), az)
        .line("rail under the wheel", ax, aw),
    ));

    // Pad forces of the sleepers around the impact.
    let ns = s.sleepers.last().map_or(0, |p| p.index + 1);
    if ns > 0 && r.sleeper_count > 0 {
        let near = s.largest_impact().map_or(ns / 2, |i| i.nearest_sleeper);
        let mut f = Figure::new(
            "Force through the pads into the sleepers around the largest impact",
            "time from the impact, ms",
            "pad force, kN",
        );
        for j in near.saturating_sub(3)..=(near + 3).min(ns - 1) {
            // The rows where the sleeper was in the model (all of them without a window).
            let (times, col): (Vec<f64>, Vec<f64>) = (0..r.pad_times.len())
                .filter_map(|i| r.pad_force(i, j).map(|f| (r.pad_times[i], f)))
                .unzip();
            let (x, y) = window(
                &times,
                &col,
                tc - 2.0 * ZOOM,
                tc + 2.0 * ZOOM,
                tc,
                1e3,
                1e-3,
            );
            f = f.line(&format!("sleeper {j}"), x, y);
        }
        out.push(("pad_forces", f));
        let x: Vec<f64> = s.sleepers.iter().map(|p| p.x_m).collect();
        out.push((
            "sleeper_peaks",
            Figure::new(
                "Pad forces along the track",
                "position along the rail, m",
                "pad force, kN",
            )
            .line(
                "peak",
                x.clone(),
                s.sleepers
                    .iter()
                    .map(|p| p.peak_pad_force_n * 1e-3)
                    .collect(),
            )
            .line(
                "static",
                x.clone(),
                s.sleepers
                    .iter()
                    .map(|p| p.static_pad_force_n * 1e-3)
                    .collect(),
            )
            .line(
                "peak into the ballast",
                x,
                s.sleepers
                    .iter()
                    .map(|p| p.peak_ballast_force_n * 1e-3)
                    .collect(),
            ),
        ));
    }

    let cut = |f: &[f64], a: &[f64], k: f64| -> (Vec<f64>, Vec<f64>) {
        f.iter()
            .zip(a)
            .filter(|(x, _)| **x <= SPECTRUM_MAX_HZ)
            .map(|(x, y)| (*x, y * k))
            .unzip()
    };
    let (fx, fy) = cut(
        &r.spectrum_force.frequency,
        &r.spectrum_force.amplitude,
        1e-3,
    );
    let (ix, iy) = cut(
        &r.impact_spectrum_force.frequency,
        &r.impact_spectrum_force.amplitude,
        1e-3,
    );
    let mut f = Figure::new(
        "Amplitude spectrum of the contact force",
        "frequency, Hz",
        "amplitude, kN",
    )
    .line("whole run", fx, fy)
    .line("10 ms around the largest impact", ix, iy);
    if let (Some(hz), Some(n)) = (
        s.contact_force_spectrum_peak_hz,
        s.contact_force_spectrum_peak_n,
    ) {
        f.markers
            .push((hz, n * 1e-3, format!("{hz:.0} Hz, {:.1} kN", n * 1e-3)));
    }
    if let (Some(hz), Some(n)) = (s.impact_spectrum_peak_hz, s.impact_spectrum_peak_n) {
        f.markers
            .push((hz, n * 1e-3, format!("{hz:.0} Hz, {:.1} kN", n * 1e-3)));
    }
    out.push(("spectrum_force", f));
    let (ax, ay) = cut(
        &r.spectrum_acceleration.frequency,
        &r.spectrum_acceleration.amplitude,
        1.0,
    );
    let mut f = Figure::new(
        "Amplitude spectrum of the wheel (m1) and wheelset (m2) accelerations",
        "frequency, Hz",
        "amplitude, m/s²",
    )
    .line("contact mass m1, whole run", ax, ay);
    if let (Some(hz), Some(a)) = (
        s.wheel_acceleration_spectrum_peak_hz,
        s.wheel_acceleration_spectrum_peak_m_s2,
    ) {
        f.markers.push((hz, a, format!("m1: {hz:.0} Hz")));
    }
    // The wheelset's spectrum from the time series (at the output interval): the vehicles
    // without a separate wheelset mass have a2 = 0 and no such line.
    let a2 = column(r, "a2_m_s2");
    if t.len() > 2 && a2.iter().any(|v| *v != 0.0) {
        let spec = amplitude_spectrum(&a2, t[1] - t[0]);
        let (x, y) = cut(&spec.frequency, &spec.amplitude, 1.0);
        f = f.line("wheelset m2, whole run", x, y);
        if let Some((hz, a)) = spec.peak_above(PEAK_SEARCH_MIN_HZ) {
            f.markers.push((hz, a, format!("m2: {hz:.0} Hz")));
        }
    }
    out.push(("spectrum_acceleration", f));

    for (stem, col, title, label, k) in [
        (
            "sliding_velocity",
            "sliding_velocity_m_s",
            "Sliding velocity (force-weighted over the patch)",
            "sliding velocity, m/s",
            1.0,
        ),
        (
            "creepage",
            "creepage",
            "Longitudinal creepage",
            "creepage, -",
            1.0,
        ),
        (
            "friction_force",
            "friction_force_n",
            "Friction force on the wheel",
            "friction force, kN",
            1e-3,
        ),
        (
            "friction_torque",
            "friction_torque_n_m",
            "Torque of the friction forces about the axle",
            "torque, kN m",
            1e-3,
        ),
    ] {
        out.push((
            stem,
            Figure::new(title, "time, s", label).line(col, t.clone(), scaled(&column(r, col), k)),
        ));
    }
    out
}
