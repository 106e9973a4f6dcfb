//! What the network sees of a patch, computed outside the autodiff graph.
//!
//! Each patch is expressed in its own frame: origin at the contact (mean of the 4 central grid
//! points), z along the outward normal of a PCA plane over the central 16 × 16 points, lengths
//! divided by half the patch side. The encoder therefore never sees the patch's pose, only its
//! shape; the pose enters the head as rotation-invariant pair features ([`pair_features`]).
use crate::config::NetConfig;
use rcvgrasp_core::geometry::{angle_deg, any_perpendicular, cross, dot, norm, scale, sub, P3};
use rcvgrasp_core::{Patch, PatchSpec};

/// Number of rotation-invariant pair features fed to the head.
pub const PAIR_FEATURES: usize = 6;
/// Input channels per SA1 neighbour: offset from its centre (3) and its normal (3).
pub const SA1_IN: usize = 6;

/// A patch's pose and its grouped points, ready for the encoder.
#[derive(Clone, Debug, PartialEq)]
pub struct Prepared {
    pub centre: P3,
    pub normal: P3,
    /// `S1·K1·6`: per SA1 centre, its K1 neighbours' offsets and normals.
    pub sa1: Vec<f32>,
    /// `S2·K2`: per SA2 centre, indices of its K2 nearest SA1 centres.
    pub sa2_idx: Vec<u32>,
    /// `S2·K2·3`: offsets of those SA1 centres from the SA2 centre.
    pub sa2_rel: Vec<f32>,
    /// `S2·3`: SA2 centre positions.
    pub glob: Vec<f32>,
}

fn d2(a: &P3, b: &P3) -> f32 {
    let d = sub(*a, *b);
    dot(d, d)
}

/// Farthest-point sampling from point 0: `m` well-spread indices.
pub fn farthest_points(pts: &[P3], m: usize) -> Vec<usize> {
    let mut dist = vec![f32::INFINITY; pts.len()];
    let mut out = Vec::with_capacity(m);
    let mut cur = 0;
    for _ in 0..m {
        out.push(cur);
        let mut best = (0, -1.0f32);
        for (i, p) in pts.iter().enumerate() {
            dist[i] = dist[i].min(d2(p, &pts[cur]));
            if dist[i] > best.1 {
                best = (i, dist[i]);
            }
        }
        cur = best.0;
    }
    out
}

/// Indices of the `k` nearest points to `q` (brute force: at most 1 024 points, no tree pays off).
pub fn nearest(pts: &[P3], q: &P3, k: usize, scratch: &mut Vec<(f32, u32)>) -> Vec<u32> {
    scratch.clear();
    scratch.extend(pts.iter().enumerate().map(|(i, p)| (d2(p, q), i as u32)));
    scratch.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
    scratch[..k].sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    scratch[..k].iter().map(|x| x.1).collect()
}

/// Contact point and outward normal of a patch (central 16 × 16 PCA, signed by the normal channel).
pub fn pose(patch: &Patch, spec: &PatchSpec) -> (P3, P3) {
    (
        patch.centre(spec),
        patch.central_normal(spec, spec.grid / 2),
    )
}

/// A patch in its own frame: `(centre, normal, xyz, normals)` with xyz over half the side.
pub fn local_frame(patch: &Patch, spec: &PatchSpec) -> (P3, P3, Vec<P3>, Vec<P3>) {
    let (centre, n) = pose(patch, spec);
    let e1 = any_perpendicular(n);
    let e2 = cross(n, e1);
    let s = 2.0 / spec.side;
    let to_local = |v: P3| [dot(v, e1), dot(v, e2), dot(v, n)];
    let xyz = patch
        .xyz()
        .map(|p| scale(to_local(sub(p, centre)), s))
        .collect();
    let normals = patch
        .points
        .iter()
        .map(|p| to_local([p[3], p[4], p[5]]))
        .collect();
    (centre, n, xyz, normals)
}

/// Canonicalises and groups one patch (the reference implementation training uses;
/// `grouping::prepare` is a faster, bit-identical version).
pub fn prepare(patch: &Patch, spec: &PatchSpec, cfg: &NetConfig) -> Prepared {
    let (centre, n, xyz, normals) = local_frame(patch, spec);

    let mut scratch = Vec::new();
    let c1 = farthest_points(&xyz, cfg.s1);
    let c1xyz: Vec<P3> = c1.iter().map(|&i| xyz[i]).collect();
    let mut sa1 = Vec::with_capacity(cfg.s1 * cfg.k1 * SA1_IN);
    for c in &c1xyz {
        for j in nearest(&xyz, c, cfg.k1, &mut scratch) {
            let (p, q) = (xyz[j as usize], normals[j as usize]);
            sa1.extend_from_slice(&[p[0] - c[0], p[1] - c[1], p[2] - c[2], q[0], q[1], q[2]]);
        }
    }
    let c2 = farthest_points(&c1xyz, cfg.s2);
    let mut sa2_idx = Vec::with_capacity(cfg.s2 * cfg.k2);
    let mut sa2_rel = Vec::with_capacity(cfg.s2 * cfg.k2 * 3);
    let mut glob = Vec::with_capacity(cfg.s2 * 3);
    for &ci in &c2 {
        let c = c1xyz[ci];
        glob.extend_from_slice(&c);
        for j in nearest(&c1xyz, &c, cfg.k2, &mut scratch) {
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

/// Rotation-invariant relative geometry of contact `a` → `b`: separation / 0.1 m, `d̂·n1`, `d̂·n2`,
/// angle between `n1` and `−n2` / 30°, and both lateral offsets / 20 mm.
pub fn pair_features(a: &Prepared, b: &Prepared) -> [f32; PAIR_FEATURES] {
    let d = sub(b.centre, a.centre);
    let dist = norm(d);
    let dh = if dist > 1e-9 {
        scale(d, 1.0 / dist)
    } else {
        [0.0; 3]
    };
    let lateral = |n: P3| norm(sub(d, scale(n, dot(d, n))));
    [
        dist / 0.1,
        dot(dh, a.normal),
        dot(dh, b.normal),
        angle_deg(a.normal, scale(b.normal, -1.0)) / 30.0,
        lateral(a.normal) / 0.02,
        lateral(b.normal) / 0.02,
    ]
}
