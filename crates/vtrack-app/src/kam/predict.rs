//! `kam predict`: the peak force of one case (with KAM's curve) or of a batch, by KAM and
//! every other closed-form method, each through [`vtrack_impact::ImpactMethod`]; the cases
//! checked alike whether they come from flags, a CSV file or Python's arrays.

use super::{load_calibration, PredictOptions, Report};
use crate::error::{Error, Result};
use crate::report::{write_figure, Figure};
use std::fmt::Write as _;
use std::path::Path;
use vtrack_core::config::Config;
use vtrack_impact::methods::JenkinsTrack;
use vtrack_impact::{
    Calibration, HertzConstant, ImpactInput, ImpactMethod, KamCurve, Method, Vehicle,
};
use vtrack_io::frame::Frame;
use vtrack_io::run_dir::write_atomic;

fn usage(m: impl Into<String>) -> Error {
    Error::usage(m)
}
fn invalid(m: impl Into<String>) -> Error {
    Error::invalid(m)
}

fn positive(name: &str, v: Option<f64>, unit: &str) -> Result<f64> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(invalid(format!(
            "{name} = {x}: must be a positive number, {unit}"
        ))),
        None => Err(usage(format!("{name} is required (or --input cases.csv)"))),
    }
}

/// One case checked: a radius of 0.2–1.0 m, a flat shorter than the radius, a depth not
/// deeper than the chord (default: by `relation`, chord, rounded or sagitta), |ψ| ≤ 0.2 rad.
pub fn impact_case(
    speed_kmh: f64,
    length_mm: f64,
    depth_mm: Option<f64>,
    relation: &str,
    radius_m: f64,
    load_kn: f64,
    psi: f64,
) -> Result<ImpactInput> {
    let (l, r) = (length_mm * 1e-3, radius_m);
    if !(0.2..=1.0).contains(&r) {
        return Err(invalid(format!("radius = {r} m: allowed 0.2–1.0 m")));
    }
    if l.is_nan() || l >= r {
        return Err(invalid(format!(
            "flat length = {length_mm} mm: must be shorter than the radius ({} mm)",
            r * 1e3
        )));
    }
    if !psi.is_finite() || psi.abs() > 0.2 {
        return Err(invalid(format!("psi = {psi} rad: allowed −0.2–0.2 rad")));
    }
    let chord = vtrack_core::flat::chord_depth(l, r);
    let depth = match depth_mm {
        Some(d) if d.is_finite() && d > 0.0 => {
            if d * 1e-3 > chord * (1.0 + 1e-9) {
                return Err(invalid(format!(
                    "depth = {d} mm: deeper than the chord of a {length_mm} mm flat ({:.4} mm)",
                    chord * 1e3
                )));
            }
            d * 1e-3
        }
        Some(d) => return Err(invalid(format!("depth = {d} mm: must be positive"))),
        None => vtrack_core::flat::DepthRelation::parse(relation)
            .map_err(|_| Error::option("relation", relation, "chord, rounded or sagitta"))?
            .depth(l, r),
    };
    Ok(ImpactInput {
        speed: speed_kmh / 3.6,
        flat_length: l,
        flat_depth: depth,
        wheel_radius: r,
        static_load: load_kn * 1e3,
        psi,
    })
}

/// The methods to evaluate, each an [`ImpactMethod`], and the calibration KAM uses.
struct Methods<'a> {
    list: Vec<Box<dyn ImpactMethod + 'a>>,
    kam: bool,
    cal: &'a Calibration,
}

impl Methods<'_> {
    fn force(&self, m: &dyn ImpactMethod, c: &ImpactInput) -> f64 {
        m.f_max(c)
    }
}

/// The unsprung mass and Jenkins' track of the options (the reference vehicle's by default)
/// on steel wheels.
fn vehicle(p: &PredictOptions) -> Result<Vehicle> {
    let reference = Config::default();
    let mass = match p.mass_kg {
        Some(m) if m.is_finite() && m > 0.0 => m,
        Some(m) => return Err(invalid(format!("--mass-kg = {m}: must be positive"))),
        None => vtrack_impact::unsprung_mass(&reference),
    };
    // Physical bounds of a track (a stiffness of 1e12 N/m is a rigid rail; a track mass
    // of 1e6 kg is a bridge): beyond them the formulas only overflow.
    let bounded = |t: &[f64]| {
        t.len() == 4
            && t.iter().all(|x| x.is_finite() && *x >= 0.0)
            && t[0] > 0.0
            && t[0] <= 1e12
            && t[1] <= 1e9
            && t[2] <= 1e6
            && t[3] <= 1e6
    };
    let track = match &p.track {
        Some(t) if bounded(t) => {
            JenkinsTrack {
                stiffness: t[0],
                damping: t[1],
                mass: t[2],
                rail_mass: t[3],
            }
        }
        Some(t) => {
            return Err(invalid(format!(
                "--track = {t:?}: four non-negative numbers, stiffness in (0, 1e12] N/m, damping ≤ 1e9 N s/m, masses ≤ 1e6 kg"
            )))
        }
        None => JenkinsTrack::from_config(&reference).map_err(invalid)?,
    };
    Ok(Vehicle {
        mass,
        hertz: HertzConstant::Steel,
        track: Some(track),
    })
}

