//! `vtrack wayside size` / `vtrack.size_flats`: every record's alarms and the flat behind its
//! peak (by KAM, or by a full-model sweep table where one covers the record), with its
//! interval, the workshop limits on the sized and on measured flats; `sized.csv`,
//! `alarms.csv` and `bad_rows.csv`, and a report of counts and coverage.

use super::{bad_rows_text, read_rows, unit_of, write_bad_rows, Input, RecordsOptions};
use crate::error::{Error, Result};
use crate::progress::OnProgress;
use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};
use vtrack_io::csv_out::CsvFile;
use vtrack_wayside::assessment::{assess, Assessment};
use vtrack_wayside::records::{ReadReport, Record, Row};
use vtrack_wayside::rules::{self, Rule};
use vtrack_wayside::sizing::{Sizer, Source, Status, Uncertainty, Verdict, LIMITS};
use vtrack_wayside::table::ForceTables;

/// The record's own columns in `sized.csv`, after its line (or row) number.
pub const RECORD_COLUMNS: [&str; 8] = [
    "station",
    "time",
    "train",
    "vehicle",
    "axle",
    "side",
    "speed_kmh",
    "peak_kn",
];

/// What sizing adds to each record (`sized.csv`, and the columns `vtrack.size_flats`
/// appends).
pub const RESULT_COLUMNS: [&str; 13] = [
    "static_kn",
    "dynamic_kn",
    "status",
    "flat_length_lo_mm",
    "flat_length_mm",
    "flat_length_hi_mm",
    "flat_depth_mm",
    "cfr_215_103f",
    "rule_1520_depth",
    "sized_by",
    "measured_cfr_215_103f",
    "measured_1520_depth",
    "alarms",
];

/// Which of [`RESULT_COLUMNS`] hold numbers (the others text).
pub const RESULT_IS_NUMBER: [bool; 13] = [
    true, true, false, true, true, true, true, false, false, false, false, false, false,
];

/// `alarms.csv`: one row per rule a record triggered, after its line (or row) number.
pub const ALARM_COLUMNS: [&str; 11] = [
    "station",
    "train",
    "vehicle",
    "axle",
    "side",
    "speed_kmh",
    "peak_kn",
    "rule",
    "condition",
    "action",
    "source",
];

/// `vtrack wayside size`: what to size, with which rules and uncertainties.
#[derive(Clone, Debug)]
pub struct SizeOptions {
    pub records: RecordsOptions,
    /// Rule sets: fra, trafikverket, ratio3 and TOML files, comma-separated.
    pub rules: String,
    /// Relative uncertainty of the track stiffness.
    pub track_uncertainty: f64,
    /// Relative uncertainty of the measured peak.
    pub measurement_uncertainty: f64,
    /// Relative error of KAM (default: the calibration's RMS against the full model).
    pub model_uncertainty: Option<f64>,
    /// A full-model sweep over speeds × flat lengths (its folder or cases.csv): sizes on the
    /// table where it covers a record, on KAM elsewhere.
    pub table: Option<PathBuf>,
}

impl Default for SizeOptions {
    fn default() -> Self {
        SizeOptions {
            records: RecordsOptions::default(),
            rules: "fra,trafikverket,ratio3".into(),
            track_uncertainty: 0.10,
            measurement_uncertainty: 0.05,
            model_uncertainty: None,
            table: None,
        }
    }
}

/// The rule sets of a comma-separated list of built-in names and TOML files.
pub fn rule_list(list: &str) -> Result<Vec<Rule>> {
    let mut out = Vec::new();
    for item in list.split(',').map(str::trim).filter(|x| !x.is_empty()) {
        if item.ends_with(".toml") {
            let p = Path::new(item);
            let t = std::fs::read_to_string(p).map_err(|e| Error::read(p, e))?;
            out.extend(rules::from_toml(&t, item).map_err(Error::invalid)?);
        } else {
            out.extend(rules::builtin(item).map_err(Error::invalid)?);
        }
    }
    Ok(out)
}

