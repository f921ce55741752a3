//! Symmetric banded matrices: assembly, products and an LDLᵀ factorisation.
//!
//! The track's degrees of freedom are numbered along the rail (MODEL.md §7), so every linear
//! operator of the model (mass, damping, stiffness) couples only DOFs a few places apart. Storing
//! the band keeps assembly O(n·b), factorisation O(n·b²) and each solve O(n·b), where b is the
//! half-bandwidth (7 for the default track). The factorisation is the one generic LDLᵀ of
//! [`ldlt`] (real and complex); [`BandLdlt`] adds the solver's fast solve kernels on top.

pub mod ldlt;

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

    /// Whether `other` holds the same matrix, bit for bit.
    pub fn same_bits(&self, other: &SymBand) -> bool {
        self.n == other.n && self.b == other.b && same_bits(&self.data, &other.data)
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

/// Two symmetric bands A, B of the same shape fused for the product y = f + A x + B z, the
/// Newmark right-hand side f + M p + C q of every step.
///
/// Only the entries where A or B is non-zero are kept (about 5 of the 15 band positions per
/// row on the reference track), as (A_ij, B_ij) pairs next to each other, and x, z are passed
/// interleaved ([`PairBand::slot`]): each stored entry is then one two-wide multiply–add of a
/// pair with a pair. The product reads about a third of the bytes of the full band, and its
/// cost follows the non-zeros, not the bandwidth (the ballast-shear band of half-width 32
/// costs what its couplings cost).
#[derive(Clone, Debug)]
pub struct PairBand {
    n: usize,
    b: usize,
    /// Entries per row: the longest row's count rounded up to even; shorter rows are padded
    /// with zero pairs (at slot 0), so every row is the same fixed sequence of two-entry
    /// multiply–adds, with no branch on the row length.
    width: usize,
    /// Slot of x_j in the interleaved input, per entry.
    cols: Vec<u32>,
    /// (A_ij, B_ij) per entry.
    pairs: Vec<[f64; 2]>,
}

impl PairBand {
    pub fn new(a: &SymBand, b: &SymBand) -> Self {
        let full = a.n * (2 * a.b + 1);
        let mut p = Self {
            n: a.n,
            b: a.b,
            width: 0,
            cols: Vec::with_capacity(full + a.n),
            pairs: Vec::with_capacity(full + a.n),
        };
        p.refill(a, b);
        p
    }

    /// Copies the non-zeros of A and B (of this shape) into the existing storage (which holds
    /// the whole band, so the time loop's refills never allocate).
    pub fn refill(&mut self, a: &SymBand, b: &SymBand) {
        assert_eq!((a.n, a.b), (b.n, b.b));
        assert_eq!((a.n, a.b), (self.n, self.b));
        let hb = self.b;
        let nonzero = |i: usize, j: usize| a.get(i, j) != 0.0 || b.get(i, j) != 0.0;
        let longest = (0..a.n)
            .map(|i| {
                (i.saturating_sub(hb)..(i + hb + 1).min(a.n))
                    .filter(|&j| nonzero(i, j))
                    .count()
            })
            .max()
            .unwrap_or(0);
        self.width = longest.next_multiple_of(2).max(2);
        self.cols.clear();
        self.pairs.clear();
        for i in 0..a.n {
            let first = self.cols.len();
            for j in i.saturating_sub(hb)..(i + hb + 1).min(a.n) {
                if nonzero(i, j) {
                    self.cols.push(self.slot(j) as u32);
                    self.pairs.push([a.get(i, j), b.get(i, j)]);
                }
            }
            while self.cols.len() < first + self.width {
                self.cols.push(0);
                self.pairs.push([0.0, 0.0]);
            }
        }
    }

    /// Whether `other` holds the same entries in the same layout, bit for bit.
    pub fn same_bits(&self, other: &PairBand) -> bool {
        (self.n, self.b, self.width) == (other.n, other.b, other.width)
            && self.cols == other.cols
            && self.pairs.len() == other.pairs.len()
            && self
                .pairs
                .iter()
                .zip(&other.pairs)
                .all(|(a, b)| a[0].to_bits() == b[0].to_bits() && a[1].to_bits() == b[1].to_bits())
    }

    /// Length of the interleaved input vector.
    pub fn input_len(&self) -> usize {
        2 * self.n
    }

    /// Index of x_j in the interleaved input (z_j follows it).
    #[inline]
    pub fn slot(&self, j: usize) -> usize {
        2 * j
    }

    /// Stored entries (pairs), for the benchmark's accounting.
    pub fn stored(&self) -> usize {
        self.pairs.len()
    }

    /// y = f + A x + B z with `xz` laid out by [`PairBand::slot`].
    pub fn mul_add_into(&self, xz: &[f64], f: &[f64], y: &mut [f64]) {
        let n = self.n;
        assert!(xz.len() >= self.input_len() && f.len() >= n && y.len() >= n);
        assert!(self.cols.len() == n * self.width && self.pairs.len() == n * self.width);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the functions are compiled for; the
            // lengths are asserted above and every stored slot is 2j, j < n (`refill`).
            unsafe {
                match self.width {
                    2 => pair_mul_avx2::<2>(self, xz, f, y),
                    4 => pair_mul_avx2::<4>(self, xz, f, y),
                    6 => pair_mul_avx2::<6>(self, xz, f, y),
                    8 => pair_mul_avx2::<8>(self, xz, f, y),
                    10 => pair_mul_avx2::<10>(self, xz, f, y),
                    12 => pair_mul_avx2::<12>(self, xz, f, y),
                    _ => self.mul_add_rows(xz, f, y),
                }
            }
            return;
        }
        self.mul_add_rows(xz, f, y)
    }

    /// The product row by row in plain code (any width, any processor; the reference the
    /// fixed-width kernels are tested against).
    fn mul_add_rows(&self, xz: &[f64], f: &[f64], y: &mut [f64]) {
        let w = self.width;
        for i in 0..self.n {
            let (mut s0, mut s1) = (0.0, 0.0);
            let row = i * w..(i + 1) * w;
            for (&c, pair) in self.cols[row.clone()].iter().zip(&self.pairs[row]) {
                let c = c as usize;
                s0 += pair[0] * xz[c];
                s1 += pair[1] * xz[c + 1];
            }
            y[i] = f[i] + (s0 + s1);
        }
    }

    /// y = A x + B z.
    pub fn mul_into(&self, xz: &[f64], y: &mut [f64]) {
        let zero = vec![0.0; self.n];
        self.mul_add_into(xz, &zero, y)
    }
}

