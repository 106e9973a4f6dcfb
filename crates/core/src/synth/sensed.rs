//! Patches as a depth sensor sees them (`SynthConfig::sensor`, `train --sensor`): what detection
//! meets on real clouds and the height-field patches never show the network.
//!
//! A sensed patch is made the way detection makes one: the true surface around the contact is
//! sampled as a cloud, seen by a simulated depth camera, and cut by the detector's own
//! [`PatchExtractor`] at detection's coverage limit ([`MIN_COVERAGE`]). The labels stay measured
//! on the true surface. Effects, each from sensor physics or the fused-cloud pipeline:
//! * **Depth noise, dropout, quantisation** — the model `render` uses for the evaluation's camera:
//!   σ(z) = 0.5 mm + 1.5 mm/m²·z² along the ray, no return beyond 75° incidence, 0.5 mm depth
//!   steps; the camera 0.3–0.8 m away (a tabletop or wrist camera), within 60° of the normal.
//! * **Spacing** — the larger of the pixel footprint at that range (640 × 480, f = 615 px) and
//!   detection's 1 mm voxel grid.
//! * **Unobserved borders** — a straight border 0–8 mm from the contact beyond which the cloud has
//!   nothing (a silhouette, an occlusion, a dropout hole): removed from the points, not from the
//!   truth, since the surface goes on where the sensor did not look.
//! * **Registration** — a two-view fused cloud puts the second patch's points up to 2 mm off.
//! * **Thin walls** — a mug's rim, a bowl, a box flap: two parallel faces 1–12 mm apart ending in a
//!   rounded rim 0–8 mm beyond the first contact. One cloud holds both faces (each seen by its own
//!   camera) and the rim's cap; both patches are cut from it, as from a fused cloud, and the labels
//!   are measured on the faces and the cap.
use super::augment::Range;
use super::kinds::random_rotation;
use crate::cloud::index::CloudIndex;
use crate::cloud::PointCloud;
use crate::detect::extract::MIN_COVERAGE;
use crate::detect::{ExtractMode, PatchExtractor};
use crate::geometry::{add, any_perpendicular, cross, dot, norm, normalize, scale, sub, P3};
use crate::patch::{Patch, PatchSpec};
use crate::{CoreError, Result};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// Focal length (px) of the evaluation's 640 × 480 depth camera: sets the pixel footprint.
const FOCAL_PX: f32 = 615.0;
/// Detection's default voxel grid (m): no fused cloud is denser.
const VOXEL: f32 = 0.001;

/// The sensor and scene effects of sensed training patches. Lengths in metres, angles in degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorEffects {
    /// Share of the patches made through the sensor (the rest stay the exact height fields that
    /// mesh-sampled clouds resemble; narrow cylinders and spheres are always sensed).
    pub fraction: f32,
    /// Camera distance.
    pub depth: Range,
    /// Largest angle between the camera's ray to the contact and the contact's normal.
    pub view_tilt_deg: f32,
    /// Constant depth noise σ and its growth per m² of depth.
    pub sigma: f32,
    pub sigma_quadratic: f32,
    /// No return where the surface is seen more obliquely than this.
    pub grazing_dropout_deg: f32,
    /// Depth step.
    pub quantisation: f32,
    /// Share of sensed patches with an unobserved border, and its distance from the contact.
    pub p_border: f32,
    pub border_offset: Range,
    /// Share of pairs whose second patch is shifted as by a two-view registration error, and the
    /// largest shift.
    pub p_registration: f32,
    pub registration: f32,
    /// Share of the positive, misaligned and too-close pairs drawn as a thin wall, the distance
    /// between its contacts (log-uniform) and how far beyond the first contact its rim ends.
    pub p_wall: f32,
    pub wall_contact_distance: Range,
    pub rim_offset: Range,
}

impl Default for SensorEffects {
    fn default() -> Self {
        Self {
            fraction: 0.5,
            depth: Range::new(0.3, 0.8),
            view_tilt_deg: 60.0,
            sigma: 0.0005,
            sigma_quadratic: 0.0015,
            grazing_dropout_deg: 75.0,
            quantisation: 0.0005,
            p_border: 0.4,
            border_offset: Range::new(0.0, 0.008),
            p_registration: 0.5,
            registration: 0.002,
            p_wall: 0.15,
            wall_contact_distance: Range::new(0.001, 0.012),
            rim_offset: Range::new(0.0, 0.008),
        }
    }
}

