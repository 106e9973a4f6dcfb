//! Undistortion + rectification maps of a rig, built once and applied to every pair, so SGBM
//! searches along image rows.
use super::cv::{mat_rows, mat_vec, on_input, size};
use super::rig_file::Rig;
use crate::error::Result;
use opencv::core::{Mat, Scalar};

/// The remap tables of both cameras.
pub struct Rectifier {
    left: (Mat, Mat),
    right: (Mat, Mat),
}

impl Rectifier {
    pub fn new(rig: &Rig) -> Result<Rectifier> {
        let sz = size(rig.image_size);
        let map = |k, d: &[f64], r, p: &[[f64; 4]; 3]| -> Result<(Mat, Mat)> {
            let (mut m1, mut m2) = (Mat::default(), Mat::default());
            opencv::calib3d::init_undistort_rectify_map(
                &mat_rows(k),
                &mat_vec(d),
                &mat_rows(r),
                &mat_rows(p),
                sz,
                opencv::core::CV_16SC2,
                &mut m1,
                &mut m2,
            )
            .map_err(on_input("rectification maps"))?;
            Ok((m1, m2))
        };
        Ok(Rectifier {
            left: map(&rig.k1, &rig.d1, &rig.r1, &rig.p1)?,
            right: map(&rig.k2, &rig.d2, &rig.r2, &rig.p2)?,
        })
    }

    /// The rectified left and right images (bilinear).
    pub fn apply(&self, left: &Mat, right: &Mat) -> Result<(Mat, Mat)> {
        let remap = |img: &Mat, (m1, m2): &(Mat, Mat)| -> Result<Mat> {
            let mut out = Mat::default();
            opencv::imgproc::remap(
                img,
                &mut out,
                m1,
                m2,
                opencv::imgproc::INTER_LINEAR,
                opencv::core::BORDER_CONSTANT,
                Scalar::default(),
            )
            .map_err(on_input("rectifying"))?;
            Ok(out)
        };
        Ok((remap(left, &self.left)?, remap(right, &self.right)?))
    }
}
