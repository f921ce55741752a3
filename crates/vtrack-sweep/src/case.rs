//! From a planned case to a validated configuration: the base case, the axis values (a
//! configuration path, or a derived key), the run mode's placement of the impact, and the
//! case's id.
//!
//! Derived keys are the quantities engineers sweep that are not one field:
//! - `flat.length_mm` / `flat.length` (m): the first flat of wheel.defects, its depth by the
//!   definition's `flat_relation` (chord, rounded L²/16R, sagitta L²/8R; MODEL.md §4);
//! - `flat.depth_mm` / `flat.depth` (m): a shallow flat of that depth (at most the chord's);
//! - `flat.depth_fraction`: a shallow flat of that fraction of its chord depth (0, 1];
//! - `vehicle.static_wheel_load_kn`: the static wheel load in kN;
//! - `impact_bay_fraction`: where the (first) impact strikes, in bays from the sleeper
//!   before it (0 over a sleeper, 0.5 at mid-span); impact mode only.

use crate::definition::{Definition, FlatRelation, Mode};
use crate::plan::{AxisValue, CaseSpec};
use serde_value::Value;
use std::f64::consts::{PI, TAU};
use vtrack_core::config::{path, Config, Valid, WheelDefect};
use vtrack_core::flat;

/// The derived keys an axis may name.
pub const DERIVED_KEYS: &[(&str, &str)] = &[
    ("flat.length_mm", "mm"),
    ("flat.length", "m"),
    ("flat.depth_mm", "mm"),
    ("flat.depth", "m"),
    ("flat.depth_fraction", "-"),
    ("vehicle.static_wheel_load_kn", "kN"),
    ("impact_bay_fraction", "-"),
];

/// Time after the last flat passage for the impact to decay, s (the P2 oscillation of the
/// reference track decays within about two of its 60-100 Hz periods).
pub const DECAY_TIME: f64 = 0.015;

pub use crate::definition::RUN_UP_TIME;

/// Where an impact-mode case strikes, and how it was placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Requested position of the impact in the bay, bays from the sleeper before it.
    pub bay_fraction: f64,
    /// Position of the sleeper before the impact, m, and the requested impact position, m.
    pub sleeper_x: f64,
    pub target_x: f64,
    /// Distance rolled from the start to the flat centre's passage, m.
    pub run_up: f64,
}

/// A case ready to run.
#[derive(Clone, Debug)]
pub struct Case {
    pub spec: CaseSpec,
    pub config: Valid,
    pub placement: Option<Placement>,
    /// Hex id: a hash of the canonical configuration, the mode and the vtrack version.
    pub id: String,
}

/// Builds a case's configuration from the base; an invalid one is an error naming the case.
pub fn prepare(base: &Config, d: &Definition, spec: &CaseSpec) -> Result<Case, String> {
    let mut root = path::to_value(base);
    let mut derived = Vec::new();
    for (key, v) in &spec.values {
        if DERIVED_KEYS.iter().any(|k| k.0 == key) {
            derived.push((key.as_str(), v));
            continue;
        }
        let value = match v {
            // A whole number can set a count (contact.points) as well as a real field.
            AxisValue::Num(x) if x.fract() == 0.0 && x.abs() < 9e15 => Value::I64(*x as i64),
            AxisValue::Num(x) => Value::F64(*x),
            AxisValue::Text(s) => Value::String(s.clone()),
        };
        path::set_in(&mut root, key, value).map_err(|e| e.to_string().trim_end().to_string())?;
    }
    let mut cfg = path::from_value(root).map_err(|e| e.to_string().trim_end().to_string())?;
    let num = |key: &str, v: &AxisValue| match v {
        AxisValue::Num(x) => Ok(*x),
        AxisValue::Text(s) => Err(format!("{key} = {s}: a number is needed")),
    };
    let mut length = None;
    let mut depth = None;
    let mut depth_fraction = None;
    let mut fraction = d.impact_bay_fraction;
    for (key, v) in &derived {
        let x = num(key, v)?;
        match *key {
            "flat.length_mm" => length = Some(x * 1e-3),
            "flat.length" => length = Some(x),
            "flat.depth_mm" => depth = Some(x * 1e-3),
            "flat.depth" => depth = Some(x),
            "flat.depth_fraction" => {
                if x.is_nan() || x <= 0.0 || x > 1.0 {
                    return Err(format!(
                        "flat.depth_fraction = {x}: allowed (0, 1] (of the chord depth)"
                    ));
                }
                depth_fraction = Some(x);
            }
            "vehicle.static_wheel_load_kn" => cfg.vehicle.static_wheel_load = x * 1e3,
            "impact_bay_fraction" => fraction = x,
            _ => {}
        }
    }
    if length.is_some() || depth.is_some() || depth_fraction.is_some() {
        set_flat(&mut cfg, d.flat_relation, length, depth, depth_fraction)?;
    }
    let placement = match d.mode {
        Mode::Impact => Some(place_impact(&mut cfg, d.impacts, fraction, d.run_up_time)?),
        Mode::Run => {
            if derived.iter().any(|(k, _)| *k == "impact_bay_fraction") {
                return Err("impact_bay_fraction needs mode = \"impact\"".into());
            }
            None
        }
    };
    let id = case_id(&cfg, d);
    let config = cfg
        .validate()
        .map_err(|e| e.to_string().trim_end().to_string())?;
    Ok(Case {
        spec: spec.clone(),
        config,
        placement,
        id,
    })
}

