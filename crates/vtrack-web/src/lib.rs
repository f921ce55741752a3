//! The fleet on a screen: `vtrack wayside serve`, a read-only HTTP server over a wheel store
//! (issue 25). Pages — the ranked wheels, a wheel, the stations — and a JSON API behind each
//! (`/api/wheels`, `/api/wheel/ID`, `/api/stations`, `/api/status`), all read through
//! `vtrack_app::fleet`, the workflows the CLI and Python call. Charts are the project's own
//! SVG plots, drawn on the server: a page needs nothing beyond this server.
//!
//! Safe by default: the server binds loopback unless told otherwise, and any other address
//! needs a bearer token (compared in constant time; a request without it gets 401). Nothing
//! writes: the store is opened query-only, every query is parameterised, only GET and HEAD are
//! served, unknown paths are 404, malformed parameters 400 naming the parameter, a request
//! line over 4 KiB is refused (414) and a page holds at most 500 rows. The HTTP parsing,
//! connections and timeouts are hyper's (through axum, on tokio); each request's store work
//! runs on the blocking pool, so a slow or dropped client holds only its own connection.

mod html;
mod params;
mod routes;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use vtrack_app::fleet::{EstimateSettings, MethodFiles};
use vtrack_app::{Error, Result};

/// What `vtrack wayside serve` takes.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The store (an SQLite file written by `vtrack wayside ingest`).
    pub db: PathBuf,
    pub addr: SocketAddr,
    /// The bearer token every request must carry (required off loopback).
    pub token: Option<String>,
    /// How a wheel's estimate over time is computed (as `vtrack wayside wheel`).
    pub settings: EstimateSettings,
    pub method: MethodFiles,
}

/// The default address: loopback, port 8350.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8350";

/// Most rows a page or an API call returns.
pub const MAX_ROWS: usize = 500;

/// The shortest token accepted.
const MIN_TOKEN: usize = 16;

impl ServeOptions {
    /// Checks the options before anything binds: an address off loopback needs a token; a
    /// token is at least 16 visible ASCII characters; the store opens.
    pub fn check(&self) -> Result<()> {
        if !self.addr.ip().is_loopback() && self.token.is_none() {
            return Err(Error::option(
                "addr",
                self.addr.to_string(),
                "a loopback address (127.0.0.1, [::1]); any other needs --token-file",
            ));
        }
        if let Some(t) = &self.token {
            if t.len() < MIN_TOKEN || !t.bytes().all(|b| b.is_ascii_graphic()) {
                return Err(Error::option(
                    "token_file",
                    format!("a token of {} characters", t.len()),
                    format!("at least {MIN_TOKEN} visible ASCII characters"),
                ));
            }
        }
        self.settings.options()?;
        routes::open_store(&self.db)?;
        Ok(())
    }
}

/// Reads a token file: its first line, trimmed.
pub fn read_token(path: &std::path::Path) -> Result<String> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    Ok(text.lines().next().unwrap_or("").trim().to_string())
}

/// Serves until `stop` is raised (Ctrl-C, SIGTERM), then finishes the requests under way and
/// returns. `ready` is called with the address bound (port 0 picks a free one).
pub fn serve(
    o: &ServeOptions,
    stop: Arc<AtomicBool>,
    ready: impl FnOnce(SocketAddr) + Send,
) -> Result<()> {
    o.check()?;
    let state = Arc::new(routes::State::new(o)?);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(16)
        .enable_all()
        .build()
        .map_err(|e| Error::invalid(format!("the server's runtime: {e}")))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(o.addr).await.map_err(|e| {
            Error::option(
                "addr",
                o.addr.to_string(),
                format!("an address this machine can bind ({e})"),
            )
        })?;
        let bound = listener
            .local_addr()
            .map_err(|e| Error::invalid(format!("the bound address: {e}")))?;
        ready(bound);
        let app = axum::Router::new()
            .fallback(routes::handle)
            .with_state(state);
        let raised = stop.clone();
        let stopped = async move {
            while !raised.load(Ordering::SeqCst) {
                tokio::time::sleep(std::time::Duration::from_millis(100)).await;
            }
        };
        let server = tokio::spawn(async move {
            axum::serve(listener, app)
                .with_graceful_shutdown(stopped)
                .await
        });
        // Once stopped, the requests under way get a few seconds to finish; a client that
        // keeps its connection open does not hold the server past them.
        while !stop.load(Ordering::SeqCst) && !server.is_finished() {
            tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        }
        match tokio::time::timeout(GRACE, server).await {
            Ok(Ok(Err(e))) => Err(Error::invalid(format!("the server stopped: {e}"))),
            _ => Ok(()),
        }
    })
}

/// How long the requests under way may take to finish once the server is stopped.
const GRACE: std::time::Duration = std::time::Duration::from_secs(3);

/// Compares two byte strings in time that depends on their lengths only.
fn same_secret(a: &[u8], b: &[u8]) -> bool {
    let mut diff = (a.len() ^ b.len()) as u8 | u8::from(a.len() != b.len());
    for (i, x) in a.iter().enumerate() {
        diff |= x ^ b.get(i % b.len().max(1)).copied().unwrap_or(0);
    }
    diff == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secrets_compare_equal_only_when_equal() {
        assert!(same_secret(b"abcdefghijklmnop", b"abcdefghijklmnop"));
        assert!(!same_secret(b"abcdefghijklmnop", b"abcdefghijklmnoq"));
        assert!(!same_secret(b"abcdefghijklmnop", b"abcdefghijklmno"));
        assert!(!same_secret(b"abcdefghijklmnop", b""));
        assert!(!same_secret(b"", b"abcdefghijklmnop"));
    }
}
