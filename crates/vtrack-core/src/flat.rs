//! The wheel-flat depth–length relations of the literature (MODEL.md §4, seed §1).
//!
//! L is the flat length (chord), Δ its depth, R the wheel radius, all in metres.

/// Exact geometric depth of a new (chord) flat: Δ = R(1 − sqrt(1 − (L/2R)²)) (seed S.2.1, Zhu).
pub fn chord_depth(length: f64, radius: f64) -> f64 {
    let h = length / (2.0 * radius);
    // R(1 − sqrt(1 − h²)) written without cancellation.
    radius * h * h / (1.0 + (1.0 - h * h).sqrt())
}

/// Small-angle chord depth Δ = L²/(8R) (Pieringer, Wu, Steenbergen).
pub fn sagitta_depth(length: f64, radius: f64) -> f64 {
    length * length / (8.0 * radius)
}

/// Rounded flat depth Δ = L²/(16R) (Zhu): a worn flat of the same depth is √2 longer.
pub fn zhu_rounded_depth(length: f64, radius: f64) -> f64 {
    length * length / (16.0 * radius)
}

/// Sladkovskij's length of a flat of depth Δ: L = 2 sqrt(2RΔ − Δ²), the inverse of
/// [`chord_depth`].
pub fn sladkovskij_length(depth: f64, radius: f64) -> f64 {
    2.0 * (2.0 * radius * depth - depth * depth).max(0.0).sqrt()
}

/// Uzzal's haversine (rounded) flat: radius reduction −(Δ/2)(1 − cos(2πx/L)) at arc position
/// x ∈ [0, L] along the tread; zero outside.
pub fn haversine_deviation(x: f64, length: f64, depth: f64) -> f64 {
    if (0.0..=length).contains(&x) {
        -0.5 * depth * (1.0 - (2.0 * std::f64::consts::PI * x / length).cos())
    } else {
        0.0
    }
}

/// How a flat's depth follows from its length: one relation for sweeps, sizing and KAM.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DepthRelation {
    /// A new flat: the chord, depth R(1 − √(1 − (L/2R)²)) ([`chord_depth`]).
    #[default]
    Chord,
    /// A rounded (worn) flat, haversine profile with Zhu's depth L²/(16R).
    Rounded,
    /// A chord-shaped flat as deep as the sagitta L²/(8R) (Pieringer, Wu, Steenbergen).
    Sagitta,
}

impl DepthRelation {
    /// Every relation with its name.
    pub const ALL: [(&'static str, DepthRelation); 3] = [
        ("chord", DepthRelation::Chord),
        ("rounded", DepthRelation::Rounded),
        ("sagitta", DepthRelation::Sagitta),
    ];

    /// The relation of a name (`chord`, `rounded`, `sagitta`).
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, r)| *r)
            .ok_or_else(|| format!("relation = {s}: one of chord, rounded, sagitta"))
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, r)| *r == self)
            .map_or("", |(n, _)| n)
    }

    /// The depth of a flat of `length` on a wheel of `radius`, m (the sagitta never deeper
    /// than the chord).
    pub fn depth(self, length: f64, radius: f64) -> f64 {
        match self {
            DepthRelation::Chord => chord_depth(length, radius),
            DepthRelation::Rounded => zhu_rounded_depth(length, radius),
            DepthRelation::Sagitta => {
                sagitta_depth(length, radius).min(chord_depth(length, radius))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_relation_by_name_gives_its_formula() {
        let (l, r) = (0.1, 0.46);
        for (name, rel) in DepthRelation::ALL {
            assert_eq!(DepthRelation::parse(name), Ok(rel));
            assert_eq!(rel.name(), name);
        }
        assert_eq!(DepthRelation::Chord.depth(l, r), chord_depth(l, r));
        assert_eq!(DepthRelation::Rounded.depth(l, r), zhu_rounded_depth(l, r));
        // The sagitta L²/8R is the chord depth to first order, below it by about
        // (L/2R)²/4 = 0.30 % here.
        let (s, c) = (DepthRelation::Sagitta.depth(l, r), chord_depth(l, r));
        let h2 = (l / (2.0 * r)).powi(2);
        assert!(
            s < c && ((1.0 - s / c) / (h2 / 4.0) - 1.0).abs() < 0.01,
            "{s} {c}"
        );
        assert!(DepthRelation::parse("worn")
            .unwrap_err()
            .contains("one of chord"));
    }

    #[test]
    fn chord_depth_of_the_reference_flat() {
        // MODEL.md §4: 2.532 mm for L = 0.1 m, R = 0.495 m (0.495 − sqrt(0.495² − 0.05²)).
        let d = chord_depth(0.1, 0.495);
        assert!((d - 2.532e-3).abs() < 0.5e-6, "{d}");
        let direct = 0.495 - (0.495f64.powi(2) - 0.05f64.powi(2)).sqrt();
        assert!((d - direct).abs() < 1e-15);
    }

    #[test]
    fn sladkovskij_inverts_chord() {
        for (l, r) in [(0.02, 0.46), (0.1, 0.495), (0.3, 0.6)] {
            let d = chord_depth(l, r);
            assert!((sladkovskij_length(d, r) - l).abs() < 1e-12);
        }
    }

    #[test]
    fn small_angle_relations() {
        // L²/8R is the leading term of the chord; Zhu's rounded depth is half of it.
        let (l, r) = (0.1, 0.495);
        assert!((sagitta_depth(l, r) - 0.01 / 3.96).abs() < 1e-15);
        assert!((zhu_rounded_depth(l, r) * 2.0 - sagitta_depth(l, r)).abs() < 1e-15);
        let rel = (sagitta_depth(l, r) - chord_depth(l, r)) / chord_depth(l, r);
        assert!(
            rel.abs() < 3e-3,
            "chord and sagitta differ by O((L/2R)²) = 1 %: {rel}"
        );
        assert_eq!(haversine_deviation(0.05, 0.1, 1e-3), -1e-3);
        assert_eq!(haversine_deviation(0.0, 0.1, 1e-3), 0.0);
    }
}
