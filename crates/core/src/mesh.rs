//! Triangle meshes: the real objects we sample clouds from, render, and check grasps against.
use crate::geometry::P3;

/// An indexed triangle mesh in metres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<P3>,
    pub triangles: Vec<[u32; 3]>,
}
