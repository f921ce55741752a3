//! Expanding a definition into cases: the full grid (with zipped groups advancing together),
//! a Latin hypercube, or a Sobol sequence. A case is the list of (key, value) it sets, in axis
//! order; the plan is deterministic (the same definition gives the same cases in the same
//! order, whatever the machine).

use crate::definition::{Axis, Definition, Sampling, Scale};
use std::fmt;

/// A value an axis gives its key.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisValue {
    Num(f64),
    Text(String),
}

impl fmt::Display for AxisValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AxisValue::Num(x) => write!(f, "{x}"),
            AxisValue::Text(s) => write!(f, "{s}"),
        }
    }
}

/// One planned case.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseSpec {
    /// Position in the plan (0-based).
    pub index: usize,
    pub values: Vec<(String, AxisValue)>,
}

/// The values of an axis on a grid (a list, or `count` points from `from` to `to`).
pub fn grid_values(a: &Axis) -> Result<Vec<AxisValue>, String> {
    if let Some(v) = &a.values {
        if v.is_empty() {
            return Err(format!("axis {}: values is empty", a.key));
        }
        return v
            .iter()
            .map(|x| match x {
                toml::Value::Integer(i) => Ok(AxisValue::Num(*i as f64)),
                toml::Value::Float(f) if f.is_finite() => Ok(AxisValue::Num(*f)),
                toml::Value::String(s) => Ok(AxisValue::Text(s.clone())),
                toml::Value::Boolean(b) => Ok(AxisValue::Text(b.to_string())),
                other => Err(format!(
                    "axis {}: value {other} is not a finite number or a name",
                    a.key
                )),
            })
            .collect();
    }
    let (lo, hi, n) = range(a)?;
    let n = n.ok_or_else(|| format!("axis {}: a range needs count (at least 1)", a.key))?;
    Ok((0..n)
        .map(|i| {
            let u = if n == 1 {
                0.0
            } else {
                i as f64 / (n - 1) as f64
            };
            AxisValue::Num(at(a.scale, lo, hi, u))
        })
        .collect())
}

fn range(a: &Axis) -> Result<(f64, f64, Option<usize>), String> {
    let (Some(lo), Some(hi)) = (a.from, a.to) else {
        return Err(format!(
            "axis {}: give values = [...] or from, to (and count)",
            a.key
        ));
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(format!("axis {}: from and to must be finite", a.key));
    }
    if a.scale == Scale::Log && !(lo > 0.0 && hi > 0.0) {
        return Err(format!("axis {}: a log range needs from, to > 0", a.key));
    }
    if a.count == Some(0) {
        return Err(format!("axis {}: count = 0", a.key));
    }
    if let Some(n) = a.count.filter(|&n| n > MAX_CASES) {
        return Err(too_many(&format!("axis {}: count = {n}", a.key)));
    }
    Ok((lo, hi, a.count))
}

fn at(scale: Scale, lo: f64, hi: f64, u: f64) -> f64 {
    match scale {
        Scale::Linear => lo + u * (hi - lo),
        Scale::Log => lo * (hi / lo).powf(u),
    }
}

/// The value of an axis at the unit coordinate u ∈ [0, 1) (sampled plans): a point of the
/// range, or one of the listed values (each an equal share of [0, 1)).
fn sampled_value(a: &Axis, u: f64) -> Result<AxisValue, String> {
    if a.values.is_some() {
        let v = grid_values(a)?;
        let k = ((u * v.len() as f64) as usize).min(v.len() - 1);
        return Ok(v[k].clone());
    }
    let (lo, hi, _) = range(a)?;
    Ok(AxisValue::Num(at(a.scale, lo, hi, u)))
}

/// The dimensions of the plan: groups of axis indices (a zip group, or one axis alone), in
/// the order of their first axis.
fn dimensions(d: &Definition) -> Result<Vec<Vec<usize>>, String> {
    let find = |k: &str| {
        d.axes
            .iter()
            .position(|a| a.key == k)
            .ok_or_else(|| format!("zip names {k}, which is no axis"))
    };
    let mut group_of = vec![None; d.axes.len()];
    for (g, keys) in d.zip.iter().enumerate() {
        for k in keys {
            let i = find(k)?;
            if group_of[i].is_some() {
                return Err(format!("axis {k} is in two zip groups"));
            }
            group_of[i] = Some(g);
        }
    }
    let mut dims: Vec<Vec<usize>> = Vec::new();
    let mut seen_groups = Vec::new();
    for i in 0..d.axes.len() {
        match group_of[i] {
            None => dims.push(vec![i]),
            Some(g) if !seen_groups.contains(&g) => {
                seen_groups.push(g);
                dims.push(
                    (0..d.axes.len())
                        .filter(|&j| group_of[j] == Some(g))
                        .collect(),
                );
            }
            Some(_) => {}
        }
    }
    Ok(dims)
}

