//! The page data (`rcvgrasp.viewer/1`, read by `assets/viewer/viewer.js`): the cloud, an optional
//! hypothesised surface, and each grasp with its gripper boxes in the grasp frame — the collision
//! model's own boxes ([`gripper_boxes`]), so what a person sees is what was checked.
use super::points::PointSet;
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::pipeline::Grasp;
use rcvgrasp_core::detect::pose::gripper_boxes;
use rcvgrasp_core::geometry::P3;
use serde::Serialize;

pub const SCHEMA: &str = "rcvgrasp.viewer/1";

/// How the grippers are coloured, for the page's legend.
#[derive(Clone, Debug, Serialize)]
pub struct Legend {
    /// `score` (red 0.5 → green 1.0) or `validity` (green valid, red invalid).
    pub kind: &'static str,
    pub text: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct PageData {
    pub schema: &'static str,
    pub title: String,
    pub summary: String,
    pub legend: Legend,
    /// The direction shown as "up" and along which the cloud is coloured by height.
    pub up: P3,
    /// The initial viewing direction (from the camera toward the cloud).
    pub view: P3,
    pub cloud: PointSet,
    /// Surface hypothesised where the sensor saw none (single-view completion), shown with a
    /// toggle when present.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hypothesised: Option<PointSet>,
    pub grasps: Vec<PageGrasp>,
}

/// One gripper as the page draws it.
#[derive(Clone, Debug, Serialize)]
pub struct PageGrasp {
    /// 1-based, in the order the method returned them.
    pub rank: usize,
    pub score: f32,
    pub width: f32,
    pub position: P3,
    /// Row-major; columns: approach, closing axis, binormal (as in `grasps.json`).
    pub rotation: [[f32; 3]; 3],
    /// Fingers and palm, `(min, max)` corners in the grasp frame.
    pub boxes: [(P3, P3); 3],
    pub contacts: [P3; 2],
    pub contact_normals: [P3; 2],
    pub color: [u8; 3],
    /// The method that returned it, when a page shows several.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
    /// `valid`, or why not (e.g. "collision"), when the grasp was checked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub status: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub valid: Option<bool>,
}

/// Red (score 0.5) to green (score 1), as the PLY markers.
pub fn score_colour(score: f32) -> [u8; 3] {
    let t = ((score - 0.5) * 2.0).clamp(0.0, 1.0);
    [(255.0 * (1.0 - t)) as u8, (255.0 * t) as u8, 40]
}

pub const VALID_COLOUR: [u8; 3] = [26, 156, 58];
pub const INVALID_COLOUR: [u8; 3] = [214, 39, 40];

impl PageGrasp {
    /// `g` drawn with `gripper`'s boxes at its opening, coloured by score.
    pub fn new(rank: usize, g: &Grasp, gripper: &Gripper) -> Self {
        Self {
            rank,
            score: g.score,
            width: g.width,
            position: g.position,
            rotation: g.rotation,
            boxes: gripper_boxes(gripper, g.width),
            contacts: g.contacts,
            contact_normals: g.contact_normals,
            color: score_colour(g.score),
            group: None,
            status: None,
            valid: None,
        }
    }

    /// Coloured by a validity check instead: green, or red with the reason.
    pub fn checked(mut self, group: &str, failure: Option<String>) -> Self {
        self.group = Some(group.to_string());
        self.valid = Some(failure.is_none());
        self.color = if failure.is_none() {
            VALID_COLOUR
        } else {
            INVALID_COLOUR
        };
        self.status = Some(failure.unwrap_or_else(|| "valid".into()));
        self
    }
}

/// The up direction and initial view for a cloud: from its first sensor (camera frames have y
/// down); without one (a mesh or a fused scan, z up by the usual convention) from above one side.
pub fn default_view(viewpoints: &[P3], centre: P3) -> (P3, P3) {
    use rcvgrasp_core::geometry::{normalize, sub};
    let view = match viewpoints.first() {
        Some(v) => normalize(sub(centre, *v)),
        None => return ([0.0, 0.0, 1.0], normalize([-0.7, -0.55, -0.45])),
    };
    let up = if view[1].abs() > 0.9 {
        [0.0, 0.0, -1.0]
    } else {
        [0.0, -1.0, 0.0]
    };
    (up, view)
}
