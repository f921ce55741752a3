//! A wheel flat's depth from its length (and its length from a depth) by every relation of
//! the literature (MODEL.md §4; `vtrack_core::flat`): the chord of a new flat, the sagitta
//! L²/8R (Pieringer, Wu, Steenbergen), Zhu's rounded flat L²/16R, Sladkovskij's length, and
//! Uzzal's haversine profile.

use crate::error::{Error, Result};
use std::fmt;
use vtrack_core::flat;

/// The relations for one flat.
#[derive(Clone, Copy, Debug)]
pub struct FlatTable {
    pub length_mm: f64,
    pub radius_m: f64,
    pub depth_mm: Option<f64>,
}

impl FlatTable {
    /// Checks the flat: a radius of 0.2–1.0 m, a length up to half the radius, a measured
    /// depth below the radius.
    pub fn new(length_mm: f64, radius_m: f64, depth_mm: Option<f64>) -> Result<Self> {
        if !(radius_m.is_finite() && (0.2..=1.0).contains(&radius_m)) {
            return Err(Error::option("radius_m", radius_m, "[0.2, 1.0] m"));
        }
        if !(length_mm.is_finite() && length_mm > 0.0 && length_mm <= 500.0 * radius_m) {
            return Err(Error::option(
                "length_mm",
                length_mm,
                format!("(0, {}] mm", 500.0 * radius_m),
            )
            .because("half the wheel radius"));
        }
        if let Some(dm) = depth_mm {
            if !(dm.is_finite() && dm > 0.0 && dm * 1e-3 < radius_m) {
                return Err(Error::option(
                    "depth_mm",
                    dm,
                    format!("(0, {}) mm", radius_m * 1e3),
                ));
            }
        }
        Ok(FlatTable {
            length_mm,
            radius_m,
            depth_mm,
        })
    }
}

impl fmt::Display for FlatTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (l, r) = (self.length_mm * 1e-3, self.radius_m);
        let chord = flat::chord_depth(l, r);
        let d = self.depth_mm.map_or(chord, |d| d * 1e-3);
        writeln!(
            f,
            "flat of length {} mm on a wheel of radius {} m",
            self.length_mm, self.radius_m
        )?;
        let row = |f: &mut fmt::Formatter<'_>, name: &str, v: f64| {
            writeln!(f, "  {name:<58} {:>9.4} mm", v * 1e3)
        };
        row(
            f,
            "depth, chord (new flat): R(1 - sqrt(1 - (L/2R)^2))",
            chord,
        )?;
        row(
            f,
            "depth, Pieringer / Wu / Steenbergen: L^2/(8R)",
            flat::sagitta_depth(l, r),
        )?;
        row(
            f,
            "depth, Zhu (rounded flat): L^2/(16R)",
            flat::zhu_rounded_depth(l, r),
        )?;
        row(
            f,
            "length, Sladkovskij 2 sqrt(2RD - D^2) at the chord depth",
            flat::sladkovskij_length(chord, r),
        )?;
        if let Some(dm) = self.depth_mm {
            row(
                f,
                &format!("length, Sladkovskij for a {dm} mm deep flat"),
                flat::sladkovskij_length(d, r),
            )?;
        }
        writeln!(
            f,
            "  Uzzal (haversine): R0 - (D/2)(1 - cos(2 pi x/L)) with D = {:.4} mm: {:.4} mm deep at x = L/4, {:.4} mm at L/2",
            d * 1e3,
            -flat::haversine_deviation(0.25 * l, l, d) * 1e3,
            -flat::haversine_deviation(0.5 * l, l, d) * 1e3
        )
    }
}
