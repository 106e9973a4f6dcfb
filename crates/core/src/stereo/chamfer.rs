//! Chamfer distance between a reconstructed cloud and the true mesh: accuracy (cloud → surface,
//! exact point-to-triangle distance) and completeness (surface samples → nearest cloud point).
use crate::cloud::index::CloudIndex;
use crate::cloud::io::sample_mesh;
use crate::error::{CoreError, Result};
use crate::geometry::P3;
use crate::mechanics::MeshIndex;
use crate::mesh::TriMesh;
use parry3d::math::Point;
use parry3d::query::PointQuery;
use rayon::prelude::*;
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Chamfer {
    /// Mean distance of the cloud's points to the mesh surface (mm).
    pub accuracy_mm: f64,
    /// Mean distance of area-uniform mesh samples to the nearest cloud point (mm): large where
    /// the cloud misses part of the surface.
    pub completeness_mm: f64,
    /// (accuracy + completeness) / 2 (mm).
    pub chamfer_mm: f64,
}

/// Chamfer of `points` to `mesh`, with `samples` surface samples for completeness.
pub fn chamfer(points: &[P3], mesh: &TriMesh, samples: usize, seed: u64) -> Result<Chamfer> {
    if points.is_empty() {
        return Err(CoreError::Input("chamfer of an empty cloud".into()));
    }
    let index = MeshIndex::new(mesh)?;
    let shape = index.shape();
    let acc: f64 = points
        .par_iter()
        .map(|p| {
            let q = Point::new(p[0], p[1], p[2]);
            let proj = shape.project_local_point(&q, false);
            ((proj.point - q).norm() as f64) * 1e3
        })
        .sum::<f64>()
        / points.len() as f64;
    let cloud = CloudIndex::new(points);
    let surf = sample_mesh(mesh, samples, seed)?;
    let comp: f64 = surf
        .points
        .par_iter()
        .map(|s| {
            cloud
                .nearest_with_distances(s, 1)
                .first()
                .map_or(f64::NAN, |&(_, d2)| (d2 as f64).sqrt() * 1e3)
        })
        .sum::<f64>()
        / surf.points.len() as f64;
    Ok(Chamfer {
        accuracy_mm: acc,
        completeness_mm: comp,
        chamfer_mm: (acc + comp) / 2.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chamfer_of_a_shifted_sample_is_the_shift() {
        // A 10 cm square at z = 0; its samples lifted by 2 mm are 2 mm from it both ways.
        let mesh = TriMesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [0.1, 0.0, 0.0],
                [0.1, 0.1, 0.0],
                [0.0, 0.1, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        let pts: Vec<P3> = sample_mesh(&mesh, 20_000, 1)
            .unwrap()
            .points
            .iter()
            .map(|p| [p[0], p[1], 0.002])
            .collect();
        let c = chamfer(&pts, &mesh, 5_000, 2).unwrap();
        assert!((c.accuracy_mm - 2.0).abs() < 1e-3, "{c:?}");
        assert!(c.completeness_mm > 2.0 && c.completeness_mm < 2.3, "{c:?}");
        // Half the square missing: completeness grows, accuracy does not.
        let half: Vec<P3> = pts.iter().copied().filter(|p| p[0] < 0.05).collect();
        let h = chamfer(&half, &mesh, 5_000, 2).unwrap();
        assert!(
            (h.accuracy_mm - 2.0).abs() < 1e-3 && h.completeness_mm > 10.0,
            "{h:?}"
        );
    }
}
