//! `vtrack run` with a travelling track window (issue 26): the pad table's window layout, the
//! sleeper table over the whole track, and the folder read back by `vtrack plot`.

mod common;
use common::{ok, scratch, vtrack};

#[test]
fn a_window_run_writes_seats_with_their_first_sleeper_and_reads_back() {
    let d = scratch("window");
    ok(&vtrack(
        &[
            "run",
            "--quiet",
            "--out",
            "w",
            "--set",
            "simulation.time_step=2e-5",
            "--set",
            "contact.points=201",
            "--set",
            "simulation.duration=0.3",
            "--set",
            "track.window.bays=20",
        ],
        &d,
    ));
    let pads = std::fs::read_to_string(d.join("w/pad_forces.csv")).unwrap();
    let mut lines = pads.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // time, first sleeper, and the window's 21 seats.
    assert_eq!(header.len(), 2 + 21, "{header:?}");
    assert_eq!(&header[..3], &["time_s", "first_sleeper", "seat_0_n"]);
    let firsts: Vec<f64> = lines
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(firsts
        .windows(2)
        .all(|w| w[1] >= w[0] && w[1] - w[0] <= 1.0));
    assert!(firsts.last().unwrap() > &firsts[0], "the window moved");
    // Every sleeper the window held, with its peak, in the sleeper table.
    let sleepers = std::fs::read_to_string(d.join("w/sleepers.csv")).unwrap();
    let rows = sleepers.lines().count() - 1;
    assert!(rows > 21 && rows <= 41, "{rows} sleepers");
    let summary = std::fs::read_to_string(d.join("w/summary.json")).unwrap();
    assert!(summary.contains("\"window\"") && summary.contains("\"shifts\""));
    // The folder reads back: plots redrawn from its files.
    ok(&vtrack(&["plot", "w"], &d));
}
