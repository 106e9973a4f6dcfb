//! `rcvgrasp serve`: the detector as a long-running HTTP/JSON service. The model is loaded once;
//! `POST /detect` takes a cloud (`.npy`, PLY, PCD or JSON arrays, [`body`]) with `detect`'s
//! options as query parameters ([`query`]) and answers `detect --out`'s JSON; `GET /health`.
//! Bounded everywhere: body size, per-request time, and concurrent detections (503 beyond).
//! Stops gracefully on SIGINT/SIGTERM (requests in flight are answered first). One log line per
//! request on stderr, with its timings.
mod body;
mod error;
mod handlers;
mod query;

use super::ScorerArgs;
use anyhow::Context;
use axum::extract::{DefaultBodyLimit, Request};
use axum::middleware::Next;
use axum::response::Response;
use axum::routing::{get, post};
use axum::Router;
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::{GraspConstraints, PatchSpec};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::Semaphore;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Address to listen on (port 0: any free port, printed at start).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// Default gripper: a preset or a TOML file (requests may name a preset with `gripper=`).
    #[arg(long, default_value = "piper")]
    pub gripper: String,
    /// Detections run at once (1–256; default: the CPU count); more requests get 503.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub max_concurrent: Option<u16>,
    /// Largest request body in MB (1–1 024).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub max_body_mb: u16,
    /// Time limit of one request in seconds (1–3 600): 504 beyond it.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u16).range(1..=3600))]
    pub timeout_s: u16,
    #[command(flatten)]
    pub scorer: ScorerArgs,
}

/// What every request shares.
pub struct State {
    pub scorer: Box<dyn PairScorer + Send>,
    pub gripper: Gripper,
    pub permits: Arc<Semaphore>,
    pub max_concurrent: usize,
    pub max_body_bytes: usize,
    pub timeout: Duration,
}

/// One line per request: method, path, status, total time, and the handler's detail.
async fn log_requests(req: Request, next: Next) -> Response {
    let (method, path) = (req.method().clone(), req.uri().path().to_string());
    let t = Instant::now();
    let r = next.run(req).await;
    let detail = r
        .extensions()
        .get::<handlers::LogDetail>()
        .map(|d| format!(" ({})", d.0))
        .unwrap_or_default();
    eprintln!(
        "{method} {path} {} {:.1} ms{detail}",
        r.status().as_u16(),
        t.elapsed().as_secs_f64() * 1e3
    );
    r
}

pub fn router(state: Arc<State>) -> Router {
    let limit = state.max_body_bytes;
    Router::new()
        .route("/detect", post(handlers::detect))
        .route("/health", get(handlers::health))
        .layer(DefaultBodyLimit::max(limit))
        .layer(axum::middleware::from_fn(log_requests))
        .with_state(state)
}

/// Resolves on SIGINT or SIGTERM.
async fn shutdown_signal() {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .expect("SIGTERM handler");
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term.recv() => {}
    }
    eprintln!("rcvgrasp serve: shutting down (answering the requests in flight)");
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let gripper = Gripper::load(&a.gripper)?;
    let scorer = a
        .scorer
        .build(PatchSpec::default(), GraspConstraints::default())?;
    let max_concurrent = a.max_concurrent.map(usize::from).unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let state = Arc::new(State {
        scorer,
        gripper,
        permits: Arc::new(Semaphore::new(max_concurrent)),
        max_concurrent,
        max_body_bytes: usize::from(a.max_body_mb) << 20,
        timeout: Duration::from_secs(a.timeout_s.into()),
    });
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .max_blocking_threads(max_concurrent + 1)
        .build()
        .context("starting the async runtime")?;
    let timeout = state.timeout;
    let served = rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(a.listen)
            .await
            .with_context(|| format!("cannot listen on {}", a.listen))?;
        eprintln!(
            "rcvgrasp serve: listening on http://{} (scorer {}, gripper {}, {} concurrent, body ≤ {} MB, timeout {} s)",
            listener.local_addr()?,
            state.scorer.name(),
            state.gripper.name,
            max_concurrent,
            a.max_body_mb,
            a.timeout_s
        );
        axum::serve(listener, router(state))
            .with_graceful_shutdown(shutdown_signal())
            .await
            .context("serving")
    });
    // A detection past its time limit may still be running on the blocking pool: give it the
    // limit once more, then leave it (the process ends).
    rt.shutdown_timeout(timeout);
    served
}
