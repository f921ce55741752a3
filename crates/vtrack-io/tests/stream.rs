//! The streamed tables (issue 14, item 3) equal the tables written from a run kept whole,
//! the thinned copy for the plots keeps every k-th row, and a stream dropped uncommitted
//! leaves nothing behind.

use vtrack_core::results::{output_decimation, Record, MAX_KEPT_ROWS};
use vtrack_core::{presets, simulate, RunOptions};
use vtrack_io::run_dir::{self, TableFormat};
use vtrack_io::stream::{TableStream, ROW_GROUP_ROWS};

/// An empty folder of this test, removed when the test passes (kept when it fails).
fn folder(tag: &str) -> Folder {
    let d = std::env::temp_dir().join(format!("vtrack-stream-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Folder(d)
}

struct Folder(std::path::PathBuf);

impl std::ops::Deref for Folder {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for Folder {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for Folder {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// The rigid-rail preset at Δt 1e-6 s with a row every step (NP 101), for `duration` s.
fn rigid_rail_every_step(duration: f64) -> vtrack_core::config::Valid {
    let mut c = presets::preset("rigid-rail").unwrap();
    c.simulation.time_step = 1e-6;
    c.simulation.duration = duration;
    c.simulation.output_interval = 1e-6;
    c.contact.points = 101;
    c.validate().unwrap()
}

#[test]
fn streamed_tables_equal_the_tables_of_the_whole_run() {
    let mut c = presets::zygiene2015();
    c.simulation.time_step = 1e-5;
    // 0.07 s: the first impact (0.056 s) and its contact loss are inside; output every step
    // (7001 rows, one row group; the group boundary is the next test's).
    c.simulation.duration = 0.07;
    c.simulation.output_interval = 1e-5;
    c.contact.points = 201;
    let valid = c.validate().unwrap();
    let whole = folder("whole");
    let streamed = folder("streamed");
    let mut stream = TableStream::new(
        &streamed,
        TableFormat::Both,
        output_decimation(&valid),
        run_dir::parquet_metadata(Some("zygiene2015")),
    );
    // One run, two writers: the collector keeps every row (Full), the stream writes them.
    let r = simulate(&valid, &RunOptions::default(), &mut stream).unwrap();
    assert!(stream.error().is_none());
    assert_eq!(stream.rows(), r.series.rows.len());
    run_dir::begin(&streamed).unwrap();
    run_dir::record(&streamed, &stream.names()).unwrap();
    stream.commit().unwrap();
    run_dir::begin(&whole).unwrap();
    run_dir::write_results(&whole, &r, "", TableFormat::Both).unwrap();
    for name in ["timeseries.csv", "pad_forces.csv"] {
        let a = std::fs::read(whole.join(name)).unwrap();
        let b = std::fs::read(streamed.join(name)).unwrap();
        assert!(
            a == b,
            "{name} differs between the whole run and the stream"
        );
    }
    for stem in ["timeseries", "pad_forces"] {
        let a = run_dir::read_table(&whole, stem).unwrap();
        let csv = std::fs::read_to_string(streamed.join(format!("{stem}.csv"))).unwrap();
        let b = vtrack_io::table::Table::from_csv(&csv, stem).unwrap();
        let bytes = std::fs::read(streamed.join(format!("{stem}.parquet"))).unwrap();
        let p = vtrack_io::table::Table::from_parquet(bytes, stem).unwrap();
        assert_eq!(a.names, p.names);
        // Parquet holds the doubles themselves; CSV ten digits.
        assert_eq!(p.columns.len(), a.columns.len());
        let whole_pq = std::fs::read(whole.join(format!("{stem}.parquet"))).unwrap();
        let wp = vtrack_io::table::Table::from_parquet(whole_pq, stem).unwrap();
        assert_eq!(wp, p, "{stem}.parquet differs");
        assert_eq!(a.rows(), b.rows());
    }
    // Nothing temporary is left in the folder.
    let leftovers: Vec<_> = std::fs::read_dir(&streamed)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn parquet_row_groups_split_a_long_table_and_read_back_whole() {
    // More rows than one row group: rigid rail, 1.5 groups of steps at Δt 1e-6.
    let valid = rigid_rail_every_step((ROW_GROUP_ROWS as f64 * 1.5).ceil() * 1e-6);
    let dir = folder("groups");
    let mut stream = TableStream::new(&dir, TableFormat::Parquet, 1, vec![]);
    let opts = RunOptions {
        record: Record::Summary,
        ..RunOptions::default()
    };
    let r = simulate(&valid, &opts, &mut stream).unwrap();
    let steps = r.summary.steps;
    assert!(stream.rows() > ROW_GROUP_ROWS && stream.rows() == steps + 1);
    stream.commit().unwrap();
    let bytes = std::fs::read(dir.join("timeseries.parquet")).unwrap();
    let t = vtrack_io::table::Table::from_parquet(bytes, "timeseries").unwrap();
    assert_eq!(t.rows(), steps + 1);
    // Times are the step times in order across the group boundary.
    let time = t.column("time_s").unwrap();
    for (i, w) in time.windows(2).enumerate() {
        assert!((w[1] - w[0] - 1e-6).abs() < 1e-12, "row {i}");
    }
}

#[test]
fn thinned_results_keep_every_kth_row_and_a_dropped_stream_leaves_nothing() {
    let valid = rigid_rail_every_step(0.25);
    let dir = folder("dropped");
    let mut stream = TableStream::new(&dir, TableFormat::Both, 1, vec![]);
    let opts = RunOptions {
        record: Record::Thinned,
        ..RunOptions::default()
    };
    let r = simulate(&valid, &opts, &mut stream).unwrap();
    // 250 001 output rows: every 3rd kept (ceil(250 001 / 100 000) = 3).
    let all = r.summary.steps + 1;
    let k = all.div_ceil(MAX_KEPT_ROWS);
    assert_eq!(k, 3);
    assert_eq!(r.series.rows.len(), all.div_ceil(k));
    assert!((r.series.rows[1][0] - 3e-6).abs() < 1e-12);
    assert_eq!(r.pad_times.len(), r.series.rows.len());
    drop(stream);
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_new_run_removes_the_temporaries_a_killed_run_left() {
    let dir = folder("killed");
    // What a run killed mid-stream leaves: hidden temporaries of another process.
    for name in [
        ".timeseries.csv.999999.0.tmp",
        ".pad_forces.parquet.999999.1.tmp",
    ] {
        std::fs::write(dir.join(name), b"partial").unwrap();
    }
    std::fs::write(dir.join("notes.txt"), b"the user's").unwrap();
    run_dir::begin(&dir).unwrap();
    let mut left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    left.sort();
    assert_eq!(left, vec!["notes.txt".to_string()]);
}
