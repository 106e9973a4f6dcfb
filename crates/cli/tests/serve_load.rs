//! Load test of `rcvgrasp serve` on loopback: `RCVGRASP_LOAD_CLIENTS` (4) clients post the bundled
//! demo for `RCVGRASP_LOAD_SECONDS` (20) s; prints throughput, p50/p99 latency, errors and the
//! server's RSS before and after. Bounded in time and count (each client stops after its time,
//! the server on drop). Fails on any error or when the server's memory keeps growing.
mod common;
use common::cli::demo;
use common::server::{post, Server};
use std::time::{Duration, Instant};

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
#[ignore = "load test: 4 clients × 20 s on the demo (CI runs it with --include-ignored)"]
fn load_test_on_the_demo() {
    let clients = env_or("RCVGRASP_LOAD_CLIENTS", 4).clamp(1, 64) as usize;
    let seconds = env_or("RCVGRASP_LOAD_SECONDS", 20).clamp(1, 600);
    let server = Server::start(&["--max-concurrent", &clients.to_string()]);
    let ply = std::fs::read(demo()).unwrap();
    // One request first: the figures are for a warm server (model loaded, pages touched).
    let (s, answer) = post(&server.base, "/detect", None, &ply);
    assert_eq!(s, 200, "{answer}");
    let rss_start = server.rss_kb();
    let until = Instant::now() + Duration::from_secs(seconds);
    let started = Instant::now();
    let runs: Vec<(Vec<f64>, Vec<String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..clients)
            .map(|_| {
                let (base, ply) = (&server.base, &ply);
                scope.spawn(move || {
                    let (mut latencies, mut errors) = (Vec::new(), Vec::new());
                    while Instant::now() < until {
                        let t = Instant::now();
                        let (s, answer) = post(base, "/detect", None, ply);
                        if s == 200 && answer.contains("\"grasps\"") {
                            latencies.push(t.elapsed().as_secs_f64() * 1e3);
                        } else {
                            errors.push(format!("{s}: {answer}"));
                        }
                    }
                    (latencies, errors)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let wall = started.elapsed().as_secs_f64();
    let rss_end = server.rss_kb();
    let mut latencies: Vec<f64> = runs.iter().flat_map(|r| r.0.clone()).collect();
    let errors: Vec<String> = runs.iter().flat_map(|r| r.1.clone()).collect();
    latencies.sort_by(f64::total_cmp);
    let pct = |p: f64| latencies[((latencies.len() - 1) as f64 * p).round() as usize];
    println!(
        "load test: {clients} clients, {wall:.1} s: {} requests, {:.2} req/s, p50 {:.0} ms, p99 {:.0} ms, {} errors; server RSS {:.1} MB at start, {:.1} MB at end",
        latencies.len(),
        latencies.len() as f64 / wall,
        pct(0.5),
        pct(0.99),
        errors.len(),
        rss_start as f64 / 1024.0,
        rss_end as f64 / 1024.0
    );
    assert!(
        errors.is_empty(),
        "{} errors, first: {}",
        errors.len(),
        errors[0]
    );
    assert!(latencies.len() >= clients, "every client got an answer");
    // Each detection's memory is freed after its answer: the peak of `clients` detections at
    // once is the bound, not the request count.
    assert!(
        rss_end < rss_start + 300 * 1024 * clients as u64,
        "RSS grew from {rss_start} kB to {rss_end} kB"
    );
}
