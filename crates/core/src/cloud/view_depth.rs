//! What one sensor saw: a z-buffer of a cloud from one viewpoint, over angular bins about the
//! view's axis. A point is *hidden* from the view when an observed point lies more than a
//! tolerance in front of it along its ray: the view cannot have measured it. Used to orient the
//! normals of fused multi-view clouds (a point faces the view that measured it) and to find the
//! space no view saw (`detect::occlusion`).
use super::index::CloudIndex;
use crate::geometry::{any_perpendicular, cross, dot, norm, normalize, sub, P3};
use std::collections::HashMap;

/// One view's z-buffer: the nearest observed range in bins of `bin` rad.
pub struct ViewDepth {
    pub eye: P3,
    axes: [P3; 3],
    bin: f32,
    nearest: HashMap<(i32, i32), f32>,
}

impl ViewDepth {
    /// The z-buffer of `points` seen from `eye`, looking at `centre`. `spacing` is the cloud's
    /// point spacing (m): a bin spans about two spacings at the cloud's distance, so every bin on
    /// an observed surface holds a point.
    pub fn new(eye: P3, centre: P3, spacing: f32, points: &[P3]) -> Self {
        let z = normalize(sub(centre, eye));
        let x = any_perpendicular(z);
        let distance = norm(sub(centre, eye)).max(1e-3);
        let mut v = ViewDepth {
            eye,
            axes: [x, cross(z, x), z],
            bin: (2.0 * spacing / distance).max(1e-5),
            nearest: HashMap::new(),
        };
        for &p in points {
            if let Some((k, r)) = v.key(p) {
                let e = v.nearest.entry(k).or_insert(r);
                *e = e.min(r);
            }
        }
        v
    }

    fn key(&self, q: P3) -> Option<((i32, i32), f32)> {
        let d = sub(q, self.eye);
        let z = dot(d, self.axes[2]);
        if z <= 0.0 {
            return None;
        }
        let (u, v) = (dot(d, self.axes[0]) / z, dot(d, self.axes[1]) / z);
        let k = (
            (u.atan() / self.bin).floor() as i32,
            (v.atan() / self.bin).floor() as i32,
        );
        Some((k, norm(d)))
    }

    /// Whether an observed point lies more than `tol` in front of `q` on its ray.
    pub fn hidden(&self, q: P3, tol: f32) -> bool {
        self.key(q)
            .is_some_and(|(k, r)| self.nearest.get(&k).is_some_and(|&seen| seen + tol < r))
    }
}

/// The cloud's point spacing (m): the voxel edge when the cloud was voxelised, else the median
/// nearest-neighbour distance of up to 500 points.
pub fn cloud_spacing(points: &[P3], index: &CloudIndex, voxel: Option<f32>) -> f32 {
    if let Some(v) = voxel.filter(|v| v.is_finite() && *v > 0.0) {
        return v;
    }
    let step = (points.len() / 500).max(1);
    let mut d: Vec<f32> = points
        .iter()
        .step_by(step)
        .filter_map(|p| {
            let nn = index.nearest(p, 2);
            nn.get(1).map(|&j| norm(sub(points[j], *p)))
        })
        .collect();
    if d.is_empty() {
        return 0.001;
    }
    d.sort_by(f32::total_cmp);
    d[d.len() / 2]
}

/// Test scene: the −x and +x faces of a 60 mm cube at the origin, 1 mm apart (what two views
/// along ±x see of it).
#[cfg(test)]
pub(crate) fn cube_faces_along_x() -> Vec<P3> {
    let mut points = Vec::new();
    for i in 0..=60 {
        for j in 0..=60 {
            let (y, z) = (-0.03 + i as f32 * 0.001, -0.03 + j as f32 * 0.001);
            points.push([-0.03, y, z]);
            points.push([0.03, y, z]);
        }
    }
    points
}