/// A sweep's cases table as sizing groups: `cases.csv` in a sweep folder, or the file.
pub fn load_table(p: &Path, relation: vtrack_wayside::sizing::Relation) -> Result<ForceTables> {
    let file = if p.is_dir() {
        p.join("cases.csv")
    } else {
        p.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| {
        Error::usage(format!(
            "cannot read {}: {e} (the sweep's cases.csv: run it with --format csv or both)",
            file.display()
        ))
    })?;
    ForceTables::from_csv(&text, relation, &file.display().to_string()).map_err(Error::invalid)
}

/// Everything checked and loaded before the first record is read.
struct Prepared {
    checked: super::Checked,
    rules: Vec<Rule>,
    uncertainty: Uncertainty,
    table: Option<ForceTables>,
}

impl SizeOptions {
    /// Checks everything; `file`: also that the records file opens.
    fn prepare(&self, file: bool) -> Result<Prepared> {
        let checked = if file {
            self.records.check_file()?
        } else {
            self.records.check()?
        };
        let rules = rule_list(&self.rules)?;
        for (name, u) in [
            ("track_uncertainty", self.track_uncertainty),
            ("measurement_uncertainty", self.measurement_uncertainty),
        ] {
            if !(u.is_finite() && (0.0..0.9).contains(&u)) {
                return Err(Error::option(name, u, "[0, 0.9)"));
            }
        }
        let model = self
            .model_uncertainty
            .unwrap_or(checked.cal.quality.rms_rel);
        if !(model.is_finite() && (0.0..0.9).contains(&model)) {
            return Err(Error::option("model_uncertainty", model, "[0, 0.9)"));
        }
        let table = match &self.table {
            None => None,
            Some(p) => Some(load_table(p, checked.relation)?),
        };
        Ok(Prepared {
            uncertainty: Uncertainty {
                track: self.track_uncertainty,
                measurement: self.measurement_uncertainty,
                model,
            },
            checked,
            rules,
            table,
        })
    }
}

impl Prepared {
    fn sizer(&self, o: &RecordsOptions) -> Sizer<'_> {
        Sizer {
            cal: &self.checked.cal,
            relation: self.checked.relation,
            uncertainty: self.uncertainty,
            default_radius: o.radius_m,
            default_static: o.load_kn * 1e3,
            table: self.table.as_ref(),
        }
    }

    /// What sized the records: KAM's calibration and domain, the uncertainties, the table.
    fn about(&self) -> String {
        let (cal, u) = (&self.checked.cal, &self.uncertainty);
        let mut about = format!(
            "KAM ({:?}, {}; valid for {}); uncertainties: position s(V) 0.8–7.3 %, track {:.0} %, measurement {:.0} %, model {:.1} %",
            cal.reading,
            cal.track,
            cal.domain.describe(),
            100.0 * u.track,
            100.0 * u.measurement,
            100.0 * u.model
        );
        if let Some(t) = &self.table {
            about.push_str(&format!(
                "; full-model table {} where it covers: {}",
                t.source,
                t.describe().trim_end().replace('\n', "; ")
            ));
        }
        about
    }
}

/// One record sized: the values behind its [`RESULT_COLUMNS`].
#[derive(Clone, Debug, PartialEq)]
pub struct Sized {
    pub static_kn: f64,
    pub dynamic_kn: f64,
    pub status: &'static str,
    /// The interval's low end, the best length and the high end, mm (None where not sized).
    pub lengths_mm: [Option<f64>; 3],
    pub depth_mm: Option<f64>,
    pub cfr_215_103f: &'static str,
    pub rule_1520_depth: &'static str,
    pub sized_by: &'static str,
    pub measured_cfr_215_103f: &'static str,
    pub measured_1520_depth: &'static str,
    /// The rules triggered, `;`-separated.
    pub alarms: String,
}

impl Sized {
    fn new(a: &Assessment, rules: &[Rule]) -> Self {
        let z = &a.sizing;
        let sized = matches!(z.status, Status::Sized { .. });
        let names: Vec<&str> = a.alarms.iter().map(|&k| rules[k].name.as_str()).collect();
        let lim = |k: usize| if sized { z.limits[k].name() } else { "" };
        Sized {
            static_kn: z.static_load * 1e-3,
            dynamic_kn: z.dynamic * 1e-3,
            status: z.status.name(),
            lengths_mm: z.status.lengths().map(|l| l.map(|l| l * 1e3)),
            depth_mm: z.depth.map(|d| d.0 * 1e3),
            cfr_215_103f: lim(0),
            rule_1520_depth: lim(1),
            sized_by: if sized { z.source.name() } else { "" },
            measured_cfr_215_103f: a.measured_cfr_text(),
            measured_1520_depth: a.measured_depth_text(),
            alarms: names.join(";"),
        }
    }

