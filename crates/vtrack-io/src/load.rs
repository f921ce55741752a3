//! Loading a configuration: a preset or a TOML file, `--set` overrides and CSV side files,
//! then validation; and the commented TOML that `vtrack config` prints and every run saves.
//!
//! Overrides go through the core's [`vtrack_core::config::path::set`], the same code sweeps
//! and Python use, so `--set a.b=v` means the same thing everywhere.

use crate::error::Error;
use serde_value::Value;
use std::path::{Path, PathBuf};
use vtrack_core::config::{fields, path, Config, ConfigError, Valid, WheelDefect};
use vtrack_core::presets;

/// Where a configuration comes from.
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    Preset(&'a str),
    File(&'a Path),
}

/// A validated configuration and where it came from.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub config: Valid,
    /// The preset's name ("NAME (modified)" with overrides), or None for a file.
    pub preset: Option<String>,
}

impl Source<'_> {
    /// The source named by a CLI's optional file and optional preset (the reference case
    /// when neither is given).
    pub fn from_args<'a>(
        file: Option<&'a Path>,
        preset: Option<&'a str>,
    ) -> Result<Source<'a>, Error> {
        match (file, preset) {
            (Some(_), Some(_)) => Err(Error::Usage(
                "give either a CONFIG file or --preset, not both".into(),
            )),
            (Some(f), None) => Ok(Source::File(f)),
            (None, p) => Ok(Source::Preset(p.unwrap_or("zygiene2015"))),
        }
    }
}

/// Reads the source, applies the `path=value` overrides and the CSV side files, and validates.
pub fn load(source: Source<'_>, sets: &[String]) -> Result<Loaded, Error> {
    let (mut config, preset, dir) = match source {
        Source::File(file) => {
            let text = std::fs::read_to_string(file).map_err(|e| Error::read(file, e))?;
            let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
            (config_from_toml(&text, file)?, None, dir)
        }
        Source::Preset(name) => (
            preset_config(name)?,
            Some(name.to_string()),
            PathBuf::from("."),
        ),
    };
    apply_sets(&mut config, sets)?;
    let traced = read_side_files_traced(&mut config, &dir)?;
    let config = config.validate().map_err(|e| locate(e, &traced))?;
    Ok(Loaded {
        config,
        preset: if sets.is_empty() {
            preset
        } else {
            preset.map(|p| format!("{p} (modified)"))
        },
    })
}

/// A built-in case by name.
pub fn preset_config(name: &str) -> Result<Config, Error> {
    presets::preset(name).ok_or_else(|| {
        let names: Vec<&str> = presets::PRESETS.iter().map(|p| p.name).collect();
        Error::Usage(format!(
            "unknown preset '{name}'; available: {}",
            names.join(", ")
        ))
    })
}

