//! CSV side files: two numeric columns (x_m, dz_m for the rail; angle or arc length and
//! deviation for a measured tread), read with the `csv` crate.
//!
//! One delimiter per file, detected from the first line (`;`, tab, else `,`); a header line
//! is optional; `#` comment lines and a UTF-8 byte-order mark are allowed; every row must
//! have two cells. A decimal comma (`10,5` in a `;` file) is an error naming file, line and
//! column, never a silent misreading.

use crate::error::Error;
use std::path::Path;

/// The delimiter of a delimited text: `;` or tab if the first data line holds one, else `,`.
pub fn detect_delimiter(text: &str) -> u8 {
    let first = text
        .lines()
        .map(|l| l.trim_start_matches('\u{feff}').trim())
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    if first.contains(';') {
        b';'
    } else if first.contains('\t') {
        b'\t'
    } else {
        b','
    }
}

/// A CSV reader with vtrack's dialect: the given delimiter, `#` comments, trimmed cells,
/// no implicit header, rows of equal width.
pub fn reader(text: &str, delimiter: u8) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .has_headers(false)
        .flexible(false)
        .from_reader(text.trim_start_matches('\u{feff}').as_bytes())
}

/// Reads two-column numeric points; `field` names the configuration key in errors.
pub fn read_points(path: &Path, field: &str) -> Result<Vec<[f64; 2]>, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    parse_points(&text, path, field)
}

/// Parses the text of a points file (see [`read_points`]).
pub fn parse_points(text: &str, path: &Path, field: &str) -> Result<Vec<[f64; 2]>, Error> {
    parse_points_lines(text, path, field).map(|(p, _)| p)
}

/// [`parse_points`] with the file line of each point.
pub fn parse_points_lines(
    text: &str,
    path: &Path,
    field: &str,
) -> Result<(Vec<[f64; 2]>, Vec<u64>), Error> {
    let bad = |line: u64, column: Option<String>, message: String| Error::Csv {
        path: path.to_path_buf(),
        line,
        column,
        field: field.to_string(),
        message,
    };
    let delimiter = detect_delimiter(text);
    let mut pts = Vec::new();
    let mut lines = Vec::new();
    let mut names: Option<[String; 2]> = None;
    for (k, rec) in reader(text, delimiter).records().enumerate() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            bad(line, None, csv_message(&e))
        })?;
        let line = rec.position().map_or(k as u64 + 1, |p| p.line());
        if rec.len() != 2 {
            return Err(bad(
                line,
                None,
                format!(
                    "{} cells, expected two ('x_m{}dz_m')",
                    rec.len(),
                    delimiter as char
                ),
            ));
        }
        let parsed: Vec<Result<f64, _>> = rec.iter().map(str::parse::<f64>).collect();
        if k == 0 && parsed.iter().all(Result::is_err) {
            // A header line: two names.
            names = Some([rec[0].to_string(), rec[1].to_string()]);
            continue;
        }
        let mut xy = [0.0; 2];
        for (j, p) in parsed.into_iter().enumerate() {
            let column = names
                .as_ref()
                .map_or_else(|| (j + 1).to_string(), |n| n[j].clone());
            let cell = &rec[j];
            let v = p.map_err(|_| {
                let hint = if cell.contains(',') {
                    " (a decimal comma? write numbers with a point)"
                } else {
                    ""
                };
                bad(
                    line,
                    Some(column.clone()),
                    format!("'{cell}' is not a number{hint}"),
                )
            })?;
            if !v.is_finite() {
                return Err(bad(
                    line,
                    Some(column),
                    format!("'{cell}' is not a finite number"),
                ));
            }
            xy[j] = v;
        }
        pts.push(xy);
        lines.push(line);
    }
    if pts.len() < 2 {
        return Err(bad(
            1,
            None,
            format!("{} point(s); at least two are needed", pts.len()),
        ));
    }
    Ok((pts, lines))
}

/// The message of a CSV error without the crate's position prefix.
pub fn csv_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} cells, the first row has {expected_len}"),
        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".into(),
        _ => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<[f64; 2]>, Error> {
        parse_points(text, Path::new("p.csv"), "rail_geometry.csv")
    }

    #[test]
    fn header_comments_bom_and_delimiters_are_read() {
        let want = vec![[1.0, 0.001], [2.5, -0.002]];
        for text in [
            "x_m,dz_m\n1,0.001\n2.5,-0.002\n",
            "# measured 2026\nx_m;dz_m\n1;0.001\n2.5;-0.002\n",
            "\u{feff}1\t0.001\n2.5\t-0.002\n",
            "\u{feff}x_m,dz_m\n1, 0.001\n2.5 ,-0.002\n",
        ] {
            assert_eq!(parse(text).unwrap(), want, "{text:?}");
        }
    }

    #[test]
    fn decimal_commas_ragged_rows_and_garbage_name_file_line_and_column() {
        let e = parse("x_m;dz_m\n10,5;0,001\n11;0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("p.csv:2, column x_m") && e.contains("decimal comma"),
            "{e}"
        );
        let e = parse("x_m,dz_m\n1,2,3\n2,3\n").unwrap_err().to_string();
        assert!(e.contains("p.csv:2") && e.contains("3 cells"), "{e}");
        let e = parse("x_m,dz_m\n1,2\n2,nan\n").unwrap_err().to_string();
        assert!(e.contains("p.csv:3, column dz_m"), "{e}");
        assert!(parse("").is_err() && parse("x,y\n").is_err());
    }
}
