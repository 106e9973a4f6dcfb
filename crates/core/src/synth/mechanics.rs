//! Mechanics labels (`Labels::Mechanics`): pairs on the surfaces real objects present, labelled by
//! parallel-jaw contact mechanics ([`ContactMechanics`]) measured on the final, noise-free surface.
//!
//! Layout: a canonical frame with contact 1 at the origin, the nominal closing axis along `+x`,
//! contact 2 at `(s, 0, 0)`; each contact's base outward normal is tilted from its jaw's squeeze
//! direction by a drawn angle; each patch gets a shape and the usual augmentations (tilt, waves,
//! bending, noise; then the pair's SO(3) rotation and centroid normalisation). The label is then
//! measured from the true surface samples alone (first touch of a flat pad, friction cones, slip,
//! width); a draw that misses its class is redrawn from the same stream, exactly as the thesis
//! generator does. Noise is a sensing artefact: it is in the points the network sees, not in the
//! surface the jaws touch.
//!
//! Shapes (radii and angles chosen from household objects and gripper pads, never from an
//! evaluation mesh):
//! * **plane** — box faces; the thesis' mild curvature augmentation applies only here;
//! * **cylinder** — bottles, cans, handles: convex, radius log-uniform in 5–60 mm, axis at a random
//!   angle in the tangent plane;
//! * **sphere** — apples, balls, knobs: radius log-uniform in 5–60 mm;
//! * **edge** — two faces meeting at a rounded edge (box edges, rims, blades): face slopes 0–60° and
//!   20–80° away from the tangent plane, apex radius 0.2–6 mm, edge 0–8 mm from the contact;
//! * **corner** — three faces sloping 25–65° away, apex within 4 mm of the contact;
//! * **saddle** — handles' necks, bottle shoulders: principal radii 15–100 mm convex, 15–150 mm
//!   concave;
//! * **bowl** — concave: radii 20–200 mm.
//!
//! Cylinders and spheres of radius below [`CLOUD_RADIUS`] do not cover the 20 mm grid (a handle is
//! narrower than the patch), so a height field cannot describe the nodes beyond their silhouette.
//! Those patches are made the way the detector makes them: the whole shape is sampled as a cloud
//! (0.6–1.0 mm spacing, jittered like 1 mm voxels, with the depth noise along the normals) and cut
//! by the detector's own [`PatchExtractor`] (PCA frame, every node's height from a least-squares
//! plane through its 8 nearest cloud points, refused below 70 % coverage: the limit the shipped
//! model was trained with, stricter than detection's 50 %). Nodes beyond the
//! silhouette thus get exactly the extrapolated heights a real handle's patch gets, and a handle too
//! thin for the extractor (radius ≲ 5.5 mm) is redrawn, since detection never scores it.
use super::kinds::{multi_kinds, random_rotation, rotate_about, SampleKind};
use super::sensed::{self, SensorEffects};
use super::surface::Surface;
use super::{PairTruth, Sample, SynthConfig};
use crate::constraints::{PairGeometry, Violations};
use crate::detect::extract::TRAINING_MIN_COVERAGE;
use crate::geometry::{add, any_perpendicular, cross, mean, norm, normalize, scale, sub, P3};
use crate::patch::{grid_normals, Patch, PatchPair, PatchSpec};
use nalgebra::UnitQuaternion;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use std::f32::consts::PI;

/// Radius (m) below which cylinders and spheres are made through the detector's extractor: the
/// grid's corners are `side/√2` ≈ 14.1 mm from the contact, so below 15 mm the shape's silhouette
/// falls inside the grid.
pub const CLOUD_RADIUS: f32 = 0.015;

/// The shape under one patch, in its local frame `(u, v, z)`, `z` along the outward normal at the
/// contact; every height is taken relative to the contact, so the surface passes through it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape {
    Plane,
    Cylinder {
        radius: f32,
        axis: f32,
    },
    Sphere {
        radius: f32,
    },
    /// Faces sloping `s1` (for `t < offset`) and `s2` (beyond) away, meeting at an apex of radius
    /// `apex`; `t` runs along `dir`.
    Edge {
        s1: f32,
        s2: f32,
        apex: f32,
        offset: f32,
        dir: f32,
    },
    /// Three faces `z = −sᵢ (aᵢ·(u, v) − oᵢ)`, the surface their lower envelope (a convex corner).
    Corner {
        slopes: [f32; 3],
        dirs: [f32; 3],
        offsets: [f32; 3],
    },
    /// `z = −(κ1 u′² + κ2 v′²)/2`, negative κ concave.
    Quadric {
        k1: f32,
        k2: f32,
        axis: f32,
    },
}

