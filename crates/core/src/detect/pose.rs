//! From a contact pair to a gripper pose: centre, closing axis, and an approach direction chosen
//! about the closing axis so that the gripper's boxes hold no cloud points, sensor side first.
//!
//! Grasp frame (graspnetAPI convention): x = approach (towards the object), y = closing axis
//! (contact 1 → contact 2), z = x × y; origin midway between the contacts.
use super::gripper::Gripper;
use crate::cloud::index::CloudIndex;
use crate::geometry::{add, any_perpendicular, cross, dot, norm, normalize, scale, sub, P3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use serde::Serialize;

/// How far the fingertips reach past the contact line along the approach (m).
pub const TIP_BEYOND_CONTACTS: f32 = 0.010;
/// Free space kept between a finger's inner face and its contact, for sensor noise (m).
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
    /// Distance between the contacts (m): the opening to close from.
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

/// Cloud points inside the gripper at this pose, counted up to `MAX_POINTS_IN_GRIPPER + 1`.
pub fn points_in_gripper(
    points: &[P3],
    near: &[usize],
    centre: P3,
    axes: [P3; 3],
    g: &Gripper,
    width: f32,
) -> usize {
    let boxes = gripper_boxes(g, width);
    near.iter()
        .filter(|&&i| {
            let d = sub(points[i], centre);
            let local = [dot(d, axes[0]), dot(d, axes[1]), dot(d, axes[2])];
            boxes.iter().any(|b| inside(local, b))
        })
        // Counting stops once the pose is known to collide.
        .take(MAX_POINTS_IN_GRIPPER + 1)
        .count()
}

/// The best collision-free pose for contacts `c1`, `c2`, trying `steps` approach directions about
/// the closing axis, nearest to `preferred` (the direction from the sensor to the grasp) first.
pub fn grasp_pose(
    points: &[P3],
    index: &CloudIndex,
    c1: P3,
    c2: P3,
    preferred: P3,
    g: &Gripper,
    steps: usize,
) -> Option<GraspPose> {
    let centre = scale(add(c1, c2), 0.5);
    let width = norm(sub(c2, c1));
    let y = normalize(sub(c2, c1));
    let mut e1 = sub(preferred, scale(y, dot(preferred, y)));
    e1 = if norm(e1) < 1e-3 {
        any_perpendicular(y)
    } else {
        normalize(e1)
    };
    let e2 = cross(y, e1);
    // The farthest corner of any gripper box from the grasp centre.
    let side = (width / 2.0 + CLEARANCE + g.finger_thickness_m).max(g.palm_width_m / 2.0);
    let back = g.finger_depth_m + g.palm_depth_m - TIP_BEYOND_CONTACTS;
    let reach = norm([back.max(TIP_BEYOND_CONTACTS), side, g.finger_width_m / 2.0]);
    let near = index.within(&centre, reach);
    let mut angles: Vec<f32> = (0..steps)
        .map(|k| k as f32 / steps as f32 * std::f32::consts::TAU)
        .collect();
    angles.sort_by(|a, b| b.cos().total_cmp(&a.cos()));
    for a in angles {
        let x = add(scale(e1, a.cos()), scale(e2, a.sin()));
        let axes = [x, y, cross(x, y)];
        if points_in_gripper(points, &near, centre, axes, g, width) <= MAX_POINTS_IN_GRIPPER {
            let m = Matrix3::from_columns(&axes.map(nalgebra::Vector3::from));
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
            let rotation = [
                [axes[0][0], axes[1][0], axes[2][0]],
                [axes[0][1], axes[1][1], axes[2][1]],
                [axes[0][2], axes[1][2], axes[2][2]],
            ];
            return Some(GraspPose {
                position: centre,
                rotation,
                quaternion: [q.i, q.j, q.k, q.w],
                width,
                approach: x,
            });
        }
    }
    None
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
}
