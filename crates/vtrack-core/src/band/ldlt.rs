//! The one banded LDLᵀ factorisation of vtrack, generic over real and complex (symmetric,
//! not Hermitian) entries: the solver's SPD factor ([`super::BandLdlt`], whose fast solve
//! kernels read this factor), the receptance's complex dynamic stiffness K − ω²M + iωC and
//! the modes' shifted, indefinite K − σM. No pivoting (none is needed for SPD, and the
//! receptance's matrices are diagonally dominated by their stiffness); the caller decides
//! what a pivot may be (refused, nudged, kept).

use std::ops::{Div, Mul, Sub};

/// The arithmetic the factorisation needs: f64 or a complex number.
pub trait Scalar:
    Copy + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + PartialEq
{
    const ZERO: Self;
    const ONE: Self;
}

impl Scalar for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
}

impl Scalar for rustfft::num_complex::Complex64 {
    const ZERO: Self = rustfft::num_complex::Complex64::new(0.0, 0.0);
    const ONE: Self = rustfft::num_complex::Complex64::new(1.0, 0.0);
}

/// The factorisation A = L D Lᵀ of the n × n matrix of half-bandwidth `b` whose entry
/// (i, j ≤ i) is `a(i, j)`, into `l` (row-major, `b` sub-diagonal entries per row: L(i, i−k) at
/// `i·b + k − 1`) and `d_inv` (D's inverses). Every pivot D(i) goes through
/// `pivot(i, D(i), A(i, i))`, which keeps, replaces or refuses it; `d` is scratch for the n
/// pivots (no allocation).
pub fn factor<T: Scalar, E>(
    n: usize,
    b: usize,
    l: &mut [T],
    d_inv: &mut [T],
    a: impl Fn(usize, usize) -> T,
    d: &mut [T],
    mut pivot: impl FnMut(usize, T, T) -> Result<T, E>,
) -> Result<(), E> {
    assert!(d.len() >= n && d_inv.len() >= n && l.len() >= n * b);
    let l_at = |l: &[T], i: usize, j: usize| l[i * b + (i - j - 1)];
    for i in 0..n {
        let j_lo = i.saturating_sub(b);
        // Row i of L: L(i,j) = (A(i,j) − Σ_{k<j} L(i,k) D(k) L(j,k)) / D(j).
        for j in j_lo..i {
            let mut s = a(i, j);
            let k_lo = j_lo.max(j.saturating_sub(b));
            for k in k_lo..j {
                s = s - l_at(l, i, k) * d[k] * l_at(l, j, k);
            }
            l[i * b + (i - j - 1)] = s * d_inv[j];
        }
        let mut s = a(i, i);
        for k in j_lo..i {
            let lik = l_at(l, i, k);
            s = s - lik * lik * d[k];
        }
        let p = pivot(i, s, a(i, i))?;
        d[i] = p;
        d_inv[i] = T::ONE / p;
    }
    Ok(())
}

/// A factor A = L D Lᵀ of a symmetric band matrix of half-bandwidth `b`: L unit lower,
/// row-major with `b` sub-diagonal entries per row (L(i, i−k) at `i·b + k − 1`), and D's
/// inverses.
#[derive(Clone, Debug, PartialEq)]
pub struct Ldlt<T> {
    pub(crate) n: usize,
    pub(crate) b: usize,
    pub(crate) l: Vec<T>,
    pub(crate) d_inv: Vec<T>,
}