impl Shape {
    fn raw(&self, u: f32, v: f32) -> f32 {
        match *self {
            Shape::Plane => 0.0,
            Shape::Cylinder { radius, axis } => {
                // Distance across the axis.
                let x = -axis.sin() * u + axis.cos() * v;
                -(radius - (radius * radius - x * x).max(0.0).sqrt())
            }
            Shape::Sphere { radius } => {
                -(radius - (radius * radius - u * u - v * v).max(0.0).sqrt())
            }
            Shape::Edge {
                s1,
                s2,
                apex,
                offset,
                dir,
            } => {
                let x = dir.cos() * u + dir.sin() * v - offset;
                // A hyperbola with asymptotic slopes s1, s2 and apex radius `apex`.
                let rho = apex * (s1 + s2) / 2.0;
                -((s1 + s2) / 2.0 * ((x * x + rho * rho).sqrt() - rho) + (s2 - s1) / 2.0 * x)
            }
            Shape::Corner {
                slopes,
                dirs,
                offsets,
            } => (0..3)
                .map(|i| -slopes[i] * (dirs[i].cos() * u + dirs[i].sin() * v - offsets[i]))
                .fold(f32::INFINITY, f32::min),
            Shape::Quadric { k1, k2, axis } => {
                let (c, s) = (axis.cos(), axis.sin());
                let (up, vp) = (c * u + s * v, -s * u + c * v);
                -0.5 * (k1 * up * up + k2 * vp * vp)
            }
        }
    }
    fn height(&self, u: f32, v: f32) -> f32 {
        self.raw(u, v) - self.raw(0.0, 0.0)
    }
    fn via_cloud(&self) -> bool {
        matches!(*self, Shape::Cylinder { radius, .. } | Shape::Sphere { radius } if radius < CLOUD_RADIUS)
    }
}

fn log_uniform(rng: &mut impl Rng, lo: f32, hi: f32) -> f32 {
    (rng.gen_range(lo.ln()..=hi.ln())).exp()
}

/// A shape real objects present at a contact (see the module notes for the ranges).
fn household_shape(rng: &mut impl Rng) -> Shape {
    let x: f32 = rng.gen();
    if x < 0.25 {
        Shape::Plane
    } else if x < 0.50 {
        Shape::Cylinder {
            radius: log_uniform(rng, 0.005, 0.060),
            axis: rng.gen_range(0.0..PI),
        }
    } else if x < 0.65 {
        Shape::Sphere {
            radius: log_uniform(rng, 0.005, 0.060),
        }
    } else if x < 0.77 {
        let s1 = if rng.gen::<f32>() < 0.4 {
            0.0
        } else {
            rng.gen_range(0f32..=60.0).to_radians().tan()
        };
        Shape::Edge {
            s1,
            s2: rng.gen_range(20f32..=80.0).to_radians().tan(),
            apex: log_uniform(rng, 0.0002, 0.006),
            offset: rng.gen_range(-0.008..=0.008),
            dir: rng.gen_range(0.0..2.0 * PI),
        }
    } else if x < 0.84 {
        corner(rng, 0.004)
    } else if x < 0.92 {
        Shape::Quadric {
            k1: 1.0 / rng.gen_range(0.015..=0.100),
            k2: -1.0 / rng.gen_range(0.015..=0.150),
            axis: rng.gen_range(0.0..PI),
        }
    } else {
        let k = -1.0 / rng.gen_range(0.020..=0.200);
        Shape::Quadric {
            k1: k,
            k2: k * rng.gen_range(0.5..=1.0),
            axis: rng.gen_range(0.0..PI),
        }
    }
}

fn corner(rng: &mut impl Rng, offset: f32) -> Shape {
    let base = rng.gen_range(0.0..2.0 * PI);
    let mut slopes = [0.0; 3];
    let mut dirs = [0.0; 3];
    let mut offsets = [0.0; 3];
    for i in 0..3 {
        slopes[i] = rng.gen_range(25f32..=65.0).to_radians().tan();
        dirs[i] = base + 2.0 * PI / 3.0 * i as f32 + rng.gen_range(-0.3..=0.3);
        offsets[i] = rng.gen_range(-offset..=offset);
    }
    Shape::Corner {
        slopes,
        dirs,
        offsets,
    }
}

