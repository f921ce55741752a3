//! Running a sweep: every case prepared and validated first, then run on worker threads, each
//! finished case committed atomically as `cases/INDEX-ID.json` the moment it ends. A sweep
//! started again with the same definition skips the cases already committed (whatever killed
//! it, SIGKILL included), so no finished case is ever computed twice; a case that fails is
//! committed with its error and the sweep goes on. The table is assembled from the committed
//! cases, in plan order.

use crate::case::{self, Case};
use crate::definition::{Definition, ImpactPosition, Keep, Mode};
use crate::plan::{self, CaseSpec};
use crate::record::{outputs, Recorder};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use vtrack_core::{simulate_lockstep, Config, Record, RunOptions};
use vtrack_io::run_dir;

pub use crate::row::{Input, Row};

/// A sweep ready to run: its definition, base case and every case prepared.
pub struct Sweep {
    pub definition: Definition,
    pub base: Config,
    pub cases: Vec<Result<Case, (CaseSpec, String)>>,
}

impl Sweep {
    /// Expands and prepares every case (an invalid one is kept with its error).
    pub fn new(definition: Definition, base: Config) -> Result<Sweep, String> {
        if definition.axes.is_empty() {
            return Err("the sweep has no [[axis]]".into());
        }
        let specs = plan::expand(&definition)?;
        let cases = specs
            .into_iter()
            .map(|s| case::prepare(&base, &definition, &s).map_err(|e| (s, e)))
            .collect();
        Ok(Sweep {
            definition,
            base,
            cases,
        })
    }

    /// Loads the base case the definition names (`preset`, or `config` relative to
    /// `base_dir`, with its `set` overrides) and prepares every case.
    pub fn load(definition: Definition, base_dir: &Path) -> Result<Sweep, vtrack_io::Error> {
        let path;
        let source = match (&definition.config, &definition.preset) {
            (Some(_), Some(_)) => {
                return Err(vtrack_io::Error::Usage(
                    "the sweep names both preset and config: give one".into(),
                ))
            }
            (Some(c), None) => {
                path = base_dir.join(c);
                vtrack_io::Source::File(&path)
            }
            (None, p) => vtrack_io::Source::Preset(p.as_deref().unwrap_or("zygiene2015")),
        };
        let base = vtrack_io::load(source, &definition.set)?
            .config
            .into_config();
        Sweep::new(definition, base).map_err(vtrack_io::Error::Usage)
    }

    /// The cases that are invalid, as "case N (key = value, ...): error".
    pub fn invalid(&self) -> Vec<String> {
        self.cases
            .iter()
            .filter_map(|c| c.as_ref().err())
            .map(|(s, e)| format!("case {} ({}): {e}", s.index, describe(s)))
            .collect()
    }
}

fn describe(s: &CaseSpec) -> String {
    s.values
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// How a sweep is run.
#[derive(Clone, Debug)]
pub struct Options {
    pub jobs: usize,
    /// Run only the K-th (1-based) of N disjoint parts: the cases with index ≡ K−1 mod N.
    pub shard: Option<(usize, usize)>,
    /// Run only these case indices (a batch of a distributed sweep).
    pub indices: Option<Vec<usize>>,
    /// Assemble cases.csv and cases.parquet at the end (off for the batches of a distributed
    /// sweep, whose tables are assembled once when all batches are in).
    pub write_tables: bool,
    /// Raised to stop after the running cases.
    pub stop: Arc<AtomicBool>,
    /// Cases a worker runs together in lockstep (`vtrack_core::simulate_lockstep`): those
    /// on one track and time step share each step's banded sweep, with the same results as
    /// one at a time. 1 runs them one at a time.
    pub lockstep: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            jobs: 1,
            shard: None,
            indices: None,
            write_tables: true,
            stop: Arc::new(AtomicBool::new(false)),
            lockstep: vtrack_core::lockstep::LANES,
        }
    }
}

/// Where a running sweep stands, for a progress bar.
#[derive(Clone, Copy, Debug, Default)]
pub struct Status {
    pub total: usize,
    /// Committed before this run started (resumed).
    pub resumed: usize,
    pub done: usize,
    pub failed: usize,
    pub elapsed: Duration,
}

