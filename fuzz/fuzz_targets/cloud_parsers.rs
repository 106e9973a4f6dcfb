//! Feeds arbitrary bytes to every cloud/mesh/depth parser through the file path the CLI uses.
//! The first byte picks the format. A parser may refuse the input; it must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rcvgrasp_core::cloud::io::{load_cloud, load_depth, parse_intrinsics, Intrinsics, LoadOptions};

const EXTENSIONS: [&str; 6] = ["ply", "pcd", "npy", "obj", "stl", "png"];

fuzz_target!(|data: &[u8]| {
    let Some((&selector, body)) = data.split_first() else {
        return;
    };
    let ext = EXTENSIONS[selector as usize % EXTENSIONS.len()];
    let path = std::env::temp_dir().join(format!("rcvgrasp-fuzz-{}.{ext}", std::process::id()));
    if std::fs::write(&path, body).is_err() {
        return;
    }
    let opts = LoadOptions {
        mesh_samples: 200,
        ..Default::default()
    };
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0);
    match ext {
        "png" => {
            let _ = load_depth(&path, k);
        }
        _ => {
            let _ = load_cloud(&path, &opts);
        }
    }
    if let Ok(text) = std::str::from_utf8(body) {
        let _ = parse_intrinsics(text);
    }
    let _ = std::fs::remove_file(&path);
});
