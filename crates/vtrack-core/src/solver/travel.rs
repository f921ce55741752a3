//! Moving a travelling track window on by one bay (issue 26; sizing and ends in
//! [`crate::window`]).
//!
//! The rear bay leaves and a bay enters at the front: the model of the next span is built
//! (the entering sleeper brings its own properties), the state of every DOF that stays moves
//! one bay back in the numbering (the numbering is periodic by a bay: 2 DOFs per rail node and
//! 4 per sleeper), the entering bay is put at its static equilibrium under gravity with the
//! rail's current state at the node it joins, and each support link keeps its state under
//! its new number. On a uniform track the next span's matrices are the same bits as the
//! current ones: then the factorised operator and the cached columns of its inverse stay as
//! they are; otherwise the operator is rebuilt and refactorised (a banded factorisation, a
//! fraction of a millisecond, once a bay).

use super::{Mode, RunError, Simulation, Travel};
use crate::band::SymBand;
use crate::config::Config;
use crate::dense::DenseLu;
use crate::model::{Link, LinkKind, Model, Span};

impl Simulation {
    /// Attaches the travelling window of a configuration that has one.
    pub(crate) fn set_window(&mut self, cfg: &Config) {
        self.window = crate::window::plan(cfg).map(|plan| {
            // The rail top is built once and handed from span to span: the copy kept for
            // building spans does not need the (possibly long) measured profile.
            let mut cfg = cfg.clone();
            cfg.rail_geometry.points = Vec::new();
            Box::new(Travel { cfg, plan })
        });
    }

    /// Moves the window on while the wheels are more than half a bay past its centre.
    pub(crate) fn travel(&mut self) -> Result<(), RunError> {
        let Some(w) = self.window.as_ref() else {
            return Ok(());
        };
        let centre = self.wheel_position() - 0.5 * w.cfg.vehicle_span();
        if crate::window::should_advance(&w.cfg, w.plan.bays, self.model.first_sleeper, centre) {
            self.shift_one_bay()?;
        }
        Ok(())
    }

