//! A parallel-jaw gripper as three boxes (two fingers and a palm) and its collision tests against
//! a mesh (exact, parry3d) or a point cloud (points inside the boxes), to reject grasps whose
//! hand would hit the object before the jaws close.
//!
//! Grasp frame: x = approach direction, y = closing axis, z = x × y; the grasp centre sits on
//! the fingertip line, midway between the jaws, and the hand lies behind it (toward −x).
use super::mesh_index::MeshIndex;
use crate::error::{CoreError, Result};
use crate::geometry::{add, cross, dot, norm, scale, sub, P3};
use crate::mesh::TriMesh;
use parry3d::math::{Isometry, Real};
use parry3d::na::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d::shape::Cuboid;

/// Gripper dimensions in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripperGeometry {
    /// Finger extent along z (perpendicular to approach and closing).
    pub finger_width: f32,
    /// Finger extent along the closing axis y.
    pub finger_thickness: f32,
    /// Finger length along the approach axis x.
    pub finger_depth: f32,
    /// Palm extent along x, behind the fingers.
    pub palm_depth: f32,
    /// Palm extent along y.
    pub palm_width: f32,
    pub max_opening: f32,
}

/// A grasp: centre between the fingertips, rotation with columns (approach, closing, x × y)
/// stored row-major (`rotation[r][c]`), and the jaw opening.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspPose {
    pub centre: P3,
    pub rotation: [[f32; 3]; 3],
    pub width: f32,
}

/// An oriented box: `(centre, half_extents, rotation)`, rotation columns are the box axes.
pub type OrientedBox = (P3, P3, [[f32; 3]; 3]);

fn column(r: &[[f32; 3]; 3], c: usize) -> P3 {
    [r[0][c], r[1][c], r[2][c]]
}

fn validate(pose: &GraspPose, g: &GripperGeometry) -> Result<()> {
    let dims = [
        g.finger_width,
        g.finger_thickness,
        g.finger_depth,
        g.palm_depth,
        g.palm_width,
        g.max_opening,
    ];
    if dims.iter().any(|d| !(d.is_finite() && *d >= 0.0)) {
        return Err(CoreError::Config(
            "gripper: dimensions must be finite and ≥ 0".into(),
        ));
    }
    if !(pose.width.is_finite() && pose.width >= 0.0 && pose.width <= g.max_opening + 1e-6) {
        return Err(CoreError::Input(format!(
            "grasp width {} outside [0, {}]",
            pose.width, g.max_opening
        )));
    }
    if pose
        .centre
        .iter()
        .chain(pose.rotation.iter().flatten())
        .any(|v| !v.is_finite())
    {
        return Err(CoreError::Input("grasp pose is not finite".into()));
    }
    let (x, y, z) = (
        column(&pose.rotation, 0),
        column(&pose.rotation, 1),
        column(&pose.rotation, 2),
    );
    let tol = 1e-3;
    if [x, y, z].iter().any(|&a| (norm(a) - 1.0).abs() > tol)
        || dot(x, y).abs() > tol
        || norm(sub(cross(x, y), z)) > 2.0 * tol
    {
        return Err(CoreError::Input(
            "grasp rotation must be orthonormal with z = x × y".into(),
        ));
    }
    Ok(())
}

/// The gripper's boxes in the world: finger at −y, finger at +y (each just outside the opening,
/// spanning x ∈ [−finger_depth, 0] of the grasp frame), then the palm behind them
/// (x ∈ [−finger_depth − palm_depth, −finger_depth]).
pub fn gripper_boxes(pose: &GraspPose, g: &GripperGeometry) -> Result<Vec<OrientedBox>> {
    validate(pose, g)?;
    let (x, y) = (column(&pose.rotation, 0), column(&pose.rotation, 1));
    let at = |dx: f32, dy: f32| add(pose.centre, add(scale(x, dx), scale(y, dy)));
    let finger_half = [
        g.finger_depth / 2.0,
        g.finger_thickness / 2.0,
        g.finger_width / 2.0,
    ];
    let off = pose.width / 2.0 + g.finger_thickness / 2.0;
    Ok(vec![
        (at(-g.finger_depth / 2.0, -off), finger_half, pose.rotation),
        (at(-g.finger_depth / 2.0, off), finger_half, pose.rotation),
        (
            at(-g.finger_depth - g.palm_depth / 2.0, 0.0),
            [g.palm_depth / 2.0, g.palm_width / 2.0, g.finger_width / 2.0],
            pose.rotation,
        ),
    ])
}

fn isometry(b: &OrientedBox) -> Isometry<Real> {
    let r = &b.2;
    let m = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    // `validate` checked orthonormality; re-orthonormalise through the quaternion.
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Isometry::from_parts(Translation3::new(b.0[0], b.0[1], b.0[2]), q)
}

/// Whether any gripper box touches the mesh surface or lies wholly inside a closed mesh.
pub fn collides_with_mesh(mesh: &TriMesh, pose: &GraspPose, g: &GripperGeometry) -> Result<bool> {
    collides_with_mesh_indexed(&MeshIndex::new(mesh)?, pose, g)
}

