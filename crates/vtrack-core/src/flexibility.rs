//! Flexibility columns A⁻¹e_j of the factorised base matrix (MODEL.md §7).
//!
//! The condensed Newton step needs G = SᵀA⁻¹S and the recovery q = y − A⁻¹S f for the few DOFs
//! in S. A DOF's column is computed once, with one banded solve, when the contact window or a
//! changed support first reaches it, and is kept until A is refactorised; slots are reused
//! first-in first-out, never for a DOF still in S. The storage is allocated once and grows
//! only when a step couples more DOFs than it holds.

use crate::band::BandLdlt;

/// Cache of columns of A⁻¹ for the DOFs that have been in S.
#[derive(Clone, Debug)]
pub(crate) struct ColumnCache {
    n: usize,
    slot_of: Vec<u32>,
    owner: Vec<usize>,
    cols: Vec<f64>,
    next: usize,
    pub(crate) solves: usize,
}

/// Marker of "no slot" / "not in the set".
pub(crate) const NONE: u32 = u32::MAX;

impl ColumnCache {
    pub(crate) fn new(n: usize, cap: usize) -> Self {
        Self {
            n,
            slot_of: vec![NONE; n],
            owner: vec![usize::MAX; cap],
            cols: vec![0.0; n * cap],
            next: 0,
            solves: 0,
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
        self.solves += 1;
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

    /// Defect 20 of the hardening issue: a coupled set larger than the cache panicked
    /// ("column cache too small for the coupled set"); the cache now grows.
    #[test]
    fn a_coupled_set_larger_than_the_cache_grows_it_and_keeps_every_column() {
        let n = 6;
        let mut a = SymBand::zeros(n, 1);
        for i in 0..n {
            a.add(i, i, 4.0);
            if i + 1 < n {
                a.add(i, i + 1, -1.0);
            }
        }
        let fac = BandLdlt::factor(&a).unwrap();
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
