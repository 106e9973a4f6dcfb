//! Stereo sensing, the thesis' robot setup (METHOD.md §6): chessboard calibration of a camera
//! pair into a [`rig_file::Rig`], rectification, StereoSGBM disparity, reprojection to a cloud in
//! the left camera's frame, and the fusion of several rigs into one cloud for detection.
//!
//! Data flow: [`chessboard`] → [`calibrate`] → [`rig_file`]; images + rig → [`rectify`] →
//! [`sgbm`] → [`disparity_map`] → [`reproject`] (all in [`reconstruct`]); rigs → [`register`] →
//! [`views`] (fused cloud). Everything but the rig file needs the `stereo` feature (OpenCV).
pub mod rig_file;

#[cfg(feature = "stereo")]
pub mod calibrate;
pub mod chamfer;
#[cfg(feature = "stereo")]
pub mod chessboard;
#[cfg(feature = "stereo")]
pub mod cv;
pub mod depth_error;
pub mod disparity_error;
pub mod disparity_map;
#[cfg(feature = "stereo")]
pub mod eval_render;
#[cfg(feature = "stereo")]
pub mod icp_refine;
#[cfg(feature = "stereo")]
pub mod reconstruct;
#[cfg(feature = "stereo")]
pub mod rectify;
#[cfg(feature = "stereo")]
pub mod register;
pub mod reproject;
#[cfg(feature = "stereo")]
pub mod sgbm;
#[cfg(all(test, feature = "stereo"))]
mod tests;
#[cfg(feature = "stereo")]
pub mod views;
