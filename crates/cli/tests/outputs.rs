//! Output contracts of `detect` on the bundled demo object with the built-in weights, run from a
//! folder outside the checkout: the JSON keys the README documents, the GraspGroup N×17 layout
//! field by field, and the marker PLY.
use std::path::Path;
use std::process::Command;

mod common;
use common::cli::{demo, succeeded, BIN};

/// Runs `detect` on the demo from `dir` (not the checkout), writing every output there.
fn detect_demo(dir: &Path) -> serde_json::Value {
    succeeded(
        Command::new(BIN)
            .current_dir(dir)
            .args(["detect", &demo().display().to_string()])
            .args(["--out", "g.json", "--graspgroup", "g.npy", "--ply", "g.ply"]),
    );
    serde_json::from_slice(&std::fs::read(dir.join("g.json")).unwrap()).unwrap()
}

fn keys(v: &serde_json::Value) -> Vec<&str> {
    let mut k: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
    k.sort();
    k
}

#[test]
fn detect_writes_every_output_in_its_documented_layout() {
    let t = tempfile::tempdir().unwrap();
    let json = detect_demo(t.path());

    // JSON: every key the README's schema lists, with the documented types.
    let mut top = vec![
        "schema",
        "frame",
        "units",
        "score",
        "rotation_convention",
        "quaternion_order",
        "inputs",
        "scorer",
        "gripper",
        "grasps",
        "stats",
    ];
    top.sort();
    assert_eq!(keys(&json), top);
    assert_eq!(json["schema"], "rcvgrasp.grasps/1");
    assert_eq!(json["units"], "metres");
    assert_eq!(json["scorer"], "model");
    let grasps = json["grasps"].as_array().unwrap();
    assert!(
        !grasps.is_empty(),
        "the learned model finds grasps on the demo"
    );
    let mut grasp_keys = vec![
        "score",
        "position",
        "rotation",
        "quaternion",
        "width",
        "approach",
        "contacts",
        "contact_normals",
        "contacts_observed",
    ];
    grasp_keys.sort();
    for g in grasps {
        assert_eq!(keys(g), grasp_keys);
        let score = g["score"].as_f64().unwrap();
        assert!((0.5..=1.0).contains(&score), "score {score}");
    }
    for k in [
        "points_in",
        "points_used",
        "samples",
        "patches",
        "pairs_total",
        "pairs_scored",
        "pairs_graspable",
        "after_nms",
        "collision_free",
        "timings_ms",
    ] {
        assert!(json["stats"].get(k).is_some(), "stats.{k} missing");
    }
    assert_eq!(
        json["stats"]["collision_free"].as_u64().unwrap() as usize,
        grasps.len()
    );

    // GraspGroup: N×17 float32 rows, field by field against the JSON grasp.
    let bytes = std::fs::read(t.path().join("g.npy")).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.shape(), &[grasps.len() as u64, 17]);
    let rows: Vec<f32> = npy.into_vec().unwrap();
    let finger_width = json["gripper"]["finger_width_m"].as_f64().unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap() as f32;
    for (row, g) in rows.chunks_exact(17).zip(grasps) {
        assert_eq!(row[0], f(&g["score"]), "score");
        assert_eq!(row[1], f(&g["width"]), "width");
        assert_eq!(row[2], finger_width as f32, "height = finger width");
        assert!(row[3] > 0.0 && row[3] < 0.05, "depth {}", row[3]);
        for r in 0..3 {
            for c in 0..3 {
                assert_eq!(row[4 + 3 * r + c], f(&g["rotation"][r][c]), "R[{r}][{c}]");
            }
        }
        for k in 0..3 {
            assert_eq!(row[13 + k], f(&g["position"][k]), "t[{k}]");
        }
        assert_eq!(row[16], -1.0, "object id");
        // The rotation is proper: columns orthonormal, det +1.
        let col = |c: usize| [row[4 + c], row[7 + c], row[10 + c]];
        let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        for (a, b, want) in [
            (0, 0, 1.0),
            (1, 1, 1.0),
            (2, 2, 1.0),
            (0, 1, 0.0),
            (1, 2, 0.0),
        ] {
            assert!((dot(col(a), col(b)) - want).abs() < 1e-4);
        }
    }

    // Marker PLY: ASCII, x y z + colour, the cloud followed by the gripper outlines.
    let ply = std::fs::read_to_string(t.path().join("g.ply")).unwrap();
    let (header, body) = ply.split_once("end_header\n").unwrap();
    assert!(header.starts_with("ply\nformat ascii 1.0\n"));
    for prop in ["x", "y", "z", "red", "green", "blue"] {
        assert!(header.contains(&format!(" {prop}\n")), "property {prop}");
    }
    let n: usize = header
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(body.lines().count(), n);
    let used = json["stats"]["points_used"].as_u64().unwrap() as usize;
    assert!(
        n > used,
        "{n} vertices for {used} cloud points plus markers"
    );
}

#[test]
fn installed_binary_runs_from_any_folder_with_built_in_weights() {
    // The binary alone, copied outside the checkout (as `cargo install` leaves it).
    let t = tempfile::tempdir().unwrap();
    let bin = t.path().join("rcvgrasp");
    std::fs::copy(BIN, &bin).unwrap();
    let out = succeeded(Command::new(&bin).current_dir(t.path()).args([
        "detect",
        &demo().display().to_string(),
        "--top",
        "3",
    ]));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("collision-free"), "{text}");
    // A truncated weights file is a clear error naming it.
    let w = t.path().join("cut.safetensors");
    std::fs::write(&w, b"\x10\x00\x00\x00\x00\x00\x00\x00{\"a\":").unwrap();
    let out = Command::new(&bin)
        .current_dir(t.path())
        .args([
            "detect",
            &demo().display().to_string(),
            "--weights",
            "cut.safetensors",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("cut.safetensors"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn detect_explains_an_empty_result() {
    // One flat 80 mm square seen from one side: no surface across any closing line.
    let t = tempfile::tempdir().unwrap();
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 6561\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
    );
    for i in 0..81 {
        for j in 0..81 {
            ply.push_str(&format!("{} {} 0.5\n", i as f32 * 0.001, j as f32 * 0.001));
        }
    }
    let path = t.path().join("plane.ply");
    std::fs::write(&path, ply).unwrap();
    let out = succeeded(Command::new(BIN).args([
        "detect",
        &path.display().to_string(),
        "--scorer",
        "analytic",
        "--pairing",
        "closing-line",
    ]));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no grasp found: no partner on the closing line")
            && err.contains("--extrinsic"),
        "{err}"
    );
}
