//! What the binary's tests share: running `vtrack`, scratch folders, a short reference run.

#![allow(dead_code)] // each test file uses its own part

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn vtrack(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vtrack"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("vtrack runs")
}

/// Standard output of a run that must succeed.
pub fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// An empty folder of this test process, removed when the test passes (kept, and named on
/// standard error, when it fails, to be looked at).
pub fn scratch(name: &str) -> Scratch {
    remove_stale_scratch();
    let d = std::env::temp_dir().join(format!("vtrack-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

/// The file that marks a folder kept as a fixture for the rest of its process.
const FIXTURE_MARK: &str = ".vtrack-fixture";

/// Removes the fixtures (`Scratch::keep`) of test processes that have ended, once per process,
/// where `/proc` tells live processes; a failed test's folder stays until its reader removes it.
fn remove_stale_scratch() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if !Path::new("/proc/self").exists() {
            return;
        }
        let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
            return;
        };
        for e in entries.flatten() {
            let name = e.file_name();
            let Some(rest) = name.to_str().and_then(|n| n.strip_prefix("vtrack-test-")) else {
                continue;
            };
            let pid = rest.split('-').next().unwrap_or("");
            if !pid.is_empty()
                && pid.bytes().all(|b| b.is_ascii_digit())
                && !Path::new("/proc").join(pid).exists()
                && e.path().join(FIXTURE_MARK).exists()
            {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    });
}

/// A test's scratch folder: a path, removed on drop unless the test is failing.
pub struct Scratch(PathBuf);

impl Scratch {
    /// Keeps the folder for the rest of the process (a fixture shared by its tests); the next
    /// test process removes it.
    pub fn keep(self) -> PathBuf {
        let d = self.0.clone();
        std::fs::write(d.join(FIXTURE_MARK), b"").unwrap();
        std::mem::forget(self);
        d
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept the failing test's folder {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// 0.06 s of the reference case at Δt = 1e-5 s and NP = 201 into `d/out`: the wheel reaches the
/// flat at 0.055 s, so the run has an impact, a contact loss and a non-trivial spectrum.
pub fn short_run(d: &Path, out: &str, extra: &[&str]) {
    let mut args = vec![
        "run",
        "--preset",
        "zygiene2015",
        "--out",
        out,
        "-q",
        "--set",
        "simulation.duration=0.06",
        "--set",
        "simulation.time_step=1e-5",
        "--set",
        "contact.points=201",
    ];
    args.extend_from_slice(extra);
    ok(&vtrack(&args, d));
}

/// Headless Chromium: `$VTRACK_CHROMIUM`, or the first of chromium / chromium-browser /
/// google-chrome on PATH.
pub fn browser() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("VTRACK_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|n| std::env::split_paths(&path).map(move |d| d.join(n)))
        .find(|p| p.is_file())
}

/// Headless Chromium's flags for this machine's closed network (no background connections)
/// and containers (a small /dev/shm crashes it on large pages).
pub const CHROMIUM_FLAGS: [&str; 9] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
];
