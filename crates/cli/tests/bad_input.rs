//! Bad input: a clear message naming the file or the problem, exit code ≠ 0, no panic, no
//! partial output — for every command, one test per case so one failure hides no other.
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::cli::{demo, refused, succeeded, BIN};

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn p(path: &Path) -> String {
    path.display().to_string()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn detect(input: &Path, extra: &[&str]) -> Vec<String> {
    let mut v = s(&["detect", &p(input)]);
    v.extend(s(extra));
    v
}

const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";

/// Every bad file the cases need, in one temporary folder.
struct Fixtures {
    _dir: tempfile::TempDir,
    d: PathBuf,
    file: PathBuf,
    truncated_ply: PathBuf,
    bad_header: PathBuf,
    empty_ply: PathBuf,
    few: PathBuf,
    bad_pcd: PathBuf,
    no_faces: PathBuf,
    bad_k: PathBuf,
    depth: PathBuf,
    gripper: PathBuf,
    garbage_weights: PathBuf,
    unknown_ext: PathBuf,
    nan_npy: PathBuf,
    demo: PathBuf,
    out_json: PathBuf,
    side_ply: PathBuf,
}

impl Fixtures {
    fn new() -> Self {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().to_path_buf();
        let d = d.as_path();
        let file = write(d, "a-file", b"x");
        let truncated_ply = write(
            d,
            "truncated.ply",
            format!("{PLY_HEAD}0 0 0\n1 1").as_bytes(),
        );
        let bad_header = write(d, "badheader.ply", b"plx\nformat ascii 1.0\nend_header\n");
        let empty_ply = write(
            d,
            "empty.ply",
            PLY_HEAD.replace("vertex 3", "vertex 0").as_bytes(),
        );
        let few = write(
            d,
            "few.ply",
            format!("{}0 0 0\n0.001 0 0\n0 0.001 0\n", PLY_HEAD).as_bytes(),
        );
        let bad_pcd = write(d, "bad.pcd", b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 0\n");
        let no_faces = write(d, "nofaces.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        let bad_k = write(d, "K.txt", b"1 0 0\n0 1 0\n");
        let depth = write(d, "depth.png", b"\x89PNG\r\n\x1a\nnot really");
        let gripper = write(
            d,
            "g.toml",
            b"name = \"bad\"\nmin_opening_m = 0.09\nmax_opening_m = 0.08\nfinger_width_m = 0.02\nfinger_thickness_m = 0.01\nfinger_depth_m = 0.04\npalm_depth_m = 0.03\npalm_width_m = 0.1\n",
        );
        let garbage_weights = write(d, "w.safetensors", b"garbage");
        let unknown_ext = write(d, "cloud.xyz", b"0 0 0\n");
        // A .npy N×3 float32 with a NaN.
        let mut npy = b"\x93NUMPY\x01\x00".to_vec();
        let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
        let pad = 64 - (10 + header.len() + 1) % 64;
        let h = format!("{header}{}\n", " ".repeat(pad));
        npy.extend((h.len() as u16).to_le_bytes());
        npy.extend(h.as_bytes());
        for v in [0.0f32, 0.0, 0.0, f32::NAN, 1.0, 1.0] {
            npy.extend(v.to_le_bytes());
        }
        let nan_npy = write(d, "nan.npy", &npy);
        let demo = demo();
        let out_json = d.join("missing-folder").join("g.json");
        let side_ply = d.join("side.ply");

        Fixtures {
            d: d.to_path_buf(),
            _dir: t,
            file,
            truncated_ply,
            bad_header,
            empty_ply,
            few,
            bad_pcd,
            no_faces,
            bad_k,
            depth,
            gripper,
            garbage_weights,
            unknown_ext,
            nan_npy,
            demo,
            out_json,
            side_ply,
        }
    }
}

#[test]
fn synth_count_zero() {
    let f = Fixtures::new();
    refused(
        &s(&["synth", "--count", "0", "--out", &p(&f.d.join("o"))]),
        "--count",
    );
}

#[test]
fn synth_count_negative() {
    let f = Fixtures::new();
    refused(
        &s(&["synth", "--count=-5", "--out", &p(&f.d.join("o"))]),
        "--count",
    );
}

#[test]
fn synth_out_under_a_file() {
    let f = Fixtures::new();
    refused(
        &s(&["synth", "--count", "10", "--out", &p(&f.file.join("out"))]),
        "a-file",
    );
}

#[test]
fn synth_dmin_above_dmax() {
    let f = Fixtures::new();
    refused(
        &s(&[
            "synth",
            "--count",
            "10",
            "--d-min-mm",
            "90",
            "--out",
            &p(&f.d.join("o")),
        ]),
        "Dmin",
    );
}

#[test]
fn synth_lateral_out_of_range() {
    let f = Fixtures::new();
    refused(
        &s(&[
            "synth",
            "--count",
            "10",
            "--max-lateral-mm",
            "30",
            "--out",
            &p(&f.d.join("o")),
        ]),
        "[5, 15] mm",
    );
}

#[test]
fn synth_unknown_preset() {
    let f = Fixtures::new();
    refused(
        &s(&["synth", "--preset", "nope", "--out", &p(&f.d.join("o"))]),
        "unknown preset",
    );
}

#[test]
fn synth_reserved_seed() {
    let f = Fixtures::new();
    refused(
        &s(&[
            "synth",
            "--count",
            "10",
            "--seed",
            "8589934592",
            "--out",
            &p(&f.d.join("o")),
        ]),
        "2^32",
    );
}

#[test]
fn eval_unknown_scorer() {
    let f = Fixtures::new();
    refused(
        &s(&["eval", "--scorer", "oracle", "--data", &p(&f.d)]),
        "invalid value 'oracle' for '--scorer",
    );
}

#[test]
fn eval_missing_manifest() {
    let f = Fixtures::new();
    refused(
        &s(&[
            "eval",
            "--scorer",
            "analytic",
            "--data",
            &p(&f.d.join("none")),
        ]),
        "manifest.json",
    );
}

#[cfg(feature = "train")]
#[test]
fn train_reserved_seed() {
    let f = Fixtures::new();
    refused(
        &s(&[
            "train",
            "--seed",
            "8589934592",
            "--out",
            &p(&f.d.join("run")),
        ]),
        "2^32",
    );
}

#[cfg(not(feature = "train"))]
#[test]
fn train_without_the_feature_says_how_to_get_it() {
    let f = Fixtures::new();
    refused(
        &s(&[
            "train",
            "--seed",
            "8589934592",
            "--out",
            &p(&f.d.join("run")),
        ]),
        "--features train",
    );
}

#[test]
fn detect_missing_file() {
    let f = Fixtures::new();
    refused(&detect(&f.d.join("missing.ply"), &[]), "missing.ply");
}

#[test]
fn detect_truncated_ply() {
    let f = Fixtures::new();
    refused(&detect(&f.truncated_ply, &[]), "truncated.ply");
}

#[test]
fn detect_bad_ply_header() {
    let f = Fixtures::new();
    refused(&detect(&f.bad_header, &[]), "badheader.ply");
}

#[test]
fn detect_empty_ply() {
    let f = Fixtures::new();
    refused(&detect(&f.empty_ply, &[]), "empty.ply");
}

#[test]
fn detect_too_few_points() {
    let f = Fixtures::new();
    refused(&detect(&f.few, &[]), "points");
}

#[test]
fn detect_bad_pcd() {
    let f = Fixtures::new();
    refused(&detect(&f.bad_pcd, &[]), "bad.pcd");
}

#[test]
fn detect_obj_without_faces() {
    let f = Fixtures::new();
    refused(&detect(&f.no_faces, &[]), "nofaces.obj");
}

#[test]
fn detect_nan_in_npy() {
    let f = Fixtures::new();
    refused(&detect(&f.nan_npy, &[]), "nan.npy");
}

#[test]
fn detect_bad_intrinsics() {
    let f = Fixtures::new();
    refused(&detect(&f.depth, &["--intrinsics", &p(&f.bad_k)]), "3×3");
}

#[test]
fn detect_depth_without_intrinsics() {
    let f = Fixtures::new();
    refused(&detect(&f.depth, &[]), "--intrinsics");
}

#[test]
fn detect_unknown_extension() {
    let f = Fixtures::new();
    refused(&detect(&f.unknown_ext, &[]), "cloud.xyz");
}

#[test]
fn detect_bad_gripper_file() {
    let f = Fixtures::new();
    refused(&detect(&f.demo, &["--gripper", &p(&f.gripper)]), "g.toml");
}

#[test]
fn detect_unknown_gripper() {
    let f = Fixtures::new();
    refused(
        &detect(&f.demo, &["--gripper", "no-such-gripper"]),
        "no-such-gripper",
    );
}

#[test]
fn detect_unknown_units() {
    let f = Fixtures::new();
    refused(&detect(&f.demo, &["--units", "furlongs"]), "--units");
}

#[test]
fn detect_one_sample() {
    let f = Fixtures::new();
    refused(&detect(&f.demo, &["--samples", "1"]), "--samples");
}

#[test]
fn detect_extrinsics_count() {
    let f = Fixtures::new();
    refused(
        &detect(
            &f.demo,
            &["--extrinsic", &p(&f.file), "--extrinsic", &p(&f.file)],
        ),
        "one per input",
    );
}

#[test]
fn detect_extrinsic_tf_not_rigid() {
    let f = Fixtures::new();
    // An autolab `.tf` whose rotation rows are sheared.
    let tf = write(
        &f.d,
        "cam_to_world.tf",
        b"cam\nworld\n0 0 0\n1 0.5 0\n0 1 0\n0 0 1\n",
    );
    let out = f.d.join("g.json");
    let args = detect(&f.demo, &["--extrinsic", &p(&tf), "--out", &p(&out)]);
    refused(&args, "cam_to_world.tf");
    refused(&args, "not orthonormal");
    assert!(!out.exists(), "partial output");
}

#[test]
fn detect_unknown_scorer() {
    let f = Fixtures::new();
    refused(
        &detect(&f.demo, &["--scorer", "magic"]),
        "invalid value 'magic' for '--scorer",
    );
}

#[test]
fn detect_garbage_weights() {
    let f = Fixtures::new();
    refused(
        &detect(&f.demo, &["--weights", &p(&f.garbage_weights)]),
        "w.safetensors",
    );
}

#[test]
fn detect_output_folder_missing() {
    let f = Fixtures::new();
    refused(
        &detect(
            &f.demo,
            &[
                "--samples",
                "20",
                "--out",
                &p(&f.out_json),
                "--ply",
                &p(&f.side_ply),
            ],
        ),
        "g.json",
    );
    // The failed write left nothing behind, not even the PLY whose folder exists.
    assert!(!f.side_ply.exists() && !f.out_json.exists());
}

#[test]
fn detect_html_under_a_file() {
    let f = Fixtures::new();
    let html = f.file.join("g.html");
    refused(
        &detect(
            &f.demo,
            &[
                "--samples",
                "20",
                "--html",
                &p(&html),
                "--ply",
                &p(&f.side_ply),
            ],
        ),
        "g.html",
    );
    assert!(!f.side_ply.exists() && !html.exists());
}

#[test]
fn detect_html_is_a_folder() {
    let f = Fixtures::new();
    let html = f.d.join("a-folder.html");
    std::fs::create_dir(&html).unwrap();
    refused(
        &detect(
            &f.demo,
            &[
                "--samples",
                "20",
                "--ply",
                &p(&f.side_ply),
                "--html",
                &p(&html),
            ],
        ),
        "a-folder.html: cannot write: it is a folder",
    );
    assert!(!f.side_ply.exists());
}

#[test]
fn detect_samples_beyond_the_quadratic_limit() {
    let f = Fixtures::new();
    refused(&detect(&f.demo, &["--samples", "5000000"]), "2..=2000");
}

#[test]
fn detect_zero_grasps_requested() {
    let f = Fixtures::new();
    refused(&detect(&f.demo, &["--top", "0"]), "--top");
}

#[test]
fn detect_too_few_mesh_samples() {
    let f = Fixtures::new();
    refused(
        &detect(&f.demo, &["--mesh-samples", "10"]),
        "1000..=5000000",
    );
}

#[test]
fn synth_count_beyond_the_disk_limit() {
    let f = Fixtures::new();
    refused(
        &s(&["synth", "--count", "2000000", "--out", &p(&f.d.join("o"))]),
        "49 GB",
    );
}

#[test]
fn render_image_too_large() {
    let f = Fixtures::new();
    let args = s(&[
        "render",
        "--mesh",
        &p(&f.demo),
        "--out",
        &p(&f.d.join("r")),
        "--width",
        "100000",
    ]);
    refused(&args, "16..=8192");
}

#[test]
fn render_no_views() {
    let f = Fixtures::new();
    let args = s(&[
        "render",
        "--mesh",
        &p(&f.demo),
        "--out",
        &p(&f.d.join("r")),
        "--views",
        "0",
    ]);
    refused(&args, "--views");
}

/// `simulate` fixtures: a closed 40 mm box (OBJ), the same box with a face missing, a detect
/// JSON with one grasp across it, and a gripper file without force limit.
mod simulate {
    use super::*;

    const BOX_V: &str = "v -0.02 -0.02 -0.02\nv 0.02 -0.02 -0.02\nv -0.02 0.02 -0.02\nv 0.02 0.02 -0.02\nv -0.02 -0.02 0.02\nv 0.02 -0.02 0.02\nv -0.02 0.02 0.02\nv 0.02 0.02 0.02\n";
    const BOX_F: [&str; 12] = [
        "1 3 4", "1 4 2", "5 6 8", "5 8 7", "1 2 6", "1 6 5", "3 7 8", "3 8 4", "1 5 7", "1 7 3",
        "2 4 8", "2 8 6",
    ];
    const GRASP: &str = r#"{"schema":"rcvgrasp.grasps/1","units":"metres","grasps":[
        {"position":[0,0,0.015],"rotation":[[0,0,1],[0,1,0],[-1,0,0]],"width":0.04}]}"#;

    fn obj(faces: &[&str]) -> String {
        let mut s = BOX_V.to_string();
        for f in faces {
            s += &format!("f {f}\n");
        }
        s
    }

    struct Sim {
        _dir: tempfile::TempDir,
        mesh: PathBuf,
        open_mesh: PathBuf,
        grasps: PathBuf,
        out: PathBuf,
        d: PathBuf,
    }

    impl Sim {
        fn new() -> Self {
            let t = tempfile::tempdir().unwrap();
            let d = t.path().to_path_buf();
            Sim {
                mesh: write(&d, "box.obj", obj(&BOX_F).as_bytes()),
                open_mesh: write(&d, "open.obj", obj(&BOX_F[..11]).as_bytes()),
                grasps: write(&d, "g.json", GRASP.as_bytes()),
                out: d.join("out.json"),
                d,
                _dir: t,
            }
        }

        fn args(&self, mesh: &Path, grasps: &Path, extra: &[&str]) -> Vec<String> {
            let mut v = s(&[
                "simulate",
                "--mesh",
                &p(mesh),
                "--grasps",
                &p(grasps),
                "--gripper",
                "franka",
                "--out",
                &p(&self.out),
            ]);
            v.extend(s(extra));
            v
        }
    }

    #[test]
    fn simulate_grasps_file_not_detect_json() {
        let f = Sim::new();
        let bad = write(&f.d, "not-grasps.json", b"[1, 2]");
        refused(&f.args(&f.mesh, &bad, &[]), "not-grasps.json");
        refused(&f.args(&f.mesh, &bad, &[]), "not a detect grasps file");
        assert!(!f.out.exists());
    }

    #[test]
    fn simulate_non_rigid_pose() {
        let f = Sim::new();
        let sheared = write(
            &f.d,
            "sheared.json",
            GRASP.replace("[[0,0,1]", "[[0,0.5,1]").as_bytes(),
        );
        refused(&f.args(&f.mesh, &sheared, &[]), "not a rigid rotation");
        assert!(!f.out.exists());
    }

    #[test]
    fn simulate_mesh_not_closed() {
        let f = Sim::new();
        refused(&f.args(&f.open_mesh, &f.grasps, &[]), "open.obj");
        refused(&f.args(&f.open_mesh, &f.grasps, &[]), "not closed");
        assert!(!f.out.exists());
    }

    #[test]
    fn simulate_gripper_without_force_limit() {
        let f = Sim::new();
        let g = write(
            &f.d,
            "noforce.toml",
            b"name = \"noforce\"\nmin_opening_m = 0.0\nmax_opening_m = 0.08\nfinger_width_m = 0.018\nfinger_thickness_m = 0.012\nfinger_depth_m = 0.046\npalm_depth_m = 0.06\npalm_width_m = 0.2\n",
        );
        let mut a = f.args(&f.mesh, &f.grasps, &[]);
        let k = a.iter().position(|x| x == "franka").unwrap();
        a[k] = p(&g);
        refused(&a, "noforce.toml");
        refused(&a, "finger_force_limit_n");
        assert!(!f.out.exists());
    }

    #[test]
    fn eval_objects_sim_gripper_without_force_limit() {
        // Refused before the per-object loop, naming the file; no report folder is made.
        let f = Sim::new();
        let g = write(
            &f.d,
            "noforce.toml",
            b"name = \"noforce\"\nmin_opening_m = 0.0\nmax_opening_m = 0.08\nfinger_width_m = 0.018\nfinger_thickness_m = 0.012\nfinger_depth_m = 0.046\npalm_depth_m = 0.06\npalm_width_m = 0.2\n",
        );
        let report = f.d.join("report");
        let a = s(&[
            "eval-objects",
            "--meshes",
            &p(&f.d),
            "--out",
            &p(&report),
            "--gripper",
            &p(&g),
            "--sim",
        ]);
        refused(&a, "noforce.toml");
        refused(&a, "finger_force_limit_n");
        assert!(!report.exists());
    }

    #[test]
    fn simulate_good_input_writes_outcomes() {
        let f = Sim::new();
        succeeded(Command::new(BIN).args(f.args(&f.mesh, &f.grasps, &[])));
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&f.out).unwrap()).unwrap();
        assert_eq!(v["schema"], "rcvgrasp.sim/1");
        assert_eq!(v["trials"].as_array().unwrap().len(), 1);
        assert!(v["trials"][0]["result"]["outcome"].is_string());
        assert!(v["mass_kg"].as_f64().unwrap() > 0.02);
    }
}

#[test]
fn crop_needs_six_numbers() {
    let demo = demo();
    refused(
        &detect(&demo, &["--crop", "-0.1,0,0"]),
        "--crop takes six numbers x0,y0,z0,x1,y1,z1, got 3",
    );
}

#[test]
fn support_plane_needs_four_numbers_and_a_normal() {
    let demo = demo();
    refused(
        &detect(&demo, &["--support-plane", "0,0,1"]),
        "--support-plane takes four numbers a,b,c,d (a x + b y + c z + d = 0), got 3",
    );
    refused(
        &detect(&demo, &["--support-plane", "0,0,0,-0.1"]),
        "non-zero normal",
    );
}

#[test]
fn up_needs_three_numbers_and_a_direction() {
    let demo = demo();
    refused(
        &detect(&demo, &["--up", "0,0"]),
        "--up takes three numbers x,y,z (the direction against gravity), got 2",
    );
    refused(
        &detect(&demo, &["--up", "0,0,0"]),
        "up needs a finite, non-zero direction",
    );
}
