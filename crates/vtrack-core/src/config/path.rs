//! Configuration by dotted path: `vehicle.speed_kmh`, `wheel.defects[0].length`.
//!
//! One mechanism for every front end: `--set` of the CLI, sweep axes and Python all edit a
//! [`Config`] through [`set`], and every configuration that comes from outside (a TOML file, a
//! Python dict) enters through [`from_value`]. Both check the shape of what they are given
//! against the field table first (a table where a table belongs, a number where a number
//! belongs, one of the names where a name belongs), so an error names the path, the value and
//! what is allowed, with its unit. Values are [`serde_value::Value`] trees, which keep NaN and
//! infinities (so that validation, not the parser, refuses them).

use super::error::{ConfigError, FieldError};
use super::fields::{self, fmt_num, Range};
use super::Config;
use serde_value::Value;
use std::collections::BTreeMap;

/// The configuration as a value tree (tables as maps keyed by field name).
pub fn to_value(cfg: &Config) -> Value {
    // Serialising plain data into a value tree cannot fail: no maps with non-string keys.
    serde_value::to_value(cfg).unwrap_or(Value::Unit)
}

/// The value at a dotted path (`None` for an unset optional field).
pub fn get(cfg: &Config, path: &str) -> Result<Option<Value>, ConfigError> {
    lookup(&to_value(cfg), path)
}

/// The value at a dotted path of a value tree.
pub fn lookup(root: &Value, path: &str) -> Result<Option<Value>, ConfigError> {
    let mut cur = root;
    for seg in segments(path)? {
        cur = unwrap_option(cur);
        cur = match (seg, cur) {
            (Segment::Key(k), Value::Map(m)) => m
                .get(&Value::String(k.to_string()))
                .ok_or_else(|| unknown(path, k))?,
            (Segment::Index(k, i), Value::Map(m)) => {
                let list = m
                    .get(&Value::String(k.to_string()))
                    .ok_or_else(|| unknown(path, k))?;
                match list {
                    Value::Seq(items) => items.get(i).ok_or_else(|| {
                        single(
                            path,
                            format!("index {i}"),
                            format!("an index below {}", items.len()),
                            "",
                        )
                    })?,
                    _ => return Err(single(path, describe(list), "a list".into(), "")),
                }
            }
            _ => return Err(single(path, describe(cur), "a table".into(), "")),
        };
    }
    Ok(match cur {
        Value::Option(None) | Value::Unit => None,
        v => Some(unwrap_option(v).clone()),
    })
}

/// Sets the field at a dotted path and re-reads the whole configuration (so the value is
/// checked for its type, and a table created on the way for an unset optional section gets
/// its defaults). Ranges are checked later, by [`Config::validate`].
pub fn set(cfg: &mut Config, path: &str, value: Value) -> Result<(), ConfigError> {
    let mut root = to_value(cfg);
    set_in(&mut root, path, value)?;
    *cfg = from_value(root)?;
    Ok(())
}

/// Sets the value at a dotted path of a value tree (several overrides are applied this way
/// and the tree read once with [`from_value`], so that the fields of a new optional table can
/// be given one by one).
pub fn set_in(root: &mut Value, path: &str, value: Value) -> Result<(), ConfigError> {
    {
        let segs = segments(path)?;
        let mut cur = root;
        for (n, seg) in segs.iter().enumerate() {
            let last = n + 1 == segs.len();
            // An unset optional table becomes a table when a key inside it is set.
            if matches!(cur, Value::Option(None) | Value::Unit) {
                *cur = Value::Map(BTreeMap::new());
            }
            if let Value::Option(Some(inner)) = cur {
                cur = inner.as_mut();
            }
            let walked = segs[..n]
                .iter()
                .map(Segment::text)
                .collect::<Vec<_>>()
                .join(".");
            let Value::Map(map) = cur else {
                return Err(single(&walked, describe(cur), "a table".into(), ""));
            };
            match *seg {
                Segment::Key(k) => {
                    let slot = map
                        .entry(Value::String(k.to_string()))
                        .or_insert(Value::Option(None));
                    if last {
                        *slot = value;
                        break;
                    }
                    cur = slot;
                }
                Segment::Index(k, i) => {
                    let list = map
                        .get_mut(&Value::String(k.to_string()))
                        .ok_or_else(|| unknown(path, k))?;
                    let list = match list {
                        Value::Option(Some(inner)) => inner.as_mut(),
                        other => other,
                    };
                    let Value::Seq(items) = list else {
                        return Err(single(path, describe(list), "a list".into(), ""));
                    };
                    let len = items.len();
                    let item = items.get_mut(i).ok_or_else(|| {
                        single(
                            path,
                            format!("index {i}"),
                            format!("an index below {len}"),
                            "",
                        )
                    })?;
                    if last {
                        *item = value;
                        break;
                    }
                    cur = item;
                }
            }
        }
    }
    Ok(())
}

