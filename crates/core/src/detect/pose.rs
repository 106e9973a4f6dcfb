//! From a contact pair to a gripper pose: centre, closing axis, jaw opening and an approach
//! direction chosen about the closing axis so that the gripper's boxes hold no cloud points,
//! sensor side first.
//!
//! Grasp frame (graspnetAPI convention): x = approach (towards the object), y = closing axis
//! (contact 1 → contact 2), z = x × y; origin midway between the jaws.
//!
//! The fingers are placed from the cloud, not from the two contacts (as GPD does): for each
//! approach, the points in the *closing region* — the slab the finger pads sweep when closing
//! (the pads' extent along the approach and the binormal) — that sit between the pads or in the way
//! of a finger ([`place_fingers`]) widen the opening until both fingers are clear of them. The
//! opening is then the object's extent under the pads (the first points the pads meet are its two
//! ends), the grasp centre moves along the closing axis to its middle, and only the finger volumes
//! outside that extent and the palm are checked for collision. A grasp needing more than the
//! gripper's maximum opening is refused.
use super::gripper::Gripper;
use crate::cloud::index::CloudIndex;
use crate::geometry::{add, any_perpendicular, cross, dot, norm, normalize, scale, sub, P3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use serde::Serialize;

/// How far the fingertips reach past the contact line along the approach (m).
pub const TIP_BEYOND_CONTACTS: f32 = 0.010;
/// Free space kept between a finger's inner face and the outermost cloud point under its pad (m):
/// the true surface lies within ~2σ of a measured point (depth noise σ ≈ 0.9 mm at 0.5 m for a
/// D415-class sensor: 1.8 mm) and 1 mm voxel down-sampling moves points by up to half a voxel
/// diagonal (0.9 mm): 2.7 mm, rounded to 3 mm. (The value the collision model already used; the
/// evaluation's mesh collision check shares [`gripper_boxes`].)
pub const CLEARANCE: f32 = 0.003;
/// A pose whose boxes hold more cloud points than this collides (isolated noise is tolerated).
pub const MAX_POINTS_IN_GRIPPER: usize = 3;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspPose {
    pub position: P3,
    /// Columns: approach, closing axis, their cross product. Row-major in JSON.
    pub rotation: [[f32; 3]; 3],
    /// `[x, y, z, w]`.
    pub quaternion: [f32; 4],
    /// The object's extent along the closing axis under the pads (m), at least the distance
    /// between the contacts: the opening to close from (the finger faces sit [`CLEARANCE`]
    /// outside it, see [`gripper_boxes`]).
    pub width: f32,
    pub approach: P3,
}

/// Boxes of the gripper in the grasp frame: `(min, max)` corners.
pub fn gripper_boxes(g: &Gripper, width: f32) -> [(P3, P3); 3] {
    let tip = TIP_BEYOND_CONTACTS;
    let back = tip - g.finger_depth_m;
    let inner = width / 2.0 + CLEARANCE;
    let outer = inner + g.finger_thickness_m;
    let hz = g.finger_width_m / 2.0;
    [
        ([back, inner, -hz], [tip, outer, hz]),
        ([back, -outer, -hz], [tip, -inner, hz]),
        (
            [back - g.palm_depth_m, -g.palm_width_m / 2.0, -hz],
            [back, g.palm_width_m / 2.0, hz],
        ),
    ]
}

fn inside(p: P3, b: &(P3, P3)) -> bool {
    (0..3).all(|k| p[k] >= b.0[k] && p[k] <= b.1[k])
}

/// Where the jaws go for contacts at `±span/2` on the closing axis, given the nearby cloud points
/// in the grasp frame centred between the contacts (`local`: approach, closing, binormal):
/// `(shift, width)` — the jaws' centre along the closing axis and their opening — or `None` when
/// the opening would exceed the maximum or a finger or the palm holds points.
///
/// The closing region is the slab of the finger pads (`x ∈ [tip − finger depth, tip]`,
/// `|z| ≤ finger width / 2`). Starting from the contacts' extent `[−span/2, span/2]`, any slab
/// point closer than `CLEARANCE + finger thickness` outside the current extent would sit in the
/// clearance gap or in the finger, so the extent grows to include it, until the gap beside each
/// end is free (a finger can slot there) or the width passes the maximum opening. Slab points
/// farther out are beyond the fingers' outer faces and do not matter. With the extent fixed, the
/// boxes at the new centre and width hold no slab point by construction; what remains is checked
/// as before: the palm, and points outside the slab.
///
/// `wide[0]` / `wide[1]`: the contact at `−span/2` / `+span/2` is hypothesised, not measured
/// (the hidden side of a single view). Where the true surface lies there is not known — a mirror
/// image can sit inside the real object — so that finger starts as far out as the gripper opens
/// (the whole spare opening goes to the hypothesised side); it closes onto whatever is there. When
/// the wide finger would hold points, the jaws are placed on the hypothesis as for a measured
/// contact.
pub fn place_fingers(local: &[P3], g: &Gripper, span: f32, wide: [bool; 2]) -> Option<(f32, f32)> {
    let tip = TIP_BEYOND_CONTACTS;
    let back = tip - g.finger_depth_m;
    let hz = g.finger_width_m / 2.0;
    let reach = CLEARANCE + g.finger_thickness_m;
    let (mut lo, mut hi) = (-span / 2.0, span / 2.0);
    // Only the slab points outside the contacts' extent can move a jaw, and only those the walk
    // can reach before the opening passes the maximum (beyond `lo + max + reach` a jaw would
    // already be refused): sorting just these gives the walk below the same steps as sorting the
    // whole slab, at a fraction of the cost (most slab points lie between the contacts).
    let in_slab = |p: &&P3| p[0] >= back && p[0] <= tip && p[2].abs() <= hz;
    let mut above: Vec<f32> = local
        .iter()
        .filter(in_slab)
        .map(|p| p[1])
        .filter(|&y| y > hi && y <= lo + g.max_opening_m + reach)
        .collect();
    above.sort_unstable_by(f32::total_cmp);
    // Upwards from the +side contact, downwards from the −side one.
    for &y in &above {
        if y - hi > reach {
            break;
        }
        hi = y;
    }
    if hi - lo > g.max_opening_m {
        return None;
    }
    let mut below: Vec<f32> = local
        .iter()
        .filter(in_slab)
        .map(|p| p[1])
        .filter(|&y| y < lo && y >= hi - g.max_opening_m - reach)
        .collect();
    below.sort_unstable_by(|a, b| b.total_cmp(a));
    for &y in &below {
        if lo - y > reach {
            break;
        }
        lo = y;
    }
    if hi - lo > g.max_opening_m {
        return None;
    }
    let spare = g.max_opening_m - (hi - lo);
    let opened = match wide {
        [true, true] => Some((lo - spare / 2.0, hi + spare / 2.0)),
        [true, false] => Some((lo - spare, hi)),
        [false, true] => Some((lo, hi + spare)),
        [false, false] => None,
    };
    opened
        .and_then(|(lo, hi)| jaws_clear(local, g, lo, hi))
        .or_else(|| jaws_clear(local, g, lo, hi))
}

/// `(shift, width)` of jaws whose finger faces sit [`CLEARANCE`] outside `[lo, hi]` on the closing
/// axis, when the gripper's boxes there hold at most [`MAX_POINTS_IN_GRIPPER`] points.
fn jaws_clear(local: &[P3], g: &Gripper, lo: f32, hi: f32) -> Option<(f32, f32)> {
    let (shift, width) = ((lo + hi) / 2.0, hi - lo);
    let boxes = gripper_boxes(g, width);
    let hits = local
        .iter()
        .filter(|p| {
            let q = [p[0], p[1] - shift, p[2]];
            boxes.iter().any(|b| inside(q, b))
        })
        .take(MAX_POINTS_IN_GRIPPER + 1)
        .count();
    (hits <= MAX_POINTS_IN_GRIPPER).then_some((shift, width))
}

/// The best collision-free pose for contacts `c1`, `c2`, trying `steps` approach directions about
/// the closing axis, nearest to `preferred` (the direction from the sensor to the grasp) first;
/// the jaws at each are placed by [`place_fingers`].
pub fn grasp_pose(
    points: &[P3],
    index: &CloudIndex,
    c1: P3,
    c2: P3,
    preferred: P3,
    g: &Gripper,
    steps: usize,
) -> Option<GraspPose> {
    grasp_pose_with(
        points,
        index,
        c1,
        c2,
        preferred,
        g,
        steps,
        [false; 2],
        &|_| true,
    )
}

/// [`grasp_pose`], where a pose must also pass `accept` (further obstacles: a support plane, the
/// way in); a refused approach makes the search try the next one. `wide`: which of `c1`, `c2` is
/// hypothesised ([`place_fingers`]).
#[allow(clippy::too_many_arguments)]
pub fn grasp_pose_with(
    points: &[P3],
    index: &CloudIndex,
    c1: P3,
    c2: P3,
    preferred: P3,
    g: &Gripper,
    steps: usize,
    wide: [bool; 2],
    accept: &dyn Fn(&GraspPose) -> bool,
) -> Option<GraspPose> {
    let mid = scale(add(c1, c2), 0.5);
    let span = norm(sub(c2, c1));
    if span > g.max_opening_m {
        return None;
    }
    let y = normalize(sub(c2, c1));
    let (e1, e2) = approach_basis(y, preferred);
    // The farthest corner of any gripper box from `mid`, with the jaws opened to the maximum and
    // shifted as far as they can go: the extent holds both contacts, so no jaw face is more than
    // the maximum opening from `mid`.
    let side = g.max_opening_m + (CLEARANCE + g.finger_thickness_m).max(g.palm_width_m / 2.0);
    let back = g.finger_depth_m + g.palm_depth_m - TIP_BEYOND_CONTACTS;
    let reach = norm([back.max(TIP_BEYOND_CONTACTS), side, g.finger_width_m / 2.0]);
    // Each nearby point once in (e1, e2, y): an approach x = e1 cos a + e2 sin a then has
    // binormal x × y = e1 sin a − e2 cos a, so every angle's frame is two multiply-adds away.
    // Whatever the angle, the boxes lie within `radial` of the closing axis and `side` along it.
    let radial2 = back.max(TIP_BEYOND_CONTACTS).powi(2) + (g.finger_width_m / 2.0).powi(2);
    let near: Vec<P3> = index
        .within(&mid, reach)
        .into_iter()
        .map(|i| {
            let d = sub(points[i], mid);
            [dot(d, e1), dot(d, e2), dot(d, y)]
        })
        .filter(|p| p[0] * p[0] + p[1] * p[1] <= radial2 && p[2].abs() <= side)
        .collect();
    // Every gripper box lies within `hz` of the approach plane and between the palm's back and
    // the fingertips along the approach: only the points in that band can be in a box, so each
    // angle keeps just those (the same coordinates, so the same answers).
    let hz = g.finger_width_m / 2.0;
    let x_min = TIP_BEYOND_CONTACTS - g.finger_depth_m - g.palm_depth_m;
    let mut local = Vec::with_capacity(near.len());
    for a in approach_angles(steps) {
        let x = add(scale(e1, a.cos()), scale(e2, a.sin()));
        let axes = [x, y, cross(x, y)];
        let (c, s) = (a.cos(), a.sin());
        local.clear();
        local.extend(near.iter().filter_map(|p| {
            let q = [p[0] * c + p[1] * s, p[2], p[0] * s - p[1] * c];
            (q[2].abs() <= hz && q[0] >= x_min && q[0] <= TIP_BEYOND_CONTACTS).then_some(q)
        }));
        if let Some((shift, width)) = place_fingers(&local, g, span, wide) {
            let centre = add(mid, scale(y, shift));
            let m = Matrix3::from_columns(&axes.map(nalgebra::Vector3::from));
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
            let rotation = [
                [axes[0][0], axes[1][0], axes[2][0]],
                [axes[0][1], axes[1][1], axes[2][1]],
                [axes[0][2], axes[1][2], axes[2][2]],
            ];
            let pose = GraspPose {
                position: centre,
                rotation,
                quaternion: [q.i, q.j, q.k, q.w],
                width,
                approach: x,
            };
            if accept(&pose) {
                return Some(pose);
            }
        }
    }
    None
}

/// The approach at angle 0 (`preferred` made perpendicular to the closing axis `y`, any
/// perpendicular when they are parallel) and the one at 90°: approach `e1 cos a + e2 sin a`.
fn approach_basis(y: P3, preferred: P3) -> (P3, P3) {
    let e1 = sub(preferred, scale(y, dot(preferred, y)));
    let e1 = if norm(e1) < 1e-3 {
        any_perpendicular(y)
    } else {
        normalize(e1)
    };
    (e1, cross(y, e1))
}

/// `steps` angles about the closing axis, the one nearest the preferred approach first.
fn approach_angles(steps: usize) -> Vec<f32> {
    let mut angles: Vec<f32> = (0..steps)
        .map(|k| k as f32 / steps as f32 * std::f32::consts::TAU)
        .collect();
    angles.sort_by(|a, b| b.cos().total_cmp(&a.cos()));
    angles
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on the surface of an axis-aligned box.
    fn box_points(half: P3) -> Vec<P3> {
        let mut v = Vec::new();
        let n = 40;
        for a in 0..=n {
            for b in 0..=n {
                let (s, t) = (
                    a as f32 / n as f32 * 2.0 - 1.0,
                    b as f32 / n as f32 * 2.0 - 1.0,
                );
                for sign in [-1.0, 1.0] {
                    v.push([sign * half[0], s * half[1], t * half[2]]);
                    v.push([s * half[0], sign * half[1], t * half[2]]);
                    v.push([s * half[0], t * half[1], sign * half[2]]);
                }
            }
        }
        v
    }

    #[test]
    fn box_side_grasp_is_collision_free_and_orthonormal() {
        let pts = box_points([0.025, 0.05, 0.05]);
        let idx = CloudIndex::new(&pts);
        let g = Gripper::load("franka").unwrap();
        let p = grasp_pose(
            &pts,
            &idx,
            [-0.025, 0.0, 0.04],
            [0.025, 0.0, 0.04],
            [0.0, 0.0, -1.0],
            &g,
            16,
        )
        .unwrap();
        assert!((p.width - 0.05).abs() < 1e-6);
        // Approaching from the top (+z face, preferred direction −z) over the box's top edge region.
        assert!(p.approach[2] < -0.9, "{:?}", p.approach);
        let r = p.rotation;
        for c in 0..3 {
            let col = [r[0][c], r[1][c], r[2][c]];
            assert!((norm(col) - 1.0).abs() < 1e-5);
        }
        let qn = p.quaternion.iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((qn - 1.0).abs() < 1e-5);
    }

    #[test]
    fn a_grasp_inside_the_object_collides_everywhere() {
        let pts = box_points([0.05, 0.05, 0.05]);
        let idx = CloudIndex::new(&pts);
        let g = Gripper::load("franka").unwrap();
        // Contacts 40 mm apart in the middle of a 100 mm box: every approach hits a face.
        assert!(grasp_pose(
            &pts,
            &idx,
            [-0.02, 0.0, 0.0],
            [0.02, 0.0, 0.0],
            [0.0, 0.0, -1.0],
            &g,
            16
        )
        .is_none());
    }

    /// Points on a vertical cylinder (axis z, `z ∈ [-0.06, 0]`) of radius `r`, ~0.5 mm apart.
    fn cylinder_points(r: f32) -> Vec<P3> {
        let n = (std::f32::consts::TAU * r / 0.0005) as usize;
        let mut v = Vec::new();
        for a in 0..n {
            let th = a as f32 / n as f32 * std::f32::consts::TAU;
            for h in 0..=120 {
                v.push([r * th.cos(), r * th.sin(), -0.06 + h as f32 * 0.0005]);
            }
        }
        v
    }

    /// Approach from the top (−z), closing along world x: grasp axes (x = approach, y = closing, z).
    const TOP_DOWN: [P3; 3] = [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];

    fn to_local(p: P3, centre: P3, axes: [P3; 3]) -> P3 {
        let d = sub(p, centre);
        [dot(d, axes[0]), dot(d, axes[1]), dot(d, axes[2])]
    }

    fn frame(pts: &[P3], mid: P3) -> Vec<P3> {
        pts.iter().map(|&p| to_local(p, mid, TOP_DOWN)).collect()
    }

    fn no_point_in_gripper(pts: &[P3], centre: P3, g: &Gripper, width: f32) -> bool {
        let boxes = gripper_boxes(g, width);
        pts.iter().all(|&p| {
            !boxes
                .iter()
                .any(|b| inside(to_local(p, centre, TOP_DOWN), b))
        })
    }

    #[test]
    fn a_bump_under_the_pad_widens_the_opening_to_clear_it() {
        let g = Gripper::load("piper").unwrap();
        let r = 0.025;
        let mut pts = cylinder_points(r);
        // A 3.5 mm bump on the +x side, 5 mm off the closing line across the pad, 5 mm below
        // the contacts: inside the finger the contacts alone would place at 25 + 3 … 35 mm.
        for a in -4..=4 {
            for b in -4..=4 {
                pts.push([
                    r + 0.0035,
                    0.005 + a as f32 * 0.0005,
                    -0.01 + b as f32 * 0.0005,
                ]);
            }
        }
        let mid = [0.0, 0.0, -0.005];
        let span = 2.0 * r;
        // Jaws at the contacts (the old placement) would hold the bump.
        assert!(!no_point_in_gripper(&pts, mid, &g, span));
        let (shift, width) = place_fingers(&frame(&pts, mid), &g, span, [false; 2]).unwrap();
        let centre = add(mid, scale(TOP_DOWN[1], shift));
        assert!((width - (span + 0.0035)).abs() < 1e-4, "{width}");
        assert!((centre[0] - 0.00175).abs() < 1e-4, "{centre:?}");
        assert!(no_point_in_gripper(&pts, centre, &g, width));
        // Without the bump the opening is the cylinder's diameter.
        let plain = cylinder_points(r);
        let (s0, w0) = place_fingers(&frame(&plain, mid), &g, span, [false; 2]).unwrap();
        assert!((w0 - span).abs() < 1e-4 && s0.abs() < 1e-4, "{w0} {s0}");
    }

    #[test]
    fn points_that_push_past_the_maximum_opening_or_into_the_palm_collide() {
        let g = Gripper::load("piper").unwrap();
        let r = 0.035;
        let mid = [0.0, 0.0, -0.005];
        let span = 2.0 * r;
        let plain = cylinder_points(r);
        assert!(place_fingers(&frame(&plain, mid), &g, span, [false; 2]).is_some());
        // A wall of points 12 mm beyond the +x contact, inside the finger's volume: clearing it
        // needs 70 + 12 = 82 mm, more than the 80 mm maximum.
        let mut pts = plain.clone();
        for a in -8..=8 {
            for b in -8..=8 {
                pts.push([r + 0.012, a as f32 * 0.001, -0.01 + b as f32 * 0.001]);
            }
        }
        assert!(place_fingers(&frame(&pts, mid), &g, span, [false; 2]).is_none());
        // Beyond the finger's outer face (35 + 3 + 10 mm) the same wall is no obstacle.
        let mut pts = plain.clone();
        for a in -8..=8 {
            for b in -8..=8 {
                pts.push([r + 0.0135, a as f32 * 0.001, -0.01 + b as f32 * 0.001]);
            }
        }
        let (_, w) = place_fingers(&frame(&pts, mid), &g, span, [false; 2]).unwrap();
        assert!((w - span).abs() < 1e-4);
        // A few points in the palm, above the cylinder: collision.
        let mut pts = plain;
        for a in 0..5 {
            pts.push([0.0, 0.0, 0.03 + a as f32 * 0.001]);
        }
        assert!(place_fingers(&frame(&pts, mid), &g, span, [false; 2]).is_none());
    }

    #[test]
    fn a_hypothesised_contact_gets_the_spare_opening_unless_that_finger_would_collide() {
        let g = Gripper::load("piper").unwrap();
        let r = 0.02;
        let mid = [0.0, 0.0, -0.005];
        let span = 2.0 * r;
        let plain = cylinder_points(r);
        // The +side contact hypothesised: its finger starts at the maximum opening, the measured
        // side stays where it was.
        let (shift, width) = place_fingers(&frame(&plain, mid), &g, span, [false, true]).unwrap();
        assert!((width - g.max_opening_m).abs() < 1e-5, "{width}");
        assert!((shift - width / 2.0 + span / 2.0).abs() < 1e-5, "{shift}");
        let (shift, _) = place_fingers(&frame(&plain, mid), &g, span, [true, false]).unwrap();
        assert!(
            (shift + g.max_opening_m / 2.0 - span / 2.0).abs() < 1e-5,
            "{shift}"
        );
        let (shift, width) = place_fingers(&frame(&plain, mid), &g, span, [true, true]).unwrap();
        assert!(shift.abs() < 1e-5 && (width - g.max_opening_m).abs() < 1e-5);
        // A wall where the wide finger would go (its inner face at −20 + 80 + 3 mm): the jaws fall
        // back to the hypothesis.
        let mut pts = plain.clone();
        for a in -8..=8 {
            for b in -8..=8 {
                pts.push([r + 0.045, a as f32 * 0.001, -0.01 + b as f32 * 0.001]);
            }
        }
        let (shift, width) = place_fingers(&frame(&pts, mid), &g, span, [false, true]).unwrap();
        assert!(
            (width - span).abs() < 1e-4 && shift.abs() < 1e-4,
            "{width} {shift}"
        );
    }

    /// The band filter changes nothing: on random clutter around random contact pairs the pose
    /// (or its absence) is the one found by placing the fingers among all nearby points at each
    /// approach, in the same order of approaches.
    #[test]
    fn approach_band_keeps_every_point_a_box_can_hold() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let g = Gripper::load("piper").unwrap();
        // A 50 mm ball and scattered clutter up to 120 mm away.
        let mut pts: Vec<P3> = (0..3000)
            .map(|_| {
                scale(
                    normalize([0, 1, 2].map(|_| rng.gen_range(-1.0..1.0f32))),
                    0.025,
                )
            })
            .collect();
        pts.extend((0..600).map(|_| [0, 1, 2].map(|_| rng.gen_range(-0.12..0.12f32))));
        let idx = CloudIndex::new(&pts);
        let (mut found, mut none) = (0, 0);
        for _ in 0..60 {
            let c1 = pts[rng.gen_range(0..pts.len())];
            let c2 = scale(c1, -rng.gen_range(0.5..1.0f32));
            let preferred = normalize([0, 1, 2].map(|_| rng.gen_range(-1.0..1.0f32)));
            let got = grasp_pose(&pts, &idx, c1, c2, preferred, &g, 24);
            // Reference: every point within the search sphere, each approach in turn.
            let y = normalize(sub(c2, c1));
            let mid = scale(add(c1, c2), 0.5);
            let (e1, e2) = approach_basis(y, preferred);
            let want = approach_angles(24).into_iter().find_map(|a| {
                let x = add(scale(e1, a.cos()), scale(e2, a.sin()));
                let z = cross(x, y);
                let local: Vec<P3> = pts
                    .iter()
                    .map(|p| {
                        let d = sub(*p, mid);
                        [dot(d, x), dot(d, y), dot(d, z)]
                    })
                    .collect();
                place_fingers(&local, &g, norm(sub(c2, c1)), [false; 2])
                    .map(|(shift, width)| (x, add(mid, scale(y, shift)), width))
            });
            match (&got, want) {
                (Some(p), Some((x, centre, width))) => {
                    found += 1;
                    assert!(norm(sub(p.approach, x)) < 1e-4, "{p:?} vs {x:?}");
                    assert!(norm(sub(p.position, centre)) < 1e-4 && (p.width - width).abs() < 1e-4);
                }
                (None, None) => none += 1,
                _ => panic!("band search {got:?}, reference {want:?}"),
            }
        }
        assert!(found > 5 && none > 5, "{found} found, {none} refused");
    }
}