/// The first flat of the wheel with the given length (depth by the relation) or depth.
fn set_flat(
    cfg: &mut Config,
    relation: FlatRelation,
    length: Option<f64>,
    depth: Option<f64>,
    depth_fraction: Option<f64>,
) -> Result<(), String> {
    let r = cfg.wheel.nominal_radius;
    let (old_len, angle) = match cfg.wheel.defects.first() {
        Some(
            WheelDefect::ChordFlat {
                length,
                centre_angle,
            }
            | WheelDefect::HaversineFlat {
                length,
                centre_angle,
                ..
            }
            | WheelDefect::ShallowFlat {
                length,
                centre_angle,
                ..
            },
        ) => (*length, *centre_angle),
        _ => (0.1, PI),
    };
    let l = length.unwrap_or(old_len);
    let depth = depth.or(depth_fraction.map(|f| f * flat::chord_depth(l, r)));
    let flat = match (depth, relation) {
        (Some(dp), _) => WheelDefect::ShallowFlat {
            length: l,
            depth: dp,
            centre_angle: angle,
        },
        (None, FlatRelation::Chord) => WheelDefect::ChordFlat {
            length: l,
            centre_angle: angle,
        },
        (None, FlatRelation::Rounded) => WheelDefect::HaversineFlat {
            length: l,
            depth: relation.depth(l, r),
            centre_angle: angle,
        },
        (None, FlatRelation::Sagitta) => WheelDefect::ShallowFlat {
            length: l,
            depth: relation.depth(l, r),
            centre_angle: angle,
        },
    };
    if cfg.wheel.defects.is_empty() {
        cfg.wheel.defects.push(flat);
    } else {
        cfg.wheel.defects[0] = flat;
    }
    Ok(())
}

pub use vtrack_impact::flat_size;

/// Places the first flat's impact at `fraction` of a bay (MODEL.md §10: the flat at material
/// angle ψ_c reaches the contact when Ω t = ψ_c): the wheel starts [`RUN_UP_TIME`] of rolling
/// (at least 5 cm) before the flat's leading edge reaches the rail, at least four bays and half
/// a window from the rail's start (the correction of [`ImpactPosition::Peak`] then moves the
/// start).
/// The duration covers `impacts` passages and the decay of the last; the track is lengthened
/// when the run needs it.
///
/// [`ImpactPosition::Peak`]: crate::definition::ImpactPosition::Peak
pub fn place_impact(
    cfg: &mut Config,
    impacts: usize,
    fraction: f64,
    run_up_time: f64,
) -> Result<Placement, String> {
    if !(run_up_time.is_finite() && (0.0..=1.0).contains(&run_up_time)) {
        return Err(format!("run_up_time = {run_up_time}: allowed [0, 1] s"));
    }
    if !(fraction.is_finite() && (0.0..=1.0).contains(&fraction)) {
        return Err(format!("impact_bay_fraction = {fraction}: allowed [0, 1]"));
    }
    if !(1..=100).contains(&impacts) {
        return Err(format!("impacts = {impacts}: allowed [1, 100]"));
    }
    let v = cfg.vehicle.speed();
    if !(v.is_finite() && v > 0.0) {
        return Err(format!(
            "vehicle.speed_kmh = {}: impact mode needs a moving wheel (> 0 km/h)",
            cfg.vehicle.speed_kmh
        ));
    }
    let r = cfg.wheel.nominal_radius;
    let (l, _) = flat_size(cfg)
        .ok_or("impact mode needs a flat as wheel.defects[0] (chord, haversine or shallow)")?;
    let a = cfg.track.sleeper_spacing;
    let v_run = cfg.vehicle.speed();
    // The flat's leading edge reaches the rail after `run_up_time` of rolling (see
    // RUN_UP_TIME), and never closer than 5 cm to the start.
    let run_up = 0.5 * l + (0.5 * l + 0.05).max(v_run * run_up_time);
    if !(r.is_finite() && r > 0.0 && run_up < TAU * r) {
        return Err(format!("wheel.nominal_radius = {r}: the run-up of {run_up:.3} m must be shorter than a revolution"));
    }
    let w = cfg.window_length();
    let margin = 4.0 * a + 0.5 * w + run_up;
    let k = (margin / a).ceil();
    let sleeper_x = k * a;
    let target_x = sleeper_x + fraction * a;
    let x0 = target_x - run_up;
    let revolution = TAU * r;
    let t_end = (run_up + (impacts - 1) as f64 * revolution + l) / v + DECAY_TIME;
    let x_end = x0 + v * t_end;
    let needed = ((x_end + 0.5 * w) / a + 4.0).ceil() as usize;
    cfg.track.bays = cfg.track.bays.max(needed);
    cfg.vehicle.start_position = Some(x0);
    cfg.simulation.duration = t_end;
    set_centre_angle(cfg, run_up / r);
    Ok(Placement {
        bay_fraction: fraction,
        sleeper_x,
        target_x,
        run_up,
    })
}

