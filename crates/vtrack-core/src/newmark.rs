//! Newmark time integration coefficients (MODEL.md §7): average acceleration, β = 1/4,
//! γ = 1/2 — unconditionally stable and free of numerical damping for linear systems.

/// Newmark coefficients for a time step (precomputed: they are used for every DOF each step).
#[derive(Clone, Copy, Debug)]
pub struct Newmark {
    pub beta: f64,
    pub gamma: f64,
    pub dt: f64,
    c: [f64; 6],
}

impl Newmark {
    pub fn new(beta: f64, gamma: f64, dt: f64) -> Self {
        let c = [
            1.0 / (beta * dt * dt),
            gamma / (beta * dt),
            1.0 / (beta * dt),
            0.5 / beta - 1.0,
            gamma / beta - 1.0,
            0.5 * dt * (gamma / beta - 2.0),
        ];
        Self { beta, gamma, dt, c }
    }
    /// Average acceleration (trapezoidal): unconditionally stable, no numerical damping.
    pub fn average_acceleration(dt: f64) -> Self {
        Self::new(0.25, 0.5, dt)
    }
    /// Coefficient of M in A = K + a0 M + a1 C.
    pub fn a0(&self) -> f64 {
        self.c[0]
    }
    /// Coefficient of C in A, and ∂v_{n+1}/∂u_{n+1}.
    pub fn a1(&self) -> f64 {
        self.c[1]
    }
    /// Right-hand-side multipliers: r = F + M p + C q.
    #[inline]
    pub fn history(&self, u: f64, v: f64, a: f64) -> (f64, f64) {
        let c = &self.c;
        (
            c[0] * u + c[2] * v + c[3] * a,
            c[1] * u + c[4] * v + c[5] * a,
        )
    }
    /// Velocity and acceleration at n+1 from the displacements at n and n+1.
    #[inline]
    pub fn update(&self, u0: f64, v0: f64, a0: f64, u1: f64) -> (f64, f64) {
        let c = &self.c;
        let du = u1 - u0;
        (
            c[1] * du - c[4] * v0 - c[5] * a0,
            c[0] * du - c[2] * v0 - c[3] * a0,
        )
    }
    /// The part of v_{n+1} that does not depend on u_{n+1}.
    #[inline]
    pub fn velocity_history(&self, v0: f64, a0: f64) -> f64 {
        -self.c[4] * v0 - self.c[5] * a0
    }

