//! A `rcvgrasp serve` child process on a free loopback port for the server tests: started with
//! `--listen 127.0.0.1:0`, its address read from the start line, stopped by SIGTERM on drop.
#![allow(dead_code)] // each test file uses part of it
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::cli::BIN;

pub struct Server {
    child: Option<Child>,
    pub base: String,
    /// Every stderr line so far (the request log).
    pub log: Arc<Mutex<Vec<String>>>,
}

impl Server {
    /// Starts `rcvgrasp serve --listen 127.0.0.1:0 EXTRA…` and waits for it to listen.
    pub fn start(extra: &[&str]) -> Server {
        let mut child = Command::new(BIN)
            .args(["serve", "--listen", "127.0.0.1:0"])
            .args(extra)
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("start rcvgrasp serve");
        let stderr = child.stderr.take().unwrap();
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        let sink = log.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(rest) = line.split("listening on http://").nth(1) {
                    let addr = rest.split_whitespace().next().unwrap_or("").to_string();
                    let _ = tx.send(addr);
                }
                sink.lock().unwrap().push(line);
            }
        });
        let addr = rx
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("the server did not start: {:?}", log.lock().unwrap()));
        Server {
            child: Some(child),
            base: format!("http://{addr}"),
            log,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().unwrap().id()
    }

    /// SIGTERM, then waits (SIGKILL after 60 s): the exit status.
    pub fn stop(&mut self) -> ExitStatus {
        let mut child = self.child.take().expect("running");
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        let t = Instant::now();
        loop {
            if let Some(s) = child.try_wait().unwrap() {
                return s;
            }
            if t.elapsed() > Duration::from_secs(60) {
                let _ = child.kill();
                return child.wait().unwrap();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// `VmRSS` of the server in kB (/proc/PID/status).
    pub fn rss_kb(&self) -> u64 {
        let s = std::fs::read_to_string(format!("/proc/{}/status", self.pid())).unwrap();
        s.lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .expect("VmRSS in /proc/PID/status")
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if self.child.is_some() {
            self.stop();
        }
    }
}

/// `POST base+path_and_query` with `body`: the status and the body (errors included).
pub fn post(
    base: &str,
    path_and_query: &str,
    content_type: Option<&str>,
    body: &[u8],
) -> (u16, String) {
    try_post(base, path_and_query, content_type, body).unwrap_or_else(|e| panic!("{e}"))
}

/// [`post`], with a transport failure returned instead of a panic.
pub fn try_post(
    base: &str,
    path_and_query: &str,
    content_type: Option<&str>,
    body: &[u8],
) -> Result<(u16, String), String> {
    let mut req = ureq::post(&format!("{base}{path_and_query}")).timeout(Duration::from_secs(300));
    if let Some(t) = content_type {
        req = req.set("Content-Type", t);
    }
    answer(req.send_bytes(body))
}

pub fn get(base: &str, path: &str) -> (u16, String) {
    answer(ureq::get(&format!("{base}{path}")).call()).unwrap_or_else(|e| panic!("{e}"))
}

fn answer(r: Result<ureq::Response, ureq::Error>) -> Result<(u16, String), String> {
    match r {
        Ok(r) => Ok((r.status(), r.into_string().unwrap())),
        Err(ureq::Error::Status(code, r)) => Ok((code, r.into_string().unwrap())),
        Err(e) => Err(format!("transport error: {e}")),
    }
}

/// The `error` message of a JSON error answer.
pub fn error_message(body: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(body)
        .unwrap_or_else(|e| panic!("error answers are JSON, got {body:?}: {e}"));
    v["error"].as_str().expect("an `error` string").to_string()
}
