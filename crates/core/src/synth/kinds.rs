//! Positive and negative pair layouts (METHOD.md §2, plus "too wide" and "facing").
//!
//! A pair is laid out in a canonical frame (contact 1 at the origin, the closing axis along +x),
//! each patch gets its own augmented surface, then the pair is rotated and centred. Ground truth is
//! measured on the final geometry; a draw that misses its class (a positive whose tilts leave θ, a
//! negative that happens to satisfy its constraint) is redrawn from the same stream.
use super::surface::Surface;
use super::{PairTruth, Sample, SynthConfig};
use crate::constraints::{PairGeometry, Violations};
use crate::geometry::{add, mean, normalize, scale, sub, P3};
use crate::patch::{Patch, PatchPair};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// What a sample is. Stored in shards as its `code()`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SampleKind {
    Positive,
    /// Both patches on one surface, 0–10 mm apart along the normal.
    SamePlane,
    /// 30°–90° between `n1` and `−n2`.
    LargeAngle,
    /// Lateral offset above A (A + 3 mm to 40 mm).
    Misaligned,
    /// Contacts 1–10 mm apart.
    TooClose,
    /// Contacts 5–60 mm wider than Dmax (not in the thesis).
    TooWide,
    /// Normals facing each other: inner walls (not in the thesis).
    Facing,
    /// A contact on a ridge (radius ≤ 8 mm) or a crease (fold of 45°–80° near the centre).
    Curvature,
    /// Two of the kinds above at once.
    Multi,
}

impl SampleKind {
    pub const ALL: [SampleKind; 9] = [
        SampleKind::Positive,
        SampleKind::SamePlane,
        SampleKind::LargeAngle,
        SampleKind::Misaligned,
        SampleKind::TooClose,
        SampleKind::TooWide,
        SampleKind::Facing,
        SampleKind::Curvature,
        SampleKind::Multi,
    ];
    pub fn code(self) -> u8 {
        Self::ALL.iter().position(|&k| k == self).unwrap() as u8
    }
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(code as usize).copied()
    }
    pub fn name(self) -> &'static str {
        match self {
            SampleKind::Positive => "positive",
            SampleKind::SamePlane => "same_plane",
            SampleKind::LargeAngle => "large_angle",
            SampleKind::Misaligned => "misaligned",
            SampleKind::TooClose => "too_close",
            SampleKind::TooWide => "too_wide",
            SampleKind::Facing => "facing",
            SampleKind::Curvature => "curvature",
            SampleKind::Multi => "multi",
        }
    }
    /// The negative kinds, drawn with equal probability.
    pub fn random_negative(rng: &mut impl Rng) -> Self {
        Self::ALL[rng.gen_range(1..Self::ALL.len())]
    }
    /// The violations a sample of this single kind must show.
    fn required(self) -> Violations {
        match self {
            SampleKind::Positive | SampleKind::Multi => Violations::NONE,
            SampleKind::SamePlane | SampleKind::LargeAngle => Violations::ANGLE,
            SampleKind::Misaligned => Violations::LATERAL,
            SampleKind::TooClose => Violations::TOO_CLOSE,
            SampleKind::TooWide => Violations::TOO_WIDE,
            SampleKind::Facing => Violations::FACING,
            SampleKind::Curvature => Violations::CURVATURE,
        }
    }
}

/// Canonical layout parameters before augmentation.
#[derive(Clone, Debug)]
struct Layout {
    separation: f32,
    lateral: f32,
    /// Extra rotation of `n2` away from antipodal (radians).
    extra_angle: f32,
    facing: bool,
    /// `Some(offset along the normal)`: both contacts on one surface.
    same_plane: Option<f32>,
    /// Which patches get an excessive-curvature surface.
    excessive: [bool; 2],
}