/// A contact on an edge, a corner or a tight crest: the `Curvature` kind of the mechanics mode.
fn unstable_shape(rng: &mut impl Rng) -> Shape {
    if rng.gen::<f32>() < 0.6 {
        Shape::Edge {
            s1: rng.gen_range(25f32..=80.0).to_radians().tan(),
            s2: rng.gen_range(25f32..=80.0).to_radians().tan(),
            apex: log_uniform(rng, 0.0001, 0.004),
            offset: rng.gen_range(-0.0015..=0.0015),
            dir: rng.gen_range(0.0..2.0 * PI),
        }
    } else {
        corner(rng, 0.0015)
    }
}

/// What the network sees of a patch: made, or (sensed patches) left to make once the pair's
/// label, measured on the truth alone, is known to be the one drawn for — cutting is most of a
/// sensed pair's cost and most draws are redrawn.
enum Look {
    Made(Patch),
    Sensed {
        camera: sensed::Camera,
        seen: Vec<(P3, P3)>,
        normal: P3,
    },
}

impl Built {
    fn split(self) -> (Look, Truth) {
        let truth = Truth {
            truth: self.truth,
            centre: self.centre,
            normal: self.normal,
        };
        (self.look, truth)
    }
}

/// A patch's true surface, contact and normal.
struct Truth {
    truth: Vec<(P3, P3)>,
    centre: P3,
    normal: P3,
}

impl Look {
    fn make(
        self,
        spec: &PatchSpec,
        effects: Option<&SensorEffects>,
        rng: &mut impl Rng,
    ) -> Option<Patch> {
        match self {
            Look::Made(p) => Some(p),
            Look::Sensed {
                camera,
                seen,
                normal,
            } => sensed::sensed_patch(spec, effects?, &camera, &seen, normal, rng),
        }
    }
}

/// One built patch: what the network sees, the true surface, the true contact and normal.
struct Built {
    look: Look,
    truth: Vec<(P3, P3)>,
    centre: P3,
    normal: P3,
}

fn build_patch(cfg: &SynthConfig, shape: Shape, p: P3, n: P3, rng: &mut impl Rng) -> Option<Built> {
    let spec = &cfg.spec;
    let mut s = Surface::augmented(&cfg.augment, spec, rng);
    if shape != Shape::Plane {
        s.curvature = None;
    }
    // No draw without sensor effects: the shipped model's data stream stays as it was.
    if let Some(effects) = cfg
        .sensor
        .filter(|e| shape.via_cloud() || rng.gen::<f32>() < e.fraction)
    {
        return sensed_built(spec, &effects, shape, &s, p, n, rng);
    }
    if shape.via_cloud() {
        return cloud_patch(cfg, shape, p, n, s.noise_sigma, rng);
    }
    let (clean, noisy) = s.build_with(spec, p, n, &|u, v| shape.height(u, v), rng);
    let normals = grid_normals(&clean, spec.grid, n);
    let centre = mean(spec.central_indices().iter().map(|&k| clean[k]));
    let normal = normalize(
        spec.central_indices()
            .iter()
            .fold([0.0; 3], |a, &k| add(a, normals[k])),
    );
    Some(Built {
        look: Look::Made(Patch::from_grid(&noisy, spec, n)),
        truth: clean.into_iter().zip(normals).collect(),
        centre,
        normal,
    })
}

/// `shape` under surface `s` sampled as a cloud, seen by a simulated camera (with, for some
/// patches, an unobserved border) and cut by the detector's extractor ([`sensed`]).
fn sensed_built(
    spec: &PatchSpec,
    effects: &SensorEffects,
    shape: Shape,
    s: &Surface,
    p: P3,
    n: P3,
    rng: &mut impl Rng,
) -> Option<Built> {
    let camera = effects.camera(p, n, rng);
    let h = camera.spacing;
    let reach = 1.5 * spec.side / 2.0 + h;
    let (e1, e2) = s.frame(n);
    let truth = if shape.via_cloud() {
        narrow_samples(shape, p, n, reach, h, rng)
    } else {
        let surface = s.height_at(spec);
        let height = |u: f32, v: f32| surface(u, v) + shape.height(u, v);
        sensed::height_samples(&height, p, (e1, e2, n), reach, h, rng)
    };
    let seen = effects.border(truth.clone(), p, (e1, e2), rng);
    Some(Built {
        look: Look::Sensed {
            camera,
            seen,
            normal: n,
        },
        normal: truth[0].1,
        truth,
        centre: p,
    })
}

