//! Does the gripper hit the true mesh? The same boxes the detector checks against the cloud
//! ([`crate::detect::pose::gripper_boxes`]), tested exactly against the mesh with parry3d.
use super::mesh_index::MeshIndex;
use crate::detect::gripper::Gripper;
use crate::detect::pose::gripper_boxes;
use crate::error::{CoreError, Result};
use crate::geometry::P3;
use parry3d::math::{Isometry, Real};
use parry3d::na::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d::shape::Cuboid;

/// Whether any gripper box at this pose touches the mesh surface or lies wholly inside it.
/// `rotation` is row-major with the grasp axes (approach, closing, their cross) as columns.
pub fn collides_with_mesh(
    index: &MeshIndex,
    position: P3,
    rotation: [[f32; 3]; 3],
    width: f32,
    g: &Gripper,
) -> Result<bool> {
    let r = rotation;
    let m = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    let grasp = Isometry::from_parts(Translation3::new(position[0], position[1], position[2]), q);
    for (lo, hi) in gripper_boxes(g, width) {
        let half = Vector3::new(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2.0;
        let centre = Point3::new(lo[0] + half[0], lo[1] + half[1], lo[2] + half[2]);
        let pose: Isometry<Real> = grasp * Isometry::translation(centre[0], centre[1], centre[2]);
        let hit = parry3d::query::intersection_test(
            &pose,
            &Cuboid::new(half),
            &Isometry::identity(),
            index.shape(),
        )
        .map_err(|_| {
            CoreError::Input("parry3d cannot test a cuboid against a triangle mesh".into())
        })?;
        // The surface test misses a box buried inside the object; the parity test catches it.
        let c = pose.translation.vector;
        if hit || index.contains([c[0], c[1], c[2]]) {
            return Ok(true);
        }
    }
    Ok(false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::primitives::box_mesh;

    const IDENTITY: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn open_around_a_box_is_free_narrow_or_through_collides() {
        let mesh = MeshIndex::new(&box_mesh([0.0; 3], [0.025, 0.025, 0.025])).unwrap();
        let g = Gripper::load("franka").unwrap();
        // Grasp centred on the 50 mm box, approaching along +x, closing along y: the fingers
        // (at ±(width/2 + 3 mm)) clear the faces when open 60 mm and cut into them at 30 mm.
        assert!(!collides_with_mesh(&mesh, [0.0; 3], IDENTITY, 0.06, &g).unwrap());
        assert!(collides_with_mesh(&mesh, [0.0; 3], IDENTITY, 0.03, &g).unwrap());
        // Pushed 50 mm further along the approach: the palm runs into the box.
        assert!(collides_with_mesh(&mesh, [0.05, 0.0, 0.0], IDENTITY, 0.06, &g).unwrap());
    }
}
