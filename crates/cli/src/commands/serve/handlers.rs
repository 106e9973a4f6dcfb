//! The routes: `POST /detect` (a cloud in, `detect --out`'s JSON out) and `GET /health`.
//! Detection runs on the blocking pool under a permit taken without waiting: when every permit is
//! out the answer is 503 at once (back-pressure), never a queue that grows without bound.
use super::body;
use super::error::ApiError;
use super::query::Params;
use super::State;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, QueryRejection};
use axum::extract::Query;
use axum::http::{header, HeaderMap};
use axum::response::{IntoResponse, Response};
use axum::Json;
use rcvgrasp_core::detect::output::GraspReport;
use std::sync::Arc;
use std::time::Instant;

/// What the request log line adds after the status (see [`super::log_requests`]).
#[derive(Clone)]
pub struct LogDetail(pub String);

pub async fn health(axum::extract::State(s): axum::extract::State<Arc<State>>) -> Response {
    let busy = s.max_concurrent - s.permits.available_permits();
    Json(serde_json::json!({
        "status": "ok",
        "scorer": s.scorer.name(),
        "gripper": s.gripper.name,
        "max_concurrent": s.max_concurrent,
        "busy": busy,
    }))
    .into_response()
}

pub async fn detect(
    axum::extract::State(s): axum::extract::State<Arc<State>>,
    query: Result<Query<Params>, QueryRejection>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let Query(params) = query.map_err(|e| ApiError::bad_request(e.body_text()))?;
    let body = body.map_err(|e| match e.status().as_u16() {
        413 => ApiError::new(
            413,
            format!(
                "the body is larger than the server's {} MB limit (--max-body-mb)",
                s.max_body_bytes >> 20
            ),
        ),
        status => ApiError::new(status, format!("request body: {}", e.body_text())),
    })?;
    let req = params.check(&s.gripper)?;
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok());
    let format = match req.format {
        Some(f) => f,
        None => body::format(content_type, &body)?,
    };
    let permit = s.permits.clone().try_acquire_owned().map_err(|_| {
        ApiError::new(
            503,
            format!(
                "busy: {} detections running (--max-concurrent {}); retry later",
                s.max_concurrent, s.max_concurrent
            ),
        )
    })?;
    let state = s.clone();
    let bytes = body.len();
    let job = tokio::task::spawn_blocking(move || {
        // The permit lives as long as the work, even after a timeout answered the client.
        let _permit = permit;
        let t = Instant::now();
        let (cloud, warnings) = body::decode(format, &body, &req.load)?;
        let parse_ms = t.elapsed().as_secs_f64() * 1e3;
        let points = cloud.points.len();
        let t = Instant::now();
        let d = req
            .detect
            .run(cloud, &req.gripper, state.scorer.as_ref())
            .map_err(|e| ApiError::bad_request(super::error::chain(&e)))?;
        let detect_ms = t.elapsed().as_secs_f64() * 1e3;
        let report = GraspReport::new(
            "input".into(),
            vec![format!("request body ({})", format.name())],
            state.scorer.name().to_string(),
            &req.gripper,
            &d.grasps,
            &d.stats,
        );
        let json = serde_json::to_vec_pretty(&report)
            .map_err(|e| ApiError::internal(format!("cannot encode the answer: {e}")))?;
        let detail = format!(
            "{bytes} B {}, {points} points, parse {parse_ms:.1} ms, detect {detect_ms:.1} ms, {} grasps{}",
            format.name(),
            d.grasps.len(),
            warnings
                .iter()
                .map(|w| format!("; warning: {w}"))
                .collect::<String>()
        );
        Ok::<_, ApiError>((json, detail))
    });
    let (json, detail) = tokio::time::timeout(s.timeout, job)
        .await
        .map_err(|_| {
            ApiError::new(
                504,
                format!(
                    "detection took longer than the server's {} s limit (--timeout-s)",
                    s.timeout.as_secs()
                ),
            )
        })?
        .map_err(|e| ApiError::internal(format!("detection failed: {e}")))??;
    let mut r = ([(header::CONTENT_TYPE, "application/json")], json).into_response();
    r.extensions_mut().insert(LogDetail(detail));
    Ok(r)
}
