//! Plain-Rust inference of the trained network (no autodiff, no tensor library, no burn).
//!
//! burn's per-op overhead dominates the encoder at these sizes (≈1.1 GMAC for 200 patches), so
//! [`FastNet`] holds every `Linear` as row-major `[d_in, d_out]` f32 weights plus bias and runs
//! each layer as one `gemm::gemm` call (`rows × d_in` times `d_in × d_out`, bias folded into
//! the output, then ReLU; the `gemm` crate runs the encoder in 21 ms per 200 patches where
//! `matrixmultiply`'s sgemm took 28, a quarter of it packing these thin matrices). Patches are
//! encoded in chunks in parallel with rayon; pairs are scored in chunks with the split first head
//! layer (`A = F·W_a`, `B = F·W_b` once, then per pair `relu(A[i] + B[j] + g·W_g + b)`), again
//! one product per layer per chunk.
//!
//! The arithmetic is the same as burn's; only the order of float summation differs, so logits
//! agree to ~1e-6 (tested to 1e-4 in `tests/training.rs`). Patches are grouped by
//! [`crate::grouping`].
use crate::config::NetConfig;
use crate::preprocess::{pair_features, Prepared, PAIR_FEATURES, SA1_IN};
use crate::weights::Tensors;
use crate::{ModelError, Result};
use rayon::prelude::*;
use rcvgrasp_core::PatchSpec;

/// Patches per encoder work item and pairs per head work item.
const PATCH_CHUNK: usize = 8;
const PAIR_CHUNK: usize = 512;

/// One `Linear`: `y = x·W + b`, `W` row-major `[d_in, d_out]`.
#[derive(Clone, Debug)]
struct Dense {
    d_in: usize,
    d_out: usize,
    w: Vec<f32>,
    b: Vec<f32>,
}

impl Dense {
    /// `out = x·W + b` (then ReLU if `relu`) for `rows` rows of `x` (`[rows, d_in]`, row-major).
    fn forward_into(&self, x: &[f32], rows: usize, out: &mut Vec<f32>, relu: bool) {
        assert_eq!(x.len(), rows * self.d_in);
        out.clear();
        out.reserve(rows * self.d_out);
        for _ in 0..rows {
            out.extend_from_slice(&self.b);
        }
        gemm_acc(x, rows, self.d_in, &self.w, self.d_out, out);
        if relu {
            relu_inplace(out);
        }
    }
}

/// `c += a·b` with `a` `[m, k]`, `b` `[k, n]`, `c` `[m, n]`, all row-major and contiguous.
fn gemm_acc(a: &[f32], m: usize, k: usize, b: &[f32], n: usize, c: &mut [f32]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n);
    if m == 0 || n == 0 {
        return;
    }
    // SAFETY: the asserts above keep every access in bounds for these strides (row-major: column
    // stride 1, row stride the row length). `dst = 1·dst + 1·a·b`.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            n as isize,
            true,
            a.as_ptr(),
            1,
            k as isize,
            b.as_ptr(),
            1,
            n as isize,
            1.0f32,
            1.0f32,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

fn relu_inplace(v: &mut [f32]) {
    for x in v {
        *x = x.max(0.0);
    }
}

/// Row-wise max over groups of `g` consecutive rows of width `w`: `[n·g, w]` → `[n, w]`.
fn max_pool_into(x: &[f32], g: usize, w: usize, out: &mut Vec<f32>) {
    out.clear();
    for group in x.chunks_exact(g * w) {
        let start = out.len();
        out.extend_from_slice(&group[..w]);
        let acc = &mut out[start..];
        for row in group[w..].chunks_exact(w) {
            for (a, &v) in acc.iter_mut().zip(row) {
                *a = a.max(v);
            }
        }
    }
}

/// Runs `layers` (each followed by ReLU) on `x`; the result ends in `bufs[returned index]`.
fn mlp_forward(layers: &[Dense], x: &[f32], rows: usize, bufs: &mut [Vec<f32>; 2]) -> usize {
    let [b0, b1] = bufs;
    layers[0].forward_into(x, rows, b0, true);
    let mut cur = 0;
    for l in &layers[1..] {
        if cur == 0 {
            l.forward_into(b0, rows, b1, true);
        } else {
            l.forward_into(b1, rows, b0, true);
        }
        cur = 1 - cur;
    }
    cur
}