fn layout(cfg: &SynthConfig, kinds: &[SampleKind], rng: &mut impl Rng) -> Layout {
    let c = &cfg.constraints;
    let mut l = Layout {
        separation: rng.gen_range(c.d_min..=c.d_max),
        lateral: rng.gen_range(0.0..=c.max_lateral),
        extra_angle: 0.0,
        facing: false,
        same_plane: None,
        excessive: [false; 2],
    };
    for kind in kinds {
        match kind {
            SampleKind::SamePlane => l.same_plane = Some(rng.gen_range(0.0..=0.010)),
            SampleKind::LargeAngle => l.extra_angle = rng.gen_range(30f32..=90.0).to_radians(),
            SampleKind::Misaligned => {
                l.lateral = rng.gen_range(c.max_lateral + 0.003..=0.040);
                let lo = c.d_min.max(1.05 * l.lateral);
                l.separation = rng.gen_range(lo..=c.d_max.max(lo + 0.001));
            }
            SampleKind::TooClose => {
                l.separation = rng.gen_range(0.001..=0.010);
                l.lateral = l.lateral.min(0.5 * l.separation);
            }
            SampleKind::TooWide => l.separation = rng.gen_range(c.d_max + 0.005..=c.d_max + 0.060),
            SampleKind::Facing => l.facing = true,
            SampleKind::Curvature => {
                l.excessive = match rng.gen_range(0..3) {
                    0 => [true, false],
                    1 => [false, true],
                    _ => [true, true],
                }
            }
            SampleKind::Positive | SampleKind::Multi => {}
        }
    }
    l
}

/// The two kinds a multi-violation sample combines. "Misaligned" needs room, so it is never paired
/// with "too close".
pub(super) fn multi_kinds(rng: &mut impl Rng) -> [SampleKind; 2] {
    use SampleKind::*;
    let pool = [LargeAngle, Misaligned, TooClose, TooWide, Facing, Curvature];
    loop {
        let a = pool[rng.gen_range(0..pool.len())];
        let b = pool[rng.gen_range(0..pool.len())];
        let clash = a == b
            || matches!(
                (a, b),
                (TooClose, TooWide)
                    | (TooWide, TooClose)
                    | (TooClose, Misaligned)
                    | (Misaligned, TooClose)
            );
        if !clash {
            return [a, b];
        }
    }
}

pub(super) fn rotate_about(v: P3, axis: P3, angle: f32) -> P3 {
    let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::from(axis)), angle);
    (q * Vector3::from(v)).into()
}

fn excessive_surface(cfg: &SynthConfig, rng: &mut impl Rng) -> Surface {
    let mut s = Surface::augmented(&cfg.augment, &cfg.spec, rng);
    if rng.gen::<bool>() {
        s.set_curvature(rng.gen_range(0.006..=0.010), &cfg.spec, rng);
    } else {
        let delta = rng.gen_range(45f32..=80.0).to_radians();
        s.bend = Some((
            rng.gen_range(0.0..2.0 * PI),
            rng.gen_range(-0.3..=0.3),
            delta,
        ));
    }
    s
}

/// Draws a sample of `kind`, redrawing until its ground truth matches the kind.
pub(super) fn make_pair(cfg: &SynthConfig, kind: SampleKind, rng: &mut impl Rng) -> Sample {
    let mut kinds: Vec<SampleKind> = if kind == SampleKind::Multi {
        multi_kinds(rng).to_vec()
    } else {
        vec![kind]
    };
    // "Misaligned" picks a separation that fits its offset; a separation kind must come after it.
    kinds.sort_by_key(|k| *k != SampleKind::Misaligned);
    let required = kinds
        .iter()
        .fold(Violations::NONE, |acc, k| acc | k.required());
    let mut last = None;
    for _ in 0..200 {
        let s = draw(cfg, kind, &kinds, rng);
        let v = s.truth.violations;
        let ok = if kind == SampleKind::Positive {
            v.is_empty()
        } else {
            v.contains(required)
        };
        if ok {
            return s;
        }
        last = Some(s);
    }
    // Unreachable with the default ranges; kept total so a strange user config cannot hang.
    last.expect("at least one draw")
}

