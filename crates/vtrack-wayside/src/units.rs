//! Units of detector records, each converted to SI on reading.

/// 1 kip = 1000 lbf = 4448.2216152605 N (NIST SP 811); 1 tonne-force = 9806.65 N (standard
/// gravity); 1 mph = 0.44704 m/s; 1 in = 25.4 mm (exact).
pub const KIP: f64 = 4_448.221_615_260_5;
const TONNE_FORCE: f64 = 9806.65;

/// A quantity's unit: its name and the factor to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub to_si: f64,
}

pub const FORCE: &[Unit] = &[
    Unit {
        name: "kN",
        to_si: 1e3,
    },
    Unit {
        name: "N",
        to_si: 1.0,
    },
    Unit {
        name: "kips",
        to_si: KIP,
    },
    Unit {
        name: "tf",
        to_si: TONNE_FORCE,
    },
];

pub const SPEED: &[Unit] = &[
    Unit {
        name: "km/h",
        to_si: 1.0 / 3.6,
    },
    Unit {
        name: "m/s",
        to_si: 1.0,
    },
    Unit {
        name: "mph",
        to_si: 0.447_04,
    },
];

/// A plain number or flag (the synthetic `seen` label).
pub const NONE: &[Unit] = &[Unit {
    name: "-",
    to_si: 1.0,
}];

pub const LENGTH: &[Unit] = &[
    Unit {
        name: "mm",
        to_si: 1e-3,
    },
    Unit {
        name: "m",
        to_si: 1.0,
    },
    Unit {
        name: "in",
        to_si: 0.0254,
    },
];

/// Finds a unit by name in a list (case-insensitive; `kmh`, `kph`, `kip`, `t` and `t-force`
/// accepted as the spellings detectors use).
pub fn find(list: &'static [Unit], name: &str) -> Result<Unit, String> {
    let n = name.trim().to_ascii_lowercase();
    let canon = match n.as_str() {
        "kmh" | "kph" | "km/h" => "km/h",
        "ms" | "m/s" => "m/s",
        "kip" | "kips" => "kips",
        "t" | "t-force" | "tf" | "tonne-force" => "tf",
        other => other,
    };
    list.iter()
        .find(|u| u.name.eq_ignore_ascii_case(canon))
        .copied()
        .ok_or_else(|| {
            let names: Vec<_> = list.iter().map(|u| u.name).collect();
            format!("unknown unit '{name}': one of {}", names.join(", "))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_convert_to_si() {
        // FRA's 80 and 90 kips: 355.9 kN and 400.3 kN.
        assert!((80.0 * find(FORCE, "kips").unwrap().to_si - 355_857.7).abs() < 0.1);
        assert!((90.0 * find(FORCE, "kip").unwrap().to_si - 400_340.0).abs() < 0.1);
        assert_eq!(find(SPEED, "kmh").unwrap().to_si, 1.0 / 3.6);
        assert_eq!(find(SPEED, "mph").unwrap().to_si, 0.44704);
        assert_eq!(find(LENGTH, "in").unwrap().to_si, 0.0254);
        assert!(find(FORCE, "lbs").unwrap_err().contains("kN, N, kips, tf"));
    }
}
