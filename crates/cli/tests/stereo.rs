//! `rcvgrasp stereo …` and `detect --stereo` (the `stereo` feature): a synthetic textured pair
//! reconstructs to the plane it shows, and every bad input is a clear error naming the file,
//! exit ≠ 0, with no output written.
#![cfg(feature = "stereo")]
use rcvgrasp_core::stereo::rig_file::Rig;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rcvgrasp");

fn p(path: &Path) -> String {
    path.display().to_string()
}

fn run(args: &[String]) -> std::process::Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// `stereo reconstruct LEFT RIGHT --rig RIG --out OUT`, then `extra`.
fn reconstruct(l: &Path, r: &Path, rig: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a = args(&[
        "stereo",
        "reconstruct",
        &p(l),
        &p(r),
        "--rig",
        &p(rig),
        "--out",
        &p(out),
    ]);
    a.extend(args(extra));
    a
}

/// exit ≠ 0, no panic, every `expect` in stderr, and none of `outputs` written.
fn refused(a: &[String], expect: &[&str], outputs: &[&Path]) {
    let out = run(a);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{a:?} succeeded");
    assert!(!err.contains("panicked"), "{a:?} panicked: {err}");
    for e in expect {
        assert!(err.contains(e), "{a:?}: expected `{e}` in: {err}");
    }
    for o in outputs {
        assert!(!o.exists(), "{a:?} wrote {}", o.display());
    }
}

/// An 8-bit grey PNG from a pixel function.
fn png(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> PathBuf {
    let data: Vec<u8> = (0..h)
        .flat_map(|v| (0..w).map(move |u| (u, v)))
        .map(|(u, v)| f(u, v))
        .collect();
    let mut enc = png::Encoder::new(std::fs::File::create(path).unwrap(), w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(&data).unwrap();
    path.to_path_buf()
}

/// A deterministic blob texture SGBM can match.
fn texture(u: i64, v: i64) -> u8 {
    let h = |x: i64, y: i64| {
        let mut z = (x.wrapping_mul(73856093) ^ y.wrapping_mul(19349663)) as u64;
        z ^= z >> 13;
        z = z.wrapping_mul(0x5bd1e995);
        (z >> 24) as u8
    };
    // 3×3 px cells so the texture survives SGBM's block matching.
    h(u.div_euclid(3), v.div_euclid(3))
}

fn rig(dir: &Path, w: u32, h: u32) -> PathBuf {
    let k = [
        [400.0, 0.0, w as f64 / 2.0],
        [0.0, 400.0, h as f64 / 2.0],
        [0.0, 0.0, 1.0],
    ];
    let path = dir.join(format!("rig{w}x{h}.toml"));
    std::fs::write(&path, Rig::ideal(k, [w, h], 0.05).to_toml()).unwrap();
    path
}

/// A fronto-parallel plane at 20 px disparity: with f = 400 px and b = 5 cm, depth 1 m.
fn plane_pair(dir: &Path) -> (PathBuf, PathBuf) {
    let l = png(&dir.join("l.png"), 320, 240, |u, v| {
        texture(u as i64, v as i64)
    });
    let r = png(&dir.join("r.png"), 320, 240, |u, v| {
        texture(u as i64 + 20, v as i64)
    });
    (l, r)
}

#[test]
fn plane_reconstructs_at_its_depth() {
    let d = tempfile::tempdir().unwrap();
    let (l, r) = plane_pair(d.path());
    let rig = rig(d.path(), 320, 240);
    let out = d.path().join("c.ply");
    let disp = d.path().join("d.png");
    let o = run(&reconstruct(
        &l,
        &r,
        &rig,
        &out,
        &["--disparity", &p(&disp), "--num-disparities", "64"],
    ));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let z: Vec<f32> = text
        .lines()
        .skip_while(|l| *l != "end_header")
        .skip(1)
        .map(|l| l.split(' ').nth(2).unwrap().parse().unwrap())
        .collect();
    // Most of the 320×240 image minus the 64 px search margin matches.
    assert!(z.len() > 40_000, "{} points", z.len());
    let mut s = z.clone();
    s.sort_by(f32::total_cmp);
    assert!(
        (s[s.len() / 2] - 1.0).abs() < 0.01,
        "median depth {}",
        s[s.len() / 2]
    );
    assert!(disp.exists());
}

#[test]
fn images_of_different_sizes_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let l = png(&d.path().join("l.png"), 320, 240, |u, v| {
        texture(u as i64, v as i64)
    });
    let r = png(&d.path().join("small.png"), 300, 240, |u, v| {
        texture(u as i64, v as i64)
    });
    let rig = rig(d.path(), 320, 240);
    let out = d.path().join("c.ply");
    refused(
        &reconstruct(&l, &r, &rig, &out, &[]),
        &["small.png", "300×240", "320×240", "one size"],
        &[&out],
    );
}

#[test]
fn rig_for_another_resolution_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let (l, r) = plane_pair(d.path());
    let rig = rig(d.path(), 640, 480);
    let out = d.path().join("c.ply");
    refused(
        &reconstruct(&l, &r, &rig, &out, &[]),
        &["l.png", "320×240", "rig640x480.toml", "640×480"],
        &[&out],
    );
}

