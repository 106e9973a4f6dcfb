//! Space the sensors did not see is not free. A cloud fused from several views holds only the
//! surfaces the cameras saw; behind them (inside the object, or an object face every view saw
//! at a grazing angle) the gripper may meet surface that no point marks. A gripper checked only
//! against the points then sweeps through it: on rendered two-view clouds of the dev meshes, every
//! returned grasp that hit the true mesh was freed by backing the gripper 5 mm off along its
//! approach — its palm or finger bases sat in unseen space.
//!
//! [`Occlusion`] keeps, per viewpoint, the nearest observed distance in each direction (a z-buffer
//! over angular bins, [`ViewDepth`]). A point is *hidden* from a view when an observed point lies more than
//! [`CLEARANCE`] in front of it in its direction, and *unknown* when it is hidden from every view:
//! such space is treated as occupied ("unknown = occupied", the usual rule of grasp and motion
//! planners). Directions with no observation (background, dropout) count as seen free.
//!
//! With one viewpoint every finger that wraps behind the object is in unknown space, so the check
//! applies only to clouds with at least two viewpoints; single views need a hypothesis about the
//! hidden surface instead.
use super::gripper::Gripper;
use super::pose::{gripper_boxes, GraspPose, CLEARANCE};
pub use crate::cloud::view_depth::cloud_spacing;
use crate::cloud::view_depth::ViewDepth;
use crate::cloud::PointCloud;
use crate::geometry::{add, mean, scale, P3};

/// Sample spacing on the gripper boxes' faces (m): finer than the finger thickness and the
/// clearance gap, so no box face slips between samples into unknown space.
const FACE_SPACING: f32 = 0.004;
/// A pose with more unknown face samples than this is refused (a lone noisy bin is tolerated,
/// as [`super::pose::MAX_POINTS_IN_GRIPPER`] tolerates lone cloud points).
pub const MAX_UNKNOWN_SAMPLES: usize = 3;

/// Per-viewpoint z-buffers of a cloud (see the module notes).
pub struct Occlusion {
    views: Vec<ViewDepth>,
}

impl Occlusion {
    /// The cloud's views, or `None` when it has fewer than two viewpoints. `spacing` is the
    /// cloud's point spacing (m): a bin spans about two spacings at the cloud's distance, so
    /// every bin on an observed surface holds a point.
    pub fn new(cloud: &PointCloud, spacing: f32) -> Option<Self> {
        if cloud.viewpoints.len() < 2 || cloud.points.is_empty() {
            return None;
        }
        let centroid = mean(cloud.points.iter().copied());
        let views = cloud
            .viewpoints
            .iter()
            .map(|&eye| ViewDepth::new(eye, centroid, spacing, &cloud.points))
            .collect();
        Some(Self { views })
    }

    /// Whether every view has observed surface in front of `q`.
    pub fn unknown(&self, q: P3) -> bool {
        self.views.iter().all(|v| v.hidden(q, CLEARANCE))
    }

    /// Whether the gripper at `pose` keeps out of unknown space (at most
    /// [`MAX_UNKNOWN_SAMPLES`] face samples in it).
    pub fn admits(&self, g: &Gripper, pose: &GraspPose) -> bool {
        let r = pose.rotation;
        let axis = |c: usize| [r[0][c], r[1][c], r[2][c]];
        let axes = [axis(0), axis(1), axis(2)];
        self.unknown_samples(g, pose.position, axes, pose.width) <= MAX_UNKNOWN_SAMPLES
    }

    /// Face samples of the gripper boxes at this pose that lie in unknown space. `axes` are the
    /// grasp frame's columns (approach, closing, binormal), `centre` its origin.
    pub fn unknown_samples(&self, g: &Gripper, centre: P3, axes: [P3; 3], width: f32) -> usize {
        let to_world = |p: P3| {
            add(
                centre,
                add(
                    add(scale(axes[0], p[0]), scale(axes[1], p[1])),
                    scale(axes[2], p[2]),
                ),
            )
        };
        gripper_boxes(g, width)
            .iter()
            .flat_map(|b| face_samples(*b))
            .filter(|&p| self.unknown(to_world(p)))
            .take(MAX_UNKNOWN_SAMPLES + 1)
            .count()
    }
}

/// Points on the six faces of box `(lo, hi)`, at most [`FACE_SPACING`] apart.
pub(crate) fn face_samples((lo, hi): (P3, P3)) -> impl Iterator<Item = P3> {
    let steps = |k: usize| ((hi[k] - lo[k]) / FACE_SPACING).ceil().max(1.0) as usize;
    let n = [steps(0), steps(1), steps(2)];
    let at = move |k: usize, i: usize| lo[k] + (hi[k] - lo[k]) * i as f32 / n[k] as f32;
    (0..3).flat_map(move |axis| {
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        [lo[axis], hi[axis]].into_iter().flat_map(move |fixed| {
            (0..=n[a]).flat_map(move |i| {
                (0..=n[b]).map(move |j| {
                    let mut p = [0.0; 3];
                    p[axis] = fixed;
                    p[a] = at(a, i);
                    p[b] = at(b, j);
                    p
                })
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 60 mm cube's faces that two views along ±x see (the ±x faces only), 1 mm apart.
    fn seen_faces() -> PointCloud {
        PointCloud {
            points: crate::cloud::view_depth::cube_faces_along_x(),
            normals: None,
            viewpoints: vec![[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]],
        }
    }

    #[test]
    fn inside_the_object_is_unknown_and_around_it_is_free() {
        let occ = Occlusion::new(&seen_faces(), 0.001).unwrap();
        assert!(occ.unknown([0.0, 0.0, 0.0]));
        assert!(occ.unknown([0.0, 0.02, -0.02]));
        // In front of a seen face, and beside the cube (no observation in that direction).
        assert!(!occ.unknown([-0.04, 0.0, 0.0]));
        assert!(!occ.unknown([0.0, 0.0, 0.05]));
        assert!(!occ.unknown([0.0, 0.08, 0.0]));
    }

    #[test]
    fn a_palm_inside_the_object_is_refused_an_open_grasp_is_not() {
        let occ = Occlusion::new(&seen_faces(), 0.001).unwrap();
        let g = Gripper::load("piper").unwrap();
        // Closing along x across the seen faces, approaching along −z from above.
        let axes = [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        // Contacts 10 mm below the top face: the fingers reach along the seen faces, the palm
        // stays above the cube.
        assert_eq!(occ.unknown_samples(&g, [0.0, 0.0, 0.02], axes, 0.06), 0);
        // 40 mm deep: the palm sits inside the cube.
        assert!(occ.unknown_samples(&g, [0.0, 0.0, -0.01], axes, 0.06) > MAX_UNKNOWN_SAMPLES);
    }

    #[test]
    fn one_viewpoint_gives_no_check() {
        let mut c = seen_faces();
        c.viewpoints.truncate(1);
        assert!(Occlusion::new(&c, 0.001).is_none());
    }
}
