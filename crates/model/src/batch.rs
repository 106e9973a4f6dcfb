//! Prepared patches packed into the flat arrays the network reads.
use crate::config::NetConfig;
use crate::preprocess::{pair_features, Prepared, PAIR_FEATURES, SA1_IN};
use burn::tensor::{Device, Int, Tensor, TensorData};

/// Tensors for `p` patches.
pub struct PatchBatch {
    pub p: usize,
    pub sa1: Tensor<2>,
    pub sa2_idx: Tensor<1, Int>,
    pub sa2_rel: Tensor<2>,
    pub glob: Tensor<2>,
}

impl PatchBatch {
    pub fn new(items: &[&Prepared], cfg: &NetConfig, device: &Device) -> Self {
        let p = items.len();
        let (mut sa1, mut idx, mut rel, mut glob) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, it) in items.iter().enumerate() {
            sa1.extend_from_slice(&it.sa1);
            idx.extend(it.sa2_idx.iter().map(|&j| (j as usize + i * cfg.s1) as i64));
            rel.extend_from_slice(&it.sa2_rel);
            glob.extend_from_slice(&it.glob);
        }
        Self {
            p,
            sa1: Tensor::from_data(TensorData::new(sa1, [p * cfg.s1 * cfg.k1, SA1_IN]), device),
            sa2_idx: Tensor::from_data(TensorData::new(idx, [p * cfg.s2 * cfg.k2]), device),
            sa2_rel: Tensor::from_data(TensorData::new(rel, [p * cfg.s2 * cfg.k2, 3]), device),
            glob: Tensor::from_data(TensorData::new(glob, [p * cfg.s2, 3]), device),
        }
    }
}

/// Pair features of `(a, b)` pairs as a `[n, 6]` tensor.
pub fn pair_tensor(pairs: &[(&Prepared, &Prepared)], device: &Device) -> Tensor<2> {
    let v: Vec<f32> = pairs
        .iter()
        .flat_map(|(a, b)| pair_features(a, b))
        .collect();
    Tensor::from_data(TensorData::new(v, [pairs.len(), PAIR_FEATURES]), device)
}
