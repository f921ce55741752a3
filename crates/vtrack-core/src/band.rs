//! Symmetric banded matrices: assembly, products and an LDLᵀ factorisation.
//!
//! The track's degrees of freedom are numbered along the rail (MODEL.md §7), so every linear
//! operator of the model (mass, damping, stiffness) couples only DOFs a few places apart. Storing
//! the band keeps assembly O(n·b), factorisation O(n·b²) and each solve O(n·b), where b is the
//! half-bandwidth (7 for the default track).

/// A symmetric matrix stored as its full band: row `i` holds columns `i-b ..= i+b`.
/// The full (not half) band keeps the matrix–vector product a contiguous dot product per row.
#[derive(Debug)]
pub struct SymBand {
    n: usize,
    b: usize,
    /// Row-major, `(2b+1)` entries per row; entry `(i, j)` at `i*(2b+1) + (j + b - i)`.
    data: Vec<f64>,
}

impl Clone for SymBand {
    fn clone(&self) -> Self {
        Self {
            n: self.n,
            b: self.b,
            data: self.data.clone(),
        }
    }

    /// Reuses the storage (the derived `clone_from` would allocate): the solver refreshes its
    /// matrices this way inside the time loop.
    fn clone_from(&mut self, source: &Self) {
        self.n = source.n;
        self.b = source.b;
        self.data.clone_from(&source.data);
    }
}

impl SymBand {
    pub fn zeros(n: usize, half_bandwidth: usize) -> Self {
        Self {
            n,
            b: half_bandwidth,
            data: vec![0.0; n * (2 * half_bandwidth + 1)],
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    pub fn half_bandwidth(&self) -> usize {
        self.b
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(
            i.abs_diff(j) <= self.b,
            "({i},{j}) outside the band {}",
            self.b
        );
        i * (2 * self.b + 1) + (j + self.b - i)
    }

    pub fn get(&self, i: usize, j: usize) -> f64 {
        if i.abs_diff(j) > self.b {
            0.0
        } else {
            self.data[self.idx(i, j)]
        }
    }

    /// Adds `v` to the symmetric pair (i, j) and (j, i) (once on the diagonal).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        assert!(
            i.abs_diff(j) <= self.b,
            "entry ({i},{j}) lies outside the half-bandwidth {}: DOF numbering is not banded",
            self.b
        );
        let a = self.idx(i, j);
        self.data[a] += v;
        if i != j {
            let b = self.idx(j, i);
            self.data[b] += v;
        }
    }

    /// Adds a dense symmetric element matrix `ke` on the global DOFs `dofs`.
    pub fn add_element<const N: usize>(&mut self, dofs: &[usize; N], ke: &[[f64; N]; N]) {
        for r in 0..N {
            for c in r..N {
                self.add(dofs[r], dofs[c], ke[r][c]);
            }
        }
    }

    /// `self += s * other` (same shape).
    pub fn add_scaled(&mut self, s: f64, other: &SymBand) {
        assert_eq!((self.n, self.b), (other.n, other.b));
        for (a, b) in self.data.iter_mut().zip(&other.data) {
            *a += s * b;
        }
    }

    /// y = A x.
    pub fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        let zero = vec![0.0; self.n];
        Self::mul2_into(self, x, self, &zero, y);
    }

    /// y = A x + B z for two matrices of the same band (one pass over memory).
    pub fn mul2_into(a: &SymBand, x: &[f64], b: &SymBand, z: &[f64], y: &mut [f64]) {
        assert_eq!((a.n, a.b), (b.n, b.b));
        assert!(x.len() >= a.n && z.len() >= a.n && y.len() >= a.n);
        match a.b {
            7 => {
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    // SAFETY: the CPU supports the features the function is compiled for.
                    unsafe { mul2_fixed_avx2::<15>(a, x, b, z, y) };
                    return;
                }
                mul2_fixed::<15>(a, x, b, z, y)
            }
            _ => mul2_generic(a, x, b, z, y),
        }
    }

    /// Quadratic form xᵀ A x (energies).
    pub fn quad(&self, x: &[f64]) -> f64 {
        let mut y = vec![0.0; self.n];
        self.mul_into(x, &mut y);
        x.iter().zip(&y).map(|(a, b)| a * b).sum()
    }
}