/// Peak impact force (and KAM's curve) of one case, or of every row of a CSV batch.
pub fn predict(p: &PredictOptions) -> Result<Report> {
    let mut cal = load_calibration(p.calibration.as_deref())?;
    if let Some(l) = p.lambda {
        if !(l.is_finite() && l > 0.0) {
            return Err(invalid(format!("--lambda = {l}: must be positive")));
        }
        let Some(r1) = cal.r1.as_mut() else {
            return Err(invalid(
                "--lambda applies to reading r1; this calibration is r3",
            ));
        };
        r1.lambda = l;
    }
    let list = if p.method == "all" {
        Method::ALL.iter().map(|m| m.1).collect()
    } else {
        vec![Method::parse(&p.method).map_err(invalid)?]
    };
    let v = vehicle(p)?;
    let m = Methods {
        kam: list.contains(&Method::Kam),
        list: list
            .iter()
            .map(|k| k.build(&cal, &v).expect("a track is given"))
            .collect(),
        cal: &cal,
    };
    match &p.input {
        Some(path) => predict_batch(p, &m, path),
        None => predict_one(p, &m),
    }
}

fn predict_one(p: &PredictOptions, m: &Methods) -> Result<Report> {
    let c = impact_case(
        positive("--speed-kmh", p.speed_kmh, "km/h")?,
        positive("--flat-length-mm", p.flat_length_mm, "mm")?,
        p.depth_mm,
        &p.relation,
        p.radius_m,
        positive("--load-kn", Some(p.load_kn), "kN")?,
        p.psi_rad,
    )?;
    let mut text = String::new();
    let outside = m.cal.domain.violations(&c);
    if m.kam && !outside.is_empty() {
        if !p.extrapolate {
            return Err(invalid(format!(
                "outside the calibrated domain ({}): {}; use --extrapolate to predict anyway",
                m.cal.domain.describe(),
                outside.join("; ")
            )));
        }
        let _ = writeln!(text, "warning: extrapolating KAM: {}", outside.join("; "));
    }
    let _ = writeln!(
        text,
        "case: V {:.1} km/h, L_F {:.1} mm, depth {:.3} mm ({:.0} % of the chord's), R_W {} m, P0 {:.1} kN, psi {} rad",
        c.speed * 3.6,
        c.flat_length * 1e3,
        c.flat_depth * 1e3,
        100.0 * c.depth_ratio(),
        c.wheel_radius,
        c.static_load * 1e-3,
        c.psi
    );
    for method in &m.list {
        let f = m.force(method.as_ref(), &c);
        if !f.is_finite() {
            return Err(invalid(format!(
                "{} gives a non-finite force for this case (F_max = {f}): its inputs are outside what it can describe",
                method.name()
            )));
        }
        let _ = writeln!(
            text,
            "  {:<18} F_max {:>9.1} kN above static, {:>9.1} kN with it",
            method.name(),
            f * 1e-3,
            (f + c.static_load) * 1e-3
        );
    }
    if m.kam {
        let k = m.cal.curve(&c);
        let _ = writeln!(
            text,
            "  KAM curve: impact duration {:.3} ms (L0 {:.1} mm), peak at xi_C {:.3}, n1 {:.3}, n2 {:.3}; reading {:?}",
            k.duration(c.speed) * 1e3,
            k.l0 * 1e3,
            k.xi_c,
            k.n1,
            k.n2,
            m.cal.reading
        );
        let _ = writeln!(text, "  valid for {}", m.cal.domain.describe());
        let _ = writeln!(
            text,
            "  worn flats: {}",
            match &m.cal.depth_quality {
                Some(d) => format!(
                    "depth correction fitted on {} full-model impacts (cross-validated mean error {:.1} %, max {:.1} %)",
                    d.cases,
                    100.0 * d.cv_mean_abs_rel,
                    100.0 * d.cv_max_rel
                ),
                None => "scaled by Δ/Δ_F (S.3.3)".to_string(),
            }
        );
        let q = &m.cal.quality;
        let _ = writeln!(
            text,
            "  calibration error against the full model: mean {:.1} %, max {:.1} % (cross-validated {:.1} % / {:.1} %)",
            100.0 * q.mean_abs_rel,
            100.0 * q.max_rel,
            100.0 * q.cv_mean_abs_rel,
            100.0 * q.cv_max_rel
        );
        // The curve F(t), static part included.
        let n = 401;
        let t_end = k.duration(c.speed);
        let mut csv = String::from("time_s,xi,dynamic_force_n,contact_force_n\n");
        let (mut ts, mut fs) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let xi = i as f64 / (n - 1) as f64;
            let f = k.force(xi);
            let _ = writeln!(
                csv,
                "{:.9e},{xi:.6},{f:.6e},{:.6e}",
                xi * t_end,
                f + c.static_load
            );
            ts.push(xi * t_end * 1e3);
            fs.push((f + c.static_load) * 1e-3);
        }
        std::fs::create_dir_all(&p.out).map_err(|e| Error::create(&p.out, e))?;
        write_atomic(&p.out, "curve.csv", csv.as_bytes())?;
        let fig = Figure::new(
            "KAM contact force over the impact",
            "time from the start of the impact, ms",
            "contact force, kN",
        )
        .line("KAM F_stat + F_dinam", ts, fs);
        write_figure(&p.out, "curve", &fig)?;
        let _ = writeln!(text, "  curve.csv and curve.svg/png in {}", p.out.display());
    }
    Ok(Report {
        text,
        files: if m.kam {
            vec![p.out.join("curve.csv")]
        } else {
            Vec::new()
        },
    })
}

