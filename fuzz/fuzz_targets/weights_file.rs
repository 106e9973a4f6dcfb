//! Weights files: any bytes either load as a valid network or give an error, never a panic, an
//! endless loop or a huge allocation (the header's sizes are validated before any tensor).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = rcvgrasp_model::LearnedScorer::from_bytes(data, "fuzz input");
});
