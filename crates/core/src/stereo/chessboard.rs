//! Chessboard corners with sub-pixel refinement: the measurements every calibration and the rig
//! registration start from.
use super::cv::on_file;
use crate::error::Result;
use opencv::core::{Mat, Point2f, Point3f, Size, TermCriteria, Vector};
use std::path::Path;

/// A chessboard: inner corners (columns × rows) and the square side in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Board {
    pub cols: u32,
    pub rows: u32,
    pub square_m: f64,
}

impl Board {
    /// The corners in the board frame (z = 0, row-major as `findChessboardCorners` orders them).
    pub fn object_points(&self) -> Vector<Point3f> {
        let mut v = Vector::new();
        for r in 0..self.rows {
            for c in 0..self.cols {
                v.push(Point3f::new(
                    (c as f64 * self.square_m) as f32,
                    (r as f64 * self.square_m) as f32,
                    0.0,
                ));
            }
        }
        v
    }

    pub fn label(&self) -> String {
        format!("{}×{}", self.cols, self.rows)
    }
}

/// The board's corners in the grey image `img` (read from `path`, named in errors), refined to
/// sub-pixel accuracy; `None` when the whole board is not found.
pub fn find_corners(img: &Mat, board: &Board, path: &Path) -> Result<Option<Vector<Point2f>>> {
    let mut corners = Vector::<Point2f>::new();
    let flags =
        opencv::calib3d::CALIB_CB_ADAPTIVE_THRESH | opencv::calib3d::CALIB_CB_NORMALIZE_IMAGE;
    let pattern = Size::new(board.cols as i32, board.rows as i32);
    let found = opencv::calib3d::find_chessboard_corners(img, pattern, &mut corners, flags)
        .map_err(on_file(path, "chessboard detection failed"))?;
    if !found || corners.len() != (board.cols * board.rows) as usize {
        return Ok(None);
    }
    // 11×11 search window and 30 iterations / 0.01 px, as OpenCV's stereo_calib sample.
    let criteria = TermCriteria::new(
        opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS,
        30,
        0.01,
    )
    .map_err(on_file(path, "corner refinement"))?;
    opencv::imgproc::corner_sub_pix(
        img,
        &mut corners,
        Size::new(11, 11),
        Size::new(-1, -1),
        criteria,
    )
    .map_err(on_file(path, "corner refinement failed"))?;
    Ok(Some(corners))
}
