//! Euclidean clustering (PCL's `EuclideanClusterExtraction`): after the table is removed, the
//! objects on it are the connected components of the cloud under "closer than `tolerance`", found
//! by region growing with radius queries on the project's kd-tree ([`CloudIndex`]). Each cluster
//! is completed on its own and every grasp says which cluster it holds.
use super::index::CloudIndex;
use crate::geometry::P3;

/// Neighbour distance that joins two points into one object (m): above the spacing of a 1 mm
/// voxel cloud with a missing pixel or two at 1 m (≈ 1.7 mm per pixel), below the gap a removed
/// table (inlier band ≥ 5 mm) or two separate objects leave.
pub const CLUSTER_TOLERANCE: f32 = 0.005;
/// Smallest cluster kept: a 20 mm patch at 1 mm spacing holds ~300 points, so a smaller cluster
/// cannot give two patches; it is noise or a fringe of the table.
pub const MIN_CLUSTER_POINTS: usize = 200;

/// The clusters of `points` with at least `min_points` points, largest first, each a list of
/// point indices (ascending). Non-finite points belong to none.
pub fn euclidean_clusters(points: &[P3], tolerance: f32, min_points: usize) -> Vec<Vec<usize>> {
    let index = CloudIndex::new(points);
    let mut label = vec![false; points.len()];
    let mut clusters = Vec::new();
    for seed in 0..points.len() {
        if label[seed] || !points[seed].iter().all(|v| v.is_finite()) {
            continue;
        }
        label[seed] = true;
        let mut members = vec![seed];
        let mut next = 0;
        while next < members.len() {
            let p = points[members[next]];
            next += 1;
            for j in index.within(&p, tolerance) {
                if !label[j] {
                    label[j] = true;
                    members.push(j);
                }
            }
        }
        if members.len() >= min_points {
            members.sort_unstable();
            clusters.push(members);
        }
    }
    clusters.sort_by_key(|c| std::cmp::Reverse(c.len()));
    clusters
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(centre: P3, n: usize) -> Vec<P3> {
        (0..n)
            .map(|i| {
                let (a, b) = ((i % 20) as f32, (i / 20) as f32);
                [centre[0] + a * 0.001, centre[1] + b * 0.001, centre[2]]
            })
            .collect()
    }

    #[test]
    fn two_objects_and_noise_give_two_clusters() {
        let mut pts = blob([0.0; 3], 400);
        pts.extend(blob([0.1, 0.0, 0.0], 300));
        // A few stray points and a NaN: no cluster.
        pts.extend([[0.5, 0.5, 0.5], [0.5, 0.501, 0.5], [f32::NAN, 0.0, 0.0]]);
        let c = euclidean_clusters(&pts, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].len(), 400);
        assert_eq!(c[1].len(), 300);
        assert!(c[1].iter().all(|&i| (400..700).contains(&i)));
        // Joined by a bridge of points closer than the tolerance: one cluster.
        pts.extend((0..40).map(|k| [0.02 + k as f32 * 0.002, 0.0, 0.0]));
        assert_eq!(
            euclidean_clusters(&pts, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS).len(),
            1
        );
        assert!(euclidean_clusters(&[], 0.005, 1).is_empty());
    }
}
