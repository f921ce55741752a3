//! The server's one handler: method, size and token checks, then the route — pages
//! (`/`, `/wheel/ID`, `/stations`) and their JSON (`/api/...`) — worked on the blocking pool
//! with a pooled query-only store.

use crate::params::{self, Bad};
use crate::{html, same_secret, ServeOptions, MAX_ROWS};
use axum::body::Body;
use axum::extract::State as Shared;
use axum::http::{header, HeaderValue, Method, Request, StatusCode};
use axum::response::Response;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use vtrack_app::fleet::{self, LoadedMethod, MethodFiles, WheelsQuery};
use vtrack_app::{Error, Kind, Result};
use vtrack_wayside::fleet::{time, FleetOptions};
use vtrack_wayside::store::{Status, Store};

/// The longest request target (path and query) served.
const MAX_TARGET: usize = 4096;
/// The rule sets a wheel's alarms may be filtered by.
pub const RULES: [&str; 3] = ["fra", "trafikverket", "ratio3"];
/// The orders of the ranked wheels.
pub const ORDERS: [&str; 5] = ["p_cfr", "p_limit", "p_flat", "median", "last_seen"];
/// The ranked wheels' parameters.
pub const WHEELS_PARAMS: [&str; 7] = [
    "order",
    "station",
    "vehicle",
    "rule",
    "min_p_flat",
    "limit",
    "offset",
];

/// Opens the store query-only.
pub fn open_store(db: &Path) -> Result<Store> {
    Store::open_read_only(db).map_err(|e| Error::invalid(e.to_string()))
}

/// What every request shares.
pub struct State {
    db: PathBuf,
    token: Option<Vec<u8>>,
    options: FleetOptions,
    method_files: MethodFiles,
    /// Idle query-only connections.
    pool: Mutex<Vec<Store>>,
    /// The method of the store's last estimate, with the text it was loaded from.
    method: Mutex<Option<(Option<String>, Arc<LoadedMethod>)>>,
    /// The store's counts, recounted at most every few seconds.
    status: Mutex<Option<(Instant, Status)>>,
}

impl State {
    pub fn new(o: &ServeOptions) -> Result<State> {
        let first = open_store(&o.db)?;
        vtrack_wayside::fleet::estimate::prepare();
        Ok(State {
            db: o.db.clone(),
            token: o.token.as_ref().map(|t| t.as_bytes().to_vec()),
            options: o.settings.options()?,
            method_files: o.method.clone(),
            pool: Mutex::new(vec![first]),
            method: Mutex::new(None),
            status: Mutex::new(None),
        })
    }

    /// Runs `f` with a store from the pool (a new one when all are busy).
    fn with_store<T>(&self, f: impl FnOnce(&Store) -> Result<T>) -> Result<T> {
        let taken = self.pool.lock().ok().and_then(|mut p| p.pop());
        let store = match taken {
            Some(s) => s,
            None => open_store(&self.db)?,
        };
        let out = f(&store);
        if let Ok(mut p) = self.pool.lock() {
            if p.len() < 16 {
                p.push(store);
            }
        }
        out
    }

    /// The method of the store's last estimate (loaded again when a new estimate stored
    /// another table).
    fn method(&self, store: &Store) -> Result<Arc<LoadedMethod>> {
        let text = if self.method_files.table.is_some() {
            None
        } else {
            store
                .force_table()
                .map_err(|e| Error::invalid(e.to_string()))?
        };
        if let Ok(m) = self.method.lock() {
            if let Some((t, loaded)) = m.as_ref() {
                if *t == text {
                    return Ok(loaded.clone());
                }
            }
        }
        let loaded = Arc::new(fleet::load_method(&self.method_files, Some(store))?);
        if let Ok(mut m) = self.method.lock() {
            *m = Some((text, loaded.clone()));
        }
        Ok(loaded)
    }