    /// The numeric columns of [`RESULT_COLUMNS`] in order, NaN where empty.
    pub fn numbers(&self) -> [f64; 6] {
        let n = |v: Option<f64>| v.unwrap_or(f64::NAN);
        [
            self.static_kn,
            self.dynamic_kn,
            n(self.lengths_mm[0]),
            n(self.lengths_mm[1]),
            n(self.lengths_mm[2]),
            n(self.depth_mm),
        ]
    }

    /// The text columns of [`RESULT_COLUMNS`] in order.
    pub fn texts(&self) -> [&str; 7] {
        [
            self.status,
            self.cfr_215_103f,
            self.rule_1520_depth,
            self.sized_by,
            self.measured_cfr_215_103f,
            self.measured_1520_depth,
            &self.alarms,
        ]
    }

    /// The cells of [`RESULT_COLUMNS`] as `sized.csv` writes them (forces to 1 N, lengths to
    /// 0.01 mm, depths to 1 µm).
    pub fn cells(&self) -> [String; 13] {
        let opt =
            |v: Option<f64>, digits: usize| v.map_or(String::new(), |v| format!("{v:.digits$}"));
        [
            format!("{:.3}", self.static_kn),
            format!("{:.3}", self.dynamic_kn),
            self.status.to_string(),
            opt(self.lengths_mm[0], 2),
            opt(self.lengths_mm[1], 2),
            opt(self.lengths_mm[2], 2),
            opt(self.depth_mm, 3),
            self.cfr_215_103f.to_string(),
            self.rule_1520_depth.to_string(),
            self.sized_by.to_string(),
            self.measured_cfr_215_103f.to_string(),
            self.measured_1520_depth.to_string(),
            self.alarms.clone(),
        ]
    }
}

/// The record's own cells of [`RECORD_COLUMNS`].
fn record_cells(rec: &Record) -> [String; 8] {
    [
        rec.station.clone(),
        rec.time.clone(),
        rec.train.clone(),
        rec.vehicle.clone(),
        rec.axle.clone(),
        rec.side.clone(),
        format!("{:.3}", rec.speed * 3.6),
        format!("{:.3}", rec.peak * 1e-3),
    ]
}

/// Every row of records kept in memory (Python), each sized or with the reason it is bad.
pub struct SizedRows {
    pub rows: Vec<std::result::Result<Sized, String>>,
    /// What sized them (calibration, uncertainties, table).
    pub about: String,
}

/// Sizes CSV records held in memory (a DataFrame's), one result per row in their order; a
/// bad row keeps its place with its reason.
pub fn size_rows(o: &SizeOptions, csv: &[u8]) -> Result<SizedRows> {
    let p = o.prepare(false)?;
    let sizer = p.sizer(&o.records);
    let mut rows = Vec::new();
    read_rows(
        Input::Csv(csv),
        &p.checked.mapping,
        o.records.strict,
        crate::SILENT,
        |row| {
            rows.push(match row {
                Row::Good(rec) => Ok(Sized::new(&assess(&sizer, &p.rules, rec), &p.rules)),
                Row::Bad { reason, .. } => Err(reason.to_string()),
            })
        },
    )?;
    Ok(SizedRows {
        rows,
        about: p.about(),
    })
}

/// What `vtrack wayside size` did.
pub struct SizeReport {
    pub records: PathBuf,
    pub out: PathBuf,
    pub read: ReadReport,
    text: String,
}