/// Most cases a plan may have: every case is prepared (its configuration validated and
/// hashed) before the first one runs, about 1.1 kB of memory and 0.3 ms each, so a million
/// cases hold about 1.1 GB and take minutes to prepare; more is split into shards or sweeps.
pub const MAX_CASES: usize = 1_000_000;

/// The message of a plan that is too large.
fn too_many(what: &str) -> String {
    format!(
        "{what}: allowed at most {MAX_CASES} cases (each case is prepared before the first runs, about 1.1 kB and 0.3 ms each); split the sweep into several, or run it in shards"
    )
}

/// Every case of the definition.
pub fn expand(d: &Definition) -> Result<Vec<CaseSpec>, String> {
    let mut keys = Vec::new();
    for a in &d.axes {
        if keys.contains(&a.key) {
            return Err(format!("axis {} is given twice", a.key));
        }
        keys.push(a.key.clone());
    }
    let dims = dimensions(d)?;
    let mut rows: Vec<Vec<(usize, AxisValue)>> = Vec::new();
    match d.sampling {
        Sampling::Grid => {
            let mut per_dim: Vec<Vec<Vec<(usize, AxisValue)>>> = Vec::new();
            for dim in &dims {
                let cols: Vec<Vec<AxisValue>> = dim
                    .iter()
                    .map(|&i| grid_values(&d.axes[i]))
                    .collect::<Result<_, _>>()?;
                let n = cols[0].len();
                if cols.iter().any(|c| c.len() != n) {
                    let names: Vec<&str> = dim.iter().map(|&i| d.axes[i].key.as_str()).collect();
                    return Err(format!(
                        "zipped axes {} have different lengths",
                        names.join(", ")
                    ));
                }
                per_dim.push(
                    (0..n)
                        .map(|k| {
                            dim.iter()
                                .zip(&cols)
                                .map(|(&i, c)| (i, c[k].clone()))
                                .collect()
                        })
                        .collect(),
                );
            }
            let total = per_dim
                .iter()
                .try_fold(1usize, |acc, p| acc.checked_mul(p.len()));
            match total {
                Some(t) if t <= MAX_CASES => {}
                Some(t) => return Err(too_many(&format!("the grid has {t} cases"))),
                None => return Err(too_many("the grid's case count overflows")),
            }
            rows.push(Vec::new());
            for p in &per_dim {
                let mut next = Vec::with_capacity(rows.len() * p.len());
                for r in &rows {
                    for choice in p {
                        let mut r2 = r.clone();
                        r2.extend(choice.iter().cloned());
                        next.push(r2);
                    }
                }
                rows = next;
            }
        }
        Sampling::LatinHypercube | Sampling::Sobol => {
            let n = d.samples;
            if n == 0 {
                return Err(format!(
                    "samples = 0: allowed [1, {MAX_CASES}] with sampling"
                ));
            }
            if n > MAX_CASES {
                return Err(too_many(&format!("samples = {n}")));
            }
            let points = if d.sampling == Sampling::Sobol {
                sobol(n, dims.len())?
            } else {
                latin_hypercube(n, dims.len(), d.seed)
            };
            for p in points {
                let mut r = Vec::new();
                for (k, dim) in dims.iter().enumerate() {
                    for &i in dim {
                        r.push((i, sampled_value(&d.axes[i], p[k])?));
                    }
                }
                rows.push(r);
            }
        }
    }
    Ok(rows
        .into_iter()
        .enumerate()
        .map(|(index, mut r)| {
            r.sort_by_key(|x| x.0);
            CaseSpec {
                index,
                values: r
                    .into_iter()
                    .map(|(i, v)| (d.axes[i].key.clone(), v))
                    .collect(),
            }
        })
        .collect())
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small, fixed generator, so a seed gives the same
/// plan (or synthetic data set) everywhere.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// n points in [0, 1)^d, each coordinate taking each stratum [k/n, (k+1)/n) exactly once
/// (McKay, Beckman & Conover 1979), jittered inside the stratum.
pub fn latin_hypercube(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix(seed);
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(d);
    for _ in 0..d {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = (rng.next_u64() % (i as u64 + 1)) as usize;
            perm.swap(i, j);
        }
        cols.push(
            perm.iter()
                .map(|&k| (k as f64 + rng.unit()) / n as f64)
                .collect(),
        );
    }
    (0..n)
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect()
}

/// Primitive polynomials (degree s, coefficients a) and initial direction numbers m of the
/// Sobol dimensions 2.., from Joe & Kuo (2008), `new-joe-kuo-6.21201`.
const JOE_KUO: &[(u32, u32, &[u32])] = &[
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
];