    fn status(&self, store: &Store) -> Result<Status> {
        if let Ok(s) = self.status.lock() {
            if let Some((at, st)) = s.as_ref() {
                if at.elapsed() < Duration::from_secs(5) {
                    return Ok(st.clone());
                }
            }
        }
        let st = store.status().map_err(|e| Error::invalid(e.to_string()))?;
        if let Ok(mut s) = self.status.lock() {
            *s = Some((Instant::now(), st.clone()));
        }
        Ok(st)
    }
}

/// A finished answer.
pub struct Reply {
    status: StatusCode,
    content_type: &'static str,
    body: String,
}

impl Reply {
    fn html(body: String) -> Reply {
        Reply {
            status: StatusCode::OK,
            content_type: "text/html; charset=utf-8",
            body,
        }
    }

    fn json(v: &Value) -> Reply {
        Reply {
            status: StatusCode::OK,
            content_type: "application/json",
            body: v.to_string(),
        }
    }

    /// An error: JSON for the API, a small page otherwise.
    fn error(status: StatusCode, api: bool, parameter: Option<&str>, message: &str) -> Reply {
        if api {
            Reply {
                status,
                content_type: "application/json",
                body: json!({ "error": message, "parameter": parameter }).to_string(),
            }
        } else {
            Reply {
                status,
                content_type: "text/html; charset=utf-8",
                body: html::error_page(status.as_u16(), message),
            }
        }
    }

    fn into_response(self, head: bool) -> Response {
        let len = self.body.len();
        let mut r = Response::new(if head {
            Body::empty()
        } else {
            Body::from(self.body)
        });
        *r.status_mut() = self.status;
        let h = r.headers_mut();
        h.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static(self.content_type),
        );
        h.insert(header::CONTENT_LENGTH, HeaderValue::from(len));
        h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
        h.insert(
            "x-content-type-options",
            HeaderValue::from_static("nosniff"),
        );
        // The pages load nothing: no script, no resource from anywhere.
        h.insert(
            "content-security-policy",
            HeaderValue::from_static(
                "default-src 'none'; style-src 'unsafe-inline'; img-src data:; form-action 'self'; base-uri 'none'; frame-ancestors 'none'",
            ),
        );
        r
    }
}

/// Every request: checks, then the route on the blocking pool.
pub async fn handle(Shared(state): Shared<Arc<State>>, req: Request<Body>) -> Response {
    let head = req.method() == Method::HEAD;
    let api = req.uri().path().starts_with("/api/");
    if req.method() != Method::GET && !head {
        let mut r = Reply::error(
            StatusCode::METHOD_NOT_ALLOWED,
            api,
            None,
            "only GET and HEAD: this server writes nothing",
        )
        .into_response(false);
        r.headers_mut()
            .insert(header::ALLOW, HeaderValue::from_static("GET, HEAD"));
        return r;
    }
    let target = req.uri().path_and_query().map_or(0, |p| p.as_str().len());
    if target > MAX_TARGET {
        return Reply::error(
            StatusCode::URI_TOO_LONG,
            api,
            None,
            &format!("a request target of {target} bytes: at most {MAX_TARGET}"),
        )
        .into_response(head);
    }
    let has_body = req
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.trim() != "0")
        || req.headers().contains_key(header::TRANSFER_ENCODING);
    if has_body {
        return Reply::error(
            StatusCode::PAYLOAD_TOO_LARGE,
            api,
            None,
            "a request body: this server takes none",
        )
        .into_response(head);
    }
    if let Some(token) = &state.token {
        let given = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .unwrap_or("");
        if !same_secret(given.as_bytes(), token) {
            let mut r = Reply::error(
                StatusCode::UNAUTHORIZED,
                api,
                None,
                "a bearer token is required (Authorization: Bearer ...)",
            )
            .into_response(head);
            r.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"vtrack\""),
            );
            return r;
        }
    }
    let path = req.uri().path().to_string();
    let query = req.uri().query().map(str::to_string);
    let worker = state.clone();
    let reply = tokio::task::spawn_blocking(move || route(&worker, &path, query.as_deref()))
        .await
        .unwrap_or_else(|_| {
            Reply::error(
                StatusCode::INTERNAL_SERVER_ERROR,
                api,
                None,
                "the request failed inside the server",
            )
        });
    reply.into_response(head)
}

