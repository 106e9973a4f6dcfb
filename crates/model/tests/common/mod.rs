//! Test data shared by the model's test files.
use rcvgrasp_core::synth::{Generator, SynthConfig};

/// Twenty synthetic patches (both sides of ten pairs) of generator seed `seed`.
pub fn twenty_patches(seed: u64) -> Vec<rcvgrasp_core::Patch> {
    Generator::new(SynthConfig::default(), seed)
        .unwrap()
        .samples(0, 10)
        .iter()
        .flat_map(|s| [s.pair.a.clone(), s.pair.b.clone()])
        .collect()
}
