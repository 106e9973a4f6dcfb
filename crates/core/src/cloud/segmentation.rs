//! Euclidean clustering (PCL's `EuclideanClusterExtraction`): after the table is removed, the
//! objects on it are the connected components of the cloud under "closer than `tolerance`". Each
//! cluster is completed on its own and every grasp says which cluster it holds.
//!
//! The components are found on a grid ([`UniformGrid`], as grid-based DBSCAN does) rather than
//! by region growing with a radius query per point: cells are small enough that any two points of
//! one cell are joined, so only pairs of cells need a test, each ending at the first joined pair
//! of points and skipped once the two cells are already one component. The same components, at a
//! fraction of the time (a test ties it to region growing on the kd-tree).
use super::grid::UniformGrid;
use crate::geometry::P3;

/// Neighbour distance that joins two points into one object (m): above the spacing of a 1 mm
/// voxel cloud with a missing pixel or two at 1 m (≈ 1.7 mm per pixel), below the gap a removed
/// table (inlier band ≥ 5 mm) or two separate objects leave.
pub const CLUSTER_TOLERANCE: f32 = 0.005;
/// Smallest cluster kept: a 20 mm patch at 1 mm spacing holds ~300 points, so a smaller cluster
/// cannot give two patches; it is noise or a fringe of the table.
pub const MIN_CLUSTER_POINTS: usize = 200;

/// Whether `a` and `b` are joined: squared distance at most `tolerance²`, summed as the kd-tree's
/// radius query sums it.
fn joined(a: &P3, b: &P3, tolerance2: f32) -> bool {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= tolerance2
}

/// The union–find root of cell `c`, halving the path on the way.
fn root(parent: &mut [u32], mut c: u32) -> u32 {
    while parent[c as usize] != c {
        let up = parent[parent[c as usize] as usize];
        parent[c as usize] = up;
        c = up;
    }
    c
}

/// The clusters of `points` with at least `min_points` points, largest first (equal sizes in the
/// order of their first point), each a list of point indices (ascending). Non-finite points
/// belong to none; a `tolerance` that is not a positive finite number joins no two points.
pub fn euclidean_clusters(points: &[P3], tolerance: f32, min_points: usize) -> Vec<Vec<usize>> {
    let finite = |p: &P3| p.iter().all(|v| v.is_finite());
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return if min_points <= 1 {
            (0..points.len())
                .filter(|&i| finite(&points[i]))
                .map(|i| vec![i])
                .collect()
        } else {
            Vec::new()
        };
    }
    let tolerance2 = tolerance * tolerance;
    // Any two points of one cell are less than edge·√3 apart; the margin covers rounding.
    let edge = tolerance / 3f32.sqrt() * (1.0 - 1e-3);
    let reach = (tolerance / edge).ceil() as i32;
    let grid = UniformGrid::new(points, edge);
    // Union–find over cells, each named by the start of its range.
    let mut parent: Vec<u32> = (0..grid.len() as u32).collect();
    // Each pair of cells once: the offsets after (0, 0, 0) in lexicographic order.
    let offsets: Vec<[i32; 3]> = (-reach..=reach)
        .flat_map(|x| (-reach..=reach).flat_map(move |y| (-reach..=reach).map(move |z| [x, y, z])))
        .filter(|&o| o > [0, 0, 0])
        .collect();
    for (key, a) in grid.cells() {
        for o in &offsets {
            let Some(b) = grid.cell([0, 1, 2].map(|c| key[c].saturating_add(o[c]))) else {
                continue;
            };
            let (ra, rb) = (root(&mut parent, a.0), root(&mut parent, b.0));
            if ra == rb {
                continue;
            }
            let linked = grid.members(a).iter().any(|&i| {
                grid.members(b)
                    .iter()
                    .any(|&j| joined(&points[i as usize], &points[j as usize], tolerance2))
            });
            if linked {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    // Members per component, point by point: ascending, components in order of first point.
    let mut cell_by_point = vec![u32::MAX; points.len()];
    for (_, range) in grid.cells() {
        for &i in grid.members(range) {
            cell_by_point[i as usize] = range.0;
        }
    }
    let mut slot: Vec<u32> = vec![u32::MAX; grid.len()];
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    for (i, &c) in cell_by_point.iter().enumerate() {
        if c == u32::MAX {
            continue;
        }
        let r = root(&mut parent, c) as usize;
        if slot[r] == u32::MAX {
            slot[r] = clusters.len() as u32;
            clusters.push(Vec::new());
        }
        clusters[slot[r] as usize].push(i);
    }
    clusters.retain(|c| c.len() >= min_points);
    clusters.sort_by_key(|c| std::cmp::Reverse(c.len()));
    clusters
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn blob(centre: P3, n: usize) -> Vec<P3> {
        (0..n)
            .map(|i| {
                let (a, b) = ((i % 20) as f32, (i / 20) as f32);
                [centre[0] + a * 0.001, centre[1] + b * 0.001, centre[2]]
            })
            .collect()
    }

    /// Region growing with a kd-tree radius query per point (PCL's algorithm).
    fn reference_clusters(points: &[P3], tolerance: f32, min_points: usize) -> Vec<Vec<usize>> {
        let index = crate::cloud::index::CloudIndex::new(points);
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

    #[test]
    fn grid_components_equal_region_growing() {
        // Blobs and sparse strands in random order: chains whose links are just under and just
        // over the tolerance, isolated points, equal-sized clusters, a NaN.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut pts: Vec<P3> = Vec::new();
        for b in 0..12 {
            let c = [rng.gen_range(-0.1..0.1), rng.gen_range(-0.1..0.1), 0.0];
            let spread = if b % 3 == 0 { 0.004 } else { 0.02 };
            pts.extend((0..rng.gen_range(50..600)).map(|_| {
                [
                    c[0] + rng.gen_range(-spread..spread),
                    c[1] + rng.gen_range(-spread..spread),
                    rng.gen_range(-0.003..0.003),
                ]
            }));
        }
        for k in 0..30 {
            pts.push([0.3 + k as f32 * 0.004_999, 0.3, 0.0]);
            pts.push([0.3 + k as f32 * 0.005_001, 0.4, 0.0]);
        }
        pts.push([f32::NAN, 0.0, 0.0]);
        for i in (1..pts.len()).rev() {
            pts.swap(i, rng.gen_range(0..=i));
        }
        for min in [1, 10, 200] {
            let got = euclidean_clusters(&pts, CLUSTER_TOLERANCE, min);
            assert_eq!(
                got,
                reference_clusters(&pts, CLUSTER_TOLERANCE, min),
                "min {min}"
            );
            assert!(min > 1 || got.len() > 30, "{}", got.len());
        }
    }

    /// The same components as region growing on real scans without their tables.
    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn grid_components_equal_region_growing_on_real_scenes() {
        use crate::cloud::io::{load_cloud, tests::data, LoadOptions};
        use crate::cloud::preprocess::{remove_plane_ransac, voxel_downsample};
        for rel in [
            "scenes/gpd/table_mug.pcd",
            "scenes/pcl_table_scene_mug_stereo/table_scene_mug_stereo_textured.pcd",
        ] {
            let c = load_cloud(&data(rel), &LoadOptions::default()).unwrap().0;
            let c = remove_plane_ransac(&voxel_downsample(&c, 0.001), 0.008, 500, 0).0;
            let got = euclidean_clusters(&c.points, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS);
            assert!(!got.is_empty(), "{rel}");
            assert_eq!(
                got,
                reference_clusters(&c.points, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS),
                "{rel}"
            );
        }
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
