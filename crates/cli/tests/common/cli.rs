//! Running the `rcvgrasp` binary from the integration tests.
#![allow(dead_code)] // each test file uses part of it
use std::ffi::OsStr;
use std::fmt::Debug;
use std::path::PathBuf;
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_rcvgrasp");

/// The bundled demo cloud.
pub fn demo() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/demo/006_mustard_bottle.ply"
    ))
}

/// Runs `cmd`, which must succeed (its stderr is the failure message), and returns its output.
pub fn succeeded(cmd: &mut Command) -> Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs the binary with `args` and checks the failure: exit ≠ 0, no panic, `expect` in the
/// message.
pub fn refused<S: AsRef<OsStr> + Debug>(args: &[S], expect: &str) {
    let out = Command::new(BIN).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(
        err.contains(expect),
        "{args:?}: expected `{expect}` in: {err}"
    );
}
