//! `vtrack wayside synth`: a labelled, synthetic set of detector records from full-model runs
//! (flat sizes, speeds, loads and impact positions drawn at random, crib zones on the track,
//! stated sensor noise), in the records schema. Every row says `synthetic = 1`.
//!
//! Each passage is one impact-mode case placed by the flat's geometry at a random bay
//! fraction; five crib zones (10–90 % of each bay, the bays around the impact) record it. The
//! peak is the largest zone reading times (1 + σ ε), ε standard normal (Box–Muller on a
//! SplitMix64 stream: reproducible by seed); `seen` says whether the impact's peak fell
//! inside a zone, `true_peak_kn` is the full model's contact-force peak.

use crate::detector::{cribs, Detector};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use vtrack_core::config::Config;
use vtrack_core::results::Record as Keep;
use vtrack_core::{simulate, RunOptions};
use vtrack_sweep::definition::{Definition, ImpactPosition};
use vtrack_sweep::plan::{AxisValue, CaseSpec, SplitMix};

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthSpec {
    pub passages: usize,
    pub seed: u64,
    pub speed_kmh: (f64, f64),
    pub flat_length_mm: (f64, f64),
    pub wheel_radius_m: (f64, f64),
    pub static_load_kn: (f64, f64),
    /// Relative sensor noise σ.
    pub noise: f64,
    pub time_step: f64,
    pub contact_points: usize,
}

impl Default for SynthSpec {
    fn default() -> Self {
        Self {
            passages: 500,
            seed: 1,
            speed_kmh: (20.0, 120.0),
            flat_length_mm: (20.0, 120.0),
            wheel_radius_m: (0.42, 0.625),
            static_load_kn: (50.0, 150.0),
            noise: 0.02,
            time_step: 1e-5,
            contact_points: 401,
        }
    }
}

/// Uniform draws and standard normals on the sweep's SplitMix64 stream.
struct Rng(SplitMix);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0.unit()
    }
    fn range(&mut self, r: (f64, f64)) -> f64 {
        r.0 + (r.1 - r.0) * self.next()
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.next().max(1e-300), self.next());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The records schema's header of a synthetic set.
pub const HEADER: &str = "station,train,axle,speed_kmh,peak_kn,static_kn,wheel_diameter_mm,flat_length_mm,flat_depth_mm,seen,impact_bay_fraction,true_peak_kn,synthetic";

/// Draws and runs the passages on `jobs` threads; returns the CSV text (header first, rows in
/// passage order). `progress(done, total)` is called after each passage; `stop` ends early.
pub fn generate(
    spec: &SynthSpec,
    base: &Config,
    jobs: usize,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<String, String> {
    let mut rng = Rng(SplitMix(spec.seed));
    let draws: Vec<[f64; 6]> = (0..spec.passages)
        .map(|_| {
            [
                rng.range(spec.speed_kmh),
                rng.range(spec.flat_length_mm),
                rng.range(spec.wheel_radius_m),
                rng.range(spec.static_load_kn),
                rng.next(),
                rng.normal(),
            ]
        })
        .collect();
    let def = Definition {
        impact_position: ImpactPosition::Flat,
        ..Definition::from_toml("mode = \"impact\"", "synth")?
    };
    // One slot per passage, filled by whichever worker ran it.
    type Slot = Option<Result<String, String>>;
    let rows: Arc<Mutex<Vec<Slot>>> = Arc::new(Mutex::new(vec![None; draws.len()]));
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    std::thread::scope(|sc| {
        for _ in 0..jobs.max(1) {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= draws.len() || stop.load(Ordering::SeqCst) {
                    break;
                }
                let row = passage(i, &draws[i], spec, base, &def);
                rows.lock().expect("no panic holds it")[i] = Some(row);
                progress(done.fetch_add(1, Ordering::SeqCst) + 1, draws.len());
            });
        }
    });
    if stop.load(Ordering::SeqCst) {
        return Err("stopped before the end: nothing written".into());
    }
    let mut out = String::from(HEADER);
    out.push('\n');
    for r in rows.lock().expect("threads ended").drain(..) {
        out.push_str(&r.expect("every passage ran")?);
    }
    Ok(out)
}

fn passage(
    i: usize,
    d: &[f64; 6],
    spec: &SynthSpec,
    base: &Config,
    def: &Definition,
) -> Result<String, String> {
    let [v, l, r, p, frac, eps] = *d;
    let mut cfg = base.clone();
    cfg.simulation.time_step = spec.time_step;
    cfg.contact.points = spec.contact_points;
    cfg.wheel.nominal_radius = r;
    let num = |k: &str, x: f64| (k.to_string(), AxisValue::Num(x));
    let case_spec = CaseSpec {
        index: i,
        values: vec![
            num("vehicle.speed_kmh", v),
            num("flat.length_mm", l),
            num("vehicle.static_wheel_load_kn", p),
            num("impact_bay_fraction", frac),
        ],
    };
    let case = vtrack_sweep::case::prepare(&cfg, def, &case_spec)
        .map_err(|e| format!("passage {i}: {e}"))?;
    let place = case.placement.expect("impact mode places the flat");
    let a = case.config.config().track.sleeper_spacing;
    let mut det = Detector::new(cribs(place.sleeper_x - 2.0 * a, a, 5, 0.1));
    let opts = RunOptions {
        stop: None,
        record: Keep::Summary,
        label: None,
    };
    let res = simulate(&case.config, &opts, &mut det).map_err(|e| format!("passage {i}: {e}"))?;
    let big = res.summary.largest_impact();
    let seen = big.is_some_and(|b| {
        det.zones.iter().any(|z| match *z {
            crate::detector::Zone::Shear { x0, x1 } => b.x_m >= x0 && b.x_m <= x1,
            crate::detector::Zone::Sleeper { .. } => false,
        })
    });
    let reading = det.peak().map_or(0.0, |x| x.peak);
    let depth = vtrack_impact::chord_depth(l * 1e-3, r);
    let mut row = String::new();
    let _ = writeln!(
        row,
        "SYNTH,synthetic-{i},1,{v:.3},{:.4},{p:.3},{:.2},{l:.3},{:.4},{},{frac:.4},{:.4},1",
        reading * (1.0 + spec.noise * eps) * 1e-3,
        2e3 * r,
        depth * 1e3,
        u8::from(seen),
        res.summary.peak_contact_force_n * 1e-3
    );
    Ok(row)
}