/// One simulated depth camera looking at a contact.
pub(super) struct Camera {
    eye: P3,
    sigma: f32,
    /// Distance between neighbouring samples of what it sees.
    pub spacing: f32,
}

impl SensorEffects {
    pub fn validate(&self) -> Result<()> {
        let probs = [
            self.fraction,
            self.p_border,
            self.p_registration,
            self.p_wall,
        ];
        let lengths = [
            self.sigma,
            self.sigma_quadratic,
            self.quantisation,
            self.registration,
        ];
        let ranges = [
            self.depth,
            self.border_offset,
            self.wall_contact_distance,
            self.rim_offset,
        ];
        if probs.iter().any(|p| !(0.0..=1.0).contains(p))
            || lengths.iter().any(|l| !(l.is_finite() && *l >= 0.0))
            || ranges
                .iter()
                .any(|r| !(r.lo.is_finite() && r.hi.is_finite() && r.lo >= 0.0 && r.lo <= r.hi))
            || self.depth.lo <= 0.0
            || self.wall_contact_distance.lo <= 0.0
            || !(0.0..90.0).contains(&self.view_tilt_deg)
            || !(0.0..=90.0).contains(&self.grazing_dropout_deg)
        {
            return Err(CoreError::Config(
                "sensor: shares in [0, 1], lengths ≥ 0, ranges with 0 ≤ lo ≤ hi (depth and wall distance > 0), view tilt < 90°, dropout ≤ 90°"
                    .into(),
            ));
        }
        Ok(())
    }

    /// A camera 0.3–0.8 m out along a direction within `view_tilt_deg` of the normal `n`.
    pub(super) fn camera(&self, p: P3, n: P3, rng: &mut impl Rng) -> Camera {
        let e1 = any_perpendicular(n);
        let e2 = cross(n, e1);
        let tilt = rng.gen_range(0.0..=self.view_tilt_deg).to_radians();
        let az = rng.gen_range(0.0..2.0 * PI);
        let dir = add(
            scale(n, tilt.cos()),
            scale(add(scale(e1, az.cos()), scale(e2, az.sin())), tilt.sin()),
        );
        let z = self.depth.sample(rng);
        Camera {
            eye: add(p, scale(dir, z)),
            sigma: self.sigma + self.sigma_quadratic * z * z,
            spacing: (z / FOCAL_PX).max(VOXEL),
        }
    }

    /// What `camera` returns of the true `surface` (points with outward normals): nothing where it
    /// is seen beyond the dropout incidence, elsewhere the point moved along its ray by σ(z) noise
    /// and rounded to the depth step. `None` when the first point (the contact) gives no return.
    pub(super) fn observe(
        &self,
        camera: &Camera,
        surface: &[(P3, P3)],
        rng: &mut impl Rng,
    ) -> Option<Vec<(P3, P3)>> {
        let cos_max = self.grazing_dropout_deg.to_radians().cos();
        let noise = Normal::new(0.0f32, camera.sigma).expect("σ ≥ 0");
        let mut seen = Vec::with_capacity(surface.len());
        for (i, &(q, n)) in surface.iter().enumerate() {
            let ray = sub(q, camera.eye);
            let range = norm(ray);
            let dir = scale(ray, 1.0 / range);
            if -dot(dir, n) < cos_max {
                if i == 0 {
                    return None;
                }
                continue;
            }
            let mut r = range + noise.sample(rng);
            if self.quantisation > 0.0 {
                r = (r / self.quantisation).round() * self.quantisation;
            }
            seen.push((add(camera.eye, scale(dir, r)), n));
        }
        Some(seen)
    }

    /// A shift of the second patch as by a two-view registration error, or none.
    pub(super) fn registration_shift(&self, rng: &mut impl Rng) -> Option<P3> {
        (rng.gen::<f32>() < self.p_registration).then(|| {
            let q = random_rotation(rng);
            let d: P3 = (q * nalgebra::Vector3::new(1.0, 0.0, 0.0)).into();
            scale(d, rng.gen_range(0.0..=self.registration))
        })
    }