fn draw(cfg: &SynthConfig, kind: SampleKind, kinds: &[SampleKind], rng: &mut impl Rng) -> Sample {
    let l = layout(cfg, kinds, rng);
    // Canonical frame: contact 1 at the origin, outward normal −x; contact 2 towards +x.
    let phi = rng.gen_range(0.0..2.0 * PI);
    let (p1, b1, p2, mut b2) = if let Some(offset) = l.same_plane {
        let n = [-1.0, 0.0, 0.0];
        let t = [0.0, l.separation * phi.cos(), l.separation * phi.sin()];
        ([0.0; 3], n, add(t, scale(n, offset)), n)
    } else {
        let axial = (l.separation * l.separation - l.lateral * l.lateral)
            .max(0.0)
            .sqrt();
        let p2 = [axial, l.lateral * phi.cos(), l.lateral * phi.sin()];
        ([0.0; 3], [-1.0, 0.0, 0.0], p2, [1.0, 0.0, 0.0])
    };
    if l.extra_angle > 0.0 {
        let psi = rng.gen_range(0.0..2.0 * PI);
        b2 = rotate_about(b2, [0.0, psi.cos(), psi.sin()], l.extra_angle);
    }
    let (b1, b2) = if l.facing {
        (scale(b1, -1.0), scale(b2, -1.0))
    } else {
        (b1, b2)
    };

    let surface = |excessive: bool, rng: &mut _| {
        if excessive {
            excessive_surface(cfg, rng)
        } else {
            Surface::augmented(&cfg.augment, &cfg.spec, rng)
        }
    };
    let s1 = surface(l.excessive[0], rng);
    let s2 = surface(l.excessive[1], rng);
    let (mut a, mut n1) = s1.build(&cfg.spec, p1, b1, rng);
    let (mut b, mut n2) = s2.build(&cfg.spec, p2, b2, rng);
    let (mut c1, mut c2) = (p1, p2);

    // Rigid rotation about the midpoint, then centroid normalisation of all 2 × 1024 points.
    let q = if cfg.augment.rotate {
        random_rotation(rng)
    } else {
        UnitQuaternion::identity()
    };
    let mid = scale(add(p1, p2), 0.5);
    let m = q.to_rotation_matrix();
    let m = m.matrix();
    let rot = |v: P3| -> P3 {
        [
            m[(0, 0)] * v[0] + m[(0, 1)] * v[1] + m[(0, 2)] * v[2],
            m[(1, 0)] * v[0] + m[(1, 1)] * v[1] + m[(1, 2)] * v[2],
            m[(2, 0)] * v[0] + m[(2, 1)] * v[1] + m[(2, 2)] * v[2],
        ]
    };
    for patch in [&mut a, &mut b] {
        for p in &mut patch.points {
            let x = add(rot(sub([p[0], p[1], p[2]], mid)), mid);
            let n = rot([p[3], p[4], p[5]]);
            *p = [x[0], x[1], x[2], n[0], n[1], n[2]];
        }
    }
    c1 = add(rot(sub(c1, mid)), mid);
    c2 = add(rot(sub(c2, mid)), mid);
    n1 = rot(n1);
    n2 = rot(n2);
    let centroid = mean(a.xyz().chain(b.xyz()));
    shift(&mut a, centroid);
    shift(&mut b, centroid);
    c1 = sub(c1, centroid);
    c2 = sub(c2, centroid);

    let geometry = PairGeometry::measure(c1, n1, c2, n2);
    let mut violations = cfg.constraints.violations(&geometry);
    if l.excessive.iter().any(|&e| e) {
        violations |= Violations::CURVATURE;
    }
    let truth = PairTruth {
        graspable: kind == SampleKind::Positive,
        kind,
        violations,
        centres: [c1, c2],
        normals: [normalize(n1), normalize(n2)],
        geometry,
    };
    Sample {
        pair: PatchPair { a, b },
        truth,
    }
}

fn shift(p: &mut Patch, by: P3) {
    for q in &mut p.points {
        q[0] -= by[0];
        q[1] -= by[1];
        q[2] -= by[2];
    }
}

/// Uniform rotation in SO(3): a normalised 4-D Gaussian is a uniform unit quaternion.
pub(super) fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f32> {
    let mut g = || -> f32 { StandardNormal.sample(rng) };
    let (w, i, j, k) = (g(), g(), g(), g());
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, i, j, k))
}
