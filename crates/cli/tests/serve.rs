//! `rcvgrasp serve` on a loopback port: the answer is `detect --out`'s document for every body
//! format; every bad request is a 4xx with a JSON message and the server keeps serving;
//! back-pressure (503), the time limit (504) and a graceful stop on SIGTERM.
mod common;
use common::cli::{demo, BIN};
use common::server::{error_message, get, post, try_post, Server};
use rcvgrasp_core::cloud::io::{encode_npy_f32, load_cloud, LoadOptions};
use std::process::Command;

fn without_timings_and_inputs(mut v: serde_json::Value) -> serde_json::Value {
    v["stats"].as_object_mut().unwrap().remove("timings_ms");
    v.as_object_mut().unwrap().remove("inputs");
    v
}

fn demo_points() -> Vec<[f32; 3]> {
    load_cloud(&demo(), &LoadOptions::default())
        .unwrap()
        .0
        .points
}

fn npy(points: &[[f32; 3]]) -> Vec<u8> {
    let flat: Vec<f32> = points.iter().flatten().copied().collect();
    encode_npy_f32(&[points.len(), 3], &flat)
}

#[test]
fn answers_detects_document_for_each_body_format() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("g.json");
    let cli = Command::new(BIN)
        .arg("detect")
        .arg(demo())
        .args(["--gripper", "franka", "--seed", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(cli.status.success());
    let expected: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let server = Server::start(&[]);
    let (status, health) = get(&server.base, "/health");
    assert_eq!(status, 200, "{health}");
    let ply = std::fs::read(demo()).unwrap();
    let (status, body) = post(&server.base, "/detect?gripper=franka&seed=2", None, &ply);
    assert_eq!(status, 200, "{body}");
    let got: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(got["inputs"][0], "request body (ply)");
    assert_eq!(
        without_timings_and_inputs(got),
        without_timings_and_inputs(expected)
    );

    // The same points as .npy (by content type) and as JSON arrays: the same grasps as each
    // other (the demo is a mesh: its samples carried the faces' normals, so these differ from it).
    let pts = demo_points();
    let (s1, a) = post(
        &server.base,
        "/detect?top=3",
        Some("application/x-npy"),
        &npy(&pts),
    );
    let json = serde_json::to_vec(&serde_json::json!({ "points": pts })).unwrap();
    let (s2, b) = post(
        &server.base,
        "/detect?top=3",
        Some("application/json"),
        &json,
    );
    assert_eq!((s1, s2), (200, 200), "{a} {b}");
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&b).unwrap(),
    );
    assert_eq!(a["grasps"], b["grasps"]);
    assert_eq!(a["grasps"].as_array().unwrap().len(), 3);
    let log = server.log.lock().unwrap().join("\n");
    assert!(log.contains("POST /detect 200"), "{log}");
    assert!(log.contains("detect ") && log.contains(" ms"), "{log}");
}

/// Path and query, content type, body, expected status, part of the expected message.
type Case = (
    &'static str,
    Option<&'static str>,
    Vec<u8>,
    u16,
    &'static str,
);

#[test]
fn bad_requests_are_4xx_with_a_message_and_the_server_keeps_serving() {
    let server = Server::start(&["--max-body-mb", "1"]);
    let ply = std::fs::read(demo()).unwrap();
    let mut nan = demo_points()[..2000].to_vec();
    nan[17][1] = f32::NAN;
    let small = npy(&demo_points()[..20_000]);
    let cases: Vec<Case> = vec![
        (
            "/detect",
            Some("image/png"),
            small.clone(),
            415,
            "unsupported content type `image/png`",
        ),
        (
            "/detect",
            None,
            b"GIF89a....".to_vec(),
            415,
            "cannot tell the body's format",
        ),
        ("/detect", None, Vec::new(), 400, "body is empty"),
        (
            "/detect",
            Some("application/x-ply"),
            ply[..5000].to_vec(),
            400,
            "body (ply)",
        ),
        (
            "/detect",
            None,
            small[..small.len() - 100].to_vec(),
            400,
            "body (npy)",
        ),
        ("/detect", None, npy(&nan), 400, "non-finite"),
        (
            "/detect",
            Some("application/json"),
            br#"{"points": [[1, 2]]}"#.to_vec(),
            400,
            "body (json)",
        ),
        ("/detect", None, npy(&demo_points()), 413, "1 MB limit"), // 1.2 MB
        (
            "/detect?gripper=hand",
            None,
            small.clone(),
            400,
            "unknown gripper `hand`",
        ),
        (
            "/detect?gripper=/etc/passwd",
            None,
            small.clone(),
            400,
            "unknown gripper",
        ),
        (
            "/detect?samples=1",
            None,
            small.clone(),
            400,
            "samples must be in 2..=2000",
        ),
        ("/detect?samples=many", None, small.clone(), 400, "samples"),
        (
            "/detect?speed=fast",
            None,
            small.clone(),
            400,
            "unknown field `speed`",
        ),
        (
            "/detect?format=gif",
            None,
            small.clone(),
            400,
            "unknown format",
        ),
    ];
    for (path, ct, body, status, message) in cases {
        // The server answers 413 from the Content-Length header and closes the connection; a
        // client still writing the oversized body then gets a broken pipe instead of the answer
        // (a race on a loaded machine, as with any server that refuses a large upload early).
        let tries = if status == 413 { 5 } else { 1 };
        let (s, answer) = (0..tries)
            .find_map(|_| try_post(&server.base, path, ct, &body).ok())
            .unwrap_or_else(|| panic!("{path}: no answer in {tries} tries"));
        assert_eq!(s, status, "{path} {ct:?} ({} B): {answer}", body.len());
        let m = error_message(&answer);
        assert!(m.contains(message), "{path} {ct:?}: {m}");
        assert!(!m.contains("rcvgrasp-body-"), "names a temporary file: {m}");
    }
    let (s, answer) = post(&server.base, "/detect?top=2", None, &small);
    assert_eq!(s, 200, "{answer}");
    assert_eq!(get(&server.base, "/health").0, 200);
}

#[test]
fn full_server_answers_503_a_slow_detection_504_and_sigterm_stops_it() {
    let mut server = Server::start(&["--max-concurrent", "1", "--timeout-s", "1"]);
    let ply = std::fs::read(demo()).unwrap();
    // Four million ordered pairs: several seconds on any machine.
    let slow = "/detect?samples=2000&pairing=all-samples&all_pairs=true";
    let base = server.base.clone();
    let body = ply.clone();
    let first = std::thread::spawn(move || post(&base, slow, None, &body));
    // Wait until the first holds the only permit.
    let t = std::time::Instant::now();
    while !get(&server.base, "/health").1.contains("\"busy\":1") {
        assert!(t.elapsed().as_secs() < 30, "the slow request never started");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let (s, answer) = post(&server.base, "/detect", None, &ply);
    assert_eq!(s, 503, "{answer}");
    assert!(error_message(&answer).contains("--max-concurrent 1"));
    let (s, answer) = first.join().unwrap();
    assert_eq!(s, 504, "{answer}");
    assert!(error_message(&answer).contains("1 s limit"));
    let status = server.stop();
    assert!(status.success(), "{status:?}");
    let log = server.log.lock().unwrap().join("\n");
    assert!(log.contains("shutting down"), "{log}");
    assert!(log.contains("POST /detect 503"), "{log}");
}