    /// Keeps only the points of `surface` (its first, the contact `p`, always) on this side of an
    /// unobserved border drawn in the plane `(e1, e2)`, for a share `p_border` of patches.
    pub(super) fn border(
        &self,
        surface: Vec<(P3, P3)>,
        p: P3,
        (e1, e2): (P3, P3),
        rng: &mut impl Rng,
    ) -> Vec<(P3, P3)> {
        if rng.gen::<f32>() >= self.p_border {
            return surface;
        }
        let phi = rng.gen_range(0.0..2.0 * PI);
        let dir = add(scale(e1, phi.cos()), scale(e2, phi.sin()));
        let offset = self.border_offset.sample(rng);
        surface
            .into_iter()
            .enumerate()
            .filter(|(i, (q, _))| *i == 0 || dot(sub(*q, p), dir) <= offset)
            .map(|(_, s)| s)
            .collect()
    }
}

/// The height field `z = height(u, v)` over the plane `(e1, e2)` through `p` (normal `n`), sampled
/// within `reach` of `p` at jittered spacing `h`, with outward normals; the first sample is the
/// contact `p` itself.
pub(super) fn height_samples(
    height: &dyn Fn(f32, f32) -> f32,
    p: P3,
    (e1, e2, n): (P3, P3, P3),
    reach: f32,
    h: f32,
    rng: &mut impl Rng,
) -> Vec<(P3, P3)> {
    let at = |u: f32, v: f32| -> (P3, P3) {
        const EPS: f32 = 1e-4;
        let z = height(u, v);
        let du = (height(u + EPS, v) - height(u - EPS, v)) / (2.0 * EPS);
        let dv = (height(u, v + EPS) - height(u, v - EPS)) / (2.0 * EPS);
        let q = add(add(p, add(scale(e1, u), scale(e2, v))), scale(n, z));
        let normal = normalize(sub(n, add(scale(e1, du), scale(e2, dv))));
        (q, normal)
    };
    let z0 = height(0.0, 0.0);
    let first = at(0.0, 0.0);
    let mut out = vec![(sub(first.0, scale(n, z0)), first.1)];
    let steps = (reach / h).ceil() as i32;
    for i in -steps..=steps {
        for j in -steps..=steps {
            let u = (i as f32 + rng.gen_range(-0.5..0.5)) * h;
            let v = (j as f32 + rng.gen_range(-0.5..0.5)) * h;
            let (q, normal) = at(u, v);
            let q = sub(q, scale(n, z0));
            if norm(sub(q, p)) <= reach {
                out.push((q, normal));
            }
        }
    }
    out
}

/// A cloud of `points` with their normals.
pub(super) fn cloud_of(points: &[(P3, P3)]) -> PointCloud {
    PointCloud {
        points: points.iter().map(|s| s.0).collect(),
        normals: Some(points.iter().map(|s| s.1).collect()),
        viewpoints: vec![],
    }
}

/// The patch the detector cuts at `cloud[centre]` (outward normal `n`), refused below
/// `min_coverage`.
pub(super) fn extract(
    spec: &PatchSpec,
    cloud: &PointCloud,
    centre: usize,
    n: P3,
    min_coverage: f32,
) -> Option<Patch> {
    let index = CloudIndex::new(&cloud.points);
    let extractor = PatchExtractor {
        min_coverage,
        ..PatchExtractor::new(*spec, ExtractMode::Extent)
    };
    extractor.extract_oriented(cloud, &index, centre, n)
}

/// The observed points of one sensed patch, cut: `None` when the contact gives no return or the
/// patch is too little covered.
pub(super) fn sensed_patch(
    spec: &PatchSpec,
    effects: &SensorEffects,
    camera: &Camera,
    seen_surface: &[(P3, P3)],
    n: P3,
    rng: &mut impl Rng,
) -> Option<Patch> {
    let seen = effects.observe(camera, seen_surface, rng)?;
    extract(spec, &cloud_of(&seen), 0, n, MIN_COVERAGE)
}

