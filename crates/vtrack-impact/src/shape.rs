//! The KAM curve of one full-model impact (reading R3's first step, MODEL.md §9).
//!
//! The impact pulse is the interval around the peak where the contact force exceeds its
//! static value: it starts at the last up-crossing of F_stat before the peak (the wheel
//! lands or the unloading over the flat ends) and ends at the first down-crossing after it.
//! Then L0 = V (t_end − t_start), ξ_C = (t_peak − t_start)/(t_end − t_start), and the
//! exponents make the zone impulses of the curve equal the measured ones:
//! n1 = F_max T ξ_C / J1 − 1, n2 = F_max T (1 − ξ_C) / J2 − 1 (MODEL.md §9: J1, J2).

use crate::kam::KamCurve;

/// The fitted curve of one impact and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactShape {
    pub curve: KamCurve,
    /// Time of the pulse's start and of its peak, s.
    pub t_start: f64,
    pub t_peak: f64,
    /// RMS of the curve minus the measured force over the pulse, relative to F_max.
    pub rms: f64,
}

/// Fits the KAM curve to the pulse around `peak` of a force history sampled every `dt`.
/// None when the pulse is not resolved (fewer than 4 samples, or F at the peak ≤ F_stat).
pub fn fit_pulse(
    force: &[f64],
    dt: f64,
    f_static: f64,
    speed: f64,
    peak: usize,
) -> Option<ImpactShape> {
    if peak >= force.len() || force[peak] <= f_static || speed <= 0.0 {
        return None;
    }
    let mut i0 = peak;
    while i0 > 0 && force[i0 - 1] > f_static {
        i0 -= 1;
    }
    let mut i1 = peak;
    while i1 + 1 < force.len() && force[i1 + 1] > f_static {
        i1 += 1;
    }
    if i1 - i0 < 3 {
        return None;
    }
    // Crossing times by linear interpolation between the samples either side.
    let cross = |a: usize, b: usize| {
        let (fa, fb) = (force[a] - f_static, force[b] - f_static);
        a as f64 + fa / (fa - fb) * (b as f64 - a as f64)
    };
    let s0 = if i0 > 0 { cross(i0 - 1, i0) } else { 0.0 };
    let s1 = if i1 + 1 < force.len() {
        cross(i1, i1 + 1)
    } else {
        i1 as f64
    };
    let f_max = force[peak] - f_static;
    let total = (s1 - s0) * dt;
    let xi_c = ((peak as f64 - s0) / (s1 - s0)).clamp(1e-3, 0.999);
    // Trapezoidal zone impulses of the force above static, the crossings included.
    let (mut j1, mut j2) = (0.0, 0.0);
    let above = |i: usize| (force[i] - f_static).max(0.0);
    j1 += 0.5 * above(i0) * (i0 as f64 - s0) * dt;
    for i in i0..peak {
        j1 += 0.5 * (above(i) + above(i + 1)) * dt;
    }
    for i in peak..i1 {
        j2 += 0.5 * (above(i) + above(i + 1)) * dt;
    }
    j2 += 0.5 * above(i1) * (s1 - i1 as f64) * dt;
    let n1 = (f_max * total * xi_c / j1 - 1.0).max(0.0);
    let n2 = (f_max * total * (1.0 - xi_c) / j2 - 1.0).max(0.0);
    let curve = KamCurve {
        f_max,
        xi_c,
        n1,
        n2,
        l0: speed * total,
    };
    let mut ss = 0.0;
    for i in i0..=i1 {
        let xi = (i as f64 - s0) / (s1 - s0);
        let e = curve.force(xi) - above(i);
        ss += e * e;
    }
    Some(ImpactShape {
        curve,
        t_start: s0 * dt,
        t_peak: peak as f64 * dt,
        rms: (ss / (i1 - i0 + 1) as f64).sqrt() / f_max,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_sampled_curve() {
        // A KAM curve above a static 100 kN, preceded and followed by unloading: the fit
        // recovers its parameters to the sampling error.
        let k = KamCurve {
            f_max: 3e5,
            xi_c: 0.25,
            n1: 1.4,
            n2: 0.8,
            l0: 0.05,
        };
        let (v, dt) = (20.0, 1e-6);
        let t = k.duration(v);
        let lead = 500;
        let n = (t / dt) as usize;
        let mut f: Vec<f64> = (0..lead).map(|_| 5e4).collect();
        f.extend((0..=n).map(|i| 1e5 + k.force_at(i as f64 * dt, v)));
        f.extend((0..500).map(|_| 8e4));
        let peak = f
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        let s = fit_pulse(&f, dt, 1e5, v, peak).unwrap();
        let c = s.curve;
        assert!((c.f_max / k.f_max - 1.0).abs() < 1e-3, "{c:?}");
        assert!((c.xi_c - k.xi_c).abs() < 2e-3, "{c:?}");
        assert!((c.l0 / k.l0 - 1.0).abs() < 2e-3, "{c:?}");
        assert!(
            (c.n1 - k.n1).abs() < 0.02 && (c.n2 - k.n2).abs() < 0.02,
            "{c:?}"
        );
        assert!(s.rms < 0.01, "{}", s.rms);
        assert!(fit_pulse(&f, dt, 1e6, v, peak).is_none());
    }
}