/// What a finished (or stopped) sweep did.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub status: Status,
    pub stopped: bool,
    /// Files in `cases/` that are not committed cases (they ran again).
    pub warnings: Vec<String>,
}

const CASES: &str = "cases";

/// Time step and contact points of the pilot run that places an impact-mode case's peak: the
/// peak's offset from the flat's geometric placement is a few millimetres coarser there.
const PILOT_TIME_STEP: f64 = 2e-5;
const PILOT_POINTS: usize = 201;

fn case_file(index: usize, id: &str) -> String {
    format!("{index:06}-{id}.json")
}

/// The file that says which part of a sweep a folder holds (`K/N`; `1/N` … `N/N` for shards,
/// `1/1` for a whole sweep).
pub const SHARD_FILE: &str = "shard";

/// The cases committed in a folder, by id, and what in `cases/` is not a committed case.
#[derive(Clone, Debug, Default)]
pub struct Committed {
    pub rows: HashMap<String, Row>,
    /// One line per file that is not a readable row (damaged, foreign, misnamed): such a
    /// case counts as not committed and runs again.
    pub warnings: Vec<String>,
}

/// Reads every committed case of `dir` (`cases/INDEX-ID.json`): a file that cannot be read
/// or parsed, or whose row's id is not the one in its name, is not committed (a warning).
pub fn read_committed(dir: &Path) -> Committed {
    let mut out = Committed::default();
    let Ok(rd) = std::fs::read_dir(dir.join(CASES)) else {
        return out;
    };
    let mut files: Vec<PathBuf> = rd
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    for p in files {
        let name_id = p
            .file_stem()
            .and_then(|s| s.to_str())
            .and_then(|s| s.split_once('-'))
            .map(|(_, id)| id.to_string());
        let row = std::fs::read_to_string(&p)
            .map_err(|e| e.to_string())
            .and_then(|t| serde_json::from_str::<Row>(&t).map_err(|e| e.to_string()));
        match (row, name_id) {
            (Ok(r), Some(id)) if r.id == id => {
                out.rows.entry(r.id.clone()).or_insert(r);
            }
            (Ok(r), _) => out.warnings.push(format!(
                "{}: holds case {}, not the one its name says; run again",
                p.display(),
                r.id
            )),
            (Err(e), _) => out.warnings.push(format!(
                "{}: not a committed case ({e}); run again",
                p.display()
            )),
        }
    }
    out
}

/// The ids of the cases committed in `dir` (readable rows only).
pub fn committed(dir: &Path) -> HashSet<String> {
    read_committed(dir).rows.into_keys().collect()
}

/// The id of planned case `i`.
fn id_of(sweep: &Sweep, i: usize) -> String {
    match &sweep.cases[i] {
        Ok(c) => c.id.clone(),
        Err((s, _)) => invalid_id(s),
    }
}