    fn shift_one_bay(&mut self) -> Result<(), RunError> {
        let travel = self.window.take().expect("a window");
        let span = Span {
            first_bay: self.model.first_sleeper + 1,
            bays: travel.plan.bays,
            end_damping: Some(travel.plan.end_damping),
        };
        let rail_top = std::mem::take(&mut self.model.rail_top);
        let next = match Model::build_span(&travel.cfg, span, Some(rail_top)) {
            Ok(m) => m,
            Err(e) => {
                self.window = Some(travel);
                return Err(e.into());
            }
        };
        let old = std::mem::replace(&mut self.model, next);
        self.window = Some(travel);

        // DOFs: node i + ne (and its sleeper) becomes node i; the vehicle DOFs stay.
        let bay = old.sleepers[1].sleeper - old.sleepers[0].sleeper;
        let track = old.vehicle_dofs[0];
        for x in [&mut self.u, &mut self.v, &mut self.a] {
            x.copy_within(bay..track, 0);
        }
        let entering = track - bay..track;
        self.settle_entering(entering.clone());
        for d in entering {
            self.v[d] = 0.0;
            self.a[d] = 0.0;
        }

        // Support links under their new numbers; an entering one starts in its static state.
        let n_links = self.model.one_sided.len();
        let old_index = |kind: LinkKind| -> Option<usize> {
            let shifted = match kind {
                LinkKind::Pad(j) => LinkKind::Pad(j + 1),
                LinkKind::Ballast(j) => LinkKind::Ballast(j + 1),
                LinkKind::Midspan(j) => LinkKind::Midspan(j + 1),
                other => other,
            };
            old.one_sided.iter().position(|l| l.kind == shifted)
        };
        let map: Vec<Option<usize>> = self
            .model
            .one_sided
            .iter()
            .map(|l| old_index(l.kind))
            .collect();
        let old_closed = std::mem::take(&mut self.base_closed);
        let old_since = std::mem::take(&mut self.link_since);
        let old_frozen = std::mem::take(&mut self.frozen_active);
        let mut base_closed = Vec::with_capacity(n_links);
        for (li, l) in self.model.one_sided.iter().enumerate() {
            base_closed.push(match map[li] {
                Some(o) => old_closed[o],
                None => l.banded && l.compression(&self.u) > 0.0,
            });
            self.link_since
                .push(map[li].map_or(self.step_index, |o| old_since[o]));
            self.frozen_active
                .push(map[li].is_some_and(|o| old_frozen[o]));
        }
        self.base_closed = base_closed;
        let old_s_links = std::mem::take(&mut self.s_links);
        for (li, m) in map.iter().enumerate() {
            if m.is_some_and(|o| old_s_links.contains(&o)) {
                self.s_links.push(li);
            }
        }

        for c in &mut self.contacts {
            c.set_rail_origin(self.model.rail_origin);
        }
        self.stats.window_shifts += 1;
        let same_operator = old.mass.same_bits(&self.model.mass)
            && old.stiffness.same_bits(&self.model.stiffness)
            && old.damping.same_bits(&self.model.damping)
            && crate::band::same_bits(&old.load, &self.model.load)
            && old_closed == self.base_closed
            && old.one_sided.len() == n_links
            && old
                .one_sided
                .iter()
                .zip(&self.model.one_sided)
                .all(|(a, b)| same_link(a, b));
        if !same_operator {
            self.stats.window_refactorisations += 1;
            self.rebuild(Mode::Dynamic)?;
        }
        for i in 0..self.model.n {
            self.store_history(i);
        }
        self.fill_support_forces();
        // The entering sleeper's pad force at its static equilibrium, before any step moves it.
        let last = self.pad_forces.len() - 1;
        self.static_pad_forces.copy_within(1.., 0);
        self.static_pad_forces[last] = self.pad_forces[last];
        Ok(())
    }

    /// Static displacement of the entering DOFs under gravity with every other DOF held at its
    /// current value: K_EE u_E = f_E − K_EB u_B, the one-sided supports of the bay closed (as
    /// gravity closes the default zero gaps).
    fn settle_entering(&mut self, entering: std::ops::Range<usize>) {
        let m = &self.model;
        let mut k = m.stiffness.clone();
        let mut f = m.load.clone();
        let mut scratch_c = SymBand::zeros(m.n, m.half_bandwidth);
        for l in m.one_sided.iter().filter(|l| l.banded) {
            if (0..l.len).any(|j| entering.contains(&l.dofs[j])) {
                l.assemble(&mut k, &mut scratch_c, &mut f);
            }
        }
        let e0 = entering.start;
        let ne = entering.len();
        let hb = m.half_bandwidth;
        let mut lu = DenseLu::with_capacity(ne);
        let mut rhs = vec![0.0; ne];
        {
            let a = lu.matrix_mut(ne);
            for (r, i) in entering.clone().enumerate() {
                let mut b = f[i];
                for j in i.saturating_sub(hb)..(i + hb + 1).min(m.n) {
                    let kij = k.get(i, j);
                    if entering.contains(&j) {
                        a[r * ne + (j - e0)] = kij;
                    } else {
                        b -= kij * self.u[j];
                    }
                }
                rhs[r] = b;
            }
        }
        if lu.solve(ne, &mut rhs) {
            self.u[entering].copy_from_slice(&rhs);
        }
    }
}

/// Whether two support links are the same spring between the same DOFs.
fn same_link(a: &Link, b: &Link) -> bool {
    a.dofs == b.dofs
        && a.len == b.len
        && a.one_sided == b.one_sided
        && a.banded == b.banded
        && [a.stiffness, a.damping, a.offset]
            .iter()
            .zip([b.stiffness, b.damping, b.offset])
            .chain(a.coef.iter().zip(b.coef))
            .all(|(x, y)| x.to_bits() == y.to_bits())
}