/// Reads a configuration from a value tree: missing fields take their defaults; unknown
/// keys, tables given as anything else, and values of the wrong type are errors naming the
/// path.
pub fn from_value(value: Value) -> Result<Config, ConfigError> {
    let mut errors = Vec::new();
    check_shape(&value, "", &mut errors);
    if !errors.is_empty() {
        return Err(ConfigError(errors));
    }
    let de = serde_value::ValueDeserializer::<serde_value::DeserializerError>::new(value);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let message = e.into_inner().to_string();
        let field = fields::field(&path);
        ConfigError(vec![FieldError {
            path: if path == "." {
                "(top level)".into()
            } else {
                path
            },
            value: message,
            allowed: field.map_or(String::new(), |f| f.range.to_string()),
            unit: field.map_or("", |f| f.shown_unit()).to_string(),
            reason: None,
        }])
    })
}

/// One step of a path.
#[derive(Clone, Copy, Debug)]
enum Segment<'a> {
    Key(&'a str),
    Index(&'a str, usize),
}

impl Segment<'_> {
    fn text(&self) -> String {
        match self {
            Segment::Key(k) => k.to_string(),
            Segment::Index(k, i) => format!("{k}[{i}]"),
        }
    }
}

fn segments(path: &str) -> Result<Vec<Segment<'_>>, ConfigError> {
    let bad = |why: &str| {
        single(
            path,
            "a path".into(),
            "keys separated by dots, e.g. vehicle.speed_kmh or wheel.defects[0].length".into(),
            why,
        )
    };
    if path.trim().is_empty() {
        return Err(bad("the path is empty"));
    }
    path.split('.')
        .map(|s| {
            let s = s.trim();
            if s.is_empty() {
                return Err(bad("a key is empty"));
            }
            match s.split_once('[') {
                None => Ok(Segment::Key(s)),
                Some((k, rest)) => {
                    let i = rest
                        .strip_suffix(']')
                        .and_then(|n| n.parse::<usize>().ok())
                        .ok_or_else(|| bad("a list index is written [n]"))?;
                    if k.is_empty() {
                        return Err(bad("a list index follows a key"));
                    }
                    Ok(Segment::Index(k, i))
                }
            }
        })
        .collect()
}

fn unwrap_option(v: &Value) -> &Value {
    match v {
        Value::Option(Some(inner)) => unwrap_option(inner),
        Value::Newtype(inner) => unwrap_option(inner),
        v => v,
    }
}

fn unknown(path: &str, key: &str) -> ConfigError {
    single(
        path,
        format!("key '{key}'"),
        "a configuration key (see `vtrack config`)".into(),
        "unknown key",
    )
}

fn single(path: &str, value: String, allowed: String, reason: &str) -> ConfigError {
    ConfigError(vec![FieldError {
        path: path.to_string(),
        value,
        allowed,
        unit: String::new(),
        reason: (!reason.is_empty()).then(|| reason.to_string()),
    }])
}

/// A value as the messages show it.
pub fn describe(v: &Value) -> String {
    match unwrap_option(v) {
        Value::Bool(b) => b.to_string(),
        Value::U8(x) => x.to_string(),
        Value::U16(x) => x.to_string(),
        Value::U32(x) => x.to_string(),
        Value::U64(x) => x.to_string(),
        Value::I8(x) => x.to_string(),
        Value::I16(x) => x.to_string(),
        Value::I32(x) => x.to_string(),
        Value::I64(x) => x.to_string(),
        Value::F32(x) => fmt_num(*x as f64),
        Value::F64(x) => fmt_num(*x),
        Value::Char(c) => format!("'{c}'"),
        Value::String(s) => format!("{s:?}"),
        Value::Seq(items) => format!("a list of {}", items.len()),
        Value::Map(_) => "a table".into(),
        Value::Option(None) | Value::Unit => "nothing".into(),
        Value::Bytes(_) => "bytes".into(),
        Value::Option(Some(_)) | Value::Newtype(_) => "a value".into(),
    }
}

/// The number in a value, if it is one (integers included).
pub fn as_f64(v: &Value) -> Option<f64> {
    Some(match unwrap_option(v) {
        Value::U8(x) => *x as f64,
        Value::U16(x) => *x as f64,
        Value::U32(x) => *x as f64,
        Value::U64(x) => *x as f64,
        Value::I8(x) => *x as f64,
        Value::I16(x) => *x as f64,
        Value::I32(x) => *x as f64,
        Value::I64(x) => *x as f64,
        Value::F32(x) => *x as f64,
        Value::F64(x) => *x,
        _ => return None,
    })
}

