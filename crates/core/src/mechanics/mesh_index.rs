//! A validated, BVH-backed copy of a [`TriMesh`] for ray casting and inside tests.
//!
//! parry3d's `TriMesh` builds a QBVH once, so every query after construction is logarithmic in
//! the triangle count. Building it `assert!`s on an empty index buffer and indexes vertices
//! unchecked, so [`MeshIndex::new`] validates the mesh first and reports bad input as an error.
use crate::error::{CoreError, Result};
use crate::geometry::{norm, sub, P3};
use crate::mesh::TriMesh;
use parry3d::math::{Point, Vector};
use parry3d::query::{Ray, RayCast};

/// A ray hit: distance along the (unnormalised) ray direction, world point, and the unit normal
/// of the hit face, flipped to face the ray origin (so it is the outward normal wherever a ray
/// enters a closed surface from outside, whatever the triangle winding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub point: P3,
    pub normal: P3,
}

/// A mesh ready for repeated queries. Build it once when you query a mesh many times.
pub struct MeshIndex {
    shape: parry3d::shape::TriMesh,
    /// Bounding-box diagonal, used to scale numerical offsets.
    diag: f32,
    lo: P3,
    hi: P3,
}

impl MeshIndex {
    /// Validates `mesh` ([`TriMesh::validate`]: vertices and triangles present, finite vertices,
    /// indices in range) and builds the BVH.
    pub fn new(mesh: &TriMesh) -> Result<Self> {
        mesh.validate()
            .map_err(|problem| CoreError::Input(problem.to_string()))?;
        let (lo, hi) = mesh.bounds().expect("a valid mesh has vertices");
        let vertices = mesh
            .vertices
            .iter()
            .map(|v| Point::new(v[0], v[1], v[2]))
            .collect();
        let shape = parry3d::shape::TriMesh::new(vertices, mesh.triangles.clone());
        Ok(Self {
            shape,
            diag: norm(sub(hi, lo)),
            lo,
            hi,
        })
    }

    /// The parry3d shape, for queries this type does not wrap.
    pub fn shape(&self) -> &parry3d::shape::TriMesh {
        &self.shape
    }

    /// Axis-aligned bounds `(min, max)` of the vertices.
    pub fn bounds(&self) -> (P3, P3) {
        (self.lo, self.hi)
    }

    /// First hit of the ray `origin + t·dir`, `0 ≤ t ≤ max_t`.
    pub fn ray(&self, origin: P3, dir: P3, max_t: f32) -> Option<Hit> {
        let ray = Ray::new(Point::from(origin), Vector::from(dir));
        let hit = self
            .shape
            .cast_local_ray_and_get_normal(&ray, max_t, true)?;
        let p = ray.point_at(hit.time_of_impact);
        let mut n: P3 = hit.normal.into();
        // parry already turns the normal toward the origin; enforce it for robustness.
        if crate::geometry::dot(n, dir) > 0.0 {
            n = n.map(|c| -c);
        }
        Some(Hit {
            t: hit.time_of_impact,
            point: p.into(),
            normal: n,
        })
    }

    /// Whether `p` is inside the closed surface, by ray-crossing parity. Three skewed directions
    /// vote, so a ray that grazes an edge (counted twice or not at all) cannot flip the answer
    /// alone. Meaningful only for closed (watertight) meshes.
    pub fn contains(&self, p: P3) -> bool {
        if (0..3).any(|k| p[k] < self.lo[k] || p[k] > self.hi[k]) {
            return false;
        }
        const DIRS: [P3; 3] = [
            [0.577_35, 0.577_35, 0.577_35],
            [-0.267_26, 0.534_52, -0.801_78],
            [0.872_87, -0.218_22, -0.436_44],
        ];
        let votes = DIRS
            .iter()
            .filter(|&&d| self.crossings(p, d) % 2 == 1)
            .count();
        votes >= 2
    }

    fn crossings(&self, p: P3, dir: P3) -> usize {
        let eps = (self.diag * 1e-6).max(1e-7);
        let max_t = self.diag * 2.0 + 1.0;
        let mut origin = p;
        let mut count = 0;
        // Bounded so a degenerate mesh cannot loop forever.
        for _ in 0..10_000 {
            match self.shape.cast_local_ray(
                &Ray::new(Point::from(origin), Vector::from(dir)),
                max_t,
                false,
            ) {
                Some(t) => {
                    count += 1;
                    let step = t + eps;
                    origin = [
                        origin[0] + dir[0] * step,
                        origin[1] + dir[1] * step,
                        origin[2] + dir[2] * step,
                    ];
                }
                None => break,
            }
        }
        count
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::primitives::box_mesh;

    #[test]
    fn rejects_bad_meshes() {
        assert!(MeshIndex::new(&TriMesh::default()).is_err());
        let bad = TriMesh {
            vertices: vec![[0.0; 3]; 2],
            triangles: vec![[0, 1, 2]],
        };
        assert!(MeshIndex::new(&bad).is_err());
        let nan = TriMesh {
            vertices: vec![[f32::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        assert!(MeshIndex::new(&nan).is_err());
    }

    #[test]
    fn inside_test_on_a_box() {
        let idx = MeshIndex::new(&box_mesh([0.0; 3], [0.1, 0.2, 0.3])).unwrap();
        assert!(idx.contains([0.0, 0.0, 0.0]));
        assert!(idx.contains([0.09, -0.19, 0.29]));
        assert!(!idx.contains([0.11, 0.0, 0.0]));
        assert!(!idx.contains([0.0, 0.0, -0.31]));
    }

    #[test]
    fn ray_normal_faces_the_origin() {
        let idx = MeshIndex::new(&box_mesh([0.0; 3], [0.5; 3])).unwrap();
        let h = idx.ray([0.0, 0.0, -2.0], [0.0, 0.0, 1.0], 10.0).unwrap();
        assert!((h.t - 1.5).abs() < 1e-6);
        assert!((h.normal[2] + 1.0).abs() < 1e-6);
    }
}
