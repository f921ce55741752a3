//! The wheel store: a fleet's passages, workshop events and estimates in one SQLite file
//! (rusqlite with SQLite built in: nothing to install). Ingests are transactions — a killed
//! ingest leaves the store as it was — and idempotent: a passage is one wheel at one station
//! at one time, so the same file twice, or overlapping files, never adds a passage twice.
//! The file is in WAL mode, so a reader (the dashboard) sees a consistent store while an
//! ingest runs. The schema carries its version; an older store is migrated on open, a newer
//! one refused.

use crate::fleet::drift::{DriftAlarm, StationDay};
use crate::fleet::estimate::{RoundLevel, StationFactor, WheelEstimate};
use crate::fleet::history::{Event, EventKind, Passage};
use rusqlite::{params, Connection, OpenFlags, OptionalExtension};
use std::path::{Path, PathBuf};

/// The schema this build writes. 1: passages, events, ingests, the estimate's tables;
/// 2: an index per ranking order (a store of 1 gains them at its next `ingest`).
pub const SCHEMA_VERSION: i64 = 2;

/// A store's failure: the file and what went wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct StoreError {
    pub path: PathBuf,
    pub message: String,
}

impl std::fmt::Display for StoreError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for StoreError {}

/// An open store.
pub struct Store {
    conn: Connection,
    path: PathBuf,
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS passages (
    id INTEGER PRIMARY KEY,
    wheel TEXT NOT NULL,
    station TEXT NOT NULL,
    time REAL NOT NULL,
    speed REAL NOT NULL,
    peak REAL NOT NULL,
    static REAL NOT NULL,
    radius REAL NOT NULL,
    source INTEGER NOT NULL,
    line INTEGER NOT NULL,
    UNIQUE (wheel, station, time)
);
CREATE INDEX IF NOT EXISTS passages_by_wheel ON passages (wheel, time);
CREATE TABLE IF NOT EXISTS events (
    wheel TEXT NOT NULL,
    time REAL NOT NULL,
    kind TEXT NOT NULL,
    UNIQUE (wheel, time, kind)
);
CREATE TABLE IF NOT EXISTS ingests (
    id INTEGER PRIMARY KEY,
    file TEXT NOT NULL,
    at REAL NOT NULL,
    rows INTEGER NOT NULL,
    added INTEGER NOT NULL,
    repeated INTEGER NOT NULL,
    bad INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS wheels (
    wheel TEXT PRIMARY KEY,
    p_flat REAL NOT NULL,
    median_m REAL,
    lo_m REAL,
    hi_m REAL,
    p_cfr REAL NOT NULL,
    p_limit REAL NOT NULL,
    p_growing REAL NOT NULL,
    depth_m REAL,
    passages INTEGER NOT NULL,
    stations INTEGER NOT NULL,
    first_seen REAL NOT NULL,
    last_seen REAL NOT NULL,
    vehicle TEXT NOT NULL,
    alarms TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS wheels_by_vehicle ON wheels (vehicle);
CREATE INDEX IF NOT EXISTS passages_by_station ON passages (station, wheel);
CREATE INDEX IF NOT EXISTS wheels_by_p_cfr ON wheels (p_cfr DESC);
-- One index per ranking order, ending in the ties' order: a page reads its rows in order
-- and stops, instead of sorting the fleet (a dashboard asks often).
CREATE INDEX IF NOT EXISTS wheels_rank_p_cfr ON wheels (p_cfr DESC, median_m DESC, wheel);
CREATE INDEX IF NOT EXISTS wheels_rank_p_limit ON wheels (p_limit DESC, median_m DESC, wheel);
CREATE INDEX IF NOT EXISTS wheels_rank_p_flat ON wheels (p_flat DESC, median_m DESC, wheel);
CREATE INDEX IF NOT EXISTS wheels_rank_median ON wheels (median_m DESC, wheel);
CREATE INDEX IF NOT EXISTS wheels_rank_last_seen ON wheels (last_seen DESC, wheel);
CREATE TABLE IF NOT EXISTS station_factors (
    station TEXT PRIMARY KEY,
    factor REAL NOT NULL,
    lo REAL NOT NULL,
    hi REAL NOT NULL,
    tied INTEGER NOT NULL,
    round_offset REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS station_days (
    station TEXT NOT NULL,
    day REAL NOT NULL,
    shift REAL NOT NULL,
    se REAL NOT NULL,
    passages INTEGER NOT NULL,
    up REAL NOT NULL,
    down REAL NOT NULL,
    PRIMARY KEY (station, day)
);
CREATE TABLE IF NOT EXISTS drift_alarms (
    station TEXT PRIMARY KEY,
    start REAL NOT NULL,
    flagged REAL NOT NULL,
    shift REAL NOT NULL,
    direction TEXT NOT NULL
);
";

fn err(path: &Path, e: impl std::fmt::Display) -> StoreError {
    StoreError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// What an ingest did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ingested {
    pub rows: u64,
    /// Passages new to the store.
    pub added: u64,
    /// Passages the store already held (the same file again, overlapping files).
    pub repeated: u64,
}

/// A row to ingest: the passage, and the file line it came from.
pub type Row = (Passage, u64);

/// What an ingest of several files did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct IngestedAll {
    pub files: Vec<Ingested>,
    pub events_added: u64,
}

impl Store {
    /// Opens (creating, or migrating an older schema) the store at `path` for reading and
    /// writing. A store of a newer schema is refused.
    pub fn open(path: &Path) -> Result<Store, StoreError> {
        let conn = Connection::open(path).map_err(|e| err(path, e))?;
        conn.busy_timeout(std::time::Duration::from_secs(30))
            .map_err(|e| err(path, e))?;
        conn.pragma_update(None, "journal_mode", "WAL")
            .map_err(|e| err(path, format!("not a SQLite store ({e})")))?;
        conn.pragma_update(None, "synchronous", "NORMAL")
            .map_err(|e| err(path, e))?;
        let s = Store {
            conn,
            path: path.to_path_buf(),
        };
        s.migrate()?;
        Ok(s)
    }

    /// Opens an existing store read-only (a reader beside an ingest: WAL gives it the last
    /// committed state).
    pub fn open_read_only(path: &Path) -> Result<Store, StoreError> {
        if !path.exists() {
            return Err(err(
                path,
                "no such store (make one with vtrack wayside ingest)",
            ));
        }
        // Opened for writing but set to query only: a read-only connection could not remove the
        // WAL's side files when it closes, and would leave `-wal` and `-shm` beside the store.
        // Where the file itself is read-only, a read-only connection it is.
        let writable = std::fs::metadata(path)
            .map(|m| !m.permissions().readonly())
            .unwrap_or(false);
        let flags = if writable {
            OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX
        } else {
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX
        };
        let conn = Connection::open_with_flags(path, flags).map_err(|e| err(path, e))?;
        conn.busy_timeout(std::time::Duration::from_secs(30))
            .map_err(|e| err(path, e))?;
        conn.pragma_update(None, "query_only", true)
            .map_err(|e| err(path, format!("not a SQLite store ({e})")))?;
        let s = Store {
            conn,
            path: path.to_path_buf(),
        };
        let v = s.version()?;
        if v != SCHEMA_VERSION {
            return Err(err(
                path,
                format!("schema version {v}, this vtrack reads {SCHEMA_VERSION} (open it once with vtrack wayside ingest to migrate an older one)"),
            ));
        }
        Ok(s)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The store's schema version (0: an empty file).
    pub fn version(&self) -> Result<i64, StoreError> {
        let has_meta: bool = self
            .conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'",
                [],
                |r| r.get::<_, i64>(0),
            )
            .map_err(|e| err(&self.path, format!("not a vtrack store ({e})")))?
            > 0;
        if !has_meta {
            return Ok(0);
        }
        let v: Option<String> = self
            .conn
            .query_row(
                "SELECT value FROM meta WHERE key = 'schema_version'",
                [],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| err(&self.path, e))?;
        v.map_or(Ok(0), |v| {
            v.parse().map_err(|_| {
                err(
                    &self.path,
                    format!("schema_version = '{v}' is not a number"),
                )
            })
        })
    }

    fn migrate(&self) -> Result<(), StoreError> {
        let v = self.version()?;
        if v > SCHEMA_VERSION {
            return Err(err(
                &self.path,
                format!("schema version {v} is newer than this vtrack's {SCHEMA_VERSION}: use a newer vtrack"),
            ));
        }
        if v == SCHEMA_VERSION {
            return Ok(());
        }
        // From nothing (or a future older version) to this schema, in one transaction.
        self.conn
            .execute_batch(&format!(
                "BEGIN IMMEDIATE; {SCHEMA} INSERT OR REPLACE INTO meta VALUES ('schema_version', '{SCHEMA_VERSION}'); COMMIT;"
            ))
            .map_err(|e| err(&self.path, e))
    }

    /// Adds the passages of every file (and the events) in one transaction: all or nothing —
    /// a failure, or a kill at any point, leaves the store as it was. Events must name wheels
    /// the store knows (after these passages) and follow each other in time for each wheel;
    /// a bad event refuses the whole ingest, naming its line.
    pub fn ingest(
        &mut self,
        files: Vec<(String, Vec<Row>, u64)>,
        events: &[(Event, u64)],
    ) -> Result<IngestedAll, StoreError> {
        let path = self.path.clone();
        let tx = self.conn.transaction().map_err(|e| err(&path, e))?;
        let mut all = IngestedAll::default();
        for (file, rows, bad) in files {
            let mut out = Ingested::default();
            tx.execute(
                "INSERT INTO ingests (file, at, rows, added, repeated, bad) VALUES (?1, ?2, 0, 0, 0, ?3)",
                params![file, now(), bad as i64],
            )
            .map_err(|e| err(&path, e))?;
            let source = tx.last_insert_rowid();
            {
                let mut ins = tx
                    .prepare_cached(
                        "INSERT OR IGNORE INTO passages (wheel, station, time, speed, peak, static, radius, source, line) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
                    )
                    .map_err(|e| err(&path, e))?;
                for (p, line) in rows {
                    out.rows += 1;
                    let n = ins
                        .execute(params![
                            p.wheel,
                            p.station,
                            p.time,
                            p.speed,
                            p.peak,
                            p.static_force,
                            p.radius,
                            source,
                            line as i64
                        ])
                        .map_err(|e| err(&path, e))?;
                    if n == 1 {
                        out.added += 1;
                    } else {
                        out.repeated += 1;
                    }
                }
            }
            tx.execute(
                "UPDATE ingests SET rows = ?1, added = ?2, repeated = ?3 WHERE id = ?4",
                params![
                    out.rows as i64,
                    out.added as i64,
                    out.repeated as i64,
                    source
                ],
            )
            .map_err(|e| err(&path, e))?;
            all.files.push(out);
        }
        {
            let mut known = tx
                .prepare_cached("SELECT 1 FROM passages WHERE wheel = ?1 LIMIT 1")
                .map_err(|e| err(&path, e))?;
            let mut ins = tx
                .prepare_cached(
                    "INSERT OR IGNORE INTO events (wheel, time, kind) VALUES (?1, ?2, ?3)",
                )
                .map_err(|e| err(&path, e))?;
            let mut stored_last = tx
                .prepare_cached("SELECT max(time) FROM events WHERE wheel = ?1")
                .map_err(|e| err(&path, e))?;
            let mut last: std::collections::HashMap<&str, f64> = Default::default();
            for (e, line) in events {
                // The store's last event of the wheel (before this ingest's first of it).
                let before: Option<f64> = if last.contains_key(e.wheel.as_str()) {
                    None
                } else {
                    stored_last
                        .query_row(params![e.wheel], |r| r.get(0))
                        .map_err(|x| err(&path, x))?
                };
                if before.is_some_and(|t| e.time < t) {
                    return Err(err(
                        &path,
                        format!(
                            "events line {line}: wheel '{}' has an event before the last one the store holds for it (events in time order); nothing was ingested",
                            e.wheel
                        ),
                    ));
                }
                if !known.exists(params![e.wheel]).map_err(|x| err(&path, x))? {
                    return Err(err(
                        &path,
                        format!("events line {line}: wheel '{}' has no passage in the store; nothing was ingested", e.wheel),
                    ));
                }
                if let Some(t) = last.get(e.wheel.as_str()) {
                    if e.time < *t {
                        return Err(err(
                            &path,
                            format!("events line {line}: wheel '{}' has an event before its previous one (events in time order); nothing was ingested", e.wheel),
                        ));
                    }
                }
                last.insert(&e.wheel, e.time);
                all.events_added += ins
                    .execute(params![e.wheel, e.time, e.kind.name()])
                    .map_err(|x| err(&path, x))? as u64;
            }
        }
        tx.commit().map_err(|e| err(&path, e))?;
        Ok(all)
    }

    /// Every passage, in time order.
    pub fn passages(&self) -> Result<Vec<Passage>, StoreError> {
        self.rows(
            "SELECT wheel, station, time, speed, peak, static, radius FROM passages ORDER BY time",
            [],
            passage_row,
        )
    }

    /// One wheel's passages, in time order.
    pub fn wheel_passages(&self, wheel: &str) -> Result<Vec<Passage>, StoreError> {
        self.rows(
            "SELECT wheel, station, time, speed, peak, static, radius FROM passages WHERE wheel = ?1 ORDER BY time",
            [wheel],
            passage_row,
        )
    }

    /// The rows of a query, each mapped (the statement cached).
    fn rows<T, P: rusqlite::Params>(
        &self,
        sql: &str,
        params: P,
        map: impl FnMut(&rusqlite::Row<'_>) -> rusqlite::Result<T>,
    ) -> Result<Vec<T>, StoreError> {
        let mut q = self
            .conn
            .prepare_cached(sql)
            .map_err(|e| err(&self.path, e))?;
        let rows = q.query_map(params, map).map_err(|e| err(&self.path, e))?;
        rows.collect::<Result<_, _>>()
            .map_err(|e| err(&self.path, e))
    }

    /// Every event (of one wheel if given).
    pub fn events(&self, wheel: Option<&str>) -> Result<Vec<Event>, StoreError> {
        let sql = if wheel.is_some() {
            "SELECT wheel, time, kind FROM events WHERE wheel = ?1 ORDER BY time"
        } else {
            "SELECT wheel, time, kind FROM events WHERE ?1 IS NULL OR 1 ORDER BY time"
        };
        let mut q = self
            .conn
            .prepare_cached(sql)
            .map_err(|e| err(&self.path, e))?;
        let rows = q
            .query_map([wheel], |r| {
                let kind: String = r.get(2)?;
                Ok((r.get::<_, String>(0)?, r.get::<_, f64>(1)?, kind))
            })
            .map_err(|e| err(&self.path, e))?;
        let mut out = Vec::new();
        for r in rows {
            let (w, t, k) = r.map_err(|e| err(&self.path, e))?;
            out.push(Event {
                wheel: w,
                time: t,
                kind: EventKind::parse(&k).map_err(|e| err(&self.path, e))?,
            });
        }
        Ok(out)
    }

    /// Replaces the estimates (wheels, station factors, the drift watch) in one transaction.
    pub fn save_estimates(&mut self, e: &Estimates<'_>) -> Result<(), StoreError> {
        let Estimates {
            wheels,
            alarms_of,
            stations,
            days,
            alarms,
            round,
            prior_flat,
            options_json,
            table_csv,
            growth_prior,
        } = *e;
        let path = self.path.clone();
        let tx = self.conn.transaction().map_err(|e| err(&path, e))?;
        tx.execute_batch("DELETE FROM wheels; DELETE FROM station_factors; DELETE FROM station_days; DELETE FROM drift_alarms;")
            .map_err(|e| err(&path, e))?;
        {
            let mut q = tx
                .prepare("INSERT INTO wheels VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15)")
                .map_err(|e| err(&path, e))?;
            let opt = |x: f64| x.is_finite().then_some(x);
            for w in wheels {
                let vehicle = w.wheel.split(':').next().unwrap_or("").to_string();
                q.execute(params![
                    w.wheel,
                    w.p_flat,
                    opt(w.median),
                    opt(w.lo),
                    opt(w.hi),
                    w.p_cfr,
                    w.p_limit,
                    w.p_growing,
                    opt(w.depth),
                    w.passages as i64,
                    w.stations as i64,
                    w.first_seen,
                    w.last_seen,
                    vehicle,
                    alarms_of.get(&w.wheel).map_or("", String::as_str)
                ])
                .map_err(|e| err(&path, e))?;
            }
            let mut q = tx
                .prepare("INSERT INTO station_factors VALUES (?1, ?2, ?3, ?4, ?5, ?6)")
                .map_err(|e| err(&path, e))?;
            for s in stations {
                q.execute(params![
                    s.station,
                    s.factor,
                    s.lo,
                    s.hi,
                    s.tied_passages as i64,
                    s.round_offset
                ])
                .map_err(|e| err(&path, e))?;
            }
            let mut q = tx
                .prepare("INSERT INTO station_days VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)")
                .map_err(|e| err(&path, e))?;
            for d in days {
                q.execute(params![
                    d.station,
                    d.day,
                    d.shift,
                    d.se,
                    d.passages as i64,
                    d.up,
                    d.down
                ])
                .map_err(|e| err(&path, e))?;
            }
            let mut q = tx
                .prepare("INSERT INTO drift_alarms VALUES (?1, ?2, ?3, ?4, ?5)")
                .map_err(|e| err(&path, e))?;
            for a in alarms {
                q.execute(params![a.station, a.start, a.flagged, a.shift, a.direction])
                    .map_err(|e| err(&path, e))?;
            }
            let round_json = serde_json::to_string(round).unwrap_or_default();
            tx.execute(
                "INSERT OR REPLACE INTO meta VALUES ('round_level', ?1), ('estimated_at', ?2), ('fleet_options', ?3), ('prior_flat', ?4)",
                params![round_json, now().to_string(), options_json, prior_flat.to_string()],
            )
            .map_err(|e| err(&path, e))?;
            tx.execute(
                "INSERT OR REPLACE INTO meta VALUES ('growth_prior', ?1)",
                [serde_json::to_string(growth_prior).unwrap_or_default()],
            )
            .map_err(|e| err(&path, e))?;
            match table_csv {
                Some(t) => tx.execute(
                    "INSERT OR REPLACE INTO meta VALUES ('force_table', ?1)",
                    [t],
                ),
                None => tx.execute("DELETE FROM meta WHERE key = 'force_table'", []),
            }
            .map_err(|e| err(&path, e))?;
        }
        tx.commit().map_err(|e| err(&path, e))
    }

    /// SQLite's own check of the file ("ok" when sound).
    pub fn integrity(&self) -> Result<String, StoreError> {
        self.conn
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .map_err(|e| err(&self.path, e))
    }

    /// Counts: passages, wheels, events, the last ingest (file, UTC seconds).
    pub fn status(&self) -> Result<Status, StoreError> {
        let one = |sql: &str| -> Result<i64, StoreError> {
            self.conn
                .query_row(sql, [], |r| r.get(0))
                .map_err(|e| err(&self.path, e))
        };
        let last: Option<(String, f64)> = self
            .conn
            .query_row(
                "SELECT file, at FROM ingests ORDER BY id DESC LIMIT 1",
                [],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()
            .map_err(|e| err(&self.path, e))?;
        Ok(Status {
            passages: one("SELECT count(*) FROM passages")? as u64,
            wheels: one("SELECT count(DISTINCT wheel) FROM passages")? as u64,
            events: one("SELECT count(*) FROM events")? as u64,
            estimated: one("SELECT count(*) FROM wheels")? as u64,
            last_ingest: last,
        })
    }

    fn meta(&self, key: &str) -> Result<Option<String>, StoreError> {
        self.conn
            .query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
            .optional()
            .map_err(|e| err(&self.path, e))
    }

    /// The full-model table the last estimate took the force from (its nodes as CSV), if any.
    pub fn force_table(&self) -> Result<Option<String>, StoreError> {
        self.meta("force_table")
    }

    /// The growth rates' weights a priori of the last estimate.
    pub fn growth_prior(&self) -> Result<Option<Vec<f64>>, StoreError> {
        Ok(self
            .meta("growth_prior")?
            .and_then(|v| serde_json::from_str(&v).ok()))
    }

    /// The prior P(flat) of the last estimate.
    pub fn prior_flat(&self) -> Result<Option<f64>, StoreError> {
        Ok(self.meta("prior_flat")?.and_then(|v| v.parse().ok()))
    }

    /// The station factors of the last estimate, by station.
    pub fn station_factors(&self) -> Result<std::collections::BTreeMap<String, f64>, StoreError> {
        Ok(self
            .station_rows()?
            .into_iter()
            .map(|s| (s.station, s.factor))
            .collect())
    }

    /// The station factors of the last estimate, in station order.
    pub fn station_rows(&self) -> Result<Vec<StationFactor>, StoreError> {
        self.rows(
            "SELECT station, factor, lo, hi, tied, round_offset FROM station_factors ORDER BY station",
            [],
            |r| {
                Ok(StationFactor {
                    station: r.get(0)?,
                    factor: r.get(1)?,
                    lo: r.get(2)?,
                    hi: r.get(3)?,
                    tied_passages: r.get::<_, i64>(4)? as usize,
                    round_offset: r.get(5)?,
                })
            },
        )
    }

    /// The drift watch's days, by station and day.
    pub fn station_days(&self) -> Result<Vec<StationDay>, StoreError> {
        self.rows(
            "SELECT station, day, shift, se, passages, up, down FROM station_days ORDER BY station, day",
            [],
            |r| {
                Ok(StationDay {
                    station: r.get(0)?,
                    day: r.get(1)?,
                    shift: r.get(2)?,
                    se: r.get(3)?,
                    passages: r.get::<_, i64>(4)? as usize,
                    up: r.get(5)?,
                    down: r.get(6)?,
                })
            },
        )
    }

    /// The drift alarms of the last estimate.
    pub fn drift_alarms(&self) -> Result<Vec<DriftAlarm>, StoreError> {
        self.rows(
            "SELECT station, start, flagged, shift, direction FROM drift_alarms ORDER BY station",
            [],
            |r| {
                let dir: String = r.get(4)?;
                Ok(DriftAlarm {
                    station: r.get(0)?,
                    start: r.get(1)?,
                    flagged: r.get(2)?,
                    shift: r.get(3)?,
                    direction: if dir == "down" { "down" } else { "up" },
                })
            },
        )
    }

    /// A wheel's strongest alarms of the last estimate ("" when none, or not estimated).
    pub fn wheel_alarms(&self, wheel: &str) -> Result<String, StoreError> {
        Ok(self
            .conn
            .query_row("SELECT alarms FROM wheels WHERE wheel = ?1", [wheel], |r| {
                r.get(0)
            })
            .optional()
            .map_err(|e| err(&self.path, e))?
            .unwrap_or_default())
    }

    /// The round level of the last estimate.
    pub fn round_level(&self) -> Result<Option<RoundLevel>, StoreError> {
        let v: Option<String> = self
            .conn
            .query_row(
                "SELECT value FROM meta WHERE key = 'round_level'",
                [],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| err(&self.path, e))?;
        Ok(v.and_then(|v| serde_json::from_str(&v).ok()))
    }
}

/// One estimate of the fleet, as stored (replacing the last).
#[derive(Clone, Copy, Debug)]
pub struct Estimates<'a> {
    pub wheels: &'a [WheelEstimate],
    /// Wheel → its strongest alarm of each rule set.
    pub alarms_of: &'a std::collections::BTreeMap<String, String>,
    pub stations: &'a [StationFactor],
    pub days: &'a [StationDay],
    pub alarms: &'a [DriftAlarm],
    pub round: &'a RoundLevel,
    pub prior_flat: f64,
    /// The options of the estimate (JSON).
    pub options_json: &'a str,
    /// The nodes of the full-model table it took the force from (CSV), if any.
    pub table_csv: Option<&'a str>,
    /// The growth rates' weights a priori.
    pub growth_prior: &'a [f64],
}

/// How ranked wheels are chosen: the ordering (one of [`RankOrder`]), filters, the page.
#[derive(Clone, Debug, PartialEq)]
pub struct RankQuery<'a> {
    pub order: RankOrder,
    pub min_p_flat: f64,
    pub vehicle: Option<&'a str>,
    pub station: Option<&'a str>,
    /// A text the wheel's alarms contain.
    pub alarm: Option<&'a str>,
    pub limit: usize,
    pub offset: usize,
}

/// The orderings of the ranked wheels, each descending.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RankOrder {
    PCfr,
    PLimit,
    PFlat,
    Median,
    LastSeen,
}

impl RankOrder {
    pub const ALL: [(&'static str, RankOrder); 5] = [
        ("p_cfr", RankOrder::PCfr),
        ("p_limit", RankOrder::PLimit),
        ("p_flat", RankOrder::PFlat),
        ("median", RankOrder::Median),
        ("last_seen", RankOrder::LastSeen),
    ];

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == s).map(|(_, o)| *o)
    }

    fn sql(self) -> &'static str {
        match self {
            // Ties (many wheels are surely beyond the limit) go longest flat first.
            RankOrder::PCfr => "p_cfr DESC, median_m DESC",
            RankOrder::PLimit => "p_limit DESC, median_m DESC",
            RankOrder::PFlat => "p_flat DESC, median_m DESC",
            RankOrder::Median => "median_m DESC",
            RankOrder::LastSeen => "last_seen DESC",
        }
    }
}