/// The route of a path.
fn route(state: &State, path: &str, query: Option<&str>) -> Reply {
    let api = path.starts_with("/api/");
    let segments: Vec<&str> = path.trim_start_matches('/').split('/').collect();
    let answer = match segments.as_slice() {
        [""] => ranked(state, query, false),
        ["api", "wheels"] => ranked(state, query, true),
        ["wheel", id] => wheel(state, id, query, false),
        ["api", "wheel", id] => wheel(state, id, query, true),
        ["stations"] => stations(state, query, false),
        ["api", "stations"] => stations(state, query, true),
        ["api", "status"] => status(state, query),
        _ => Err(Failure::NotFound(format!(
            "no page at {}",
            html::esc_text(path)
        ))),
    };
    match answer {
        Ok(r) => r,
        Err(Failure::Bad(Bad(p, why))) => Reply::error(
            StatusCode::BAD_REQUEST,
            api,
            Some(&p),
            &format!("parameter {p}: {why}"),
        ),
        Err(Failure::NotFound(m)) => Reply::error(StatusCode::NOT_FOUND, api, None, &m),
        Err(Failure::App(e)) => {
            let status = match e.kind {
                Kind::Invalid | Kind::Usage => StatusCode::BAD_REQUEST,
                _ => StatusCode::INTERNAL_SERVER_ERROR,
            };
            let msg = e.message(vtrack_app::Spelling::Keyword);
            Reply::error(
                status,
                api,
                e.option.as_ref().map(|o| o.name.as_str()),
                msg.trim(),
            )
        }
    }
}

enum Failure {
    Bad(Bad),
    NotFound(String),
    App(Error),
}

impl From<Bad> for Failure {
    fn from(b: Bad) -> Self {
        Failure::Bad(b)
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::App(e)
    }
}

/// The ranked wheels' query from the parameters.
pub fn wheels_query(
    q: &std::collections::BTreeMap<String, String>,
) -> std::result::Result<WheelsQuery, Bad> {
    let rule = params::name(q, "rule")?;
    if let Some(r) = &rule {
        if !RULES.contains(&r.as_str()) {
            return Err(Bad(
                "rule".into(),
                format!("'{r}': one of {}", RULES.join(", ")),
            ));
        }
    }
    Ok(WheelsQuery {
        order: params::choice(q, "order", "p_cfr", &ORDERS)?,
        station: params::name(q, "station")?,
        vehicle: params::name(q, "vehicle")?,
        rule,
        min_p_flat: params::number(q, "min_p_flat", 0.0, 0.0, 1.0)?,
        limit: params::count(q, "limit", 100, 1, MAX_ROWS)?,
        offset: params::count(q, "offset", 0, 0, 100_000_000)?,
    })
}

fn ranked(state: &State, query: Option<&str>, api: bool) -> std::result::Result<Reply, Failure> {
    let q = params::query(query, &WHEELS_PARAMS)?;
    let wq = wheels_query(&q)?;
    state
        .with_store(|store| {
            let (rows, total) = fleet::wheels(store, &wq)?;
            if api {
                return Ok(Reply::json(&json!({
                    "total": total,
                    "offset": wq.offset,
                    "limit": wq.limit,
                    "order": wq.order,
                    "wheels": rows,
                })));
            }
            let st = state.status(store)?;
            Ok(Reply::html(html::ranked_page(&wq, &rows, total, &st)))
        })
        .map_err(Failure::App)
}

