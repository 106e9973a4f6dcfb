//! The mesh's own outward normal at (nearly) any point, from a dense area-uniform sampling of the
//! mesh ([`sample_mesh`] orients each sample's facet normal outward by the signed volume): the mean
//! of the sample normals within [`SMOOTHING_RADIUS`] of the nearest sample. With 100 000 samples the
//! nearest one is well under a millimetre away on the YCB objects, so this stands in for "the
//! normal at the nearest mesh surface point". Averaging over 3 mm (a seventh of the 20 mm patch,
//! area-weighted because the samples are) keeps the facet noise of scanned meshes, several degrees
//! from triangle to triangle, out of an 8° antipodal test, without smoothing away real edges.
use crate::cloud::index::CloudIndex;
use crate::cloud::io::sample_mesh;
use crate::geometry::{add, dot, norm, normalize, P3};
use crate::mesh::TriMesh;
use crate::{CoreError, Result};

/// Radius (m) over which sample normals are averaged.
pub const SMOOTHING_RADIUS: f32 = 0.003;

pub struct TrueNormals {
    points: Vec<P3>,
    normals: Vec<P3>,
    index: CloudIndex,
}

impl TrueNormals {
    /// Samples `count` points of `mesh` (seeded).
    pub fn new(mesh: &TriMesh, count: usize, seed: u64) -> Result<Self> {
        let cloud = sample_mesh(mesh, count, seed)?;
        let normals = cloud
            .normals
            .ok_or_else(|| CoreError::Input("mesh sampling returned no normals".into()))?;
        Ok(Self {
            index: CloudIndex::new(&cloud.points),
            points: cloud.points,
            normals,
        })
    }

    /// `(nearest surface sample, its outward normal)`.
    pub fn nearest(&self, p: P3) -> Option<(P3, P3)> {
        let i = *self.index.nearest(&p, 1).first()?;
        Some((self.points[i], self.normals[i]))
    }

    /// Outward mesh normal near `p` (smoothed, see the module doc); `None` only when `p` is not
    /// finite.
    pub fn at(&self, p: P3) -> Option<P3> {
        let (q, n) = self.nearest(p)?;
        let sum = self
            .index
            .within(&q, SMOOTHING_RADIUS)
            .into_iter()
            .map(|i| self.normals[i])
            // Samples across a thin wall face the other way: not this surface.
            .filter(|m| dot(*m, n) > 0.0)
            .fold([0.0; 3], add);
        Some(if norm(sum) > 1e-9 { normalize(sum) } else { n })
    }

    pub fn points(&self) -> &[P3] {
        &self.points
    }
}
