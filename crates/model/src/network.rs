//! Siamese PointNet++ (set abstraction ×2 + global) and the pair head.
//!
//! The head's first layer acts on `[f1, f2, g]` (two patch features and the pair features). It is
//! linear, so it splits into `W_a f1 + W_b f2 + W_g g + b`: the per-patch terms are computed once
//! per patch ([`Net::head_terms`]) and a pair costs an add plus two small layers ([`Net::head_from_terms`]).
use crate::batch::PatchBatch;
use crate::config::NetConfig;
use crate::preprocess::{PAIR_FEATURES, SA1_IN};
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Int, Tensor};

#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    fn new(input: usize, widths: &[usize], device: &Device) -> Self {
        let mut dims = vec![input];
        dims.extend_from_slice(widths);
        Self {
            layers: dims
                .windows(2)
                .map(|w| LinearConfig::new(w[0], w[1]).init(device))
                .collect(),
        }
    }
    /// Every layer followed by ReLU.
    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.layers.iter().fold(x, |h, l| relu(l.forward(h)))
    }
}

#[derive(Module, Debug)]
pub struct Encoder {
    sa1: Mlp,
    sa2: Mlp,
    global: Mlp,
}

#[derive(Module, Debug)]
pub struct Head {
    /// First layer on `[f1, f2, g]`, kept as one matrix so the weights file is plain.
    first: Linear,
    rest: Mlp,
    out: Linear,
}

#[derive(Module, Debug)]
pub struct Net {
    pub encoder: Encoder,
    pub head: Head,
}

impl Net {
    pub fn new(cfg: &NetConfig, device: &Device) -> Self {
        let f = cfg.feature_dim();
        let h0 = cfg.head[0];
        Self {
            encoder: Encoder {
                sa1: Mlp::new(SA1_IN, &cfg.sa1, device),
                sa2: Mlp::new(cfg.sa1.last().unwrap() + 3, &cfg.sa2, device),
                global: Mlp::new(cfg.sa2.last().unwrap() + 3, &cfg.global, device),
            },
            head: Head {
                first: LinearConfig::new(2 * f + PAIR_FEATURES, h0).init(device),
                rest: Mlp::new(h0, &cfg.head[1..], device),
                out: LinearConfig::new(*cfg.head.last().unwrap(), 1).init(device),
            },
        }
    }

    /// φ: `[p, F]` features of a batch of patches.
    pub fn encode(&self, b: &PatchBatch, cfg: &NetConfig) -> Tensor<2> {
        let e = &self.encoder;
        let (p, c1, c2, cf) = (
            b.p,
            *cfg.sa1.last().unwrap(),
            *cfg.sa2.last().unwrap(),
            cfg.feature_dim(),
        );
        let h1 = e.sa1.forward(b.sa1.clone());
        let h1: Tensor<2> = h1
            .reshape([p * cfg.s1, cfg.k1, c1])
            .max_dim(1)
            .reshape([p * cfg.s1, c1]);
        let g = Tensor::cat(vec![h1.select(0, b.sa2_idx.clone()), b.sa2_rel.clone()], 1);
        let h2: Tensor<2> = e
            .sa2
            .forward(g)
            .reshape([p * cfg.s2, cfg.k2, c2])
            .max_dim(1)
            .reshape([p * cfg.s2, c2]);
        let g3 = Tensor::cat(vec![h2, b.glob.clone()], 1);
        e.global
            .forward(g3)
            .reshape([p, cfg.s2, cf])
            .max_dim(1)
            .reshape([p, cf])
    }

    /// Logits (thesis convention: sigmoid = P(not graspable)) of pairs `(fa[k], fb[k], g[k])`.
    pub fn head(&self, fa: Tensor<2>, fb: Tensor<2>, g: Tensor<2>) -> Tensor<1> {
        let x = relu(self.head.first.forward(Tensor::cat(vec![fa, fb, g], 1)));
        self.finish(x)
    }

    fn finish(&self, x: Tensor<2>) -> Tensor<1> {
        let x = self.head.rest.forward(x);
        let n = x.dims()[0];
        self.head.out.forward(x).reshape([n])
    }

    /// Per-patch terms of the head's first layer: `(W_a f, W_b f)` for every patch, `[p, H]` each.
    pub fn head_terms(&self, f: Tensor<2>, cfg: &NetConfig) -> (Tensor<2>, Tensor<2>) {
        let fd = cfg.feature_dim();
        let w = self.head.first.weight.val();
        let h = w.dims()[1];
        let wa = w.clone().slice([0..fd, 0..h]);
        let wb = w.slice([fd..2 * fd, 0..h]);
        (f.clone().matmul(wa), f.matmul(wb))
    }

    /// Logits of pairs `(i, j)` from precomputed head terms and their pair features.
    pub fn head_from_terms(
        &self,
        terms: &(Tensor<2>, Tensor<2>),
        i: Tensor<1, Int>,
        j: Tensor<1, Int>,
        g: Tensor<2>,
        cfg: &NetConfig,
    ) -> Tensor<1> {
        let fd = cfg.feature_dim();
        let w = self.head.first.weight.val();
        let h = w.dims()[1];
        let wg = w.slice([2 * fd..2 * fd + PAIR_FEATURES, 0..h]);
        let mut x = terms.0.clone().select(0, i) + terms.1.clone().select(0, j) + g.matmul(wg);
        if let Some(b) = &self.head.first.bias {
            x = x + b.val().unsqueeze_dim(0);
        }
        self.finish(relu(x))
    }
}
