//! The SGBM and depth-range flags shared by `stereo reconstruct`, `stereo disparity-error` and
//! `detect --stereo`: every OpenCV parameter, starting from a preset.
use rcvgrasp_core::stereo::reconstruct::ReconstructOptions;
use rcvgrasp_core::stereo::reproject::DepthRange;
use rcvgrasp_core::stereo::sgbm::{SgbmMode, SgbmParams};

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresetArg {
    /// This project's defaults for a 1080p rig (grey, block 5, 256 disparities, 3-way mode).
    Default,
    /// OpenCV's samples/cpp/stereo_match.cpp defaults (colour, block 3, width/8 disparities).
    OpencvSample,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeArg {
    Sgbm,
    Hh,
    Sgbm3way,
    Hh4,
}

#[derive(clap::Args, Clone, Debug)]
pub struct SgbmArgs {
    /// Starting values of every SGBM parameter; the flags below override them one by one.
    #[arg(long, value_enum, default_value = "default")]
    pub preset: PresetArg,
    /// Smallest disparity searched (px) [default preset: 0].
    #[arg(long, allow_hyphen_values = true)]
    pub min_disparity: Option<i32>,
    /// Disparities searched, a multiple of 16 [default preset: 256; 1080p, 6 cm baseline:
    /// down to ~0.33 m].
    #[arg(long)]
    pub num_disparities: Option<i32>,
    /// Matched block size, odd [default preset: 5].
    #[arg(long)]
    pub block_size: Option<i32>,
    /// Smoothness penalty P1 [default: 8·channels·block²].
    #[arg(long)]
    pub p1: Option<i32>,
    /// Smoothness penalty P2 > P1 [default: 32·channels·block²].
    #[arg(long)]
    pub p2: Option<i32>,
    /// Left-right consistency check: largest left/right disparity difference (px); negative
    /// disables it [default preset: 1].
    #[arg(long, allow_hyphen_values = true)]
    pub disp12_max_diff: Option<i32>,
    /// Pre-filter clipping, 1–63 [default preset: 63].
    #[arg(long)]
    pub pre_filter_cap: Option<i32>,
    /// Uniqueness margin (%) [default preset: 10].
    #[arg(long)]
    pub uniqueness_ratio: Option<i32>,
    /// Largest speckle removed (px, 0 disables) [default preset: 100].
    #[arg(long)]
    pub speckle_window_size: Option<i32>,
    /// Disparity variation within a speckle (px) [default preset: 2].
    #[arg(long)]
    pub speckle_range: Option<i32>,
    /// SGBM mode [default preset: sgbm3way].
    #[arg(long, value_enum)]
    pub mode: Option<ModeArg>,
    /// Match the colour images instead of grey ones (P1/P2 defaults scale by 3).
    #[arg(long)]
    pub colour: bool,
    /// Nearest depth kept (m).
    #[arg(long, default_value_t = 0.1)]
    pub min_depth: f32,
    /// Farthest depth kept (m).
    #[arg(long, default_value_t = 3.0)]
    pub max_depth: f32,
}

impl SgbmArgs {
    /// The SGBM parameters for images `width` pixels wide.
    pub fn params(&self, width: u32) -> SgbmParams {
        let mut p = match self.preset {
            PresetArg::Default => SgbmParams::default(),
            PresetArg::OpencvSample => SgbmParams::opencv_sample(width),
        };
        p.colour |= self.colour;
        if let Some(v) = self.min_disparity {
            p.min_disparity = v;
        }
        if let Some(v) = self.num_disparities {
            p.num_disparities = v;
        }
        if let Some(v) = self.block_size {
            p.block_size = v;
        }
        let cn = if p.colour { 3 } else { 1 };
        p.p1 = self.p1.unwrap_or(8 * cn * p.block_size * p.block_size);
        p.p2 = self.p2.unwrap_or(32 * cn * p.block_size * p.block_size);
        if let Some(v) = self.disp12_max_diff {
            p.disp12_max_diff = v;
        }
        if let Some(v) = self.pre_filter_cap {
            p.pre_filter_cap = v;
        }
        if let Some(v) = self.uniqueness_ratio {
            p.uniqueness_ratio = v;
        }
        if let Some(v) = self.speckle_window_size {
            p.speckle_window_size = v;
        }
        if let Some(v) = self.speckle_range {
            p.speckle_range = v;
        }
        if let Some(m) = self.mode {
            p.mode = match m {
                ModeArg::Sgbm => SgbmMode::Sgbm,
                ModeArg::Hh => SgbmMode::Hh,
                ModeArg::Sgbm3way => SgbmMode::Sgbm3Way,
                ModeArg::Hh4 => SgbmMode::Hh4,
            };
        }
        p
    }

    pub fn options(&self, width: u32) -> ReconstructOptions {
        ReconstructOptions {
            sgbm: self.params(width),
            range: DepthRange {
                min_m: self.min_depth,
                max_m: self.max_depth,
            },
        }
    }
}
