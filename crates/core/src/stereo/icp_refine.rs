//! ICP refinement of a rig-to-rig transform on the clouds both rigs reconstructed (modern-icp:
//! point-to-point SVD steps, nearest-neighbour correspondences, 3σ outlier rejection), for when
//! the board registration is off by a few millimetres.
use crate::cloud::index::CloudIndex;
use crate::error::{CoreError, Result};
use crate::geometry::P3;
use modern_icp::convergence::same_squared_distance_error;
use modern_icp::correspondence::{CorrespondenceEstimator, NearestNeighbor};
use modern_icp::reject_outliers::reject_n_sigma_dist;
use modern_icp::transform_estimation::svd;
use modern_icp::{Icp, PointCloudPoint};
use nalgebra::Matrix4;
use nalgebra35 as na;

/// Points each cloud keeps (every k-th): ICP's cost grows with them, the fit hardly.
const MAX_POINTS: usize = 20_000;

/// The refined transform and what the refinement changed.
#[derive(Clone, Debug)]
pub struct IcpRefinement {
    pub b_to_a: Matrix4<f64>,
    /// Size of the correction: translation (mm) and rotation (°).
    pub correction_mm: f64,
    pub correction_deg: f64,
    /// Median distance (mm) of B's points to A's nearest, before and after.
    pub median_before_mm: f64,
    pub median_after_mm: f64,
}

fn subsample(p: &[P3]) -> Vec<P3> {
    let step = p.len().div_ceil(MAX_POINTS).max(1);
    p.iter().step_by(step).copied().collect()
}

fn apply(m: &Matrix4<f64>, p: P3) -> P3 {
    let v = m * nalgebra::Vector4::new(p[0] as f64, p[1] as f64, p[2] as f64, 1.0);
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

fn median_distance_mm(index: &CloudIndex, pts: &[P3]) -> f64 {
    let mut d: Vec<f64> = pts
        .iter()
        .filter_map(|p| {
            index
                .nearest_with_distances(p, 1)
                .first()
                .map(|&(_, d2)| (d2 as f64).sqrt())
        })
        .collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).map_or(f64::NAN, |v| v * 1e3)
}

/// Refines `b_to_a` so that `cloud_b` (rig B's frame) moved by it fits `cloud_a` (rig A's frame)
/// where they overlap.
pub fn refine(b_to_a: &Matrix4<f64>, cloud_a: &[P3], cloud_b: &[P3]) -> Result<IcpRefinement> {
    if cloud_a.len() < 100 || cloud_b.len() < 100 {
        return Err(CoreError::Input(format!(
            "ICP needs at least 100 points per cloud, got {} and {}",
            cloud_a.len(),
            cloud_b.len()
        )));
    }
    let a = subsample(cloud_a);
    let b: Vec<P3> = subsample(cloud_b)
        .iter()
        .map(|&p| apply(b_to_a, p))
        .collect();
    let to_icp = |p: &[P3]| -> Vec<PointCloudPoint<f32, 3>> {
        p.iter()
            .map(|q| PointCloudPoint::from_pos(na::Point3::new(q[0], q[1], q[2])))
            .collect()
    };
    let target = to_icp(&a);
    let (t, _err) = Icp::new()
        .correspondence_estimator(NearestNeighbor::new(&target))
        .estimate_step_transform(svd::estimate_isometry)
        .is_converged(same_squared_distance_error(1e-10))
        .max_iterations(50)
        .reject_outliers(reject_n_sigma_dist(3.0))
        .estimate_transform(to_icp(&b), &target);
    let h = t.to_homogeneous();
    let step = Matrix4::from_fn(|r, c| h[(r, c)] as f64);
    if !step.iter().all(|v| v.is_finite()) {
        return Err(CoreError::Input(
            "ICP diverged (non-finite transform)".into(),
        ));
    }
    let refined = step * b_to_a;
    let index = CloudIndex::new(&a);
    let after: Vec<P3> = subsample(cloud_b)
        .iter()
        .map(|&p| apply(&refined, p))
        .collect();
    let rot = step.fixed_view::<3, 3>(0, 0).into_owned();
    let cos = ((rot.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    Ok(IcpRefinement {
        b_to_a: refined,
        correction_mm: step.fixed_view::<3, 1>(0, 3).norm() * 1e3,
        correction_deg: cos.acos().to_degrees(),
        median_before_mm: median_distance_mm(&index, &b),
        median_after_mm: median_distance_mm(&index, &after),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::sample_mesh;
    use crate::mesh::TriMesh;

    #[test]
    fn icp_undoes_a_small_misregistration() {
        // An L-shaped pair of walls and a floor (no symmetry ICP could slide along).
        let quad = |o: P3, u: P3, v: P3| -> Vec<P3> {
            vec![
                o,
                [o[0] + u[0], o[1] + u[1], o[2] + u[2]],
                [o[0] + u[0] + v[0], o[1] + u[1] + v[1], o[2] + u[2] + v[2]],
                [o[0] + v[0], o[1] + v[1], o[2] + v[2]],
            ]
        };
        let mut vertices = quad([0.0; 3], [0.3, 0.0, 0.0], [0.0, 0.2, 0.0]);
        vertices.extend(quad([0.0; 3], [0.3, 0.0, 0.0], [0.0, 0.0, 0.1]));
        vertices.extend(quad([0.0; 3], [0.0, 0.2, 0.0], [0.0, 0.0, 0.15]));
        let triangles = (0..3u32)
            .flat_map(|q| [[4 * q, 4 * q + 1, 4 * q + 2], [4 * q, 4 * q + 2, 4 * q + 3]])
            .collect();
        let mesh = TriMesh {
            vertices,
            triangles,
        };
        let a = sample_mesh(&mesh, 15_000, 1).unwrap().points;
        let b = sample_mesh(&mesh, 15_000, 2).unwrap().points;
        // The board registration is off by 4 mm and 1°.
        let r =
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), 1f64.to_radians());
        let mut wrong = Matrix4::identity();
        wrong.fixed_view_mut::<3, 3>(0, 0).copy_from(r.matrix());
        wrong[(0, 3)] = 0.004;
        let fit = refine(&wrong, &a, &b).unwrap();
        let err_t = fit.b_to_a.fixed_view::<3, 1>(0, 3).norm();
        let err_r = ((fit.b_to_a.fixed_view::<3, 3>(0, 0).trace() - 1.0) / 2.0)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        assert!(
            err_t < 0.0005 && err_r < 0.1,
            "left {} mm, {}°: {fit:?}",
            err_t * 1e3,
            err_r
        );
        assert!(fit.median_after_mm < fit.median_before_mm, "{fit:?}");
    }
}
