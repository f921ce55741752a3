//! The track at rest: its frequency response (point and transfer receptance), a hammer
//! impulse in the time domain, and the track decay rate (EN 15461 / ISO 3095).
//!
//! The matrices are the run's own (the assembled M, C, K of the track DOFs; the vehicle's DOFs,
//! coupled to the rail only through the contact, are left out), with each one-sided support
//! (pad, ballast gap, mid-span contact) linearised in its state under the track's own weight:
//! closed links are springs and dampers, open ones absent. That state comes from an
//! active-set loop on the static equilibrium K u = F_gravity (a link in tension opens, a closed
//! gap closes, until nothing changes).
//!
//! Receptance α(ω) = w(x_r)/F(x_e): one solve of the complex-symmetric dynamic stiffness
//! D(ω) = K − ω²M + iωC per frequency, by a banded LDLᵀ without pivoting (D is symmetric, not
//! Hermitian; with damping its pivots stay away from zero), the force spread to the rail DOFs
//! by the element's shape functions at x_e and the response read back by them at x_r.
//!
//! Decay rate (EN 15461:2008+A1:2010 §6, the ISO 3095 track criterion): in each third-octave
//! band, DR = 4.343 / Σₙ (|A(xₙ)|² / |A(x₀)|²) Δxₙ dB/m, with A the transfer function
//! (receptance; the ratio is the same for mobility or accelerance) band-averaged in energy and
//! Δxₙ the spacing around position n (half-way to each neighbour). For a single propagating
//! wave e^{−ikx} that sum is 1/(2 Im k), and DR = 8.686 Im k; the near field counts too (tested
//! on the Winkler rail against the closed-form integral of both waves).

use crate::band::ldlt::Ldlt;
use crate::band::{BandLdlt, SymBand};
use crate::model::Model;
use crate::newmark::Newmark;
pub use rustfft::num_complex::Complex64;

/// The linearised track and its static state under its own weight.
pub struct TrackAtRest<'m> {
    pub model: &'m Model,
    /// Track DOFs (0..n; the vehicle's follow).
    pub n: usize,
    hb: usize,
    /// Band storage, row-major, `2·hb + 1` per row: entry (i, j) at i·w + (j + hb − i).
    k: Vec<f64>,
    c: Vec<f64>,
    m: Vec<f64>,
    /// Each one-sided link: closed in the static state.
    pub closed: Vec<bool>,
    /// The static displacement under the track's weight, m.
    pub static_u: Vec<f64>,
    /// With the vehicle standing on the rail: each wheel's DOF, the rail's shape functions at
    /// its contact and the contact's linearised stiffness (N/m); empty for the track alone.
    pub wheels: Vec<WheelSpring>,
}

/// A wheel on the rail of the linearised vehicle–track: the wheel's DOF, the rail's shape
/// functions at its contact, the contact's tangent stiffness (N/m).
#[derive(Clone, Debug, PartialEq)]
pub struct WheelSpring {
    pub dof: usize,
    pub shape: [(usize, f64); 4],
    pub stiffness: f64,
}

/// Why the track at rest has no linear model.
#[derive(Clone, Debug, PartialEq)]
pub struct AtRestError(pub String);

impl std::fmt::Display for AtRestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for AtRestError {}

impl<'m> TrackAtRest<'m> {
    pub fn new(model: &'m Model) -> Result<Self, AtRestError> {
        let n = model.vehicle_dofs.first().copied().unwrap_or(model.n);
        let hb = model.half_bandwidth;
        let copy = |a: &SymBand| {
            let mut s = SymBand::zeros(n, hb);
            for i in 0..n {
                for j in i..(i + hb + 1).min(n) {
                    let v = a.get(i, j);
                    if v != 0.0 {
                        s.add(i, j, v);
                    }
                }
            }
            s
        };
        let (k0, c0, m0) = (
            copy(&model.stiffness),
            copy(&model.damping),
            copy(&model.mass),
        );
        let load0: Vec<f64> = model.load[..n].to_vec();
        let track_link = |l: &crate::model::Link| l.dofs[..l.len].iter().all(|&d| d < n);
        let mut closed: Vec<bool> = model
            .one_sided
            .iter()
            .map(|l| track_link(l) && l.offset <= 0.0)
            .collect();
        let mut u = vec![0.0; n];
        let mut k = k0.clone();
        let mut c = c0.clone();
        let mut settled = false;
        for _ in 0..100 {
            k.clone_from(&k0);
            c.clone_from(&c0);
            let mut f = load0.clone();
            for (l, &on) in model.one_sided.iter().zip(&closed) {
                if on {
                    l.assemble(&mut k, &mut c, &mut f);
                }
            }
            let fac = BandLdlt::factor(&k).map_err(|e| {
                let (what, fields) = model.describe_dof(e.row);
                AtRestError(format!(
                    "the track at rest is not supported at DOF {} ({what}): pivot {:.3e}; check {fields}",
                    e.row, e.pivot
                ))
            })?;
            u.copy_from_slice(&f);
            fac.solve_in_place(&mut u);
            let mut changed = false;
            for (l, on) in model.one_sided.iter().zip(closed.iter_mut()) {
                if !track_link(l) {
                    continue;
                }
                let now = l.compression(&u) > 0.0;
                if now != *on {
                    *on = now;
                    changed = true;
                }
            }
            if !changed {
                settled = true;
                break;
            }
        }
        if !settled {
            return Err(AtRestError(
                "the supports' contact state under the track's weight does not settle in 100 passes".into(),
            ));
        }
        let band = |a: &SymBand| band_rows(a, n, hb);
        Ok(Self {
            model,
            n,
            hb,
            k: band(&k),
            c: band(&c),
            m: band(&m0),
            closed,
            static_u: u,
            wheels: Vec::new(),
        })
    }

