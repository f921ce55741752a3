//! `vtrack spectrum DIR`: the spectrum of any channel of a finished run (a time-series column or
//! one sleeper's pad force) over a chosen time window — the one-sided amplitude spectrum under
//! a rectangular or Hann window (amplitude of the equivalent sinusoid, `vtrack_core::spectrum`)
//! and, on request, a Welch power spectral density. Writes a table and a plot into
//! `DIR/spectra/` and prints the largest peaks.

use crate::error::{Error, Result};
use crate::report::Figure;
use std::fmt;
use std::path::{Path, PathBuf};
use vtrack_core::spectrum::{welch_psd, windowed_amplitude_spectrum, Window};
use vtrack_io::run_dir::{read_table, write_atomic, SPECTRUM_TABLE_MAX_HZ};
use vtrack_io::table::{num, Table};

/// What to analyse (the options of `vtrack spectrum`).
#[derive(Clone, Debug)]
pub struct Request {
    /// A time-series column (contact_force_n, a1_m_s2, rail_deflection_m, ...) or a
    /// sleeper's pad force sleeper_J_n.
    pub channel: String,
    /// Start of the time window, s (default: the start of the run).
    pub from_s: Option<f64>,
    /// End of the time window, s (default: the end of the run).
    pub to_s: Option<f64>,
    /// Data window.
    pub window: Window,
    /// Welch PSD with segments of this length, s, overlapping by half (instead of the
    /// amplitude spectrum in the table and plot).
    pub welch_segment_s: Option<f64>,
    /// Highest frequency plotted and searched for peaks, Hz.
    pub max_hz: f64,
    /// Number of peaks printed.
    pub peaks: usize,
    /// Smallest distance between two listed peaks, octaves (0: every local maximum; the
    /// default, a third of an octave, lists one line per resonance).
    pub peak_separation_octaves: f64,
}

impl Default for Request {
    fn default() -> Self {
        Request {
            channel: "contact_force_n".into(),
            from_s: None,
            to_s: None,
            window: Window::Hann,
            welch_segment_s: None,
            max_hz: 3000.0,
            peaks: 5,
            peak_separation_octaves: 1.0 / 3.0,
        }
    }
}

/// Unit of a channel from its name's suffix, and the unit and factor the plots use.
pub fn channel_unit(name: &str) -> (&'static str, &'static str, f64) {
    if name == "creepage" {
        ("-", "-", 1.0)
    } else if name.ends_with("_m_s2") {
        ("m/s²", "m/s²", 1.0)
    } else if name.ends_with("_m_s") {
        ("m/s", "m/s", 1.0)
    } else if name.ends_with("_n_m") {
        ("N m", "kN m", 1e-3)
    } else if name.ends_with("_n") {
        ("N", "kN", 1e-3)
    } else if name.ends_with("_m") {
        ("m", "mm", 1e3)
    } else {
        ("-", "-", 1.0)
    }
}

/// The result of an analysis: the table written, the plot, and the peaks (Hz, channel units).
pub struct Analysis {
    pub file_stem: String,
    pub table: Table,
    pub figure: Figure,
    pub peaks: Vec<(f64, f64)>,
    pub samples: usize,
    pub dt_s: f64,
    pub window_s: [f64; 2],
    pub window_name: &'static str,
}

/// The channel's samples and time step: from the time series, or `sleeper_J_n` from the pad
/// forces. Sampling must be uniform.
fn channel(dir: &Path, name: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let ts = read_table(dir, "timeseries")?;
    let table = if ts.column(name).is_some() {
        ts
    } else {
        // A point track (or a hand-made folder) may have no pad forces.
        let pads = read_table(dir, "pad_forces").unwrap_or(Table {
            names: vec!["time_s".into()],
            columns: vec![Vec::new()],
        });
        if pads.column(name).is_none() {
            let mut all: Vec<&str> = ts.names.iter().map(String::as_str).collect();
            all.retain(|c| *c != "time_s");
            let sleepers = match pads.names.len() {
                0 | 1 => String::new(),
                n => format!(" or sleeper_J_n (J = 0..{})", n - 2),
            };
            return Err(Error::usage(format!(
                "--channel = {name}: no such column; allowed: {}{sleepers}",
                all.join(", ")
            )));
        }
        pads
    };
    let t = table
        .column("time_s")
        .ok_or_else(|| Error::usage("the table has no time_s column"))?;
    Ok((t.to_vec(), table.column(name).unwrap().to_vec()))
}