fn is_integer(v: &Value) -> bool {
    matches!(
        unwrap_option(v),
        Value::U8(_)
            | Value::U16(_)
            | Value::U32(_)
            | Value::U64(_)
            | Value::I8(_)
            | Value::I16(_)
            | Value::I32(_)
            | Value::I64(_)
    )
}

/// Whether a path is a section (a table of fields) of the schema.
fn is_section(path: &str) -> bool {
    path.is_empty()
        || fields::section_doc(path).is_some()
        || fields::FIELDS.iter().any(|f| {
            f.path.len() > path.len()
                && f.path.starts_with(path)
                && f.path.as_bytes()[path.len()] == b'.'
        })
}

/// Checks that tables are tables and that every known leaf has a value of its kind.
/// Unknown keys are left to the deserialiser, which names the allowed ones.
fn check_shape(v: &Value, path: &str, errors: &mut Vec<FieldError>) {
    let v = unwrap_option(v);
    if matches!(v, Value::Option(None) | Value::Unit) {
        return;
    }
    let push = |errors: &mut Vec<FieldError>, allowed: String, unit: &str| {
        errors.push(FieldError {
            path: if path.is_empty() {
                "(top level)".into()
            } else {
                path.to_string()
            },
            value: describe(v),
            allowed,
            unit: unit.to_string(),
            reason: None,
        })
    };
    if is_section(path) {
        match v {
            Value::Map(m) => {
                for (k, child) in m {
                    let Value::String(k) = k else {
                        errors.push(FieldError {
                            path: path.to_string(),
                            value: describe(k),
                            allowed: "text keys".into(),
                            unit: String::new(),
                            reason: None,
                        });
                        continue;
                    };
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    check_shape(child, &p, errors);
                }
            }
            _ => push(errors, "a table".into(), ""),
        }
        return;
    }
    let Some(field) = fields::field(path) else {
        return;
    };
    let unit = field.shown_unit();
    let ok = match field.range {
        Range::Real(..) => as_f64(v).is_some(),
        Range::Count(..) => is_integer(v) && as_f64(v).is_some_and(|x| x >= 0.0),
        // The documented spelling, or the same without hyphens (`fra1` for `fra-1`).
        Range::Choice(names) => match v {
            Value::String(s) => names
                .iter()
                .any(|n| *n == s || n.replace('-', "") == s.replace('-', "")),
            _ => false,
        },
        Range::Flag => matches!(v, Value::Bool(_)),
        Range::Text => matches!(v, Value::String(_)),
        Range::Points => match v {
            Value::Seq(items) => items.iter().all(|p| match unwrap_option(p) {
                Value::Seq(xy) => xy.len() == 2 && xy.iter().all(|c| as_f64(c).is_some()),
                _ => false,
            }),
            _ => false,
        },
        Range::List => match v {
            Value::Seq(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let Value::Map(m) = unwrap_option(item) {
                        check_list_item(m, &format!("{path}[{i}]"), errors);
                    } else {
                        errors.push(FieldError {
                            path: format!("{path}[{i}]"),
                            value: describe(item),
                            allowed: "a table".into(),
                            unit: String::new(),
                            reason: Some(field.doc.to_string()),
                        });
                    }
                }
                true
            }
            _ => false,
        },
    };
    if !ok {
        let allowed = match field.range {
            Range::Real(..) => format!("a number in {}", field.range),
            Range::Count(..) => format!("a whole number in {}", field.range),
            Range::Choice(_) => format!("one of {}", field.range),
            Range::Points => "a list of [x, y] number pairs".into(),
            Range::List => "a list of tables".into(),
            _ => field.range.to_string(),
        };
        push(errors, allowed, unit);
    }
}

/// Keys of list items that are not numbers (every other key of a flat, defect, dip or
/// sleeper override is a number in SI units).
const LIST_TEXT_KEYS: &[&str] = &["type", "csv", "abscissa", "points"];

/// The items of lists are tagged tables whose inner errors the deserialiser cannot locate:
/// their numeric keys are checked here, so the message names the key.
fn check_list_item(m: &BTreeMap<Value, Value>, path: &str, errors: &mut Vec<FieldError>) {
    for (k, v) in m {
        let Value::String(k) = k else { continue };
        if LIST_TEXT_KEYS.contains(&k.as_str())
            || matches!(unwrap_option(v), Value::Option(None) | Value::Unit)
        {
            continue;
        }
        let whole = k == "index";
        let ok = if whole {
            is_integer(v) && as_f64(v).is_some_and(|x| x >= 0.0)
        } else {
            as_f64(v).is_some()
        };
        if !ok {
            errors.push(FieldError {
                path: format!("{path}.{k}"),
                value: describe(v),
                allowed: if whole {
                    "a whole number".into()
                } else {
                    "a number (SI units)".into()
                },
                unit: String::new(),
                reason: None,
            });
        }
    }
}
