//! Coverage: how much of an object's graspable surface the top grasps span. A detector that
//! returns ten copies of one good grasp is precise but gives a planner no choice; coverage shows it.
//!
//! Graspable surface: `samples` area-uniform points of the mesh (true outward normals), each one
//! that is a contact of at least one force-closed antipodal pair (μ = 0.5, width within the
//! gripper's range, jaws really touching there on the mesh) found by [`antipodal_candidates`] with
//! every point as a seed. Covered: graspable points within `radius` (10 mm) of a grasp contact.
use crate::cloud::index::CloudIndex;
use crate::cloud::io::sample_mesh;
use crate::detect::gripper::Gripper;
use crate::geometry::P3;
use crate::mechanics::antipodal_candidates;
use crate::mesh::TriMesh;
use crate::Result;
use std::collections::BTreeSet;

/// Default distance (m) within which a grasp contact covers a graspable point.
pub const COVERAGE_RADIUS: f32 = 0.010;

pub struct GraspableSurface {
    /// The graspable sample points.
    pub points: Vec<P3>,
    /// How many surface points were sampled (graspable or not).
    pub sampled: usize,
    index: CloudIndex,
}

impl GraspableSurface {
    pub fn new(
        mesh: &TriMesh,
        samples: usize,
        gripper: &Gripper,
        mu: f32,
        seed: u64,
    ) -> Result<Self> {
        let cloud = sample_mesh(mesh, samples, seed)?;
        let pairs = antipodal_candidates(
            &cloud,
            Some(mesh),
            samples,
            mu,
            gripper.min_opening_m,
            gripper.max_opening_m,
            seed,
        )?;
        let graspable: BTreeSet<usize> = pairs.iter().flat_map(|&(i, j, _)| [i, j]).collect();
        let points: Vec<P3> = graspable.into_iter().map(|i| cloud.points[i]).collect();
        Ok(Self {
            index: CloudIndex::new(&points),
            points,
            sampled: cloud.points.len(),
        })
    }

    /// Fraction of the sampled surface that is graspable.
    pub fn fraction(&self) -> f64 {
        self.points.len() as f64 / self.sampled.max(1) as f64
    }

    /// Fraction of the graspable points within `radius` of any of `contacts`; `None` when the
    /// object has no graspable surface.
    pub fn coverage(&self, contacts: &[P3], radius: f32) -> Option<f64> {
        if self.points.is_empty() {
            return None;
        }
        let covered: BTreeSet<usize> = contacts
            .iter()
            .flat_map(|c| self.index.within(c, radius))
            .collect();
        Some(covered.len() as f64 / self.points.len() as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::primitives::box_mesh;

    #[test]
    fn box_graspable_faces_and_coverage() {
        // 50 × 70 × 120 mm: the x and y face pairs fit the Piper's 20–80 mm, the z pair does not.
        let mesh = box_mesh([0.0; 3], [0.025, 0.035, 0.06]);
        let g = Gripper::load("piper").unwrap();
        let s = GraspableSurface::new(&mesh, 1500, &g, 0.5, 3).unwrap();
        assert!(s.fraction() > 0.5, "graspable fraction {}", s.fraction());
        // Top and bottom faces are 120 mm apart: never graspable (points on a side face's rim are).
        let on_side = |p: &P3| p[0].abs() > 0.0249 || p[1].abs() > 0.0349;
        assert!(s.points.iter().all(|p| p[2].abs() < 0.0599 || on_side(p)));
        let one = s
            .coverage(&[[0.025, 0.0, 0.0], [-0.025, 0.0, 0.0]], COVERAGE_RADIUS)
            .unwrap();
        assert!(one > 0.0 && one < 0.1, "coverage {one}");
        assert_eq!(s.coverage(&[], COVERAGE_RADIUS), Some(0.0));
    }
}
