//! Cost of a step against the run's length with the travelling window (issue 26): a round
//! wheel at 100 km/h on FRA class 4 (preset `random-track`, Δt = 1e-5 s, NP 401) over tracks
//! of 100 m, 1 km and 10 km in the default window (40 dB round-trip decay), each for
//! `VTRACK_WINDOW_STEPS` steps (default 50 000: 14 m of travel, about 25 window moves),
//! five rounds interleaved over the rows, the median reported.
//! Reports the set-up (profile generation, model, static state), µs per step and the step in
//! units of the fixed yardstick solve timed beside it, and the spread of the per-step cost
//! over the lengths (flat within 10 % is the criterion; peak memory against the
//! length is measured on `vtrack run`, see the README). Last, the random-track step against the reference
//! case's step on the same track and DOFs (item 4).
//!
//! `cargo bench -p vtrack-core --bench window`

mod common;

use common::{step_against_yardstick, Yardstick};
use std::time::Instant;
use vtrack_core::config::{Config, TrackWindow};
use vtrack_core::results::{Record, ResultsCollector};
use vtrack_core::{presets, Simulation};

/// Interleaved rounds of the length rows (the median is reported).
const ROUNDS: usize = 5;

struct Row {
    label: String,
    dofs: usize,
    setup_s: f64,
    us: f64,
    ratio: f64,
    shifts: usize,
    newton: f64,
    refactorisations: usize,
}

fn measure(label: &str, mut cfg: Config, steps: usize, yard: &mut Yardstick) -> Row {
    cfg.simulation.duration = steps as f64 * cfg.simulation.time_step;
    let valid = cfg.validate().unwrap_or_else(|e| panic!("{label}: {e}"));
    let t0 = Instant::now();
    let mut sim = Simulation::new(&valid).expect("static equilibrium");
    let setup_s = t0.elapsed().as_secs_f64();
    let mut res = ResultsCollector::with_record(&valid, &sim.model, None, Record::Summary);
    let st = step_against_yardstick(&mut sim, steps, 2000, &mut res, yard);
    let out = res.finish(sim.stats(), st.seconds, true);
    std::hint::black_box(&out);
    Row {
        label: label.into(),
        dofs: sim.model.n,
        setup_s,
        us: st.seconds / steps as f64 * 1e6,
        ratio: st.ratio,
        shifts: sim.stats().window_shifts,
        newton: sim.stats().newton_iterations as f64 / steps as f64,
        refactorisations: sim.stats().refactorisations,
    }
}

fn track(cfg: &mut Config, length_m: f64) {
    cfg.track.bays = (length_m / cfg.track.sleeper_spacing).round() as usize;
    cfg.track.window = Some(TrackWindow::default());
    cfg.simulation.time_step = 1e-5;
    cfg.contact.points = 401;
}

/// Item 3: profile generation time and band RMS against the spectrum's integral.
fn profiles() {
    use vtrack_core::irregularity::{
        generate_fft, IrregularitySpectrum, SAMPLES_PER_SHORTEST_WAVE,
    };
    let iso = IrregularitySpectrum::Iso3095Limit;
    let fra = IrregularitySpectrum::Fra { class: 4 };
    for (label, spec, band, length) in [
        ("ISO 3095 limit, 183 m", iso, iso.default_band(), 183.0),
        ("FRA 4, 10 km", fra, (1.0, 50.0), 10_000.0),
        ("FRA 4, 100 km", fra, (1.0, 50.0), 100_000.0),
    ] {
        let h = band.0 / SAMPLES_PER_SHORTEST_WAVE;
        let t = Instant::now();
        let (z, _) = generate_fft(spec, band, length, h, 400, 1);
        let secs = t.elapsed().as_secs_f64();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let rms = (z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / z.len() as f64).sqrt();
        let target = spec.mean_square(band.0, band.1).sqrt();
        println!(
            "{label}: {} knots in {:.3} s; band RMS {:.4e} m, target {:.4e} m ({:+.2} %)",
            z.len(),
            secs,
            rms,
            target,
            (rms / target - 1.0) * 100.0
        );
    }
}

