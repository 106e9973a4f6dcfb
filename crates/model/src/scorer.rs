//! The learned scorer: encode each patch once, then score every candidate pair with the head.
//!
//! Runs on [`FastNet`] (plain Rust, no burn). The weights come from a safetensors file
//! ([`crate::weights`]) or from the copies built into the binary ([`ShippedModel`]), and carry the
//! patch spec they were trained for, which the scorer reports to the pipeline: patches are always
//! cut the way the network saw them in training.
use crate::config::NetConfig;
use crate::grouping::{self, PrepareScratch};
use crate::inference::{self, FastNet};
use crate::preprocess::Prepared;
use crate::weights::{self, Tensors, WeightsHeader};
use crate::Result;
use rayon::prelude::*;
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::{Patch, PatchSpec};
use std::path::Path;
use std::time::Instant;

/// Weights built into the binary, so every command works from any folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShippedModel {
    /// Trained on contact-mechanics labels (friction cone μ = 0.35 at the pads' first touch,
    /// stable under slip, 1–150 mm): the default (`weights/MODEL_CARD.md`).
    Mechanics,
    /// The thesis reproduction: trained on the thesis' constraint labels (99.8 % on the
    /// reference test set).
    Thesis,
}

impl ShippedModel {
    pub const ALL: [ShippedModel; 2] = [ShippedModel::Mechanics, ShippedModel::Thesis];

    pub fn name(self) -> &'static str {
        match self {
            ShippedModel::Mechanics => "mechanics",
            ShippedModel::Thesis => "thesis",
        }
    }

    /// The safetensors bytes built into the binary.
    pub fn bytes(self) -> &'static [u8] {
        match self {
            ShippedModel::Mechanics => include_bytes!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../weights/mechanics.safetensors"
            )),
            ShippedModel::Thesis => include_bytes!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../weights/thesis.safetensors"
            )),
        }
    }
}

pub struct LearnedScorer {
    fast: FastNet,
    header: WeightsHeader,
    /// What reports call this scorer (`model` unless renamed to tell two models apart).
    name: String,
}

/// Where the time of one [`LearnedScorer::score_prepared`] call went.
#[derive(Clone, Copy, Debug, Default)]
pub struct ScoreTimings {
    pub encode_ms: f64,
    pub head_ms: f64,
}

impl LearnedScorer {
    /// A network from a validated header and its tensors.
    pub fn from_parts(header: WeightsHeader, tensors: &Tensors) -> Result<Self> {
        let fast = FastNet::from_tensors(&header.net, &header.spec, tensors)?;
        Ok(Self {
            fast,
            header,
            name: "model".into(),
        })
    }

    /// Safetensors bytes; `source` names them in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<Self> {
        let (header, tensors) = weights::from_bytes(bytes, source)?;
        Self::from_parts(header, &tensors)
    }

    /// A weights file.
    pub fn load(path: &Path) -> Result<Self> {
        let (header, tensors) = weights::load(path)?;
        Self::from_parts(header, &tensors)
    }

    /// Weights built into the binary (their validity is tested at build time by the test suite).
    pub fn shipped(model: ShippedModel) -> Result<Self> {
        Self::from_bytes(
            model.bytes(),
            &format!("built-in `{}` weights", model.name()),
        )
    }

    /// The same scorer under another name in reports (e.g. `thesis model` beside `model`).
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    pub fn header(&self) -> &WeightsHeader {
        &self.header
    }

    pub fn config(&self) -> &NetConfig {
        &self.header.net
    }

    /// The patch spec the network was trained on.
    pub fn spec(&self) -> &PatchSpec {
        &self.header.spec
    }

    /// The plain-Rust network.
    pub fn fast_net(&self) -> &FastNet {
        &self.fast
    }

    /// Canonicalises and groups patches in parallel, rejecting malformed ones.
    pub fn prepare(&self, patches: &[Patch]) -> Result<Vec<Prepared>> {
        for p in patches {
            p.validate(self.spec())?;
        }
        Ok(patches
            .par_iter()
            .map_init(PrepareScratch::default, |s, p| {
                grouping::prepare_with(p, self.spec(), self.config(), s)
            })
            .collect())
    }

    /// φ for every prepared patch: `[n, F]` row-major.
    pub fn encode(&self, prepared: &[Prepared]) -> Vec<f32> {
        self.fast.encode(prepared)
    }

    /// Encode once, then the split head over all pairs. Returns grasp probabilities.
    /// `encode_ms` covers the encoder and the per-patch head terms, `head_ms` the pair features
    /// and the per-pair head layers.
    pub fn score_prepared(
        &self,
        prepared: &[Prepared],
        pairs: &[(usize, usize)],
    ) -> (Vec<f32>, ScoreTimings) {
        let mut t = ScoreTimings::default();
        if pairs.is_empty() {
            return (Vec::new(), t);
        }
        let start = Instant::now();
        let f = self.fast.encode(prepared);
        let terms = self.fast.head_terms(&f);
        t.encode_ms = start.elapsed().as_secs_f64() * 1e3;
        let start = Instant::now();
        let out: Vec<f32> = self
            .fast
            .head_from_terms(&terms, prepared, pairs)
            .into_iter()
            .map(inference::grasp_probability)
            .collect();
        t.head_ms = start.elapsed().as_secs_f64() * 1e3;
        (out, t)
    }

    /// The thesis-faithful path: both patches of every pair go through the encoder again (2
    /// encoder passes per pair) and the full (unsplit) head. Same scores as the encode-once path,
    /// far slower.
    pub fn score_per_pair(&self, prepared: &[Prepared], pairs: &[(usize, usize)]) -> Vec<f32> {
        self.fast
            .per_pair_logits(prepared, pairs)
            .into_iter()
            .map(inference::grasp_probability)
            .collect()
    }
}

impl PairScorer for LearnedScorer {
    fn name(&self) -> &str {
        &self.name
    }
    fn patch_spec(&self) -> PatchSpec {
        *self.spec()
    }
    fn score_candidates(
        &self,
        patches: &[Patch],
        pairs: &[(usize, usize)],
    ) -> rcvgrasp_core::Result<Vec<f32>> {
        let prepared = self
            .prepare(patches)
            .map_err(|e| rcvgrasp_core::CoreError::Input(e.to_string()))?;
        Ok(self.score_prepared(&prepared, pairs).0)
    }
}
