//! Alarm rules applied to every wheel passage, each with its source and its boundary stated
//! (`>` or `≥`).
//!
//! Built-in sets:
//! - `fra`: FRA Safety Advisory 2023-04 (as summarised in issue 12): replace at the repair
//!   shop above 80 kips (355.9 kN), wherever found above 90 kips (400.3 kN); "above" read as
//!   strictly greater;
//! - `trafikverket`: Trafikverket's alarm levels 350 kN and 425 kN, strictly greater;
//! - `ratio3`: peak / static (or mean) wheel force ≥ 3 (needs the static force in the record).
//!
//! User rules (`--rules FILE.toml`):
//! ```toml
//! [[rule]]
//! name = "depot alarm"
//! quantity = "peak"      # peak, dynamic (peak − static) or ratio (peak / static)
//! threshold = 300
//! unit = "kN"            # kN, N, kips, tf (none for ratio)
//! inclusive = false      # true: ≥, false: >
//! action = "inspect at the next depot"
//! source = "our maintenance plan"
//! ```

use crate::records::Record;
use crate::units;
use serde::Deserialize;

/// What a rule compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Quantity {
    Peak,
    Dynamic,
    Ratio,
}

/// One threshold rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    pub name: String,
    pub quantity: Quantity,
    /// In SI (N) for forces, plain for the ratio.
    pub threshold: f64,
    pub inclusive: bool,
    pub action: String,
    pub source: String,
}

impl Rule {
    /// Whether the record triggers the rule (None: the record lacks the static force).
    pub fn triggers(&self, r: &Record) -> Option<bool> {
        let x = match self.quantity {
            Quantity::Peak => r.peak,
            Quantity::Dynamic => r.peak - r.static_force?,
            Quantity::Ratio => r.peak / r.static_force.filter(|s| *s > 0.0)?,
        };
        Some(if self.inclusive {
            x >= self.threshold
        } else {
            x > self.threshold
        })
    }

    /// "peak > 355.9 kN" and the like.
    pub fn condition(&self) -> String {
        let op = if self.inclusive { "≥" } else { ">" };
        match self.quantity {
            Quantity::Ratio => format!("peak/static {op} {}", self.threshold),
            q => format!(
                "{} {op} {:.1} kN",
                if q == Quantity::Peak {
                    "peak"
                } else {
                    "peak − static"
                },
                self.threshold * 1e-3
            ),
        }
    }
}

use crate::units::KIP;

