//! Triangle meshes: the real objects we sample clouds from, render, and check grasps against.
use crate::geometry::P3;

/// An indexed triangle mesh in metres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<P3>,
    pub triangles: Vec<[u32; 3]>,
}

/// Why a [`TriMesh`] is unusable (see [`TriMesh::validate`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshProblem {
    #[error("mesh has no vertices")]
    NoVertices,
    #[error("mesh has no faces")]
    NoFaces,
    #[error("non-finite vertex coordinate at point index {index}: {vertex:?}")]
    NonFinite { index: usize, vertex: P3 },
    #[error("face {face} has vertex index out of range ({triangle:?}, {vertices} vertices)")]
    IndexOutOfRange {
        face: usize,
        triangle: [u32; 3],
        vertices: usize,
    },
}

impl TriMesh {
    /// Checks, in this order, that the mesh has vertices and faces, that every vertex is finite
    /// and that every index is in range: what sampling, ray casting and rendering rely on.
    pub fn validate(&self) -> Result<(), MeshProblem> {
        if self.vertices.is_empty() {
            return Err(MeshProblem::NoVertices);
        }
        if self.triangles.is_empty() {
            return Err(MeshProblem::NoFaces);
        }
        if let Some(index) = self
            .vertices
            .iter()
            .position(|p| !p.iter().all(|v| v.is_finite()))
        {
            return Err(MeshProblem::NonFinite {
                index,
                vertex: self.vertices[index],
            });
        }
        let n = self.vertices.len();
        if let Some(face) = self
            .triangles
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= n))
        {
            return Err(MeshProblem::IndexOutOfRange {
                face,
                triangle: self.triangles[face],
                vertices: n,
            });
        }
        Ok(())
    }

    /// Axis-aligned bounds `(min, max)` of the finite vertices; `None` without any.
    pub fn bounds(&self) -> Option<(P3, P3)> {
        crate::geometry::bounds(&self.vertices)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_and_bounds() {
        let tri = TriMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 2.0, -1.0]],
            triangles: vec![[0, 1, 2]],
        };
        assert_eq!(tri.validate(), Ok(()));
        assert_eq!(tri.bounds(), Some(([0.0, 0.0, -1.0], [1.0, 2.0, 0.0])));
        assert_eq!(TriMesh::default().validate(), Err(MeshProblem::NoVertices));
        assert_eq!(TriMesh::default().bounds(), None);
        let no_faces = TriMesh {
            triangles: vec![],
            ..tri.clone()
        };
        assert_eq!(no_faces.validate(), Err(MeshProblem::NoFaces));
        let mut nan = tri.clone();
        nan.vertices[1][2] = f32::NAN;
        assert!(matches!(
            nan.validate(),
            Err(MeshProblem::NonFinite { index: 1, .. })
        ));
        assert_eq!(nan.bounds(), Some(([0.0, 0.0, -1.0], [0.0, 2.0, 0.0])));
        let oob = TriMesh {
            triangles: vec![[0, 1, 2], [0, 1, 3]],
            ..tri
        };
        let e = oob.validate().unwrap_err().to_string();
        assert!(e.contains("face 1") && e.contains("out of range"), "{e}");
    }
}
