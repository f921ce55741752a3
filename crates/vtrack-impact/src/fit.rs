//! Least squares for the calibrations: Levenberg–Marquardt with a central-difference
//! Jacobian and standard errors from s² (JᵀJ)⁻¹ (Seber & Wild, Nonlinear Regression, 1989,
//! §2.1), linear regression as its one-step case, and k-fold cross-validation folds.

/// Result of a least-squares fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub params: Vec<f64>,
    /// Asymptotic standard errors of the parameters (NaN when JᵀJ is singular).
    pub std_errors: Vec<f64>,
    /// Root mean square of the residuals at the optimum.
    pub rms: f64,
    pub iterations: usize,
}

/// Solves the small dense system a x = b (a row-major n×n) with the core's LU with partial
/// pivoting; `b` becomes x. Returns false when a is singular.
pub fn solve(a: &[f64], b: &mut [f64], n: usize) -> bool {
    let mut lu = vtrack_core::dense::DenseLu::with_capacity(n);
    lu.matrix_mut(n).copy_from_slice(&a[..n * n]);
    lu.solve(n, b) && b.iter().all(|x| x.is_finite())
}

/// Inverse of a small dense symmetric positive matrix (None when singular).
fn inverse(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut inv = vec![0.0; n * n];
    for c in 0..n {
        let mut e = vec![0.0; n];
        e[c] = 1.0;
        if !solve(a, &mut e, n) {
            return None;
        }
        for r in 0..n {
            inv[r * n + c] = e[r];
        }
    }
    Some(inv)
}