/// [`collides_with_mesh`] on a prebuilt index.
pub fn collides_with_mesh_indexed(
    index: &MeshIndex,
    pose: &GraspPose,
    g: &GripperGeometry,
) -> Result<bool> {
    for b in gripper_boxes(pose, g)? {
        let h = b.1;
        if h.iter().any(|&e| e <= 0.0) {
            continue; // A zero-size part (e.g. no palm) cannot collide.
        }
        let cuboid = Cuboid::new(Vector3::new(h[0], h[1], h[2]));
        let hit = parry3d::query::intersection_test(
            &isometry(&b),
            &cuboid,
            &Isometry::identity(),
            index.shape(),
        )
        .map_err(|_| {
            CoreError::Input("parry3d cannot test a cuboid against a triangle mesh".into())
        })?;
        // The surface test misses a box buried inside the object; the parity test catches it.
        if hit || index.contains(b.0) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// How many `points` lie inside the gripper boxes grown by `margin` on every side (a cloud has
/// no surface between its points, so a small margin stands in for the sampling gap).
pub fn collides_with_points(
    points: &[P3],
    pose: &GraspPose,
    g: &GripperGeometry,
    margin: f32,
) -> Result<usize> {
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(CoreError::Config(
            "collision margin must be finite and ≥ 0".into(),
        ));
    }
    let boxes = gripper_boxes(pose, g)?;
    let inside = |p: &P3| {
        boxes.iter().any(|(c, h, r)| {
            let d = sub(*p, *c);
            (0..3).all(|k| dot(d, column(r, k)).abs() <= h[k] + margin)
        })
    };
    Ok(points.iter().filter(|p| inside(p)).count())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::primitives::box_mesh;

    const I: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    fn hand() -> GripperGeometry {
        GripperGeometry {
            finger_width: 0.02,
            finger_thickness: 0.01,
            finger_depth: 0.05,
            palm_depth: 0.02,
            palm_width: 0.1,
            max_opening: 0.1,
        }
    }

    /// Points on a grid over the surface of an axis-aligned box.
    fn surface_points(half: f32, n: usize) -> Vec<P3> {
        let mut pts = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let a = -half + 2.0 * half * i as f32 / (n - 1) as f32;
                let b = -half + 2.0 * half * j as f32 / (n - 1) as f32;
                for s in [-half, half] {
                    pts.extend([[s, a, b], [a, s, b], [a, b, s]]);
                }
            }
        }
        pts
    }

    #[test]
    fn boxes_are_placed_outside_the_opening() {
        let pose = GraspPose {
            centre: [0.0; 3],
            rotation: I,
            width: 0.08,
        };
        let b = gripper_boxes(&pose, &hand()).unwrap();
        assert_eq!(b.len(), 3);
        assert!((b[0].0[1] + 0.045).abs() < 1e-6 && (b[1].0[1] - 0.045).abs() < 1e-6);
        assert!((b[0].0[0] + 0.025).abs() < 1e-6);
        assert!((b[2].0[0] + 0.06).abs() < 1e-6);
        assert!(gripper_boxes(&GraspPose { width: 0.2, ..pose }, &hand()).is_err());
        let skew = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(gripper_boxes(
            &GraspPose {
                rotation: skew,
                ..pose
            },
            &hand()
        )
        .is_err());
    }

    #[test]
    fn open_around_box_is_free_narrow_collides() {
        let obj = box_mesh([0.0; 3], [0.025; 3]);
        let pts = surface_points(0.025, 11);
        let open = GraspPose {
            centre: [0.0; 3],
            rotation: I,
            width: 0.08,
        };
        assert!(!collides_with_mesh(&obj, &open, &hand()).unwrap());
        assert_eq!(
            collides_with_points(&pts, &open, &hand(), 0.002).unwrap(),
            0
        );
        let narrow = GraspPose {
            width: 0.04,
            ..open
        };
        assert!(collides_with_mesh(&obj, &narrow, &hand()).unwrap());
        assert!(collides_with_points(&pts, &narrow, &hand(), 0.0).unwrap() > 0);
    }

    #[test]
    fn approaching_through_the_box_collides() {
        let obj = box_mesh([0.0; 3], [0.025; 3]);
        // Centre far beyond the box: the palm sits inside it.
        let through = GraspPose {
            centre: [0.06, 0.0, 0.0],
            rotation: I,
            width: 0.08,
        };
        assert!(collides_with_mesh(&obj, &through, &hand()).unwrap());
        assert!(
            collides_with_points(&surface_points(0.025, 11), &through, &hand(), 0.0).unwrap() > 0
        );
        // A big object swallows a small palm entirely: only the inside test sees it.
        let big = box_mesh([0.0; 3], [0.5; 3]);
        assert!(collides_with_mesh(
            &big,
            &GraspPose {
                centre: [0.1, 0.0, 0.0],
                ..through
            },
            &hand()
        )
        .unwrap());
    }

    #[test]
    fn rotated_grasp() {
        // Approach along −z, close along x: columns x = (0,0,−1), y = (1,0,0), z = x × y = (0,−1,0).
        let r = [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]];
        let obj = box_mesh([0.0; 3], [0.025; 3]);
        let pose = GraspPose {
            centre: [0.0, 0.0, 0.0],
            rotation: r,
            width: 0.08,
        };
        assert!(!collides_with_mesh(&obj, &pose, &hand()).unwrap());
        assert!(collides_with_mesh(
            &obj,
            &GraspPose {
                width: 0.03,
                ..pose
            },
            &hand()
        )
        .unwrap());
    }
}
