//! The hidden faces an object shows edge-on, behind its occluding contour, and, on a table, its
//! sides below the contour ([`support_walls`]).
//!
//! Mirror symmetry completes the far side, but not the faces the camera sees edge-on: a box seen
//! square to its narrow face shows that face and the top, while the two wide faces, which a
//! parallel jaw closes on, are parallel to the view rays and return nothing; their mirror image
//! is nowhere. What the view says about them is the silhouette: along a contour pixel's ray the
//! sensor measured the object's edge, and just beside it looked past the object
//! ([`super::RangeImage::contour`]). Behind such an edge an edge-on face continues along the ray.
//!
//! Which contour points start an edge-on face: the edge's direction `e` is where the observed
//! face (normal `n`) meets the plane of rays through the contour, and under the symmetry
//! hypothesis the hidden face contains `e` and the mirror plane's normal `m` (the edge's mirror
//! image bounds it on the far side). That face, normal `e × m`, is edge-on when its normal is
//! within 15° of perpendicular to the ray (beyond the 75° incidence at which sensors stop
//! returning). A face seen from behind (a box seen at a corner) is not: its edge's ray leaves
//! the object, and the mirror image already holds that face. An edge along `m` spans no face.
//! Each such point is extended along its ray, in steps of the cloud's spacing, until the ray
//! crosses the mirror plane (the far half is its mirror image) or reaches the surface measured
//! beside the contour, less the visibility tolerance (a handle in front of a body does not grow
//! into the body). On a convex curved object (a bottle) the contour lies almost on the mirror
//! plane and the walls are short. Wall points carry the silhouette's outward direction, across
//! the ray, as their normal.
use super::symmetry::{MirrorPlane, Scene};
use super::visibility::Contour;
use crate::cloud::index::CloudIndex;
use crate::cloud::preprocess::signed_distance;
use crate::geometry::{add, cross, dot, norm, normalize, scale, sub, P3};
use rayon::prelude::*;

/// A contour needs the pixels beyond it this many pixel footprints farther than the contour
/// point (or without a return): a surface within the sensor's dropout angle (75° incidence)
/// changes range by at most 3.7 footprints per pixel.
pub const CONTOUR_JUMP_FOOTPRINTS: f32 = 10.0;
/// A hidden face counts as edge-on when the cosine of its normal to the ray is at most this:
/// cos 75°, the incidence beyond which depth sensors return nothing.
const EDGE_ON_COS: f32 = 0.26;
/// Longest wall (m) from one contour point: the widest gripper opening is 8–9 cm.
const MAX_WALL: f32 = 0.15;
/// The return beyond a contour is the table when it lies within this many visibility
/// tolerances of the support plane (it is measured on a ray one to three pixels away).
const SUPPORT_BEYOND_TOL: f32 = 2.0;
/// A contour whose outward direction is within 17° of the support normal (a top edge seen from
/// table height) has no side below it: `|outward made level|` must reach sin 17°.
const LEVEL_OUTWARD: f32 = 0.3;

/// The occluding contour at the observed point `p`, with the jump of
/// [`CONTOUR_JUMP_FOOTPRINTS`] pixel footprints (at least twice the visibility tolerance).
fn contour_at(scene: &Scene, p: P3) -> Option<Contour> {
    let footprint = scene.image.pixel_angle() * norm(sub(p, scene.image.viewpoint));
    let jump = (CONTOUR_JUMP_FOOTPRINTS * footprint).max(2.0 * scene.tol);
    scene.image.contour(p, jump)
}

/// The walls behind the edge-on contour points of `points` (one object's observed surface,
/// outward `normals`), stepped at `spacing` (m) up to `plane`, and their mirror images: points
/// and normals, before the view check and dedupe of [`super::keep_consistent`].
pub fn contour_walls(
    points: &[P3],
    normals: &[P3],
    plane: &MirrorPlane,
    scene: &Scene,
    spacing: f32,
) -> Vec<(P3, P3)> {
    let eye = scene.image.viewpoint;
    let camera_side = plane.distance(eye);
    points
        .par_iter()
        .zip(normals)
        .flat_map_iter(|(&p, &n)| {
            let r0 = norm(sub(p, eye));
            let wall = contour_at(scene, p).and_then(|c| {
                let ray = normalize(sub(p, eye));
                let across = cross(ray, c.outward);
                let facing = dot(ray, n);
                if facing.abs() < 1e-3 {
                    return None;
                }
                let edge = normalize(sub(across, scale(ray, dot(across, n) / facing)));
                let face = cross(edge, plane.normal);
                if norm(face) < 0.3 || dot(ray, normalize(face)).abs() > EDGE_ON_COS {
                    return None;
                }
                let side = plane.distance(p);
                let towards = dot(plane.normal, ray);
                // Distance along the ray to the plane, when `p` is on the camera's side of it.
                let to_plane = if side * camera_side > 0.0 && side * towards < 0.0 {
                    -side / towards
                } else {
                    0.0
                };
                let end = to_plane.min(c.behind - r0 - scene.tol).min(MAX_WALL);
                let steps = (end / spacing).max(0.0) as usize;
                Some((1..=steps).flat_map(move |k| {
                    let q = add(p, scale(ray, k as f32 * spacing));
                    [
                        (q, c.outward),
                        (plane.reflect(q), plane.reflect_dir(c.outward)),
                    ]
                }))
            });
            wall.into_iter().flatten()
        })
        .collect()
}

/// The faces below an object's contour, down to a credible `support` (`[a, b, c, d]`, unit
/// normal toward the camera side). An object rests on its support, so where the sensor looked
/// past the object's edge onto the table, the object's side continues under that edge down to
/// the table: a box's sides, a cylinder lying on the table below its equator. Mirror symmetry
/// cannot give these when the view looks down on a lying object (its top mirrors onto itself
/// about every upright plane). A side ends where it meets the `observed` surface (within `near`
/// m) after leaving its edge: a ledge continues down to the face below it. It overfills an
/// undercut (the space under a handle) where the sensor did not look;
/// [`super::keep_consistent`] drops what it saw to be empty. Stepped at `spacing` (m) along the
/// support normal; the normal is the silhouette's outward direction made level.
pub fn support_walls(
    points: &[P3],
    support: [f32; 4],
    observed: &CloudIndex,
    scene: &Scene,
    spacing: f32,
    near: f32,
) -> Vec<(P3, P3)> {
    let eye = scene.image.viewpoint;
    let up = [support[0], support[1], support[2]];
    let height = |p: P3| signed_distance(support, p);
    points
        .par_iter()
        .flat_map_iter(|&p| {
            let mut wall = Vec::new();
            let Some(c) = contour_at(scene, p) else {
                return wall;
            };
            // The sensor's return beyond the edge must be the table itself.
            let ray = normalize(sub(p, eye));
            let beyond = add(eye, scale(ray, c.behind));
            let level = sub(c.outward, scale(up, dot(c.outward, up)));
            if !c.behind.is_finite()
                || height(beyond).abs() > SUPPORT_BEYOND_TOL * scene.tol
                || norm(level) < LEVEL_OUTWARD
            {
                return wall;
            }
            let outward = normalize(level);
            let steps = (height(p).min(MAX_WALL) / spacing) as usize;
            // Down from the edge, out of its own neighbourhood, until the observed surface.
            let mut left_the_edge = false;
            for k in 1..steps {
                let q = sub(p, scale(up, k as f32 * spacing));
                let meets = observed.any_within(&q, near);
                if left_the_edge && meets {
                    break;
                }
                left_the_edge |= !meets;
                wall.push((q, outward));
            }
            wall
        })
        .collect()
}
