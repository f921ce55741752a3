//! Euler–Bernoulli rail: section properties and cubic Hermite finite elements (MODEL.md §2).
//!
//! Two DOFs per node (deflection w, slope ∂w/∂x). Consistent mass, bending stiffness and the
//! geometric stiffness of an axial force N (N > 0 tension); a temperature rise in continuous
//! welded rail gives N = −E A α_T ΔT and softens the rail.

use serde::{Deserialize, Serialize};

/// Cross-section and material of a rail.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailSection {
    /// Cross-section area, m².
    pub area: f64,
    /// Second moment of area about the horizontal axis, m⁴.
    pub inertia: f64,
    /// Mass per unit length, kg/m.
    pub mass_per_length: f64,
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson: f64,
    /// Height of the head top above the neutral axis, m (rail-surface velocity from rotation).
    pub head_height: f64,
}

impl RailSection {
    /// R65 (GOST 8161-75, 1520 mm networks) as MODEL.md §2 gives it.
    pub const R65: RailSection = RailSection {
        area: 8.265e-3,
        inertia: 3.540e-5,
        mass_per_length: 64.72,
        youngs_modulus: 2.1e11,
        poisson: 0.3,
        head_height: 0.0987,
    };
    /// UIC60 / 60E1 (EN 13674-1); head top 80.9 mm above the neutral axis (172 mm height,
    /// neutral axis 91.1 mm above the foot).
    pub const UIC60: RailSection = RailSection {
        area: 7.67e-3,
        inertia: 3.055e-5,
        mass_per_length: 60.21,
        youngs_modulus: 2.1e11,
        poisson: 0.3,
        head_height: 0.0809,
    };

    pub fn bending_stiffness(&self) -> f64 {
        self.youngs_modulus * self.inertia
    }
}

/// Hermite shape functions at ξ ∈ \[0, 1\] on an element of length `l`: (N, ∂N/∂x, ∂²N/∂x²).
pub fn hermite(xi: f64, l: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let (n, dn) = hermite_n_dn(xi, l, 1.0 / l);
    let ddn = [
        (-6.0 + 12.0 * xi) / (l * l),
        (-4.0 + 6.0 * xi) / l,
        (6.0 - 12.0 * xi) / (l * l),
        (-2.0 + 6.0 * xi) / l,
    ];
    (n, dn, ddn)
}

/// Hermite shape functions and their x-derivatives at ξ, given L and 1/L (no division: this is
/// evaluated for every contact point every step).
#[inline]
pub fn hermite_n_dn(xi: f64, l: f64, inv_l: f64) -> ([f64; 4], [f64; 4]) {
    let x2 = xi * xi;
    let x3 = x2 * xi;
    let n = [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l * (-x2 + x3),
    ];
    let dn = [
        (6.0 * x2 - 6.0 * xi) * inv_l,
        1.0 - 4.0 * xi + 3.0 * x2,
        (6.0 * xi - 6.0 * x2) * inv_l,
        3.0 * x2 - 2.0 * xi,
    ];
    (n, dn)
}

/// Consistent mass matrix ρA L/420 [...].
pub fn element_mass(mass_per_length: f64, l: f64) -> [[f64; 4]; 4] {
    let c = mass_per_length * l / 420.0;
    let m = [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
    ];
    m.map(|r| r.map(|v| v * c))
}

/// Bending stiffness matrix EI/L³ [...].
pub fn element_stiffness(ei: f64, l: f64) -> [[f64; 4]; 4] {
    let c = ei / (l * l * l);
    let k = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
    ];
    k.map(|r| r.map(|v| v * c))
}

/// Geometric stiffness N/(30L) [...] of an axial force N (tension positive).
pub fn element_geometric_stiffness(axial_force: f64, l: f64) -> [[f64; 4]; 4] {
    let c = axial_force / (30.0 * l);
    let k = [
        [36.0, 3.0 * l, -36.0, 3.0 * l],
        [3.0 * l, 4.0 * l * l, -3.0 * l, -l * l],
        [-36.0, -3.0 * l, 36.0, -3.0 * l],
        [3.0 * l, -l * l, -3.0 * l, 4.0 * l * l],
    ];
    k.map(|r| r.map(|v| v * c))
}

