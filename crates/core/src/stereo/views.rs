//! Several stereo rigs → one cloud: each pair reconstructed in its left camera's frame, moved by
//! its rig → target extrinsic, fused with one viewpoint per rig (what `detect --stereo` runs on).
use super::reconstruct::{reconstruct, ReconstructOptions, StageTimes};
use super::rig_file::Rig;
use crate::cloud::io::{apply_extrinsic, fuse, load_extrinsic};
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use std::path::PathBuf;

/// One rig's images and where its cloud goes.
#[derive(Clone, Debug, PartialEq)]
pub struct StereoView {
    pub rig: PathBuf,
    pub left: PathBuf,
    pub right: PathBuf,
    /// 4×4 rig (left camera) → target transform; `None` keeps the left camera's frame.
    pub extrinsic: Option<PathBuf>,
}

impl StereoView {
    /// Parses `RIG:LEFT:RIGHT`.
    pub fn parse(spec: &str) -> Result<StereoView> {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 3 || parts.iter().any(|p| p.is_empty()) {
            return Err(CoreError::Input(format!(
                "--stereo '{spec}': expected RIG:LEFT:RIGHT (rig file, left image, right image)"
            )));
        }
        Ok(StereoView {
            rig: parts[0].into(),
            left: parts[1].into(),
            right: parts[2].into(),
            extrinsic: None,
        })
    }
}

/// The fused cloud of `views` and the per-view stage timings. Every rig file and extrinsic is
/// read and checked before any pair is reconstructed, so a bad file fails fast.
pub fn stereo_cloud(
    views: &[StereoView],
    opts: &ReconstructOptions,
) -> Result<(PointCloud, Vec<StageTimes>)> {
    let mut prepared = Vec::with_capacity(views.len());
    for v in views {
        let rig = Rig::load(&v.rig)?;
        let t = v.extrinsic.as_ref().map(load_extrinsic).transpose()?;
        prepared.push((v, rig, t));
    }
    let mut clouds = Vec::with_capacity(views.len());
    let mut timings = Vec::with_capacity(views.len());
    for (v, rig, t) in prepared {
        let mut r = reconstruct(&v.left, &v.right, &rig, &v.rig, opts)?;
        if let Some(t) = t {
            apply_extrinsic(&mut r.cloud, t);
        }
        clouds.push(r.cloud);
        timings.push(r.timings_ms);
    }
    Ok((fuse(clouds), timings))
}
