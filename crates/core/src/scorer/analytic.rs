//! The thesis' rule-based baseline: estimate each contact from the points, apply fixed thresholds.
use super::PairScorer;
use crate::constraints::{GraspConstraints, PairGeometry};
use crate::geometry::P3;
use crate::patch::{Patch, PatchSpec};
use crate::Result;
use rayon::prelude::*;

/// Centre = mean of the four central grid points; normal = PCA plane normal of the whole patch,
/// signed by the normal channel. Never reads generator metadata.
#[derive(Clone, Debug, Default)]
pub struct AnalyticScorer {
    pub spec: PatchSpec,
    pub constraints: GraspConstraints,
}

impl AnalyticScorer {
    pub fn new(spec: PatchSpec, constraints: GraspConstraints) -> Self {
        Self { spec, constraints }
    }

    /// Contact point and outward normal estimated from a patch's points.
    pub fn contact(&self, patch: &Patch) -> (P3, P3) {
        (patch.centre(&self.spec), patch.plane_normal())
    }

    /// A soft score: `σ(6 · m)` with `m` the smallest normalised margin over the constraints
    /// (distance, angle, lateral, outwardness), so a pair scores > 0.5 exactly when it passes all.
    pub fn score_geometry(&self, g: &PairGeometry) -> f32 {
        let c = &self.constraints;
        let half_range = (c.d_max - c.d_min) / 2.0;
        let margins = [
            (g.separation - c.d_min).min(c.d_max - g.separation) / half_range,
            (c.max_angle_deg - g.angle_deg) / c.max_angle_deg,
            (c.max_lateral - g.lateral) / c.max_lateral,
            g.outwardness,
        ];
        let m = margins.into_iter().fold(f32::INFINITY, f32::min);
        1.0 / (1.0 + (-6.0 * m).exp())
    }
}

impl PairScorer for AnalyticScorer {
    fn name(&self) -> &str {
        "analytic"
    }
    fn patch_spec(&self) -> PatchSpec {
        self.spec
    }

    fn score_candidates(&self, patches: &[Patch], pairs: &[(usize, usize)]) -> Result<Vec<f32>> {
        for p in patches {
            p.validate(&self.spec)?;
        }
        let contacts: Vec<(P3, P3)> = patches.par_iter().map(|p| self.contact(p)).collect();
        Ok(pairs
            .iter()
            .map(|&(i, j)| {
                let ((c1, n1), (c2, n2)) = (contacts[i], contacts[j]);
                self.score_geometry(&PairGeometry::measure(c1, n1, c2, n2))
            })
            .collect())
    }
}
