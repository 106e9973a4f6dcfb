//! Named data sets with fixed seeds. User seeds are `u32`; the fixed sets live at seeds ≥ 2³², so
//! no training seed can ever regenerate a test pair.
use super::{Augmentations, Labels, SynthConfig};

/// First seed reserved for the fixed evaluation sets.
pub const RESERVED_SEED_START: u64 = 1 << 32;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The reference test set: 1 000 pairs (500 / 500), default augmentations.
    ReferenceTest,
    /// The robustness set: 1 000 pairs, another seed, every augmentation range widened by 25 %.
    Robustness,
    /// The validation set the trainer checks every epoch: 2 000 pairs.
    Validation,
    /// The validation set of mechanics-labelled training: 2 000 pairs, mechanics labels.
    MechanicsValidation,
    /// A mechanics-labelled test set: 1 000 pairs (500 / 500), default augmentations.
    MechanicsTest,
    /// The validation set of sensed training: 2 000 pairs, mechanics labels, sensor effects.
    SensedValidation,
    /// A sensed test set: 1 000 pairs (500 / 500), mechanics labels, sensor effects.
    SensedTest,
}

impl Preset {
    pub const ALL: [Preset; 7] = [
        Preset::ReferenceTest,
        Preset::Robustness,
        Preset::Validation,
        Preset::MechanicsValidation,
        Preset::MechanicsTest,
        Preset::SensedValidation,
        Preset::SensedTest,
    ];

    /// The validation preset of a training configuration (what `train` checks every epoch).
    pub fn validation(config: &SynthConfig) -> Self {
        match (config.labels, config.sensor.is_some()) {
            (Labels::Thesis, _) => Preset::Validation,
            (Labels::Mechanics, false) => Preset::MechanicsValidation,
            (Labels::Mechanics, true) => Preset::SensedValidation,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Preset::ReferenceTest => "reference-test",
            Preset::Robustness => "robustness",
            Preset::Validation => "validation",
            Preset::MechanicsValidation => "mechanics-validation",
            Preset::MechanicsTest => "mechanics-test",
            Preset::SensedValidation => "sensed-validation",
            Preset::SensedTest => "sensed-test",
        }
    }
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
    pub fn seed(self) -> u64 {
        RESERVED_SEED_START
            + match self {
                Preset::ReferenceTest => 1,
                Preset::Robustness => 2,
                Preset::Validation => 3,
                Preset::MechanicsValidation => 4,
                Preset::MechanicsTest => 5,
                Preset::SensedValidation => 6,
                Preset::SensedTest => 7,
            }
    }
    pub fn count(self) -> usize {
        match self {
            Preset::Validation | Preset::MechanicsValidation | Preset::SensedValidation => 2000,
            _ => 1000,
        }
    }
    pub fn config(self) -> SynthConfig {
        match self {
            Preset::Robustness => SynthConfig {
                augment: Augmentations::default().widened(1.25),
                ..Default::default()
            },
            Preset::MechanicsValidation | Preset::MechanicsTest => {
                SynthConfig::with_labels(Labels::Mechanics)
            }
            Preset::SensedValidation | Preset::SensedTest => SynthConfig::sensed(),
            Preset::ReferenceTest | Preset::Validation => SynthConfig::default(),
        }
    }
}
