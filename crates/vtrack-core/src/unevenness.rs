//! Vertical rail-top geometry ΔZ(x) (MODEL.md §5): measured or gridded points interpolated by
//! cubic Hermite polynomials (seed: "second-order Hermite"), plus cosine dips (joints, welds).
//! Positive up, like every displacement of the model.

use crate::interp::cubic_hermite;

/// Cubic Hermite interpolant through (x_i, z_i) with finite-difference slopes.
#[derive(Clone, Debug, PartialEq)]
pub struct HermiteProfile {
    x: Vec<f64>,
    z: Vec<f64>,
    m: Vec<f64>,
    /// (first abscissa, spacing) of knots on a uniform grid, held without their abscissae
    /// (then `x` is empty) and found by a division instead of a search: a generated random
    /// profile, 16 bytes a knot, O(1) an evaluation.
    uniform: Option<(f64, f64)>,
}

impl HermiteProfile {
    /// `points` sorted by strictly increasing x (validated by the configuration).
    pub fn new(points: &[[f64; 2]]) -> Self {
        let x: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let z: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let n = x.len();
        let mut m = vec![0.0; n];
        if n >= 2 {
            for i in 0..n {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                m[i] = (z[b] - z[a]) / (x[b] - x[a]);
            }
        }
        // Points on a uniform grid (a recording car's samples) are held without their
        // abscissae: 16 bytes a point instead of 24, and no search per evaluation.
        let uniform = (n >= 3)
            .then(|| (x[0], (x[n - 1] - x[0]) / (n - 1) as f64))
            .filter(|&(x0, h)| {
                h > 0.0
                    && x.iter()
                        .enumerate()
                        .all(|(i, &xi)| (xi - (x0 + i as f64 * h)).abs() <= 1e-9 * h)
            });
        Self {
            x: if uniform.is_some() { Vec::new() } else { x },
            z,
            m,
            uniform,
        }
    }

    /// Knots every `spacing` from `x0` with values z and slopes m.
    pub fn uniform(x0: f64, spacing: f64, z: Vec<f64>, m: Vec<f64>) -> Self {
        assert_eq!(z.len(), m.len());
        assert!(spacing > 0.0);
        Self {
            x: Vec::new(),
            z,
            m,
            uniform: Some((x0, spacing)),
        }
    }

    /// Number of knots.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }

    /// Abscissa of knot i.
    #[inline]
    fn knot(&self, i: usize) -> f64 {
        match self.uniform {
            Some((x0, h)) => x0 + i as f64 * h,
            None => self.x[i],
        }
    }

    /// Through (x_i, z_i) with given slopes (x, z, dz/dx): a generated profile whose exact
    /// derivative is known.
    pub fn with_slopes(points: &[[f64; 3]]) -> Self {
        Self {
            x: points.iter().map(|p| p[0]).collect(),
            z: points.iter().map(|p| p[1]).collect(),
            m: points.iter().map(|p| p[2]).collect(),
            uniform: None,
        }
    }

    /// The nodes with their slopes: (x, z, dz/dx).
    pub fn nodes(&self) -> Vec<[f64; 3]> {
        (0..self.z.len())
            .map(|i| [self.knot(i), self.z[i], self.m[i]])
            .collect()
    }

    /// (z, dz/dx); outside the points the profile continues flat at the end values.
    #[inline]
    pub fn eval(&self, xq: f64) -> (f64, f64) {
        let n = self.z.len();
        if n == 0 {
            return (0.0, 0.0);
        }
        if xq <= self.knot(0) {
            return (self.z[0], 0.0);
        }
        if xq >= self.knot(n - 1) {
            return (self.z[n - 1], 0.0);
        }
        let (i, h, t) = match self.uniform {
            Some((x0, h)) => {
                let u = (xq - x0) / h;
                // u > 0 here (xq is past the first knot): truncation is the floor, without
                // the library call.
                let i = (u as usize).min(n - 2);
                (i, h, u - i as f64)
            }
            None => {
                let i = self.x.partition_point(|&v| v <= xq) - 1;
                let h = self.x[i + 1] - self.x[i];
                (i, h, (xq - self.x[i]) / h)
            }
        };
        let (v, d) = cubic_hermite(
            t,
            self.z[i],
            self.m[i] * h,
            self.z[i + 1],
            self.m[i + 1] * h,
        );
        (v, d / h)
    }