fn predict_batch(p: &PredictOptions, m: &Methods, path: &Path) -> Result<Report> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let delimiter = vtrack_io::points::detect_delimiter(&text);
    let f =
        Frame::from_delimited(&text, &path.display().to_string(), delimiter).map_err(invalid)?;
    let need = |n: &str| {
        if let Some((i, cell)) = f.first_non_number(n) {
            return Err(invalid(format!(
                "{}, line {}, column {n}: '{cell}' is not a number",
                path.display(),
                i + 2
            )));
        }
        f.numbers(n).ok_or_else(|| {
            invalid(format!(
                "{}: no column {n} (columns: speed_kmh, flat_length_mm, radius_m, load_kn, optional depth_mm, psi_rad)",
                path.display()
            ))
        })
    };
    let (v, l, r, w) = (
        need("speed_kmh")?,
        need("flat_length_mm")?,
        need("radius_m")?,
        need("load_kn")?,
    );
    let optional = |n: &str| match f.column(n) {
        None => Ok(None),
        Some(_) => need(n).map(Some),
    };
    let (d, psi) = (optional("depth_mm")?, optional("psi_rad")?);
    let args: Vec<CaseArgs> = (0..f.rows())
        .map(|i| {
            [
                v[i],
                l[i],
                d.map_or(f64::NAN, |d| d[i]),
                r[i],
                w[i],
                psi.map_or(0.0, |p| p[i]),
            ]
        })
        .collect();
    let rows = checked(&args, &p.relation, &|i| format!("line {}", i + 2))
        .map_err(|e| invalid(format!("{}: {e}", path.display())))?;
    let outside: Vec<String> = rows
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let o = m.cal.violations(c);
            (!o.is_empty()).then(|| format!("line {}: {}", i + 2, o.join("; ")))
        })
        .collect();
    if m.kam && !outside.is_empty() && !p.extrapolate {
        return Err(invalid(format!(
            "{} rows outside the calibrated domain ({}); use --extrapolate to predict anyway:\n  {}",
            outside.len(),
            m.cal.domain.describe(),
            outside.iter().take(20).cloned().collect::<Vec<_>>().join("\n  ")
        )));
    }
    let mut csv = String::from("speed_kmh,flat_length_mm,depth_mm,radius_m,load_kn,psi_rad");
    for method in &m.list {
        let _ = write!(csv, ",{}_n", method.name().replace('-', "_"));
    }
    csv.push_str(",kam_duration_s,in_domain\n");
    for c in &rows {
        let _ = write!(
            csv,
            "{},{},{:.6},{},{},{}",
            c.speed * 3.6,
            c.flat_length * 1e3,
            c.flat_depth * 1e3,
            c.wheel_radius,
            c.static_load * 1e-3,
            c.psi
        );
        for method in &m.list {
            let f = m.force(method.as_ref(), c);
            if !f.is_finite() {
                return Err(invalid(format!(
                    "{}, case {:.1} km/h, {:.1} mm: {} gives a non-finite force (F_max = {f}); no predictions written",
                    path.display(),
                    c.speed * 3.6,
                    c.flat_length * 1e3,
                    method.name()
                )));
            }
            let _ = write!(csv, ",{:.6e}", f);
        }
        let k = m.cal.curve(c);
        let _ = writeln!(
            csv,
            ",{:.6e},{}",
            k.duration(c.speed),
            u8::from(m.cal.domain.violations(c).is_empty())
        );
    }
    std::fs::create_dir_all(&p.out).map_err(|e| Error::create(&p.out, e))?;
    write_atomic(&p.out, "predictions.csv", csv.as_bytes())?;
    let mut text = format!(
        "vtrack kam predict: {} cases of {} -> {}\n  valid for {}\n",
        rows.len(),
        path.display(),
        p.out.join("predictions.csv").display(),
        m.cal.domain.describe()
    );
    if !outside.is_empty() {
        let _ = writeln!(
            text,
            "warning: {} rows extrapolated (in_domain = 0)",
            outside.len()
        );
    }
    Ok(Report {
        text,
        files: vec![p.out.join("predictions.csv")],
    })
}