impl fmt::Display for SizeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// Sizes every record of the file into `sized.csv`, `alarms.csv` and `bad_rows.csv` in the
/// output folder (nothing is left there if reading fails).
pub fn size(o: &SizeOptions, progress: OnProgress<'_>) -> Result<SizeReport> {
    let c = &o.records;
    let p = o.prepare(true)?;
    std::fs::create_dir_all(&c.out).map_err(|e| Error::create(&c.out, e))?;
    let sizer = p.sizer(c);
    let input = Input::File(&c.records);
    let unit = unit_of(&input);
    let mut head = vec![unit];
    head.extend(RECORD_COLUMNS);
    head.extend(RESULT_COLUMNS);
    let mut sized = CsvFile::create(&c.out, "sized.csv", &head)?;
    let mut head = vec![unit];
    head.extend(ALARM_COLUMNS);
    let mut alarms = CsvFile::create(&c.out, "alarms.csv", &head)?;
    let mut tally = Tally::default();
    let mut io_err = None;
    let r = read_rows(input, &p.checked.mapping, c.strict, progress, |row| {
        let Row::Good(rec) = row else { return };
        let a = assess(&sizer, &p.rules, rec);
        tally.add(rec, &a);
        let line = rec.line.to_string();
        let rc = record_cells(rec);
        for &k in &a.alarms {
            let rule = &p.rules[k];
            let cells = [
                line.as_str(),
                &rc[0],
                &rc[2],
                &rc[3],
                &rc[4],
                &rc[5],
                &rc[6],
                &rc[7],
                &rule.name,
                &rule.condition(),
                &rule.action,
                &rule.source,
            ];
            if let Err(e) = alarms.row(cells) {
                io_err.get_or_insert(e);
            }
        }
        let s = Sized::new(&a, &p.rules);
        let cells = std::iter::once(line).chain(rc).chain(s.cells());
        if let Err(e) = sized.row(cells) {
            io_err.get_or_insert(e);
        }
    });
    // On an error the writers are dropped uncommitted: their temporaries go with them.
    let r = r?;
    if let Some(e) = io_err {
        return Err(e.into());
    }
    sized.commit()?;
    alarms.commit()?;
    write_bad_rows(&c.out, &r)?;
    let text = tally.report(o, &p, &r);
    Ok(SizeReport {
        records: c.records.clone(),
        out: c.out.clone(),
        read: r,
        text,
    })
}

/// The counts of a sizing run: statuses, sources, limits, rules, coverage, workshop limits.
#[derive(Default)]
struct Tally {
    counts: BTreeMap<&'static str, u64>,
    rule_hits: BTreeMap<usize, u64>,
    by_source: [u64; 2],
    limit_hits: [[u64; 2]; 2],
    workshop: Workshop,
    cover: Coverage,
}

impl Tally {
    fn add(&mut self, rec: &Record, a: &Assessment) {
        let z = &a.sizing;
        *self.counts.entry(z.status.name()).or_default() += 1;
        let sized = matches!(z.status, Status::Sized { .. });
        if sized {
            self.by_source[usize::from(z.source == Source::Table)] += 1;
            for (k, v) in z.limits.iter().enumerate() {
                match v {
                    Verdict::Exceeded => self.limit_hits[k][0] += 1,
                    Verdict::Possibly => self.limit_hits[k][1] += 1,
                    Verdict::Within => {}
                }
            }
        }
        for &k in &a.alarms {
            *self.rule_hits.entry(k).or_default() += 1;
        }
        self.cover.add(rec, &z.status);
        self.workshop.add(a);
    }

    fn report(mut self, o: &SizeOptions, p: &Prepared, r: &ReadReport) -> String {
        let c = &o.records;
        let cal = &p.checked.cal;
        let mut text = format!("vtrack wayside size: {}\n", c.records.display());
        text.push_str(&bad_rows_text(r));
        let _ = writeln!(
            text,
            "  sizing by KAM ({:?}, {}); depth by the {} relation; uncertainties: position s(V) 0.8–7.3 %, track {:.0} %, measurement {:.0} %, model {:.1} %",
            cal.reading,
            cal.track,
            c.relation,
            100.0 * o.track_uncertainty,
            100.0 * o.measurement_uncertainty,
            100.0 * p.uncertainty.model
        );
        let _ = writeln!(text, "  valid for {}", cal.domain.describe());
        if let Some(t) = &p.table {
            let _ = writeln!(
                text,
                "  full-model table {} ({} cases; {} skipped), used where it covers a record (its leave-one-out RMS is then the model uncertainty):",
                t.source, t.rows_used, t.rows_skipped
            );
            for line in t.describe().lines() {
                let _ = writeln!(text, "    {line}");
            }
            let _ = writeln!(
                text,
                "  sized on the full-model table {}, on KAM {}",
                self.by_source[1], self.by_source[0]
            );
        }
        for (k, v) in &self.counts {
            let _ = writeln!(text, "  {k:<22} {v}");
        }
        for (k, lim) in LIMITS.iter().enumerate() {
            let _ = writeln!(
                text,
                "  {}: exceeded {}, possibly {} (of the sized)",
                lim.name, self.limit_hits[k][0], self.limit_hits[k][1]
            );
        }
        for (k, rule) in p.rules.iter().enumerate() {
            let _ = writeln!(
                text,
                "  rule {:<22} {:>8} wheels ({}; {}) — {}",
                rule.name,
                self.rule_hits.get(&k).copied().unwrap_or(0),
                rule.condition(),
                rule.source,
                rule.action
            );
        }
        self.cover.report(&mut text);
        self.workshop.report(&mut text);
        let _ = writeln!(
            text,
            "  sized.csv, alarms.csv and bad_rows.csv in {}",
            c.out.display()
        );
        text
    }
}

