//! Stereo calibration from chessboard pairs: corners in both images, each camera calibrated
//! alone, then jointly (R, T), then rectified; the result is a [`Rig`] with its error figures.
use super::chessboard::{find_corners, Board};
use super::cv::{m3, mat_rows, on_input, read_image, rows_of, size, values};
use super::rig_file::{Provenance, Rig};
use crate::error::{CoreError, Result};
use opencv::core::{Mat, Point2f, Point3f, Rect, Size, TermCriteria, Vector};
use std::path::{Path, PathBuf};

/// Fewer pairs than this leave the stereo extrinsics poorly constrained (OpenCV accepts one).
pub const MIN_PAIRS: usize = 4;

/// A calibrated rig and the warnings of the run (pairs dropped and why).
pub struct Calibration {
    pub rig: Rig,
    pub warnings: Vec<String>,
}

fn pair_label(l: &Path, r: &Path) -> String {
    format!("{} | {}", l.display(), r.display())
}

/// Calibrates the pair from `pairs` (left, right) of `board` images. A pair is dropped (and
/// reported) when the board is not found in one of its images; errors when images differ in
/// size (naming the file) or fewer than [`MIN_PAIRS`] pairs remain (naming the images without a
/// board).
pub fn calibrate(pairs: &[(PathBuf, PathBuf)], board: &Board) -> Result<Calibration> {
    if board.cols < 2 || board.rows < 2 || board.cols == board.rows || board.square_m <= 0.0 {
        return Err(CoreError::Input(format!(
            "board {} with square {} m: need at least 2×2 inner corners, unequal sides (so the \
             board's orientation is unambiguous) and a positive square size",
            board.label(),
            board.square_m
        )));
    }
    let mut image_size: Option<([u32; 2], PathBuf)> = None;
    let mut left_pts = Vector::<Vector<Point2f>>::new();
    let mut right_pts = Vector::<Vector<Point2f>>::new();
    let mut used = Vec::new();
    let mut rejected = Vec::new();
    for (l, r) in pairs {
        let mut corners = Vec::new();
        for path in [l, r] {
            let (img, s) = read_image(path, false)?;
            match &image_size {
                None => image_size = Some((s, path.clone())),
                Some((first, first_path)) if *first != s => {
                    return Err(CoreError::file(
                        path,
                        format!(
                            "image is {}×{} but {} is {}×{}: all calibration images need one size",
                            s[0],
                            s[1],
                            first_path.display(),
                            first[0],
                            first[1]
                        ),
                    ))
                }
                _ => {}
            }
            corners.push(find_corners(&img, board, path)?);
        }
        match (corners.pop().flatten(), corners.pop().flatten()) {
            (Some(rc), Some(lc)) => {
                left_pts.push(lc);
                right_pts.push(rc);
                used.push(pair_label(l, r));
            }
            (rc, lc) => {
                let missing: Vec<String> = [(lc.is_none(), l), (rc.is_none(), r)]
                    .iter()
                    .filter(|(m, _)| *m)
                    .map(|(_, p)| p.display().to_string())
                    .collect();
                rejected.push(format!(
                    "{}: no {} chessboard found in {}",
                    pair_label(l, r),
                    board.label(),
                    missing.join(" and ")
                ));
            }
        }
    }
    if used.len() < MIN_PAIRS {
        return Err(CoreError::InputSet(format!(
            "too few valid pairs to calibrate: {} of {} (need at least {MIN_PAIRS}){}{}",
            used.len(),
            pairs.len(),
            if rejected.is_empty() { "" } else { "; " },
            rejected.join("; ")
        )));
    }
    let (image_size, _) = image_size.expect("at least one pair was read");
    let sz = size(image_size);
    let objects: Vector<Vector<Point3f>> = (0..used.len()).map(|_| board.object_points()).collect();
    let crit = |n| {
        TermCriteria::new(
            opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS,
            n,
            1e-6,
        )
        .map_err(on_input("termination criteria"))
    };
    let mono = |pts: &Vector<Vector<Point2f>>| -> Result<(Mat, Mat, f64)> {
        let (mut k, mut d) = (Mat::default(), Mat::default());
        let (mut rv, mut tv) = (Vector::<Mat>::new(), Vector::<Mat>::new());
        let rms = opencv::calib3d::calibrate_camera(
            &objects,
            pts,
            sz,
            &mut k,
            &mut d,
            &mut rv,
            &mut tv,
            0,
            crit(30)?,
        )
        .map_err(on_input("camera calibration"))?;
        Ok((k, d, rms))
    };
    let (mut k1, mut d1, rms_left) = mono(&left_pts)?;
    let (mut k2, mut d2, rms_right) = mono(&right_pts)?;
    let (mut r, mut t, mut e, mut f) = (
        Mat::default(),
        Mat::default(),
        Mat::default(),
        Mat::default(),
    );
    // Joint refinement from the per-camera solutions (more stable than solving all at once).
    let rms = opencv::calib3d::stereo_calibrate(
        &objects,
        &left_pts,
        &right_pts,
        &mut k1,
        &mut d1,
        &mut k2,
        &mut d2,
        sz,
        &mut r,
        &mut t,
        &mut e,
        &mut f,
        opencv::calib3d::CALIB_USE_INTRINSIC_GUESS,
        crit(100)?,
    )
    .map_err(on_input("stereo calibration"))?;
    let rect = rectify(&k1, &d1, &k2, &d2, &r, &t, sz)?;
    let epipolar = epipolar_error(&left_pts, &right_pts, &k1, &d1, &k2, &d2, &rect)?;
    let t3 = values(&t)?;
    let rig = Rig {
        image_size,
        k1: m3(&k1)?,
        d1: values(&d1)?,
        k2: m3(&k2)?,
        d2: values(&d2)?,
        r: m3(&r)?,
        t: [t3[0], t3[1], t3[2]],
        r1: m3(&rect.r1)?,
        r2: m3(&rect.r2)?,
        p1: rows_of::<3, 4>(&rect.p1)?,
        p2: rows_of::<3, 4>(&rect.p2)?,
        q: rows_of::<4, 4>(&rect.q)?,
        provenance: Provenance {
            source: "calibrate".into(),
            rms_px: rms,
            rms_left_px: rms_left,
            rms_right_px: rms_right,
            epipolar_error_px: epipolar,
            board: [board.cols, board.rows],
            square_m: board.square_m,
            pairs_used: used,
            pairs_rejected: rejected.clone(),
        },
    };
    rig.validate().map_err(CoreError::Input)?;
    Ok(Calibration {
        rig,
        warnings: rejected,
    })
}

