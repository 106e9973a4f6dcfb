//! The learned scorer: encode each patch once, then score every candidate pair with the head.
//!
//! Inference runs on [`FastNet`], a plain-Rust sgemm copy of the burn network built once when the
//! scorer is made; the burn path stays available ([`LearnedScorer::score_prepared_burn`],
//! [`LearnedScorer::encode_burn`], [`LearnedScorer::score_per_pair_burn`]) as the reference the
//! tests compare against.
use crate::batch::{pair_tensor, PatchBatch};
use crate::inference::{self, FastNet, PrepareScratch};
use crate::network::{Net, NetConfig};
use crate::preprocess::Prepared;
use crate::weights::{self, WeightsHeader};
use crate::Result;
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Int, Tensor, TensorData};
use rayon::prelude::*;
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::{Patch, PatchSpec};
use std::path::Path;
use std::time::Instant;

/// Patches per encoder call and pairs per head call.
const ENCODE_CHUNK: usize = 256;
const PAIR_CHUNK: usize = 16384;

pub struct LearnedScorer {
    net: Net,
    fast: FastNet,
    cfg: NetConfig,
    spec: PatchSpec,
    device: Device,
    pub header: Option<WeightsHeader>,
}

/// Where the time of one [`LearnedScorer::score_prepared`] call went.
#[derive(Clone, Copy, Debug, Default)]
pub struct ScoreTimings {
    pub encode_ms: f64,
    pub head_ms: f64,
}

/// Grasp probability from a thesis-convention logit (sigmoid = P(not graspable)).
fn grasp_probability(logits: Tensor<1>) -> Vec<f32> {
    sigmoid(logits.neg())
        .into_data()
        .try_to_vec::<f32>()
        .expect("f32 logits")
}

impl LearnedScorer {
    /// Loads a weights file for patches of `spec`, on the CPU.
    pub fn load(path: &Path, spec: &PatchSpec) -> Result<Self> {
        let device = Device::flex();
        let (net, header) = weights::load(path, spec, &device)?;
        Ok(Self {
            fast: FastNet::from_net(&net, &header.net),
            cfg: header.net.clone(),
            net,
            spec: *spec,
            device,
            header: Some(header),
        })
    }

    /// Wraps a network that lives on `device` (inference only: pass a non-autodiff module).
    pub fn from_net(net: Net, cfg: NetConfig, spec: PatchSpec, device: Device) -> Self {
        Self {
            fast: FastNet::from_net(&net, &cfg),
            net,
            cfg,
            spec,
            device,
            header: None,
        }
    }

    pub fn config(&self) -> &NetConfig {
        &self.cfg
    }

    /// The plain-Rust inference copy of the network.
    pub fn fast_net(&self) -> &FastNet {
        &self.fast
    }

    /// Canonicalises and groups patches in parallel, rejecting malformed ones.
    pub fn prepare(&self, patches: &[Patch]) -> Result<Vec<Prepared>> {
        for p in patches {
            p.validate(&self.spec)?;
        }
        Ok(patches
            .par_iter()
            .map_init(PrepareScratch::default, |s, p| {
                inference::prepare_with(p, &self.spec, &self.cfg, s)
            })
            .collect())
    }

    /// φ for every prepared patch with [`FastNet`]: `[n, F]` row-major.
    pub fn encode(&self, prepared: &[Prepared]) -> Vec<f32> {
        self.fast.encode(prepared)
    }

    /// φ for every prepared patch with the burn network: `[n, F]`.
    pub fn encode_burn(&self, prepared: &[Prepared]) -> Tensor<2> {
        let parts: Vec<Tensor<2>> = prepared
            .chunks(ENCODE_CHUNK)
            .map(|c| {
                let refs: Vec<&Prepared> = c.iter().collect();
                self.net
                    .encode(&PatchBatch::new(&refs, &self.cfg, &self.device), &self.cfg)
            })
            .collect();
        Tensor::cat(parts, 0)
    }

    /// Encode once, then the split head over all pairs, with [`FastNet`]. Returns grasp
    /// probabilities. `encode_ms` covers the encoder and the per-patch head terms, `head_ms` the
    /// pair features and the per-pair head layers (FastNet is eager, so the split is exact).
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

    /// [`Self::score_prepared`] on the burn network (the reference for FastNet).
    pub fn score_prepared_burn(
        &self,
        prepared: &[Prepared],
        pairs: &[(usize, usize)],
    ) -> (Vec<f32>, ScoreTimings) {
        let mut t = ScoreTimings::default();
        if pairs.is_empty() {
            return (Vec::new(), t);
        }
        let start = Instant::now();
        let f = self.encode_burn(prepared);
        let terms = self.net.head_terms(f, &self.cfg);
        // Force the lazy work so the split into encoder and head time is honest.
        let _ = terms.0.clone().slice([0..1, 0..1]).into_data();
        t.encode_ms = start.elapsed().as_secs_f64() * 1e3;
        let start = Instant::now();
        let mut out = Vec::with_capacity(pairs.len());
        for chunk in pairs.chunks(PAIR_CHUNK) {
            let idx = |sel: fn(&(usize, usize)) -> usize| {
                let v: Vec<i64> = chunk.iter().map(|p| sel(p) as i64).collect();
                Tensor::<1, Int>::from_data(TensorData::new(v, [chunk.len()]), &self.device)
            };
            let g: Vec<(&Prepared, &Prepared)> = chunk
                .iter()
                .map(|&(i, j)| (&prepared[i], &prepared[j]))
                .collect();
            let logits = self.net.head_from_terms(
                &terms,
                idx(|p| p.0),
                idx(|p| p.1),
                pair_tensor(&g, &self.device),
                &self.cfg,
            );
            out.extend(grasp_probability(logits));
        }
        t.head_ms = start.elapsed().as_secs_f64() * 1e3;
        (out, t)
    }

    /// The thesis-faithful path: both patches of every pair go through the encoder again (2 encoder
    /// passes per pair) and the full (unsplit) head. Same scores as the encode-once path, far
    /// slower. Runs on [`FastNet`], so its cost against [`Self::score_prepared`] is the algorithm's,
    /// not the backend's; [`Self::score_per_pair_burn`] is the same path on burn.
    pub fn score_per_pair(&self, prepared: &[Prepared], pairs: &[(usize, usize)]) -> Vec<f32> {
        self.fast
            .per_pair_logits(prepared, pairs)
            .into_iter()
            .map(inference::grasp_probability)
            .collect()
    }

    /// [`Self::score_per_pair`] on the burn network.
    pub fn score_per_pair_burn(&self, prepared: &[Prepared], pairs: &[(usize, usize)]) -> Vec<f32> {
        let mut out = Vec::with_capacity(pairs.len());
        for chunk in pairs.chunks(ENCODE_CHUNK / 2) {
            let refs: Vec<&Prepared> = chunk
                .iter()
                .map(|p| &prepared[p.0])
                .chain(chunk.iter().map(|p| &prepared[p.1]))
                .collect();
            let f = self
                .net
                .encode(&PatchBatch::new(&refs, &self.cfg, &self.device), &self.cfg);
            let n = chunk.len();
            let g: Vec<(&Prepared, &Prepared)> = chunk
                .iter()
                .map(|&(i, j)| (&prepared[i], &prepared[j]))
                .collect();
            let logits = self.net.head(
                f.clone().narrow(0, 0, n),
                f.narrow(0, n, n),
                pair_tensor(&g, &self.device),
            );
            out.extend(grasp_probability(logits));
        }
        out
    }
}

impl PairScorer for LearnedScorer {
    fn name(&self) -> &str {
        "model"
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
