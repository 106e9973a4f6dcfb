//! A [`PairScorer`] wrapper that keeps every score it hands out, so the evaluation can plot the
//! score distribution of all pairs `detect` scored without scoring them twice.
use crate::patch::Patch;
use crate::scorer::PairScorer;
use crate::Result;
use std::sync::Mutex;

pub struct RecordingScorer<'a> {
    inner: &'a dyn PairScorer,
    scores: Mutex<Vec<f32>>,
}

impl<'a> RecordingScorer<'a> {
    pub fn new(inner: &'a dyn PairScorer) -> Self {
        Self {
            inner,
            scores: Mutex::new(Vec::new()),
        }
    }

    /// Every score recorded so far, in call order.
    pub fn take(&self) -> Vec<f32> {
        // A poisoned lock only means another thread panicked mid-push; the data is still usable.
        std::mem::take(&mut *self.scores.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

impl PairScorer for RecordingScorer<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn patch_spec(&self) -> crate::patch::PatchSpec {
        self.inner.patch_spec()
    }

    fn score_candidates(&self, patches: &[Patch], pairs: &[(usize, usize)]) -> Result<Vec<f32>> {
        let s = self.inner.score_candidates(patches, pairs)?;
        self.scores
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .extend_from_slice(&s);
        Ok(s)
    }
}