/// A narrow cylinder or small sphere sampled as a cloud and cut by the detector's extractor.
fn cloud_patch(
    cfg: &SynthConfig,
    shape: Shape,
    p: P3,
    n: P3,
    sigma: f32,
    rng: &mut impl Rng,
) -> Option<Built> {
    let spec = &cfg.spec;
    let h = rng.gen_range(0.0006..=0.0010);
    let reach = 1.5 * spec.side / 2.0 + h;
    let truth = narrow_samples(shape, p, n, reach, h, rng);
    let noise = Normal::new(0.0f32, sigma.max(0.0)).expect("σ ≥ 0");
    let noisy: Vec<(P3, P3)> = truth
        .iter()
        .map(|&(q, nn)| {
            if sigma > 0.0 {
                (add(q, scale(nn, noise.sample(rng))), nn)
            } else {
                (q, nn)
            }
        })
        .collect();
    let cloud = sensed::cloud_of(&noisy);
    let patch = sensed::extract(spec, &cloud, 0, n, TRAINING_MIN_COVERAGE)?;
    Some(Built {
        look: Look::Made(patch),
        truth,
        centre: p,
        normal: n,
    })
}

/// The true surface of a narrow cylinder or small sphere touching `p` (outward normal `n`) within
/// `reach` of it, at jittered spacing `h`, with outward normals; the first sample is `p` itself.
fn narrow_samples(
    shape: Shape,
    p: P3,
    n: P3,
    reach: f32,
    h: f32,
    rng: &mut impl Rng,
) -> Vec<(P3, P3)> {
    let e1 = any_perpendicular(n);
    let e2 = cross(n, e1);
    let mut truth: Vec<(P3, P3)> = vec![(p, n)];
    match shape {
        Shape::Cylinder { radius, axis } => {
            let a = add(scale(e1, axis.cos()), scale(e2, axis.sin()));
            let b = cross(n, a);
            let centre = sub(p, scale(n, radius));
            let rings = (2.0 * reach / h).ceil() as i32;
            let around = (2.0 * PI * radius / h).ceil().max(8.0) as i32;
            for i in 0..=rings {
                for j in 0..around {
                    let t = -reach + (i as f32 + rng.gen_range(-0.5..0.5)) * h;
                    let th = (j as f32 + rng.gen_range(-0.5..0.5)) * 2.0 * PI / around as f32;
                    let nn = add(scale(n, th.cos()), scale(b, th.sin()));
                    let q = add(add(centre, scale(a, t)), scale(nn, radius));
                    // The extractor never looks further than `reach` from the contact.
                    if norm(sub(q, p)) <= reach {
                        truth.push((q, nn));
                    }
                }
            }
        }
        Shape::Sphere { radius } => {
            let centre = sub(p, scale(n, radius));
            let count = (4.0 * PI * radius * radius / (h * h)).ceil() as usize;
            let golden = PI * (3.0 - 5f32.sqrt());
            let twist = rng.gen_range(0.0..2.0 * PI);
            for i in 0..count {
                let z = 1.0 - 2.0 * (i as f32 + rng.gen_range(0.0..1.0)) / count as f32;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let th = golden * i as f32 + twist;
                let nn = add(
                    add(scale(n, z), scale(e1, r * th.cos())),
                    scale(e2, r * th.sin()),
                );
                let q = add(centre, scale(nn, radius));
                if norm(sub(q, p)) <= reach {
                    truth.push((q, nn));
                }
            }
        }
        _ => unreachable!("only narrow cylinders and small spheres go through the extractor"),
    }
    truth
}

/// Canonical layout of a mechanics pair.
struct Layout {
    separation: f32,
    /// Tilt of each base normal away from its jaw's squeeze direction, and its azimuth.
    tilt: [(f32, f32); 2],
    /// Both normals tilted together by the first tilt (antiparallel faces, oblique closing line).
    parallel: bool,
    facing: bool,
    same_plane: Option<f32>,
    unstable: [bool; 2],
}

