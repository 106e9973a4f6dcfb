//! Procedural training data (METHOD.md §2): labelled patch pairs, no meshes, deterministic per seed.
//!
//! Sample `i` of generator seed `s` is drawn from its own ChaCha8 stream `(s, i)`, so a data set is
//! the same whatever the thread count or the order samples are made in.
mod augment;
mod kinds;
mod mechanics;
mod presets;
mod sensed;
mod surface;

pub use crate::constraints::{ContactMechanics, MechanicsGeometry};
pub use augment::{Augmentations, Range};
pub use kinds::SampleKind;
pub use mechanics::CLOUD_RADIUS;
pub use presets::{Preset, RESERVED_SEED_START};
pub use sensed::SensorEffects;
pub use surface::Surface;

use crate::constraints::{GraspConstraints, PairGeometry, Violations};
use crate::geometry::P3;
use crate::patch::{PatchPair, PatchSpec};
use crate::Result;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How pairs are labelled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Labels {
    /// The thesis' constraints ([`GraspConstraints`]: 20–80 mm, 8°, 10 mm lateral, curvature
    /// negatives) on planar-ish patches. The default, so every config, data set and weights file
    /// written before label modes existed reads and regenerates bit-identically.
    #[default]
    Thesis,
    /// Parallel-jaw contact mechanics ([`ContactMechanics`]: flat pads, first touch, friction
    /// cones at μ = 0.35, slip stability, 1–150 mm) on the surfaces real objects present.
    Mechanics,
}

impl Labels {
    pub const ALL: [Labels; 2] = [Labels::Thesis, Labels::Mechanics];
    pub fn name(self) -> &'static str {
        match self {
            Labels::Thesis => "thesis",
            Labels::Mechanics => "mechanics",
        }
    }
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }
    pub fn is_thesis(&self) -> bool {
        *self == Labels::Thesis
    }
}

/// Everything that shapes a synthetic data set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct SynthConfig {
    pub spec: PatchSpec,
    pub constraints: GraspConstraints,
    pub augment: Augmentations,
    /// Label mode; absent in configs written before it existed, which therefore stay thesis
    /// (and thesis configs are written without it, byte for byte as before).
    #[serde(default, skip_serializing_if = "Labels::is_thesis")]
    pub labels: Labels,
    /// The mechanics labels' parameters (`None`: [`ContactMechanics::default`]); only read in
    /// mechanics mode, recorded by `synth`/`train` so a run folder states its μ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mechanics: Option<ContactMechanics>,
    /// Sensor effects, partial observation and thin walls in the patches (mechanics labels only;
    /// `None`: the exact height fields, as every data set before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<SensorEffects>,
}

impl SynthConfig {
    /// The default configuration with `labels`, recording the mechanics parameters in that mode.
    pub fn with_labels(labels: Labels) -> Self {
        Self {
            labels,
            mechanics: (labels == Labels::Mechanics).then(ContactMechanics::default),
            ..Default::default()
        }
    }
    /// Mechanics labels on sensed patches ([`SensorEffects::default`]).
    pub fn sensed() -> Self {
        Self {
            sensor: Some(SensorEffects::default()),
            ..Self::with_labels(Labels::Mechanics)
        }
    }
    /// The mechanics parameters in force.
    pub fn mechanics(&self) -> ContactMechanics {
        self.mechanics.unwrap_or_default()
    }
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
        config.mechanics().validate()?;
        if let Some(sensor) = &config.sensor {
            if config.labels != Labels::Mechanics {
                return Err(crate::CoreError::Config(
                    "sensor effects need mechanics labels".into(),
                ));
            }
            sensor.validate()?;
        }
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
        match self.config.labels {
            Labels::Thesis => kinds::make_pair(&self.config, kind, &mut rng),
            Labels::Mechanics => mechanics::make_pair(&self.config, kind, &mut rng),
        }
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
