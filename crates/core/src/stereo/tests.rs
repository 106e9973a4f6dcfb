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

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn opencv_chessboard_pairs_calibrate() {
    let dir = data("opencv_chessboard_pairs");
    let ids = [1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14];
    let pairs: Vec<_> = ids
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