fn layout(cfg: &SynthConfig, kinds: &[SampleKind], rng: &mut impl Rng) -> Layout {
    let m = cfg.mechanics();
    let mut tilt = || -> (f32, f32) {
        let a = if rng.gen::<f32>() < 0.4 {
            0.0
        } else {
            rng.gen_range(0f32..=24.0).to_radians()
        };
        (a, rng.gen_range(0.0..2.0 * PI))
    };
    let tilt = [tilt(), tilt()];
    let mut l = Layout {
        separation: rng.gen_range(m.d_min..=m.d_max),
        tilt,
        parallel: false,
        facing: false,
        same_plane: None,
        unstable: [false; 2],
    };
    for kind in kinds {
        match kind {
            SampleKind::SamePlane => l.same_plane = Some(rng.gen_range(0.0..=0.010)),
            SampleKind::LargeAngle => {
                let which = rng.gen_range(0..3);
                for (i, t) in l.tilt.iter_mut().enumerate() {
                    if which == i || which == 2 {
                        t.0 = rng.gen_range(15f32..=90.0).to_radians();
                    }
                }
            }
            SampleKind::Misaligned => {
                l.parallel = true;
                l.tilt[0].0 = rng.gen_range(12f32..=60.0).to_radians();
            }
            SampleKind::TooClose => l.separation = rng.gen_range(0.0005..=m.d_min),
            SampleKind::TooWide => l.separation = rng.gen_range(m.d_max + 0.005..=m.d_max + 0.060),
            SampleKind::Facing => l.facing = true,
            SampleKind::Curvature => {
                l.unstable = match rng.gen_range(0..3) {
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

fn required(kind: SampleKind) -> Violations {
    match kind {
        SampleKind::Positive | SampleKind::Multi => Violations::NONE,
        SampleKind::SamePlane | SampleKind::LargeAngle | SampleKind::Misaligned => {
            Violations::FRICTION
        }
        SampleKind::TooClose => Violations::TOO_CLOSE,
        SampleKind::TooWide => Violations::TOO_WIDE,
        SampleKind::Facing => Violations::FACING,
        SampleKind::Curvature => Violations::UNSTABLE,
    }
}

/// Draws a mechanics sample of `kind`, redrawing until its measured label matches the kind.
pub(super) fn make_pair(cfg: &SynthConfig, kind: SampleKind, rng: &mut impl Rng) -> Sample {
    let kinds: Vec<SampleKind> = if kind == SampleKind::Multi {
        multi_kinds(rng).to_vec()
    } else {
        vec![kind]
    };
    let want = Wanted {
        kind,
        need: kinds.iter().fold(Violations::NONE, |a, k| a | required(*k)),
    };
    let mut last = None;
    for _ in 0..400 {
        let Some(s) = draw(cfg, kind, &kinds, Some(want), rng) else {
            continue;
        };
        if want.accepts(s.truth.violations) {
            return s;
        }
        last = Some(s);
    }
    // Unreachable with the default ranges but for a few multi-kind combinations; kept total so a
    // strange user config cannot hang. The label stays what was measured: the last complete draw,
    // or (when sensed draws were all refused early) the next one.
    last.or_else(|| (0..400).find_map(|_| draw(cfg, kind, &kinds, None, rng)))
        .expect("at least one complete draw")
}

/// The two patches of a pair on separate surfaces (or across one cylinder or sphere), and the
/// layout's contacts.
fn free_pair(
    cfg: &SynthConfig,
    kinds: &[SampleKind],
    l: &Layout,
    rng: &mut impl Rng,
) -> Option<(Built, Built, [P3; 2])> {
    let shape1 = if l.unstable[0] {
        unstable_shape(rng)
    } else {
        household_shape(rng)
    };
    let mut separation = l.separation;
    // Both contacts on one object: a cylinder or sphere grasped across its diameter.
    let same_object = !l.unstable[1]
        && l.same_plane.is_none()
        && matches!(shape1, Shape::Cylinder { .. } | Shape::Sphere { .. })
        && rng.gen::<f32>() < 0.5;
    let shape2 = if l.unstable[1] {
        unstable_shape(rng)
    } else if same_object {
        if let Shape::Cylinder { radius, .. } | Shape::Sphere { radius } = shape1 {
            if !kinds
                .iter()
                .any(|k| matches!(k, SampleKind::TooClose | SampleKind::TooWide))
            {
                separation = 2.0 * radius;
            }
        }
        shape1
    } else {
        household_shape(rng)
    };
    let (p1, p2, b1, b2) = if let Some(offset) = l.same_plane {
        let phi = rng.gen_range(0.0..2.0 * PI);
        let n = [-1.0, 0.0, 0.0];
        let t = [0.0, separation * phi.cos(), separation * phi.sin()];
        ([0.0; 3], add(t, scale(n, offset)), n, n)
    } else {
        let b1 = tilted([-1.0, 0.0, 0.0], l.tilt[0]);
        let b2 = if l.parallel {
            scale(b1, -1.0)
        } else {
            tilted([1.0, 0.0, 0.0], l.tilt[1])
        };
        ([0.0; 3], [separation, 0.0, 0.0], b1, b2)
    };
    let (b1, b2) = if l.facing {
        (scale(b1, -1.0), scale(b2, -1.0))
    } else {
        (b1, b2)
    };
    Some((
        build_patch(cfg, shape1, p1, b1, rng)?,
        build_patch(cfg, shape2, p2, b2, rng)?,
        [p1, p2],
    ))
}

/// A thin wall's pair ([`sensed::wall_pair`]): contact 2 across the wall along `+x`, the faces
/// normal to the first tilted normal (antiparallel), `kind`'s separation or a wall's.
fn wall_built(
    cfg: &SynthConfig,
    effects: &SensorEffects,
    kind: SampleKind,
    l: &Layout,
    rng: &mut impl Rng,
) -> Option<(Built, Built, [P3; 2])> {
    let separation = if kind == SampleKind::TooClose {
        l.separation
    } else {
        log_uniform(
            rng,
            effects.wall_contact_distance.lo,
            effects.wall_contact_distance.hi,
        )
    };
    let b1 = tilted([-1.0, 0.0, 0.0], l.tilt[0]);
    let (p1, p2) = ([0.0; 3], [separation, 0.0, 0.0]);
    let [(pa, ta), (pb, tb)] = sensed::wall_pair(&cfg.spec, effects, (p1, p2), b1, rng)?;
    let built = |patch, truth, centre, normal| Built {
        look: Look::Made(patch),
        truth,
        centre,
        normal,
    };
    Some((
        built(pa, ta, p1, b1),
        built(pb, tb, p2, scale(b1, -1.0)),
        [p1, p2],
    ))
}

fn tilted(base: P3, (angle, azimuth): (f32, f32)) -> P3 {
    if angle == 0.0 {
        return base;
    }
    let axis = normalize(cross(base, [0.0, azimuth.cos(), azimuth.sin()]));
    let axis = if norm(axis).is_finite() && norm(axis) > 0.5 {
        axis
    } else {
        any_perpendicular(base)
    };
    rotate_about(base, axis, angle)
}

/// The label a draw is made for: a draw of `kind` must show no violation (positives) or at least
/// `need`.
#[derive(Clone, Copy)]
struct Wanted {
    kind: SampleKind,
    need: Violations,
}

impl Wanted {
    fn accepts(self, v: Violations) -> bool {
        if self.kind == SampleKind::Positive {
            v.is_empty()
        } else {
            !v.is_empty() && v.contains(self.need)
        }
    }
}

/// One draw of a `kind` sample; `want` (checked before sensed patches are cut) refuses a draw
/// early whose label is not the one drawn for.
fn draw(
    cfg: &SynthConfig,
    kind: SampleKind,
    kinds: &[SampleKind],
    want: Option<Wanted>,
    rng: &mut impl Rng,
) -> Option<Sample> {
    let l = layout(cfg, kinds, rng);
    // A thin wall, in sensed data only (the draw is skipped otherwise).
    let wall = cfg.sensor.filter(|e| {
        matches!(
            kind,
            SampleKind::Positive | SampleKind::Misaligned | SampleKind::TooClose
        ) && rng.gen::<f32>() < e.p_wall
    });
    let (a, b, [p1, p2]) = match wall {
        Some(effects) => wall_built(cfg, &effects, kind, &l, rng)?,
        None => free_pair(cfg, kinds, &l, rng)?,
    };
    if let (Some(want), Some(_)) = (want, cfg.sensor) {
        let (v, _) = cfg
            .mechanics()
            .evaluate([&a.truth, &b.truth], a.centre, b.centre);
        if !want.accepts(v) {
            return None;
        }
    }
    let effects = cfg.sensor.as_ref();
    let ((look_a, mut a), (look_b, mut b)) = (a.split(), b.split());
    let mut patches = [
        look_a.make(&cfg.spec, effects, rng)?,
        look_b.make(&cfg.spec, effects, rng)?,
    ];
    if let (None, Some(effects)) = (wall, effects) {
        if let Some(d) = effects.registration_shift(rng) {
            for q in &mut patches[1].points {
                (q[0], q[1], q[2]) = (q[0] + d[0], q[1] + d[1], q[2] + d[2]);
            }
        }
    }

    let q = if cfg.augment.rotate {
        random_rotation(rng)
    } else {
        UnitQuaternion::identity()
    };
    let mid = scale(add(p1, p2), 0.5);
    let m = *q.to_rotation_matrix().matrix();
    let rot = |v: P3| -> P3 {
        [
            m[(0, 0)] * v[0] + m[(0, 1)] * v[1] + m[(0, 2)] * v[2],
            m[(1, 0)] * v[0] + m[(1, 1)] * v[1] + m[(1, 2)] * v[2],
            m[(2, 0)] * v[0] + m[(2, 1)] * v[1] + m[(2, 2)] * v[2],
        ]
    };
    let place = |x: P3| add(rot(sub(x, mid)), mid);
    for (built, patch) in [&mut a, &mut b].into_iter().zip(&mut patches) {
        for p in &mut patch.points {
            let x = place([p[0], p[1], p[2]]);
            let n = rot([p[3], p[4], p[5]]);
            *p = [x[0], x[1], x[2], n[0], n[1], n[2]];
        }
        for t in &mut built.truth {
            *t = (place(t.0), rot(t.1));
        }
        built.centre = place(built.centre);
        built.normal = rot(built.normal);
    }
    let centroid = mean(patches.iter().flat_map(|p| p.xyz()));
    for (built, patch) in [&mut a, &mut b].into_iter().zip(&mut patches) {
        for p in &mut patch.points {
            p[0] -= centroid[0];
            p[1] -= centroid[1];
            p[2] -= centroid[2];
        }
        for t in &mut built.truth {
            t.0 = sub(t.0, centroid);
        }
        built.centre = sub(built.centre, centroid);
    }
    let (violations, _) = cfg
        .mechanics()
        .evaluate([&a.truth, &b.truth], a.centre, b.centre);
    let geometry = PairGeometry::measure(a.centre, a.normal, b.centre, b.normal);
    let [pa, pb] = patches;
    Some(Sample {
        truth: PairTruth {
            graspable: kind == SampleKind::Positive,
            kind,
            violations,
            centres: [a.centre, b.centre],
            normals: [normalize(a.normal), normalize(b.normal)],
            geometry,
        },
        pair: PatchPair { a: pa, b: pb },
    })
}

/// The true surface samples of a pair's patches, for tests: rebuilt from the emitted points
/// (meaningful for noise-free height-field patches, whose points are the true surface).
#[cfg(test)]
pub(super) fn surface_of(p: &Patch) -> Vec<(P3, P3)> {
    p.points
        .iter()
        .map(|q| ([q[0], q[1], q[2]], [q[3], q[4], q[5]]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::{ContactMechanics, GraspConstraints};
    use crate::synth::{Augmentations, Generator, Labels};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn plain() -> SynthConfig {
        SynthConfig {
            augment: Augmentations::none(),
            ..SynthConfig::with_labels(Labels::Mechanics)
        }
    }

    fn pair(shapes: [Shape; 2], normals: [P3; 2], separation: f32) -> [Built; 2] {
        let cfg = plain();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let a = build_patch(&cfg, shapes[0], [0.0; 3], normals[0], &mut rng).unwrap();
        let b = build_patch(
            &cfg,
            shapes[1],
            [separation, 0.0, 0.0],
            normals[1],
            &mut rng,
        )
        .unwrap();
        [a, b]
    }

    fn label(p: &[Built; 2]) -> Violations {
        let (v, g) = ContactMechanics::default().evaluate(
            [&p[0].truth, &p[1].truth],
            p[0].centre,
            p[1].centre,
        );
        eprintln!("{v:?} {g:?}");
        v
    }

    #[test]
    fn a_15_degree_pair_is_mechanics_positive_and_thesis_negative() {
        let t = 15f32.to_radians();
        let n2 = [t.cos(), t.sin(), 0.0];
        let p = pair([Shape::Plane, Shape::Plane], [[-1.0, 0.0, 0.0], n2], 0.05);
        assert_eq!(label(&p), Violations::NONE);
        let g = PairGeometry::measure(p[0].centre, p[0].normal, p[1].centre, p[1].normal);
        assert!((g.angle_deg - 15.0).abs() < 0.1, "{g:?}");
        assert!(GraspConstraints::default()
            .violations(&g)
            .contains(Violations::ANGLE));
        // Past the cone (atan 0.35 ≈ 19.3°) the same pair is negative.
        let t = 22f32.to_radians();
        let p = pair(
            [Shape::Plane, Shape::Plane],
            [[-1.0, 0.0, 0.0], [t.cos(), t.sin(), 0.0]],
            0.05,
        );
        assert!(label(&p).contains(Violations::FRICTION));
    }

    #[test]
    fn a_knife_edge_contact_is_negative() {
        let edge = Shape::Edge {
            s1: 1.0,
            s2: 1.0,
            apex: 0.0001,
            offset: 0.0,
            dir: 0.3,
        };
        let p = pair(
            [edge, Shape::Plane],
            [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            0.04,
        );
        assert!(label(&p).contains(Violations::UNSTABLE));
        // A box face with its edge 6 mm from the contact is a fine grasp.
        let face = Shape::Edge {
            s1: 0.0,
            s2: 80f32.to_radians().tan(),
            apex: 0.0002,
            offset: 0.006,
            dir: 1.0,
        };
        let p = pair(
            [face, Shape::Plane],
            [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            0.04,
        );
        assert_eq!(label(&p), Violations::NONE);
    }

    #[test]
    fn a_10_mm_cylinder_across_its_diameter_is_positive() {
        let cyl = Shape::Cylinder {
            radius: 0.010,
            axis: 0.7,
        };
        assert!(cyl.via_cloud());
        let p = pair([cyl, cyl], [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], 0.020);
        assert_eq!(label(&p), Violations::NONE);
        // A 3 mm crest is too tight to survive a 2 mm slip.
        let rod = Shape::Cylinder {
            radius: 0.040,
            axis: 0.0,
        };
        let ridge = Shape::Edge {
            s1: 1.5,
            s2: 1.5,
            apex: 0.003,
            offset: 0.0,
            dir: 0.0,
        };
        let p = pair([ridge, rod], [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], 0.05);
        assert!(label(&p).contains(Violations::UNSTABLE));
    }

    #[test]
    fn mechanics_samples_match_their_labels_and_are_balanced() {
        let gen = Generator::new(SynthConfig::with_labels(Labels::Mechanics), 7).unwrap();
        let t = std::time::Instant::now();
        let s = crate::synth::tests::assert_labelled_balanced_and_finite(&gen);
        eprintln!("200 mechanics pairs in {:.2} s", t.elapsed().as_secs_f64());
        let mut kinds = std::collections::HashMap::new();
        for x in &s {
            *kinds.entry(x.truth.kind.name()).or_insert(0) += 1;
        }
        eprintln!("{kinds:?}");
    }

    #[test]
    fn mechanics_positives_satisfy_the_cone_re_measured_from_points() {
        // Noise off: the emitted points of a height-field patch are the true surface, so the label
        // can be re-measured from the points (and normal channel) alone.
        let cfg = SynthConfig {
            augment: Augmentations {
                p_noise: 0.0,
                ..Augmentations::default()
            },
            ..SynthConfig::with_labels(Labels::Mechanics)
        };
        let spec = cfg.spec;
        let m = cfg.mechanics();
        let gen = Generator::new(cfg, 9).unwrap();
        let (mut n, mut within, mut total, mut worst) = (0, 0, 0, 0.0f32);
        for s in gen
            .samples(0, 300)
            .into_iter()
            .filter(|s| s.truth.graspable)
        {
            let (a, b) = (surface_of(&s.pair.a), surface_of(&s.pair.b));
            let (v, g) = m.evaluate([&a, &b], s.pair.a.centre(&spec), s.pair.b.centre(&spec));
            let w = g
                .squeeze_deg
                .iter()
                .chain(&g.line_deg)
                .fold(0.0f32, |x, &y| x.max(y));
            worst = worst.max(w);
            n += v.is_empty() as usize;
            within += (w <= m.cone_deg() + 1.0) as usize;
            total += 1;
        }
        eprintln!("{n}/{total} positives re-measured positive, {within} within the cone + 1°, worst {worst:.1}°");
        assert!(within as f32 >= 0.9 * total as f32);
    }
}