/// Axial force of continuous welded rail heated by `delta_t` kelvin (compression negative).
pub fn thermal_axial_force(section: &RailSection, expansion: f64, delta_t: f64) -> f64 {
    -section.youngs_modulus * section.area * expansion * delta_t
}

/// Rayleigh coefficients (α_M, β_K) giving damping ratio ζ at both frequencies f1 and f2:
/// ζ = α/(2ω) + βω/2.
pub fn rayleigh_coefficients(zeta: f64, f1: f64, f2: f64) -> (f64, f64) {
    let (w1, w2) = (
        2.0 * std::f64::consts::PI * f1,
        2.0 * std::f64::consts::PI * f2,
    );
    let alpha = 2.0 * zeta * w1 * w2 / (w1 + w2);
    let beta = 2.0 * zeta / (w1 + w2);
    (alpha, beta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_interpolate_nodal_values() {
        let (n0, d0, _) = hermite(0.0, 0.5);
        let (n1, d1, _) = hermite(1.0, 0.5);
        assert_eq!(n0, [1.0, 0.0, 0.0, 0.0]);
        assert!((n1[2] - 1.0).abs() < 1e-15 && n1[0].abs() < 1e-15);
        assert!((d0[1] - 1.0).abs() < 1e-15 && (d1[3] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn element_mass_sums_to_element_mass() {
        // Rigid translation q = (1,0,1,0): qᵀ M q = ρ A L.
        let m = element_mass(60.0, 0.3);
        let q = [1.0, 0.0, 1.0, 0.0];
        let mut s = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                s += q[i] * m[i][j] * q[j];
            }
        }
        assert!((s - 18.0).abs() < 1e-12);
    }

    #[test]
    fn rayleigh_gives_the_ratio_at_both_frequencies() {
        let (a, b) = rayleigh_coefficients(0.01, 50.0, 1000.0);
        for f in [50.0, 1000.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            assert!((a / (2.0 * w) + b * w / 2.0 - 0.01).abs() < 1e-12);
        }
    }
}

/// Shear parameter φ = 12 EI / (κ G A L²) of a Timoshenko element of length `l`
/// (G = E / 2(1 + ν)); φ = 0 is Euler–Bernoulli.
pub fn shear_parameter(section: &RailSection, shear_coefficient: f64, l: f64) -> f64 {
    let g = section.youngs_modulus / (2.0 * (1.0 + section.poisson));
    12.0 * section.bending_stiffness() / (shear_coefficient * g * section.area * l * l)
}

/// Timoshenko (shear-deformable) element stiffness with DOFs (w, ψ) per node, ψ the rotation
/// of the cross-section (Przemieniecki, Theory of Matrix Structural Analysis, 1968):
/// EI/((1+φ)L³) [12 6L −12 6L; 6L (4+φ)L² −6L (2−φ)L²; …].
pub fn timoshenko_stiffness(ei: f64, l: f64, phi: f64) -> [[f64; 4]; 4] {
    let c = ei / ((1.0 + phi) * l * l * l);
    let k = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, (4.0 + phi) * l * l, -6.0 * l, (2.0 - phi) * l * l],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, (2.0 - phi) * l * l, -6.0 * l, (4.0 + phi) * l * l],
    ];
    k.map(|r| r.map(|v| v * c))
}

