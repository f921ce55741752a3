//! `vtrack wayside serve` (issue 25) on the synthetic fleet of the committed full-model tables:
//! the pages in headless Chromium list the CLI's first 20 wheels, the first wheel's link opens
//! its page with its charts, the stations page shows the drifting detector; the API answers as
//! the CLI; off loopback it needs a token; hostile parameters are 400 or 404 and change nothing;
//! odd requests are refused; SIGTERM stops it.

mod common;

use common::{browser, ok, scratch, vtrack, CHROMIUM_FLAGS};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The synthetic fleet's folder (made once per test process: about 13 s; estimated with the
/// estimate's own table, which flags S3's drift).
fn fleet() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = scratch("serve-fleet").keep();
        let tables = Path::new(env!("CARGO_MANIFEST_DIR")).join("../vtrack-app/tests/data/fleet");
        ok(&vtrack(
            &[
                "wayside",
                "synth",
                "--fleet",
                "--tables",
                tables.to_str().unwrap(),
                "--out",
                "fleet",
            ],
            &d,
        ));
        d.join("fleet")
    })
}

/// A running server, stopped by SIGTERM when dropped (and checked to stop within 10 s).
struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Server {
    fn start(extra: &[&str]) -> Server {
        let db = fleet().join("fleet.sqlite");
        let mut child = Command::new(env!("CARGO_BIN_EXE_vtrack"))
            .args([
                "wayside",
                "serve",
                "--db",
                db.to_str().unwrap(),
                "--addr",
                "127.0.0.1:0",
            ])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = Vec::new();
        let out = child.stdout.as_mut().unwrap();
        let mut b = [0u8; 1];
        while out.read(&mut b).unwrap() == 1 && b[0] != b'\n' {
            line.push(b[0]);
        }
        let line = String::from_utf8(line).unwrap();
        let addr = line
            .split("http://")
            .nth(1)
            .and_then(|s| s.split('/').next())
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .parse()
            .unwrap();
        Server { child, addr }
    }

    fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        if !std::thread::panicking() {
            panic!("the server did not stop within 10 s of SIGTERM");
        }
    }
}

/// One HTTP/1.1 request as raw bytes; (status, head, body).
fn raw(addr: SocketAddr, request: &[u8]) -> (u16, String, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    s.write_all(request).unwrap();
    let mut all = Vec::new();
    let _ = s.read_to_end(&mut all);
    let text = String::from_utf8_lossy(&all).into_owned();
    let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let code = head
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (code, head.to_string(), body.to_string())
}

fn get(addr: SocketAddr, target: &str, token: Option<&str>) -> (u16, String, String) {
    let auth = token.map_or(String::new(), |t| format!("Authorization: Bearer {t}\r\n"));
    raw(
        addr,
        format!("GET {target} HTTP/1.1\r\nHost: x\r\n{auth}Connection: close\r\n\r\n").as_bytes(),
    )
}

fn json(body: &str) -> serde_json::Value {
    serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {body}"))
}