impl<T: Scalar> Ldlt<T> {
    /// Storage for an n × n factor of half-bandwidth b.
    pub fn zeros(n: usize, b: usize) -> Self {
        Ldlt {
            n,
            b,
            l: vec![T::ZERO; n * b.max(1)],
            d_inv: vec![T::ZERO; n],
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Factorises the matrix whose entry (i, j ≤ i) is `a(i, j)` into this storage
    /// ([`factor`]).
    pub fn factor_into<E>(
        &mut self,
        a: impl Fn(usize, usize) -> T,
        d: &mut [T],
        pivot: impl FnMut(usize, T, T) -> Result<T, E>,
    ) -> Result<(), E> {
        factor(self.n, self.b, &mut self.l, &mut self.d_inv, a, d, pivot)
    }

    /// Solves A x = r in place: L y = r, then D, then Lᵀ x = y (one running sum per row).
    pub fn solve(&self, x: &mut [T]) {
        let (n, b) = (self.n, self.b);
        assert!(x.len() >= n);
        for i in 0..n {
            let mut s = x[i];
            for k in 1..=i.min(b) {
                s = s - self.l[i * b + (k - 1)] * x[i - k];
            }
            x[i] = s;
        }
        for i in 0..n {
            x[i] = x[i] * self.d_inv[i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in 1..=(n - 1 - i).min(b) {
                s = s - self.l[(i + k) * b + (k - 1)] * x[i + k];
            }
            x[i] = s;
        }
    }

    /// The inverses of the pivots D(i) (their signs are the inertia of a real matrix).
    pub fn pivot_inverses(&self) -> &[T] {
        &self.d_inv
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustfft::num_complex::Complex64;

    /// A symmetric band test matrix (diagonally dominant) as a function.
    fn entry(i: usize, j: usize) -> f64 {
        if i == j {
            4.0 + i as f64 * 0.1
        } else if i.abs_diff(j) <= 2 {
            -1.0 / (1.0 + i.abs_diff(j) as f64)
        } else {
            0.0
        }
    }

    #[test]
    fn real_and_complex_factors_solve_their_systems() {
        let n = 9;
        let mut f = Ldlt::<f64>::zeros(n, 2);
        let mut d = vec![0.0; n];
        f.factor_into(entry, &mut d, |_, p, _| Ok::<f64, ()>(p))
            .unwrap();
        let x0: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 1.0).collect();
        let mut r: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| entry(i, j) * x0[j]).sum())
            .collect();
        f.solve(&mut r);
        for (a, b) in r.iter().zip(&x0) {
            assert!((a - b).abs() < 1e-13, "{a} {b}");
        }
        // Complex symmetric (not Hermitian): A = K + iC with C = 0.3 K.
        let za = |i: usize, j: usize| Complex64::new(entry(i, j), 0.3 * entry(i, j));
        let mut g = Ldlt::<Complex64>::zeros(n, 2);
        let mut dz = vec![Complex64::ZERO; n];
        g.factor_into(za, &mut dz, |_, p, _| Ok::<_, ()>(p))
            .unwrap();
        let z0: Vec<Complex64> = x0.iter().map(|&x| Complex64::new(x, -0.5 * x)).collect();
        let mut rz: Vec<Complex64> = (0..n)
            .map(|i| (0..n).map(|j| za(i, j) * z0[j]).sum())
            .collect();
        g.solve(&mut rz);
        for (a, b) in rz.iter().zip(&z0) {
            assert!((a - b).norm() < 1e-13, "{a} {b}");
        }
    }

    #[test]
    fn the_pivot_rule_refuses_or_counts_negative_pivots() {
        // K − σ I with σ between the eigenvalues: some pivots negative (Sylvester's inertia).
        let n = 9;
        let mut f = Ldlt::<f64>::zeros(n, 2);
        let mut d = vec![0.0; n];
        let shifted = |i: usize, j: usize| entry(i, j) - if i == j { 4.2 } else { 0.0 };
        f.factor_into(shifted, &mut d, |_, p, _| Ok::<f64, ()>(p))
            .unwrap();
        let negative = f.pivot_inverses().iter().filter(|x| **x < 0.0).count();
        // The eigenvalues by cyclic Jacobi rotations of the dense matrix: as many below 4.2
        // as negative pivots.
        let mut m: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| entry(i, j)).collect())
            .collect();
        for _ in 0..50 {
            for p in 0..n {
                for q in p + 1..n {
                    if m[p][q].abs() < 1e-300 {
                        continue;
                    }
                    let th = 0.5 * (2.0 * m[p][q]).atan2(m[q][q] - m[p][p]);
                    let (c, s) = (th.cos(), th.sin());
                    for k in 0..n {
                        let (a, b) = (m[k][p], m[k][q]);
                        m[k][p] = c * a - s * b;
                        m[k][q] = s * a + c * b;
                    }
                    for k in 0..n {
                        let (a, b) = (m[p][k], m[q][k]);
                        m[p][k] = c * a - s * b;
                        m[q][k] = s * a + c * b;
                    }
                }
            }
        }
        let below = (0..n).filter(|&i| m[i][i] < 4.2).count();
        assert_eq!(negative, below);
        assert!(negative > 0 && negative < n, "{negative}");
        let refused = f.factor_into(
            shifted,
            &mut d,
            |row, p, _| if p > 0.0 { Ok(p) } else { Err(row) },
        );
        assert!(refused.is_err());
    }
}