/// Deflection at a point load P = 1 N a fraction ξ along an element clamped at both ends
/// (w = ψ = 0), Timoshenko: the node-to-node interpolation of the element cannot show it (its
/// shape functions solve the unloaded beam), so a load between nodes meets a stiffer rail than
/// one on a node. Exact, from the element itself: the two sub-elements of lengths a = ξL and
/// b = L − a (shear parameters φ(L/a)², φ(L/b)²) clamped at their far ends, condensed on the
/// load point. Returns the Timoshenko value less the Euler–Bernoulli one a³b³/(3EIL³), m/N:
/// the shear part the Euler–Bernoulli element does not miss either (0 at the nodes; φL³/48EI
/// at mid-element).
pub fn shear_compliance(ei: f64, l: f64, phi: f64, xi: f64) -> f64 {
    if phi <= 0.0 || !(1e-9..=1.0 - 1e-9).contains(&xi) {
        return 0.0;
    }
    let at_point = |phi_of: &dyn Fn(f64) -> f64| {
        let (a, b) = (xi * l, (1.0 - xi) * l);
        let k1 = timoshenko_stiffness(ei, a, phi_of(a));
        let k2 = timoshenko_stiffness(ei, b, phi_of(b));
        // Node 2 of the first sub-element and node 1 of the second: (w, ψ) of the load point.
        let (k00, k01, k11) = (
            k1[2][2] + k2[0][0],
            k1[2][3] + k2[0][1],
            k1[3][3] + k2[1][1],
        );
        k11 / (k00 * k11 - k01 * k01)
    };
    let timoshenko = at_point(&|len: f64| phi * (l / len) * (l / len));
    let bernoulli = at_point(&|_| 0.0);
    (timoshenko - bernoulli).max(0.0)
}

/// Consistent Timoshenko mass: translational inertia ρA plus rotary inertia ρI (Rayleigh–
/// Timoshenko), both from the shear-deformable interpolation (Przemieniecki 1968).
pub fn timoshenko_mass(
    mass_per_length: f64,
    rotary_inertia: f64,
    l: f64,
    phi: f64,
) -> [[f64; 4]; 4] {
    let (p, p2) = (phi, phi * phi);
    let d = (1.0 + p) * (1.0 + p);
    let ct = mass_per_length * l / d;
    let a = 13.0 / 35.0 + 7.0 * p / 10.0 + p2 / 3.0;
    let b = (11.0 / 210.0 + 11.0 * p / 120.0 + p2 / 24.0) * l;
    let c = 9.0 / 70.0 + 3.0 * p / 10.0 + p2 / 6.0;
    let e = (13.0 / 420.0 + 3.0 * p / 40.0 + p2 / 24.0) * l;
    let f = (1.0 / 105.0 + p / 60.0 + p2 / 120.0) * l * l;
    let g = (1.0 / 140.0 + p / 60.0 + p2 / 120.0) * l * l;
    let mt = [[a, b, c, -e], [b, f, e, -g], [c, e, a, -b], [-e, -g, -b, f]];
    let cr = rotary_inertia / (d * l);
    let h = (0.1 - 0.5 * p) * l;
    let i = (2.0 / 15.0 + p / 6.0 + p2 / 3.0) * l * l;
    let j = (-1.0 / 30.0 - p / 6.0 + p2 / 6.0) * l * l;
    let mr = [
        [1.2, h, -1.2, h],
        [h, i, -h, j],
        [-1.2, -h, 1.2, -h],
        [h, j, -h, i],
    ];
    let mut m = [[0.0; 4]; 4];
    for r in 0..4 {
        for s in 0..4 {
            m[r][s] = ct * mt[r][s] + cr * mr[r][s];
        }
    }
    m
}

/// Deflection shape functions of the shear-deformable element (Friedman & Kosmatka, Computers
/// & Structures 47, 1993) and their x-derivatives; φ = 0 gives [`hermite_n_dn`].
#[inline]
pub fn timoshenko_n_dn(xi: f64, l: f64, inv_l: f64, phi: f64) -> ([f64; 4], [f64; 4]) {
    if phi == 0.0 {
        return hermite_n_dn(xi, l, inv_l);
    }
    let q = 1.0 / (1.0 + phi);
    let (x2, x3) = (xi * xi, xi * xi * xi);
    let n = [
        q * (1.0 - 3.0 * x2 + 2.0 * x3 + phi * (1.0 - xi)),
        q * l * (xi - 2.0 * x2 + x3 + 0.5 * phi * (xi - x2)),
        q * (3.0 * x2 - 2.0 * x3 + phi * xi),
        q * l * (-x2 + x3 + 0.5 * phi * (x2 - xi)),
    ];
    let dn = [
        q * (-6.0 * xi + 6.0 * x2 - phi) * inv_l,
        q * (1.0 - 4.0 * xi + 3.0 * x2 + 0.5 * phi * (1.0 - 2.0 * xi)),
        q * (6.0 * xi - 6.0 * x2 + phi) * inv_l,
        q * (-2.0 * xi + 3.0 * x2 + 0.5 * phi * (2.0 * xi - 1.0)),
    ];
    (n, dn)
}