fn wheel(
    state: &State,
    raw_id: &str,
    query: Option<&str>,
    api: bool,
) -> std::result::Result<Reply, Failure> {
    params::query(query, &[])?;
    let id = params::decode(raw_id, false)
        .filter(|s| !s.is_empty() && s.len() <= 200)
        .ok_or_else(|| {
            Bad(
                "wheel".into(),
                "not a wheel id (percent-encoded UTF-8, 1–200 bytes)".into(),
            )
        })?;
    let found = state.with_store(|store| {
        if store
            .wheel_passages(&id)
            .map_err(|e| Error::invalid(e.to_string()))?
            .is_empty()
        {
            return Ok(None);
        }
        let loaded = state.method(store)?;
        let d = fleet::wheel_with(store, &id, &state.options, &loaded)?;
        let st = state.status(store)?;
        Ok(Some((d, st)))
    })?;
    let Some((d, st)) = found else {
        return Err(Failure::NotFound(format!(
            "no wheel {} in the store",
            html::esc_text(&id)
        )));
    };
    if api {
        return Ok(Reply::json(&wheel_json(&d)));
    }
    Ok(Reply::html(html::wheel_page(&d, &st)))
}

fn wheel_json(d: &fleet::WheelDetail) -> Value {
    let mm = |v: f64| v.is_finite().then_some(v * 1e3);
    let est = |w: &vtrack_wayside::fleet::WheelEstimate| {
        json!({
            "time": time::format(w.last_seen),
            "passages": w.passages,
            "p_flat": w.p_flat,
            "flat_length_mm": mm(w.median),
            "flat_length_lo_mm": mm(w.lo),
            "flat_length_hi_mm": mm(w.hi),
            "p_cfr_215_103f": w.p_cfr,
            "p_limit": w.p_limit,
            "p_growing": w.p_growing,
            "flat_depth_mm": mm(w.depth),
        })
    };
    json!({
        "wheel": d.wheel,
        "current": d.current().map(est),
        "alarms": d.alarms,
        "events": d.events.iter().map(|e| json!({
            "time": time::format(e.time),
            "event": e.kind.name(),
        })).collect::<Vec<_>>(),
        "passages": d.passages.iter().zip(&d.use_of).map(|(p, u)| json!({
            "time": time::format(p.time),
            "station": p.station,
            "speed_kmh": p.speed * 3.6,
            "peak_kn": p.peak * 1e-3,
            "static_kn": p.static_force * 1e-3,
            "wheel_radius_m": p.radius,
            "use": u,
        })).collect::<Vec<_>>(),
        "estimate": d.over_time.iter().map(est).collect::<Vec<_>>(),
    })
}

fn stations(state: &State, query: Option<&str>, api: bool) -> std::result::Result<Reply, Failure> {
    params::query(query, &[])?;
    let (st, status) =
        state.with_store(|store| Ok((fleet::stations(store)?, state.status(store)?)))?;
    if api {
        let day = |d: &vtrack_wayside::fleet::drift::StationDay| {
            json!({
                "station": d.station,
                "day": time::date(d.day),
                "shift": d.shift,
                "se": d.se,
                "train_passages": d.passages,
                "cusum_up": d.up,
                "cusum_down": d.down,
            })
        };
        return Ok(Reply::json(&json!({
            "stations": st.factors.iter().map(|f| {
                let alarm = st.alarms.iter().find(|a| a.station == f.station);
                json!({
                    "station": f.station,
                    "factor": f.factor,
                    "factor_lo": f.lo,
                    "factor_hi": f.hi,
                    "tying_passages": f.tied_passages,
                    "round_offset": f.round_offset,
                    "drift": alarm.map(|a| a.direction),
                    "drift_start": alarm.map(|a| time::date(a.start)),
                    "drift_flagged": alarm.map(|a| time::date(a.flagged)),
                })
            }).collect::<Vec<_>>(),
            "days": st.days.iter().map(day).collect::<Vec<_>>(),
        })));
    }
    Ok(Reply::html(html::stations_page(&st, &status)))
}

fn status(state: &State, query: Option<&str>) -> std::result::Result<Reply, Failure> {
    params::query(query, &[])?;
    let st = state.with_store(|store| state.status(store))?;
    Ok(Reply::json(&json!({
        "passages": st.passages,
        "wheels": st.wheels,
        "wheels_estimated": st.estimated,
        "events": st.events,
        "last_ingest": st.last_ingest.as_ref().map(|(file, at)| json!({
            "file": file,
            "time": time::format(*at),
        })),
    })))
}