fn main() {
    profiles();
    let steps: usize = std::env::var("VTRACK_WINDOW_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(50_000);
    let mut yard = Yardstick::new();
    // Warm-up (caches, page faults, the CPU's clock), not reported.
    let mut warm = presets::random_track();
    track(&mut warm, 100.0);
    measure("warm-up", warm, steps / 4, &mut yard);
    // The same physics at every length: a round wheel on a smooth rail (the track is uniform,
    // so only the length differs); then FRA 4, whose profile under the wheel differs with the
    // length (another stretch of another realisation).
    // Five rounds over the six rows, interleaved so that the machine's drift falls on every
    // length alike; each row reports its median round (by yardstick units).
    let cases: Vec<(String, Config)> = [
        ("smooth", presets::zygiene2015_smooth as fn() -> Config),
        ("FRA 4", presets::random_track),
    ]
    .into_iter()
    .flat_map(|(name, preset)| {
        [("100 m", 100.0), ("1 km", 1000.0), ("10 km", 10_000.0)].map(move |(label, length)| {
            let mut c = preset();
            track(&mut c, length);
            (format!("{name}, {label}"), c)
        })
    })
    .collect();
    let mut rounds: Vec<Vec<Row>> = (0..cases.len()).map(|_| Vec::new()).collect();
    for _ in 0..ROUNDS {
        for (k, (label, c)) in cases.iter().enumerate() {
            rounds[k].push(measure(label, c.clone(), steps, &mut yard));
        }
    }
    let rows: Vec<Row> = rounds
        .into_iter()
        .map(|mut v| {
            v.sort_by(|a, b| a.ratio.total_cmp(&b.ratio));
            v.swap_remove(ROUNDS / 2)
        })
        .collect();
    println!(
        "travelling window, {steps} steps each, median of {ROUNDS} interleaved rounds (Δt 1e-5 s, NP 401, 100 km/h)"
    );
    println!(
        "{:<16} {:>6} {:>9} {:>9} {:>10} {:>7} {:>7} {:>7}",
        "run", "DOFs", "setup s", "µs/step", "yardstick", "shifts", "Newton", "refact."
    );
    for r in &rows {
        println!(
            "{:<16} {:>6} {:>9.3} {:>9.1} {:>10.2} {:>7} {:>7.3} {:>7}",
            r.label, r.dofs, r.setup_s, r.us, r.ratio, r.shifts, r.newton, r.refactorisations
        );
    }
    for group in rows.chunks(3) {
        let (lo, hi) = group.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
            (a.min(r.ratio), b.max(r.ratio))
        });
        println!(
            "{}: spread of the step (in yardstick units) over the lengths {:.1} %",
            group[0].label.split(',').next().unwrap(),
            (hi / lo - 1.0) * 100.0
        );
    }
    // Item 4 as the issue measured it: 40 bays, no window, NP 1001, Δt 1e-5 s: the
    // random-track step against the reference case's (the flat wheel on a smooth rail).
    let at40 = |mut c: Config| {
        c.simulation.time_step = 1e-5;
        c.contact.points = 1001;
        c
    };
    let rnd = measure(
        "random, 40 bays",
        at40(presets::random_track()),
        steps,
        &mut yard,
    );
    let flat = measure(
        "reference, 40 bays",
        at40(presets::zygiene2015()),
        steps,
        &mut yard,
    );
    println!(
        "40 bays, NP 1001: random-track {:.1} µs/step, reference {:.1} µs/step: ratio {:.2} ({} DOFs)",
        rnd.us,
        flat.us,
        rnd.ratio / flat.ratio,
        flat.dofs
    );
    println!(
        "1 km in the window: FRA 4 / smooth = {:.2}",
        rows[4].ratio / rows[1].ratio
    );
}
