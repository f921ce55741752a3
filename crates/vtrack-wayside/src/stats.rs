//! Agreement statistics of predicted against measured peaks (seed chapter 4: "dispersions and
//! relative deviations differ insignificantly"): relative deviations, the variance-ratio
//! F-test, the paired t-test and Bland–Altman limits of agreement (Bland & Altman, Lancet
//! 1986). p-values from the regularised incomplete beta function (continued fraction, Lentz's
//! method; Press et al., Numerical Recipes, 3rd ed., §6.4) and ln Γ (Lanczos, g = 7).

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, 9 terms: relative error < 1e-13).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function I_x(a, b).
pub fn inc_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    // The continued fraction converges fast for x < (a+1)/(a+b+2); use the symmetry otherwise.
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(x, a, b) / a
    } else {
        1.0 - front * beta_cf(1.0 - x, b, a) / b
    }
}

fn beta_cf(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// Two-sided p-value of Student's t with `df` degrees of freedom.
pub fn t_two_sided(t: f64, df: f64) -> f64 {
    inc_beta(df / (df + t * t), 0.5 * df, 0.5)
}

/// The CDF of Fisher's F with (d1, d2) degrees of freedom.
pub fn f_cdf(f: f64, d1: f64, d2: f64) -> f64 {
    if f <= 0.0 {
        return 0.0;
    }
    inc_beta(d1 * f / (d1 * f + d2), 0.5 * d1, 0.5 * d2)
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Sample variance (n − 1).
fn variance(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - 1.0)
}

/// Agreement of `predicted` with `measured` (same length, ≥ 3 pairs).
#[derive(Clone, Debug, PartialEq)]
pub struct Agreement {
    pub pairs: usize,
    /// Relative deviations (p − m)/m: mean and sample variance.
    pub rel_mean: f64,
    pub rel_variance: f64,
    /// F = var(p)/var(m), its two-sided p-value ((n−1, n−1) degrees of freedom).
    pub f: f64,
    pub f_p: f64,
    /// Paired t of p − m, degrees of freedom, two-sided p-value.
    pub t: f64,
    pub t_df: f64,
    pub t_p: f64,
    /// Bland–Altman: mean difference and the 95 % limits of agreement (bias ± 1.96 sd).
    pub bias: f64,
    pub limits: (f64, f64),
}

/// Why [`agreement`] gives none for these values (None where it gives one).
pub fn why_no_agreement(predicted: &[f64], measured: &[f64]) -> Option<String> {
    let n = predicted.len();
    if n < 3 || measured.len() != n {
        return Some(format!("{n} pairs: at least 3 are needed"));
    }
    let d: Vec<f64> = predicted.iter().zip(measured).map(|(p, m)| p - m).collect();
    if variance(measured) <= 0.0 {
        return Some(format!(
            "the {n} measured peaks are all equal: no spread to compare variances"
        ));
    }
    if variance(&d) <= 0.0 {
        return Some(format!(
            "the {n} differences KAM − measured are all equal: no spread for the t-test"
        ));
    }
    None
}

/// The statistics of the module doc; None with fewer than 3 pairs or no spread.
pub fn agreement(predicted: &[f64], measured: &[f64]) -> Option<Agreement> {
    let n = predicted.len();
    if n < 3 || measured.len() != n {
        return None;
    }
    let rel: Vec<f64> = predicted
        .iter()
        .zip(measured)
        .map(|(p, m)| (p - m) / m)
        .collect();
    let d: Vec<f64> = predicted.iter().zip(measured).map(|(p, m)| p - m).collect();
    let (vp, vm, vd) = (
        variance(predicted),
        variance(measured),
        variance(d.as_slice()),
    );
    if vm <= 0.0 || vd <= 0.0 {
        return None;
    }
    let df = (n - 1) as f64;
    let f = vp / vm;
    let c = f_cdf(f, df, df);
    let bias = mean(&d);
    let sd = vd.sqrt();
    let t = bias / (sd / (n as f64).sqrt());
    Some(Agreement {
        pairs: n,
        rel_mean: mean(&rel),
        rel_variance: variance(&rel),
        f,
        f_p: (2.0 * c.min(1.0 - c)).min(1.0),
        t,
        t_df: df,
        t_p: t_two_sided(t, df),
        bias,
        limits: (bias - 1.96 * sd, bias + 1.96 * sd),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distributions_match_the_tables() {
        // Γ(5) = 24, Γ(1/2) = √π.
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
        // Values by scipy 1.17.1: 2·t.sf(2.228, 10) = 0.050011772, f.sf(4.236, 5, 10) =
        // 0.025001531, f.sf(3.326, 5, 10) = 0.049993285 (the tables' critical values).
        assert!((t_two_sided(2.228, 10.0) - 0.050_011_772).abs() < 1e-8);
        assert!((1.0 - f_cdf(4.236, 5.0, 10.0) - 0.025_001_531).abs() < 1e-8);
        assert!((1.0 - f_cdf(3.326, 5.0, 10.0) - 0.049_993_285).abs() < 1e-8);
    }

    #[test]
    fn agreement_matches_scipy() {
        // Ten peaks (kN), measured and predicted; scipy 1.17.1: ttest_rel(p, m) = (−0.487404345,
        // p 0.637623797), F = var(p)/var(m) = 0.794777879 with two-sided p 0.737804311; the
        // differences' mean −2.3 and sd 14.922391825 give limits −31.547887977 and 26.947887977.
        let m = [
            310.0, 255.0, 198.0, 402.0, 288.0, 350.0, 221.0, 276.0, 333.0, 264.0,
        ];
        let p = [
            298.0, 270.0, 205.0, 380.0, 301.0, 331.0, 229.0, 262.0, 347.0, 251.0,
        ];
        let a = agreement(&p, &m).unwrap();
        assert!(
            (a.t + 0.487_404_345).abs() < 1e-8 && (a.t_p - 0.637_623_797).abs() < 1e-8,
            "{a:?}"
        );
        assert!(
            (a.f - 0.794_777_879).abs() < 1e-8 && (a.f_p - 0.737_804_311).abs() < 1e-8,
            "{a:?}"
        );
        assert!((a.bias + 2.3).abs() < 1e-12);
        assert!(
            (a.limits.0 + 31.547_887_977).abs() < 1e-8
                && (a.limits.1 - 26.947_887_977).abs() < 1e-8
        );
        assert!(agreement(&p[..2], &m[..2]).is_none());
    }
}
