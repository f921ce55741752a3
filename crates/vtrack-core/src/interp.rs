//! Cubic Hermite interpolation on one interval, from end values and end slopes: used for the
//! tabulated Fourier tread (MODEL.md §4) and the rail-top profile (§5, seed: "Hermite"); and
//! its shape-preserving piecewise form through data points (PCHIP, Fritsch & Carlson 1980,
//! SIAM J. Numer. Anal. 17(2); slopes by Fritsch & Butland 1984), which never overshoots
//! the data: monotone data give a monotone curve (wayside sizing on a sweep table).

/// Value and derivative d/dt at t ∈ [0, 1] of the cubic with p(0) = y0, p'(0) = m0,
/// p(1) = y1, p'(1) = m1 (slopes per unit t: multiply physical slopes by the interval length).
#[inline]
pub fn cubic_hermite(t: f64, y0: f64, m0: f64, y1: f64, m1: f64) -> (f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * m1;
    let d = (6.0 * t2 - 6.0 * t) * y0
        + (3.0 * t2 - 4.0 * t + 1.0) * m0
        + (-6.0 * t2 + 6.0 * t) * y1
        + (3.0 * t2 - 2.0 * t) * m1;
    (v, d)
}

/// The PCHIP slopes `m` (dy/dx) at the nodes `x` (strictly increasing, ≥ 2) of `y`: zero at
/// a local extremum of the data, the weighted harmonic mean of the neighbouring secants
/// elsewhere; at the ends the non-centred three-point formula, limited to keep the shape
/// (the rule of Moler's `pchip` and SciPy's `PchipInterpolator`). One node (or none) has no
/// secant: its slope is 0, a constant.
pub fn pchip_slopes(x: &[f64], y: &[f64], m: &mut [f64]) {
    let n = x.len().min(y.len()).min(m.len());
    if n < 2 {
        m.iter_mut().for_each(|s| *s = 0.0);
        return;
    }
    let h = |i: usize| x[i + 1] - x[i];
    let d = |i: usize| (y[i + 1] - y[i]) / h(i);
    if n == 2 {
        m[0] = d(0);
        m[1] = d(0);
        return;
    }
    for i in 1..n - 1 {
        let (d0, d1) = (d(i - 1), d(i));
        m[i] = if d0 * d1 <= 0.0 {
            0.0
        } else {
            let (w1, w2) = (2.0 * h(i) + h(i - 1), h(i) + 2.0 * h(i - 1));
            (w1 + w2) / (w1 / d0 + w2 / d1)
        };
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s.signum() != d0.signum() {
            0.0
        } else if d0.signum() != d1.signum() && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    m[0] = end(h(0), h(1), d(0), d(1));
    m[n - 1] = end(h(n - 2), h(n - 3), d(n - 2), d(n - 3));
}

/// The PCHIP curve through (x, y) with slopes m at `xq` (clamped to the nodes' range).
pub fn pchip_eval(x: &[f64], y: &[f64], m: &[f64], xq: f64) -> f64 {
    let n = x.len();
    let xq = xq.clamp(x[0], x[n - 1]);
    let i = x[1..n - 1].partition_point(|&xi| xi <= xq);
    let h = x[i + 1] - x[i];
    cubic_hermite((xq - x[i]) / h, y[i], m[i] * h, y[i + 1], m[i + 1] * h).0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pchip_is_exact_on_lines_and_keeps_monotone_data_monotone() {
        let x = [0.0, 1.0, 2.5, 3.0, 5.0];
        let line: Vec<f64> = x.iter().map(|v| 2.0 - 0.5 * v).collect();
        let mut m = [0.0; 5];
        pchip_slopes(&x, &line, &mut m);
        for q in [0.0, 0.4, 1.7, 2.9, 4.2, 5.0] {
            assert!((pchip_eval(&x, &line, &m, q) - (2.0 - 0.5 * q)).abs() < 1e-14);
        }
        // A step-like monotone set (where a global cubic spline overshoots): no overshoot.
        let y = [0.0, 0.1, 0.2, 5.0, 5.1];
        pchip_slopes(&x, &y, &mut m);
        let mut prev = f64::NEG_INFINITY;
        for k in 0..=500 {
            let v = pchip_eval(&x, &y, &m, 5.0 * k as f64 / 500.0);
            assert!(v >= prev - 1e-15 && (0.0..=5.1).contains(&v), "{k} {v}");
            prev = v;
        }
        // SciPy 1.17.1 PchipInterpolator([0, 1, 2.5, 3, 5], [0, 0.1, 0.2, 5, 5.1]) at 2.0
        // and 4.0 (computed independently): 0.1478698781312261 and 5.0810077519379835.
        assert!((pchip_eval(&x, &y, &m, 2.0) - 0.147_869_878_131_226_1).abs() < 1e-12);
        assert!((pchip_eval(&x, &y, &m, 4.0) - 5.081_007_751_937_983_5).abs() < 1e-12);
    }

    #[test]
    fn reproduces_a_cubic_from_its_end_data() {
        // p(t) = 1 + 2t − t² + 0.5t³: p(0) = 1, p'(0) = 2, p(1) = 2.5, p'(1) = 1.5.
        for t in [0.0, 0.3, 0.71, 1.0] {
            let (v, d) = cubic_hermite(t, 1.0, 2.0, 2.5, 1.5);
            assert!((v - (1.0 + 2.0 * t - t * t + 0.5 * t * t * t)).abs() < 1e-14);
            assert!((d - (2.0 - 2.0 * t + 1.5 * t * t)).abs() < 1e-14);
        }
    }
}