/// The same shape functions as polynomials in ξ: `n[i][m]` is the ξ^m coefficient of N_i and
/// `dn[i][m]` that of ∂N_i/∂x (so that sums over many points of one element reduce to sums of
/// powers of ξ, see `contact::ContactPatch::evaluate`).
pub fn timoshenko_coefficients(l: f64, phi: f64) -> ([[f64; 4]; 4], [[f64; 3]; 4]) {
    let q = 1.0 / (1.0 + phi);
    let h = 0.5 * phi;
    let n = [
        [q * (1.0 + phi), -q * phi, -3.0 * q, 2.0 * q],
        [0.0, q * l * (1.0 + h), -q * l * (2.0 + h), q * l],
        [0.0, q * phi, 3.0 * q, -2.0 * q],
        [0.0, -q * l * h, q * l * (h - 1.0), q * l],
    ];
    let mut dn = [[0.0; 3]; 4];
    for i in 0..4 {
        for m in 0..3 {
            dn[i][m] = (m + 1) as f64 * n[i][m + 1] / l;
        }
    }
    (n, dn)
}

/// Coefficients in ξ of Σ_i q_i N_i(ξ) for nodal values q = (w0, θ0, w1, θ1) of one element,
/// the N_i given by `shape` (either table of [`timoshenko_coefficients`]).
#[inline(always)]
pub fn element_polynomial<const M: usize>(shape: &[[f64; M]; 4], q: &[f64; 4]) -> [f64; M] {
    std::array::from_fn(|m| {
        shape[0][m] * q[0] + shape[1][m] * q[1] + shape[2][m] * q[2] + shape[3][m] * q[3]
    })
}

/// Maximum over ξ ∈ [0, 1] of the element deflection Σ_i q_i N_i(ξ), N_i given by their
/// monomial coefficients (`rail::timoshenko_coefficients`): the end values and the stationary
/// points of the cubic inside the element.
#[inline(always)]
pub fn element_maximum(shape: &[[f64; 4]; 4], q: &[f64; 4]) -> f64 {
    element_maximum_within(shape, q, 0.0, 1.0)
}

/// Maximum of the element deflection over the part ξ ∈ [lo, hi] of the element (0 ≤ lo ≤
/// hi ≤ 1): the values at lo and hi and the stationary points of the cubic between them. The
/// contact's reach takes only the part of each element under its window, so that an element
/// longer than the window (a coarse mesh) does not loosen the bound.
#[inline(always)]
pub fn element_maximum_within(shape: &[[f64; 4]; 4], q: &[f64; 4], lo: f64, hi: f64) -> f64 {
    let w = element_polynomial(shape, q);
    let at = |x: f64| w[0] + x * (w[1] + x * (w[2] + x * w[3]));
    let mut best = at(lo).max(at(hi));
    // w'(ξ) = w1 + 2 w2 ξ + 3 w3 ξ²: its real roots, by the cancellation-free form.
    let (a, b, c) = (3.0 * w[3], 2.0 * w[2], w[1]);
    let mut check = |x: f64| {
        if x > lo && x < hi {
            best = best.max(at(x));
        }
    };
    if a == 0.0 {
        if b != 0.0 {
            check(-c / b);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let r = -0.5 * (b + b.signum() * disc.sqrt());
            check(r / a);
            if r != 0.0 {
                check(c / r);
            }
        }
    }
    best
}

#[cfg(test)]
mod timoshenko_tests {
    use super::*;
    use crate::band::{BandLdlt, SymBand};

