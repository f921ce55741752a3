//! `report.html` (of a run and of a sweep) and `compare.html` in a real browser (headless Chromium): the pages load
//! without errors and without fetching anything, and every plot is laid out at full size and
//! actually painted.
//!
//! The browser is `$VTRACK_CHROMIUM` or the first of chromium / chromium-browser /
//! google-chrome on PATH. Without one the test says so and passes, unless
//! `VTRACK_REQUIRE_BROWSER=1` (set by `.ci/run`, which installs Debian's chromium).

mod common;

use common::{browser, scratch, short_run, CHROMIUM_FLAGS};
use resvg::tiny_skia::Pixmap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs headless Chromium with `extra` arguments on `page`; returns its standard output.
/// Killed after 120 s.
fn chromium(exe: &Path, profile: &Path, extra: &[String], page: &Path) -> String {
    let mut cmd = Command::new(exe);
    // The flags this machine's closed network needs (no background connections), a fresh
    // profile, and a fixed device scale so that CSS pixels are screenshot pixels.
    cmd.args(CHROMIUM_FLAGS)
        .args(["--hide-scrollbars", "--force-device-scale-factor=1"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()));
    // To files, not pipes: the DOM dump is larger than a pipe's buffer and Chromium would
    // block writing it while this loop waits for it to exit.
    let (out_path, err_path) = (profile.with_extension("out"), profile.with_extension("err"));
    cmd.stdout(Stdio::from(std::fs::File::create(&out_path).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&err_path).unwrap()));
    let mut child = cmd.spawn().expect("chromium starts");
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(
                status.success(),
                "chromium failed: {}",
                std::fs::read_to_string(&err_path).unwrap_or_default()
            );
            return String::from_utf8_lossy(&std::fs::read(&out_path).unwrap()).into_owned();
        }
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Checks run inside the page: errors of any kind, resources fetched, and for every
/// `<figure>` its SVG's size, visibility, well-formedness, curves and text.
const PROBE_HEAD: &str = r#"<script>
window.__vtrackErrors = [];
window.addEventListener('error', function (e) {
  window.__vtrackErrors.push(String(e.message || (e.target && e.target.outerHTML) || e.type));
}, true);
</script>"#;

const PROBE_TAIL: &str = r#"<script>
(function () {
  var figs = Array.prototype.slice.call(document.querySelectorAll('figure'));
  var out = {
    errors: window.__vtrackErrors,
    resources: performance.getEntriesByType('resource').length,
    width: document.documentElement.scrollWidth,
    height: document.documentElement.scrollHeight,
    figures: figs.map(function (f) {
      var svg = f.querySelector('svg');
      if (!svg) { return { id: f.id, svg: false }; }
      var r = svg.getBoundingClientRect();
      var cs = getComputedStyle(svg);
      var xml = new DOMParser().parseFromString(svg.outerHTML, 'image/svg+xml');
      var curves = Array.prototype.slice.call(svg.querySelectorAll('path'))
        .filter(function (p) { return p.getTotalLength() > 10; }).length;
      var texts = Array.prototype.slice.call(svg.querySelectorAll('text'))
        .filter(function (t) { var b = t.getBBox(); return b.width > 0 && b.height > 0; }).length;
      return {
        id: f.id, svg: true,
        x: r.left + window.scrollX, y: r.top + window.scrollY, w: r.width, h: r.height,
        visible: cs.display !== 'none' && cs.visibility === 'visible' && parseFloat(cs.opacity) > 0,
        well_formed: xml.getElementsByTagName('parsererror').length === 0,
        curves: curves, texts: texts
      };
    })
  };
  var pre = document.createElement('pre');
  pre.id = 'vtrack-probe';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
})();
</script>"#;

/// Browser window width, px: wider than the pages' 1000 px column and its margins.
const PAGE_WIDTH: u32 = 1200;

