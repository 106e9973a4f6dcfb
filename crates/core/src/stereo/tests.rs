//! Stereo figures on the shared real data (OpenCV's chessboard pairs, Middlebury Aloe) and the
//! renderer's ideal rig against OpenCV's own rectification.
use super::calibrate::{calibrate, rectification_of};
use super::chessboard::Board;
use super::cv::read_grey_bytes;
use super::disparity_error::{disparity_errors, DisparityErrors};
use super::reconstruct::disparity_of_rectified;
use super::rig_file::Rig;
use super::sgbm::SgbmParams;
use opencv::prelude::*;
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/stereo")
        .join(rel)
}

#[test]
fn ideal_rig_is_what_stereo_rectify_gives() {
    let k = [[1400.0, 0.0, 959.5], [0.0, 1400.0, 539.5], [0.0, 0.0, 1.0]];
    let rig = Rig::ideal(k, [1920, 1080], 0.06);
    let [p1, p2] = rectification_of(&rig).unwrap();
    for r in 0..3 {
        for c in 0..4 {
            assert!(
                (p1[r][c] - rig.p1[r][c]).abs() < 1e-6,
                "P1 {p1:?} vs {:?}",
                rig.p1
            );
            assert!(
                (p2[r][c] - rig.p2[r][c]).abs() < 1e-6,
                "P2 {p2:?} vs {:?}",
                rig.p2
            );
        }
    }
}

