//! What vtrack draws: line plots as deterministic SVG ([`plot`]) and PNG ([`png`], pure Rust
//! with a bundled font), the figures of a run ([`figures`]) and the self-contained HTML pages
//! ([`pages`]). Every front end writes the same pictures through this module.

pub mod figures;
pub mod pages;
pub mod plot;
pub mod png;
pub mod sweep;

pub use pages::STYLE;
pub use plot::{esc, Figure};

use std::path::Path;
use vtrack_core::results::RunResults;
use vtrack_io::run_dir::write_atomic;
use vtrack_io::Error;

/// Writes a figure as `dir/stem.svg` and `dir/stem.png`.
pub fn write_figure(dir: &Path, stem: &str, figure: &Figure) -> Result<(), Error> {
    let svg = figure.to_svg();
    write_atomic(dir, &format!("{stem}.svg"), svg.as_bytes())?;
    let png = png::render(&svg, 1.0).map_err(|e| Error::Write {
        path: dir.join(format!("{stem}.png")),
        message: e,
    })?;
    write_atomic(dir, &format!("{stem}.png"), &png)
}

/// Writes the plots (`plots/*.svg`, `*.png`) and `report.html` of a run into `dir`; returns
/// the names written.
pub fn draw(dir: &Path, r: &RunResults, config_toml: &str) -> Result<Vec<String>, Error> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(|e| Error::Write {
        path: plots.clone(),
        message: e.to_string(),
    })?;
    let figures = figures::figures(r);
    let mut names: Vec<String> = figures
        .iter()
        .flat_map(|(stem, _)| [format!("plots/{stem}.svg"), format!("plots/{stem}.png")])
        .collect();
    names.push("report.html".into());
    vtrack_io::run_dir::record(dir, &names)?;
    for (stem, fig) in &figures {
        write_figure(&plots, stem, fig)?;
    }
    write_atomic(
        dir,
        "report.html",
        pages::html(r, &figures, config_toml).as_bytes(),
    )?;
    Ok(names)
}