fn mul2_generic(a: &SymBand, x: &[f64], b: &SymBand, z: &[f64], y: &mut [f64]) {
    let w = 2 * a.b + 1;
    for i in 0..a.n {
        let ra = &a.data[i * w..(i + 1) * w];
        let rb = &b.data[i * w..(i + 1) * w];
        let j0 = i as isize - a.b as isize;
        let mut s = 0.0;
        for k in 0..w {
            let j = j0 + k as isize;
            if j >= 0 && (j as usize) < a.n {
                s += ra[k] * x[j as usize] + rb[k] * z[j as usize];
            }
        }
        y[i] = s;
    }
}

/// [`mul2_fixed`] compiled for AVX2 and FMA (4-wide fused multiply–adds), chosen at run time.
///
/// # Safety
/// The CPU must support AVX2 and FMA (checked by the caller with
/// `is_x86_feature_detected!`). The body is safe code: bounds are checked by slicing.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn mul2_fixed_avx2<const W: usize>(
    a: &SymBand,
    x: &[f64],
    b: &SymBand,
    z: &[f64],
    y: &mut [f64],
) {
    mul2_fixed::<W>(a, x, b, z, y)
}

/// Row-wise product with rows of W = 2b+1 entries as fixed arrays. Four independent partial
/// sums per row let the compiler vectorise across them (a single running sum is a serial
/// chain); rows do not depend on each other.
#[inline(always)]
fn mul2_fixed<const W: usize>(a: &SymBand, x: &[f64], b: &SymBand, z: &[f64], y: &mut [f64]) {
    let hb = W / 2;
    let n = a.n;
    if n <= W {
        return mul2_generic(a, x, b, z, y);
    }
    let rows_a = a.data.chunks_exact(W);
    let rows_b = b.data.chunks_exact(W);
    for (i, (ra, rb)) in rows_a.zip(rows_b).enumerate() {
        if i < hb || i + hb >= n {
            let mut s = 0.0;
            for k in 0..W {
                let j = i as isize - hb as isize + k as isize;
                if j >= 0 && (j as usize) < n {
                    s += ra[k] * x[j as usize] + rb[k] * z[j as usize];
                }
            }
            y[i] = s;
            continue;
        }
        let ra: &[f64; W] = ra.try_into().unwrap();
        let rb: &[f64; W] = rb.try_into().unwrap();
        let xs: &[f64; W] = x[i - hb..i - hb + W].try_into().unwrap();
        let zs: &[f64; W] = z[i - hb..i - hb + W].try_into().unwrap();
        let mut acc = [0.0f64; 4];
        let full = W / 4;
        for c in 0..full {
            for l in 0..4 {
                let k = 4 * c + l;
                acc[l] += ra[k] * xs[k] + rb[k] * zs[k];
            }
        }
        for k in 4 * full..W {
            acc[k - 4 * full] += ra[k] * xs[k] + rb[k] * zs[k];
        }
        y[i] = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    }
}

/// Two symmetric bands A, B of half-bandwidth b fused for the product y = A x + B z:
/// row i stores (A_ij, B_ij) interleaved for j = i−b ..= i+b, padded with zeros to a multiple
/// of 8, and x, z are passed interleaved and zero-padded by b entries at both ends
/// ([`PairBand::slot`]). Every row is then one contiguous dot product of the same length,
/// with no boundary cases: the layout the Newmark right-hand side M p + C q wants every step.
#[derive(Clone, Debug)]
pub struct PairBand {
    n: usize,
    b: usize,
    w: usize,
    data: Vec<f64>,
}

