//! Disparity → 3-D points with the rig's Q, moved from the rectified into the left camera's
//! own frame, keeping only points within the working range.
use super::disparity_map::DisparityMap;
use super::rig_file::Rig;
use crate::cloud::PointCloud;
use crate::geometry::P3;
use rayon::prelude::*;

/// Depth limits (m, along the left camera's rectified z) of the points kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthRange {
    pub min_m: f32,
    pub max_m: f32,
}

/// The cloud of `disp` in metres in the left camera's frame, viewpoint at its origin: pixels
/// without disparity, at infinity or outside `range` are dropped. Also returns, per pixel of the
/// left rectified image, the depth kept (NaN where dropped) for error figures.
pub fn reproject(disp: &DisparityMap, rig: &Rig, range: DepthRange) -> (PointCloud, Vec<f32>) {
    let q = rig.q;
    // x_rect = R1 x_left, so x_left = R1ᵀ x_rect.
    let r1 = rig.r1;
    let rows: Vec<(Vec<P3>, Vec<f32>)> = (0..disp.height)
        .into_par_iter()
        .map(|v| {
            let mut pts = Vec::new();
            let mut depth = vec![f32::NAN; disp.width];
            for u in 0..disp.width {
                let Some(d) = disp.at(v * disp.width + u) else {
                    continue;
                };
                let x = [u as f64, v as f64, d as f64, 1.0];
                let h: [f64; 4] =
                    std::array::from_fn(|r| (0..4).map(|c| q[r][c] * x[c]).sum::<f64>());
                if h[3].abs() < 1e-12 {
                    continue;
                }
                let p = [h[0] / h[3], h[1] / h[3], h[2] / h[3]];
                let z = p[2] as f32;
                if !(z >= range.min_m && z <= range.max_m) {
                    continue;
                }
                depth[u] = z;
                pts.push(std::array::from_fn(|c| {
                    (0..3).map(|r| r1[r][c] * p[r]).sum::<f64>() as f32
                }));
            }
            (pts, depth)
        })
        .collect();
    let mut cloud = PointCloud {
        viewpoints: vec![[0.0; 3]],
        ..Default::default()
    };
    let mut depth = Vec::with_capacity(disp.width * disp.height);
    for (p, d) in rows {
        cloud.points.extend(p);
        depth.extend(d);
    }
    (cloud, depth)
}