/// The CLI's ranked wheels (wheels.csv), first `n`.
fn cli_first(n: usize) -> Vec<String> {
    let d = scratch("serve-cli-wheels");
    let db = fleet().join("fleet.sqlite");
    ok(&vtrack(
        &[
            "wayside",
            "wheels",
            "--db",
            db.to_str().unwrap(),
            "--limit",
            &n.to_string(),
            "--out",
            "w",
        ],
        &d,
    ));
    let text = std::fs::read_to_string(d.join("w/wheels.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().to_string())
        .collect()
}

#[test]
fn the_api_answers_as_the_cli_does() {
    let s = Server::start(&[]);
    let first = cli_first(20);
    let (code, head, body) = get(s.addr, "/api/wheels?limit=20", None);
    assert_eq!(code, 200, "{head}{body}");
    let v = json(&body);
    let api: Vec<String> = v["wheels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["wheel"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(api, first);
    assert!(v["total"].as_u64().unwrap() > 2000);
    // The next page continues the ranking.
    let (_, _, body) = get(s.addr, "/api/wheels?limit=10&offset=10", None);
    let page2: Vec<String> = json(&body)["wheels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["wheel"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(page2, first[10..20]);
    // A wheel: its passages and its estimate over time, as `vtrack wayside wheel` has them.
    let (code, _, body) = get(s.addr, &format!("/api/wheel/{}", first[0]), None);
    assert_eq!(code, 200);
    let w = json(&body);
    let d = scratch("serve-cli-wheel");
    ok(&vtrack(
        &[
            "wayside",
            "wheel",
            &first[0],
            "--db",
            fleet().join("fleet.sqlite").to_str().unwrap(),
            "--out",
            "w",
        ],
        &d,
    ));
    let passages = std::fs::read_to_string(d.join("w/passages.csv")).unwrap();
    assert_eq!(
        w["passages"].as_array().unwrap().len(),
        passages.lines().count() - 1
    );
    let estimate = std::fs::read_to_string(d.join("w/estimate.csv")).unwrap();
    assert_eq!(
        w["estimate"].as_array().unwrap().len(),
        estimate.lines().count() - 1
    );
    // The stations: S3 drifts (the synthetic fleet's drifting detector), with its dates.
    let (_, _, body) = get(s.addr, "/api/stations", None);
    let st = json(&body);
    let s3 = st["stations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["station"] == "S3")
        .unwrap()
        .clone();
    assert!(s3["drift_start"].is_string(), "{s3}");
    let (code, _, body) = get(s.addr, "/api/status", None);
    assert_eq!(code, 200);
    assert_eq!(json(&body)["passages"].as_u64().unwrap(), 24_312);
    // HEAD: the head without the body.
    let (code, head, body) = raw(
        s.addr,
        b"HEAD / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
    );
    assert_eq!(code, 200, "{head}");
    assert!(body.is_empty());
}

/// A store file's bytes and its WAL's, to tell that nothing was written.
fn store_bytes() -> (Vec<u8>, u64) {
    let db = fleet().join("fleet.sqlite");
    let wal = std::fs::metadata(format!("{}-wal", db.display())).map_or(0, |m| m.len());
    (std::fs::read(&db).unwrap(), wal)
}

#[test]
fn hostile_parameters_are_400_or_404_and_change_nothing() {
    let s = Server::start(&[]);
    let before = store_bytes();
    let hostile = [
        "%27%20OR%20%271%27%3D%271",
        "1%3B%20DROP%20TABLE%20wheels%3B--",
        "%22%29%3B%20DELETE%20FROM%20passages%3B--",
        "..%2F..%2Fetc%2Fpasswd",
        "%00",
        "%0d%0aSet-Cookie:%20x=1",
        "%zz",
        "-1",
        "1e999",
        "NaN",
    ];
    let params = [
        "order",
        "station",
        "vehicle",
        "rule",
        "min_p_flat",
        "limit",
        "offset",
    ];
    for p in params {
        for h in hostile {
            for path in ["/", "/api/wheels"] {
                let (code, head, body) = get(s.addr, &format!("{path}?{p}={h}"), None);
                // A name may be text that matches nothing (200 with no rows) only if it is
                // plain; every hostile value here has a character no name has, or is no
                // number in range.
                assert!(
                    code == 400
                        || (code == 200
                            && (h == "-1" || h == "1e999" || h == "NaN")
                            && (p == "station" || p == "vehicle")),
                    "{path}?{p}={h}: {code}\n{head}\n{body}"
                );
                if code == 400 && path.starts_with("/api") {
                    assert_eq!(json(&body)["parameter"], p, "{body}");
                }
            }
        }
    }
    // An unknown parameter, and one given twice, are named.
    let (code, _, body) = get(s.addr, "/api/wheels?limt=5", None);
    assert_eq!(
        (code, json(&body)["parameter"].as_str()),
        (400, Some("limt"))
    );
    let (code, _, _) = get(s.addr, "/api/wheels?limit=5&limit=6", None);
    assert_eq!(code, 400);
    // Wheel ids and paths: traversal and metacharacters find no wheel, no file.
    for target in [
        "/wheel/..%2F..%2Fetc%2Fpasswd",
        "/api/wheel/%27%20OR%20%271%27%3D%271",
        "/api/wheel/V00001:1:L%27%3B%20DROP%20TABLE%20passages%3B--",
        "/../../etc/passwd",
        "/static/../../etc/passwd",
        "/api/wheels/extra",
        "/wheel/",
        "/api/wheel/%zz",
        "/api/wheel/a%00b",
    ] {
        let (code, head, _) = get(s.addr, target, None);
        assert!(code == 404 || code == 400, "{target}: {head}");
    }
    let after = store_bytes();
    assert!(before == after, "the store changed");
    let store =
        vtrack_wayside::store::Store::open_read_only(&fleet().join("fleet.sqlite")).unwrap();
    assert_eq!(store.integrity().unwrap(), "ok");
    assert_eq!(store.status().unwrap().passages, 24_312);
}

#[test]
fn odd_requests_are_refused_and_the_server_stays_up() {
    let s = Server::start(&[]);
    let (code, head, _) = get(s.addr, &format!("/?station={}", "S".repeat(5000)), None);
    assert_eq!(code, 414, "{head}");
    let (code, head, _) = raw(
        s.addr,
        b"POST /api/wheels HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\nConnection: close\r\n\r\n{}",
    );
    assert_eq!(code, 405, "{head}");
    assert!(
        head.to_ascii_lowercase().contains("allow: get, head"),
        "{head}"
    );
    let (code, head, _) = raw(
        s.addr,
        b"GET / HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\nConnection: close\r\n\r\nhello",
    );
    assert_eq!(code, 413, "{head}");
    // A header flood (hyper refuses it) and garbage: the server answers the next request.
    let flood = format!(
        "GET / HTTP/1.1\r\nHost: x\r\nX-Big: {}\r\nConnection: close\r\n\r\n",
        "a".repeat(1 << 20)
    );
    let mut c = TcpStream::connect(s.addr).unwrap();
    c.set_write_timeout(Some(Duration::from_secs(5))).unwrap();
    let _ = c.write_all(flood.as_bytes());
    drop(c);
    let _ = raw(s.addr, b"\x16\x03\x01\x02\x00garbage\r\n\r\n");
    // A client that connects and says nothing, and one that stops mid-request, hold only
    // their own connections.
    let idle = TcpStream::connect(s.addr).unwrap();
    let mut half = TcpStream::connect(s.addr).unwrap();
    half.write_all(b"GET /api/wheels HTTP/1.1\r\nHo").unwrap();
    let t0 = Instant::now();
    let (code, _, _) = get(s.addr, "/api/status", None);
    assert_eq!(code, 200);
    assert!(t0.elapsed() < Duration::from_secs(5));
    drop((idle, half));
    let (code, _, _) = get(s.addr, "/no/such/page", None);
    assert_eq!(code, 404);
}

#[test]
fn off_loopback_a_token_is_required() {
    let d = scratch("serve-token");
    let db = fleet().join("fleet.sqlite");
    // No token: refused before anything binds, naming the address.
    let o = vtrack(
        &[
            "wayside",
            "serve",
            "--db",
            db.to_str().unwrap(),
            "--addr",
            "0.0.0.0:0",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("addr") && err.contains("token-file"), "{err}");
    // A short token: refused.
    std::fs::write(d.join("short"), "abc\n").unwrap();
    let o = vtrack(
        &[
            "wayside",
            "serve",
            "--db",
            db.to_str().unwrap(),
            "--addr",
            "0.0.0.0:0",
            "--token-file",
            "short",
        ],
        &d,
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // With a token (here on loopback, where one may be given too): 401 without it or with a
    // wrong one, 200 with it.
    let token = "s3cret-t0ken-of-vtrack-2026";
    std::fs::write(d.join("token"), format!("{token}\n")).unwrap();
    let s = Server::start(&["--token-file", d.join("token").to_str().unwrap()]);
    for (given, want) in [
        (None, 401),
        (Some("wrong-token-of-the-same-len"), 401),
        (Some("s3cret-t0ken-of-vtrack-202"), 401),
        (Some(""), 401),
        (Some(token), 200),
    ] {
        for target in ["/", "/api/wheels", "/api/status", "/stations"] {
            let (code, head, _) = get(s.addr, target, given);
            assert_eq!(code, want, "{target} with {given:?}: {head}");
            if want == 401 {
                assert!(head
                    .to_ascii_lowercase()
                    .contains("www-authenticate: bearer"));
            }
        }
    }
}

/// The DOM Chromium renders of `url`, and what it logged (console messages included).
fn dom(exe: &Path, profile: &Path, url: &str) -> (String, String) {
    let (out, err) = (profile.with_extension("out"), profile.with_extension("err"));
    let mut child = Command::new(exe)
        .args(CHROMIUM_FLAGS)
        .args(["--enable-logging=stderr", "--v=0", "--dump-dom"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(url)
        .stdout(Stdio::from(std::fs::File::create(&out).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&err).unwrap()))
        .spawn()
        .expect("chromium starts");
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            assert!(st.success(), "chromium failed");
            break;
        }
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    (
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(&err).unwrap_or_default(),
    )
}

/// The text between the first `start` and the next `end` after it.
fn between<'a>(s: &'a str, start: &str, end: &str) -> &'a str {
    let i = s.find(start).map_or(s.len(), |i| i + start.len());
    let j = s[i..].find(end).map_or(s.len(), |j| i + j);
    &s[i..j]
}

#[test]
fn the_dashboard_in_chromium() {
    let Some(exe) = browser() else {
        assert!(
            std::env::var("VTRACK_REQUIRE_BROWSER").as_deref() != Ok("1"),
            "VTRACK_REQUIRE_BROWSER=1 but no chromium found (set VTRACK_CHROMIUM)"
        );
        eprintln!("no chromium on PATH: the dashboard's browser test is skipped");
        return;
    };
    let s = Server::start(&[]);
    let d = scratch("serve-browser");
    let no_console_error = |log: &str, what: &str| {
        let said: Vec<&str> = log
            .lines()
            .filter(|l| l.contains("CONSOLE") || l.contains("Refused to"))
            .collect();
        assert!(said.is_empty(), "{what}: the console says {said:?}");
    };
    // The ranked page lists the CLI's first 20 wheels, in order.
    let (page, log) = dom(&exe, &d.join("p1"), &s.url("/"));
    no_console_error(&log, "the ranked page");
    let listed: Vec<String> = page
        .split("class=\"wheel\" href=\"/wheel/")
        .skip(1)
        .map(|x| between(x, ">", "<").to_string())
        .collect();
    assert!(listed.len() >= 20, "{} wheels on the page", listed.len());
    assert_eq!(listed[..20], cli_first(20)[..]);
    assert!(page.contains("id=\"status\"") && page.contains("24312 passages"));
    // The first wheel's link opens its page: its passages charted against time and speed,
    // its estimate over time, its passages listed.
    let href = between(&page, "class=\"wheel\" href=\"", "\"").to_string();
    let (wheel, log) = dom(&exe, &d.join("p2"), &s.url(&href));
    no_console_error(&log, "the wheel page");
    // One point per passage in each passages chart; three lines at least (median and the
    // interval's ends) in the estimate's.
    let passages = between(&wheel, "<table id=\"passages\">", "</table>")
        .matches("<tr")
        .count()
        - 1;
    assert!(passages >= 1);
    for (fig, least_points, least_lines) in [
        ("passages-time", passages, 0),
        ("passages-speed", passages, 0),
        ("estimate", 0, 3),
    ] {
        let f = between(&wheel, &format!("<figure id=\"{fig}\">"), "</figure>");
        assert!(
            f.contains("<svg")
                && f.matches("<circle").count() >= least_points
                && f.matches("<path").count() >= least_lines,
            "{fig} ({passages} passages): {f:.300}"
        );
    }
    assert!(wheel.contains(&format!("wheel {}", listed[0])));
    assert!(wheel.contains("id=\"passages\""));
    // The stations page flags the drifting detector.
    let (stations, log) = dom(&exe, &d.join("p3"), &s.url("/stations"));
    no_console_error(&log, "the stations page");
    let row = between(&stations, "<td class=\"l\">S3</td>", "</tr>");
    assert!(row.contains("DETECTOR DRIFT up"), "{row}");
    assert!(stations.contains("<figure id=\"cusum\">"));
}