/// Takes dense layers out of a validated tensor map.
struct Layers<'a>(&'a Tensors);

impl Layers<'_> {
    fn dense(&self, prefix: &str, d_in: usize, d_out: usize) -> Result<Dense> {
        let get = |suffix: &str, shape: &[usize]| -> Result<Vec<f32>> {
            let name = format!("{prefix}.{suffix}");
            match self.0.get(&name) {
                Some(t)
                    if t.shape == shape && t.values.len() == shape.iter().product::<usize>() =>
                {
                    Ok(t.values.clone())
                }
                Some(t) => Err(ModelError::Config(format!(
                    "tensor `{name}` has shape {:?}, the architecture needs {shape:?}",
                    t.shape
                ))),
                None => Err(ModelError::Config(format!("tensor `{name}` is missing"))),
            }
        };
        Ok(Dense {
            d_in,
            d_out,
            w: get("weight", &[d_in, d_out])?,
            b: get("bias", &[d_out])?,
        })
    }
    fn mlp(&self, prefix: &str, input: usize, widths: &[usize]) -> Result<Vec<Dense>> {
        let mut d = input;
        widths
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let l = self.dense(&format!("{prefix}.layers.{i}"), d, w);
                d = w;
                l
            })
            .collect()
    }
}

/// Inference-only network: see the module docs.
#[derive(Clone, Debug)]
pub struct FastNet {
    cfg: NetConfig,
    sa1: Vec<Dense>,
    sa2: Vec<Dense>,
    global: Vec<Dense>,
    /// First head layer split by input rows: `W_a` `[F, H]`, `W_b` `[F, H]`, `W_g` `[6, H]`.
    wa: Dense,
    wb: Dense,
    wg: Dense,
    /// The unsplit first layer, for the per-pair path.
    first: Dense,
    rest: Vec<Dense>,
    /// Output layer: `[H_last]` weights and the scalar bias.
    out_w: Vec<f32>,
    out_b: f32,
}

/// Per-patch terms of the head's first layer, `[n, H]` each, row-major.
pub struct HeadTerms {
    pub n: usize,
    pub h: usize,
    pub a: Vec<f32>,
    pub b: Vec<f32>,
}

impl FastNet {
    /// Builds the network from `tensors` (as read by [`crate::weights`]), refusing an invalid
    /// architecture or a missing or misshapen tensor.
    pub fn from_tensors(cfg: &NetConfig, spec: &PatchSpec, tensors: &Tensors) -> Result<Self> {
        cfg.validate(spec)?;
        let c = Layers(tensors);
        let f = cfg.feature_dim();
        let c1 = cfg.sa1_out();
        let c2 = cfg.sa2_out();
        let sa1 = c.mlp("encoder.sa1", SA1_IN, &cfg.sa1)?;
        let sa2 = c.mlp("encoder.sa2", c1 + 3, &cfg.sa2)?;
        let global = c.mlp("encoder.global", c2 + 3, &cfg.global)?;
        let h0 = cfg.head[0];
        let first = c.dense("head.first", 2 * f + PAIR_FEATURES, h0)?;
        let rows = |r: std::ops::Range<usize>, bias: Vec<f32>| Dense {
            d_in: r.len(),
            d_out: h0,
            w: first.w[r.start * h0..r.end * h0].to_vec(),
            b: bias,
        };
        let wa = rows(0..f, vec![0.0; h0]);
        let wb = rows(f..2 * f, vec![0.0; h0]);
        let wg = rows(2 * f..2 * f + PAIR_FEATURES, first.b.clone());
        let rest = c.mlp("head.rest", h0, &cfg.head[1..])?;
        let last = *cfg.head.last().unwrap();
        let out = c.dense("head.out", last, 1)?;
        Ok(Self {
            cfg: cfg.clone(),
            sa1,
            sa2,
            global,
            wa,
            wb,
            wg,
            first,
            rest,
            out_w: out.w,
            out_b: out.b[0],
        })
    }

    pub fn config(&self) -> &NetConfig {
        &self.cfg
    }