/// Most peaks listed (a spectrum of the default window has a few thousand lines).
const MAX_PEAKS: usize = 10_000;

pub fn analyse(dir: &Path, q: &Request) -> Result<Analysis> {
    if q.peaks > MAX_PEAKS {
        return Err(Error::usage(format!(
            "--peaks = {}: allowed [0, {MAX_PEAKS}]",
            q.peaks
        )));
    }
    if !(q.max_hz.is_finite() && q.max_hz > 0.0) {
        return Err(Error::usage(format!(
            "--max-hz = {}: allowed > 0 Hz",
            q.max_hz
        )));
    }
    if !(q.peak_separation_octaves.is_finite() && q.peak_separation_octaves >= 0.0) {
        return Err(Error::usage(format!(
            "--peak-separation-octaves = {}: allowed >= 0",
            q.peak_separation_octaves
        )));
    }
    let window = q.window;
    let (t, x) = channel(dir, &q.channel)?;
    if t.len() < 4 {
        return Err(Error::usage(format!(
            "--channel = {}: only {} samples",
            q.channel,
            t.len()
        )));
    }
    let (t_first, t_last) = (t[0], t[t.len() - 1]);
    let a = q.from_s.unwrap_or(t_first);
    let b = q.to_s.unwrap_or(t_last);
    if !(a.is_finite() && b.is_finite() && a >= t_first - 1e-12 && b <= t_last + 1e-12 && b > a) {
        return Err(Error::usage(format!(
            "--from-s = {a}, --to-s = {b}: allowed {t_first} <= from < to <= {t_last} s (the run's time range)"
        )));
    }
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= a - 1e-12 && t[i] <= b + 1e-12)
        .collect();
    if idx.len() < 8 {
        return Err(Error::usage(format!(
            "the window {a}–{b} s holds {} samples; at least 8 are needed",
            idx.len()
        )));
    }
    let (i0, i1) = (idx[0], idx[idx.len() - 1]);
    let dt = (t[i1] - t[i0]) / (i1 - i0) as f64;
    // The time series is written at a fixed output interval; anything else would make the
    // FFT frequencies wrong.
    if let Some(i) = (i0 + 1..=i1).find(|&i| ((t[i] - t[i - 1]) - dt).abs() > 1e-3 * dt) {
        return Err(Error::usage(format!(
            "samples are not uniform in time near t = {} s (step {} s, expected {dt} s)",
            t[i],
            t[i] - t[i - 1]
        )));
    }
    let x = &x[i0..=i1];
    let spec = windowed_amplitude_spectrum(x, dt, window);
    let (unit, plot_unit, k) = channel_unit(&q.channel);
    let mut peaks = spec.peaks(
        vtrack_core::results::PEAK_SEARCH_MIN_HZ,
        q.max_hz,
        q.peaks,
        q.peak_separation_octaves,
    );
    // Ripples of rounding noise (a clean synthetic signal) are not peaks.
    let top = peaks.first().map_or(0.0, |p| p.1);
    peaks.retain(|p| p.1 >= 1e-6 * top);
    let wname = match window {
        Window::Hann => "Hann",
        Window::Rectangular => "rectangular",
    };
    let mut names = vec![
        "frequency_hz".to_string(),
        format!("amplitude_{}", unit_suffix(unit)),
    ];
    let mut columns = vec![spec.frequency.clone(), spec.amplitude.clone()];
    let mut figure = Figure::new(
        &format!(
            "Amplitude spectrum of {}, {:.4}–{:.4} s, {wname} window",
            q.channel, t[i0], t[i1]
        ),
        "frequency, Hz",
        &format!("amplitude, {plot_unit}"),
    );
    let (fx, fy): (Vec<f64>, Vec<f64>) = spec
        .frequency
        .iter()
        .zip(&spec.amplitude)
        .filter(|(f, _)| **f <= q.max_hz)
        .map(|(f, v)| (*f, v * k))
        .unzip();
    figure = figure.line(&q.channel, fx, fy);
    for (f, v) in peaks.iter().take(3) {
        figure
            .markers
            .push((*f, v * k, format!("{f:.0} Hz, {:.3} {plot_unit}", v * k)));
    }
    let mut stem = format!(
        "{}_{:.4}-{:.4}s_{}",
        q.channel,
        t[i0],
        t[i1],
        wname.to_lowercase()
    );
    if let Some(seg_s) = q.welch_segment_s {
        let seg = (seg_s / dt).round() as usize;
        if !(seg_s.is_finite() && seg >= 8 && seg <= x.len()) {
            return Err(Error::usage(format!(
                "--welch-segment-s = {seg_s}: allowed {} to {} s (8 samples to the whole window)",
                8.0 * dt,
                x.len() as f64 * dt
            )));
        }
        let psd = welch_psd(x, dt, seg, window);
        // With a PSD requested the table and plot are the PSD's (its own, coarser frequency
        // grid); the printed peaks stay those of the amplitude spectrum.
        names = vec![
            "frequency_hz".into(),
            format!("psd_{}2_per_hz", unit_suffix(unit)),
        ];
        columns = vec![psd.frequency.clone(), psd.amplitude.clone()];
        let (px, py): (Vec<f64>, Vec<f64>) = psd
            .frequency
            .iter()
            .zip(&psd.amplitude)
            .filter(|(f, p)| **f > 0.0 && **f <= q.max_hz && **p > 0.0)
            .map(|(f, p)| (*f, 10.0 * p.log10()))
            .unzip();
        figure = Figure::new(
            &format!(
                "Welch PSD of {}, {:.4}–{:.4} s, {seg}-sample {wname} segments",
                q.channel, t[i0], t[i1]
            ),
            "frequency, Hz",
            &if unit.contains('/') {
                format!("PSD, dB re 1 ({unit})²/Hz")
            } else {
                format!("PSD, dB re 1 {unit}²/Hz")
            },
        )
        .line(&q.channel, px, py);
        stem.push_str(&format!("_welch{seg}"));
    }
    Ok(Analysis {
        file_stem: stem,
        table: Table { names, columns },
        figure,
        peaks,
        samples: x.len(),
        dt_s: dt,
        window_s: [t[i0], t[i1]],
        window_name: wname,
    })
}

