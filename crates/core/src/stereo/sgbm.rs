//! StereoSGBM with every parameter of OpenCV's exposed, and the two settings this project
//! measures: its own defaults for a thesis-like 1080p rig and the `stereo_match` sample's.
use super::cv::on_input;
use crate::error::{CoreError, Result};
use opencv::calib3d::StereoSGBM;
use opencv::core::Mat;
use opencv::prelude::*;

/// OpenCV's SGBM modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SgbmMode {
    /// 5 directions, single-threaded cost aggregation.
    Sgbm,
    /// Full 8 directions (slow, memory-hungry).
    Hh,
    /// 3 directions, multi-threaded: the fast one.
    Sgbm3Way,
    /// 4 directions.
    Hh4,
}

impl SgbmMode {
    fn cv(self) -> i32 {
        match self {
            SgbmMode::Sgbm => opencv::calib3d::StereoSGBM_MODE_SGBM,
            SgbmMode::Hh => opencv::calib3d::StereoSGBM_MODE_HH,
            SgbmMode::Sgbm3Way => opencv::calib3d::StereoSGBM_MODE_SGBM_3WAY,
            SgbmMode::Hh4 => opencv::calib3d::StereoSGBM_MODE_HH4,
        }
    }
}

/// `StereoSGBM::create`'s parameters (OpenCV's names and meaning).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SgbmParams {
    pub min_disparity: i32,
    /// A positive multiple of 16.
    pub num_disparities: i32,
    /// Odd, ≥ 1.
    pub block_size: i32,
    /// Penalty of a ±1 disparity change between neighbours (smoothness).
    pub p1: i32,
    /// Penalty of a larger change; must exceed `p1`.
    pub p2: i32,
    /// Left-right consistency: largest allowed difference (px) between the left→right and
    /// right→left disparities; negative disables the check.
    pub disp12_max_diff: i32,
    pub pre_filter_cap: i32,
    /// Margin (%) by which the best cost must beat the second best.
    pub uniqueness_ratio: i32,
    /// Largest speckle (px) removed as noise; 0 disables speckle filtering.
    pub speckle_window_size: i32,
    /// Largest disparity variation within a connected component (px, multiplied by 16 inside).
    pub speckle_range: i32,
    pub mode: SgbmMode,
    /// Match colour images (P1/P2 are then per-channel scaled by the caller, as OpenCV's sample).
    pub colour: bool,
}

impl Default for SgbmParams {
    /// Chosen by measurement on the synthetic 1080p rig (docs/stereo/README.md): a 5 px block,
    /// the sample's penalties scaled to one grey channel, 3-way mode for speed on 2 cores.
    fn default() -> Self {
        let b = 5;
        SgbmParams {
            min_disparity: 0,
            num_disparities: 256,
            block_size: b,
            p1: 8 * b * b,
            p2: 32 * b * b,
            disp12_max_diff: 1,
            pre_filter_cap: 63,
            uniqueness_ratio: 10,
            speckle_window_size: 100,
            speckle_range: 2,
            mode: SgbmMode::Sgbm3Way,
            colour: false,
        }
    }
}

impl SgbmParams {
    /// OpenCV's `samples/cpp/stereo_match.cpp` with its defaults (`--algorithm=sgbm`, no
    /// `--blocksize`, no `--max-disparity`): colour input, block 3, P1 = 8·3·3², P2 = 32·3·3²,
    /// `numberOfDisparities = ((width / 8) + 15) & -16`, preFilterCap 63, uniqueness 10,
    /// speckle window 100, speckle range 32, disp12MaxDiff 1, MODE_SGBM.
    pub fn opencv_sample(width: u32) -> Self {
        let (b, cn) = (3, 3);
        SgbmParams {
            min_disparity: 0,
            num_disparities: ((width as i32 / 8) + 15) & -16,
            block_size: b,
            p1: 8 * cn * b * b,
            p2: 32 * cn * b * b,
            disp12_max_diff: 1,
            pre_filter_cap: 63,
            uniqueness_ratio: 10,
            speckle_window_size: 100,
            speckle_range: 32,
            mode: SgbmMode::Sgbm,
            colour: true,
        }
    }

    /// Errors on values OpenCV would reject or silently misuse.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.num_disparities <= 0 || self.num_disparities % 16 != 0 {
            return Err(format!(
                "num-disparities must be a positive multiple of 16, got {}",
                self.num_disparities
            ));
        }
        if self.block_size < 1 || self.block_size % 2 == 0 || self.block_size > 51 {
            return Err(format!(
                "block-size must be odd, 1–51, got {}",
                self.block_size
            ));
        }
        if self.p1 < 0 || self.p2 <= self.p1 {
            return Err(format!(
                "need 0 ≤ p1 < p2, got p1 = {}, p2 = {}",
                self.p1, self.p2
            ));
        }
        if self.uniqueness_ratio < 0 || self.speckle_window_size < 0 || self.speckle_range < 0 {
            return Err(
                "uniqueness-ratio, speckle-window-size and speckle-range must be ≥ 0".into(),
            );
        }
        if self.pre_filter_cap < 1 || self.pre_filter_cap > 63 {
            return Err(format!(
                "pre-filter-cap must be 1–63, got {}",
                self.pre_filter_cap
            ));
        }
        Ok(())
    }

    /// The value SGBM writes where it found no disparity (fixed point, ×16).
    pub fn invalid_raw(&self) -> i16 {
        ((self.min_disparity - 1) * 16) as i16
    }
}

/// The disparity of a rectified pair in OpenCV's fixed point (`CV_16S`, pixels × 16; invalid
/// pixels hold [`SgbmParams::invalid_raw`]).
pub fn disparity(left: &Mat, right: &Mat, p: &SgbmParams) -> Result<Mat> {
    p.validate().map_err(CoreError::Input)?;
    let mut sgbm = StereoSGBM::create(
        p.min_disparity,
        p.num_disparities,
        p.block_size,
        p.p1,
        p.p2,
        p.disp12_max_diff,
        p.pre_filter_cap,
        p.uniqueness_ratio,
        p.speckle_window_size,
        p.speckle_range,
        p.mode.cv(),
    )
    .map_err(on_input("StereoSGBM"))?;
    let mut disp = Mat::default();
    sgbm.compute(left, right, &mut disp)
        .map_err(on_input("StereoSGBM"))?;
    Ok(disp)
}