impl PairBand {
    pub fn new(a: &SymBand, b: &SymBand) -> Self {
        let hb = a.b;
        let w = (2 * (2 * hb + 1)).div_ceil(8) * 8;
        let mut p = Self {
            n: a.n,
            b: hb,
            w,
            data: vec![0.0; a.n * w],
        };
        p.refill(a, b);
        p
    }

    /// Copies A and B (of this shape) into the existing storage.
    pub fn refill(&mut self, a: &SymBand, b: &SymBand) {
        assert_eq!((a.n, a.b), (b.n, b.b));
        assert_eq!((a.n, a.b), (self.n, self.b));
        let (hb, w) = (self.b, self.w);
        self.data.fill(0.0);
        for i in 0..a.n {
            for k in 0..=2 * hb {
                let j = i as isize - hb as isize + k as isize;
                if j >= 0 && (j as usize) < a.n {
                    self.data[i * w + 2 * k] = a.get(i, j as usize);
                    self.data[i * w + 2 * k + 1] = b.get(i, j as usize);
                }
            }
        }
    }

    /// Length of the interleaved, padded input vector.
    pub fn input_len(&self) -> usize {
        2 * (self.n + 2 * self.b) + self.w
    }

    /// Index of x_j in the interleaved input (z_j follows it).
    #[inline]
    pub fn slot(&self, j: usize) -> usize {
        2 * (j + self.b)
    }

    /// y = A x + B z with `xz` laid out by [`PairBand::slot`].
    pub fn mul_into(&self, xz: &[f64], y: &mut [f64]) {
        assert!(xz.len() >= self.input_len() && y.len() >= self.n);
        #[cfg(target_arch = "x86_64")]
        if self.w == 32
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the feature the function is compiled for.
            unsafe { pair_mul_avx2::<32>(self, xz, y) };
            return;
        }
        match self.w {
            32 => pair_mul::<32>(self, xz, y),
            _ => {
                for i in 0..self.n {
                    let row = &self.data[i * self.w..(i + 1) * self.w];
                    y[i] = row
                        .iter()
                        .zip(&xz[2 * i..2 * i + self.w])
                        .map(|(a, b)| a * b)
                        .sum();
                }
            }
        }
    }
}

/// AVX2/FMA row kernel (explicit: the auto-vectoriser prefers the row loop with strided
/// gathers, which is slower than scalar code).
///
/// # Safety
/// The CPU must support AVX2 and FMA, `p.w == W` with W a multiple of 16, `p.data` must hold
/// `p.n * W` entries and `xz` at least `2 (p.n − 1) + W` (`PairBand::input_len`): the caller
/// asserts the last, the band's constructor guarantees the others (debug-asserted here).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pair_mul_avx2<const W: usize>(p: &PairBand, xz: &[f64], y: &mut [f64]) {
    use std::arch::x86_64::*;
    debug_assert!(W.is_multiple_of(16) && p.w == W);
    let n = p.n;
    debug_assert!(p.data.len() >= n * W);
    debug_assert!(n == 0 || xz.len() >= 2 * (n - 1) + W);
    let data = p.data.as_ptr();
    let v = xz.as_ptr();
    for (i, yi) in y.iter_mut().enumerate().take(n) {
        // SAFETY: row i spans data[i*W .. (i+1)*W] and reads xz[2i .. 2i+W], inside the
        // lengths stated (and debug-asserted) above; the loads are unaligned loads of
        // initialised f64s, and the CPU features are the caller's guarantee.
        unsafe {
            let r = data.add(i * W);
            let x = v.add(2 * i);
            let mut a0 = _mm256_setzero_pd();
            let mut a1 = _mm256_setzero_pd();
            let mut a2 = _mm256_setzero_pd();
            let mut a3 = _mm256_setzero_pd();
            let mut k = 0;
            while k < W {
                a0 = _mm256_fmadd_pd(_mm256_loadu_pd(r.add(k)), _mm256_loadu_pd(x.add(k)), a0);
                a1 = _mm256_fmadd_pd(
                    _mm256_loadu_pd(r.add(k + 4)),
                    _mm256_loadu_pd(x.add(k + 4)),
                    a1,
                );
                a2 = _mm256_fmadd_pd(
                    _mm256_loadu_pd(r.add(k + 8)),
                    _mm256_loadu_pd(x.add(k + 8)),
                    a2,
                );
                a3 = _mm256_fmadd_pd(
                    _mm256_loadu_pd(r.add(k + 12)),
                    _mm256_loadu_pd(x.add(k + 12)),
                    a3,
                );
                k += 16;
            }
            let s = _mm256_add_pd(_mm256_add_pd(a0, a1), _mm256_add_pd(a2, a3));
            let t = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
            *yi = _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)));
        }
    }
}