/// The first n points of the d-dimensional Sobol sequence (Gray-code order, first point 0).
pub fn sobol(n: usize, d: usize) -> Result<Vec<Vec<f64>>, String> {
    if d > JOE_KUO.len() + 1 {
        return Err(format!(
            "Sobol sampling takes at most {} dimensions",
            JOE_KUO.len() + 1
        ));
    }
    const BITS: usize = 32;
    let mut v = vec![[0u32; BITS]; d];
    for (k, vk) in v.iter_mut().enumerate() {
        if k == 0 {
            for (i, x) in vk.iter_mut().enumerate() {
                *x = 1 << (BITS - 1 - i);
            }
            continue;
        }
        let (s, a, m) = JOE_KUO[k - 1];
        let s = s as usize;
        for i in 0..s.min(BITS) {
            vk[i] = m[i] << (BITS - 1 - i);
        }
        for i in s..BITS {
            let mut x = vk[i - s] ^ (vk[i - s] >> s);
            for j in 1..s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    x ^= vk[i - j];
                }
            }
            vk[i] = x;
        }
    }
    let mut x = vec![0u32; d];
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        out.push(
            x.iter()
                .map(|&xi| xi as f64 / 2f64.powi(BITS as i32))
                .collect(),
        );
        // The next point flips the direction number of the lowest zero bit of i.
        let c = (!i).trailing_zeros() as usize;
        if c >= BITS {
            return Err("Sobol sampling takes at most 2^32 points".into());
        }
        for k in 0..d {
            x[k] ^= v[k][c];
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::definition::Definition;

    fn def(text: &str) -> Definition {
        Definition::from_toml(text, "test").unwrap()
    }

    #[test]
    fn a_grid_is_every_combination_with_the_last_axis_fastest() {
        let d = def(r#"
            [[axis]]
            key = "vehicle.speed_kmh"
            values = [10, 20]
            [[axis]]
            key = "flat.length_mm"
            from = 20
            to = 120
            count = 3
        "#);
        let c = expand(&d).unwrap();
        assert_eq!(c.len(), 6);
        let v = |i: usize, k: usize| match &c[i].values[k].1 {
            AxisValue::Num(x) => *x,
            AxisValue::Text(_) => f64::NAN,
        };
        assert_eq!((v(0, 0), v(0, 1)), (10.0, 20.0));
        assert_eq!((v(1, 0), v(1, 1)), (10.0, 70.0));
        assert_eq!((v(5, 0), v(5, 1)), (20.0, 120.0));
        assert_eq!(c[3].index, 3);
    }

    #[test]
    fn zipped_axes_advance_together_and_must_agree_in_length() {
        let mut d = def(r#"
            zip = [["a.x", "a.y"]]
            [[axis]]
            key = "a.x"
            values = [1, 2, 3]
            [[axis]]
            key = "a.z"
            values = [7, 8]
            [[axis]]
            key = "a.y"
            values = [10, 20, 30]
        "#);
        let c = expand(&d).unwrap();
        assert_eq!(c.len(), 6);
        for case in &c {
            let x = &case.values[0].1;
            let y = &case.values[2].1;
            match (x, y) {
                (AxisValue::Num(x), AxisValue::Num(y)) => assert_eq!(*y, 10.0 * x),
                _ => unreachable!(),
            }
        }
        d.axes[2].values = Some(vec![toml::Value::Integer(1)]);
        assert!(expand(&d).unwrap_err().contains("different lengths"));
    }

    #[test]
    fn a_latin_hypercube_uses_every_stratum_of_every_axis_once() {
        let n = 50;
        let p = latin_hypercube(n, 3, 7);
        for k in 0..3 {
            let mut strata: Vec<usize> = p.iter().map(|x| (x[k] * n as f64) as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
        assert_eq!(p, latin_hypercube(n, 3, 7), "deterministic");
        assert_ne!(p, latin_hypercube(n, 3, 8));
    }

    #[test]
    fn sobol_points_are_stratified_in_every_dimension_and_pair() {
        // A (t, s)-sequence in base 2: the first 2^m points put exactly one point in each
        // interval [k/2^m, (k+1)/2^m) of every coordinate, and for a pair of the first
        // dimensions 4 points in each of the 2^(m-2) x 4 ... here checked on the 1-D strata
        // and the 2-D grid of the first two dimensions (t = 0 for dimensions 1 and 2).
        let m = 8;
        let n = 1 << m;
        let p = sobol(n, 12).unwrap();
        assert_eq!(p[0], vec![0.0; 12]);
        assert_eq!(p[1][0], 0.5);
        for k in 0..12 {
            let mut strata: Vec<usize> = p.iter().map(|x| (x[k] * n as f64) as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "dimension {k}");
        }
        let side = 1 << (m / 2);
        let mut cells = vec![0; side * side];
        for x in &p {
            cells[(x[0] * side as f64) as usize * side + (x[1] * side as f64) as usize] += 1;
        }
        assert!(cells.iter().all(|&c| c == 1), "{cells:?}");
    }
}
