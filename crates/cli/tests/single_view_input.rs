//! Bad single-view input: a clear error or a clear "0 grasps because …", never a panic.
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::cli::{refused, succeeded, BIN};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// A little-endian float32 `.npy` of `shape`.
fn npy(shape: &str, values: &[f32]) -> Vec<u8> {
    let mut v = b"\x93NUMPY\x01\x00".to_vec();
    let header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
    let pad = 64 - (10 + header.len() + 1) % 64;
    let h = format!("{header}{}\n", " ".repeat(pad));
    v.extend((h.len() as u16).to_le_bytes());
    v.extend(h.as_bytes());
    for x in values {
        v.extend(x.to_le_bytes());
    }
    v
}

/// Runs `detect ARGS --out g.json` (it must succeed) and returns the JSON it wrote.
fn detect_json(args: &[&str]) -> serde_json::Value {
    let t = tempfile::tempdir().unwrap();
    let json = t.path().join("g.json");
    succeeded(
        Command::new(BIN)
            .arg("detect")
            .args(args)
            .args(["--out", json.to_str().unwrap()]),
    );
    serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap()
}

const K: &[u8] = b"525 0 32\n0 525 24\n0 0 1\n";

#[test]
fn a_depth_array_without_intrinsics_says_it_needs_them() {
    let t = tempfile::tempdir().unwrap();
    let d = write(t.path(), "depth.npy", &npy("(48, 64)", &[0.5; 48 * 64]));
    refused(&["detect", d.to_str().unwrap()], "needs --intrinsics");
}

#[test]
fn a_view_with_no_valid_pixel_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let d = write(t.path(), "nan.npy", &npy("(48, 64)", &[f32::NAN; 48 * 64]));
    let k = write(t.path(), "K.txt", K);
    refused(
        &[
            "detect",
            d.to_str().unwrap(),
            "--intrinsics",
            k.to_str().unwrap(),
        ],
        "nan.npy",
    );
}

#[test]
fn a_view_that_is_only_a_table_gives_zero_grasps_and_says_why() {
    let t = tempfile::tempdir().unwrap();
    // A flat depth image: one plane 0.5 m away, removed as the table.
    let d = write(t.path(), "flat.npy", &npy("(48, 64)", &[0.5; 48 * 64]));
    let k = write(t.path(), "K.txt", K);
    refused(
        &[
            "detect",
            d.to_str().unwrap(),
            "--intrinsics",
            k.to_str().unwrap(),
            "--voxel-mm",
            "0",
            "--remove-plane-mm",
            "5",
        ],
        "0 grasps",
    );
}

#[test]
fn single_view_of_several_fused_views_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let k = write(t.path(), "K.txt", K);
    let mut values = Vec::new();
    for v in 0..48 {
        for u in 0..64 {
            values.push(0.5 + 0.001 * ((u + v) % 7) as f32);
        }
    }
    let d = write(t.path(), "d.npy", &npy("(48, 64)", &values));
    let id = write(t.path(), "id.txt", b"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    let up = write(t.path(), "up.txt", b"1 0 0 0\n0 1 0 0\n0 0 1 1\n0 0 0 1\n");
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    let (d, k, id, up) = (s(&d), s(&k), s(&id), s(&up));
    refused(
        &[
            "detect",
            &d,
            &d,
            "--intrinsics",
            &k,
            "--extrinsic",
            &id,
            "--extrinsic",
            &up,
            "--views",
            "single",
        ],
        "needs one viewpoint",
    );
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn a_real_depth_image_gives_grasps_that_say_which_contacts_were_hypothesised() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/scenes/graspnet6dof_mustard"
    );
    let v = detect_json(&[
        &format!("{scene}/depth.npy"),
        "--intrinsics",
        &format!("{scene}/K.txt"),
        "--remove-plane-mm",
        "8",
    ]);
    assert_eq!(v["stats"]["views"], "single");
    assert!(v["single_view"]["support_plane"].is_array());
    let grasps = v["grasps"].as_array().unwrap();
    assert!(grasps.len() >= 5, "{} grasps", grasps.len());
    assert!(grasps.iter().any(|g| g["contacts_observed"]
        .as_array()
        .unwrap()
        .contains(&false.into())));
    assert!(grasps
        .iter()
        .all(|g| g["gripper_unobserved_fraction"].is_number() && g["cluster"].is_number()));
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn a_standing_mug_seen_once_is_mirrored_upright_and_gives_grasps() {
    let pcd = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/scenes/gpd/table_mug.pcd"
    );
    let v = detect_json(&[pcd, "--remove-plane-mm", "8"]);
    let sv = &v["single_view"];
    let up: Vec<f64> = (0..3)
        .map(|k| sv["support_plane"][k].as_f64().unwrap())
        .collect();
    let m: Vec<f64> = (0..3)
        .map(|k| {
            sv["clusters"][0]["completion"]["plane"]["plane"]["normal"][k]
                .as_f64()
                .unwrap()
        })
        .collect();
    // The mirror plane stands upright (its normal lies in the table plane), not across the mug's
    // height, which would map its sides onto themselves and hypothesise nothing behind it.
    let cos: f64 = up.iter().zip(&m).map(|(a, b)| a * b).sum();
    assert!(cos.abs() < 0.1, "mirror normal {m:?}, table normal {up:?}");
    let grasps = v["grasps"].as_array().unwrap();
    assert!(grasps.len() >= 5, "{} grasps", grasps.len());
}