/// Minimises Σ r_i(p)² over p by Levenberg–Marquardt; `residuals(p, r)` fills the m
/// residuals. `bounds` clamp each parameter (use ±infinity for none).
pub fn levenberg_marquardt(
    residuals: impl Fn(&[f64], &mut [f64]),
    start: &[f64],
    bounds: &[(f64, f64)],
    m: usize,
) -> Fit {
    let np = start.len();
    let mut p = start.to_vec();
    let mut r = vec![0.0; m];
    let cost = |p: &[f64], r: &mut [f64]| -> f64 {
        residuals(p, r);
        let s: f64 = r.iter().map(|x| x * x).sum();
        if s.is_finite() {
            s
        } else {
            f64::INFINITY
        }
    };
    let mut c = cost(&p, &mut r);
    let mut lambda = 1e-3;
    let mut jac = vec![0.0; m * np];
    let mut rp = vec![0.0; m];
    let mut rm = vec![0.0; m];
    let jacobian = |p: &[f64], jac: &mut [f64], rp: &mut [f64], rm: &mut [f64]| {
        for j in 0..np {
            let h = 1e-6 * p[j].abs().max(1e-3);
            let mut q = p.to_vec();
            q[j] = p[j] + h;
            residuals(&q, rp);
            q[j] = p[j] - h;
            residuals(&q, rm);
            for i in 0..m {
                jac[i * np + j] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
    };
    let mut iterations = 0;
    for it in 0..200 {
        iterations = it + 1;
        jacobian(&p, &mut jac, &mut rp, &mut rm);
        let mut jtj = vec![0.0; np * np];
        let mut jtr = vec![0.0; np];
        for i in 0..m {
            for a in 0..np {
                jtr[a] += jac[i * np + a] * r[i];
                for b in 0..np {
                    jtj[a * np + b] += jac[i * np + a] * jac[i * np + b];
                }
            }
        }
        let mut improved = false;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for d in 0..np {
                a[d * np + d] += lambda * jtj[d * np + d].max(1e-12);
            }
            let mut step: Vec<f64> = jtr.iter().map(|x| -x).collect();
            if !solve(&a, &mut step, np) {
                lambda *= 10.0;
                continue;
            }
            let q: Vec<f64> = (0..np)
                .map(|j| (p[j] + step[j]).clamp(bounds[j].0, bounds[j].1))
                .collect();
            let mut rq = vec![0.0; m];
            let cq = cost(&q, &mut rq);
            if cq < c {
                let gain = (c - cq) / c.max(1e-300);
                p = q;
                r = rq;
                c = cq;
                lambda = (lambda * 0.3).max(1e-12);
                improved = gain > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    residuals(&p, &mut r);
    jacobian(&p, &mut jac, &mut rp, &mut rm);
    let mut jtj = vec![0.0; np * np];
    for i in 0..m {
        for a in 0..np {
            for b in 0..np {
                jtj[a * np + b] += jac[i * np + a] * jac[i * np + b];
            }
        }
    }
    let s2 = c / (m.saturating_sub(np).max(1)) as f64;
    let std_errors = match inverse(&jtj, np) {
        Some(inv) => (0..np).map(|j| (s2 * inv[j * np + j]).sqrt()).collect(),
        None => vec![f64::NAN; np],
    };
    Fit {
        params: p,
        std_errors,
        rms: (c / m as f64).sqrt(),
        iterations,
    }
}

/// Ordinary least squares y ≈ X b for rows of features (one Levenberg–Marquardt step is
/// exact for a linear model; it gives the same standard errors).
pub fn linear(rows: &[Vec<f64>], y: &[f64]) -> Fit {
    let np = rows.first().map_or(0, Vec::len);
    let res = |b: &[f64], r: &mut [f64]| {
        for (i, x) in rows.iter().enumerate() {
            r[i] = x.iter().zip(b).map(|(a, b)| a * b).sum::<f64>() - y[i];
        }
    };
    levenberg_marquardt(
        res,
        &vec![0.0; np],
        &vec![(f64::NEG_INFINITY, f64::INFINITY); np],
        y.len(),
    )
}

/// k folds of 0..n: case i goes to fold (i·7919 + seed) mod k scrambled by a fixed hash, so
/// the folds are reproducible and do not follow the sweep's ordering.
pub fn folds(n: usize, k: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<(u64, usize)> = (0..n)
        .map(|i| {
            let mut h = (i as u64 ^ seed).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            h ^= h >> 29;
            (h.wrapping_mul(0xBF58_476D_1CE4_E5B9), i)
        })
        .collect();
    order.sort_unstable();
    let mut fold = vec![0; n];
    for (rank, (_, i)) in order.into_iter().enumerate() {
        fold[i] = rank % k.max(1);
    }
    fold
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_known_parameters_of_a_power_law() {
        // y = 3.2 x^1.7 e^(−0.4 z) with 1 % deterministic noise: LM recovers (3.2, 1.7, −0.4)
        // within a few standard errors, which are of the size the noise implies.
        let mut xs = Vec::new();
        for i in 0..200 {
            let x = 0.5 + 0.02 * i as f64;
            let z = ((i * 37) % 50) as f64 / 10.0;
            let noise = 0.01 * ((i as f64 * 1.618).fract() - 0.5) * 3.46;
            xs.push((x, z, 3.2 * x.powf(1.7) * (-0.4 * z).exp() * (1.0 + noise)));
        }
        let res = |p: &[f64], r: &mut [f64]| {
            for (i, &(x, z, y)) in xs.iter().enumerate() {
                r[i] = (p[0] * x.powf(p[1]) * (p[2] * z).exp()).ln() - y.ln();
            }
        };
        let inf = f64::INFINITY;
        let fit = levenberg_marquardt(
            res,
            &[1.0, 1.0, 0.0],
            &[(1e-9, inf), (-inf, inf), (-inf, inf)],
            xs.len(),
        );
        for (p, (t, s)) in fit
            .params
            .iter()
            .zip([3.2, 1.7, -0.4].iter().zip(&fit.std_errors))
        {
            assert!((p - t).abs() < 4.0 * s + 1e-9, "{p} vs {t} ± {s}");
            assert!(*s < 0.05 && *s > 0.0, "{s}");
        }
        assert!(fit.rms < 0.012 && fit.rms > 0.005, "{}", fit.rms);
    }

    #[test]
    fn linear_regression_is_exact_on_exact_data() {
        let rows: Vec<Vec<f64>> = (0..20)
            .map(|i| vec![1.0, i as f64, (i * i) as f64])
            .collect();
        let y: Vec<f64> = rows
            .iter()
            .map(|r| 2.0 - 0.5 * r[1] + 0.03 * r[2])
            .collect();
        let fit = linear(&rows, &y);
        for (p, t) in fit.params.iter().zip([2.0, -0.5, 0.03]) {
            assert!((p - t).abs() < 1e-9, "{p} vs {t}");
        }
    }

    #[test]
    fn folds_partition_evenly() {
        let f = folds(103, 5, 1);
        for k in 0..5 {
            let n = f.iter().filter(|&&x| x == k).count();
            assert!(n == 20 || n == 21, "{n}");
        }
        assert_eq!(f, folds(103, 5, 1));
    }
}
