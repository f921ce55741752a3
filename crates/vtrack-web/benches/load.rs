//! The dashboard under load (issue 25): a store of 10⁵ wheels and 10⁶ passages, estimated
//! with the full-model table; the server on loopback; 64 clients for 30 s (set
//! `VTRACK_LOAD_SECONDS`) asking a mix of pages and API calls — the ranked 100-row page and
//! API with random orders and offsets, wheels, stations, status — while an ingest of another
//! 10⁵ passages (and the fleet's estimate after it) runs beside them. Reports every failure and
//! the latency percentiles of each kind; stops by itself.
//! Run: `cargo bench -p vtrack-web --bench load`.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};
use vtrack_app::fleet::{ingest, EstimateSettings, IngestOptions, MethodFiles};

const CLIENTS: usize = 64;
const KINDS: [&str; 6] = [
    "/api/wheels (100 rows)",
    "/ (100 rows)",
    "/api/wheel/ID",
    "/wheel/ID",
    "/stations, /api/stations",
    "/api/status",
];

fn get(addr: SocketAddr, target: &str) -> Result<u16, String> {
    let mut s = TcpStream::connect(addr).map_err(|e| e.to_string())?;
    s.set_read_timeout(Some(Duration::from_secs(30)))
        .map_err(|e| e.to_string())?;
    s.write_all(
        format!("GET {target} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").as_bytes(),
    )
    .map_err(|e| e.to_string())?;
    let mut all = Vec::new();
    s.read_to_end(&mut all).map_err(|e| e.to_string())?;
    let head = String::from_utf8_lossy(&all[..all.len().min(64)]).into_owned();
    head.split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| format!("no status in {head:?}"))
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let seconds: u64 = std::env::var("VTRACK_LOAD_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let dir = std::env::temp_dir().join(format!("vtrack-bench-load-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (a, n) = vtrack_wayside::fleet::synth::scale_records(100_000, 10, 0.0);
    std::fs::write(dir.join("a.csv"), a).unwrap();
    let (b, nb) = vtrack_wayside::fleet::synth::scale_records(100_000, 1, 95.0);
    std::fs::write(dir.join("b.csv"), b).unwrap();
    let db = dir.join("fleet.sqlite");
    let table = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../vtrack-app/tests/data/fleet/method.csv");
    let t = Instant::now();
    let o = IngestOptions {
        files: vec![dir.join("a.csv")],
        db: db.clone(),
        method: MethodFiles {
            calibration: None,
            table: Some(table.clone()),
        },
        ..IngestOptions::default()
    };
    ingest(&o, vtrack_app::SILENT).unwrap();
    println!(
        "store: {n} passages of 100000 wheels ingested and estimated in {:.1} s",
        t.elapsed().as_secs_f64()
    );
    // The server, in this process, on a free loopback port.
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    let so = vtrack_web::ServeOptions {
        db: db.clone(),
        addr: "127.0.0.1:0".parse().unwrap(),
        token: None,
        settings: EstimateSettings::default(),
        method: MethodFiles::default(),
    };
    let server_stop = stop.clone();
    let server = std::thread::spawn(move || {
        vtrack_web::serve(&so, server_stop, move |a| {
            let _ = tx.send(a);
        })
    });
    let addr = rx.recv().unwrap();
    // One client alone first: each kind's own time, without queueing behind others.
    for (kind, target) in [
        (0, "/api/wheels?limit=100&order=p_cfr&offset=50000"),
        (1, "/?limit=100&order=median&offset=0"),
        (2, "/api/wheel/V000123:2:R"),
        (3, "/wheel/V000123:2:R"),
        (4, "/stations"),
        (5, "/api/status"),
    ] {
        let mut v: Vec<f64> = (0..20)
            .map(|_| {
                let t = Instant::now();
                assert_eq!(get(addr, target), Ok(200), "{target}");
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        println!(
            "  alone: {:<26} median {:>6.1} ms, max {:>6.1} ms ({target})",
            KINDS[kind],
            pct(&mut v, 0.5),
            pct(&mut v, 1.0)
        );
    }
    // The ingest beside the load: another 10⁵ passages, then the whole fleet's estimate.
    let beside = {
        let o = IngestOptions {
            files: vec![dir.join("b.csv")],
            ..o.clone()
        };
        std::thread::spawn(move || {
            let t = Instant::now();
            let r = ingest(&o, vtrack_app::SILENT);
            (
                r.map(|_| ()).map_err(|e| e.to_string()),
                t.elapsed().as_secs_f64(),
            )
        })
    };
    let until = Instant::now() + Duration::from_secs(seconds);
    let clients: Vec<_> = (0..CLIENTS)
        .map(|c| {
            std::thread::spawn(move || {
                let mut x = 0x9E37_79B9_7F4A_7C15u64 ^ (c as u64 + 1);
                let mut next = move || {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x
                };
                let mut lat: Vec<Vec<f64>> = vec![Vec::new(); KINDS.len()];
                let mut failures = Vec::new();
                while Instant::now() < until {
                    let r = next();
                    let kind = match r % 20 {
                        0..=7 => 0,
                        8..=10 => 1,
                        11..=14 => 2,
                        15..=16 => 3,
                        17..=18 => 4,
                        _ => 5,
                    };
                    let wheel = format!(
                        "V{:06}:{}:{}",
                        (r >> 8) % 12_500,
                        1 + (r >> 24) % 4,
                        if (r >> 30) % 2 == 0 { "L" } else { "R" }
                    );
                    let order =
                        ["p_cfr", "median", "last_seen", "p_flat"][((r >> 32) % 4) as usize];
                    let offset = ((r >> 36) % 1000) * 100;
                    let target = match kind {
                        0 => format!("/api/wheels?limit=100&order={order}&offset={offset}"),
                        1 => format!("/?limit=100&order={order}&offset={offset}"),
                        2 => format!("/api/wheel/{wheel}"),
                        3 => format!("/wheel/{wheel}"),
                        4 => {
                            if r % 2 == 0 {
                                "/stations".into()
                            } else {
                                "/api/stations".into()
                            }
                        }
                        _ => "/api/status".into(),
                    };
                    let t = Instant::now();
                    match get(addr, &target) {
                        Ok(200) => lat[kind].push(t.elapsed().as_secs_f64() * 1e3),
                        Ok(code) => failures.push(format!("{target}: {code}")),
                        Err(e) => failures.push(format!("{target}: {e}")),
                    }
                }
                (lat, failures)
            })
        })
        .collect();
    let mut lat: Vec<Vec<f64>> = vec![Vec::new(); KINDS.len()];
    let mut failures = Vec::new();
    for c in clients {
        let (l, f) = c.join().unwrap();
        for (k, v) in l.into_iter().enumerate() {
            lat[k].extend(v);
        }
        failures.extend(f);
    }
    let (ingested, took) = beside.join().unwrap();
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap().unwrap();
    let total: usize = lat.iter().map(Vec::len).sum();
    println!(
        "{CLIENTS} clients for {seconds} s on loopback: {total} requests ({:.0} a second), {} failed; the ingest beside them ({nb} passages, then the fleet's estimate): {} in {took:.1} s",
        total as f64 / seconds as f64,
        failures.len(),
        if ingested.is_ok() { "done".to_string() } else { format!("FAILED {ingested:?}") }
    );
    for f in failures.iter().take(10) {
        println!("  failed: {f}");
    }
    let mut all: Vec<f64> = lat.iter().flatten().copied().collect();
    println!(
        "  all: p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        pct(&mut all, 0.5),
        pct(&mut all, 0.99),
        pct(&mut all, 1.0)
    );
    for (k, v) in lat.iter_mut().enumerate() {
        println!(
            "  {:<26} {:>7} requests: p50 {:>6.1} ms, p99 {:>6.1} ms, max {:>7.1} ms",
            KINDS[k],
            v.len(),
            pct(v, 0.5),
            pct(v, 0.99),
            pct(v, 1.0)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
