//! Bad input: a clear message naming the file or the problem, exit code ≠ 0, no panic, no
//! partial output — for every command.
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rcvgrasp");
const WEIGHTS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../weights/rcvgrasp-pointnet.rcvg"
);

struct Case {
    args: Vec<String>,
    /// Text the error must contain.
    expect: &'static str,
}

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

fn run(case: &Case) {
    let out = Command::new(BIN).args(&case.args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{:?} succeeded", case.args);
    assert!(!err.contains("panicked"), "{:?} panicked: {err}", case.args);
    assert!(
        err.contains(case.expect),
        "{:?}: expected `{}` in: {err}",
        case.args,
        case.expect
    );
}

fn detect(input: &Path, extra: &[&str]) -> Vec<String> {
    let mut v = s(&["detect", &p(input), "--weights", WEIGHTS]);
    v.extend(s(extra));
    v
}

const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";

#[test]
fn bad_input_is_refused_clearly() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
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
    let garbage_weights = write(d, "w.rcvg", b"garbage");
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
    let demo = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/demo/006_mustard_bottle.ply"
    ));
    let out_json = d.join("missing-folder").join("g.json");
    let side_ply = d.join("side.ply");

    let cases = vec![
        Case {
            args: s(&["synth", "--count", "0", "--out", &p(&d.join("o"))]),
            expect: "--count",
        },
        Case {
            args: s(&["synth", "--count=-5", "--out", &p(&d.join("o"))]),
            expect: "--count",
        },
        Case {
            args: s(&["synth", "--count", "10", "--out", &p(&file.join("out"))]),
            expect: "a-file",
        },
        Case {
            args: s(&[
                "synth",
                "--count",
                "10",
                "--d-min-mm",
                "90",
                "--out",
                &p(&d.join("o")),
            ]),
            expect: "Dmin",
        },
        Case {
            args: s(&[
                "synth",
                "--count",
                "10",
                "--max-lateral-mm",
                "30",
                "--out",
                &p(&d.join("o")),
            ]),
            expect: "[5, 15] mm",
        },
        Case {
            args: s(&["synth", "--preset", "nope", "--out", &p(&d.join("o"))]),
            expect: "unknown preset",
        },
        Case {
            args: s(&[
                "synth",
                "--count",
                "10",
                "--seed",
                "8589934592",
                "--out",
                &p(&d.join("o")),
            ]),
            expect: "2^32",
        },
        Case {
            args: s(&["eval", "--scorer", "oracle", "--data", &p(d)]),
            expect: "unknown scorer",
        },
        Case {
            args: s(&[
                "eval",
                "--scorer",
                "analytic",
                "--data",
                &p(&d.join("none")),
            ]),
            expect: "manifest.json",
        },
        Case {
            args: s(&["train", "--seed", "8589934592", "--out", &p(&d.join("run"))]),
            expect: "2^32",
        },
        Case {
            args: detect(&d.join("missing.ply"), &[]),
            expect: "missing.ply",
        },
        Case {
            args: detect(&truncated_ply, &[]),
            expect: "truncated.ply",
        },
        Case {
            args: detect(&bad_header, &[]),
            expect: "badheader.ply",
        },
        Case {
            args: detect(&empty_ply, &[]),
            expect: "empty.ply",
        },
        Case {
            args: detect(&few, &[]),
            expect: "points",
        },
        Case {
            args: detect(&bad_pcd, &[]),
            expect: "bad.pcd",
        },
        Case {
            args: detect(&no_faces, &[]),
            expect: "nofaces.obj",
        },
        Case {
            args: detect(&nan_npy, &[]),
            expect: "nan.npy",
        },
        Case {
            args: detect(&depth, &["--intrinsics", &p(&bad_k)]),
            expect: "3×3",
        },
        Case {
            args: detect(&depth, &[]),
            expect: "--intrinsics",
        },
        Case {
            args: detect(&unknown_ext, &[]),
            expect: "cloud.xyz",
        },
        Case {
            args: detect(&demo, &["--gripper", &p(&gripper)]),
            expect: "g.toml",
        },
        Case {
            args: detect(&demo, &["--gripper", "no-such-gripper"]),
            expect: "no-such-gripper",
        },
        Case {
            args: detect(&demo, &["--units", "furlongs"]),
            expect: "--units",
        },
        Case {
            args: detect(&demo, &["--samples", "1"]),
            expect: "--samples",
        },
        Case {
            args: detect(&demo, &["--extrinsic", &p(&file), "--extrinsic", &p(&file)]),
            expect: "one per input",
        },
        Case {
            args: detect(&demo, &["--scorer", "magic"]),
            expect: "unknown --scorer",
        },
        Case {
            args: s(&["detect", &p(&demo), "--weights", &p(&garbage_weights)]),
            expect: "w.rcvg",
        },
        Case {
            args: detect(
                &demo,
                &[
                    "--samples",
                    "20",
                    "--out",
                    &p(&out_json),
                    "--ply",
                    &p(&side_ply),
                ],
            ),
            expect: "g.json",
        },
    ];
    for c in &cases {
        run(c);
    }
    // The failed write left nothing behind, not even the PLY whose folder exists.
    assert!(!side_ply.exists() && !out_json.exists());
    assert!(cases.len() >= 20);
}
