//! Flexibility columns A⁻¹e_j of the factorised base matrix (MODEL.md §7).
//!
//! The condensed Newton step needs G = SᵀA⁻¹S and the recovery q = y − A⁻¹S f for the few DOFs
//! in S. A DOF's column is computed once, with one banded solve, when the contact window or a
//! changed support first reaches it, and is kept until A is refactorised; slots are reused
//! first-in first-out, never for a DOF still in S. The storage is allocated once and grows
//! only when a step couples more DOFs than it holds.
//!
//! A column of the dynamic A = K + M/(βΔt²) + … decays fast away from its DOF (the mass term
//! dominates at small Δt): each column keeps the range of rows outside which its entries are
//! below [`NEGLIGIBLE`] of its largest, and the recovery walks only that range — the work
//! follows the reach of one step's wave, not the track length.

use crate::band::BandLdlt;

/// Cache of columns of A⁻¹ for the DOFs that have been in S.
#[derive(Clone, Debug)]
pub(crate) struct ColumnCache {
    n: usize,
    slot_of: Vec<u32>,
    owner: Vec<usize>,
    cols: Vec<f64>,
    /// Rows lo..hi of each slot's column outside which its entries are negligible.
    range: Vec<(u32, u32)>,
    next: usize,
    pub(crate) solves: usize,
    /// Rows in the supports of the columns solved, summed.
    pub(crate) rows: usize,
}

/// Entries of a column below this fraction of its largest are left out of the recovery: a
/// contact force of 1 MN on a column of 1e-9 m/N moves a DOF by at most 1e-23 m through them,
/// below half the spacing of doubles at any displacement above 1e-7 m (so the recovered state
/// is the same to the bit wherever it matters).
pub(crate) const NEGLIGIBLE: f64 = 1e-20;

/// Marker of "no slot" / "not in the set".
pub(crate) const NONE: u32 = u32::MAX;

impl ColumnCache {
    pub(crate) fn new(n: usize, cap: usize) -> Self {
        Self {
            n,
            slot_of: vec![NONE; n],
            owner: vec![usize::MAX; cap],
            cols: vec![0.0; n * cap],
            range: vec![(0, 0); cap],
            next: 0,
            solves: 0,
            rows: 0,
        }
    }

    pub(crate) fn clear(&mut self) {
        for o in self.owner.iter_mut() {
            if *o != usize::MAX {
                self.slot_of[*o] = NONE;
                *o = usize::MAX;
            }
        }
        self.next = 0;
    }

    /// Makes sure the column of `dof` is cached; `in_use` marks DOFs that must not be evicted.
    pub(crate) fn ensure(&mut self, dof: usize, fac: &BandLdlt, in_use: &[u32]) {
        if self.slot_of[dof] != NONE {
            return;
        }
        let cap = self.owner.len();
        let mut slot = self.next;
        for _ in 0..cap {
            let o = self.owner[slot];
            if o == usize::MAX || in_use[o] == NONE {
                break;
            }
            slot = (slot + 1) % cap;
        }
        let mut o = self.owner[slot];
        if o != usize::MAX && in_use[o] != NONE {
            // Every slot holds a DOF of the coupled set (many one-sided links changed state
            // together): grow the cache. This allocates, once, in a rare step; the usual
            // steps stay allocation-free.
            slot = cap;
            let grown = 2 * cap.max(1);
            self.owner.resize(grown, usize::MAX);
            self.cols.resize(self.n * grown, 0.0);
            self.range.resize(grown, (0, 0));
            o = usize::MAX;
        }
        if o != usize::MAX {
            self.slot_of[o] = NONE;
        }
        self.owner[slot] = dof;
        self.slot_of[dof] = slot as u32;
        self.next = (slot + 1) % cap;
        let col = &mut self.cols[slot * self.n..(slot + 1) * self.n];
        col.fill(0.0);
        col[dof] = 1.0;
        fac.solve_in_place(col);
        let cut = NEGLIGIBLE * col.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        // A non-finite entry counts as significant, so that it reaches the state and the
        // step's divergence check.
        let significant = |c: &f64| c.abs() > cut || !c.is_finite();
        let lo = col.iter().position(significant).unwrap_or(0);
        let hi = col.iter().rposition(significant).map_or(lo, |r| r + 1);
        self.range[slot] = (lo as u32, hi as u32);
        self.solves += 1;
        self.rows += hi - lo;
    }

    /// The column of `dof` over the rows where it is not negligible, and the first row.
    #[inline]
    pub(crate) fn col_support(&self, dof: usize) -> (usize, &[f64]) {
        let s = self.slot_of[dof] as usize;
        let (lo, hi) = self.range[s];
        let base = s * self.n;
        (
            lo as usize,
            &self.cols[base + lo as usize..base + hi as usize],
        )
    }

    #[inline]
    pub(crate) fn col(&self, dof: usize) -> &[f64] {
        let s = self.slot_of[dof] as usize;
        &self.cols[s * self.n..(s + 1) * self.n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::band::SymBand;

    /// The factor of the tridiagonal (−1, 4, −1) of order n.
    fn tridiagonal(n: usize) -> BandLdlt {
        let mut a = SymBand::zeros(n, 1);
        for i in 0..n {
            a.add(i, i, 4.0);
            if i + 1 < n {
                a.add(i, i + 1, -1.0);
            }
        }
        BandLdlt::factor(&a).unwrap()
    }

    #[test]
    fn a_column_keeps_the_rows_where_it_is_not_negligible() {
        // Tridiagonal (−1, 4, −1): away from the ends A⁻¹ decays as r^|i−d| with
        // r = 2 − √3 = 0.2679 (the root below 1 of r² − 4r + 1 = 0). r^k > 1e-20 for
        // k < 20 ln 10 / −ln r = 34.97, so the support is d ± 34: 69 rows of 2000, and the
        // rows left out are below the cut.
        let n = 2000;
        let fac = tridiagonal(n);
        let mut cache = ColumnCache::new(n, 2);
        let in_use = vec![NONE; n];
        let d = 1000;
        cache.ensure(d, &fac, &in_use);
        let (lo, part) = cache.col_support(d);
        assert_eq!((lo, part.len()), (d - 34, 69));
        let full = cache.col(d);
        let max = full.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        for (i, c) in full.iter().enumerate() {
            if i < lo || i >= lo + part.len() {
                assert!(c.abs() <= NEGLIGIBLE * max, "row {i}: {c:e}");
            }
        }
    }

    /// Defect 20 of the hardening issue: a coupled set larger than the cache panicked
    /// ("column cache too small for the coupled set"); the cache now grows.
    #[test]
    fn a_coupled_set_larger_than_the_cache_grows_it_and_keeps_every_column() {
        let n = 6;
        let fac = tridiagonal(n);
        let mut cache = ColumnCache::new(n, 2);
        let mut in_use = vec![NONE; n];
        for (k, d) in [0usize, 2, 3, 5].into_iter().enumerate() {
            in_use[d] = k as u32;
            cache.ensure(d, &fac, &in_use);
        }
        // Each cached column solves A c = e_d: check A c against e_d for every DOF in use.
        for d in [0usize, 2, 3, 5] {
            let c = cache.col(d);
            for i in 0..n {
                let mut r = 4.0 * c[i];
                if i > 0 {
                    r -= c[i - 1];
                }
                if i + 1 < n {
                    r -= c[i + 1];
                }
                let e = if i == d { 1.0 } else { 0.0 };
                assert!((r - e).abs() < 1e-12, "column {d}, row {i}: {r}");
            }
        }
    }
}