/// An 8-bit greyscale PNG (an object mask) of `w` × `h` pixels.
fn mask_png(dir: &Path, name: &str, w: u32, h: u32, value: u8) -> PathBuf {
    let path = dir.join(name);
    let f = std::fs::File::create(&path).unwrap();
    let mut e = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    e.set_color(png::ColorType::Grayscale);
    e.set_depth(png::BitDepth::Eight);
    let data = vec![value; (w * h) as usize];
    e.write_header().unwrap().write_image_data(&data).unwrap();
    path
}

#[test]
fn a_mask_of_another_size_than_its_depth_image_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let d = write(t.path(), "d.npy", &npy("(48, 64)", &[0.5; 48 * 64]));
    let k = write(t.path(), "K.txt", K);
    let m = mask_png(t.path(), "colour_size.png", 128, 96, 255);
    let out = t.path().join("g.json");
    let args = [
        "detect",
        d.to_str().unwrap(),
        "--intrinsics",
        k.to_str().unwrap(),
        "--mask",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    refused(&args, "colour_size.png");
    refused(
        &args,
        "mask is 128 × 96 pixels but the depth image is 64 × 48",
    );
    assert!(!out.exists(), "partial output");
}

#[test]
fn a_mask_belongs_to_one_depth_image() {
    let t = tempfile::tempdir().unwrap();
    let d = write(t.path(), "d.npy", &npy("(48, 64)", &[0.5; 48 * 64]));
    let k = write(t.path(), "K.txt", K);
    let m = mask_png(t.path(), "m.png", 64, 48, 255);
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    let (d, k, m) = (s(&d), s(&k), s(&m));
    refused(
        &["detect", &d, &d, "--intrinsics", &k, "--mask", &m],
        "--mask belongs to one depth image (with --intrinsics); the run has 2 inputs",
    );
    let cloud = write(t.path(), "c.npy", &npy("(3, 3)", &[0.0; 9]));
    refused(
        &["detect", cloud.to_str().unwrap(), "--mask", &m],
        "and no --intrinsics",
    );
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn a_heap_in_a_bin_seen_with_its_mask_gives_grasps_on_the_masked_objects_only() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/scenes/gqcnn_phoxi_clutter"
    );
    let v = detect_json(&[
        &format!("{scene}/depth_0.npy"),
        "--intrinsics",
        &format!("{scene}/phoxi.intr"),
        "--mask",
        &format!("{scene}/segmask_0.png"),
        "--remove-plane-mm",
        "5",
    ]);
    let clusters = v["single_view"]["clusters"].as_array().unwrap();
    let label = |k: usize| clusters[k]["mask_label"].as_u64().unwrap();
    assert!(clusters.iter().any(|c| c["mask_label"] == 0));
    for c in clusters.iter().filter(|c| c["mask_label"] == 0) {
        assert!(c["completion"].is_null(), "background completed: {c}");
    }
    let grasps = v["grasps"].as_array().unwrap();
    assert!(grasps.len() >= 5, "{} grasps", grasps.len());
    for g in grasps {
        let k = g["cluster"].as_u64().unwrap() as usize;
        assert_eq!(label(k), 255, "grasp on cluster {k}, not on the mask");
    }
}