    /// Upper bound of the interpolant over the knot intervals that meet [a, b] (the bound of
    /// [`HermiteProfile::max_bound`] restricted there; the end values outside the knots).
    pub fn max_bound_within(&self, a: f64, b: f64) -> f64 {
        let n = self.z.len();
        if n == 0 {
            return 0.0;
        }
        let (i0, i1) = match self.uniform {
            Some((x0, h)) => (
                ((a - x0) / h).floor().clamp(0.0, (n - 1) as f64) as usize,
                ((b - x0) / h).ceil().clamp(0.0, (n - 1) as f64) as usize,
            ),
            None => (
                self.x.partition_point(|&v| v <= a).saturating_sub(1),
                self.x.partition_point(|&v| v < b).min(n - 1),
            ),
        };
        let mut best = self.z[i0].max(self.z[i1]);
        for i in i0..i1 {
            let h = self.knot(i + 1) - self.knot(i);
            let v = self.z[i].max(self.z[i + 1])
                + 4.0 / 27.0 * h * (self.m[i].abs() + self.m[i + 1].abs());
            best = best.max(v);
        }
        best
    }

    /// Upper bound of the interpolant: |H10|, |H11| ≤ 4/27 on [0, 1].
    pub fn max_bound(&self) -> f64 {
        let n = self.z.len();
        let mut b = self.z.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        for i in 0..n.saturating_sub(1) {
            let h = self.knot(i + 1) - self.knot(i);
            let v = self.z[i].max(self.z[i + 1])
                + 4.0 / 27.0 * h * (self.m[i].abs() + self.m[i + 1].abs());
            b = b.max(v);
        }
        if n == 0 {
            0.0
        } else {
            b
        }
    }
}

/// A cosine dip of `depth` (m, positive down) and `length` starting at `start`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CosineDip {
    pub start: f64,
    pub length: f64,
    pub depth: f64,
}

/// A step in the rail top (step joint): the height changes by `height` (m, + up) over a
/// smooth ramp (cubic smoothstep) of length `ramp` starting at `start`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampStep {
    pub start: f64,
    pub ramp: f64,
    pub height: f64,
}

/// The rail top: a gridded profile plus dips (a negative depth is a bump, e.g. a weld) and steps.
#[derive(Clone, Debug, Default)]
pub struct RailTop {
    grid: Option<HermiteProfile>,
    dips: Vec<CosineDip>,
    steps: Vec<RampStep>,
    bound: f64,
    /// The part of `bound` from the dips and steps.
    features: f64,
}

impl RailTop {
    pub fn new(grid: Option<HermiteProfile>, dips: Vec<CosineDip>) -> Self {
        Self::with_steps(grid, dips, Vec::new())
    }

    pub fn with_steps(
        grid: Option<HermiteProfile>,
        dips: Vec<CosineDip>,
        steps: Vec<RampStep>,
    ) -> Self {
        let mut bound = grid.as_ref().map_or(0.0, |g| g.max_bound().max(0.0));
        let features = dips.iter().map(|d| (-d.depth).max(0.0)).sum::<f64>()
            + steps.iter().map(|s| s.height.max(0.0)).sum::<f64>();
        bound += dips.iter().map(|d| (-d.depth).max(0.0)).sum::<f64>();
        bound += steps.iter().map(|s| s.height.max(0.0)).sum::<f64>();
        Self {
            grid,
            dips,
            steps,
            bound,
            features,
        }
    }

    pub fn is_flat(&self) -> bool {
        self.grid.is_none() && self.dips.is_empty() && self.steps.is_empty()
    }

