//! What the network sees of each patch: [`prepare`] canonicalises a patch
//! ([`crate::preprocess::local_frame`]) and groups it for the two set-abstraction levels —
//! farthest-point sampling from point 0, then each centre's k nearest points ordered by distance,
//! then index. Both are the plain algorithms made fast, and tested bit-identical to a plain
//! reference (`tests/model.rs`): a vectorised FPS, and a sampled threshold that leaves a few dozen
//! kNN candidates to sort instead of a selection over all points; where the k-th and (k+1)-th
//! distances tie (~1 query in 1 500 on the reference set) the kNN falls back to the brute-force
//! [`crate::preprocess::nearest`], so ties resolve as the reference resolves them.
use crate::config::NetConfig;
use crate::preprocess::{local_frame, nearest, Prepared, SA1_IN};
use rcvgrasp_core::cloud::farthest::farthest_points_into;
use rcvgrasp_core::geometry::P3;
use rcvgrasp_core::{Patch, PatchSpec};

/// The `k` nearest of `pts` (also given as columns `xs, ys, zs`) to `q`, ordered by distance then
/// index — the same list as [`crate::preprocess::nearest`]. A threshold taken from every 8th
/// distance keeps only the few dozen candidates at or below it; they hold the k + 1 nearest,
/// which are then sorted. Where the k-th and (k+1)-th distances tie, which tied point `nearest`'s
/// selection keeps is what counts, so it defers to `nearest` itself (as it does for small sets
/// and an unlucky threshold). Needs finite coordinates (see [`prepare_with`]). Also compiled for
/// AVX2, chosen at run time (the same operations: the same lists).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn nearest_exact(
    pts: &[P3],
    cols: (&[f32], &[f32], &[f32]),
    q: &P3,
    k: usize,
    s: &mut KnnScratch,
    out: &mut Vec<u32>,
) {
    // Coprime with the grid side, so the sample is a 2-D lattice of the grid, not a few columns.
    const STRIDE: usize = 7;
    out.clear();
    let n = pts.len();
    let samples = n / STRIDE;
    // Rank in the sample whose value should have about 3(k + 1) points at or below it.
    let rank = (3 * (k + 1)).div_ceil(STRIDE).saturating_sub(1);
    let (xs, ys, zs) = cols;
    if k == 0 || n < 4 * (k + 1) || samples <= rank || xs.len() != n {
        out.extend(nearest(pts, q, k, &mut s.sel));
        return;
    }
    // Same expression as `preprocess::d2`, so the same bits.
    let (qx, qy, qz) = (q[0], q[1], q[2]);
    s.dist.clear();
    s.dist
        .extend(xs.iter().zip(ys).zip(zs).map(|((&x, &y), &z)| {
            let (dx, dy, dz) = (x - qx, y - qy, z - qz);
            dx * dx + dy * dy + dz * dz
        }));
    // Squared distances are ≥ +0.0 or +inf (finite coordinates), so their bits order like the
    // floats: the threshold and the candidates select and sort as integers, a candidate's key
    // its distance's bits above its index (distance, then index, as `nearest` orders them).
    s.sample.clear();
    s.sample
        .extend(s.dist.iter().step_by(STRIDE).map(|d| d.to_bits()));
    let t = *s.sample.select_nth_unstable(rank).1;
    // Branch-free compaction of the points at or below t.
    s.cand.clear();
    s.cand.resize(n, 0);
    let mut m = 0;
    for (i, &d) in s.dist.iter().enumerate() {
        let bits = d.to_bits();
        s.cand[m] = (u64::from(bits) << 32) | i as u64;
        m += (bits <= t) as usize;
    }
    s.cand.truncate(m);
    // Every point at or below t is a candidate; with ≥ k + 1 of them, the k + 1 nearest are too.
    if s.cand.len() <= k {
        out.extend(nearest(pts, q, k, &mut s.sel));
        return;
    }
    s.cand.select_nth_unstable(k);
    s.cand[..=k].sort_unstable();
    if s.cand[k - 1] >> 32 == s.cand[k] >> 32 {
        out.extend(nearest(pts, q, k, &mut s.sel));
    } else {
        out.extend(s.cand[..k].iter().map(|&key| key as u32));
    }
}

#[derive(Default)]
struct KnnScratch {
    dist: Vec<f32>,
    sample: Vec<u32>,
    cand: Vec<u64>,
    sel: Vec<(f32, u32)>,
}

/// Reusable buffers for [`prepare_with`].
#[derive(Default)]
pub struct PrepareScratch {
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    dist: Vec<f32>,
    picks: Vec<usize>,
    knn: KnnScratch,
    nn: Vec<u32>,
}

impl PrepareScratch {
    /// `pts` as coordinate columns, the layout the vectorised FPS and kNN read.
    fn set_columns(&mut self, pts: &[P3]) {
        self.xs.clear();
        self.ys.clear();
        self.zs.clear();
        for p in pts {
            self.xs.push(p[0]);
            self.ys.push(p[1]);
            self.zs.push(p[2]);
        }
    }
}

/// Canonicalises and groups one patch. Coordinates must be finite (`LearnedScorer::prepare`
/// refuses others); non-finite ones give a meaningless grouping, not a panic.
pub fn prepare(patch: &Patch, spec: &PatchSpec, cfg: &NetConfig) -> Prepared {
    prepare_with(patch, spec, cfg, &mut PrepareScratch::default())
}

/// [`prepare`] with caller-owned scratch buffers.
pub fn prepare_with(
    patch: &Patch,
    spec: &PatchSpec,
    cfg: &NetConfig,
    s: &mut PrepareScratch,
) -> Prepared {
    let (centre, n, xyz, normals) = local_frame(patch, spec);
    s.set_columns(&xyz);
    farthest_points_into(&s.xs, &s.ys, &s.zs, 0, cfg.s1, &mut s.dist, &mut s.picks);
    let c1xyz: Vec<P3> = s.picks.iter().map(|&i| xyz[i]).collect();
    let mut sa1 = Vec::with_capacity(cfg.s1 * cfg.k1 * SA1_IN);
    for c in &c1xyz {
        nearest_exact(
            &xyz,
            (&s.xs, &s.ys, &s.zs),
            c,
            cfg.k1,
            &mut s.knn,
            &mut s.nn,
        );
        for &j in &s.nn {
            let (p, q) = (xyz[j as usize], normals[j as usize]);
            sa1.extend_from_slice(&[p[0] - c[0], p[1] - c[1], p[2] - c[2], q[0], q[1], q[2]]);
        }
    }
    s.set_columns(&c1xyz);
    farthest_points_into(&s.xs, &s.ys, &s.zs, 0, cfg.s2, &mut s.dist, &mut s.picks);
    let mut sa2_idx = Vec::with_capacity(cfg.s2 * cfg.k2);
    let mut sa2_rel = Vec::with_capacity(cfg.s2 * cfg.k2 * 3);
    let mut glob = Vec::with_capacity(cfg.s2 * 3);
    for &ci in &s.picks {
        let c = c1xyz[ci];
        glob.extend_from_slice(&c);
        nearest_exact(
            &c1xyz,
            (&s.xs, &s.ys, &s.zs),
            &c,
            cfg.k2,
            &mut s.knn,
            &mut s.nn,
        );
        for &j in &s.nn {
            let p = c1xyz[j as usize];
            sa2_idx.push(j);
            sa2_rel.extend_from_slice(&[p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
        }
    }
    Prepared {
        centre,
        normal: n,
        sa1,
        sa2_idx,
        sa2_rel,
        glob,
    }
}
