//! What `detect` writes: JSON (the documented schema), a graspnetAPI GraspGroup `.npy`, and a PLY
//! of the cloud with gripper markers coloured by score. Everything is encoded in memory first and
//! then written atomically, so an error never leaves a partial file.
use super::gripper::Gripper;
use super::pipeline::{DetectStats, Grasp};
use super::pose::{gripper_boxes, TIP_BEYOND_CONTACTS};
use super::views::SingleViewSummary;
use crate::cloud::io::{encode_npy_f32, encode_ply_ascii};
use crate::cloud::PointCloud;
use crate::geometry::{add, scale, P3};
use crate::io_util::write_atomic;
use crate::{CoreError, Result};
use serde::Serialize;
use std::path::Path;

/// Version tag of the JSON schema below.
pub const SCHEMA: &str = "rcvgrasp.grasps/1";

/// The JSON document. See README "Output schema".
#[derive(Serialize)]
pub struct GraspReport<'a> {
    pub schema: &'static str,
    /// The frame every position and rotation is in.
    pub frame: String,
    pub units: &'static str,
    pub score: &'static str,
    pub rotation_convention: &'static str,
    pub quaternion_order: &'static str,
    pub inputs: Vec<String>,
    pub scorer: String,
    pub gripper: &'a Gripper,
    pub grasps: &'a [Grasp],
    pub stats: &'a DetectStats,
    /// Single views: the hypothesis, the table kept as an obstacle, each object's completion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub single_view: Option<&'a SingleViewSummary>,
}

impl<'a> GraspReport<'a> {
    pub fn new(
        frame: String,
        inputs: Vec<String>,
        scorer: String,
        gripper: &'a Gripper,
        grasps: &'a [Grasp],
        stats: &'a DetectStats,
    ) -> Self {
        Self {
            schema: SCHEMA,
            frame,
            units: "metres",
            score: "in [0, 1], higher is better, grasps sorted by it: the scorer's grasp probability (the thesis' internal label 0 = graspable is mapped), times, with --ranking friction-margin (the default), the probability that an unknown friction coefficient (uniform over 0.2–1.0) holds the contacts",
            rotation_convention: "3x3 row-major; columns are the approach direction (x), the closing axis from contact 1 to contact 2 (y) and x × y (z)",
            quaternion_order: "x y z w",
            inputs,
            scorer,
            gripper,
            grasps,
            stats,
            single_view: None,
        }
    }

    /// The report with the single-view summary (none on the two-sided path).
    pub fn with_single_view(mut self, s: Option<&'a SingleViewSummary>) -> Self {
        self.single_view = s;
        self
    }
}

/// Columns of a GraspGroup row.
pub const GRASPGROUP_COLUMNS: usize = 17;

/// GraspGroup rows (graspnetAPI), `N×17` row-major: score, width, height, depth, rotation (9,
/// row-major), translation (3), object id (−1).
pub fn graspgroup_rows(grasps: &[Grasp], gripper: &Gripper) -> Vec<f32> {
    let mut rows = Vec::with_capacity(grasps.len() * GRASPGROUP_COLUMNS);
    for g in grasps {
        rows.extend([
            g.score,
            g.width,
            gripper.finger_width_m,
            TIP_BEYOND_CONTACTS,
        ]);
        rows.extend(g.rotation.iter().flatten());
        rows.extend(g.position);
        rows.push(-1.0);
    }
    rows
}

/// [`graspgroup_rows`] as an `N×17` float32 `.npy`.
pub fn graspgroup_npy(grasps: &[Grasp], gripper: &Gripper) -> Result<Vec<u8>> {
    let rows = graspgroup_rows(grasps, gripper);
    Ok(encode_npy_f32(&[grasps.len(), GRASPGROUP_COLUMNS], &rows))
}

/// Red (score 0.5) to green (score 1).
fn colour(score: f32) -> [u8; 3] {
    let t = ((score - 0.5) * 2.0).clamp(0.0, 1.0);
    [(255.0 * (1.0 - t)) as u8, (255.0 * t) as u8, 40]
}

/// Points along the edges of each gripper box, in the cloud's frame.
fn marker_points(g: &Grasp, gripper: &Gripper) -> Vec<P3> {
    let axes = [0, 1, 2].map(|c| [g.rotation[0][c], g.rotation[1][c], g.rotation[2][c]]);
    let to_world = |l: P3| {
        add(
            g.position,
            add(
                add(scale(axes[0], l[0]), scale(axes[1], l[1])),
                scale(axes[2], l[2]),
            ),
        )
    };
    let mut out = Vec::new();
    for (lo, hi) in gripper_boxes(gripper, g.width) {
        for edge in 0..12 {
            // The 12 edges of a box: 4 along each axis.
            let (axis, a, b) = (edge / 4, edge % 2, (edge / 2) % 2);
            let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);
            for s in 0..=20 {
                let mut p = [0.0; 3];
                p[axis] = lo[axis] + (hi[axis] - lo[axis]) * s as f32 / 20.0;
                p[o1] = if a == 0 { lo[o1] } else { hi[o1] };
                p[o2] = if b == 0 { lo[o2] } else { hi[o2] };
                out.push(to_world(p));
            }
        }
    }
    out
}

/// Every grasp's gripper outline as coloured points.
pub fn marker_points_coloured(grasps: &[Grasp], gripper: &Gripper) -> Vec<(P3, [u8; 3])> {
    grasps
        .iter()
        .flat_map(|g| {
            marker_points(g, gripper)
                .into_iter()
                .map(move |p| (p, colour(g.score)))
        })
        .collect()
}

/// ASCII PLY: the cloud in grey, then each grasp's gripper outline coloured by its score.
pub fn markers_ply(cloud: &PointCloud, grasps: &[Grasp], gripper: &Gripper) -> Vec<u8> {
    let mut points = cloud.points.clone();
    let mut colours = vec![[160, 160, 160]; points.len()];
    for (p, c) in marker_points_coloured(grasps, gripper) {
        points.push(p);
        colours.push(c);
    }
    encode_ply_ascii(
        "rcvgrasp grasps: cloud grey, grippers red (0.5) to green (1.0)",
        &points,
        Some(&colours),
    )
}

/// Writes every `(path, bytes)` only after checking that each destination folder exists and no
/// destination is a folder, each atomically ([`write_atomic`]).
pub fn write_all(files: &[(&Path, Vec<u8>)]) -> Result<()> {
    for (path, _) in files {
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(CoreError::file(
                path,
                "cannot write: its folder does not exist",
            ));
        }
        if path.is_dir() {
            return Err(CoreError::file(path, "cannot write: it is a folder"));
        }
    }
    for (path, bytes) in files {
        write_atomic(path, bytes)?;
    }
    Ok(())
}