    #[test]
    fn element_maximum_of_the_deflection_is_that_of_a_fine_sampling() {
        // The candidate points of the contact rest on this bound: it must never be below the
        // deflection anywhere in the element, and it is attained (so it is the tightest). A
        // sampling of 20 001 points comes within (1e-4)² × |w''| / 8 of the true maximum.
        for (l, phi) in [(0.0857, 0.0), (0.5435, 0.0), (0.0857, 0.4)] {
            let (shape, _) = timoshenko_coefficients(l, phi);
            for k in 0..200 {
                let f = |s: f64| ((k as f64 + 1.0) * s).sin();
                let q = [f(0.7) * 1e-3, f(1.9) * 1e-2, f(2.3) * 1e-3, f(3.1) * 1e-2];
                let exact = element_maximum(&shape, &q);
                // And over a part of the element (the window's share of a long element).
                let (lo, hi) = (0.1 + 0.002 * k as f64, 0.45 + 0.0025 * k as f64);
                let part = element_maximum_within(&shape, &q, lo, hi);
                let (mut sampled, mut sampled_part) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
                // The grid, and the ends of the part (off the grid).
                let grid = (0..=20_000).map(|j| j as f64 / 20_000.0);
                for xi in grid.chain([lo, hi]) {
                    let (n, _) = timoshenko_n_dn(xi, l, 1.0 / l, phi);
                    let w = n[0] * q[0] + n[1] * q[1] + n[2] * q[2] + n[3] * q[3];
                    sampled = sampled.max(w);
                    if xi >= lo && xi <= hi {
                        sampled_part = sampled_part.max(w);
                    }
                }
                // Both sides are sums of terms up to ~5e-3 m evaluated in another order:
                // rounding of a few 1e-18 m (the contact's margin is 5e-5 m).
                for (bound, sampled, what) in
                    [(exact, sampled, "element"), (part, sampled_part, "part")]
                {
                    assert!(
                        bound >= sampled - 1e-16,
                        "case {k} {what}: {bound:e} < {sampled:e}"
                    );
                    assert!(
                        bound - sampled < 1e-9,
                        "case {k} {what}: {bound:e} vs {sampled:e}"
                    );
                }
                assert!(part <= exact, "case {k}: a part above the whole");
            }
        }
    }

    #[test]
    fn shape_coefficients_reproduce_the_shape_functions() {
        // The monomial form must give the same N and ∂N/∂x as the direct formulas (to
        // rounding) for Hermite (φ = 0) and a shear-deformable element.
        for phi in [0.0, 0.37, 5.0] {
            let l = 0.085;
            let (cn, cd) = timoshenko_coefficients(l, phi);
            for xi in [0.0, 0.13, 0.5, 0.81, 1.0] {
                let (n, dn) = timoshenko_n_dn(xi, l, 1.0 / l, phi);
                for i in 0..4 {
                    let v = cn[i][0] + xi * (cn[i][1] + xi * (cn[i][2] + xi * cn[i][3]));
                    let d = cd[i][0] + xi * (cd[i][1] + xi * cd[i][2]);
                    assert!((v - n[i]).abs() < 1e-15, "N{i}({xi}), phi {phi}");
                    assert!((d - dn[i]).abs() < 1e-12 / l, "N{i}'({xi}), phi {phi}");
                }
            }
        }
    }