    /// The track with the vehicle standing on it, linearised at a static state `u` (all DOFs,
    /// e.g. `Simulation::new(..).view().u`, the wheels at `wheel_x`): supports closed where
    /// compressed in it, every vehicle DOF and suspension, and each wheel on the rail through
    /// the contact's tangent stiffness `contact_stiffness` (N/m, undamped). The contact
    /// couples DOFs far apart in the numbering: it enters each solve as a low-rank update
    /// (Woodbury), not the band.
    pub fn with_vehicle(
        model: &'m Model,
        u: &[f64],
        wheel_x: &[f64],
        contact_stiffness: f64,
    ) -> Result<Self, AtRestError> {
        let (n, hb) = (model.n, model.half_bandwidth);
        let mut k = model.stiffness.clone();
        let mut c = model.damping.clone();
        let mut f = model.load.clone();
        let closed: Vec<bool> = model
            .one_sided
            .iter()
            .map(|l| l.compression(u) > 0.0)
            .collect();
        for (l, &on) in model.one_sided.iter().zip(&closed) {
            if on {
                l.assemble(&mut k, &mut c, &mut f);
            }
        }
        let band = |a: &SymBand| band_rows(a, n, hb);
        let mut t = Self {
            model,
            n,
            hb,
            k: band(&k),
            c: band(&c),
            m: band(&model.mass),
            closed,
            static_u: u.to_vec(),
            wheels: Vec::new(),
        };
        if !(contact_stiffness.is_finite() && contact_stiffness > 0.0) {
            return Err(AtRestError(format!(
                "contact stiffness {contact_stiffness} N/m: must be positive"
            )));
        }
        for (wh, &x) in model.wheels.iter().zip(wheel_x) {
            let shape = t.rail_shape(x);
            t.wheels.push(WheelSpring {
                dof: wh.dof,
                shape,
                stiffness: contact_stiffness,
            });
        }
        Ok(t)
    }

    /// The rail DOFs at x and their shape-function weights for the deflection there.
    pub fn rail_shape(&self, x: f64) -> [(usize, f64); 4] {
        let m = self.model;
        let le = m.element_length;
        let e = ((x / le).floor().max(0.0) as usize).min(m.elements() - 1);
        let d = [
            m.rail_w[e],
            m.rail_theta[e],
            m.rail_w[e + 1],
            m.rail_theta[e + 1],
        ];
        let mut out = [(0, 0.0); 4];
        let mut q = vec![0.0; m.n];
        for (j, &dof) in d.iter().enumerate() {
            q[dof] = 1.0;
            out[j] = (dof, m.rail_deflection(&q, x).0);
            q[dof] = 0.0;
        }
        out
    }

    /// Receptances at `freqs` (Hz) for a unit force on the rail at `at` (m): one row per
    /// frequency, one column per response position (m).
    pub fn receptance(&self, at: f64, responses: &[f64], freqs: &[f64]) -> Vec<Vec<Complex64>> {
        let src = self.rail_shape(at);
        let outs: Vec<[(usize, f64); 4]> = responses.iter().map(|&x| self.rail_shape(x)).collect();
        let mut solver = ComplexBand::new(self.n, self.hb);
        let mut x = vec![Complex64::new(0.0, 0.0); self.n];
        let nw = self.wheels.len();
        let mut yv = vec![vec![Complex64::new(0.0, 0.0); self.n]; nw];
        freqs
            .iter()
            .map(|&f| {
                let om = std::f64::consts::TAU * f;
                solver.factor(&self.k, &self.c, &self.m, om);
                x.iter_mut().for_each(|v| *v = Complex64::new(0.0, 0.0));
                for &(d, s) in &src {
                    x[d] += s;
                }
                solver.solve(&mut x);
                if nw > 0 {
                    // Woodbury: (B + V K Vᵀ)⁻¹f = y − Y (K⁻¹ + VᵀY)⁻¹ Vᵀy, Y = B⁻¹V.
                    for (wh, y) in self.wheels.iter().zip(yv.iter_mut()) {
                        wh.direction(y);
                        solver.solve(y);
                    }
                    let mut a = vec![Complex64::new(0.0, 0.0); nw * nw];
                    let mut b: Vec<Complex64> =
                        self.wheels.iter().map(|wh| wh.stretch(&x)).collect();
                    for (r, wr) in self.wheels.iter().enumerate() {
                        for cidx in 0..nw {
                            a[r * nw + cidx] = wr.stretch(&yv[cidx]);
                        }
                        a[r * nw + r] += 1.0 / wr.stiffness;
                    }
                    small_solve(&mut a, &mut b, nw);
                    for (cidx, y) in yv.iter().enumerate() {
                        for i in 0..self.n {
                            x[i] -= y[i] * b[cidx];
                        }
                    }
                }
                outs.iter()
                    .map(|sh| sh.iter().map(|&(d, s)| x[d] * s).sum())
                    .collect()
            })
            .collect()
    }

    /// Decay rates (dB/m, module doc) in the third-octave bands centred at `bands` (Hz): force
    /// at `at`, transfer receptances at `at + d` for each distance d of `distances` (m,
    /// ascending from 0, all on the rail), each band averaged in energy over `per_band`
    /// frequencies log-spaced between its edges f_c·2^{∓1/6}.
    pub fn decay_rates(
        &self,
        at: f64,
        distances: &[f64],
        bands: &[f64],
        per_band: usize,
    ) -> Vec<f64> {
        let xs: Vec<f64> = distances.iter().map(|d| at + d).collect();
        let k = per_band.max(1);
        bands
            .iter()
            .map(|&fc| {
                let (lo, hi) = (fc * 2f64.powf(-1.0 / 6.0), fc * 2f64.powf(1.0 / 6.0));
                let freqs: Vec<f64> = (0..k)
                    .map(|j| lo * (hi / lo).powf((j as f64 + 0.5) / k as f64))
                    .collect();
                let r = self.receptance(at, &xs, &freqs);
                let energy: Vec<f64> = (0..xs.len())
                    .map(|n| r.iter().map(|row| row[n].norm_sqr()).sum::<f64>() / k as f64)
                    .collect();
                decay_rate(distances, &energy)
            })
            .collect()
    }

