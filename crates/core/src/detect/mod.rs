//! Detection on a real point cloud, stage by stage: contact sampling, patch extraction, pairing,
//! pair scoring, NMS, grasp poses (DESIGN.md data flow).
pub mod explain;
pub mod extract;
pub mod gripper;
pub mod nms;
pub mod obstacles;
pub mod occlusion;
pub mod options;
pub mod output;
pub mod pairing;
pub mod pipeline;
pub mod pose;
pub mod ranking;
pub mod sampling;
pub mod views;

pub use extract::{ExtractMode, PatchExtractor};
pub use pairing::Pairing;