#[inline(always)]
fn pair_mul<const W: usize>(p: &PairBand, xz: &[f64], y: &mut [f64]) {
    for (i, row) in p.data.chunks_exact(W).enumerate() {
        let row: &[f64; W] = row.try_into().unwrap();
        let v: &[f64; W] = xz[2 * i..2 * i + W].try_into().unwrap();
        let mut acc = [0.0f64; 8];
        for c in 0..W / 8 {
            for l in 0..8 {
                acc[l] += row[8 * c + l] * v[8 * c + l];
            }
        }
        y[i] = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    }
}

/// Error of a factorisation: the matrix is not positive definite at `row`.
#[derive(Debug, Clone, PartialEq)]
pub struct NotPositiveDefinite {
    pub row: usize,
    pub pivot: f64,
}

/// LDLᵀ factor of a symmetric positive definite band matrix (no pivoting needed for SPD).
#[derive(Clone, Debug)]
pub struct BandLdlt {
    n: usize,
    b: usize,
    /// Unit lower factor, row-major, `b` sub-diagonal entries per row: L(i, i-k) at `i*b + (k-1)`.
    l: Vec<f64>,
    /// The same factor for the solves: `fwd[i*b + m]` = L(i, i−b+m) (ascending columns, zero
    /// before column 0) and `bwd[i*b + m]` = L(i+1+m, i) (zero past the last row).
    fwd: Vec<f64>,
    bwd: Vec<f64>,
    d_inv: Vec<f64>,
}

impl BandLdlt {
    pub fn factor(a: &SymBand) -> Result<Self, NotPositiveDefinite> {
        let (n, b) = (a.n, a.b);
        let m = n * b.max(1);
        let mut f = Self {
            n,
            b,
            l: vec![0.0; m],
            fwd: vec![0.0; m],
            bwd: vec![0.0; m],
            d_inv: vec![0.0; n],
        };
        let mut d = vec![0.0; n];
        f.refactor(a, &mut d)?;
        Ok(f)
    }

    /// Factorises `a` into the existing storage (same shape); `d` is scratch of length n.
    pub fn refactor(&mut self, a: &SymBand, d: &mut [f64]) -> Result<(), NotPositiveDefinite> {
        assert_eq!((self.n, self.b), (a.n, a.b));
        let (n, b) = (self.n, self.b);
        for i in 0..n {
            let j_lo = i.saturating_sub(b);
            // Row i of L: L(i,j) = (A(i,j) - Σ_{k<j} L(i,k) D(k) L(j,k)) / D(j).
            for j in j_lo..i {
                let mut s = a.get(i, j);
                let k_lo = j_lo.max(j.saturating_sub(b));
                for k in k_lo..j {
                    s -= self.l_at(i, k) * d[k] * self.l_at(j, k);
                }
                let v = s * self.d_inv[j];
                let slot = i * b + (i - j - 1);
                self.l[slot] = v;
            }
            let mut s = a.get(i, i);
            for k in j_lo..i {
                let lik = self.l_at(i, k);
                s -= lik * lik * d[k];
            }
            // A pivot that lost 13 digits against its own diagonal means (near) singularity.
            if s.is_nan() || s <= 1e-13 * a.get(i, i).abs() {
                return Err(NotPositiveDefinite { row: i, pivot: s });
            }
            d[i] = s;
            self.d_inv[i] = 1.0 / s;
        }
        if b > 0 {
            self.fwd.fill(0.0);
            self.bwd.fill(0.0);
            for i in 0..n {
                for k in 1..=b.min(i) {
                    let v = self.l[i * b + (k - 1)];
                    self.fwd[i * b + (b - k)] = v;
                    self.bwd[(i - k) * b + (k - 1)] = v;
                }
            }
        }
        Ok(())
    }

