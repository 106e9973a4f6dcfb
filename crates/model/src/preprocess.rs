//! What the network sees of a patch, computed outside the autodiff graph.
//!
//! Each patch is expressed in its own frame: origin at the contact (mean of the 4 central grid
//! points), z along the outward normal of a PCA plane over the central 16 × 16 points, lengths
//! divided by half the patch side. The encoder therefore never sees the patch's pose, only its
//! shape; the pose enters the head as rotation-invariant pair features ([`pair_features`]).
use rcvgrasp_core::geometry::{any_perpendicular, cross, dot, scale, sub, P3};
use rcvgrasp_core::{PairGeometry, Patch, PatchSpec};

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

/// Rotation-invariant relative geometry of contact `a` → `b`: separation / 0.1 m, `d̂·n1`, `d̂·n2`,
/// angle between `n1` and `−n2` / 30°, and both lateral offsets / 20 mm.
pub fn pair_features(a: &Prepared, b: &Prepared) -> [f32; PAIR_FEATURES] {
    let ab = PairGeometry::measure(a.centre, a.normal, b.centre, b.normal);
    let ba = PairGeometry::measure(b.centre, b.normal, a.centre, a.normal);
    let d = sub(b.centre, a.centre);
    let dh = if ab.separation > 1e-9 {
        scale(d, 1.0 / ab.separation)
    } else {
        [0.0; 3]
    };
    [
        ab.separation / 0.1,
        dot(dh, a.normal),
        dot(dh, b.normal),
        ab.angle_deg / 30.0,
        ab.lateral / 0.02,
        ba.lateral / 0.02,
    ]
}
