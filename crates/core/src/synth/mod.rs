//! Procedural training data (METHOD.md §2): labelled patch pairs, no meshes, deterministic per seed.
//!
//! Sample `i` of generator seed `s` is drawn from its own ChaCha8 stream `(s, i)`, so a data set is
//! the same whatever the thread count or the order samples are made in.
mod augment;
mod kinds;
mod presets;
mod surface;

pub use augment::{Augmentations, Range};
pub use kinds::SampleKind;
pub use presets::{Preset, RESERVED_SEED_START};
pub use surface::Surface;

use crate::constraints::{GraspConstraints, PairGeometry, Violations};
use crate::geometry::P3;
use crate::patch::{PatchPair, PatchSpec};
use crate::Result;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Everything that shapes a synthetic data set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct SynthConfig {
    pub spec: PatchSpec,
    pub constraints: GraspConstraints,
    pub augment: Augmentations,
}

/// Ground truth of one pair, in the pair's (centroid-normalised) frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairTruth {
    pub graspable: bool,
    pub kind: SampleKind,
    /// Constraints the true contacts violate, plus `CURVATURE` for shape negatives.
    pub violations: Violations,
    /// True contact points (m).
    pub centres: [P3; 2],
    /// True unit outward normals at the contacts.
    pub normals: [P3; 2],
    pub geometry: PairGeometry,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub pair: PatchPair,
    pub truth: PairTruth,
}

/// Makes samples of one configuration and seed. Even indices are graspable, odd ones are not, so
/// any even-length run of indices is exactly balanced.
#[derive(Clone, Debug)]
pub struct Generator {
    config: SynthConfig,
    seed: u64,
}

impl Generator {
    pub fn new(config: SynthConfig, seed: u64) -> Result<Self> {
        config.spec.validate()?;
        config.constraints.validate()?;
        config.augment.validate()?;
        Ok(Self { config, seed })
    }
    pub fn config(&self) -> &SynthConfig {
        &self.config
    }
    pub fn seed(&self) -> u64 {
        self.seed
    }

    pub fn sample(&self, index: u64) -> Sample {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(index);
        let kind = if index.is_multiple_of(2) {
            SampleKind::Positive
        } else {
            SampleKind::random_negative(&mut rng)
        };
        kinds::make_pair(&self.config, kind, &mut rng)
    }

    /// Samples `start .. start + count`, in parallel on the current rayon pool.
    pub fn samples(&self, start: u64, count: usize) -> Vec<Sample> {
        (start..start + count as u64)
            .into_par_iter()
            .map(|i| self.sample(i))
            .collect()
    }
}

#[cfg(test)]
mod tests;
