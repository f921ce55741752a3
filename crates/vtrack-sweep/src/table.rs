//! The tidy results table of a sweep: one row per case, the case's index, id, status and
//! error, every swept input as a column (its unit in the name), and the outputs.

use crate::definition::Definition;
use crate::record::OUTPUTS;
use crate::row::{Input, Row};
use vtrack_core::config::fields;
use vtrack_io::frame::{Column, Frame};

/// The column name of an axis key: the key, with its unit appended when the key does not say
/// it (`wheel.nominal_radius` → `wheel.nominal_radius_m`).
pub fn axis_column(key: &str) -> String {
    let unit = fields::field(key).map_or("", |f| f.unit);
    let suffix: String = match unit {
        "" | "-" => String::new(),
        "km/h" => "kmh".into(),
        u => u
            .to_lowercase()
            .replace("^", "")
            .replace(" / ", "_per_")
            .replace('/', "_per_")
            .replace(' ', "_"),
    };
    if suffix.is_empty() || key.ends_with(&format!("_{suffix}")) {
        key.to_string()
    } else {
        format!("{key}_{suffix}")
    }
}

/// The table's first columns, before one per axis and then the outputs of
/// [`OUTPUTS`]: the case's index in the plan, its id, status and
/// error.
pub const CASE_COLUMNS: [&str; 4] = ["case_index", "case_id", "status", "error"];

/// The table of the rows: [`CASE_COLUMNS`], one column per axis ([`axis_column`]), the
/// outputs.
pub fn frame(d: &Definition, rows: &[Row]) -> Frame {
    let [index, id, status, error] = CASE_COLUMNS.map(str::to_string);
    let mut columns = vec![
        (
            index,
            Column::Num(rows.iter().map(|r| r.index as f64).collect()),
        ),
        (
            id,
            Column::Text(rows.iter().map(|r| r.id.clone()).collect()),
        ),
        (
            status,
            Column::Text(rows.iter().map(|r| r.status.clone()).collect()),
        ),
        (
            error,
            Column::Text(rows.iter().map(|r| r.error.clone()).collect()),
        ),
    ];
    for (k, a) in d.axes.iter().enumerate() {
        let cells: Vec<Option<&Input>> = rows
            .iter()
            .map(|r| r.inputs.get(k).filter(|x| x.0 == a.key).map(|x| &x.1))
            .collect();
        let numeric = cells.iter().all(|c| !matches!(c, Some(Input::Text(_))));
        let col = if numeric {
            Column::Num(
                cells
                    .iter()
                    .map(|c| match c {
                        Some(Input::Num(x)) => *x,
                        _ => f64::NAN,
                    })
                    .collect(),
            )
        } else {
            Column::Text(
                cells
                    .iter()
                    .map(|c| match c {
                        Some(Input::Num(x)) => x.to_string(),
                        Some(Input::Text(s)) => s.clone(),
                        None => String::new(),
                    })
                    .collect(),
            )
        };
        columns.push((axis_column(&a.key), col));
    }
    for (name, _) in OUTPUTS {
        columns.push((
            name.to_string(),
            Column::Num(
                rows.iter()
                    .map(|r| r.outputs.get(*name).copied().flatten().unwrap_or(f64::NAN))
                    .collect(),
            ),
        ));
    }
    Frame { columns }
}
