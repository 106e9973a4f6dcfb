//! Rig-to-rig registration from one chessboard seen by both rigs' left cameras: the board's pose
//! in each camera (solvePnP on the undistorted corners) gives rig B → rig A without any overlap
//! of the clouds.
use super::chessboard::{find_corners, Board};
use super::cv::{mat_rows, mat_vec, on_file, read_image, rows_of};
use super::rig_file::Rig;
use crate::error::{CoreError, Result};
use nalgebra::{Matrix3, Matrix4, Vector3};
use opencv::core::Mat;
use std::path::Path;

/// The board → left camera transform of the board seen in `image` by `rig` (4×4, metres), and
/// the RMS reprojection error (px) of the fitted pose.
pub fn board_pose(
    image: &Path,
    rig: &Rig,
    rig_path: &Path,
    board: &Board,
) -> Result<(Matrix4<f64>, f64)> {
    let (img, size) = read_image(image, false)?;
    rig.check_size(size, image, rig_path)?;
    let corners = find_corners(&img, board, image)?
        .ok_or_else(|| CoreError::file(image, format!("no {} chessboard found", board.label())))?;
    let k = mat_rows(&rig.k1);
    let d = mat_vec(&rig.d1);
    let obj = board.object_points();
    let (mut rvec, mut tvec) = (Mat::default(), Mat::default());
    let ok = opencv::calib3d::solve_pnp(
        &obj,
        &corners,
        &k,
        &d,
        &mut rvec,
        &mut tvec,
        false,
        opencv::calib3d::SOLVEPNP_ITERATIVE,
    )
    .map_err(on_file(image, "board pose (solvePnP)"))?;
    if !ok {
        return Err(CoreError::file(
            image,
            "board pose (solvePnP) did not converge",
        ));
    }
    let mut rm = Mat::default();
    let mut jac = Mat::default();
    opencv::calib3d::rodrigues(&rvec, &mut rm, &mut jac).map_err(on_file(image, "rotation"))?;
    let r = rows_of::<3, 3>(&rm)?;
    let t = rows_of::<3, 1>(&tvec)?;
    let mut proj = opencv::core::Vector::<opencv::core::Point2f>::new();
    opencv::calib3d::project_points_def(&obj, &rvec, &tvec, &k, &d, &mut proj)
        .map_err(on_file(image, "reprojection"))?;
    let rms = (proj
        .iter()
        .zip(corners.iter())
        .map(|(a, b)| ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)) as f64)
        .sum::<f64>()
        / proj.len().max(1) as f64)
        .sqrt();
    let rot = Matrix3::from_fn(|i, j| r[i][j]);
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&rot);
    m.fixed_view_mut::<3, 1>(0, 3)
        .copy_from(&Vector3::new(t[0][0], t[1][0], t[2][0]));
    Ok((m, rms))
}

/// Rig B's left camera → rig A's left camera, from the board seen in `image_a` (rig A) and
/// `image_b` (rig B), with each pose's RMS reprojection error.
pub fn rig_to_rig(
    (rig_a, rig_a_path, image_a): (&Rig, &Path, &Path),
    (rig_b, rig_b_path, image_b): (&Rig, &Path, &Path),
    board: &Board,
) -> Result<(Matrix4<f64>, [f64; 2])> {
    let (a, ea) = board_pose(image_a, rig_a, rig_a_path, board)?;
    let (b, eb) = board_pose(image_b, rig_b, rig_b_path, board)?;
    let b_inv = b
        .try_inverse()
        .ok_or_else(|| CoreError::file(image_b, "board pose is singular"))?;
    Ok((a * b_inv, [ea, eb]))
}

/// The 4×4 text format `--extrinsic` reads.
pub fn matrix_text(m: &Matrix4<f64>) -> String {
    (0..4)
        .map(|r| {
            (0..4)
                .map(|c| format!("{:.9}", m[(r, c)]))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}