/// Fixed-width rows of W entries (W even): two entries per 4-wide fused multiply–add, the
/// (x_j, z_j) pairs of the two loaded into the halves of one register, W/2 independent sums.
///
/// # Safety
/// The CPU must support AVX2 and FMA; `p.width == W`, `p.cols`/`p.pairs` hold `p.n * W`
/// entries, every slot is 2j with j < n, `xz.len() >= 2n`, `f` and `y` hold n values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pair_mul_avx2<const W: usize>(p: &PairBand, xz: &[f64], f: &[f64], y: &mut [f64]) {
    debug_assert!(p.width == W && p.cols.len() == p.n * W && xz.len() >= 2 * p.n);
    for i in 0..p.n {
        // SAFETY: the caller's guarantees above bound every access.
        unsafe {
            *y.get_unchecked_mut(i) = pair_row_avx2::<W>(p, xz, i, *f.get_unchecked(i));
        }
    }
}

/// f_i + row i of the pair product (the row of [`pair_mul_avx2`], also used by the fused
/// [`BandLdlt::solve_product`]).
///
/// # Safety
/// As [`pair_mul_avx2`], and i < n.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn pair_row_avx2<const W: usize>(p: &PairBand, xz: &[f64], i: usize, fi: f64) -> f64 {
    use std::arch::x86_64::*;
    let base = xz.as_ptr();
    // SAFETY: the caller's guarantees bound every access.
    unsafe {
        let c = p.cols.as_ptr().add(i * W);
        let a = (p.pairs.as_ptr() as *const f64).add(2 * i * W);
        let mut acc = [_mm256_setzero_pd(); 6];
        for k in 0..W / 2 {
            let lo = _mm_loadu_pd(base.add(*c.add(2 * k) as usize));
            let v = _mm256_insertf128_pd(
                _mm256_castpd128_pd256(lo),
                _mm_loadu_pd(base.add(*c.add(2 * k + 1) as usize)),
                1,
            );
            acc[k % 6] = _mm256_fmadd_pd(_mm256_loadu_pd(a.add(4 * k)), v, acc[k % 6]);
        }
        let mut s = acc[0];
        for r in &acc[1..(W / 2).min(6)] {
            s = _mm256_add_pd(s, *r);
        }
        let h = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
        let h = _mm_add_sd(h, _mm_unpackhi_pd(h, h));
        fi + _mm_cvtsd_f64(h)
    }
}