/// The workshop limits on measured flats (both cases of 49 CFR 215.103(f), the 1520 mm depth
/// rule): counts.
#[derive(Default)]
struct Workshop {
    measured: u64,
    cfr: [u64; 2],
    with_depth: u64,
    deep: u64,
}

impl Workshop {
    fn add(&mut self, a: &Assessment) {
        if let Some(c) = a.measured_cfr {
            self.measured += 1;
            if let Some(k) = c {
                self.cfr[usize::from(k - 1)] += 1;
            }
        }
        if let Some(deep) = a.measured_deep {
            self.with_depth += 1;
            self.deep += u64::from(deep);
        }
    }

    fn report(&self, text: &mut String) {
        if self.measured + self.with_depth == 0 {
            return;
        }
        let _ = writeln!(
            text,
            "  workshop-measured flats {}: 49 CFR 215.103(f) exceeded by {} (a flat > 2.5 in: {}, two adjoining > 2 in: {}); measured depths {}: deeper than 1 mm {}",
            self.measured,
            self.cfr[0] + self.cfr[1],
            self.cfr[0],
            self.cfr[1],
            self.with_depth,
            self.deep
        );
    }
}

/// How often a known flat length lies inside the sized interval, by whether a zone saw it.
#[derive(Default)]
struct Coverage {
    /// [seen or unlabelled, not seen]: records with a known flat, sized, known inside.
    known: [u64; 2],
    sized: [u64; 2],
    inside: [u64; 2],
    unseen_status: BTreeMap<&'static str, u64>,
    widths: Vec<f64>,
    ratios: Vec<f64>,
}

impl Coverage {
    fn add(&mut self, rec: &Record, st: &Status) {
        let Some(l) = rec.flat_length else { return };
        let k = usize::from(rec.seen == Some(false));
        self.known[k] += 1;
        if k == 1 {
            *self.unseen_status.entry(st.name()).or_default() += 1;
        }
        if let Status::Sized { lo, hi, .. } = *st {
            self.sized[k] += 1;
            if l >= lo && l <= hi {
                self.inside[k] += 1;
            }
            if k == 0 {
                self.widths.push((hi - lo) * 1e3);
                self.ratios.push(hi / lo);
            }
        }
    }

    fn report(&mut self, text: &mut String) {
        if self.known[0] + self.known[1] == 0 {
            return;
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
        };
        let pct = |a: u64, b: u64| {
            if b > 0 {
                100.0 * a as f64 / b as f64
            } else {
                f64::NAN
            }
        };
        let _ = writeln!(
            text,
            "  known flats seen by a zone (or unlabelled): {}; sized {}; true length inside the interval {} ({:.1} % of the sized); interval width median {:.1} mm, hi/lo median {:.2}",
            self.known[0],
            self.sized[0],
            self.inside[0],
            pct(self.inside[0], self.sized[0]),
            med(&mut self.widths),
            med(&mut self.ratios)
        );
        if self.known[1] > 0 {
            let st: Vec<String> = self
                .unseen_status
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect();
            let _ = writeln!(
                text,
                "  known flats not seen by any zone: {} ({})",
                self.known[1],
                st.join(", ")
            );
        }
    }
}
