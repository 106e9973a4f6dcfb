//! Rig-to-rig registration from one chessboard seen by both rigs' left cameras: the board's pose
//! in each camera (solvePnP on the undistorted corners) gives rig B → rig A without any overlap
//! of the clouds.
use super::chessboard::{find_corners, Board};
use super::cv::{mat_rows, mat_vec, on_file, read_image, rows_of};
use super::rig_file::Rig;
use crate::error::{CoreError, Result};
use nalgebra::{Matrix3, Matrix4, UnitQuaternion, Vector3};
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

/// What a registration found.
#[derive(Clone, Debug)]
pub struct Registration {
    /// Rig B's left camera → rig A's left camera.
    pub b_to_a: Matrix4<f64>,
    /// Per board placement: RMS reprojection error (px) of the pose in A and in B.
    pub pose_rms_px: Vec<[f64; 2]>,
    /// Largest deviation of one placement's transform from the mean: translation (m), rotation (°).
    pub spread: (f64, f64),
}

/// Rig B's left camera → rig A's left camera, from board placements each seen in one image of
/// rig A and one of rig B (`(image_a, image_b)`, the board unmoved between the two). With
/// several placements the transforms are averaged (translations arithmetically, rotations as
/// the normalised mean quaternion), which averages out the depth error of single-view PnP.
pub fn rig_to_rig(
    (rig_a, rig_a_path): (&Rig, &Path),
    (rig_b, rig_b_path): (&Rig, &Path),
    placements: &[(&Path, &Path)],
    board: &Board,
) -> Result<Registration> {
    if placements.is_empty() {
        return Err(CoreError::Input(
            "registration needs at least one board placement".into(),
        ));
    }
    let mut each = Vec::new();
    let mut rms = Vec::new();
    for (image_a, image_b) in placements {
        let (a, ea) = board_pose(image_a, rig_a, rig_a_path, board)?;
        let (b, eb) = board_pose(image_b, rig_b, rig_b_path, board)?;
        let b_inv = b
            .try_inverse()
            .ok_or_else(|| CoreError::file(*image_b, "board pose is singular"))?;
        each.push(a * b_inv);
        rms.push([ea, eb]);
    }
    let rot =
        |m: &Matrix4<f64>| UnitQuaternion::from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned());
    let q0 = rot(&each[0]);
    let mut qsum = nalgebra::Vector4::zeros();
    let mut tsum = Vector3::zeros();
    for m in &each {
        let q = rot(m);
        // q and −q are one rotation: add them on one side.
        let v = if q.coords.dot(&q0.coords) < 0.0 {
            -q.coords
        } else {
            q.coords
        };
        qsum += v;
        tsum += m.fixed_view::<3, 1>(0, 3).into_owned();
    }
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(qsum));
    let t = tsum / each.len() as f64;
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(q.to_rotation_matrix().matrix());
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&t);
    let spread = each.iter().fold((0.0f64, 0.0f64), |(dt, da), e| {
        let et = (e.fixed_view::<3, 1>(0, 3).into_owned() - t).norm();
        let ea = rot(e).angle_to(&q).to_degrees();
        (dt.max(et), da.max(ea))
    });
    Ok(Registration {
        b_to_a: m,
        pose_rms_px: rms,
        spread,
    })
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
