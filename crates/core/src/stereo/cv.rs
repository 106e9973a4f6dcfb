//! The few conversions between the project's types and OpenCV's (`Mat`, errors), and reading an
//! image, so the stereo modules stay about stereo.
use super::rig_file::M3;
use crate::error::{CoreError, Result};
use opencv::core::{Mat, Size};
use opencv::prelude::*;
use std::path::Path;

/// An OpenCV failure while working on `path`, as a project error naming the file.
pub(crate) fn on_file<'a>(
    path: &'a Path,
    what: &str,
) -> impl FnOnce(opencv::Error) -> CoreError + 'a {
    let what = what.to_string();
    move |e| CoreError::file(path, format!("{what}: {}", e.message))
}

/// An OpenCV failure not tied to one file.
pub(crate) fn on_input(what: &str) -> impl FnOnce(opencv::Error) -> CoreError + '_ {
    move |e| CoreError::Input(format!("{what}: {}", e.message))
}

/// Reads an 8-bit image (grey, or colour when `colour`) and its `[width, height]`; a missing or
/// undecodable file is an error naming it (OpenCV itself returns an empty image).
pub fn read_image(path: &Path, colour: bool) -> Result<(Mat, [u32; 2])> {
    if !path.is_file() {
        return Err(CoreError::file(path, "cannot read image: no such file"));
    }
    let flag = if colour {
        opencv::imgcodecs::IMREAD_COLOR
    } else {
        opencv::imgcodecs::IMREAD_GRAYSCALE
    };
    let img = opencv::imgcodecs::imread(path, flag).map_err(on_file(path, "cannot read image"))?;
    if img.empty() {
        return Err(CoreError::file(
            path,
            "cannot read image: not a format OpenCV decodes (PNG, JPEG, …)",
        ));
    }
    let size = [img.cols() as u32, img.rows() as u32];
    Ok((img, size))
}

/// The bytes of a grey image (row-major) and its `[width, height]`.
pub fn read_grey_bytes(path: &Path) -> Result<(Vec<u8>, [u32; 2])> {
    let (img, size) = read_image(path, false)?;
    let bytes = img
        .data_bytes()
        .map_err(on_file(path, "cannot read image"))?
        .to_vec();
    Ok((bytes, size))
}

/// Reads a left/right pair; errors name the right image when the sizes differ.
pub fn read_pair(left: &Path, right: &Path, colour: bool) -> Result<(Mat, Mat, [u32; 2])> {
    let (l, ls) = read_image(left, colour)?;
    let (r, rs) = read_image(right, colour)?;
    if ls != rs {
        return Err(CoreError::file(
            right,
            format!(
                "image is {}×{} but its left image {} is {}×{}: a stereo pair needs one size",
                rs[0],
                rs[1],
                left.display(),
                ls[0],
                ls[1]
            ),
        ));
    }
    Ok((l, r, ls))
}

pub(crate) fn size(s: [u32; 2]) -> Size {
    Size::new(s[0] as i32, s[1] as i32)
}

pub(crate) fn mat_rows<const C: usize>(rows: &[[f64; C]]) -> Mat {
    Mat::from_slice_2d(rows).expect("a small f64 matrix always fits")
}

pub(crate) fn mat_vec(v: &[f64]) -> Mat {
    Mat::from_slice(v)
        .and_then(|m| m.try_clone())
        .expect("a small f64 vector always fits")
}

/// The entries of an `R×C` f64 matrix (`R·C` entries in row order also accepted from a vector).
pub(crate) fn rows_of<const R: usize, const C: usize>(m: &Mat) -> Result<[[f64; C]; R]> {
    let mut f = Mat::default();
    m.convert_to(&mut f, opencv::core::CV_64F, 1.0, 0.0)
        .map_err(on_input("matrix conversion"))?;
    let v: Vec<f64> = f
        .reshape(1, 1)
        .and_then(|r| r.to_vec_2d::<f64>())
        .map_err(on_input("matrix conversion"))?
        .concat();
    if v.len() != R * C {
        return Err(CoreError::Input(format!(
            "expected a {R}×{C} matrix, OpenCV returned {} values",
            v.len()
        )));
    }
    let mut out = [[0.0; C]; R];
    for r in 0..R {
        for c in 0..C {
            out[r][c] = v[r * C + c];
        }
    }
    Ok(out)
}

pub(crate) fn m3(m: &Mat) -> Result<M3> {
    rows_of::<3, 3>(m)
}

/// All entries of a matrix or vector in row order.
pub(crate) fn values(m: &Mat) -> Result<Vec<f64>> {
    let mut f = Mat::default();
    m.convert_to(&mut f, opencv::core::CV_64F, 1.0, 0.0)
        .map_err(on_input("matrix conversion"))?;
    Ok(f.reshape(1, 1)
        .and_then(|r| r.to_vec_2d::<f64>())
        .map_err(on_input("matrix conversion"))?
        .concat())
}