/// KAM for one case of a batch: the case as checked, its curve, whether it lies in the
/// calibrated domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KamRow {
    pub input: ImpactInput,
    pub curve: KamCurve,
    pub in_domain: bool,
}

/// The columns of [`kam_cases`] as `vtrack.kam` returns them, in order.
pub const KAM_COLUMNS: [&str; 12] = [
    "speed_kmh",
    "flat_length_mm",
    "depth_mm",
    "radius_m",
    "load_kn",
    "f_max_n",
    "xi_c",
    "n1",
    "n2",
    "l0_m",
    "duration_s",
    "in_domain",
];

impl KamRow {
    /// The row's values in [`KAM_COLUMNS`] order (in_domain as 0 or 1).
    pub fn values(&self) -> [f64; 12] {
        let (c, k) = (&self.input, &self.curve);
        [
            c.speed * 3.6,
            c.flat_length * 1e3,
            c.flat_depth * 1e3,
            c.wheel_radius,
            c.static_load * 1e-3,
            k.f_max,
            k.xi_c,
            k.n1,
            k.n2,
            k.l0,
            k.duration(c.speed),
            f64::from(u8::from(self.in_domain)),
        ]
    }
}

/// One case's inputs as given (speed km/h, length mm, depth mm or NaN for the relation's,
/// radius m, load kN, ψ rad).
pub type CaseArgs = [f64; 6];

/// Every case checked as [`impact_case`] checks one, and positive; the bad ones named by
/// `label(i)` (a line of a file, a case of an array). Refuses the batch on any bad case.
fn checked(
    cases: &[CaseArgs],
    relation: &str,
    label: &dyn Fn(usize) -> String,
) -> Result<Vec<ImpactInput>> {
    let mut out = Vec::with_capacity(cases.len());
    let mut bad = Vec::new();
    for (i, a) in cases.iter().enumerate() {
        let depth = Some(a[2]).filter(|x| !x.is_nan());
        let c = impact_case(a[0], a[1], depth, relation, a[3], a[4], a[5]).and_then(|c| {
            if c.speed > 0.0 && c.static_load > 0.0 && c.flat_length > 0.0 {
                Ok(c)
            } else {
                Err(invalid("speed, length and load must be positive"))
            }
        });
        match c {
            Ok(c) => out.push(c),
            Err(e) => bad.push(format!("{}: {e}", label(i))),
        }
    }
    if !bad.is_empty() {
        return Err(invalid(format!(
            "{} bad cases:\n  {}",
            bad.len(),
            bad.join("\n  ")
        )));
    }
    Ok(out)
}

/// KAM for many cases (Python's arrays), checked as `kam predict` checks them; refused
/// outside the calibrated domain unless `extrapolate`. Returns the rows and the domain.
pub fn kam_cases(
    cases: &[CaseArgs],
    relation: &str,
    calibration: Option<&Path>,
    extrapolate: bool,
) -> Result<(Vec<KamRow>, String)> {
    let cal = load_calibration(calibration)?;
    let inputs = checked(cases, relation, &|i| format!("case {i}"))?;
    let rows: Vec<KamRow> = inputs
        .iter()
        .map(|c| KamRow {
            input: *c,
            curve: cal.curve(c),
            in_domain: cal.violations(c).is_empty(),
        })
        .collect();
    if let Some((i, r)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| !r.curve.f_max.is_finite())
    {
        return Err(invalid(format!(
            "case {i}: KAM gives a non-finite force (F_max = {}) at {:.1} km/h, {:.1} mm: far outside its calibrated domain ({})",
            r.curve.f_max,
            r.input.speed * 3.6,
            r.input.flat_length * 1e3,
            cal.domain.describe()
        )));
    }
    let outside = rows.iter().filter(|r| !r.in_domain).count();
    if outside > 0 && !extrapolate {
        return Err(invalid(format!(
            "{outside} of {} cases lie outside the calibrated domain ({}); allow extrapolation to predict anyway",
            rows.len(),
            cal.domain.describe()
        )));
    }
    Ok((rows, cal.domain.describe()))
}