    /// A hammer blow at `at`: a half-sine force pulse of `peak` N lasting `pulse` s, the
    /// track starting at rest in its static state; Newmark (average acceleration) with step
    /// `dt` for `duration` s on the same matrices. Returns (time, force, deflection at each of
    /// `responses` relative to the static state).
    pub fn hammer(
        &self,
        at: f64,
        responses: &[f64],
        peak: f64,
        pulse: f64,
        dt: f64,
        duration: f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
        let (n, hb, w) = (self.n, self.hb, 2 * self.hb + 1);
        let nm = Newmark::average_acceleration(dt);
        let mut a = SymBand::zeros(n, hb);
        for i in 0..n {
            for j in i..(i + hb + 1).min(n) {
                let s = i * w + (j + hb - i);
                let v = self.k[s] + nm.a0() * self.m[s] + nm.a1() * self.c[s];
                if v != 0.0 {
                    a.add(i, j, v);
                }
            }
        }
        let fac = BandLdlt::factor(&a).expect("K + a0 M + a1 C of a supported track is definite");
        let src = self.rail_shape(at);
        let outs: Vec<[(usize, f64); 4]> = responses.iter().map(|&x| self.rail_shape(x)).collect();
        let steps = (duration / dt).round() as usize;
        let (mut u, mut v, mut acc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut p, mut q, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut time = Vec::with_capacity(steps + 1);
        let mut force = Vec::with_capacity(steps + 1);
        let mut resp = vec![Vec::with_capacity(steps + 1); responses.len()];
        let pulse_at = |t: f64| {
            if t < pulse {
                peak * (std::f64::consts::PI * t / pulse).sin()
            } else {
                0.0
            }
        };
        let record = |u: &[f64], resp: &mut Vec<Vec<f64>>| {
            for (o, sh) in resp.iter_mut().zip(&outs) {
                o.push(sh.iter().map(|&(d, s)| u[d] * s).sum());
            }
        };
        time.push(0.0);
        force.push(0.0);
        record(&u, &mut resp);
        let mv = |band: &[f64], x: &[f64], y: &mut [f64]| band_mul(band, n, hb, x, y);
        let mut mp = vec![0.0; n];
        let mut cq = vec![0.0; n];
        for step in 1..=steps {
            let t = step as f64 * dt;
            for i in 0..n {
                let (pi, qi) = nm.history(u[i], v[i], acc[i]);
                p[i] = pi;
                q[i] = qi;
            }
            mv(&self.m, &p, &mut mp);
            mv(&self.c, &q, &mut cq);
            for i in 0..n {
                r[i] = mp[i] + cq[i];
            }
            let f = pulse_at(t);
            for &(d, s) in &src {
                r[d] += f * s;
            }
            fac.solve_in_place(&mut r);
            for i in 0..n {
                let (vi, ai) = nm.update(u[i], v[i], acc[i], r[i]);
                u[i] = r[i];
                v[i] = vi;
                acc[i] = ai;
            }
            time.push(t);
            force.push(f);
            record(&u, &mut resp);
        }
        (time, force, resp)
    }
}

/// The leading n×n block of a symmetric band as full rows, `2·hb + 1` per row: entry (i, j)
/// at i·(2hb+1) + (j + hb − i).
fn band_rows(a: &SymBand, n: usize, hb: usize) -> Vec<f64> {
    let w = 2 * hb + 1;
    let mut s = vec![0.0; n * w];
    for i in 0..n {
        for j in i.saturating_sub(hb)..(i + hb + 1).min(n) {
            s[i * w + (j + hb - i)] = a.get(i, j);
        }
    }
    s
}

/// y = B x for a band of [`band_rows`].
fn band_mul(b: &[f64], n: usize, hb: usize, x: &[f64], y: &mut [f64]) {
    let w = 2 * hb + 1;
    for i in 0..n {
        let mut s = 0.0;
        for j in i.saturating_sub(hb)..(i + hb + 1).min(n) {
            s += b[i * w + (j + hb - i)] * x[j];
        }
        y[i] = s;
    }
}

impl WheelSpring {
    /// y = v, the spring's direction v = e_wheel − N(x) (its energy ½k (vᵀq)²).
    fn direction<T>(&self, y: &mut [T])
    where
        T: Copy + From<f64> + std::ops::Sub<Output = T>,
    {
        y.fill(T::from(0.0));
        y[self.dof] = T::from(1.0);
        for &(d, sh) in &self.shape {
            y[d] = y[d] - T::from(sh);
        }
    }

    /// vᵀy: the spring's stretch in the DOF vector y.
    fn stretch<T>(&self, y: &[T]) -> T
    where
        T: Copy + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        let mut s = y[self.dof];
        for &(d, sh) in &self.shape {
            s = s - y[d] * sh;
        }
        s
    }
}

/// A natural mode of the track at rest (undamped): frequency and shape (track DOFs,
/// M-normalised: φᵀMφ = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct NaturalMode {
    pub frequency_hz: f64,
    pub shape: Vec<f64>,
}