    pub fn feature_dim(&self) -> usize {
        self.cfg.feature_dim()
    }

    /// φ of a chunk of patches, written into `out` (`[chunk.len(), F]`).
    fn encode_chunk(&self, chunk: &[&Prepared], out: &mut [f32]) {
        let cfg = &self.cfg;
        let (s1, k1, s2, k2) = (cfg.s1, cfg.k1, cfg.s2, cfg.k2);
        let c1 = *cfg.sa1.last().unwrap();
        let c2 = *cfg.sa2.last().unwrap();
        let cf = cfg.feature_dim();
        let p = chunk.len();
        let mut bufs = [Vec::new(), Vec::new()];
        // SA1, per patch (keeps the 1 536-row activations in cache), pooled over K1.
        let mut h1 = Vec::with_capacity(p * s1 * c1);
        let mut pooled = Vec::new();
        for it in chunk {
            assert_eq!(
                it.sa1.len(),
                s1 * k1 * SA1_IN,
                "prepared patch does not fit the config"
            );
            let r = mlp_forward(&self.sa1, &it.sa1, s1 * k1, &mut bufs);
            max_pool_into(&bufs[r], k1, c1, &mut pooled);
            h1.extend_from_slice(&pooled);
        }
        // SA2: gather [h1[idx], rel] rows for the whole chunk.
        let w2 = c1 + 3;
        let mut g = Vec::with_capacity(p * s2 * k2 * w2);
        for (pi, it) in chunk.iter().enumerate() {
            let base = &h1[pi * s1 * c1..(pi + 1) * s1 * c1];
            for (&j, rel) in it.sa2_idx.iter().zip(it.sa2_rel.chunks_exact(3)) {
                let j = j as usize;
                g.extend_from_slice(&base[j * c1..(j + 1) * c1]);
                g.extend_from_slice(rel);
            }
        }
        let r = mlp_forward(&self.sa2, &g, p * s2 * k2, &mut bufs);
        max_pool_into(&bufs[r], k2, c2, &mut pooled);
        // Global: [h2, glob] rows, then max over the S2 centres.
        let w3 = c2 + 3;
        let mut g3 = Vec::with_capacity(p * s2 * w3);
        for (pi, it) in chunk.iter().enumerate() {
            for (si, xyz) in it.glob.chunks_exact(3).enumerate() {
                let row = (pi * s2 + si) * c2;
                g3.extend_from_slice(&pooled[row..row + c2]);
                g3.extend_from_slice(xyz);
            }
        }
        let r = mlp_forward(&self.global, &g3, p * s2, &mut bufs);
        let mut f = Vec::new();
        max_pool_into(&bufs[r], s2, cf, &mut f);
        out.copy_from_slice(&f);
    }

    /// φ for every prepared patch: `[n, F]` row-major.
    pub fn encode(&self, prepared: &[Prepared]) -> Vec<f32> {
        let cf = self.feature_dim();
        let mut out = vec![0.0f32; prepared.len() * cf];
        out.par_chunks_mut(PATCH_CHUNK * cf)
            .zip(prepared.par_chunks(PATCH_CHUNK))
            .for_each(|(o, c)| {
                let refs: Vec<&Prepared> = c.iter().collect();
                self.encode_chunk(&refs, o)
            });
        out
    }

    /// `(F·W_a, F·W_b)` for features `f` (`[n, F]`).
    pub fn head_terms(&self, f: &[f32]) -> HeadTerms {
        let fd = self.feature_dim();
        let n = f.len() / fd;
        let h = self.wa.d_out;
        let mut a = vec![0.0; n * h];
        let mut b = vec![0.0; n * h];
        rayon::join(
            || gemm_acc(f, n, fd, &self.wa.w, h, &mut a),
            || gemm_acc(f, n, fd, &self.wb.w, h, &mut b),
        );
        HeadTerms { n, h, a, b }
    }

    /// The layers after the first head layer, on `x` (`[rows, H0]`, already ReLU'd): logits.
    fn finish(&self, x: &[f32], rows: usize, logits: &mut [f32], bufs: &mut [Vec<f32>; 2]) {
        let last: &[f32] = if self.rest.is_empty() {
            x
        } else {
            let r = mlp_forward(&self.rest, x, rows, bufs);
            &bufs[r]
        };
        let w = self.out_w.len();
        for (l, row) in logits.iter_mut().zip(last.chunks_exact(w)) {
            let mut s = 0.0f32;
            for (a, b) in row.iter().zip(&self.out_w) {
                s += a * b;
            }
            *l = s + self.out_b;
        }
    }