fn probe(exe: &Path, dir: &Path, page: &str, figures: usize) {
    let html = std::fs::read_to_string(dir.join(page)).unwrap();
    let probed = html
        .replacen("<head>", &format!("<head>{PROBE_HEAD}"), 1)
        .replacen("</body>", &format!("{PROBE_TAIL}</body>"), 1);
    let copy = dir.join(format!("probe-{page}"));
    std::fs::write(&copy, probed).unwrap();
    let profile = dir.join(format!("profile-{page}"));
    let dom = chromium(
        exe,
        &profile,
        &[
            "--dump-dom".into(),
            format!("--window-size={PAGE_WIDTH},900"),
            "--virtual-time-budget=5000".into(),
        ],
        &copy,
    );
    let start = dom.find("<pre id=\"vtrack-probe\">").unwrap_or_else(|| {
        panic!(
            "{page}: the probe did not run; DOM: {}",
            &dom[..dom.len().min(500)]
        )
    });
    let body = &dom[start + "<pre id=\"vtrack-probe\">".len()..];
    let json = body[..body.find("</pre>").unwrap()]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        v["errors"].as_array().unwrap().len(),
        0,
        "{page}: {}",
        v["errors"]
    );
    assert_eq!(v["resources"], 0, "{page} fetched something");
    let figs = v["figures"].as_array().unwrap();
    assert_eq!(figs.len(), figures, "{page}: figures");
    for f in figs {
        let id = f["id"].as_str().unwrap();
        assert_eq!(f["svg"], true, "{page} {id}: no SVG");
        assert_eq!(f["visible"], true, "{page} {id}: hidden");
        assert_eq!(
            f["well_formed"], true,
            "{page} {id}: SVG is not well-formed XML"
        );
        // The plots are 900 × 420 and the page 1000 px wide with 2em margins: full size.
        assert!(
            f["w"].as_f64().unwrap() >= 899.0 && f["h"].as_f64().unwrap() >= 419.0,
            "{page} {id}: laid out at {} × {}",
            f["w"],
            f["h"]
        );
        assert!(f["curves"].as_u64().unwrap() >= 1, "{page} {id}: no curve");
        // Title, two axis labels, ticks, legend.
        assert!(
            f["texts"].as_u64().unwrap() >= 8,
            "{page} {id}: {} texts",
            f["texts"]
        );
    }

    // Painted, not only laid out: a screenshot of the whole page has the curves' colours
    // inside every figure's box.
    let h = v["height"].as_f64().unwrap();
    assert!(
        v["width"].as_f64().unwrap() <= PAGE_WIDTH as f64,
        "{page}: wider than the window"
    );
    assert!(h < 30_000.0, "{page}: page height {h}");
    let shot = dir.join(format!("{page}.png"));
    chromium(
        exe,
        &profile,
        &[
            format!("--screenshot={}", shot.display()),
            // Same width as the probe's run, so the same layout.
            format!("--window-size={PAGE_WIDTH},{}", h.ceil() as u32),
            "--virtual-time-budget=5000".into(),
        ],
        &copy,
    );
    let png = Pixmap::decode_png(&std::fs::read(&shot).unwrap()).unwrap();
    for f in figs {
        let id = f["id"].as_str().unwrap();
        let (x0, y0) = (
            f["x"].as_f64().unwrap() as u32,
            f["y"].as_f64().unwrap() as u32,
        );
        let (fw, fh) = (
            f["w"].as_f64().unwrap() as u32,
            f["h"].as_f64().unwrap() as u32,
        );
        assert!(
            x0 + fw <= png.width() && y0 + fh <= png.height(),
            "{page} {id}: off the screenshot"
        );
        let (mut ink, mut blue) = (0usize, 0usize);
        for y in y0..y0 + fh {
            for x in x0..x0 + fw {
                let p = png.pixel(x, y).unwrap();
                let (r, g, b) = (p.red(), p.green(), p.blue());
                if r < 200 || g < 200 || b < 200 {
                    ink += 1;
                }
                // The first curve's colour, #1f77b4, give or take anti-aliasing. Its legend
                // swatch alone is ~40 such pixels, a drawn curve 490–1270 (measured).
                if (r as i32 - 0x1f).abs() < 40
                    && (g as i32 - 0x77).abs() < 40
                    && (b as i32 - 0xb4).abs() < 40
                {
                    blue += 1;
                }
            }
        }
        let area = (fw * fh) as usize;
        assert!(ink * 200 > area, "{page} {id}: {ink} dark pixels of {area}");
        assert!(
            blue > 200,
            "{page} {id}: the first curve is not painted ({blue} pixels)"
        );
    }
}

#[test]
fn report_and_comparison_pages_render_in_chromium() {
    let Some(exe) = browser() else {
        assert!(
            std::env::var("VTRACK_REQUIRE_BROWSER").map_or(true, |v| v != "1"),
            "VTRACK_REQUIRE_BROWSER=1 but no chromium found (set VTRACK_CHROMIUM)"
        );
        eprintln!("no Chromium on this machine: the browser test was skipped");
        return;
    };
    let d = scratch("pages");
    short_run(&d, "a", &[]);
    short_run(&d, "b", &["--set", "vehicle.static_wheel_load=80000"]);
    common::ok(&common::vtrack(&["compare", "a", "b", "--out", "cmp"], &d));
    probe(&exe, &d.join("a"), "report.html", 11);
    probe(&exe, &d.join("cmp"), "compare.html", 5);
    // The sweep report: the smoke preset's one dependency plot.
    common::ok(&common::vtrack(
        &["sweep", "--preset", "smoke", "--out", "sw"],
        &d,
    ));
    probe(&exe, &d.join("sw"), "report.html", 1);
    // The wayside comparison page: three plots.
    std::fs::write(
        d.join("rec.csv"),
        "speed_kmh,peak_kn,static_kn,flat_length_mm\n80,420,110,80\n90,260,100,60\n40,150,90,30\n110,230,95,50\n",
    )
    .unwrap();
    common::ok(&common::vtrack(
        &["wayside", "compare", "rec.csv", "--out", "wc"],
        &d,
    ));
    probe(&exe, &d.join("wc"), "report.html", 3);
}