/// `stereoRectify`'s outputs.
pub(crate) struct Rectification {
    pub r1: Mat,
    pub r2: Mat,
    pub p1: Mat,
    pub p2: Mat,
    pub q: Mat,
}

/// Rectification with zero disparity at infinity and `alpha = 0` (only valid pixels remain, so
/// the reprojected cloud has no black-border artefacts).
pub(crate) fn rectify(
    k1: &Mat,
    d1: &Mat,
    k2: &Mat,
    d2: &Mat,
    r: &Mat,
    t: &Mat,
    sz: Size,
) -> Result<Rectification> {
    let mut out = Rectification {
        r1: Mat::default(),
        r2: Mat::default(),
        p1: Mat::default(),
        p2: Mat::default(),
        q: Mat::default(),
    };
    let (mut roi1, mut roi2) = (Rect::default(), Rect::default());
    opencv::calib3d::stereo_rectify(
        k1,
        d1,
        k2,
        d2,
        sz,
        r,
        t,
        &mut out.r1,
        &mut out.r2,
        &mut out.p1,
        &mut out.p2,
        &mut out.q,
        opencv::calib3d::CALIB_ZERO_DISPARITY,
        0.0,
        sz,
        Some(&mut roi1),
        Some(&mut roi2),
    )
    .map_err(on_input("stereo rectification"))?;
    Ok(out)
}

/// Mean |row difference| of matching corners once both images are rectified: 0 for a perfect
/// rectification, the figure that decides whether SGBM's row search can work.
#[allow(clippy::too_many_arguments)]
fn epipolar_error(
    left: &Vector<Vector<Point2f>>,
    right: &Vector<Vector<Point2f>>,
    k1: &Mat,
    d1: &Mat,
    k2: &Mat,
    d2: &Mat,
    rect: &Rectification,
) -> Result<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for (l, r) in left.iter().zip(right.iter()) {
        let (mut ul, mut ur) = (Vector::<Point2f>::new(), Vector::<Point2f>::new());
        opencv::calib3d::undistort_points(&l, &mut ul, k1, d1, &rect.r1, &rect.p1)
            .map_err(on_input("undistorting corners"))?;
        opencv::calib3d::undistort_points(&r, &mut ur, k2, d2, &rect.r2, &rect.p2)
            .map_err(on_input("undistorting corners"))?;
        for (a, b) in ul.iter().zip(ur.iter()) {
            sum += (a.y - b.y).abs() as f64;
            n += 1;
        }
    }
    Ok(sum / n.max(1) as f64)
}

/// A rig's rectification recomputed from its K, D, R, T (used by tests to check a rig file's
/// stored rectification against OpenCV's).
pub fn rectification_of(rig: &Rig) -> Result<[[[f64; 4]; 3]; 2]> {
    let rect = rectify(
        &mat_rows(&rig.k1),
        &super::cv::mat_vec(&rig.d1),
        &mat_rows(&rig.k2),
        &super::cv::mat_vec(&rig.d2),
        &mat_rows(&rig.r),
        &mat_rows(&[[rig.t[0]], [rig.t[1]], [rig.t[2]]]),
        size(rig.image_size),
    )?;
    Ok([rows_of::<3, 4>(&rect.p1)?, rows_of::<3, 4>(&rect.p2)?])
}
