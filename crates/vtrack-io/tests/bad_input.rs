//! The generated bad-input suite: every configuration leaf of every preset with NaN, ±inf,
//! −0, 1e308, a value of the wrong type, the key missing and an unknown sibling key; and
//! malformed CSV side files. Each case must end in a clear error (or a valid configuration
//! whose model builds), never a panic, and an error must name its field or its file:line.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use vtrack_core::config::{fields, Range};
use vtrack_core::model::Model;
use vtrack_core::presets::PRESETS;
use vtrack_io::load::{config_from_toml, read_side_files};
use vtrack_io::points::parse_points;

#[derive(Clone, Copy, Debug)]
enum Mutation {
    Nan,
    PlusInf,
    MinusInf,
    MinusZero,
    Huge,
    WrongType,
    Missing,
    UnknownSibling,
}

const MUTATIONS: [Mutation; 8] = [
    Mutation::Nan,
    Mutation::PlusInf,
    Mutation::MinusInf,
    Mutation::MinusZero,
    Mutation::Huge,
    Mutation::WrongType,
    Mutation::Missing,
    Mutation::UnknownSibling,
];

/// The table at `keys` in `root`, created if absent.
fn table_at<'a>(root: &'a mut toml::Table, keys: &[&str]) -> &'a mut toml::Table {
    let mut cur = root;
    for k in keys {
        let slot = cur
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !slot.is_table() {
            *slot = toml::Value::Table(toml::Table::new());
        }
        cur = slot.as_table_mut().unwrap();
    }
    cur
}

fn mutate(root: &mut toml::Table, field: &fields::Field, m: Mutation) {
    let keys: Vec<&str> = field.path.split('.').collect();
    let (leaf, parents) = keys.split_last().unwrap();
    let t = table_at(root, parents);
    let textual = matches!(field.range, Range::Choice(_) | Range::Text);
    let v = match m {
        Mutation::Nan => toml::Value::Float(f64::NAN),
        Mutation::PlusInf => toml::Value::Float(f64::INFINITY),
        Mutation::MinusInf => toml::Value::Float(f64::NEG_INFINITY),
        Mutation::MinusZero => toml::Value::Float(-0.0),
        Mutation::Huge => toml::Value::Float(1e308),
        Mutation::WrongType if textual => toml::Value::Integer(7),
        Mutation::WrongType => toml::Value::String("seven".into()),
        Mutation::Missing => {
            t.remove(*leaf);
            return;
        }
        Mutation::UnknownSibling => {
            t.insert("zz_unknown".into(), toml::Value::Integer(1));
            return;
        }
    };
    t.insert(leaf.to_string(), v);
}

#[test]
fn every_leaf_of_every_preset_with_every_bad_value_is_a_named_error_or_builds() {
    let t0 = std::time::Instant::now();
    let (mut cases, mut errors, mut built) = (0usize, 0usize, 0usize);
    let mut failures = Vec::new();
    for p in PRESETS {
        let base = toml::Table::try_from((p.build)()).unwrap();
        for field in fields::FIELDS {
            for m in MUTATIONS {
                cases += 1;
                let mut t = base.clone();
                mutate(&mut t, field, m);
                let text = toml::to_string(&t).unwrap_or_else(|_| {
                    // toml cannot write NaN inside some containers: write the table by hand.
                    format!("{t}")
                });
                let what = format!("{} {} {m:?}", p.name, field.path);
                let outcome = catch_unwind(AssertUnwindSafe(|| {
                    let mut cfg = config_from_toml(&text, Path::new("case.toml"))?;
                    // Side files named by a mutated `csv` key do not exist: a read error.
                    read_side_files(&mut cfg, Path::new("/nonexistent-vtrack-dir"))?;
                    let valid = cfg.validate()?;
                    Model::build(&valid).map_err(|e| vtrack_io::Error::Usage(e.to_string()))?;
                    // Statics too, for every 8th valid case (a failure there is allowed, as an
                    // error: only a panic is not).
                    if cases % 8 == 0 {
                        let _ = vtrack_core::Simulation::new(&valid);
                    }
                    Ok::<(), vtrack_io::Error>(())
                }));
                let never_valid = matches!(
                    m,
                    Mutation::Nan | Mutation::PlusInf | Mutation::MinusInf | Mutation::Huge
                );
                match outcome {
                    Err(_) => failures.push(format!("{what}: PANIC")),
                    Ok(Ok(())) if never_valid => {
                        failures.push(format!("{what}: a non-finite or huge value was accepted"))
                    }
                    Ok(Ok(())) => built += 1,
                    Ok(Err(e)) => {
                        errors += 1;
                        let msg = e.to_string();
                        let parent = field.path.rsplit_once('.').map_or("", |x| x.0);
                        let named = match m {
                            Mutation::UnknownSibling => msg.contains("zz_unknown"),
                            _ => {
                                msg.contains(field.path)
                                    || (!parent.is_empty() && msg.contains(parent))
                                    || msg.contains("case.toml")
                                    || msg.contains("nonexistent-vtrack-dir")
                            }
                        };
                        if !named {
                            failures.push(format!("{what}: unnamed error: {msg}"));
                        }
                        let side_file = matches!(e, vtrack_io::Error::Read { .. });
                        if !(e.is_invalid_input() || side_file) {
                            failures.push(format!("{what}: not an input error: {msg}"));
                        }
                    }
                }
            }
        }
    }
    assert!(cases >= 5000, "{cases} cases");
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed:\n{}",
        failures.len(),
        failures[..failures.len().min(40)].join("\n")
    );
    eprintln!(
        "{cases} cases: {errors} named errors, {built} valid and built, in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn malformed_points_files_are_errors_with_file_and_line_never_panics() {
    let rows = [
        "",
        "\n",
        "\u{feff}",
        "x_m,dz_m",
        "x_m,dz_m\n",
        "1,2",
        "1,2\n3,4",
        "1;2\n3;4",
        "1\t2\n3\t4",
        "1,2,3\n4,5,6",
        "1,2\n3",
        "a,b\nc,d",
        "\"1\",\"2\"\n\"3\",\"4\"",
        "\"1,5\",2\n3,4",
        "1,nan\n2,3",
        "1,inf\n2,3",
        "1e999,0\n2,0",
        "1,2\n\n\n3,4",
        "#\n#\n1,2\n3,4",
        "1,2\r\n3,4\r\n",
        "\u{0}\u{1}\u{2}",
        "1,2\n3,4\n5",
        "x,y,z\n1,2,3",
        ",\n,",
        ";;;\n;;;",
        "1.0;2,5\n3;4",
        "10,5;0,001\n11;0",
        "1,2\n\"unterminated\n3,4",
        "\u{feff}\u{feff}1,2\n3,4",
        "x_m,dz_m\n1,2\nx_m,dz_m\n3,4",
        "1 ,2 \n 3, 4",
    ];
    let mut cases = 0;
    for a in rows {
        for b in ["", "\n", "\n1,2\n", "garbage"] {
            let text = format!("{a}{b}");
            cases += 1;
            let r = catch_unwind(|| parse_points(&text, Path::new("p.csv"), "rail_geometry.csv"));
            match r {
                Err(_) => panic!("panic on {text:?}"),
                Ok(Ok(pts)) => {
                    assert!(pts.len() >= 2 && pts.iter().all(|p| p.iter().all(|v| v.is_finite())))
                }
                Ok(Err(e)) => {
                    let m = e.to_string();
                    assert!(m.contains("rail_geometry.csv: p.csv:"), "{text:?}: {m}");
                }
            }
        }
    }
    assert!(cases > 100);
}
