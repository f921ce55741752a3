//! One-sided amplitude spectra (MODEL.md §8).
//!
//! Normalisation: the signal minus its mean, rectangular window, A(f_k) = (2/N)|X_k| for k ≥ 1,
//! where X_k = Σ_n x_n e^{−2πikn/N}; a sinusoid of amplitude A at a bin frequency appears with
//! height A ("amplitude of the equivalent sinusoid"). f_k = k/(N Δt).

use rustfft::{num_complex::Complex64, FftPlanner};

/// Frequencies (Hz) and amplitudes (signal units) up to Nyquist.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Spectrum {
    pub frequency: Vec<f64>,
    pub amplitude: Vec<f64>,
}

impl Spectrum {
    /// Largest amplitude above `f_min` Hz: (frequency, amplitude).
    pub fn peak_above(&self, f_min: f64) -> Option<(f64, f64)> {
        self.frequency
            .iter()
            .zip(&self.amplitude)
            .filter(|(f, _)| **f > f_min)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(f, a)| (*f, *a))
    }

    /// The `count` largest local maxima in (`f_min`, `f_max`] Hz, largest first:
    /// (frequency, value). A bin is a local maximum when it exceeds its left neighbour and is
    /// not exceeded by its right one. A maximum less than `octaves` from a larger one already
    /// taken (|log₂(f/f′)| < octaves) is left out: a periodic excitation, a flat hitting once
    /// per wheel turn, makes a comb of lines under one resonance, and a third of an octave
    /// keeps one line per resonance.
    pub fn peaks(&self, f_min: f64, f_max: f64, count: usize, octaves: f64) -> Vec<(f64, f64)> {
        let a = &self.amplitude;
        let mut candidates: Vec<(f64, f64)> = (1..a.len().saturating_sub(1))
            .filter(|&k| {
                let f = self.frequency[k];
                f > f_min && f <= f_max && a[k] > a[k - 1] && a[k] >= a[k + 1]
            })
            .map(|k| (self.frequency[k], a[k]))
            .collect();
        candidates.sort_by(|x, y| y.1.total_cmp(&x.1));
        // `count` is the caller's (a command-line number): never reserve more than exists.
        let mut p: Vec<(f64, f64)> = Vec::with_capacity(count.min(candidates.len()));
        for c in candidates {
            if p.len() == count {
                break;
            }
            if p.iter().all(|q| (q.0 / c.0).log2().abs() >= octaves) {
                p.push(c);
            }
        }
        p
    }
}

/// Amplitude spectrum of samples `x` taken every `dt` seconds (rectangular window).
pub fn amplitude_spectrum(x: &[f64], dt: f64) -> Spectrum {
    windowed_amplitude_spectrum(x, dt, Window::Rectangular)
}

/// A data window for spectra.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Window {
    Rectangular,
    /// Hann: w_n = ½(1 − cos 2πn/N); coherent gain ½, noise bandwidth 1.5 bins.
    Hann,
}

impl Window {
    fn weights(self, n: usize) -> Vec<f64> {
        match self {
            Window::Rectangular => vec![1.0; n],
            // Periodic Hann (DFT-even): exact ½ coherent gain and bin-centred sidelobes.
            Window::Hann => (0..n)
                .map(|i| 0.5 * (1.0 - (std::f64::consts::TAU * i as f64 / n as f64).cos()))
                .collect(),
        }
    }
}

