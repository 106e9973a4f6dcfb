//! Point clouds from sensors and files, the assembly of one run's inputs ([`inputs`]), and their
//! preprocessing.
use crate::geometry::P3;

/// A point cloud in metres, in one frame (the frame of the first input, usually a camera).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    pub points: Vec<P3>,
    /// Unit normals, oriented outward (toward the viewpoints), when known.
    pub normals: Option<Vec<P3>>,
    /// Sensor origins in the cloud's frame; normals are oriented toward the nearest one.
    pub viewpoints: Vec<P3>,
}

pub mod farthest;
pub mod grid;
pub mod index;
pub mod inputs;
pub mod io;
pub mod object_mask;
pub mod preprocess;
pub mod segmentation;
pub mod view_depth;