/// A built-in rule set by name.
pub fn builtin(name: &str) -> Result<Vec<Rule>, String> {
    let rule = |name: &str, q, t, inc, action: &str, source: &str| Rule {
        name: name.into(),
        quantity: q,
        threshold: t,
        inclusive: inc,
        action: action.into(),
        source: source.into(),
    };
    match name {
        "fra" => Ok(vec![
            rule(
                "FRA 80 kips",
                Quantity::Peak,
                80.0 * KIP,
                false,
                "replace the wheelset at the repair shop",
                "FRA Safety Advisory 2023-04",
            ),
            rule(
                "FRA 90 kips",
                Quantity::Peak,
                90.0 * KIP,
                false,
                "replace the wheelset wherever found",
                "FRA Safety Advisory 2023-04",
            ),
        ]),
        "trafikverket" => Ok(vec![
            rule(
                "Trafikverket 350 kN",
                Quantity::Peak,
                350e3,
                false,
                "alarm: inspect the wheel",
                "Trafikverket wheel impact load detector levels",
            ),
            rule(
                "Trafikverket 425 kN",
                Quantity::Peak,
                425e3,
                false,
                "alarm: stop the train, take the vehicle out of service",
                "Trafikverket wheel impact load detector levels",
            ),
        ]),
        "ratio3" => Ok(vec![rule(
            "peak/mean 3",
            Quantity::Ratio,
            3.0,
            true,
            "inspect the wheel",
            "dynamic factor rule (peak over static or mean wheel force)",
        )]),
        other => Err(format!(
            "unknown rule set '{other}': fra, trafikverket, ratio3, or a TOML file"
        )),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UserRule {
    name: String,
    quantity: Quantity,
    threshold: f64,
    #[serde(default)]
    unit: Option<String>,
    #[serde(default)]
    inclusive: bool,
    #[serde(default)]
    action: String,
    #[serde(default)]
    source: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UserRules {
    rule: Vec<UserRule>,
}

/// User rules from TOML text (see the module doc).
pub fn from_toml(text: &str, what: &str) -> Result<Vec<Rule>, String> {
    let u: UserRules = toml::from_str(text).map_err(|e| format!("{what}: {e}"))?;
    u.rule
        .into_iter()
        .map(|r| {
            if !r.threshold.is_finite() || r.threshold < 0.0 {
                return Err(format!(
                    "{what}: rule '{}': threshold = {} must be a non-negative number",
                    r.name, r.threshold
                ));
            }
            let scale = match (r.quantity, r.unit.as_deref()) {
                (Quantity::Ratio, None) => 1.0,
                (Quantity::Ratio, Some(u)) => {
                    return Err(format!(
                        "{what}: rule '{}': a ratio has no unit (got '{u}')",
                        r.name
                    ))
                }
                (_, None) => {
                    return Err(format!(
                        "{what}: rule '{}': a force threshold needs unit = kN, N, kips or tf",
                        r.name
                    ))
                }
                (_, Some(u)) => {
                    units::find(units::FORCE, u)
                        .map_err(|e| format!("{what}: rule '{}': {e}", r.name))?
                        .to_si
                }
            };
            Ok(Rule {
                name: r.name,
                quantity: r.quantity,
                threshold: r.threshold * scale,
                inclusive: r.inclusive,
                action: r.action,
                source: if r.source.is_empty() {
                    what.to_string()
                } else {
                    r.source
                },
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(peak: f64, stat: Option<f64>) -> Record {
        Record {
            speed: 20.0,
            peak,
            static_force: stat,
            ..Record::default()
        }
    }

    fn hits(rules: &[Rule], r: &Record) -> Vec<String> {
        rules
            .iter()
            .filter(|x| x.triggers(r) == Some(true))
            .map(|x| x.name.clone())
            .collect()
    }

    #[test]
    fn fra_boundaries_are_strict_in_every_unit() {
        let fra = builtin("fra").unwrap();
        let kip = crate::units::find(crate::units::FORCE, "kips")
            .unwrap()
            .to_si;
        let kn = 1e3;
        // Exactly 80 kips does not trigger; a hair above does, read in kips or in kN.
        assert!(hits(&fra, &rec(80.0 * kip, None)).is_empty());
        assert_eq!(hits(&fra, &rec(80.0001 * kip, None)), vec!["FRA 80 kips"]);
        assert!(hits(&fra, &rec(355.857 * kn, None)).is_empty());
        assert_eq!(hits(&fra, &rec(355.858 * kn, None)), vec!["FRA 80 kips"]);
        assert_eq!(hits(&fra, &rec(90.0 * kip, None)), vec!["FRA 80 kips"]);
        assert_eq!(hits(&fra, &rec(90.0001 * kip, None)).len(), 2);
        // In tonnes-force: 90 kips = 40.8233 tf.
        let tf = crate::units::find(crate::units::FORCE, "tf").unwrap().to_si;
        assert_eq!(hits(&fra, &rec(40.8232 * tf, None)).len(), 1);
        assert_eq!(hits(&fra, &rec(40.8234 * tf, None)).len(), 2);
    }

    #[test]
    fn trafikverket_and_ratio_boundaries() {
        let t = builtin("trafikverket").unwrap();
        assert!(hits(&t, &rec(350e3, None)).is_empty());
        assert_eq!(hits(&t, &rec(350e3 + 1e-6, None)).len(), 1);
        assert_eq!(hits(&t, &rec(425e3, None)).len(), 1);
        assert_eq!(hits(&t, &rec(425.001e3, None)).len(), 2);
        let r = builtin("ratio3").unwrap();
        assert_eq!(
            hits(&r, &rec(300e3, Some(100e3))).len(),
            1,
            "≥ 3 triggers at 3"
        );
        assert!(hits(&r, &rec(299.999e3, Some(100e3))).is_empty());
        assert_eq!(
            r[0].triggers(&rec(300e3, None)),
            None,
            "no static force: not applicable"
        );
    }

    #[test]
    fn user_rules_with_units_and_inclusive_boundaries() {
        let u = from_toml(
            "[[rule]]\nname = \"a\"\nquantity = \"peak\"\nthreshold = 60\nunit = \"kips\"\ninclusive = true\n\
             [[rule]]\nname = \"b\"\nquantity = \"dynamic\"\nthreshold = 150\nunit = \"kN\"\n",
            "mine.toml",
        )
        .unwrap();
        let kip = KIP;
        // 60 kips = 266.9 kN, 66.9 kN above a 200 kN static force: rule a only, at ≥.
        assert_eq!(hits(&u, &rec(60.0 * kip, Some(200e3))), vec!["a"]);
        assert!(hits(&u, &rec(59.9999 * kip, Some(200e3))).is_empty());
        // Rule b, strict: 150 kN above static triggers only above it.
        assert_eq!(hits(&u, &rec(250e3 + 1e-6, Some(100e3))), vec!["b"]);
        assert!(hits(&u, &rec(250e3, Some(100e3))).is_empty());
        assert!(from_toml(
            "[[rule]]\nname = \"x\"\nquantity = \"peak\"\nthreshold = 1\n",
            "f"
        )
        .unwrap_err()
        .contains("needs unit"));
        assert!(from_toml(
            "[[rule]]\nname = \"x\"\nquantity = \"ratio\"\nthreshold = -1\n",
            "f"
        )
        .unwrap_err()
        .contains("non-negative"));
        assert!(from_toml("garbage", "f").is_err());
        assert!(builtin("nope").unwrap_err().contains("fra, trafikverket"));
    }
}