fn unit_suffix(unit: &str) -> &'static str {
    match unit {
        "N" => "n",
        "m" => "m",
        "m/s" => "m_s",
        "m/s²" => "m_s2",
        "N m" => "n_m",
        _ => "1",
    }
}

/// Runs the analysis and writes `DIR/spectra/STEM.csv|svg|png`.
pub fn run(dir: &Path, q: &Request) -> Result<Written> {
    let an = analyse(dir, q)?;
    let out = dir.join("spectra");
    std::fs::create_dir_all(&out).map_err(|e| Error::create(&out, e))?;
    // Only up to the frequency the model resolves; the full table would be mostly noise.
    let keep: Vec<usize> = (0..an.table.rows())
        .filter(|&i| an.table.columns[0][i] <= SPECTRUM_TABLE_MAX_HZ)
        .collect();
    let table = Table {
        names: an.table.names.clone(),
        columns: an
            .table
            .columns
            .iter()
            .map(|c| keep.iter().map(|&i| c[i]).collect())
            .collect(),
    };
    let stem = &an.file_stem;
    vtrack_io::run_dir::record(
        dir,
        &["csv", "svg", "png"].map(|x| format!("spectra/{stem}.{x}")),
    )?;
    write_atomic(
        &out,
        &format!("{}.csv", an.file_stem),
        table.to_csv().as_bytes(),
    )?;
    crate::report::write_figure(&out, &an.file_stem, &an.figure)?;
    Ok(Written {
        analysis: an,
        request: q.clone(),
        folder: out,
    })
}

/// A spectrum written into `DIR/spectra/`.
pub struct Written {
    pub analysis: Analysis,
    pub request: Request,
    pub folder: PathBuf,
}

impl fmt::Display for Written {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (an, q) = (&self.analysis, &self.request);
        let (unit, _, _) = channel_unit(&q.channel);
        writeln!(
            f,
            "{}: {} samples every {} s from {} to {} s; resolution {:.2} Hz",
            q.channel,
            an.samples,
            num(an.dt_s),
            an.window_s[0],
            an.window_s[1],
            1.0 / (an.samples as f64 * an.dt_s)
        )?;
        writeln!(
            f,
            "largest peaks of the amplitude spectrum ({}) up to {} Hz:",
            an.window_name, q.max_hz
        )?;
        for (fr, a) in &an.peaks {
            writeln!(f, "  {fr:>10.1} Hz  {:>12.5e} {unit}", a)?;
        }
        writeln!(
            f,
            "wrote {}/{}.csv, .svg, .png",
            self.folder.display(),
            an.file_stem
        )
    }
}