impl TrackAtRest<'_> {
    /// The `count` lowest natural modes of K φ = ω² M φ (with the vehicle: its DOFs and the
    /// contact springs too). The eigenvalues are found by
    /// bisection on the Sturm count (the number of negative pivots of the LDLᵀ of K − σM is
    /// the number of eigenvalues below σ), which stays exact in the tight clusters a track
    /// has (one sleeper-and-soil mode per sleeper, all near one frequency); each shape by
    /// inverse iteration at its eigenvalue, M-orthogonalised against the modes found before
    /// it in the same cluster.
    pub fn modes(&self, count: usize) -> Vec<NaturalMode> {
        let (n, hb) = (self.n, self.hb);
        let count = count.min(n);
        let mut band = RealBand::new(n, hb);
        let mut below = |sigma: f64| self.coupled_inertia(&mut band, sigma);
        // An upper bound of the spectrum: Gershgorin on K against the smallest mass diagonal.
        let w = 2 * hb + 1;
        let kmax = (0..n)
            .map(|i| (0..w).map(|j| self.k[i * w + j].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let mmin = (0..n)
            .map(|i| self.m[i * w + hb])
            .filter(|&v| v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let mut hi = (kmax / mmin).max(1.0);
        // A massless DOF (a point track's slope) has no finite eigenvalue: stop at 1e40 and
        // return the finite ones.
        let mut finite = below(hi);
        while finite < count && hi < 1e40 {
            hi *= 4.0;
            finite = below(hi);
        }
        let count = count.min(finite);
        let mut lambdas = Vec::with_capacity(count);
        for k in 0..count {
            // The (k+1)-th eigenvalue: the smallest σ with more than k eigenvalues below.
            let (mut a, mut b) = (lambdas.last().copied().unwrap_or(0.0) * (1.0 - 1e-12), hi);
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if below(mid) > k {
                    b = mid;
                } else {
                    a = mid;
                }
                if b - a <= 1e-13 * b {
                    break;
                }
            }
            lambdas.push(0.5 * (a + b));
        }
        let mut modes: Vec<NaturalMode> = Vec::with_capacity(count);
        let mut x = vec![0.0; n];
        let mut y = vec![0.0; n];
        for (k, &lam) in lambdas.iter().enumerate() {
            // Shifted a hair below the eigenvalue so that K − σM is safely non-singular.
            let sigma = lam * (1.0 - 1e-9);
            band.factor(&self.k, &self.m, sigma);
            let woodbury = self.coupled_factor(&band);
            let cluster: Vec<usize> = (0..k)
                .filter(|&j| (lambdas[j] - lam).abs() <= 1e-6 * lam)
                .collect();
            // A start with every DOF in it (a deterministic, non-symmetric pattern).
            for (i, v) in x.iter_mut().enumerate() {
                *v = 1.0 + ((i * 7919 + k * 104_729) % 1000) as f64 / 1000.0;
            }
            for _ in 0..8 {
                self.mass_product(&x, &mut y);
                band.solve(&mut y);
                self.coupled_correct(&woodbury, &mut y);
                std::mem::swap(&mut x, &mut y);
                for &j in &cluster {
                    let s = &modes[j].shape;
                    self.mass_product(s, &mut y);
                    let c: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
                    x.iter_mut().zip(s).for_each(|(a, b)| *a -= c * b);
                }
                self.mass_product(&x, &mut y);
                let norm = x.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>().sqrt();
                x.iter_mut().for_each(|v| *v /= norm);
            }
            modes.push(NaturalMode {
                frequency_hz: lam.max(0.0).sqrt() / std::f64::consts::TAU,
                shape: x.clone(),
            });
        }
        modes
    }

    /// Eigenvalues below σ with the wheels' contact springs (rank-m update V K Vᵀ of
    /// A = K − σM): by Haynsworth's inertia additivity on the bordered matrix [A V; Vᵀ −K⁻¹],
    /// neg(A + VKVᵀ) = neg(A) + neg(S) − m with S = −K⁻¹ − VᵀA⁻¹V.
    fn coupled_inertia(&self, band: &mut RealBand, sigma: f64) -> usize {
        let base = band.inertia(&self.k, &self.m, sigma);
        if self.wheels.is_empty() {
            return base;
        }
        let (_, s) = self.coupled_factor(band);
        let m = self.wheels.len();
        // LDLᵀ of the small symmetric S: the count of negative pivots.
        let mut a = s.clone();
        let mut neg = 0;
        for i in 0..m {
            let d = a[i * m + i];
            if d < 0.0 {
                neg += 1;
            }
            for r in i + 1..m {
                let f = a[r * m + i] / d;
                for c in i..m {
                    a[r * m + c] -= f * a[i * m + c];
                }
            }
        }
        (base + neg).saturating_sub(m)
    }

    /// For the factored A of `band`: Y = A⁻¹V (one column per wheel) and S = −K⁻¹ − VᵀY.
    fn coupled_factor(&self, band: &RealBand) -> (Vec<Vec<f64>>, Vec<f64>) {
        let m = self.wheels.len();
        let mut ys = Vec::with_capacity(m);
        for wh in &self.wheels {
            let mut y = vec![0.0; self.n];
            wh.direction(&mut y);
            band.solve(&mut y);
            ys.push(y);
        }
        let mut s = vec![0.0; m * m];
        for (r, wr) in self.wheels.iter().enumerate() {
            for c in 0..m {
                s[r * m + c] = -wr.stretch(&ys[c]);
            }
            s[r * m + r] -= 1.0 / wr.stiffness;
        }
        (ys, s)
    }

    /// y ← (A + VKVᵀ)⁻¹ f from y = A⁻¹f: y − Y (K⁻¹ + VᵀY)⁻¹ Vᵀy = y + Y S⁻¹ Vᵀy.
    fn coupled_correct(&self, wb: &(Vec<Vec<f64>>, Vec<f64>), y: &mut [f64]) {
        let m = self.wheels.len();
        if m == 0 {
            return;
        }
        let (ys, s) = wb;
        let mut a: Vec<Complex64> = s.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        let mut b: Vec<Complex64> = self
            .wheels
            .iter()
            .map(|wh| Complex64::new(wh.stretch(y), 0.0))
            .collect();
        small_solve(&mut a, &mut b, m);
        for (c, yc) in ys.iter().enumerate() {
            for i in 0..self.n {
                y[i] += yc[i] * b[c].re;
            }
        }
    }

    /// y = M x on the model's DOFs.
    pub fn mass_product(&self, x: &[f64], y: &mut [f64]) {
        band_mul(&self.m, self.n, self.hb, x, y);
    }

    /// The rail deflection along the rail of a DOF vector, at the rail nodes: (x, w).
    pub fn rail_line(&self, q: &[f64]) -> Vec<(f64, f64)> {
        let m = self.model;
        (0..m.rail_nodes())
            .map(|i| (i as f64 * m.element_length, q[m.rail_w[i]]))
            .collect()
    }
}

/// K − σM of a band (stored as the full band rows of [`band_rows`]) and its LDLᵀ: the one
/// factorisation of `band::ldlt`, no pivot refused (the matrix is indefinite), an exact zero
/// pivot (σ on an eigenvalue) nudged below zero so the inertia count stays right.
struct RealBand {
    hb: usize,
    f: Ldlt<f64>,
    d: Vec<f64>,
}

impl RealBand {
    fn new(n: usize, hb: usize) -> Self {
        Self {
            hb,
            f: Ldlt::zeros(n, hb),
            d: vec![0.0; n],
        }
    }

    fn factor(&mut self, k: &[f64], m: &[f64], sigma: f64) {
        let (hb, w) = (self.hb, 2 * self.hb + 1);
        let entry = |i: usize, j: usize| {
            let s = i * w + (j + hb - i);
            k[s] - sigma * m[s]
        };
        let nudge = |_: usize, p: f64, _: f64| {
            Ok::<f64, std::convert::Infallible>(if p == 0.0 { -f64::MIN_POSITIVE } else { p })
        };
        let _ = self.f.factor_into(entry, &mut self.d, nudge);
    }

    /// Eigenvalues of (K, M) below σ: negative pivots of K − σM (Sylvester's law of inertia).
    fn inertia(&mut self, k: &[f64], m: &[f64], sigma: f64) -> usize {
        self.factor(k, m, sigma);
        self.f.pivot_inverses().iter().filter(|&&x| x < 0.0).count()
    }

    fn solve(&self, x: &mut [f64]) {
        self.f.solve(x);
    }
}

/// Solves the small dense complex system a·x = b in place (Gaussian elimination, partial
/// pivoting; one or two wheels).
fn small_solve(a: &mut [Complex64], b: &mut [Complex64], n: usize) {
    for col in 0..n {
        let p = (col..n)
            .max_by(|&i, &j| a[i * n + col].norm().total_cmp(&a[j * n + col].norm()))
            .unwrap_or(col);
        if p != col {
            for j in 0..n {
                a.swap(p * n + j, col * n + j);
            }
            b.swap(p, col);
        }
        let d = a[col * n + col];
        for r in col + 1..n {
            let f = a[r * n + col] / d;
            for j in col..n {
                let v = a[col * n + j];
                a[r * n + j] -= f * v;
            }
            let v = b[col];
            b[r] -= f * v;
        }
    }
    for r in (0..n).rev() {
        let mut s = b[r];
        for j in r + 1..n {
            s -= a[r * n + j] * b[j];
        }
        b[r] = s / a[r * n + r];
    }
}

/// The dynamic stiffness K − ω²M + iωC (complex symmetric) and its LDLᵀ: the one
/// factorisation of `band::ldlt`, every pivot kept.
struct ComplexBand {
    hb: usize,
    f: Ldlt<Complex64>,
    d: Vec<Complex64>,
}

impl ComplexBand {
    fn new(n: usize, hb: usize) -> Self {
        Self {
            hb,
            f: Ldlt::zeros(n, hb),
            d: vec![Complex64::new(0.0, 0.0); n],
        }
    }

    fn factor(&mut self, k: &[f64], c: &[f64], m: &[f64], om: f64) {
        let (hb, w) = (self.hb, 2 * self.hb + 1);
        let entry = |i: usize, j: usize| {
            let s = i * w + (j + hb - i);
            Complex64::new(k[s] - om * om * m[s], om * c[s])
        };
        let _ = self.f.factor_into(entry, &mut self.d, |_, p, _| {
            Ok::<_, std::convert::Infallible>(p)
        });
    }

    fn solve(&self, x: &mut [Complex64]) {
        self.f.solve(x);
    }
}

/// Third-octave band centre frequencies (IEC 61260 nominal) from `lo` to `hi` Hz.
pub fn third_octaves(lo: f64, hi: f64) -> Vec<f64> {
    const NOMINAL: [f64; 31] = [
        20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0,
        500.0, 630.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0, 2500.0, 3150.0, 4000.0, 5000.0,
        6300.0, 8000.0, 10000.0, 12500.0, 16000.0, 20000.0,
    ];
    NOMINAL
        .iter()
        .copied()
        .filter(|&f| f >= lo * 0.999 && f <= hi * 1.001)
        .collect()
}

/// The decay-rate sum of the module doc for one band: `energy[n]` is the band-averaged
/// |A(xₙ)|² at distance `x[n]` from the excitation (`x[0] = 0`, ascending), dB/m.
pub fn decay_rate(x: &[f64], energy: &[f64]) -> f64 {
    let n = x.len();
    let mut sum = 0.0;
    for i in 0..n {
        let left = if i == 0 { 0.0 } else { 0.5 * (x[i] - x[i - 1]) };
        let right = if i + 1 == n {
            0.5 * (x[i] - x[i - 1])
        } else {
            0.5 * (x[i + 1] - x[i])
        };
        sum += energy[i] / energy[0] * (left + right);
    }
    4.343 / sum
}

/// The default positions along the rail, in sleeper spacings from the excitation: 29 positions
/// out to 66 spacings, densest near the excitation where the decay is fastest, in the manner
/// of EN 15461's measurement grid (the standard's own table is not reproduced here: pass its
/// positions to match a measurement).
pub const DECAY_POSITIONS: [f64; 29] = [
    0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0,
    20.0, 24.0, 28.0, 32.0, 36.0, 40.0, 44.0, 48.0, 54.0, 60.0, 66.0,
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{BeamTheory, Config, RailEnds, RailProfileName, TrackModel};

    fn valid(c: &Config) -> crate::Valid {
        c.validate().unwrap()
    }

    /// The infinite Euler–Bernoulli beam on a viscoelastic Winkler foundation: w(x)/F =
    /// e^{−λx}(cos λx + sin λx)/(8 EI λ³), λ⁴ = (k + iωc − mω²)/(4EI), the root with
    /// Re λ > |Im λ| (the decaying solution; e.g. Timoshenko, Strength of Materials II §1).
    fn winkler_closed(ei: f64, m: f64, k: f64, c: f64, f: f64, x: f64) -> Complex64 {
        let om = std::f64::consts::TAU * f;
        let kc = Complex64::new(k - m * om * om, om * c);
        let lam = (kc / (4.0 * ei)).powf(0.25);
        let lx = lam * x;
        (-lx).exp() * (lx.cos() + lx.sin()) / (8.0 * ei * lam * lam * lam)
    }

    fn winkler_config() -> Config {
        let mut c = crate::presets::zygiene2015_smooth();
        c.track.model = TrackModel::Winkler;
        c.track.bays = 140;
        c.rail.damping_ratio = 0.0;
        c.rail.ends = RailEnds::Free;
        c.rail.elements_per_bay = 4;
        c
    }

    #[test]
    fn winkler_rail_matches_the_infinite_beam() {
        let c = winkler_config();
        let v = valid(&c);
        let model = Model::build(&v).unwrap();
        let t = TrackAtRest::new(&model).unwrap();
        let s = c.rail.section();
        let (ei, m) = (s.youngs_modulus * s.inertia, s.mass_per_length);
        let (kf, cf) = (c.track.winkler.stiffness, c.track.winkler.damping);
        let mid = 0.5 * model.track_length;
        let freqs = [5.0, 50.0, 100.0, 120.0, 200.0, 500.0, 1000.0];
        let got = t.receptance(mid, &[mid, mid + 0.5], &freqs);
        for (f, row) in freqs.iter().zip(&got) {
            for (k, &x) in [0.0, 0.5].iter().enumerate() {
                let want = winkler_closed(ei, m, kf, cf, *f, x);
                let err = (row[k] - want).norm() / want.norm();
                // 140 bays × 4 elements (0.136 m ≪ the 1 kHz bending wavelength of 2.2 m):
                // the mesh and the finite length (76 m, damped waves) leave < 1 %.
                assert!(err < 0.01, "{f} Hz at {x} m: {} vs {want} ({err})", row[k]);
            }
        }
    }

    #[test]
    fn decay_rate_of_the_winkler_rail_is_its_propagating_wave_attenuation() {
        let c = winkler_config();
        let v = valid(&c);
        let model = Model::build(&v).unwrap();
        let t = TrackAtRest::new(&model).unwrap();
        let s = c.rail.section();
        let (ei, m) = (s.youngs_modulus * s.inertia, s.mass_per_length);
        let (kf, cf) = (c.track.winkler.stiffness, c.track.winkler.damping);
        let at = 0.5 * model.track_length;
        let d: Vec<f64> = (0..=144).map(|i| 0.25 * i as f64).collect();
        let bands = [500.0, 1000.0, 2000.0];
        let per_band = 5;
        let dr = t.decay_rates(at, &d, &bands, per_band);
        for (fc, got) in bands.iter().zip(dr) {
            // The closed form: w(x)/w(0) = a e^{−px} + b e^{−qx}, a = (1−i)/2, p = λ(1−i),
            // b = (1+i)/2, q = λ(1+i), so ∫₀^∞ |w/w(0)|² dx = |a|²/2Re p + |b|²/2Re q
            // + 2 Re(a b̄/(p + q̄)); DR = 4.343 Σ|α₀|² / Σ|α₀|² ∫|w/w(0)|², over the band's
            // frequencies (the near field included, as the definition has it).
            let (lo, hi) = (fc * 2f64.powf(-1.0 / 6.0), fc * 2f64.powf(1.0 / 6.0));
            let (mut num, mut den) = (0.0, 0.0);
            for j in 0..per_band {
                let f = lo * (hi / lo).powf((j as f64 + 0.5) / per_band as f64);
                let om = std::f64::consts::TAU * f;
                let lam = (Complex64::new(kf - m * om * om, om * cf) / (4.0 * ei)).powf(0.25);
                let (a, b) = (Complex64::new(0.5, -0.5), Complex64::new(0.5, 0.5));
                let (p, q) = (
                    lam * Complex64::new(1.0, -1.0),
                    lam * Complex64::new(1.0, 1.0),
                );
                let integral = a.norm_sqr() / (2.0 * p.re)
                    + b.norm_sqr() / (2.0 * q.re)
                    + 2.0 * (a * b.conj() / (p + q.conj())).re;
                let a0 = winkler_closed(ei, m, kf, cf, f, 0.0).norm_sqr();
                num += a0;
                den += a0 * integral;
            }
            let want = 4.343 * num / den;
            // Positions every 0.25 m (a tenth of the decay length or less) to 36 m: the sum is
            // the integral within 3 %.
            assert!(
                (got / want - 1.0).abs() < 0.03,
                "{fc} Hz: {got} vs {want} dB/m"
            );
        }
    }

    /// A free–free Euler–Bernoulli beam on a Winkler foundation: ω² = (k + EI κₙ⁴)/m with
    /// κ₀ = κ₁ = 0 (translation and rotation both ride on the foundation alone) and
    /// cos κL cosh κL = 1 for the bending modes, κL = 4.730041, 7.853205, 10.995608.
    #[test]
    fn modes_of_a_free_winkler_rail_are_the_beam_on_a_foundation() {
        let mut c = winkler_config();
        c.track.bays = 20;
        c.rail.elements_per_bay = 8;
        c.simulation.duration = 0.01;
        let v = valid(&c);
        let model = Model::build(&v).unwrap();
        let t = TrackAtRest::new(&model).unwrap();
        let modes = t.modes(5);
        let s = c.rail.section();
        let (ei, m) = (s.youngs_modulus * s.inertia, s.mass_per_length);
        let kf = c.track.winkler.stiffness;
        let l = model.track_length;
        let want: Vec<f64> = [0.0, 0.0, 4.730_041, 7.853_205, 10.995_608]
            .iter()
            .map(|kl: &f64| ((kf + ei * (kl / l).powi(4)) / m).sqrt() / std::f64::consts::TAU)
            .collect();
        for (k, (md, w)) in modes.iter().zip(&want).enumerate() {
            // 160 elements over 10.9 m: the FE frequencies within 0.1 %.
            assert!(
                (md.frequency_hz / w - 1.0).abs() < 1e-3,
                "mode {k}: {} vs {w}",
                md.frequency_hz
            );
            // M-normalised, and M-orthogonal to the others.
            let mut y = vec![0.0; t.n];
            t.mass_product(&md.shape, &mut y);
            for (j, other) in modes.iter().enumerate() {
                let dot: f64 = other.shape.iter().zip(&y).map(|(a, b)| a * b).sum();
                let want = if j == k { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-6, "modes {k}, {j}: {dot}");
            }
        }
    }

    /// The single-mass vehicle standing on the lumped track: the wheel m on the contact
    /// spring k_H on the track mass M on (K, C): the rail's receptance is
    /// 1/(K + iωC − ω²M + k_H(−ω²m)/(k_H − ω²m)) (the wheel's dynamic stiffness in series with
    /// the contact, in parallel with the track).
    #[test]
    fn a_wheel_standing_on_the_lumped_track_is_the_two_mass_system() {
        let mut c = crate::presets::single_mass();
        c.track.model = TrackModel::Lumped;
        c.wheel.defects.clear();
        let v = valid(&c);
        let sim = crate::Simulation::new(&v).unwrap();
        let view = sim.view();
        let model = view.model;
        let kh = 1.5 * c.hertz_constant().powf(2.0 / 3.0) * c.vehicle.static_wheel_load.cbrt();
        let t = TrackAtRest::with_vehicle(model, view.u, &[view.wheel_position], kh).unwrap();
        let l = &c.track.lumped;
        let m = c.vehicle.m1;
        for f in [20.0, 60.0, 150.0, 400.0] {
            let om = std::f64::consts::TAU * f;
            let wheel = Complex64::new(-om * om * m, 0.0);
            let series = kh * wheel / (kh + wheel);
            let want =
                1.0 / (Complex64::new(l.stiffness - l.mass * om * om, om * l.damping) + series);
            let got = t.receptance(view.wheel_position, &[view.wheel_position], &[f])[0][0];
            assert!(
                (got - want).norm() < 1e-5 * want.norm(),
                "{f}: {got} vs {want}"
            );
        }
    }

    /// The same two-mass system's natural frequencies: ω² the roots of
    /// (K − ω²M)(k_H − ω²m) − k_H ω² m = 0 ... written mω⁴M − (mK + (m + M)k_H)ω² + K k_H = 0.
    #[test]
    fn modes_of_a_wheel_on_the_lumped_track() {
        let mut c = crate::presets::single_mass();
        c.track.model = TrackModel::Lumped;
        c.wheel.defects.clear();
        let v = valid(&c);
        let sim = crate::Simulation::new(&v).unwrap();
        let view = sim.view();
        let kh = 1.5 * c.hertz_constant().powf(2.0 / 3.0) * c.vehicle.static_wheel_load.cbrt();
        let t = TrackAtRest::with_vehicle(view.model, view.u, &[view.wheel_position], kh).unwrap();
        let (m, mt, kt) = (c.vehicle.m1, c.track.lumped.mass, c.track.lumped.stiffness);
        let (qa, qb, qc) = (m * mt, -(m * kt + (m + mt) * kh), kt * kh);
        let disc = (qb * qb - 4.0 * qa * qc).sqrt();
        let want = [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)]
            .map(|l: f64| l.sqrt() / std::f64::consts::TAU);
        let got = t.modes(2);
        for (g, w) in got.iter().zip(want) {
            // The point track's stiff ties put their own modes far above (1e14 N/m).
            assert!(
                (g.frequency_hz / w - 1.0).abs() < 1e-6,
                "{} vs {w}",
                g.frequency_hz
            );
        }
    }

    #[test]
    fn lumped_track_is_one_mass_on_a_spring() {
        let mut c = crate::presets::zygiene2015_smooth();
        c.track.model = TrackModel::Lumped;
        let v = valid(&c);
        let model = Model::build(&v).unwrap();
        let t = TrackAtRest::new(&model).unwrap();
        let l = &c.track.lumped;
        for f in [10.0, 82.0, 300.0] {
            let om = std::f64::consts::TAU * f;
            let want = 1.0 / Complex64::new(l.stiffness - l.mass * om * om, om * l.damping);
            let got = t.receptance(1.0, &[1.0], &[f])[0][0];
            // The point track's ties (1e14 N/m) are 6 orders stiffer than the support.
            assert!(
                (got - want).norm() < 1e-5 * want.norm(),
                "{f}: {got} vs {want}"
            );
        }
        // Asking for more modes than the point track has finite ones ends, lowest first:
        // √(k/m)/2π.
        let modes = t.modes(10);
        assert!(!modes.is_empty() && modes.len() <= 4);
        let want = (l.stiffness / l.mass).sqrt() / std::f64::consts::TAU;
        assert!(
            (modes[0].frequency_hz / want - 1.0).abs() < 1e-5,
            "{}",
            modes[0].frequency_hz
        );
    }

    /// A short rail far stiffer than its supports moves as one body over them: the track is
    /// then the layered chain rail → N pads → N sleepers → N ballast → N sub-ballast → N soil
    /// → N base springs, whose receptance is the continued fraction of dynamic stiffnesses
    /// D = −ω²m + s·D'/(s + D') (s = k + iωc of the layer below).
    #[test]
    fn stiff_rail_on_discrete_supports_is_the_layered_chain() {
        let mut c = crate::presets::zygiene2015_smooth();
        c.rail.profile = RailProfileName::Custom;
        let mut s = c.rail.section();
        // EI × 135 (the largest the validation allows) on pads (stiffness and damping) 1000 ×
        // softer: the rail's characteristic length (4EI/|k + iωc|)^¼ ≥ 17 m up to 40 Hz,
        // against a 4.3 m rail.
        s.inertia = 1e-3;
        s.youngs_modulus = 1e12;
        c.rail.section = s;
        c.rail.damping_ratio = 0.0;
        c.track.pad_stiffness *= 0.001;
        c.track.pad_damping *= 0.001;
        c.track.bays = 8;
        c.simulation.duration = 0.002;
        c.rail.ends = RailEnds::Free;
        let v = valid(&c);
        let model = Model::build(&v).unwrap();
        let t = TrackAtRest::new(&model).unwrap();
        assert!(
            t.closed.iter().all(|&x| x),
            "no gaps in the reference track"
        );
        let tr = &c.track;
        let ns = model.sleepers.len() as f64;
        let rail_mass = s.mass_per_length * model.track_length;
        let mid = 0.5 * model.track_length;
        for f in [2.0, 5.0, 10.0, 20.0, 40.0] {
            let om = std::f64::consts::TAU * f;
            let spring = |k: f64, c: f64| ns * Complex64::new(k, om * c);
            let mass = |m: f64| Complex64::new(-om * om * ns * m, 0.0);
            let series = |s: Complex64, d: Complex64| s * d / (s + d);
            // From the bottom: base spring under the soil mass, and so on up to the rail.
            let mut d = mass(tr.soil_mass) + spring(tr.base_stiffness, tr.base_damping);
            d = mass(tr.subballast_mass) + series(spring(tr.soil_stiffness, tr.soil_damping), d);
            d = mass(tr.ballast_mass)
                + series(spring(tr.subballast_stiffness, tr.subballast_damping), d);
            d = mass(tr.sleeper_mass) + series(spring(tr.ballast_stiffness, tr.ballast_damping), d);
            d = Complex64::new(-om * om * rail_mass, 0.0)
                + series(spring(tr.pad_stiffness, tr.pad_damping), d);
            let want = 1.0 / d;
            let got = t.receptance(mid, &[mid], &[f])[0][0];
            // The rail still bends a little and rotates not at all (the force is at the
            // middle): < 0.5 %.
            assert!(
                (got - want).norm() < 5e-3 * want.norm(),
                "{f} Hz: {got} vs {want}"
            );
        }
    }

    /// The pinned–pinned resonance of the discretely supported rail (mid-span point
    /// receptance peak) against the simply supported beam of one bay: Euler–Bernoulli
    /// f = (π/a)² √(EI/m) / 2π, and Timoshenko's frequency equation
    /// (ρ²I/κG) ω⁴ − (ρA + (ρI + EIρ/κG) k²) ω² + EI k⁴ = 0, k = π/a, the lower root.
    #[test]
    fn pinned_pinned_frequency_follows_the_beam_theory() {
        for beam in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let mut c = crate::presets::zygiene2015_smooth();
            c.rail.beam = beam;
            c.rail.elements_per_bay = 8;
            c.track.bays = 30;
            c.simulation.duration = 0.01;
            let v = valid(&c);
            let model = Model::build(&v).unwrap();
            let t = TrackAtRest::new(&model).unwrap();
            let s = c.rail.section();
            let a = c.track.sleeper_spacing;
            let (e, i, m, area) = (s.youngs_modulus, s.inertia, s.mass_per_length, s.area);
            let rho = m / area;
            let g = e / (2.0 * (1.0 + s.poisson));
            let kap = c.rail.shear_coefficient;
            let k = std::f64::consts::PI / a;
            let want = match beam {
                BeamTheory::EulerBernoulli => k * k * (e * i / m).sqrt(),
                BeamTheory::Timoshenko => {
                    let qa = rho * rho * i / (kap * g);
                    let qb = -(rho * area + (rho * i + e * i * rho / (kap * g)) * k * k);
                    let qc = e * i * k.powi(4);
                    ((-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)).sqrt()
                }
            } / std::f64::consts::TAU;
            // The sleeper nearest the middle, and the mid-span after it.
            let xs = model.sleeper_x[model.sleeper_x.len() / 2];
            let x = xs + 0.5 * a;
            let freqs: Vec<f64> = (0..=400)
                .map(|j| 0.8 * want + 0.4 * want * j as f64 / 400.0)
                .collect();
            let r = t.receptance(x, &[x], &freqs);
            let (jmax, _) = r
                .iter()
                .enumerate()
                .max_by(|p, q| p.1[0].norm().total_cmp(&q.1[0].norm()))
                .unwrap();
            let got = freqs[jmax];
            // The pads are not pins and the rail continues past them: the peak sits a few
            // per cent from the one-bay beam (Knothe & Grassie 1993 find it within ~5 %).
            assert!(
                (got / want - 1.0).abs() < 0.06,
                "{beam:?}: {got} Hz vs {want} Hz"
            );
        }
    }

    #[test]
    fn decay_rate_of_one_wave_is_its_attenuation() {
        // |A|² = e^{−2 γ x} on a fine grid: DR → 8.686 γ.
        let gamma = 0.05;
        let x: Vec<f64> = (0..=4000).map(|i| i as f64 * 0.05).collect();
        let e: Vec<f64> = x.iter().map(|&x| (-2.0 * gamma * x).exp()).collect();
        let dr = decay_rate(&x, &e);
        assert!((dr / (8.686 * gamma) - 1.0).abs() < 0.01, "{dr}");
        assert_eq!(third_octaves(100.0, 5000.0).len(), 18);
    }

    #[test]
    fn the_hammer_blow_rings_at_the_receptance_peak() {
        let mut c = crate::presets::zygiene2015_smooth();
        c.track.bays = 30;
        c.simulation.duration = 0.01;
        let v = valid(&c);
        let model = Model::build(&v).unwrap();
        let t = TrackAtRest::new(&model).unwrap();
        let x = model.sleeper_x[15];
        // 1 kN for 0.5 ms (its spectrum is flat within 10 % to 700 Hz), recorded for 2 s: the
        // track's slowest mode has rung down (0.4 s leaves 24 % error at 40 Hz).
        let (time, force, resp) = t.hammer(x, &[x], 1e3, 5e-4, 4e-5, 2.0);
        let n = time.len();
        let dt = time[1] - time[0];
        // The FRF from the spectra of force and response against the receptance, 40–300 Hz.
        let dft = |y: &[f64], f: f64| -> Complex64 {
            y.iter()
                .enumerate()
                .map(|(i, &v)| {
                    v * Complex64::from_polar(1.0, -std::f64::consts::TAU * f * i as f64 * dt)
                })
                .sum::<Complex64>()
        };
        let freqs: Vec<f64> = (40..=300).step_by(5).map(f64::from).collect();
        let rec = t.receptance(x, &[x], &freqs);
        for (j, &f) in freqs.iter().enumerate() {
            let h = dft(&resp[0], f) / dft(&force, f);
            let want = rec[j][0];
            // Newmark (trapezoidal) warps frequency by (ωΔt)²/12 = 4.7e-4 at 300 Hz, Δt = 40 µs.
            assert!(
                (h - want).norm() < 2e-3 * want.norm(),
                "{f} Hz: {h} vs {want} (n {n})"
            );
        }
    }
}