    /// Logits (thesis convention: sigmoid = P(not graspable)) of pairs `(i, j)` of the patches in
    /// `prepared`, from their head terms. Equivalent to burn's `Net::head_from_terms`.
    pub fn head_from_terms(
        &self,
        terms: &HeadTerms,
        prepared: &[Prepared],
        pairs: &[(usize, usize)],
    ) -> Vec<f32> {
        let h = terms.h;
        let mut out = vec![0.0f32; pairs.len()];
        out.par_chunks_mut(PAIR_CHUNK)
            .zip(pairs.par_chunks(PAIR_CHUNK))
            .for_each_init(
                || (Vec::new(), Vec::new(), [Vec::new(), Vec::new()]),
                |(x, g, bufs), (o, chunk)| {
                    let m = chunk.len();
                    x.clear();
                    g.clear();
                    for &(i, j) in chunk {
                        let (ra, rb) = (&terms.a[i * h..(i + 1) * h], &terms.b[j * h..(j + 1) * h]);
                        x.extend(
                            ra.iter()
                                .zip(rb)
                                .zip(&self.wg.b)
                                .map(|((a, b), c)| a + b + c),
                        );
                        g.extend_from_slice(&pair_features(&prepared[i], &prepared[j]));
                    }
                    gemm_acc(g, m, PAIR_FEATURES, &self.wg.w, h, x);
                    relu_inplace(x);
                    self.finish(x, m, o, bufs);
                },
            );
        out
    }

    /// Logits of all `pairs` with the encode-once path: encoder once per patch, split head.
    pub fn score_logits(&self, prepared: &[Prepared], pairs: &[(usize, usize)]) -> Vec<f32> {
        let f = self.encode(prepared);
        let t = self.head_terms(&f);
        self.head_from_terms(&t, prepared, pairs)
    }

    /// The thesis-faithful path: both patches of every pair are encoded again (2 encoder passes
    /// per pair) and the full first head layer acts on the concatenation `[f1, f2, g]`.
    pub fn per_pair_logits(&self, prepared: &[Prepared], pairs: &[(usize, usize)]) -> Vec<f32> {
        let fd = self.feature_dim();
        let chunk_pairs = PATCH_CHUNK / 2;
        let mut out = vec![0.0f32; pairs.len()];
        out.par_chunks_mut(chunk_pairs)
            .zip(pairs.par_chunks(chunk_pairs))
            .for_each(|(o, chunk)| {
                let n = chunk.len();
                let items: Vec<&Prepared> = chunk
                    .iter()
                    .map(|p| &prepared[p.0])
                    .chain(chunk.iter().map(|p| &prepared[p.1]))
                    .collect();
                let mut f = vec![0.0f32; 2 * n * fd];
                for (oc, c) in f
                    .chunks_mut(PATCH_CHUNK * fd)
                    .zip(items.chunks(PATCH_CHUNK))
                {
                    self.encode_chunk(c, oc);
                }
                // x = relu([f1, f2, g]·W + b), one row per pair.
                let width = 2 * fd + PAIR_FEATURES;
                let mut cat = Vec::with_capacity(n * width);
                for (k, &(i, j)) in chunk.iter().enumerate() {
                    cat.extend_from_slice(&f[k * fd..(k + 1) * fd]);
                    cat.extend_from_slice(&f[(n + k) * fd..(n + k + 1) * fd]);
                    cat.extend_from_slice(&pair_features(&prepared[i], &prepared[j]));
                }
                let mut x = Vec::new();
                self.first.forward_into(&cat, n, &mut x, true);
                self.finish(&x, n, o, &mut [Vec::new(), Vec::new()]);
            });
        out
    }
}

/// Grasp probability from a thesis-convention logit: `sigmoid(−logit)`.
pub fn grasp_probability(logit: f32) -> f32 {
    1.0 / (1.0 + logit.exp())
}