/// Row i of the pair product for four inputs, lane c from `xz[c]`, each by
/// [`pair_row_avx2`] (so each lane has the bits of the one-input row); lanes from `lanes` on
/// are unused (zero, their product not made).
///
/// # Safety
/// As [`pair_row_avx2`], for each of the four inputs.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn pair_rows4_avx2<const W: usize>(
    p: &PairBand,
    xz: [&[f64]; 4],
    lanes: usize,
    i: usize,
    fi: f64,
) -> std::arch::x86_64::__m256d {
    // No closure here: a closure does not inherit the target features, and the rows would
    // become calls that spill the registers of the sweep.
    let mut r = [0.0f64; 4];
    for c in 0..lanes.min(4) {
        // SAFETY: the caller's guarantees.
        r[c] = unsafe { pair_row_avx2::<W>(p, xz[c], i, fi) };
    }
    std::arch::x86_64::_mm256_set_pd(r[3], r[2], r[1], r[0])
}

/// Element-wise bit equality of two vectors.
pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// `a * b + c`, fused (one rounding) when `FMA` (then only called from functions compiled
/// with the feature, where it is one instruction), else two roundings.
#[inline(always)]
fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `$s.$kernel::<W, B> $args` for the pair band's row width W (2, 4, …, 12) and the factor's
/// half-bandwidth B (1 … 10): the instances of a fused kernel, one compiled per pair.
#[cfg(target_arch = "x86_64")]
macro_rules! fused_instance {
    ($s:ident, $width:expr, $kernel:ident, $args:tt) => {
        match $width {
            2 => fused_instance!(@band $s, $kernel, 2, $args),
            4 => fused_instance!(@band $s, $kernel, 4, $args),
            6 => fused_instance!(@band $s, $kernel, 6, $args),
            8 => fused_instance!(@band $s, $kernel, 8, $args),
            10 => fused_instance!(@band $s, $kernel, 10, $args),
            _ => fused_instance!(@band $s, $kernel, 12, $args),
        }
    };
    (@band $s:ident, $kernel:ident, $w:literal, $args:tt) => {
        match $s.b {
            1 => $s.$kernel::<$w, 1> $args,
            2 => $s.$kernel::<$w, 2> $args,
            3 => $s.$kernel::<$w, 3> $args,
            4 => $s.$kernel::<$w, 4> $args,
            5 => $s.$kernel::<$w, 5> $args,
            6 => $s.$kernel::<$w, 6> $args,
            7 => $s.$kernel::<$w, 7> $args,
            8 => $s.$kernel::<$w, 8> $args,
            9 => $s.$kernel::<$w, 9> $args,
            _ => $s.$kernel::<$w, 10> $args,
        }
    };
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
        ldlt::factor(
            n,
            b,
            &mut self.l,
            &mut self.d_inv,
            |i, j| a.get(i, j),
            d,
            |row, s, aii| {
                // A pivot that lost 13 digits against its own diagonal means (near) singularity.
                if s.is_nan() || s <= 1e-13 * aii.abs() {
                    Err(NotPositiveDefinite { row, pivot: s })
                } else {
                    Ok(s)
                }
            },
        )?;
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

    /// Whether `other` is this factor bit for bit (then every solve gives the same bits).
    pub fn same_bits(&self, other: &BandLdlt) -> bool {
        (self.n, self.b) == (other.n, other.b)
            && same_bits(&self.fwd, &other.fwd)
            && same_bits(&self.bwd, &other.bwd)
            && same_bits(&self.d_inv, &other.d_inv)
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Solves A x = r in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        assert!(x.len() >= self.n);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the feature the function is compiled for.
            unsafe { self.solve_fma(x) };
            return;
        }
        self.solve_with::<false>(x)
    }

    /// Whether the fused kernels (`solve_product`, `solve_product_lanes`) have an instance for
    /// this band and `p`'s row width on this CPU; asserts `p`'s storage is whole.
    #[cfg(target_arch = "x86_64")]
    fn fused_kernels_for(&self, p: &PairBand) -> bool {
        let ok = (1..=10).contains(&self.b)
            && matches!(p.width, 2 | 4 | 6 | 8 | 10 | 12)
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        if ok {
            assert!(p.cols.len() == self.n * p.width && p.pairs.len() == self.n * p.width);
        }
        ok
    }

    /// y = A⁻¹ (f + P xz) for a pair band P (`PairBand::mul_add_into`) — the right-hand side
    /// of a time step and its solve in one pass: each row of the product is made inside the
    /// forward sweep, where it overlaps the sweep's latency-bound recurrence instead of
    /// taking a pass of its own. The same operations as the product followed by
    /// [`BandLdlt::solve_in_place`], so the same bits.
    pub fn solve_product(&self, p: &PairBand, xz: &[f64], f: &[f64], y: &mut [f64]) {
        let n = self.n;
        assert!(p.n == n && xz.len() >= p.input_len() && f.len() >= n && y.len() >= n);
        #[cfg(target_arch = "x86_64")]
        if self.fused_kernels_for(p) {
            // SAFETY: `fused_kernels_for` checked the CPU's features and the pair band's
            // storage; the lengths are asserted above and every stored slot is 2j, j < n
            // (`PairBand::refill`).
            unsafe { self.solve_product_avx2(p, xz, f, y) };
            return;
        }
        p.mul_add_into(xz, f, y);
        self.solve_in_place(y);
    }

    /// # Safety
    /// AVX2 and FMA; the conditions checked in [`BandLdlt::solve_product`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn solve_product_avx2(&self, p: &PairBand, xz: &[f64], f: &[f64], y: &mut [f64]) {
        // SAFETY: the caller's guarantees.
        unsafe { fused_instance!(self, p.width, solve_product_fused, (p, xz, f, y)) }
    }

    /// One (row width, half-bandwidth) instance of [`BandLdlt::solve_product`], compiled on
    /// its own so that each keeps its window in registers.
    ///
    /// # Safety
    /// As [`BandLdlt::solve_product_avx2`], with `p.width == W` and `self.b == B`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline(never)]
    unsafe fn solve_product_fused<const W: usize, const B: usize>(
        &self,
        p: &PairBand,
        xz: &[f64],
        f: &[f64],
        y: &mut [f64],
    ) {
        // Rows of the product are made LOOKAHEAD rows ahead of the sweep: a row's product (a
        // reduction, ~20 cycles) then never delays the chain, and the processor's reorder
        // window need not span it.
        const LOOKAHEAD: usize = 8;
        let n = self.n;
        // SAFETY: i < n, and the caller's guarantees.
        let row = |i: usize| unsafe { pair_row_avx2::<W>(p, xz, i, *f.get_unchecked(i)) };
        let mut ring = [0.0f64; LOOKAHEAD];
        for (i, r) in ring.iter_mut().enumerate().take(n) {
            *r = row(i);
        }
        self.forward_window::<B, true, _>(
            |i, _| {
                let slot = i % LOOKAHEAD;
                let r = ring[slot];
                if i + LOOKAHEAD < n {
                    ring[slot] = row(i + LOOKAHEAD);
                }
                r
            },
            y,
        );
        self.backward_window::<B, true>(y);
    }

    /// Four time steps' right-hand sides and solves in one sweep, for simulations that share
    /// this factor and `p` (cases in lockstep): y_c = A⁻¹ (f + P xz_c) for each lane c. The
    /// four forward and backward recurrences run side by side in 4-wide registers, so the
    /// latency of the sweeps — the floor of a single step — is paid once for four cases,
    /// while each lane's row of the product (work without a chain) fills it. Each lane makes
    /// its product row with the kernel of [`BandLdlt::solve_product`] and its substitutions
    /// with the same operations in the same order: every lane gets the bits of its own
    /// `solve_product`. The first `lanes` lanes are used; the others (fewer than four cases)
    /// pass any input and a spare output, which gets no meaningful value. `y4` is scratch of
    /// 4n values.
    pub fn solve_product_lanes(
        &self,
        p: &PairBand,
        xz: [&[f64]; 4],
        lanes: usize,
        f: &[f64],
        y: [&mut [f64]; 4],
        y4: &mut [f64],
    ) {
        let n = self.n;
        assert!((1..=4).contains(&lanes));
        assert!(p.n == n && f.len() >= n && y4.len() >= 4 * n);
        assert!(xz.iter().all(|x| x.len() >= p.input_len()));
        assert!(y.iter().all(|y| y.len() >= n));
        #[cfg(target_arch = "x86_64")]
        if self.fused_kernels_for(p) {
            // SAFETY: `fused_kernels_for` checked the CPU's features and the pair band's
            // storage; the lengths are asserted above and every stored slot is 2j, j < n
            // (`PairBand::refill`).
            unsafe { self.solve_product_lanes_avx2(p, xz, lanes, f, y, y4) };
            return;
        }
        for (x, y) in xz.into_iter().zip(y).take(lanes) {
            self.solve_product(p, x, f, y);
        }
    }

    /// # Safety
    /// AVX2 and FMA; the conditions checked in [`BandLdlt::solve_product_lanes`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn solve_product_lanes_avx2(
        &self,
        p: &PairBand,
        xz: [&[f64]; 4],
        lanes: usize,
        f: &[f64],
        y: [&mut [f64]; 4],
        y4: &mut [f64],
    ) {
        // SAFETY: the caller's guarantees.
        unsafe {
            fused_instance!(
                self,
                p.width,
                solve_product_lanes_fused,
                (p, xz, lanes, f, y, y4)
            )
        }
    }

    /// One (row width, half-bandwidth) instance of [`BandLdlt::solve_product_lanes`].
    ///
    /// # Safety
    /// As [`BandLdlt::solve_product_lanes_avx2`], with `p.width == W` and `self.b == B`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline(never)]
    unsafe fn solve_product_lanes_fused<const W: usize, const B: usize>(
        &self,
        p: &PairBand,
        xz: [&[f64]; 4],
        lanes: usize,
        f: &[f64],
        y: [&mut [f64]; 4],
        y4: &mut [f64],
    ) {
        use std::arch::x86_64::*;
        // Four product rows are about four times the chain's latency of a row: a short ring
        // suffices to keep them off the chain.
        const LOOKAHEAD: usize = 4;
        let n = self.n;
        assert!(self.fwd.len() >= n * B && self.bwd.len() >= n * B && self.d_inv.len() >= n);
        let mut ring = [_mm256_setzero_pd(); LOOKAHEAD];
        for (i, r) in ring.iter_mut().enumerate().take(n) {
            // SAFETY: i < n, and the caller's guarantees.
            *r = unsafe { pair_rows4_avx2::<W>(p, xz, lanes, i, *f.get_unchecked(i)) };
        }
        let out = y4.as_mut_ptr();
        // fnmadd(l, w, t) = t − l·w rounded once: the lane-wise fma(−l, w, t) of `madd`.
        let mut win = [_mm256_setzero_pd(); B];
        for i in 0..n {
            let slot = i % LOOKAHEAD;
            let mut t = ring[slot];
            if i + LOOKAHEAD < n {
                let k = i + LOOKAHEAD;
                // SAFETY: k < n, and the caller's guarantees.
                ring[slot] = unsafe { pair_rows4_avx2::<W>(p, xz, lanes, k, *f.get_unchecked(k)) };
            }
            let row: &[f64; B] = self.fwd[i * B..i * B + B].try_into().unwrap();
            for m in 0..B {
                t = _mm256_fnmadd_pd(_mm256_set1_pd(row[m]), win[m], t);
            }
            win = std::array::from_fn(|m| if m + 1 < B { win[m + 1] } else { t });
            // SAFETY: i < n and y4 holds 4n values.
            unsafe { _mm256_storeu_pd(out.add(4 * i), t) };
        }
        let [y0, y1, y2, y3] = y;
        let mut win = [_mm256_setzero_pd(); B];
        let mut lanes = [0.0f64; 4];
        for i in (0..n).rev() {
            let row: &[f64; B] = self.bwd[i * B..i * B + B].try_into().unwrap();
            let d = _mm256_set1_pd(self.d_inv[i]);
            // SAFETY: as above.
            let mut t = _mm256_mul_pd(unsafe { _mm256_loadu_pd(out.add(4 * i)) }, d);
            for m in (0..B).rev() {
                t = _mm256_fnmadd_pd(_mm256_set1_pd(row[m]), win[m], t);
            }
            win = std::array::from_fn(|m| if m == 0 { t } else { win[m - 1] });
            // SAFETY: `lanes` holds four values; every output holds n (asserted by the caller).
            unsafe {
                _mm256_storeu_pd(lanes.as_mut_ptr(), t);
                *y0.get_unchecked_mut(i) = lanes[0];
                *y1.get_unchecked_mut(i) = lanes[1];
                *y2.get_unchecked_mut(i) = lanes[2];
                *y3.get_unchecked_mut(i) = lanes[3];
            }
        }
    }

    /// [`BandLdlt::solve_in_place`] with fused multiply–adds.
    ///
    /// # Safety
    /// The CPU must support FMA (checked by the caller).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    unsafe fn solve_fma(&self, x: &mut [f64]) {
        self.solve_with::<true>(x)
    }

    #[inline(always)]
    fn solve_with<const FMA: bool>(&self, x: &mut [f64]) {
        match self.b {
            0 => {
                for (xi, d) in x[..self.n].iter_mut().zip(&self.d_inv) {
                    *xi *= d;
                }
            }
            1 => self.solve_window::<1, FMA>(x),
            2 => self.solve_window::<2, FMA>(x),
            3 => self.solve_window::<3, FMA>(x),
            4 => self.solve_window::<4, FMA>(x),
            5 => self.solve_window::<5, FMA>(x),
            6 => self.solve_window::<6, FMA>(x),
            7 => self.solve_window::<7, FMA>(x),
            8 => self.solve_window::<8, FMA>(x),
            9 => self.solve_window::<9, FMA>(x),
            10 => self.solve_window::<10, FMA>(x),
            _ => self.solve_wide::<FMA>(x),
        }
    }

    /// The plain substitutions, one running sum per row: the reference the fast kernels are
    /// tested against, and the benchmark's fixed yardstick ("a standard LDLᵀ solve").
    pub fn solve_textbook(&self, x: &mut [f64]) {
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

    /// Substitutions for a half-bandwidth B small enough to keep the last B unknowns in
    /// registers. The recurrences are latency-bound (each x_i waits for x_{i−1}); each row is
    /// one chain of multiply–adds taken oldest unknown first, so the term of x_{i−1} is the
    /// only one left when x_{i−1} arrives: one multiply–add of latency per row, and the
    /// earlier terms of row i overlap the ends of rows i−1, i−2, … (with FMA, 4 cycles per row
    /// on the reference machine). The zero-padded storage before column 0 (and past the last
    /// row) makes every row the same, with the window starting at zero. The diagonal scaling
    /// is fused into the backward pass.
    #[inline(always)]
    fn solve_window<const B: usize, const FMA: bool>(&self, x: &mut [f64]) {
        self.forward_window::<B, FMA, _>(|_, xi| xi, x);
        self.backward_window::<B, FMA>(x);
    }

    /// Forward L z = r of [`BandLdlt::solve_window`], with r_i = `rhs(i, x_i)`: the right-hand
    /// side can be made row by row inside the sweep, where its work (independent of the
    /// recurrence) fills the latency of the chain.
    #[inline(always)]
    fn forward_window<const B: usize, const FMA: bool, R: FnMut(usize, f64) -> f64>(
        &self,
        mut rhs: R,
        x: &mut [f64],
    ) {
        let n = self.n;
        let x = &mut x[..n];
        // win[m] = z_{i−B+m}.
        let mut win = [0.0f64; B];
        for (i, (xi, row)) in x.iter_mut().zip(self.fwd.chunks_exact(B)).enumerate() {
            let row: &[f64; B] = row.try_into().unwrap();
            let mut t = rhs(i, *xi);
            for m in 0..B {
                t = madd::<FMA>(-row[m], win[m], t);
            }
            // A fresh array, not an in-place shift (which becomes a memmove through the
            // stack): the window stays in registers.
            win = std::array::from_fn(|m| if m + 1 < B { win[m + 1] } else { t });
            *xi = t;
        }
    }

    /// Backward Lᵀ x = D⁻¹ z of [`BandLdlt::solve_window`].
    #[inline(always)]
    fn backward_window<const B: usize, const FMA: bool>(&self, x: &mut [f64]) {
        let n = self.n;
        let x = &mut x[..n];
        // win[m] = x_{i+1+m}.
        let mut win = [0.0f64; B];
        let rows = x.iter_mut().zip(self.bwd.chunks_exact(B)).zip(&self.d_inv);
        for ((xi, row), d) in rows.rev() {
            let row: &[f64; B] = row.try_into().unwrap();
            let mut t = *xi * d;
            for m in (0..B).rev() {
                t = madd::<FMA>(-row[m], win[m], t);
            }
            win = std::array::from_fn(|m| if m == 0 { t } else { win[m - 1] });
            *xi = t;
        }
    }

    /// Substitutions for wide bands (the ballast-shear track's half-width 32): the terms of
    /// the unknowns older than the last [`WIDE_TAIL`] are summed in four independent partial
    /// sums (throughput), the last ones are chained one by one from registers (latency), as
    /// in [`BandLdlt::solve_window`].
    #[inline(always)]
    fn solve_wide<const FMA: bool>(&self, x: &mut [f64]) {
        const T: usize = WIDE_TAIL;
        let (n, b) = (self.n, self.b);
        debug_assert!(b > T);
        let x = &mut x[..n];
        let older = |row: &[f64], xs: &[f64]| -> f64 {
            let mut acc = [0.0f64; 4];
            let (r4, x4) = (row.chunks_exact(4), xs.chunks_exact(4));
            let (rr, xr) = (r4.remainder(), x4.remainder());
            for (r, v) in r4.zip(x4) {
                for l in 0..4 {
                    acc[l] = madd::<FMA>(r[l], v[l], acc[l]);
                }
            }
            for (l, (r, v)) in rr.iter().zip(xr).enumerate() {
                acc[l] = madd::<FMA>(*r, *v, acc[l]);
            }
            (acc[0] + acc[1]) + (acc[2] + acc[3])
        };
        // Forward; rows before b have zero-padded storage (x before 0 taken as 0).
        let head = b.min(n);
        for i in 0..head {
            let row = &self.fwd[i * b..i * b + b];
            let mut t = x[i];
            for m in b - i..b {
                t = madd::<FMA>(-row[m], x[i + m - b], t);
            }
            x[i] = t;
        }
        if n > b {
            let mut win = [0.0f64; T];
            win.copy_from_slice(&x[b - T..b]);
            for i in b..n {
                let row = &self.fwd[i * b..i * b + b];
                let mut t = x[i] - older(&row[..b - T], &x[i - b..i - T]);
                for m in 0..T {
                    t = madd::<FMA>(-row[b - T + m], win[m], t);
                }
                win = std::array::from_fn(|m| if m + 1 < T { win[m + 1] } else { t });
                x[i] = t;
            }
        }
        // Backward; bwd[i b + m] = L(i+1+m, i), zero past the last row.
        for i in (n.saturating_sub(b)..n).rev() {
            let row = &self.bwd[i * b..i * b + b];
            let mut t = x[i] * self.d_inv[i];
            for m in 0..n - 1 - i {
                t = madd::<FMA>(-row[m], x[i + 1 + m], t);
            }
            x[i] = t;
        }
        if n > b {
            let mut win = [0.0f64; T];
            win.copy_from_slice(&x[n - b..n - b + T]);
            for i in (0..n - b).rev() {
                let row = &self.bwd[i * b..i * b + b];
                let mut t = x[i] * self.d_inv[i] - older(&row[T..], &x[i + 1 + T..i + 1 + b]);
                for m in (0..T).rev() {
                    t = madd::<FMA>(-row[m], win[m], t);
                }
                win = std::array::from_fn(|m| if m == 0 { t } else { win[m - 1] });
                x[i] = t;
            }
        }
    }
}

