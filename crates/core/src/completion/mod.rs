//! Completing what one camera could not see: the hidden side of each object hypothesised by mirror
//! symmetry ([`symmetry`]), the faces it saw edge-on from its contour ([`walls`]), both checked
//! against the free space the sensor observed ([`visibility`]). Used by `detect` on single views
//! ([`crate::detect::views`]); the hypothesised points are always marked as such, never mixed
//! silently with measurements.
pub mod symmetry;
pub mod visibility;
pub mod walls;

#[cfg(test)]
mod tests;

pub use symmetry::{MirrorPlane, PlaneScore, Scene};
pub use visibility::{RangeImage, Space};

use crate::cloud::index::CloudIndex;
use crate::geometry::P3;
use rayon::prelude::*;
use serde::Serialize;

/// The completion of one cluster.
#[derive(Clone, Debug, Serialize)]
pub struct ClusterCompletion {
    /// The chosen plane and how the view judged it (the best-scoring one when rejected).
    pub plane: Option<PlaneScore>,
    /// For a box seen at an edge, its second mirror plane, applied to the view and to the first
    /// plane's image ([`symmetry::select_box_planes`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub second_plane: Option<PlaneScore>,
    /// Whether a hypothesised surface was added.
    pub completed: bool,
    /// Whether the plane completed the cluster (its mirror image and edge-on faces were added).
    pub mirrored: bool,
    /// Hypothesised points added (mirror images, contour walls, sides below the contour).
    pub hypothesised_points: usize,
    /// Of those, on the faces seen edge-on, behind the contour and mirrored ([`walls`]).
    pub wall_points: usize,
    /// Of those, below the contour down to a credible table ([`walls::support_walls`]; only
    /// when no mirror plane completed the cluster).
    pub support_wall_points: usize,
    /// Why the cluster was not completed, when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub why_not: Option<String>,
    #[serde(skip)]
    pub points: Vec<P3>,
    #[serde(skip)]
    pub normals: Vec<P3>,
}

/// Mirrors the cluster `points` (outward `normals`) across the best plane the view supports
/// ([`symmetry::select_plane`]; for a box seen at an edge, across its two planes,
/// [`symmetry::select_box_planes`]) and adds the faces it saw edge-on ([`walls`]); when no plane
/// does, on a credible table, adds its sides below its contour down to the table
/// ([`walls::support_walls`]). Stepped at the cloud's `spacing` (m); hypothesised points within
/// 1.5 × `spacing` of an observed one are dropped.
pub fn complete_cluster(
    points: &[P3],
    normals: &[P3],
    scene: &Scene,
    spacing: f32,
) -> ClusterCompletion {
    let (plane, second_plane) = match symmetry::select_box_planes(points, normals, scene) {
        Some((first, second)) => (Some(first), second),
        None => (symmetry::select_plane(points, normals, scene), None),
    };
    let mut out = ClusterCompletion {
        plane,
        second_plane,
        completed: false,
        mirrored: false,
        hypothesised_points: 0,
        wall_points: 0,
        support_wall_points: 0,
        why_not: None,
        points: Vec::new(),
        normals: Vec::new(),
    };
    let dedupe = 1.5 * spacing;
    match plane {
        None => {
            out.why_not =
                Some("no mirror plane puts any mirrored point behind the observed surface".into())
        }
        Some(p) if !p.completes(scene.min_hidden()) => {
            out.why_not = Some(format!(
                "no symmetry plane agrees with the view: the best puts {:.0} % of the mirrored points where the sensor saw free space, outside the object's outline or under the table, and {:.0} % behind the observed surface (limits {:.0} %, {:.0} %)",
                100.0 * p.violation,
                100.0 * p.hidden,
                100.0 * symmetry::MAX_VIOLATION,
                100.0 * scene.min_hidden()
            ))
        }
        Some(p) => {
            let index = CloudIndex::new(points);
            let mirrored = symmetry::mirror_images(points, normals, &p.plane);
            let walls = walls::contour_walls(points, normals, &p.plane, scene, spacing);
            let (q, n) = keep_consistent(&index, &mirrored, scene, dedupe);
            let (wq, wn) = keep_consistent(&index, &walls, scene, dedupe);
            out.mirrored = true;
            out.wall_points = wq.len();
            out.points = q;
            out.normals = n;
            out.points.extend(wq);
            out.normals.extend(wn);
            if let Some(second) = second_plane {
                let seen: Vec<P3> = points.iter().chain(&out.points).copied().collect();
                let seen_n: Vec<P3> = normals.iter().chain(&out.normals).copied().collect();
                let images = symmetry::mirror_images(&seen, &seen_n, &second.plane);
                let (q, n) = keep_consistent(&CloudIndex::new(&seen), &images, scene, dedupe);
                out.points.extend(q);
                out.normals.extend(n);
            }
        }
    }
    // The sides below the contour complete what no mirror plane could.
    if let Some(support) = scene.support.filter(|_| scene.credible && !out.mirrored) {
        let index = CloudIndex::new(points);
        let below = walls::support_walls(points, support, &index, scene, spacing, dedupe);
        let (q, n) = keep_consistent(&index, &below, scene, dedupe);
        out.support_wall_points = q.len();
        out.points = q;
        out.normals = n;
    }
    out.hypothesised_points = out.points.len();
    out.completed = out.hypothesised_points > 0;
    if out.completed {
        out.why_not = None;
    }
    out
}

/// The hypothesised `candidates` (point, outward normal) that do not contradict the view and lie
/// farther than `dedupe` (m) from every observed point (`index`): there the observation already
/// holds the surface.
pub fn keep_consistent(
    index: &CloudIndex,
    candidates: &[(P3, P3)],
    scene: &Scene,
    dedupe: f32,
) -> (Vec<P3>, Vec<P3>) {
    candidates
        .par_iter()
        .filter(|(q, _)| !scene.judge(*q).0 && !index.any_within(q, dedupe))
        .copied()
        .unzip()
}