    /// (ΔZ, dΔZ/dx) at x.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let mut s = self.grid.as_ref().map_or((0.0, 0.0), |g| g.eval(x));
        for d in &self.dips {
            let u = x - d.start;
            if u > 0.0 && u < d.length {
                let w = std::f64::consts::TAU / d.length;
                s.0 -= 0.5 * d.depth * (1.0 - (w * u).cos());
                s.1 -= 0.5 * d.depth * w * (w * u).sin();
            }
        }
        for st in &self.steps {
            let u = (x - st.start) / st.ramp;
            if u >= 1.0 {
                s.0 += st.height;
            } else if u > 0.0 {
                s.0 += st.height * u * u * (3.0 - 2.0 * u);
                s.1 += st.height * 6.0 * u * (1.0 - u) / st.ramp;
            }
        }
        s
    }

    /// An upper bound of ΔZ over the whole rail.
    pub fn max_height(&self) -> f64 {
        self.bound
    }

    /// Upper bound of the rail top over [a, b]: the gridded profile's there (a random
    /// profile's global bound is its largest long wave, far above what a contact window
    /// meets), the dips' and steps' as in [`RailTop::max_height`].
    #[inline]
    pub fn max_height_within(&self, a: f64, b: f64) -> f64 {
        match &self.grid {
            None => self.bound,
            Some(g) => g.max_bound_within(a, b).max(0.0) + self.features,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The local bound holds every value of the interpolant over its interval, on a uniform
    /// and a scattered grid, and is far below the global bound of a long wave's profile.
    #[test]
    fn the_local_bound_holds_the_profile_over_its_interval() {
        let h = 0.01;
        let n = 2001;
        let z: Vec<f64> = (0..n).map(|i| (0.3 * i as f64 * h).sin() * 1e-3).collect();
        let m: Vec<f64> = (0..n)
            .map(|i| 0.3e-3 * (0.3 * i as f64 * h).cos())
            .collect();
        let u = HermiteProfile::uniform(0.0, h, z.clone(), m.clone());
        let pts: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 * h, z[i], m[i]]).collect();
        let s = HermiteProfile::with_slopes(&pts);
        for p in [&u, &s] {
            for (a, b) in [(-1.0, 0.05), (3.333, 3.47), (10.0, 10.14), (19.95, 25.0)] {
                let bound = p.max_bound_within(a, b);
                for k in 0..=200 {
                    let x = a + (b - a) * k as f64 / 200.0;
                    assert!(
                        p.eval(x).0 <= bound + 1e-15,
                        "{x}: {} > {bound}",
                        p.eval(x).0
                    );
                }
            }
            // Near the wave's trough the local bound is far below the crest.
            assert!(p.max_bound_within(15.6, 15.8) < -0.9e-3);
            assert!((u.eval(3.3333).0 - s.eval(3.3333).0).abs() < 1e-15);
        }
    }

    /// Evenly spaced points are held as a uniform grid (no abscissae) and interpolate as the
    /// same points held with their abscissae; uneven ones keep them.
    #[test]
    fn evenly_spaced_points_are_held_compactly_and_interpolate_alike() {
        let pts: Vec<[f64; 2]> = (0..1001)
            .map(|i| [2.0 + i as f64 * 0.25, (0.7 * i as f64).sin() * 1e-3])
            .collect();
        let p = HermiteProfile::new(&pts);
        assert!(p.x.is_empty() && p.uniform.is_some());
        let q = HermiteProfile::with_slopes(&p.nodes());
        assert!(q.uniform.is_none());
        for k in 0..5000 {
            let x = 1.9 + k as f64 * 0.0503;
            let (a, b) = (p.eval(x), q.eval(x));
            assert!(
                (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-12,
                "{x}"
            );
        }
        let mut uneven = pts.clone();
        uneven[500][0] += 0.01;
        assert!(HermiteProfile::new(&uneven).uniform.is_none());
    }

    #[test]
    fn hermite_reproduces_a_quadratic_in_the_interior() {
        // Central-difference slopes are exact for a parabola on a uniform grid, and a cubic
        // Hermite interpolant with exact slopes reproduces any cubic.
        let pts: Vec<[f64; 2]> = (0..11)
            .map(|i| [i as f64 * 0.1, (i as f64 * 0.1).powi(2)])
            .collect();
        let p = HermiteProfile::new(&pts);
        for xq in [0.15, 0.42, 0.77] {
            let (z, dz) = p.eval(xq);
            assert!((z - xq * xq).abs() < 1e-14 && (dz - 2.0 * xq).abs() < 1e-12);
        }
        assert!(p.max_bound() >= 1.0);
    }

    #[test]
    fn a_step_joint_rises_smoothly_by_its_height() {
        let r = RailTop::with_steps(
            None,
            vec![],
            vec![RampStep {
                start: 2.0,
                ramp: 0.01,
                height: 5e-4,
            }],
        );
        assert_eq!(r.eval(1.9), (0.0, 0.0));
        assert_eq!(r.eval(2.5).0, 5e-4);
        // Mid-ramp: half the height at the steepest slope 1.5 h / ramp.
        let (z, dz) = r.eval(2.005);
        assert!((z - 2.5e-4).abs() < 1e-15 && (dz - 0.075).abs() < 1e-12);
        assert_eq!(r.max_height(), 5e-4);
    }

    #[test]
    fn cosine_dip_has_its_depth_at_mid_length() {
        let r = RailTop::new(
            None,
            vec![CosineDip {
                start: 1.0,
                length: 0.4,
                depth: 2e-3,
            }],
        );
        assert!((r.eval(1.2).0 + 2e-3).abs() < 1e-15);
        assert_eq!(r.eval(0.9), (0.0, 0.0));
        assert_eq!(r.max_height(), 0.0);
    }
}
