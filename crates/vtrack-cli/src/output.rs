//! The pictures of a run folder: the plots and report.html (the data files are
//! `vtrack_io::run_dir`'s).

use std::path::Path;
use vtrack_core::results::RunResults;
use vtrack_io::run_dir::write_atomic;
use vtrack_io::Error;

/// Writes a figure as `dir/stem.svg` and `dir/stem.png`.
pub fn write_figure(dir: &Path, stem: &str, figure: &crate::plot::Figure) -> Result<(), Error> {
    let svg = figure.to_svg();
    write_atomic(dir, &format!("{stem}.svg"), svg.as_bytes())?;
    let png = crate::png::render(&svg, 1.0).map_err(|e| Error::Write {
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
    let figures = crate::figures::figures(r);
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
        crate::report::html(r, &figures, config_toml).as_bytes(),
    )?;
    Ok(names)
}
