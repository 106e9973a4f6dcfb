//! The stereo path measured end to end on a mesh: two opposing synthetic rigs rendered, written
//! as image files with their rig files, reconstructed by the same code as real pairs, fused,
//! and compared with the truth (depth, Chamfer) and, through the object protocol, with the
//! rendered-depth two-view cloud (precision of the top grasps on the true mesh).
use super::chamfer::{chamfer, Chamfer};
use super::depth_error::{depth_errors, DepthErrors};
use super::reconstruct::{reconstruct, ReconstructOptions};
use crate::camera::extrinsics_from_matrix;
use crate::cloud::io::{apply_extrinsic, fuse};
use crate::cloud::PointCloud;
use crate::detect::gripper::Gripper;
use crate::detect::output::write_all;
use crate::error::{CoreError, Result};
use crate::mesh::TriMesh;
use crate::object_eval::{evaluate_method, MeshTruth, Method, MethodResult, ProtocolConfig};
use crate::patch::PatchSpec;
use crate::scorer::PairScorer;
use crate::sensing::stereo_render::{render_stereo_rigs, StereoSetup};
use crate::sensing::{rendered_cloud, CloudKind, SensorSetup};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Points this far above the table (m) belong to the object; the table is cut away before the
/// object-level checks, as the rendered-depth cloud has no table.
const ABOVE_TABLE: f32 = 0.003;

#[derive(Debug, Serialize)]
pub struct StereoObjectResult {
    pub object: String,
    /// Per rig, on the left pixels that see the object.
    pub depth: Vec<DepthErrors>,
    /// Per rig: read + rectify + SGBM + reproject (ms).
    pub reconstruct_ms: Vec<f64>,
    /// Fused object points (table cut away).
    pub object_points: usize,
    pub chamfer: Chamfer,
    /// The object protocol on the fused stereo cloud and on the rendered two-view depth cloud.
    pub stereo: MethodResult,
    pub rendered: MethodResult,
}

/// Renders `mesh` (named `name`) with `setup`, writes each rig's files to `dir/rig_{0,1}/`
/// ([`crate::sensing::stereo_render::StereoShot::files`]), reconstructs with `opts`, and evaluates.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_stereo_object(
    mesh: &TriMesh,
    name: &str,
    setup: &StereoSetup,
    opts: &ReconstructOptions,
    scorer: &dyn PairScorer,
    spec: &PatchSpec,
    gripper: &Gripper,
    cfg: &ProtocolConfig,
    dir: &Path,
) -> Result<StereoObjectResult> {
    let shots = render_stereo_rigs(mesh, setup)?;
    let (lo, hi) = mesh
        .bounds()
        .ok_or_else(|| CoreError::Input(format!("{name}: the mesh has no vertices")))?;
    let mut clouds = Vec::new();
    let mut depth = Vec::new();
    let mut reconstruct_ms = Vec::new();
    for (i, s) in shots.iter().enumerate() {
        let rig_dir = dir.join(format!("rig_{i}"));
        std::fs::create_dir_all(&rig_dir)
            .map_err(|e| CoreError::io(&rig_dir, "cannot create folder", e))?;
        let files = s.files(&rig_dir);
        let refs: Vec<(&Path, Vec<u8>)> = files
            .iter()
            .map(|(p, b)| (p.as_path(), b.clone()))
            .collect();
        write_all(&refs)?;
        let (l, r, rp) = (&files[0].0, &files[1].0, &files[2].0);
        let t = Instant::now();
        let mut rec = reconstruct(l, r, &s.rig, rp, opts)?;
        reconstruct_ms.push(t.elapsed().as_secs_f64() * 1e3);
        depth.push(
            depth_errors(&rec.depth, &s.depth, &s.object).ok_or_else(|| {
                CoreError::Input(format!("{name}: rig {i} does not see the object"))
            })?,
        );
        let t = extrinsics_from_matrix(&s.pose).map_err(CoreError::Input)?;
        apply_extrinsic(&mut rec.cloud, t);
        clouds.push(rec.cloud);
    }
    let fused = fuse(clouds);
    let margin = 0.02;
    let object = PointCloud {
        points: fused
            .points
            .iter()
            .copied()
            .filter(|p| {
                p[2] > lo[2] + ABOVE_TABLE
                    && (0..3).all(|k| p[k] > lo[k] - margin && p[k] < hi[k] + margin)
            })
            .collect(),
        normals: None,
        viewpoints: fused.viewpoints.clone(),
    };
    if object.points.is_empty() {
        return Err(CoreError::Input(format!(
            "{name}: no stereo point on the object"
        )));
    }
    let ch = chamfer(&object.points, mesh, 20_000, cfg.detect.seed)?;
    let truth = MeshTruth::new(mesh, gripper, cfg, cfg.detect.seed)?;
    let m = Method::Scorer(scorer);
    let stereo = evaluate_method(&object, CloudKind::Stereo, &truth, &m, spec, gripper, cfg)?;
    let rendered_c = rendered_cloud(mesh, &SensorSetup::default(), cfg.detect.seed)?;
    let rendered = evaluate_method(
        &rendered_c,
        CloudKind::Rendered,
        &truth,
        &m,
        spec,
        gripper,
        cfg,
    )?;
    Ok(StereoObjectResult {
        object: name.to_string(),
        depth,
        reconstruct_ms,
        object_points: object.points.len(),
        chamfer: ch,
        stereo,
        rendered,
    })
}