#[test]
fn image_without_chessboard_is_named() {
    let d = tempfile::tempdir().unwrap();
    let blank = png(&d.path().join("blank.png"), 320, 240, |_, _| 128);
    let rig = rig(d.path(), 320, 240);
    let out = d.path().join("t.txt");
    refused(
        &args(&[
            "stereo",
            "register",
            "--rig-a",
            &p(&rig),
            "--image-a",
            &p(&blank),
            "--rig-b",
            &p(&rig),
            "--image-b",
            &p(&blank),
            "--out",
            &p(&out),
        ]),
        &["blank.png", "no 9×6 chessboard found"],
        &[&out],
    );
}

#[test]
fn too_few_valid_pairs_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let mut a = args(&["stereo", "calibrate"]);
    let mut lefts = vec!["--left".to_string()];
    let mut rights = vec!["--right".to_string()];
    for i in 0..4 {
        lefts.push(p(&png(
            &d.path().join(format!("left{i}.png")),
            160,
            120,
            |u, _| (u % 256) as u8,
        )));
        rights.push(p(&png(
            &d.path().join(format!("right{i}.png")),
            160,
            120,
            |_, _| 90,
        )));
    }
    a.extend(lefts);
    a.extend(rights);
    let out = d.path().join("rig.toml");
    a.extend(args(&["--out", &p(&out)]));
    refused(
        &a,
        &[
            "too few valid pairs to calibrate: 0 of 4",
            "need at least 4",
            "no 9×6 chessboard found in",
            "left0.png",
            "right3.png",
        ],
        &[&out],
    );
}

#[test]
fn disparity_without_valid_pixel_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let l = png(&d.path().join("flat_l.png"), 320, 240, |_, _| 128);
    let r = png(&d.path().join("flat_r.png"), 320, 240, |_, _| 128);
    let rig = rig(d.path(), 320, 240);
    let out = d.path().join("c.ply");
    let disp = d.path().join("d.png");
    refused(
        &reconstruct(&l, &r, &rig, &out, &["--disparity", &p(&disp)]),
        &["flat_l.png", "no valid pixel"],
        &[&out, &disp],
    );
}

#[test]
fn non_rigid_extrinsic_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let (l, r) = plane_pair(d.path());
    let rig = rig(d.path(), 320, 240);
    let scaled = d.path().join("scaled.txt");
    std::fs::write(&scaled, "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n").unwrap();
    let out = d.path().join("g.json");
    let spec = format!("{}:{}:{}", p(&rig), p(&l), p(&r));
    refused(
        &args(&[
            "detect",
            "--stereo",
            &spec,
            "--extrinsic",
            &p(&scaled),
            "--scorer",
            "analytic",
            "--out",
            &p(&out),
        ]),
        &["scaled.txt", "not orthonormal"],
        &[&out],
    );
}

#[test]
fn malformed_stereo_spec_is_refused() {
    let out = std::env::temp_dir().join("rcvgrasp-never-written.json");
    refused(
        &args(&["detect", "--stereo", "rig.toml:left.png", "--out", &p(&out)]),
        &["rig.toml:left.png", "RIG:LEFT:RIGHT"],
        &[&out],
    );
}