/// Runs the sweep into `dir` (created), calling `progress` about five times a second.
pub fn run(
    sweep: &Sweep,
    dir: &Path,
    options: &Options,
    progress: &(dyn Fn(&Status) + Sync),
) -> Result<Outcome, String> {
    let cases_dir = dir.join(CASES);
    std::fs::create_dir_all(&cases_dir)
        .map_err(|e| format!("cannot create {}: {e}", cases_dir.display()))?;
    run_dir::write_atomic(dir, "sweep.toml", sweep.definition.to_toml().as_bytes())
        .map_err(|e| e.to_string())?;
    let shard_text = options
        .shard
        .map_or("1/1".to_string(), |(k, n)| format!("{k}/{n}"));
    run_dir::write_atomic(dir, SHARD_FILE, format!("{shard_text}\n").as_bytes())
        .map_err(|e| e.to_string())?;
    let com = read_committed(dir);
    let in_shard = |i: usize| {
        options.shard.is_none_or(|(k, n)| i % n == k - 1)
            && options.indices.as_ref().is_none_or(|ix| ix.contains(&i))
    };
    let mut todo = Vec::new();
    let mut status = Status::default();
    // A configuration planned twice (a repeated value, an axis the mode overrides) runs once;
    // its twins take its row, each under its own index.
    let mut scheduled = HashSet::new();
    let mut twins = 0;
    for i in 0..sweep.cases.len() {
        if !in_shard(i) {
            continue;
        }
        status.total += 1;
        let id = id_of(sweep, i);
        if com.rows.contains_key(&id) {
            status.resumed += 1;
        } else if scheduled.insert(id) {
            todo.push(i);
        } else {
            twins += 1;
        }
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let failed = AtomicUsize::new(0);
    let first_error: Mutex<Option<String>> = Mutex::new(None);
    let t0 = Instant::now();
    // Batches of `lockstep` cases in plan order (neighbours in the plan usually share the
    // track and time step, so their runs share each step's sweep).
    let per_batch = options.lockstep.max(1);
    let batches = todo.len().div_ceil(per_batch);
    let jobs = options.jobs.max(1).min(batches.max(1));
    let workers_left = AtomicUsize::new(jobs);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    if options.stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= batches {
                        break;
                    }
                    let batch = &todo[k * per_batch..((k + 1) * per_batch).min(todo.len())];
                    let mut commit = |row: Row| {
                        if row.status != "ok" {
                            failed.fetch_add(1, Ordering::Relaxed);
                        }
                        let name = case_file(row.index, &row.id);
                        let text = serde_json::to_string_pretty(&row).unwrap_or_default();
                        if let Err(e) = run_dir::write_atomic(&cases_dir, &name, text.as_bytes()) {
                            let mut fe = first_error.lock().unwrap_or_else(|p| p.into_inner());
                            fe.get_or_insert(e.to_string());
                            options.stop.store(true, Ordering::Relaxed);
                            return false;
                        }
                        done.fetch_add(1, Ordering::Relaxed);
                        true
                    };
                    run_batch(sweep, batch, dir, &options.stop, &mut commit);
                }
                workers_left.fetch_sub(1, Ordering::Relaxed);
            });
        }
        loop {
            let mut s = status;
            s.done = done.load(Ordering::Relaxed);
            s.failed = failed.load(Ordering::Relaxed);
            s.elapsed = t0.elapsed();
            progress(&s);
            if workers_left.load(Ordering::Relaxed) == 0 {
                break;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    });
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    status.done = done.load(Ordering::Relaxed);
    status.failed = failed.load(Ordering::Relaxed);
    status.elapsed = t0.elapsed();
    let stopped = status.done < todo.len();
    if !stopped {
        status.done += twins;
    }
    if options.write_tables {
        write_tables(sweep, dir)?;
    }
    Ok(Outcome {
        status,
        stopped,
        warnings: com.warnings,
    })
}

/// The id of an invalid case (no configuration to hash): its values.
fn invalid_id(s: &CaseSpec) -> String {
    let text = format!("invalid {}", describe(s));
    format!("{:016x}", case::fnv1a(text.as_bytes()))
}

/// The first impact of the leading wheel's first flat: the one an impact-mode case places.
fn first_impact(s: &vtrack_core::results::Summary) -> Option<&vtrack_core::results::Impact> {
    s.impacts
        .iter()
        .filter(|i| i.wheel == 0 && i.defect == 0)
        .min_by(|a, b| a.time_s.total_cmp(&b.time_s))
}

/// Which run a case needs next.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// The coarse pilot that places the peak (impact mode, `impact_position = "peak"`).
    Pilot,
    /// The case's own run (repeated, shifted, while the peak misses its place).
    Main,
}

/// A case of a batch, as the runs it needs one after another — a pilot, its own run, the
/// corrections of the peak's placement — so that the cases of a batch make each of their
/// runs together, in lockstep (`vtrack_core::simulate_lockstep`).
struct CaseRuns<'s> {
    sweep: &'s Sweep,
    /// The prepared case (None for an invalid one, whose row is ready at once).
    case: Option<&'s Case>,
    /// The case as it runs now (its start shifted by the placement).
    current: Option<Case>,
    stage: Stage,
    runs: usize,
    row: Option<Row>,
    t0: Instant,
}