    #[inline]
    fn l_at(&self, i: usize, j: usize) -> f64 {
        self.l[i * self.b + (i - j - 1)]
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Solves A x = r in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        assert!(x.len() >= self.n);
        match self.b {
            0 => {
                for i in 0..self.n {
                    x[i] *= self.d_inv[i];
                }
            }
            7 => self.solve_fixed::<7>(x),
            _ => self.solve_generic(x),
        }
    }

    fn solve_generic(&self, x: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        for i in 0..n {
            let mut s = x[i];
            for k in 1..=i.min(b) {
                s -= self.l[i * b + (k - 1)] * x[i - k];
            }
            x[i] = s;
        }
        for i in 0..n {
            x[i] *= self.d_inv[i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in 1..=(n - 1 - i).min(b) {
                s -= self.l[(i + k) * b + (k - 1)] * x[i + k];
            }
            x[i] = s;
        }
    }

    /// Substitutions for half-bandwidth B. The recurrences are latency-bound: each x_i waits
    /// for x_{i−1}. The newest two values are kept in registers and their terms added last,
    /// so only two fused multiply–adds lie on the chain per row; the older terms are summed
    /// in two independent partial sums meanwhile. The diagonal scaling is fused into the
    /// backward pass.
    fn solve_fixed<const B: usize>(&self, x: &mut [f64]) {
        let n = self.n;
        if n <= 2 * B || B < 3 {
            return self.solve_generic(x);
        }
        // Forward L z = r; rows with fewer than B predecessors have zero-padded storage.
        for i in 0..B {
            let mut s = x[i];
            for m in (B - i)..B {
                s -= self.fwd[i * B + m] * x[i + m - B];
            }
            x[i] = s;
        }
        let (mut p2, mut p1) = (x[B - 2], x[B - 1]);
        for i in B..n {
            let row: &[f64; B] = self.fwd[i * B..i * B + B].try_into().unwrap();
            let xs: &[f64; B] = x[i - B..i].try_into().unwrap();
            let (mut s0, mut s1) = (0.0, 0.0);
            let mut m = 0;
            while m + 1 < B - 2 {
                s0 += row[m] * xs[m];
                s1 += row[m + 1] * xs[m + 1];
                m += 2;
            }
            if m < B - 2 {
                s0 += row[m] * xs[m];
            }
            let xi = (x[i] - (s0 + s1)) - row[B - 2] * p2 - row[B - 1] * p1;
            x[i] = xi;
            p2 = p1;
            p1 = xi;
        }
        // Backward Lᵀ x = D⁻¹ z.
        for i in (n - B..n).rev() {
            let mut s = x[i] * self.d_inv[i];
            for m in 0..(n - 1 - i) {
                s -= self.bwd[i * B + m] * x[i + 1 + m];
            }
            x[i] = s;
        }
        let (mut p1, mut p2) = (x[n - B], x[n - B + 1]);
        for i in (0..n - B).rev() {
            let row: &[f64; B] = self.bwd[i * B..i * B + B].try_into().unwrap();
            let xs: &[f64; B] = x[i + 1..i + 1 + B].try_into().unwrap();
            let (mut s0, mut s1) = (0.0, 0.0);
            let mut m = 2;
            while m + 1 < B {
                s0 += row[m] * xs[m];
                s1 += row[m + 1] * xs[m + 1];
                m += 2;
            }
            if m < B {
                s0 += row[m] * xs[m];
            }
            let xi = (x[i] * self.d_inv[i] - (s0 + s1)) - row[1] * p2 - row[0] * p1;
            x[i] = xi;
            p2 = p1;
            p1 = xi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize, b: usize) -> SymBand {
        // Diagonally dominant, so SPD by Gershgorin.
        let mut a = SymBand::zeros(n, b);
        for i in 0..n {
            a.add(i, i, 10.0 + i as f64 * 0.1);
            for k in 1..=b {
                if i + k < n {
                    a.add(i, i + k, 1.0 / (1.0 + k as f64 + (i % 3) as f64));
                }
            }
        }
        a
    }

    #[test]
    fn solve_reproduces_right_hand_side() {
        let a = sample(50, 4);
        let f = BandLdlt::factor(&a).unwrap();
        let x_true: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut r = vec![0.0; 50];
        a.mul_into(&x_true, &mut r);
        f.solve_in_place(&mut r);
        for (a, b) in r.iter().zip(&x_true) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn fixed_width_kernels_match_the_generic_ones() {
        // The model's half-bandwidth 7 takes the unrolled paths; check them against b = 7
        // results computed by the generic code on the same matrix.
        let a = sample(60, 7);
        let f = BandLdlt::factor(&a).unwrap();
        let x_true: Vec<f64> = (0..60).map(|i| (i as f64 * 0.77).cos()).collect();
        let mut r = vec![0.0; 60];
        a.mul_into(&x_true, &mut r);
        let mut r2 = vec![0.0; 60];
        mul2_generic(&a, &x_true, &a, &vec![0.0; 60], &mut r2);
        // Same sums in another order: equal to rounding.
        for i in 0..60 {
            assert!((r[i] - r2[i]).abs() < 1e-12 * (1.0 + r2[i].abs()));
        }
        let mut g = r.clone();
        f.solve_generic(&mut g);
        f.solve_in_place(&mut r);
        for i in 0..60 {
            assert!((r[i] - x_true[i]).abs() < 1e-12 && (g[i] - r[i]).abs() < 1e-13);
        }
    }

    #[test]
    fn pair_band_equals_two_products() {
        let a = sample(40, 7);
        let mut b = sample(40, 7);
        b.add(3, 9, 0.5);
        let x: Vec<f64> = (0..40).map(|i| (i as f64).sin()).collect();
        let z: Vec<f64> = (0..40).map(|i| (i as f64 * 0.3).cos()).collect();
        let p = PairBand::new(&a, &b);
        let mut xz = vec![0.0; p.input_len()];
        for j in 0..40 {
            xz[p.slot(j)] = x[j];
            xz[p.slot(j) + 1] = z[j];
        }
        let (mut y, mut y2) = (vec![0.0; 40], vec![0.0; 40]);
        p.mul_into(&xz, &mut y);
        mul2_generic(&a, &x, &b, &z, &mut y2);
        for i in 0..40 {
            assert!((y[i] - y2[i]).abs() < 1e-12 * (1.0 + y2[i].abs()));
        }
    }

    #[test]
    fn mul2_is_sum_of_products() {
        let a = sample(20, 3);
        let mut b = sample(20, 3);
        b.add(4, 5, 2.0);
        let x: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let z: Vec<f64> = (0..20).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let (mut y1, mut y2, mut y) = (vec![0.0; 20], vec![0.0; 20], vec![0.0; 20]);
        a.mul_into(&x, &mut y1);
        b.mul_into(&z, &mut y2);
        SymBand::mul2_into(&a, &x, &b, &z, &mut y);
        for i in 0..20 {
            assert!((y[i] - y1[i] - y2[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn indefinite_matrix_is_reported() {
        let mut a = SymBand::zeros(3, 1);
        a.add(0, 0, 1.0);
        a.add(1, 1, -1.0);
        a.add(2, 2, 1.0);
        assert_eq!(BandLdlt::factor(&a).unwrap_err().row, 1);
    }
}
