//! The single-view capture of the object protocol: the object standing on a table (its lowest
//! point on the plane `z = z_min`, the meshes being z-up in their resting pose), one depth camera
//! looking at the bounding-box centre from a given elevation and azimuth, the table rendered too
//! (it occludes, it is seen, and `detect` must remove it), noise as in [`SensorSetup`].
use super::render::{look_at, render_depth_noisy_indexed, Camera, NoiseModel};
use super::setup::SensorSetup;
use crate::cloud::PointCloud;
use crate::geometry::{add, scale};
use crate::mechanics::MeshIndex;
use crate::mesh::TriMesh;
use crate::{CoreError, Result};

/// Elevations of the protocol's single views (degrees above the table).
pub const ELEVATIONS_DEG: [f32; 3] = [0.0, 30.0, 60.0];
/// Azimuths per elevation (degrees about the vertical, from +x).
pub const AZIMUTHS_DEG: [f32; 4] = [0.0, 90.0, 180.0, 270.0];
/// Half side of the square table (m): wider than any view's footprint at 0.5 m.
const TABLE_HALF: f32 = 0.5;

/// `a` and `b` as one mesh.
pub fn merged(a: &TriMesh, b: &TriMesh) -> TriMesh {
    let off = a.vertices.len() as u32;
    TriMesh {
        vertices: a.vertices.iter().chain(&b.vertices).copied().collect(),
        triangles: a
            .triangles
            .iter()
            .copied()
            .chain(b.triangles.iter().map(|t| t.map(|i| i + off)))
            .collect(),
    }
}

/// The table under `mesh`: a 1 m square (two triangles facing up) at the mesh's lowest z, and
/// its plane `[0, 0, 1, −z_min]` (normal up).
pub fn table_under(mesh: &TriMesh) -> Result<(TriMesh, [f32; 4])> {
    let (lo, hi) = mesh
        .bounds()
        .ok_or_else(|| CoreError::Input("the mesh has no vertices".into()))?;
    let (cx, cy, z) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, lo[2]);
    let h = TABLE_HALF;
    let table = TriMesh {
        vertices: vec![
            [cx - h, cy - h, z],
            [cx + h, cy - h, z],
            [cx + h, cy + h, z],
            [cx - h, cy + h, z],
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    Ok((table, [0.0, 0.0, 1.0, -z]))
}

/// The camera at `distance` from the bounding-box centre, `elevation_deg` above the horizontal
/// and `azimuth_deg` about z.
pub fn single_camera(
    mesh: &TriMesh,
    setup: &SensorSetup,
    elevation_deg: f32,
    azimuth_deg: f32,
) -> Result<Camera> {
    let (lo, hi) = mesh
        .bounds()
        .ok_or_else(|| CoreError::Input("the mesh has no vertices".into()))?;
    let c = scale(add(lo, hi), 0.5);
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    let eye = add(
        c,
        scale(
            [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()],
            setup.distance,
        ),
    );
    let cam = Camera {
        k: setup.k(),
        width: setup.width,
        height: setup.height,
        pose: look_at(eye, c, [0.0, 0.0, 1.0])?,
    };
    cam.validate()?;
    Ok(cam)
}

/// The noisy single view of `mesh` on its table, in the mesh frame (viewpoint = camera centre,
/// no normals), and the table plane.
pub fn single_view_cloud(
    mesh: &TriMesh,
    setup: &SensorSetup,
    elevation_deg: f32,
    azimuth_deg: f32,
    seed: u64,
) -> Result<(PointCloud, [f32; 4])> {
    let (table, plane) = table_under(mesh)?;
    let scene = MeshIndex::new(&merged(mesh, &table))?;
    let cam = single_camera(mesh, setup, elevation_deg, azimuth_deg)?;
    let noise = NoiseModel {
        seed,
        ..setup.noise
    };
    let depth = render_depth_noisy_indexed(&scene, &cam, &noise)?;
    let cloud = super::render::depth_to_world_cloud(&depth, &cam)?;
    if cloud.points.is_empty() {
        return Err(CoreError::Input(
            "the single view sees nothing (is the mesh in metres?)".into(),
        ));
    }
    Ok((cloud, plane))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::primitives::box_mesh;

    #[test]
    fn the_table_is_seen_under_the_object_from_above_only() {
        let b = box_mesh([0.0, 0.0, 0.05], [0.03, 0.02, 0.05]);
        let setup = SensorSetup {
            width: 160,
            height: 120,
            fx: 150.0,
            fy: 150.0,
            cx: 79.5,
            cy: 59.5,
            ..Default::default()
        };
        let (top, plane) = single_view_cloud(&b, &setup, 60.0, 30.0, 1).unwrap();
        assert_eq!(plane, [0.0, 0.0, 1.0, 0.0]);
        // Table points: on the plane, beside the box's footprint.
        let on_table = |c: &PointCloud| {
            c.points
                .iter()
                .filter(|p| p[2].abs() < 0.003 && (p[0].abs() > 0.035 || p[1].abs() > 0.025))
                .count()
        };
        assert!(on_table(&top) > top.points.len() / 2);
        // At 0° the camera looks along the table: only its near part is in view, at a grazing
        // angle, far less of it than from 60°.
        let (side, _) = single_view_cloud(&b, &setup, 0.0, 30.0, 1).unwrap();
        assert!(
            on_table(&side) < on_table(&top) / 2,
            "{} {}",
            on_table(&side),
            on_table(&top)
        );
        assert_eq!(top.viewpoints.len(), 1);
    }
}