/// OpenCV's sample chessboard pairs (13 of them; pair 10 is not in the set) and their board.
fn opencv_chessboard() -> (Vec<(PathBuf, PathBuf)>, Board) {
    let dir = data("opencv_chessboard_pairs");
    let pairs = [1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14]
        .iter()
        .map(|i| {
            (
                dir.join(format!("left{i:02}.jpg")),
                dir.join(format!("right{i:02}.jpg")),
            )
        })
        .collect();
    let board = Board {
        cols: 9,
        rows: 6,
        square_m: 0.025,
    };
    (pairs, board)
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn opencv_chessboard_pairs_calibrate() {
    let (pairs, board) = opencv_chessboard();
    let c = calibrate(&pairs, &board).unwrap();
    let p = &c.rig.provenance;
    eprintln!(
        "used {} rejected {:?}; rms {:.4} (left {:.4}, right {:.4}); epipolar {:.4} px; baseline {:.2} mm",
        p.pairs_used.len(),
        p.pairs_rejected,
        p.rms_px,
        p.rms_left_px,
        p.rms_right_px,
        p.epipolar_error_px,
        1e3 * c.rig.baseline_m()
    );
    eprintln!("K1 {:?}\nK2 {:?}", c.rig.k1, c.rig.k2);
    assert!(p.pairs_used.len() >= 12, "{:?}", p.pairs_rejected);
    assert!(p.rms_px < 0.5, "stereo RMS {}", p.rms_px);
    assert!(
        p.epipolar_error_px < 0.5,
        "epipolar {}",
        p.epipolar_error_px
    );
    // Against OpenCV's shipped calibrations of the same images: the stereo one (intrinsics.yml,
    // made with the stereo_calib sample's constrained model: one focal length for both cameras,
    // no tangential distortion) loosely, the free single-camera one (left_intrinsics.yml) tightly.
    let dir = data("opencv_chessboard_pairs");
    let shipped = |file: &str, key: &str| {
        let fs = opencv::core::FileStorage::new(
            &*dir.join(file).to_string_lossy(),
            opencv::core::FileStorage_READ,
            "",
        )
        .unwrap();
        super::cv::m3(&fs.get(key).unwrap().mat().unwrap()).unwrap()
    };
    let close = |name: &str, k: [[f64; 3]; 3], s: [[f64; 3]; 3], tol: f64| {
        eprintln!("{name}: ours {k:?} shipped {s:?}");
        for (r, c) in [(0, 0), (1, 1), (0, 2), (1, 2)] {
            let rel = (k[r][c] - s[r][c]).abs() / s[r][c];
            assert!(
                rel < tol,
                "{name}[{r}][{c}] {} vs shipped {}",
                k[r][c],
                s[r][c]
            );
        }
    };
    close("M1", c.rig.k1, shipped("intrinsics.yml", "M1"), 0.03);
    close("M2", c.rig.k2, shipped("intrinsics.yml", "M2"), 0.03);
    close(
        "left",
        c.rig.k1,
        shipped("left_intrinsics.yml", "camera_matrix"),
        0.005,
    );
}

fn aloe(p: &SgbmParams) -> DisparityErrors {
    let dir = data("middlebury_aloe");
    let disp = disparity_of_rectified(&dir.join("aloeL.jpg"), &dir.join("aloeR.jpg"), p).unwrap();
    let (gt, _) = read_grey_bytes(&dir.join("aloeGT.png")).unwrap();
    disparity_errors(&disp, &gt, 1.0).unwrap()
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn aloe_disparity_errors() {
    let sample = aloe(&SgbmParams::opencv_sample(1282));
    let ours = aloe(&SgbmParams::default());
    eprintln!("opencv sample {sample:?}\nours {ours:?}");
    // The GT is in pixels (×1): with a wrong scale the MAE would be tens of pixels.
    assert!(sample.mae_px < 3.0 && ours.mae_px < 3.0);
    assert!(sample.coverage_pct > 70.0);
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn register_recovers_the_calibrated_right_camera() {
    // The right camera of the calibrated pair stands in for a second rig's left camera: the
    // board-pose registration must give back the stereo calibration's right → left transform.
    let (pairs, board) = opencv_chessboard();
    let rig_a = calibrate(&pairs, &board).unwrap().rig;
    let mut rig_b = rig_a.clone();
    rig_b.k1 = rig_a.k2;
    rig_b.d1 = rig_a.d2.clone();
    let p = std::path::Path::new("rig.toml");
    let placements: Vec<(&std::path::Path, &std::path::Path)> = pairs
        .iter()
        .map(|(l, r)| (l.as_path(), r.as_path()))
        .collect();
    let reg = super::register::rig_to_rig((&rig_a, p), (&rig_b, p), &placements, &board).unwrap();
    let one =
        super::register::rig_to_rig((&rig_a, p), (&rig_b, p), &placements[..1], &board).unwrap();
    let m = reg.b_to_a;
    let errs = reg
        .pose_rms_px
        .iter()
        .fold([0.0f64; 2], |a, e| [a[0].max(e[0]), a[1].max(e[1])]);
    // x_r = R x_l + T, so right → left is (Rᵀ, −Rᵀ T).
    let r = nalgebra::Matrix3::from_fn(|i, j| rig_a.r[i][j]);
    let t = nalgebra::Vector3::from_column_slice(&rig_a.t);
    let want_t = -(r.transpose() * t);
    let got_t = m.fixed_view::<3, 1>(0, 3).into_owned();
    let got_r = m.fixed_view::<3, 3>(0, 0).into_owned();
    let angle = ((got_r * r).trace() - 1.0).clamp(-2.0, 2.0) / 2.0;
    let one_t = one.b_to_a.fixed_view::<3, 1>(0, 3).into_owned();
    eprintln!(
        "translation {got_t:?} vs {want_t:?} (one placement: {:.2} mm off, all 13: {:.2} mm off); \
         spread {:?}; worst pose RMS {errs:?} px",
        1e3 * (one_t - want_t).norm(),
        1e3 * (got_t - want_t).norm(),
        reg.spread
    );
    assert!((got_t - want_t).norm() < 0.001, "{got_t:?} vs {want_t:?}");
    assert!(
        angle.acos().to_degrees() < 0.5,
        "rotation off by {}°",
        angle.acos().to_degrees()
    );
    assert!(errs[0] < 1.5 && errs[1] < 1.5, "{errs:?}");
}