/// One ranked wheel of the last estimate (lengths in m, times in UTC seconds).
#[derive(Clone, Debug, PartialEq)]
pub struct Ranked {
    pub wheel: String,
    pub vehicle: String,
    pub p_flat: f64,
    pub median: Option<f64>,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
    pub p_cfr: f64,
    pub p_limit: f64,
    pub p_growing: f64,
    pub depth: Option<f64>,
    pub passages: i64,
    pub stations: i64,
    pub first_seen: f64,
    pub last_seen: f64,
    pub alarms: String,
}

impl Store {
    /// The wheels of the last estimate matching `q`, ordered, one page of them, and how many
    /// match in all. Every value is a bound parameter; the ordering is one of five fixed
    /// clauses.
    pub fn ranked(&self, q: &RankQuery<'_>) -> Result<(Vec<Ranked>, usize), StoreError> {
        // Only the filters given enter the query (each value a parameter): without any, a page
        // is a walk along its order's index that reads only the rows it returns.
        let mut clauses: Vec<&str> = Vec::new();
        let mut values: Vec<rusqlite::types::Value> = Vec::new();
        if q.min_p_flat > 0.0 {
            clauses.push("w.p_flat >= ?");
            values.push(q.min_p_flat.into());
        }
        if let Some(v) = q.vehicle {
            clauses.push("w.vehicle = ?");
            values.push(v.to_string().into());
        }
        if let Some(st) = q.station {
            clauses.push(
                "EXISTS (SELECT 1 FROM passages p WHERE p.station = ? AND p.wheel = w.wheel)",
            );
            values.push(st.to_string().into());
        }
        if let Some(a) = q.alarm {
            clauses.push("instr(w.alarms, ?) > 0");
            values.push(a.to_string().into());
        }
        let filter = if clauses.is_empty() {
            "FROM wheels w".to_string()
        } else {
            format!("FROM wheels w WHERE {}", clauses.join(" AND "))
        };
        let total: i64 = self
            .conn
            .query_row(
                &format!("SELECT count(*) {filter}"),
                rusqlite::params_from_iter(values.iter()),
                |r| r.get(0),
            )
            .map_err(|e| err(&self.path, e))?;
        let sql = format!(
            "SELECT wheel, vehicle, p_flat, median_m, lo_m, hi_m, p_cfr, p_limit, depth_m, passages, stations, first_seen, last_seen, alarms, p_growing {filter} ORDER BY {}, wheel LIMIT ? OFFSET ?",
            q.order.sql()
        );
        values.push((q.limit.min(i64::MAX as usize) as i64).into());
        values.push((q.offset.min(i64::MAX as usize) as i64).into());
        let rows = self.rows(&sql, rusqlite::params_from_iter(values.iter()), |r| {
            Ok(Ranked {
                wheel: r.get(0)?,
                vehicle: r.get(1)?,
                p_flat: r.get(2)?,
                median: r.get(3)?,
                lo: r.get(4)?,
                hi: r.get(5)?,
                p_cfr: r.get(6)?,
                p_limit: r.get(7)?,
                depth: r.get(8)?,
                passages: r.get(9)?,
                stations: r.get(10)?,
                first_seen: r.get(11)?,
                last_seen: r.get(12)?,
                alarms: r.get(13)?,
                p_growing: r.get(14)?,
            })
        })?;
        Ok((rows, total as usize))
    }
}