/// A patch and the true surface (points, outward normals) it was cut from.
pub(super) type CutPatch = (Patch, Vec<(P3, P3)>);

/// A thin wall: faces through `p1` (outward `b1`) and `p2` (outward `−b1`) ending at a rounded rim.
/// Returns each patch with its true surface (its face and the rim's cap), or `None` when the draw
/// puts the second contact past the rim or a patch cannot be cut.
pub(super) fn wall_pair(
    spec: &PatchSpec,
    effects: &SensorEffects,
    (p1, p2): (P3, P3),
    b1: P3,
    rng: &mut impl Rng,
) -> Option<[CutPatch; 2]> {
    let b2 = scale(b1, -1.0);
    let thickness = dot(sub(p2, p1), b2);
    if thickness <= 0.0 {
        return None;
    }
    let e1 = any_perpendicular(b1);
    let e2 = cross(b1, e1);
    let phi = rng.gen_range(0.0..2.0 * PI);
    // `r` points from the wall towards its rim, `along` runs along the rim.
    let r = add(scale(e1, phi.cos()), scale(e2, phi.sin()));
    let along = cross(b1, r);
    let rim = effects.rim_offset.sample(rng);
    if dot(sub(p2, p1), r) > rim {
        return None;
    }
    let cameras = [effects.camera(p1, b1, rng), effects.camera(p2, b2, rng)];
    let h = cameras[0].spacing.max(cameras[1].spacing);
    let reach = 1.5 * spec.side / 2.0 + h;
    let flat = |_: f32, _: f32| 0.0;
    let face = |c: P3, n: P3, rng: &mut _| -> Vec<(P3, P3)> {
        height_samples(&flat, c, (r, along, n), reach, h, rng)
            .into_iter()
            .enumerate()
            .filter(|(i, (q, _))| *i == 0 || dot(sub(*q, p1), r) <= rim)
            .map(|(_, s)| s)
            .collect()
    };
    let faces = [face(p1, b1, rng), face(p2, b2, rng)];
    // The cap: a half cylinder of diameter `thickness` joining the faces beyond the rim line.
    let radius = thickness / 2.0;
    let axis = add(add(p1, scale(r, rim)), scale(b2, radius));
    let half_length = reach + norm(sub(p2, p1));
    let arcs = ((PI * radius / h).ceil() as usize).max(2);
    let mut caps: [Vec<(P3, P3)>; 2] = [Vec::new(), Vec::new()];
    let mut w = -half_length;
    while w <= half_length {
        for k in 0..=arcs {
            let t =
                PI * (k as f32 + rng.gen_range(-0.5..0.5)).clamp(0.0, arcs as f32) / arcs as f32;
            let n = add(scale(b1, t.cos()), scale(r, t.sin()));
            let q = add(
                add(axis, scale(along, w + rng.gen_range(-0.5..0.5) * h)),
                scale(n, radius),
            );
            if norm(sub(q, p1)).min(norm(sub(q, p2))) <= reach {
                // Each camera sees the half of the cap that faces its side of the wall.
                caps[usize::from(t > PI / 2.0)].push((q, n));
            }
        }
        w += h;
    }
    let shift = effects.registration_shift(rng);
    let mut cloud_points: Vec<(P3, P3)> = Vec::new();
    let mut starts = [0usize; 2];
    for (side, (camera, face)) in cameras.iter().zip(&faces).enumerate() {
        let surface: Vec<(P3, P3)> = face.iter().chain(&caps[side]).copied().collect();
        let mut seen = effects.observe(camera, &surface, rng)?;
        if side == 1 {
            if let Some(d) = shift {
                seen.iter_mut().for_each(|s| s.0 = add(s.0, d));
            }
        }
        starts[side] = cloud_points.len();
        cloud_points.extend(seen);
    }
    let cloud = cloud_of(&cloud_points);
    let cap: Vec<(P3, P3)> = caps.concat();
    let a = extract(spec, &cloud, starts[0], b1, MIN_COVERAGE)?;
    let b = extract(spec, &cloud, starts[1], b2, MIN_COVERAGE)?;
    let truth = |face: &[(P3, P3)]| face.iter().chain(&cap).copied().collect::<Vec<_>>();
    Some([(a, truth(&faces[0])), (b, truth(&faces[1]))])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{ContactMechanics, Generator, SynthConfig};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn sensed_samples_match_their_labels_and_are_balanced() {
        let gen = Generator::new(SynthConfig::sensed(), 7).unwrap();
        let s = crate::synth::tests::assert_labelled_balanced_and_finite(&gen);
        // Sensor effects change what the network sees, not the plain mechanics stream.
        let plain =
            Generator::new(SynthConfig::with_labels(crate::synth::Labels::Mechanics), 7).unwrap();
        assert_ne!(plain.sample(0).pair, s[0].pair);
    }

    fn camera_at(eye: P3, effects: &SensorEffects) -> Camera {
        let z = norm(eye);
        Camera {
            eye,
            sigma: effects.sigma + effects.sigma_quadratic * z * z,
            spacing: VOXEL,
        }
    }

    #[test]
    fn the_camera_loses_grazing_points_and_its_noise_grows_with_depth() {
        let effects = SensorEffects {
            quantisation: 0.0,
            ..Default::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        // Seen head-on, at 70° and at 80° incidence (the limit is 75°).
        let n = |deg: f32| -> P3 {
            let a = deg.to_radians();
            [a.sin(), 0.0, a.cos()]
        };
        let surface = [([0.0; 3], n(0.0)), ([0.0; 3], n(70.0)), ([0.0; 3], n(80.0))];
        let near = camera_at([0.0, 0.0, 0.3], &effects);
        assert_eq!(effects.observe(&near, &surface, &mut rng).unwrap().len(), 2);
        // The contact itself unseen: no patch.
        assert!(effects.observe(&near, &surface[2..], &mut rng).is_none());
        let spread = |z: f32, rng: &mut ChaCha8Rng| -> f32 {
            let cam = camera_at([0.0, 0.0, z], &effects);
            let pts = vec![([0.0; 3], n(0.0)); 4000];
            let seen = effects.observe(&cam, &pts, rng).unwrap();
            (seen.iter().map(|s| s.0[2] * s.0[2]).sum::<f32>() / seen.len() as f32).sqrt()
        };
        let (s3, s8) = (spread(0.3, &mut rng), spread(0.8, &mut rng));
        // σ(z) = 0.5 mm + 1.5 mm/m²·z²: 0.635 mm at 0.3 m, 1.46 mm at 0.8 m.
        assert!((s3 - 0.000635).abs() < 0.00005, "{s3}");
        assert!((s8 - 0.00146).abs() < 0.0001, "{s8}");
    }

    #[test]
    fn a_3_mm_wall_pinched_below_its_rim_is_graspable_and_cut_from_one_cloud() {
        let effects = SensorEffects {
            rim_offset: Range::new(0.006, 0.006),
            p_registration: 0.0,
            ..Default::default()
        };
        let spec = PatchSpec::default();
        let (p1, p2, b1) = ([0.0; 3], [0.003, 0.0, 0.0], [-1.0, 0.0, 0.0]);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let [(a, ta), (b, tb)] = (0..20)
            .find_map(|_| wall_pair(&spec, &effects, (p1, p2), b1, &mut rng))
            .expect("a wall pair");
        let (v, g) = ContactMechanics::default().evaluate([&ta, &tb], p1, p2);
        assert!(v.is_empty(), "{v:?} {g:?}");
        assert!((g.width - 0.003).abs() < 1e-4, "{g:?}");
        // Each patch is its own face's: the other face, 3 mm behind, is left out.
        for (patch, c, n) in [(&a, p1, b1), (&b, p2, scale(b1, -1.0))] {
            let mean_depth = patch
                .points
                .iter()
                .map(|q| dot(sub([q[0], q[1], q[2]], c), n))
                .sum::<f32>()
                / patch.points.len() as f32;
            assert!(mean_depth.abs() < 0.001, "{mean_depth}");
        }
        // The truth holds the rim's cap (normals across the wall's faces) beside each face.
        assert!(ta.len() > 100 && tb.len() > 100);
        for t in [&ta, &tb] {
            assert!(t.iter().any(|(_, n)| dot(*n, b1).abs() < 0.3));
        }
    }
}