    /// Lowest natural frequency of a pinned–pinned span by inverse iteration on K x = ω² M x.
    fn fe_frequency(span: f64, ne: usize, timoshenko: Option<f64>) -> f64 {
        let sec = RailSection::R65;
        let le = span / ne as f64;
        let nd = 2 * (ne + 1);
        let (mut m, mut k) = (SymBand::zeros(nd, 3), SymBand::zeros(nd, 3));
        let rho_i = sec.mass_per_length / sec.area * sec.inertia;
        for e in 0..ne {
            let d = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
            match timoshenko {
                None => {
                    m.add_element(&d, &element_mass(sec.mass_per_length, le));
                    k.add_element(&d, &element_stiffness(sec.bending_stiffness(), le));
                }
                Some(kappa) => {
                    let phi = shear_parameter(&sec, kappa, le);
                    m.add_element(&d, &timoshenko_mass(sec.mass_per_length, rho_i, le, phi));
                    k.add_element(&d, &timoshenko_stiffness(sec.bending_stiffness(), le, phi));
                }
            }
        }
        for d in [0, nd - 2] {
            k.add(d, d, 1e18);
        }
        let f = BandLdlt::factor(&k).unwrap();
        let mut x: Vec<f64> = (0..nd)
            .map(|i| {
                if i % 2 == 0 {
                    ((i / 2) as f64 * le * std::f64::consts::PI / span).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let mut y = vec![0.0; nd];
        for _ in 0..60 {
            m.mul_into(&x, &mut y);
            f.solve_in_place(&mut y);
            let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
            for (a, b) in x.iter_mut().zip(&y) {
                *a = b / norm;
            }
        }
        let w2 = k.quad(&x) / m.quad(&x);
        w2.sqrt() / (2.0 * std::f64::consts::PI)
    }

    /// Timoshenko's frequency equation of a simply supported beam, mode 1 (lower root):
    /// EI k⁴ − ρA ω² − ρI (1 + E/κG) k² ω² + (ρ² I/κG) ω⁴ = 0, k = π/L.
    fn timoshenko_exact(span: f64, kappa: f64) -> f64 {
        let s = RailSection::R65;
        let rho = s.mass_per_length / s.area;
        let g = s.youngs_modulus / (2.0 * (1.0 + s.poisson));
        let k = std::f64::consts::PI / span;
        let a = rho * rho * s.inertia / (kappa * g);
        let b = -(rho * s.area + rho * s.inertia * (1.0 + s.youngs_modulus / (kappa * g)) * k * k);
        let c = s.bending_stiffness() * k.powi(4);
        let w2 = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        w2.sqrt() / (2.0 * std::f64::consts::PI)
    }

    #[test]
    fn timoshenko_and_euler_bernoulli_agree_at_low_frequency_and_part_at_the_pinned_pinned_mode() {
        let eb = |span: f64| {
            let s = RailSection::R65;
            std::f64::consts::PI / (2.0 * span * span)
                * (s.bending_stiffness() / s.mass_per_length).sqrt()
        };
        // κ = 0.4 for a rail section (Grassie et al., J. Mech. Eng. Sci. 24, 1982) [est].
        let kappa = 0.4;
        // Long spans: the theories agree; the gap is ½(πr/L)²(1 + E/κG) (r the radius of
        // gyration, 65 mm for R65): 0.25 % at 8 m, 1.8 % at 3 m. Both FE models follow their
        // closed forms within 0.1 %.
        let (fe_eb8, fe_t8) = (
            fe_frequency(8.0, 80, None),
            fe_frequency(8.0, 80, Some(kappa)),
        );
        assert!((fe_t8 / fe_eb8 - 1.0).abs() < 5e-3, "{fe_t8} vs {fe_eb8}");
        let (fe_eb, fe_t) = (
            fe_frequency(3.0, 60, None),
            fe_frequency(3.0, 60, Some(kappa)),
        );
        assert!(
            (fe_eb / eb(3.0) - 1.0).abs() < 1e-3,
            "{fe_eb} vs {}",
            eb(3.0)
        );
        assert!((fe_t / timoshenko_exact(3.0, kappa) - 1.0).abs() < 1e-3);
        let gap = fe_t / fe_eb - 1.0;
        let expect = timoshenko_exact(3.0, kappa) / eb(3.0) - 1.0;
        assert!(
            (gap - expect).abs() < 1e-3 && (-0.025..-0.01).contains(&gap),
            "{gap} vs {expect}"
        );
        // The pinned–pinned span of a sleeper bay (0.5435 m): shear and rotary inertia lower
        // the frequency a lot, as Timoshenko's equation says; the FE model follows it.
        let bay = 0.5435;
        let (t_exact, t_fe, e_b) = (
            timoshenko_exact(bay, kappa),
            fe_frequency(bay, 14, Some(kappa)),
            eb(bay),
        );
        assert!(
            (t_fe / t_exact - 1.0).abs() < 5e-3,
            "FE {t_fe} vs exact {t_exact}"
        );
        assert!(
            t_exact < 0.8 * e_b,
            "Timoshenko {t_exact} Hz vs Euler–Bernoulli {e_b} Hz"
        );
    }

    #[test]
    fn shear_compliance_is_the_clamped_beams_shear_deflection() {
        // R65, 14 elements per 0.5435 m bay, κ = 0.4.
        let sec = RailSection::R65;
        let l = 0.5435 / 14.0;
        let ei = sec.bending_stiffness();
        let phi = shear_parameter(&sec, 0.4, l);
        // A central load on a clamped–clamped beam: the end shears are P/2 by symmetry and the
        // bending moments those of Euler–Bernoulli, so the shear adds PL/(4κGA) = φL³/(48EI).
        let mid = shear_compliance(ei, l, phi, 0.5);
        let want = phi * l.powi(3) / (48.0 * ei);
        assert!((mid / want - 1.0).abs() < 1e-9, "{mid} vs {want}");
        // 100 kN: 3.6 µm, the order of the ripple the independent check found (3.07 µm).
        assert!((1e5 * mid - 3.6e-6).abs() < 0.2e-6, "{}", 1e5 * mid);
        // Zero at the nodes, symmetric, zero for Euler–Bernoulli.
        assert_eq!(shear_compliance(ei, l, phi, 0.0), 0.0);
        let (a, b) = (
            shear_compliance(ei, l, phi, 0.3),
            shear_compliance(ei, l, phi, 0.7),
        );
        assert!((a / b - 1.0).abs() < 1e-9);
        assert_eq!(shear_compliance(ei, l, 0.0, 0.4), 0.0);
        // Off-centre, against a clamped beam of 40 Timoshenko elements (the load on node 10,
        // ξ = 0.25) solved densely, less the same with Euler–Bernoulli elements.
        let fine = |phi_whole: f64| {
            let m = 40;
            let h = l / m as f64;
            let ph = phi_whole * (l / h) * (l / h);
            let n = 2 * (m - 1);
            let mut lu = crate::dense::DenseLu::with_capacity(n);
            let a = lu.matrix_mut(n);
            for e in 0..m {
                let k = timoshenko_stiffness(ei, h, ph);
                // Global free DOFs of the element's nodes e and e+1 (ends clamped).
                let dof =
                    |node: usize, c: usize| (node >= 1 && node < m).then(|| 2 * (node - 1) + c);
                let d = [dof(e, 0), dof(e, 1), dof(e + 1, 0), dof(e + 1, 1)];
                for r in 0..4 {
                    for c in 0..4 {
                        if let (Some(i), Some(j)) = (d[r], d[c]) {
                            a[i * n + j] += k[r][c];
                        }
                    }
                }
            }
            let mut rhs = vec![0.0; n];
            rhs[2 * (10 - 1)] = 1.0;
            assert!(lu.solve(n, &mut rhs));
            rhs[2 * (10 - 1)]
        };
        let want = fine(phi) - fine(0.0);
        let got = shear_compliance(ei, l, phi, 0.25);
        assert!((got / want - 1.0).abs() < 1e-9, "{got} vs {want}");
    }

    #[test]
    fn timoshenko_shapes_reduce_to_hermite_and_interpolate_nodes() {
        let (n, dn) = timoshenko_n_dn(0.3, 0.04, 25.0, 0.0);
        let (h, dh) = hermite_n_dn(0.3, 0.04, 25.0);
        assert_eq!((n, dn), (h, dh));
        let (n0, _) = timoshenko_n_dn(0.0, 0.04, 25.0, 5.0);
        let (n1, _) = timoshenko_n_dn(1.0, 0.04, 25.0, 5.0);
        assert!((n0[0] - 1.0).abs() < 1e-15 && n0[1].abs() < 1e-15 && n0[2].abs() < 1e-15);
        assert!((n1[2] - 1.0).abs() < 1e-15 && n1[0].abs() < 1e-15 && n1[3].abs() < 1e-15);
        // Rigid translation: N1 + N3 = 1 for any φ.
        let (n, _) = timoshenko_n_dn(0.37, 0.04, 25.0, 7.0);
        assert!((n[0] + n[2] - 1.0).abs() < 1e-14);
    }
}