/// A configuration from TOML text (missing fields take their defaults); `file` names it in
/// errors. Syntax errors keep the parser's line, column and key.
pub fn config_from_toml(text: &str, file: &Path) -> Result<Config, Error> {
    let table: toml::Table = toml::from_str(text).map_err(|e| Error::Syntax {
        path: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let value = serde_value::to_value(table).map_err(|e| Error::Syntax {
        path: file.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(path::from_value(value)?)
}

/// Splits `path.to.key=value`; the value is read as a TOML literal (number, string, bool,
/// array, inline table), else taken as a plain string.
pub fn parse_set(assignment: &str) -> Result<(String, Value), Error> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| Error::Usage(format!("--set {assignment}: expected path.to.key=value")))?;
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .and_then(|v| serde_value::to_value(v).ok())
            .unwrap_or(Value::String(raw.to_string())),
        Err(_) => Value::String(raw.to_string()),
    };
    Ok((key.trim().to_string(), value))
}

/// Applies `path=value` overrides in order.
pub fn apply_sets(config: &mut Config, sets: &[String]) -> Result<(), Error> {
    if sets.is_empty() {
        return Ok(());
    }
    let mut root = path::to_value(config);
    for s in sets {
        let (key, value) = parse_set(s)?;
        path::set_in(&mut root, &key, value)?;
    }
    *config = path::from_value(root)?;
    Ok(())
}

/// Reads the CSV files a configuration names into its points. The points then live in the
/// configuration (saved with the results): the file names are dropped, so that the saved
/// configuration, rerun, does not load them twice.
pub fn read_side_files(config: &mut Config, dir: &Path) -> Result<(), Error> {
    read_side_files_traced(config, dir).map(|_| ())
}

/// Where the points of a configuration list came from: the list's path
/// (`rail_geometry.points`), the key that named the file (`rail_geometry.csv`), the file, and
/// the file line of each point of the list (None for a point given in the configuration).
#[derive(Clone, Debug, PartialEq)]
pub struct SideFile {
    pub list: String,
    pub key: String,
    pub file: PathBuf,
    pub lines: Vec<Option<u64>>,
}

/// [`read_side_files`], saying where each point came from.
pub fn read_side_files_traced(config: &mut Config, dir: &Path) -> Result<Vec<SideFile>, Error> {
    let mut traced = Vec::new();
    if let Some(csv) = config.rail_geometry.csv.take() {
        let file = dir.join(&csv);
        let text = std::fs::read_to_string(&file).map_err(|e| Error::read(&file, e))?;
        let (pts, lines) = crate::points::parse_points_lines(&text, &file, "rail_geometry.csv")?;
        let pts_g = &mut config.rail_geometry.points;
        let mut all: Vec<([f64; 2], Option<u64>)> = pts_g.iter().map(|p| (*p, None)).collect();
        all.extend(pts.into_iter().zip(lines.into_iter().map(Some)));
        all.sort_by(|a, b| a.0[0].total_cmp(&b.0[0]));
        *pts_g = all.iter().map(|a| a.0).collect();
        traced.push(SideFile {
            list: "rail_geometry.points".into(),
            key: "rail_geometry.csv".into(),
            file,
            lines: all.iter().map(|a| a.1).collect(),
        });
    }
    for (i, d) in config.wheel.defects.iter_mut().enumerate() {
        if let WheelDefect::Measured { points, csv, .. } = d {
            if let Some(name) = csv.take() {
                let file = dir.join(&name);
                let key = format!("wheel.defects[{i}].csv");
                let text = std::fs::read_to_string(&file).map_err(|e| Error::read(&file, e))?;
                let (pts, lines) = crate::points::parse_points_lines(&text, &file, &key)?;
                let mut all_lines: Vec<Option<u64>> = vec![None; points.len()];
                all_lines.extend(lines.into_iter().map(Some));
                points.extend(pts);
                traced.push(SideFile {
                    list: format!("wheel.defects[{i}].points"),
                    key,
                    file,
                    lines: all_lines,
                });
            }
        }
    }
    Ok(traced)
}

/// A validation error whose fields are points read from side files, each renamed by the
/// file and line the point came from (`rail_geometry.csv, u.csv:4`).
pub fn locate(mut e: ConfigError, files: &[SideFile]) -> ConfigError {
    for f in &mut e.0 {
        for s in files {
            let Some(rest) = f.path.strip_prefix(&s.list) else {
                continue;
            };
            let Some(k) = rest
                .strip_prefix('[')
                .and_then(|r| r.strip_suffix(']'))
                .and_then(|k| k.parse::<usize>().ok())
            else {
                continue;
            };
            if let Some(Some(line)) = s.lines.get(k) {
                f.path = format!("{}, {}:{line}", s.key, s.file.display());
            }
        }
    }
    e
}

/// The configuration as TOML with every field explained (unit, allowed range, meaning).
pub fn commented_toml(cfg: &Config, title: &str) -> String {
    // Plain data of a validated configuration always serialises.
    let text = toml::to_string(cfg).unwrap_or_default();
    let mut out = String::new();
    out.push_str(&format!("# vtrack configuration: {title}\n"));
    out.push_str("# SI units (m, s, kg, N, Pa, rad) unless a name says otherwise (speed_kmh).\n");
    out.push_str("# Edit and run with: vtrack run this-file.toml\n");
    let mut table = String::new();
    let mut seen: Vec<String> = Vec::new();
    let explain = |f: &fields::Field| {
        let mut s = format!("[{}] {}; {}", f.unit, f.range, f.doc);
        if !f.relation.is_empty() {
            s.push_str(&format!("; also {}", f.relation));
        }
        s
    };
    let flush_missing = |table: &str, seen: &[String], out: &mut String| {
        // Optional fields that are unset do not appear in the TOML: show them commented out.
        for f in fields::FIELDS {
            if let Some(rest) = f.path.strip_prefix(table).and_then(|r| r.strip_prefix('.')) {
                if !rest.contains('.') && !seen.iter().any(|s| s == f.path) {
                    out.push_str(&format!("# {rest} =    # {}\n", explain(f)));
                }
            }
        }
    };
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            flush_missing(&table, &seen, &mut out);
            let name = t.trim_matches(|c| c == '[' || c == ']').to_string();
            out.push('\n');
            if let Some(d) = fields::section_doc(&name) {
                out.push_str(&format!("# {d}\n"));
            }
            seen.push(name.clone());
            table = name;
            out.push_str(line);
            out.push('\n');
            continue;
        }
        if let Some((key, _)) = t.split_once(" = ") {
            let path = if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            seen.push(path.clone());
            if let Some(f) = fields::FIELDS.iter().find(|f| f.path == path) {
                out.push_str(&format!("{line}    # {}\n", explain(f)));
                continue;
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    flush_missing(&table, &seen, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commented_config_round_trips() {
        for p in presets::PRESETS {
            let cfg = (p.build)();
            let text = commented_toml(&cfg, p.name);
            let back: Config =
                toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}\n{text}", p.name));
            assert_eq!(back, cfg);
            assert!(text.contains("speed_kmh = 100") || p.name == "uic60");
            assert!(text.contains("# [km/h]"));
            assert!(
                text.contains("# start_position ="),
                "unset optional fields are listed"
            );
        }
    }

    #[test]
    fn set_overrides_nested_keys_and_reports_unknown_ones() {
        let load = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            load(Source::Preset("zygiene2015"), &sets)
        };
        let l = load(&["vehicle.speed_kmh=60", "contact.points=401"]).unwrap();
        assert_eq!(l.config.vehicle.speed_kmh, 60.0);
        assert_eq!(l.config.contact.points, 401);
        let e = load(&["vehicle.sped_kmh=60"]).err().unwrap().to_string();
        assert!(e.contains("sped_kmh"), "{e}");
        let e = load(&["vehicle.speed_kmh=-1"]).err().unwrap().to_string();
        assert!(
            e.contains("vehicle.speed_kmh = -1: allowed [0, 500] km/h"),
            "{e}"
        );
        let e = super::load(Source::Preset("nope"), &[])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("zygiene2015"), "{e}");
    }

    #[test]
    fn set_reaches_list_items_and_unset_optional_tables() {
        let mut c = Config::default();
        apply_sets(
            &mut c,
            &[
                "wheel.defects[0].length=0.06".into(),
                "track.ballast_shear.stiffness=7.84e7".into(),
                "track.ballast_shear.damping=8e4".into(),
                "vehicle.start_position=5".into(),
            ],
        )
        .unwrap();
        assert!(
            matches!(c.wheel.defects[0], WheelDefect::ChordFlat { length, .. } if length == 0.06)
        );
        assert_eq!(c.track.ballast_shear.as_ref().unwrap().stiffness, 7.84e7);
        assert_eq!(c.vehicle.start_position, Some(5.0));
        let e = apply_sets(&mut c, &["wheel.defects[3].length=0.06".into()]).unwrap_err();
        assert!(e.to_string().contains("an index below 1"), "{e}");
    }
}
