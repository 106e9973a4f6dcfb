//! "How graspable is this pair?" — the one question the pipeline asks (DESIGN.md, scorer boundary).
mod analytic;

pub use analytic::AnalyticScorer;

use crate::patch::{Patch, PatchPair, PatchSpec};
use crate::Result;

/// Scores candidate pairs of patches. Scores are grasp probabilities: higher is more graspable,
/// 0.5 the decision threshold (whatever label convention the implementation uses inside).
pub trait PairScorer: Sync {
    fn name(&self) -> &str;

    /// The patches this scorer judges: the pipeline cuts exactly these (a learned scorer reports
    /// the spec it was trained on, so a mismatch cannot happen).
    fn patch_spec(&self) -> PatchSpec;

    /// Scores `pairs` of indices into `patches`, all patches in one frame. Implementations may
    /// look at each patch once, however many pairs it is in.
    fn score_candidates(&self, patches: &[Patch], pairs: &[(usize, usize)]) -> Result<Vec<f32>>;

    /// Scores self-contained pairs.
    fn score_pairs(&self, pairs: &[PatchPair]) -> Result<Vec<f32>> {
        let patches: Vec<Patch> = pairs
            .iter()
            .flat_map(|p| [p.a.clone(), p.b.clone()])
            .collect();
        let idx: Vec<(usize, usize)> = (0..pairs.len()).map(|i| (2 * i, 2 * i + 1)).collect();
        self.score_candidates(&patches, &idx)
    }
}