/// What a store holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Status {
    pub passages: u64,
    pub wheels: u64,
    pub events: u64,
    /// Wheels with an estimate.
    pub estimated: u64,
    pub last_ingest: Option<(String, f64)>,
}

fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// A passage from the columns wheel, station, time, speed, peak, static, radius.
fn passage_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<Passage> {
    Ok(Passage {
        wheel: r.get(0)?,
        station: r.get(1)?,
        time: r.get(2)?,
        speed: r.get(3)?,
        peak: r.get(4)?,
        static_force: r.get(5)?,
        radius: r.get(6)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_store_of_schema_1_gains_the_ranking_indexes_when_opened_for_writing() {
        let dir = std::env::temp_dir().join(format!("vtrack-store-migrate-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let db = dir.join("f.sqlite");
        {
            let s = Store::open(&db).unwrap();
            s.conn
                .execute_batch(
                    "DROP INDEX wheels_rank_p_cfr; UPDATE meta SET value = '1' WHERE key = 'schema_version';",
                )
                .unwrap();
        }
        // A reader refuses the older schema, naming the way to migrate it.
        let e = Store::open_read_only(&db).err().unwrap();
        assert!(e.to_string().contains("migrate"), "{e}");
        let s = Store::open(&db).unwrap();
        assert_eq!(s.version().unwrap(), SCHEMA_VERSION);
        let n: i64 = s
            .conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'index' AND name = 'wheels_rank_p_cfr'",
                [],
                |r| r.get(0),
            )
            .unwrap();
        assert_eq!(n, 1);
        drop(s);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