impl<'s> CaseRuns<'s> {
    fn new(sweep: &'s Sweep, i: usize) -> Self {
        let d = &sweep.definition;
        let mut c = CaseRuns {
            sweep,
            case: None,
            current: None,
            stage: Stage::Main,
            runs: 0,
            row: None,
            t0: Instant::now(),
        };
        match &sweep.cases[i] {
            Ok(case) => {
                c.case = Some(case);
                c.current = Some(case.clone());
                if let (Mode::Impact, ImpactPosition::Peak, Some(_)) =
                    (d.mode, d.impact_position, case.placement)
                {
                    c.stage = Stage::Pilot;
                }
            }
            Err((s, e)) => {
                c.row = Some(Row {
                    index: s.index,
                    id: invalid_id(s),
                    status: "invalid".into(),
                    error: e.clone(),
                    inputs: inputs(s),
                    outputs: BTreeMap::new(),
                })
            }
        }
        c
    }

    /// The configuration and options of the run this case needs next (None once its row is
    /// made).
    fn next_run(&mut self) -> Option<(vtrack_core::Valid, RunOptions)> {
        if self.row.is_some() {
            return None;
        }
        let current = self.current.as_ref()?;
        if self.stage == Stage::Pilot {
            // Placing the peak: a coarse pilot run measures where the peak lands relative to
            // the flat's geometric placement, and the case is shifted by that offset before
            // its own run (`take` corrects once more if it still misses by 1 % of a bay).
            let mut pilot = current.config.config().clone();
            pilot.simulation.time_step = pilot.simulation.time_step.max(PILOT_TIME_STEP);
            pilot.contact.points = pilot.contact.points.min(PILOT_POINTS);
            match pilot.validate() {
                Ok(v) => {
                    let options = RunOptions {
                        record: Record::Summary,
                        ..RunOptions::default()
                    };
                    return Some((v, options));
                }
                Err(_) => self.stage = Stage::Main,
            }
        }
        let keep_all = self.sweep.definition.keep == Keep::All;
        let options = RunOptions {
            record: if keep_all {
                Record::Full
            } else {
                Record::Summary
            },
            label: Some(format!("sweep case {}", current.spec.index)),
            ..RunOptions::default()
        };
        Some((current.config.clone(), options))
    }

    /// Takes the outcome of the run `next_run` asked for; makes the row when the case is
    /// done.
    fn take(
        &mut self,
        outcome: Result<vtrack_core::RunResults, vtrack_core::RunError>,
        rec: Recorder,
        dir: &Path,
    ) {
        self.runs += 1;
        let d = &self.sweep.definition;
        let (Some(case), Some(current)) = (self.case, self.current.as_mut()) else {
            return;
        };
        let shift_start = |current: &mut Case, off: f64| {
            let mut cfg = current.config.config().clone();
            let x0 = cfg.vehicle.start_position.unwrap_or(0.0);
            cfg.vehicle.start_position = Some(x0 - off);
            cfg.validate().map(|v| current.config = v)
        };
        if self.stage == Stage::Pilot {
            self.stage = Stage::Main;
            let placed = current.placement;
            if let (Some(p), Some(big)) = (
                placed,
                outcome.as_ref().ok().and_then(|r| first_impact(&r.summary)),
            ) {
                // An invalid shifted case keeps its geometric placement.
                let _ = shift_start(current, big.x_m - p.target_x);
            }
            return;
        }
        let r = match outcome {
            Ok(r) => r,
            Err(e) => return self.fail(e.to_string()),
        };
        // Place the peak: shift the run by the measured offset of the largest impact.
        let shift = match (
            d.mode,
            d.impact_position,
            current.placement,
            first_impact(&r.summary),
        ) {
            (Mode::Impact, ImpactPosition::Peak, Some(p), Some(big)) if self.runs < 4 => {
                let a = current.config.track.sleeper_spacing;
                let off = big.x_m - p.target_x;
                (off.abs() > 0.01 * a).then_some(off)
            }
            _ => None,
        };
        if let Some(off) = shift {
            if let Err(e) = shift_start(current, off) {
                self.fail(e.to_string());
            }
            return;
        }
        if d.keep == Keep::All {
            let folder = dir.join(CASES).join(&case.id);
            let toml = vtrack_io::load::commented_toml(&current.config, "sweep case");
            let _ = run_dir::begin(&folder).and_then(|_| {
                run_dir::write_results(&folder, &r, &toml, run_dir::TableFormat::Csv)
            });
        }
        self.row = Some(Row {
            index: case.spec.index,
            id: case.id.clone(),
            status: "ok".into(),
            error: String::new(),
            inputs: inputs(&case.spec),
            outputs: outputs(
                current,
                &r,
                &rec,
                self.runs,
                self.t0.elapsed().as_secs_f64(),
            ),
        });
    }