    /// Accepts a step for every DOF: v and a at n+1 from u (at n) and `u_new`, and the next
    /// step's history terms (p, q) interleaved in `history` (p_i at 2i, q_i at 2i + 1). Returns
    /// the sum of the p terms in four partial sums (lane i mod 4), finite exactly when the
    /// state is. Four DOFs at a time where the CPU has AVX; the operations and their order are
    /// those of [`Newmark::update`] and [`Newmark::history`], so both paths agree bit for bit.
    pub fn accept(
        &self,
        u: &[f64],
        u_new: &[f64],
        v: &mut [f64],
        a: &mut [f64],
        history: &mut [f64],
    ) -> f64 {
        let n = u.len();
        assert!(u_new.len() == n && v.len() == n && a.len() == n && history.len() >= 2 * n);
        let mut check = [0.0f64; 4];
        let mut start = 0;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX; the lengths are checked above.
            start = unsafe { self.accept_avx(u, u_new, v, a, history, &mut check) };
        }
        for i in start..n {
            let (vel, acc) = self.update(u[i], v[i], a[i], u_new[i]);
            v[i] = vel;
            a[i] = acc;
            let (p, q) = self.history(u_new[i], vel, acc);
            history[2 * i] = p;
            history[2 * i + 1] = q;
            check[i & 3] += p;
        }
        (check[0] + check[1]) + (check[2] + check[3])
    }

    /// The whole groups of four DOFs of [`Newmark::accept`]; returns the first DOF not done.
    ///
    /// # Safety
    /// The CPU must support AVX; `u_new`, `v`, `a` hold `u.len()` values, `history` twice that.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn accept_avx(
        &self,
        u: &[f64],
        u_new: &[f64],
        v: &mut [f64],
        a: &mut [f64],
        history: &mut [f64],
        check: &mut [f64; 4],
    ) -> usize {
        use std::arch::x86_64::*;
        let n = u.len() / 4 * 4;
        let c: [__m256d; 6] = std::array::from_fn(|k| _mm256_set1_pd(self.c[k]));
        // SAFETY: `check` holds four values.
        let mut sum = unsafe { _mm256_loadu_pd(check.as_ptr()) };
        let mut i = 0;
        while i < n {
            // SAFETY: i + 4 <= u.len() and the caller's length guarantees.
            unsafe {
                let u0 = _mm256_loadu_pd(u.as_ptr().add(i));
                let u1 = _mm256_loadu_pd(u_new.as_ptr().add(i));
                let v0 = _mm256_loadu_pd(v.as_ptr().add(i));
                let a0 = _mm256_loadu_pd(a.as_ptr().add(i));
                let du = _mm256_sub_pd(u1, u0);
                let vel = _mm256_sub_pd(
                    _mm256_sub_pd(_mm256_mul_pd(c[1], du), _mm256_mul_pd(c[4], v0)),
                    _mm256_mul_pd(c[5], a0),
                );
                let acc = _mm256_sub_pd(
                    _mm256_sub_pd(_mm256_mul_pd(c[0], du), _mm256_mul_pd(c[2], v0)),
                    _mm256_mul_pd(c[3], a0),
                );
                let p = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(c[0], u1), _mm256_mul_pd(c[2], vel)),
                    _mm256_mul_pd(c[3], acc),
                );
                let q = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(c[1], u1), _mm256_mul_pd(c[4], vel)),
                    _mm256_mul_pd(c[5], acc),
                );
                _mm256_storeu_pd(v.as_mut_ptr().add(i), vel);
                _mm256_storeu_pd(a.as_mut_ptr().add(i), acc);
                // [p0 q0 p2 q2], [p1 q1 p3 q3] -> [p0 q0 p1 q1], [p2 q2 p3 q3].
                let lo = _mm256_unpacklo_pd(p, q);
                let hi = _mm256_unpackhi_pd(p, q);
                let h = history.as_mut_ptr().add(2 * i);
                _mm256_storeu_pd(h, _mm256_permute2f128_pd(lo, hi, 0x20));
                _mm256_storeu_pd(h.add(4), _mm256_permute2f128_pd(lo, hi, 0x31));
                sum = _mm256_add_pd(sum, p);
            }
            i += 4;
        }
        // SAFETY: `check` holds four values.
        unsafe { _mm256_storeu_pd(check.as_mut_ptr(), sum) };
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Error at t = 1 of Newmark on u'' + ω²u = 0, u(0) = 1, u'(0) = 0 (exact cos ωt).
    /// ωt = 6.25π is off the peaks of cos, so the phase error shows at first order.
    fn oscillator_error(dt: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * 3.125;
        let nm = Newmark::average_acceleration(dt);
        let (mut u, mut v, mut a) = (1.0, 0.0, -w * w);
        let steps = (1.0 / dt).round() as usize;
        for _ in 0..steps {
            // (K + a0 M) u1 = M p with M = 1, K = ω², C = 0.
            let (p, _) = nm.history(u, v, a);
            let u1 = p / (w * w + nm.a0());
            let (v1, a1) = nm.update(u, v, a, u1);
            (u, v, a) = (u1, v1, a1);
        }
        (u - (w * 1.0).cos()).abs()
    }

    #[test]
    fn newmark_converges_at_second_order() {
        // Average acceleration is second-order accurate: halving Δt divides the error by 4.
        let (e1, e2, e3) = (
            oscillator_error(1e-3),
            oscillator_error(5e-4),
            oscillator_error(2.5e-4),
        );
        for (a, b) in [(e1, e2), (e2, e3)] {
            let order = (a / b).log2();
            assert!(
                (order - 2.0).abs() < 0.05,
                "observed order {order} ({a:e} -> {b:e})"
            );
        }
    }

    #[test]
    fn vector_accept_matches_the_scalar_update_bit_for_bit() {
        // Both paths perform the same IEEE operations in the same order, so the vector path
        // (when the CPU has it) must reproduce `update` and `history` exactly, tail included.
        let nm = Newmark::average_acceleration(1e-6);
        for n in [1, 4, 7, 13] {
            let f = |k: usize, s: f64| ((k as f64 + 0.3) * s).sin();
            let u: Vec<f64> = (0..n).map(|i| f(i, 1.1) * 1e-3).collect();
            let u_new: Vec<f64> = (0..n).map(|i| u[i] + f(i, 2.3) * 1e-9).collect();
            let (mut v, mut a): (Vec<f64>, Vec<f64>) =
                (0..n).map(|i| (f(i, 0.7), f(i, 3.1) * 50.0)).unzip();
            let (v0, a0) = (v.clone(), a.clone());
            let mut history = vec![0.0; 2 * n];
            let check = nm.accept(&u, &u_new, &mut v, &mut a, &mut history);
            let mut sums = [0.0f64; 4];
            for i in 0..n {
                let (vel, acc) = nm.update(u[i], v0[i], a0[i], u_new[i]);
                let (p, q) = nm.history(u_new[i], vel, acc);
                assert_eq!(v[i].to_bits(), vel.to_bits(), "v[{i}] of {n}");
                assert_eq!(a[i].to_bits(), acc.to_bits(), "a[{i}] of {n}");
                assert_eq!(history[2 * i].to_bits(), p.to_bits(), "p[{i}] of {n}");
                assert_eq!(history[2 * i + 1].to_bits(), q.to_bits(), "q[{i}] of {n}");
                sums[i & 3] += p;
            }
            let expected = (sums[0] + sums[1]) + (sums[2] + sums[3]);
            assert_eq!(check.to_bits(), expected.to_bits());
        }
    }

    #[test]
    fn newmark_update_is_consistent_with_the_history_terms() {
        // a_{n+1} from `update` satisfies a0 u1 − (M p) = a1 (unit mass), by construction.
        let nm = Newmark::average_acceleration(1e-4);
        let (u, v, a, u1) = (0.3, -2.0, 50.0, 0.2998);
        let (p, q) = nm.history(u, v, a);
        let (v1, a1) = nm.update(u, v, a, u1);
        assert!((nm.a0() * u1 - p - a1).abs() < 1e-6 * a1.abs().max(1.0));
        assert!((nm.a1() * u1 - q - v1).abs() < 1e-9);
    }
}
