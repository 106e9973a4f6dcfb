//! One stereo pair → one point cloud: read, check against the rig, rectify, SGBM, reproject.
use super::cv::{on_input, read_pair};
use super::disparity_map::DisparityMap;
use super::rectify::Rectifier;
use super::reproject::{reproject, DepthRange};
use super::rig_file::Rig;
use super::sgbm::{disparity, SgbmParams};
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use opencv::core::Mat;
use opencv::prelude::*;
use std::path::Path;
use std::time::Instant;

/// How a pair is turned into a cloud.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReconstructOptions {
    pub sgbm: SgbmParams,
    pub range: DepthRange,
}

impl Default for ReconstructOptions {
    /// The project's SGBM defaults and 0.1–3 m: a table-top workspace seen from a robot's rig.
    fn default() -> Self {
        ReconstructOptions {
            sgbm: SgbmParams::default(),
            range: DepthRange {
                min_m: 0.1,
                max_m: 3.0,
            },
        }
    }
}

/// Stage name → milliseconds, in the order the stages ran.
pub type StageTimes = Vec<(&'static str, f64)>;

/// A reconstructed pair.
pub struct Reconstruction {
    /// Metres, left camera frame, viewpoint at its origin.
    pub cloud: PointCloud,
    pub disparity: DisparityMap,
    /// Rectified-left depth per pixel (m), NaN where no point was kept.
    pub depth: Vec<f32>,
    pub timings_ms: StageTimes,
}

/// Reconstructs the pair `left`/`right` with the rig read from `rig_path`. Errors name the file:
/// images of different sizes (the right one), images of another size than the rig's (the image),
/// a disparity map without any valid pixel or without any point in range (the left image).
pub fn reconstruct(
    left: &Path,
    right: &Path,
    rig: &Rig,
    rig_path: &Path,
    opts: &ReconstructOptions,
) -> Result<Reconstruction> {
    if !(opts.range.min_m > 0.0 && opts.range.max_m > opts.range.min_m) {
        return Err(CoreError::Input(format!(
            "depth range must satisfy 0 < min < max, got {}–{} m",
            opts.range.min_m, opts.range.max_m
        )));
    }
    let mut timings = Vec::new();
    let t = Instant::now();
    let (l, r, size) = read_pair(left, right, opts.sgbm.colour)?;
    rig.check_size(size, left, rig_path)?;
    timings.push(("read", t.elapsed().as_secs_f64() * 1e3));
    let t = Instant::now();
    let (lr, rr) = Rectifier::new(rig)?.apply(&l, &r)?;
    timings.push(("rectify", t.elapsed().as_secs_f64() * 1e3));
    let t = Instant::now();
    let map = disparity_map(&disparity(&lr, &rr, &opts.sgbm)?, &opts.sgbm)?;
    timings.push(("sgbm", t.elapsed().as_secs_f64() * 1e3));
    // Disparity 0 is a point at infinity (the rigs are rectified for zero disparity there).
    if !map.raw.iter().any(|&r| r > map.invalid && r > 0) {
        return Err(CoreError::file(
            left,
            "the disparity map has no valid pixel (none with a positive disparity): the pair has \
             no texture SGBM can match, or the disparity search (--min-disparity, \
             --num-disparities) misses the scene",
        ));
    }
    let t = Instant::now();
    let (cloud, depth) = reproject(&map, rig, opts.range);
    timings.push(("reproject", t.elapsed().as_secs_f64() * 1e3));
    if cloud.points.is_empty() {
        return Err(CoreError::file(
            left,
            format!(
                "no reprojected point lies within {}–{} m ({} pixels had a disparity): check the \
                 rig file and --min-depth/--max-depth",
                opts.range.min_m,
                opts.range.max_m,
                map.valid_count()
            ),
        ));
    }
    Ok(Reconstruction {
        cloud,
        disparity: map,
        depth,
        timings_ms: timings,
    })
}

/// Only SGBM on an already rectified pair (Middlebury-style data that needs no rig).
pub fn disparity_of_rectified(
    left: &Path,
    right: &Path,
    sgbm: &SgbmParams,
) -> Result<DisparityMap> {
    let (l, r, _) = read_pair(left, right, sgbm.colour)?;
    disparity_map(&disparity(&l, &r, sgbm)?, sgbm)
}

/// SGBM's 16-bit fixed-point disparity `Mat`, copied out with the value `sgbm` marks invalid.
fn disparity_map(disp: &Mat, sgbm: &SgbmParams) -> Result<DisparityMap> {
    Ok(DisparityMap {
        width: disp.cols() as usize,
        height: disp.rows() as usize,
        raw: disp
            .data_typed::<i16>()
            .map_err(on_input("disparity map"))?
            .to_vec(),
        invalid: sgbm.invalid_raw(),
    })
}