    fn fail(&mut self, error: String) {
        if let Some(case) = self.case {
            self.row = Some(Row {
                index: case.spec.index,
                id: case.id.clone(),
                status: "failed".into(),
                error,
                inputs: inputs(&case.spec),
                outputs: BTreeMap::new(),
            });
        }
    }
}

fn inputs(s: &CaseSpec) -> Vec<(String, Input)> {
    s.values
        .iter()
        .map(|(k, v)| (k.clone(), v.into()))
        .collect()
}

/// Runs the cases `batch` of the sweep (placing their peaks when asked), each round of their
/// runs in lockstep, handing each finished row to `commit` as soon as its case is done.
/// Returns early (the unfinished cases uncommitted) when `stop` is raised or `commit`
/// returns false.
pub fn run_batch(
    sweep: &Sweep,
    batch: &[usize],
    dir: &Path,
    stop: &AtomicBool,
    commit: &mut dyn FnMut(Row) -> bool,
) {
    let mut cases: Vec<CaseRuns> = batch.iter().map(|&i| CaseRuns::new(sweep, i)).collect();
    loop {
        for c in &mut cases {
            if let Some(row) = c.row.take() {
                c.current = None;
                if !commit(row) {
                    return;
                }
            }
        }
        if stop.load(Ordering::Relaxed) {
            return;
        }
        let wanted: Vec<(usize, vtrack_core::Valid, RunOptions)> = cases
            .iter_mut()
            .enumerate()
            .filter_map(|(k, c)| c.next_run().map(|(v, o)| (k, v, o)))
            .collect();
        if wanted.is_empty() {
            return;
        }
        let mut recorders: Vec<Recorder> = wanted.iter().map(|_| Recorder::default()).collect();
        let outcomes = {
            let runs: Vec<(&vtrack_core::Valid, &RunOptions)> =
                wanted.iter().map(|(_, v, o)| (v, o)).collect();
            let mut observers: Vec<&mut dyn vtrack_core::Observer> = recorders
                .iter_mut()
                .map(|r| r as &mut dyn vtrack_core::Observer)
                .collect();
            simulate_lockstep(&runs, &mut observers)
        };
        for (((k, _, _), outcome), rec) in wanted.iter().zip(outcomes).zip(recorders) {
            cases[*k].take(outcome, rec, dir);
        }
    }
}

/// The committed rows of `dir` for this sweep's plan: one per planned case that is
/// committed, in plan order, under the plan's index and with the plan's inputs (a row
/// committed under another index, or shared by two planned cases of one configuration, is
/// renumbered).
pub fn rows(sweep: &Sweep, dir: &Path) -> Result<Vec<Row>, String> {
    Ok(plan_rows(sweep, &read_committed(dir).rows))
}

/// The rows of the plan found in `found`, by id, renumbered.
fn plan_rows(sweep: &Sweep, found: &HashMap<String, Row>) -> Vec<Row> {
    let mut out = Vec::new();
    for (i, c) in sweep.cases.iter().enumerate() {
        let spec = match c {
            Ok(c) => &c.spec,
            Err((s, _)) => s,
        };
        if let Some(r) = found.get(&id_of(sweep, i)) {
            let mut r = r.clone();
            r.index = i;
            r.inputs = inputs(spec);
            out.push(r);
        }
    }
    out
}

/// Writes `cases.csv` and `cases.parquet` from the committed rows.
pub fn write_tables(sweep: &Sweep, dir: &Path) -> Result<(), String> {
    let rows = rows(sweep, dir)?;
    let frame = crate::table::frame(&sweep.definition, &rows);
    run_dir::write_atomic(dir, "cases.csv", frame.to_csv().as_bytes())
        .map_err(|e| e.to_string())?;
    let meta = [
        ("vtrack.version", env!("CARGO_PKG_VERSION").to_string()),
        ("vtrack.sweep", sweep.definition.to_toml()),
    ];
    let pq = frame.to_parquet(&meta)?;
    run_dir::write_atomic(dir, "cases.parquet", &pq).map_err(|e| e.to_string())
}