/// One-sided amplitude spectrum of `x` (mean removed) under a window, corrected by the
/// window's coherent gain Σw/N so that a sinusoid of amplitude A at a bin frequency shows A:
/// A(f_k) = 2|Σ w_n x_n e^{−2πikn/N}| / Σ w_n.
pub fn windowed_amplitude_spectrum(x: &[f64], dt: f64, window: Window) -> Spectrum {
    let n = x.len();
    if n < 2 {
        return Spectrum::default();
    }
    let w = window.weights(n);
    let mean = x.iter().sum::<f64>() / n as f64;
    let sw: f64 = w.iter().sum();
    let mut buf: Vec<Complex64> = x
        .iter()
        .zip(&w)
        .map(|(&v, &wi)| Complex64::new((v - mean) * wi, 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let half = n / 2;
    let mut s = Spectrum {
        frequency: Vec::with_capacity(half + 1),
        amplitude: Vec::with_capacity(half + 1),
    };
    for (k, c) in buf.iter().enumerate().take(half + 1) {
        s.frequency.push(k as f64 / (n as f64 * dt));
        let scale = if k == 0 || (n.is_multiple_of(2) && k == half) {
            1.0
        } else {
            2.0
        };
        s.amplitude.push(scale * c.norm() / sw);
    }
    s
}

/// Welch estimate of the one-sided power spectral density (units²/Hz): segments of `segment`
/// samples overlapping by half, each detrended (mean removed) and windowed, their periodograms
/// averaged. Normalised so that Σ PSD Δf equals the mean square of the signal (Parseval).
/// `Spectrum::amplitude` holds the PSD values.
pub fn welch_psd(x: &[f64], dt: f64, segment: usize, window: Window) -> Spectrum {
    let seg = segment.min(x.len());
    if seg < 2 {
        return Spectrum::default();
    }
    let w = window.weights(seg);
    let u: f64 = w.iter().map(|v| v * v).sum();
    let fft = FftPlanner::new().plan_fft_forward(seg);
    let step = (seg / 2).max(1);
    let half = seg / 2;
    let mut acc = vec![0.0; half + 1];
    let mut count = 0;
    let mut start = 0;
    let mut buf = vec![Complex64::new(0.0, 0.0); seg];
    while start + seg <= x.len() {
        let part = &x[start..start + seg];
        let mean = part.iter().sum::<f64>() / seg as f64;
        for i in 0..seg {
            buf[i] = Complex64::new((part[i] - mean) * w[i], 0.0);
        }
        fft.process(&mut buf);
        for (k, a) in acc.iter_mut().enumerate() {
            let scale = if k == 0 || (seg.is_multiple_of(2) && k == half) {
                1.0
            } else {
                2.0
            };
            *a += scale * buf[k].norm_sqr() * dt / u;
        }
        count += 1;
        start += step;
    }
    let fs = 1.0 / dt;
    Spectrum {
        frequency: (0..=half).map(|k| k as f64 * fs / seg as f64).collect(),
        amplitude: acc.into_iter().map(|a| a / count.max(1) as f64).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn hann_window_keeps_amplitudes_and_suppresses_leakage() {
        // 400.5 Hz sits between bins: the rectangular window leaks (−3.9 dB at worst, and
        // skirts far out), the Hann window keeps the peak within its 1.42 dB scalloping loss
        // and the far skirts small. On a bin both give the amplitude exactly.
        let dt = 1e-4;
        let n = 1000;
        let on: Vec<f64> = (0..n)
            .map(|i| 25.0 * (TAU * 400.0 * i as f64 * dt).sin())
            .collect();
        let s = windowed_amplitude_spectrum(&on, dt, Window::Hann);
        assert!((s.amplitude[40] - 25.0).abs() < 1e-9);
        let off: Vec<f64> = (0..n)
            .map(|i| 25.0 * (TAU * 405.0 * i as f64 * dt).sin())
            .collect();
        let (r, h) = (
            amplitude_spectrum(&off, dt),
            windowed_amplitude_spectrum(&off, dt, Window::Hann),
        );
        let peak_h = h.amplitude[40].max(h.amplitude[41]);
        assert!(peak_h > 25.0 * 10f64.powf(-1.43 / 20.0), "{peak_h}");
        // Hann sidelobes fall as 1/k³, rectangular ones as 1/k: 30 bins away the ratio is of
        // order 1/k² ≈ 1e-3 (measured 1.5e-3).
        assert!(
            h.amplitude[70] < 3e-3 * r.amplitude[70],
            "{} vs {}",
            h.amplitude[70],
            r.amplitude[70]
        );
    }

    #[test]
    fn welch_psd_of_white_noise_and_of_a_sinusoid() {
        // White noise of variance σ² sampled at fs has the flat one-sided PSD 2σ²/fs; the
        // integral of any PSD is the mean square (σ² + A²/2 for an added sinusoid).
        let (dt, n) = (1e-3, 200_000);
        let mut rng = crate::irregularity::SplitMix64::new(5);
        let sigma = 0.5;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                // Box–Muller.
                let (u1, u2) = (rng.next_f64().max(1e-300), rng.next_f64());
                sigma * (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
                    + 2.0 * (TAU * 125.0 * i as f64 * dt).sin()
            })
            .collect();
        let p = welch_psd(&x, dt, 1000, Window::Hann);
        let df = p.frequency[1] - p.frequency[0];
        let level = 2.0 * sigma * sigma * dt;
        let mid: Vec<f64> = p
            .frequency
            .iter()
            .zip(&p.amplitude)
            .filter(|(f, _)| **f > 200.0 && **f < 450.0)
            .map(|(_, a)| *a)
            .collect();
        let mean = mid.iter().sum::<f64>() / mid.len() as f64;
        assert!(
            (mean / level - 1.0).abs() < 0.03,
            "noise PSD {mean:e} vs {level:e}"
        );
        let total: f64 = p.amplitude.iter().sum::<f64>() * df;
        let expect = sigma * sigma + 2.0 * 2.0 / 2.0;
        assert!(
            (total / expect - 1.0).abs() < 0.02,
            "∫PSD = {total} vs {expect}"
        );
        assert_eq!(p.peak_above(20.0).unwrap().0, 125.0);
    }

    #[test]
    fn peaks_are_the_local_maxima_largest_first() {
        // Three sinusoids on bins (N = 1000, Δt = 1e-4 s: bins every 10 Hz) with amplitudes
        // 3, 1 and 2: the Hann spectrum has its maxima exactly at their frequencies.
        let (n, dt) = (1000, 1e-4);
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                3.0 * (TAU * 500.0 * t).sin()
                    + (TAU * 1200.0 * t).sin()
                    + 2.0 * (TAU * 2500.0 * t).cos()
            })
            .collect();
        let s = windowed_amplitude_spectrum(&x, dt, Window::Hann);
        let p = s.peaks(20.0, 5000.0, 3, 0.0);
        assert_eq!(p.len(), 3);
        for ((f, a), (fe, ae)) in p.iter().zip([(500.0, 3.0), (2500.0, 2.0), (1200.0, 1.0)]) {
            assert!((f - fe).abs() < 1e-9 && (a - ae).abs() < 1e-9, "{f} {a}");
        }
        // The band limit excludes what lies outside it.
        assert_eq!(s.peaks(600.0, 2000.0, 5, 0.0)[0].0, 1200.0);
        // A comb of lines 20 Hz apart (every other bin) under one resonance at 1 kHz, amplitudes
        // 1 2 3 4 5 4 3 2 1, and a 2.5 tone at 300 Hz. Every line is a local maximum; a third
        // of an octave (1000 ± 26 %) keeps one line of the comb.
        let comb: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                (0..9)
                    .map(|j| {
                        let f = 920.0 + 20.0 * j as f64;
                        (5.0 - (j as f64 - 4.0).abs()) * (TAU * f * t).sin()
                    })
                    .sum::<f64>()
                    + 2.5 * (TAU * 300.0 * t).sin()
            })
            .collect();
        let s = windowed_amplitude_spectrum(&comb, dt, Window::Rectangular);
        let p = s.peaks(20.0, 5000.0, 2, 1.0 / 3.0);
        assert_eq!(p.len(), 2);
        assert!((p[0].0 - 1000.0).abs() < 1e-9 && (p[0].1 - 5.0).abs() < 1e-9);
        assert!((p[1].0 - 300.0).abs() < 1e-9 && (p[1].1 - 2.5).abs() < 1e-9);
        // Without the separation the second is a line of the comb (980 or 1020 Hz, amplitude 4).
        let p = s.peaks(20.0, 5000.0, 2, 0.0);
        assert!(((p[1].0 - 1000.0).abs() - 20.0).abs() < 1e-9 && (p[1].1 - 4.0).abs() < 1e-9);
    }

    #[test]
    fn sinusoids_on_bins_give_their_amplitudes() {
        // 0.1 s at 10 kHz: bins every 10 Hz; 500 Hz (A = 40) and 1000 Hz (A = 3) are on bins.
        let dt = 1e-4;
        let x: Vec<f64> = (0..1000)
            .map(|i| {
                let t = i as f64 * dt;
                7.0 + 40.0 * (TAU * 500.0 * t).sin() + 3.0 * (TAU * 1000.0 * t + 0.3).cos()
            })
            .collect();
        let s = amplitude_spectrum(&x, dt);
        let at = |f: f64| s.amplitude[(f / 10.0).round() as usize];
        assert!((at(500.0) - 40.0).abs() < 1e-9);
        assert!((at(1000.0) - 3.0).abs() < 1e-9);
        assert!(s.amplitude[0].abs() < 1e-9, "mean removed");
        assert_eq!(s.peak_above(20.0).unwrap().0, 500.0);
    }
}