fn set_centre_angle(cfg: &mut Config, psi: f64) {
    if let Some(
        WheelDefect::ChordFlat { centre_angle, .. }
        | WheelDefect::HaversineFlat { centre_angle, .. }
        | WheelDefect::ShallowFlat { centre_angle, .. },
    ) = cfg.wheel.defects.first_mut()
    {
        *centre_angle = psi;
    }
}

/// FNV-1a (64 bit): a stable hash, the same on every machine and Rust version.
pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The id of a case: what it computes (its canonical configuration, mode and placement rule)
/// and the vtrack version; the same case gets the same id in every run of a sweep.
pub fn case_id(cfg: &Config, d: &Definition) -> String {
    let text = format!(
        "{}\nmode={:?} impacts={} position={:?}\nvtrack {}",
        toml::to_string(cfg).unwrap_or_default(),
        d.mode,
        d.impacts,
        d.impact_position,
        env!("CARGO_PKG_VERSION")
    );
    format!("{:016x}", fnv1a(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Config {
        vtrack_core::presets::zygiene2015()
    }

    #[test]
    fn flat_relations_give_the_depths_of_vtrack_flat() {
        let mut c = base();
        set_flat(&mut c, FlatRelation::Chord, Some(0.1), None, None).unwrap();
        // Chord depth of 100 mm on R = 0.495 m: 2.5317 mm (MODEL.md §4).
        assert!((flat_size(&c).unwrap().1 - 2.5317e-3).abs() < 1e-7);
        set_flat(&mut c, FlatRelation::Rounded, Some(0.1), None, None).unwrap();
        // L²/16R = 0.01 / 7.92 = 1.2626 mm.
        assert!((flat_size(&c).unwrap().1 - 1.2626e-3).abs() < 1e-7);
        set_flat(&mut c, FlatRelation::Chord, Some(0.06), Some(0.5e-3), None).unwrap();
        assert!(matches!(
            c.wheel.defects[0],
            WheelDefect::ShallowFlat { .. }
        ));
        // flat.depth_fraction: 40 % of the chord depth of 100 mm on 0.495 m.
        set_flat(&mut c, FlatRelation::Chord, Some(0.1), None, Some(0.4)).unwrap();
        assert!((flat_size(&c).unwrap().1 - 0.4 * 2.5317e-3).abs() < 1e-7);
    }

    #[test]
    fn the_placed_flat_centre_passes_at_the_requested_bay_fraction() {
        for f in [0.0, 0.25, 0.5, 0.9] {
            let mut c = base();
            let p = place_impact(&mut c, 1, f, RUN_UP_TIME).unwrap();
            let v = c.vehicle.speed();
            let psi = match c.wheel.defects[0] {
                WheelDefect::ChordFlat { centre_angle, .. } => centre_angle,
                _ => unreachable!(),
            };
            // The flat centre meets the contact at t = ψ/Ω, where the wheel is at x0 + V t.
            let t = psi / (v / c.wheel.nominal_radius);
            let x = c.vehicle.start_position.unwrap() + v * t;
            let a = c.track.sleeper_spacing;
            assert!((x - (p.sleeper_x + f * a)).abs() < 1e-9, "{f}: {x}");
            assert!((p.sleeper_x / a - (p.sleeper_x / a).round()).abs() < 1e-9);
            c.validate().unwrap();
        }
    }
}