/// Unknowns chained from registers in [`BandLdlt::solve_wide`].
const WIDE_TAIL: usize = 4;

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
        f.solve_textbook(&mut g);
        f.solve_in_place(&mut r);
        for i in 0..60 {
            assert!((r[i] - x_true[i]).abs() < 1e-12 && (g[i] - r[i]).abs() < 1e-13);
        }
    }

    #[test]
    fn every_solve_kernel_matches_the_textbook_substitutions() {
        // Register-window kernels (b ≤ 10) and the wide kernel (b > 10, the ballast-shear
        // band's 32 among them), on bands longer and shorter than the matrix.
        for b in 1..=34 {
            for n in [1, 3, b, b + 1, 2 * b + 3, 97] {
                let a = sample(n, b);
                let f = BandLdlt::factor(&a).unwrap();
                let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.61).sin() + 0.3).collect();
                let mut r = vec![0.0; n];
                a.mul_into(&x_true, &mut r);
                let mut g = r.clone();
                f.solve_textbook(&mut g);
                f.solve_in_place(&mut r);
                for i in 0..n {
                    // Same arithmetic in another order (and fused): rounding-level agreement.
                    assert!((r[i] - g[i]).abs() < 1e-13, "b {b} n {n} row {i}");
                    assert!((r[i] - x_true[i]).abs() < 1e-12, "b {b} n {n} row {i}");
                }
            }
        }
    }

    #[test]
    fn pair_band_kernels_match_the_row_loop_at_every_width() {
        // Fixed-width AVX2 kernels for rows of up to 12 entries, the row loop beyond.
        for b in [1, 2, 3, 5, 7, 9, 12] {
            let n = 45;
            let a = sample(n, b);
            let mut c = sample(n, b);
            c.add(3, 3 + b, 0.5);
            let p = PairBand::new(&a, &c);
            let mut xz = vec![0.0; p.input_len()];
            for j in 0..n {
                xz[p.slot(j)] = (j as f64).sin();
                xz[p.slot(j) + 1] = (j as f64 * 0.3).cos();
            }
            let f: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
            let (mut y, mut y2) = (vec![0.0; n], vec![0.0; n]);
            p.mul_add_into(&xz, &f, &mut y);
            p.mul_add_rows(&xz, &f, &mut y2);
            for i in 0..n {
                assert!(
                    (y[i] - y2[i]).abs() < 1e-12 * (1.0 + y2[i].abs()),
                    "b {b} row {i}"
                );
            }
        }
    }

    #[test]
    fn fused_product_and_solve_give_the_bits_of_the_two_passes() {
        // `solve_product` makes each row of the pair product inside the forward sweep; it must
        // give exactly the product followed by the solve, for every fused width and band
        // (and the unfused fallback beyond them), on matrices shorter and longer than the band.
        for b in [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 14] {
            for n in [2, b + 1, 61] {
                let a = sample(n, b);
                let fac = BandLdlt::factor(&a).unwrap();
                let mut c = sample(n, b);
                c.add(0, b.min(n - 1), 0.25);
                let p = PairBand::new(&a, &c);
                let mut xz = vec![0.0; p.input_len()];
                for j in 0..n {
                    xz[p.slot(j)] = (j as f64 * 0.9).sin();
                    xz[p.slot(j) + 1] = (j as f64 * 0.4).cos();
                }
                let f: Vec<f64> = (0..n).map(|i| 0.1 - i as f64 * 0.01).collect();
                let (mut y, mut y2) = (vec![0.0; n], vec![0.0; n]);
                fac.solve_product(&p, &xz, &f, &mut y);
                p.mul_add_into(&xz, &f, &mut y2);
                fac.solve_in_place(&mut y2);
                for i in 0..n {
                    assert_eq!(y[i].to_bits(), y2[i].to_bits(), "b {b} n {n} row {i}");
                }
            }
        }
    }

    #[test]
    fn four_cases_in_one_sweep_give_the_bits_of_four_solves() {
        // Each lane of the lockstep kernel must reproduce `solve_product` of its own history
        // exactly, for every fused width and band and beyond them (the one-at-a-time path),
        // on matrices shorter and longer than the band, with four, three and two lanes used.
        for b in [1, 2, 3, 5, 7, 8, 10, 11, 20] {
            for n in [1, b + 2, 57] {
                let a = sample(n, b);
                let fac = BandLdlt::factor(&a).unwrap();
                let mut c = sample(n, b);
                c.add(0, b.min(n - 1), 0.25);
                let p = PairBand::new(&a, &c);
                let xz: Vec<Vec<f64>> = (0..4)
                    .map(|l| {
                        (0..p.input_len())
                            .map(|k| ((k * 7 + l * 3) as f64 * 0.37).sin())
                            .collect()
                    })
                    .collect();
                let f: Vec<f64> = (0..n).map(|i| 0.1 - i as f64 * 0.01).collect();
                for (inputs, lanes) in [([0, 1, 2, 3], 4), ([2, 0, 1, 3], 3), ([3, 1, 0, 0], 2)] {
                    let mut out = vec![vec![0.0; n]; 4];
                    let mut y4 = vec![0.0; 4 * n];
                    let [o0, o1, o2, o3] = &mut out[..] else {
                        unreachable!()
                    };
                    fac.solve_product_lanes(
                        &p,
                        inputs.map(|l| &xz[l][..]),
                        lanes,
                        &f,
                        [o0, o1, o2, o3],
                        &mut y4,
                    );
                    for (lane, &l) in inputs.iter().enumerate().take(lanes) {
                        let mut y = vec![0.0; n];
                        fac.solve_product(&p, &xz[l], &f, &mut y);
                        for i in 0..n {
                            assert_eq!(
                                out[lane][i].to_bits(),
                                y[i].to_bits(),
                                "b {b} n {n} lanes {lanes} lane {lane} row {i}"
                            );
                        }
                    }
                }
            }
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
