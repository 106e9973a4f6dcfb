//! The sensor rig ([`SensorSetup`]: a depth camera, its placement and noise) and the two clouds
//! the object protocol evaluates on: points sampled from the mesh (perfect, with true
//! normals: the thesis' object-level setting) and a simulated two-view depth capture (METHOD §6:
//! two opposing viewpoints, fused in the object frame, normals left to `detect`'s preprocessing
//! and oriented toward the viewpoints).
use super::render::{intrinsics, opposing_cameras, render_fused, ring_cameras};
use super::render::{Camera, NoiseModel};
use crate::cloud::io::sample_mesh;
use crate::cloud::PointCloud;
use crate::mesh::TriMesh;
use crate::{CoreError, Result};
use serde::Serialize;

/// Which cloud a result was measured on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CloudKind {
    /// Area-uniform samples of the mesh with its outward normals.
    Mesh,
    /// Two opposing noisy depth views, fused.
    Rendered,
    /// Two opposing synthetic stereo rigs, reconstructed with SGBM and fused (`stereo
    /// eval-render`; not in [`CloudKind::ALL`], which needs no OpenCV).
    Stereo,
}

impl CloudKind {
    pub const ALL: [CloudKind; 2] = [CloudKind::Mesh, CloudKind::Rendered];
    pub fn name(self) -> &'static str {
        match self {
            CloudKind::Mesh => "mesh",
            CloudKind::Rendered => "rendered",
            CloudKind::Stereo => "stereo",
        }
    }
}

/// A depth camera rig and its noise. The default is a RealSense-D415-like sensor at half a metre:
/// 640 × 480, f = 615 px, σ(z) = 0.5 mm + 1.5 mm/m² · z² (0.9 mm at 0.5 m, inside the 0–1 mm
/// noise the network was trained with), surfaces beyond 75° incidence lost, 0.5 mm depth steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorSetup {
    pub width: usize,
    pub height: usize,
    pub fx: f32,
    pub fy: f32,
    pub cx: f32,
    pub cy: f32,
    /// Camera distance from the bounding-box centre (m).
    pub distance: f32,
    /// Elevation of a ring of more than two views (degrees); the opposing pair uses 15°.
    pub elevation_deg: f32,
    pub noise: NoiseModel,
}

impl Default for SensorSetup {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            fx: 615.0,
            fy: 615.0,
            cx: 319.5,
            cy: 239.5,
            distance: 0.5,
            elevation_deg: 15.0,
            noise: NoiseModel {
                sigma: 0.0005,
                sigma_quadratic: 0.0015,
                grazing_dropout_deg: 75.0,
                quantisation: Some(0.0005),
                seed: 0,
            },
        }
    }
}

impl SensorSetup {
    pub fn k(&self) -> [[f32; 3]; 3] {
        intrinsics(self.fx, self.fy, self.cx, self.cy)
    }

    /// The thesis' opposing pair for `views == 2`, otherwise `views` cameras in a ring.
    pub fn cameras(&self, mesh: &TriMesh, views: usize) -> Result<Vec<Camera>> {
        match views {
            0 => Err(CoreError::Config("need at least one view".into())),
            2 => Ok(
                opposing_cameras(mesh, self.distance, self.k(), self.width, self.height)?.to_vec(),
            ),
            n => ring_cameras(
                mesh,
                n,
                self.distance,
                self.elevation_deg,
                self.k(),
                self.width,
                self.height,
            ),
        }
    }
}

/// `count` area-uniform samples of the mesh with outward normals.
pub fn mesh_cloud(mesh: &TriMesh, count: usize, seed: u64) -> Result<PointCloud> {
    sample_mesh(mesh, count, seed)
}

/// The fused noisy two-view capture in the mesh frame (no normals; viewpoints = camera centres).
pub fn rendered_cloud(mesh: &TriMesh, setup: &SensorSetup, seed: u64) -> Result<PointCloud> {
    let cams = setup.cameras(mesh, 2)?;
    let noise = NoiseModel {
        seed,
        ..setup.noise
    };
    let cloud = render_fused(mesh, &cams, Some(&noise))?;
    if cloud.points.is_empty() {
        return Err(CoreError::Input(
            "the rendered views see nothing of the mesh (is it in metres?)".into(),
        ));
    }
    Ok(cloud)
}