/// What a merge found: planned cases, found, and the indices of those missing.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    pub planned: usize,
    pub found: usize,
    pub missing: Vec<usize>,
}

/// Joins the folders of a sharded sweep into `out`. Every part is read first (its shard
/// `K/N`, every committed case): parts of different shard counts, a shard given twice, a
/// damaged case file, or (unless `allow_missing`) a shard or case missing refuse the merge
/// before anything is written.
pub fn merge(
    sweep: &Sweep,
    parts: &[PathBuf],
    out: &Path,
    allow_missing: bool,
) -> Result<Merged, String> {
    let mut shards: Vec<(usize, usize)> = Vec::new();
    let mut found: HashMap<String, Row> = HashMap::new();
    for p in parts {
        let text = std::fs::read_to_string(p.join(SHARD_FILE)).unwrap_or_else(|_| "1/1".into());
        let shard = text
            .trim()
            .split_once('/')
            .and_then(|(k, n)| Some((k.parse::<usize>().ok()?, n.parse::<usize>().ok()?)))
            .filter(|&(k, n)| k >= 1 && k <= n)
            .ok_or_else(|| {
                format!(
                    "{}: '{}' is not a shard K/N",
                    p.join(SHARD_FILE).display(),
                    text.trim()
                )
            })?;
        if let Some((_, n)) = shards.first() {
            if *n != shard.1 {
                return Err(format!(
                    "{} holds shard {}/{}, the first part one of {n}: parts of different shardings do not merge",
                    p.display(),
                    shard.0,
                    shard.1
                ));
            }
        }
        if shards.contains(&shard) {
            return Err(format!(
                "{} holds shard {}/{} again: each shard once",
                p.display(),
                shard.0,
                shard.1
            ));
        }
        shards.push(shard);
        let com = read_committed(p);
        if let Some(w) = com.warnings.first() {
            return Err(format!("{w} (repair or rerun that part before merging)"));
        }
        found.extend(com.rows);
    }
    let n = shards.first().map_or(1, |s| s.1);
    let absent: Vec<usize> = (1..=n)
        .filter(|k| !shards.iter().any(|s| s.0 == *k))
        .collect();
    let rows = plan_rows(sweep, &found);
    let missing: Vec<usize> = (0..sweep.cases.len())
        .filter(|&i| !rows.iter().any(|r| r.index == i))
        .collect();
    if !allow_missing && (!absent.is_empty() || !missing.is_empty()) {
        let shards_text = if absent.is_empty() {
            String::new()
        } else {
            format!(
                "shard {} of {n} not given; ",
                absent
                    .iter()
                    .map(|k| k.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let list: Vec<String> = missing.iter().take(20).map(|i| i.to_string()).collect();
        return Err(format!(
            "{shards_text}{} of {} planned cases not found (cases {}{}); --allow-missing merges what there is",
            missing.len(),
            sweep.cases.len(),
            list.join(", "),
            if missing.len() > 20 { ", …" } else { "" }
        ));
    }
    let cases_dir = out.join(CASES);
    std::fs::create_dir_all(&cases_dir)
        .map_err(|e| format!("cannot create {}: {e}", cases_dir.display()))?;
    run_dir::write_atomic(out, "sweep.toml", sweep.definition.to_toml().as_bytes())
        .map_err(|e| e.to_string())?;
    run_dir::write_atomic(out, SHARD_FILE, b"1/1\n").map_err(|e| e.to_string())?;
    let mut written = HashSet::new();
    for row in &rows {
        if written.insert(row.id.clone()) {
            let text = serde_json::to_string_pretty(row).unwrap_or_default();
            run_dir::write_atomic(&cases_dir, &case_file(row.index, &row.id), text.as_bytes())
                .map_err(|e| e.to_string())?;
        }
    }
    write_tables(sweep, out)?;
    Ok(Merged {
        planned: sweep.cases.len(),
        found: rows.len(),
        missing,
    })
}
