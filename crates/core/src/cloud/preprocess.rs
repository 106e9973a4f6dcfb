//! Point-cloud preprocessing: voxel downsampling, statistical outlier removal, normal estimation,
//! box cropping and RANSAC plane removal.
//!
//! Neighbour search goes through [`CloudIndex`].
//!
//! Points with a non-finite coordinate are ignored by every function here (and dropped from the
//! clouds they return; [`estimate_normals`] gives them a zero normal).
use std::sync::OnceLock;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::grid::UniformGrid;
use super::index::CloudIndex;
use super::view_depth::{cloud_spacing, ViewDepth};
use super::PointCloud;
use crate::geometry::{
    add, any_perpendicular, convex_hull, cross, dot, margin_in, mean, norm, normalize,
    oriented_toward, pca, scale, sub, P3,
};

fn is_finite3(p: &P3) -> bool {
    p.iter().all(|v| v.is_finite())
}

fn dist2(a: P3, b: P3) -> f32 {
    let d = sub(a, b);
    dot(d, d)
}

/// The points (and normals) of `cloud` at `keep`, in that order.
pub fn subset(cloud: &PointCloud, keep: &[usize]) -> PointCloud {
    PointCloud {
        points: keep.iter().map(|&i| cloud.points[i]).collect(),
        normals: cloud
            .normals
            .as_ref()
            .filter(|n| n.len() == cloud.points.len())
            .map(|n| keep.iter().map(|&i| n[i]).collect()),
        viewpoints: cloud.viewpoints.clone(),
    }
}

/// One point per occupied voxel of edge `voxel` (grid anchored at the origin): the centroid of its
/// points, with their normals averaged and renormalised when the cloud has normals. Voxels come in
/// the order they are first met. A `voxel` that is not a positive finite number returns the
/// finite points unchanged.
///
/// The points are sorted by (voxel, index) in parallel and each run summed in index order: the
/// same sums, in the same order, as accumulating in a hash map point by point, at half its time
/// on a 300 k-pixel depth image, where nearly every point has its own voxel.
pub fn voxel_downsample(cloud: &PointCloud, voxel: f32) -> PointCloud {
    let finite: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| is_finite3(&cloud.points[i]))
        .collect();
    if !(voxel.is_finite() && voxel > 0.0) {
        return subset(cloud, &finite);
    }
    let normals = cloud
        .normals
        .as_ref()
        .filter(|n| n.len() == cloud.points.len());
    let keys: Vec<[i64; 3]> = finite
        .par_iter()
        .map(|&i| cloud.points[i].map(|v| (v as f64 / voxel as f64).floor() as i64))
        .collect();
    let order = voxel_order(&keys);
    // Runs of one voxel, ordered by their first (smallest) index: the order they are first met.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    for k in 1..=order.len() {
        if k == order.len() || keys[order[k]] != keys[order[start]] {
            runs.push((start, k));
            start = k;
        }
    }
    runs.par_sort_unstable_by_key(|&(a, _)| order[a]);
    let mean_of = |vs: &[P3], run: &[usize]| {
        let mut sum = [0.0f64; 3];
        for &at in run {
            for k in 0..3 {
                sum[k] += vs[finite[at]][k] as f64;
            }
        }
        sum
    };
    let points = runs
        .par_iter()
        .map(|&(a, b)| {
            let count = (b - a) as f64;
            mean_of(&cloud.points, &order[a..b]).map(|v| (v / count) as f32)
        })
        .collect();
    let normals = normals.map(|n| {
        runs.par_iter()
            .map(|&(a, b)| normalize(mean_of(n, &order[a..b]).map(|v| v as f32)))
            .collect()
    });
    PointCloud {
        points,
        normals,
        viewpoints: cloud.viewpoints.clone(),
    }
}

/// Positions `0..keys.len()` sorted by (key, position). Keys within 2²¹ voxels of each other on
/// every axis (2 km of 1 mm voxels) sort as one 128-bit integer each, faster than the triples
/// (`table_mug`'s voxel grid 9.0 → 7.6 ms).
fn voxel_order(keys: &[[i64; 3]]) -> Vec<usize> {
    let (mut lo, mut hi) = ([i64::MAX; 3], [i64::MIN; 3]);
    for k in keys {
        for a in 0..3 {
            lo[a] = lo[a].min(k[a]);
            hi[a] = hi[a].max(k[a]);
        }
    }
    const BITS: u32 = 21;
    let packable = (0..3).all(|a| hi[a].checked_sub(lo[a]).is_some_and(|d| d < 1 << BITS));
    if packable {
        let mut packed: Vec<u128> = keys
            .par_iter()
            .enumerate()
            .map(|(at, k)| {
                let v = (0..3).fold(0u128, |v, a| (v << BITS) | (k[a] - lo[a]) as u128);
                (v << 64) | at as u128
            })
            .collect();
        packed.par_sort_unstable();
        packed.into_iter().map(|v| v as u64 as usize).collect()
    } else {
        let mut keyed: Vec<([i64; 3], usize)> = keys.iter().copied().zip(0..).collect();
        keyed.par_sort_unstable();
        keyed.into_iter().map(|(_, at)| at).collect()
    }
}

/// Removes points whose mean distance to their `k` nearest neighbours exceeds
/// `mean + std_ratio · std` of that statistic over the cloud (PCL's StatisticalOutlierRemoval).
/// With `k == 0` or fewer than 2 finite points, the finite points are returned unchanged.
///
/// The neighbours come from a [`UniformGrid`] fitted to the cloud's density (exact, and about
/// five times faster than a kd-tree query per point, `benches/preprocess.rs`); the few points
/// whose neighbours lie beyond one cell (isolated points, the outliers themselves) ask a kd-tree,
/// built only when one is needed.
pub fn remove_statistical_outliers(cloud: &PointCloud, k: usize, std_ratio: f32) -> PointCloud {
    let finite: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| is_finite3(&cloud.points[i]))
        .collect();
    if k == 0 || finite.len() < 2 || !std_ratio.is_finite() {
        return subset(cloud, &finite);
    }
    let points = &cloud.points;
    let grid = UniformGrid::fitted(points, volume_spacing(points, finite.len()));
    let (near, exact) = grid.nearest_distances_all(points, k);
    let tree: OnceLock<CloudIndex> = OnceLock::new();
    let mean_d: Vec<f64> = finite
        .par_iter()
        .map(|&i| {
            let mean = |ds: &mut dyn Iterator<Item = f32>| {
                let (sum, n) = ds.fold((0.0f64, 0usize), |(s, n), d2| {
                    (s + (d2 as f64).sqrt(), n + 1)
                });
                if n == 0 {
                    0.0
                } else {
                    sum / n as f64
                }
            };
            if exact[i] {
                mean(&mut near[i * k..(i + 1) * k].iter().copied())
            } else {
                let tree = tree.get_or_init(|| CloudIndex::new(points));
                let nb = tree.nearest_with_distances(&points[i], k + 1);
                mean(
                    &mut nb
                        .into_iter()
                        .filter(|(j, _)| *j != i)
                        .take(k)
                        .map(|(_, d2)| d2),
                )
            }
        })
        .collect();
    let n = mean_d.len() as f64;
    let mu = mean_d.iter().sum::<f64>() / n;
    let var = mean_d.iter().map(|d| (d - mu) * (d - mu)).sum::<f64>() / (n - 1.0).max(1.0);
    let limit = mu + std_ratio as f64 * var.sqrt();
    let keep: Vec<usize> = finite
        .iter()
        .zip(&mean_d)
        .filter(|(_, &d)| d <= limit)
        .map(|(&i, _)| i)
        .collect();
    subset(cloud, &keep)
}

/// The spacing the points would have if they filled their bounding box evenly: a first guess for
/// a grid edge (a surface scan is denser than that on its surface, which [`UniformGrid::fitted`]
/// corrects).
fn volume_spacing(points: &[P3], count: usize) -> f32 {
    let Some((lo, hi)) = crate::geometry::bounds(points) else {
        return 1e-5;
    };
    let extent = sub(hi, lo).map(|v| v.max(1e-4));
    let volume = extent[0] * extent[1] * extent[2];
    (volume / count.max(1) as f32).cbrt().max(1e-5)
}

/// Estimates unit normals by PCA over each point's `k` nearest neighbours (itself included;
/// `k` is raised to at least 3). Orientation: toward the viewpoint that measured the point when
/// the cloud has viewpoints ([`measuring_view`]); else the sign of the existing normals when
/// present; else away from the centroid. Non-finite points get a zero normal.
///
/// The neighbours come from a [`UniformGrid`] fitted for `k` (the same lists, in the same order,
/// as the kd-tree's, in about two thirds of its time); the points it cannot answer exactly ask
/// the kd-tree.
pub fn estimate_normals(cloud: &mut PointCloud, k: usize) {
    let k = k.max(3);
    let index = CloudIndex::new(&cloud.points);
    let all: Vec<usize> = (0..cloud.points.len()).collect();
    let points = &cloud.points;
    let count = index.len();
    let (near, exact) = if count > k {
        UniformGrid::fitted_for_k(points, volume_spacing(points, count), k)
            .nearest_indices_all(points, k)
    } else {
        (Vec::new(), vec![false; points.len()])
    };
    let neighbours = |i: usize| -> Vec<usize> {
        if exact[i] {
            near[i * k..(i + 1) * k]
                .iter()
                .map(|&j| j as usize)
                .collect()
        } else {
            index.nearest(&points[i], k)
        }
    };
    cloud.normals = Some(normals_with(cloud, &index, &all, neighbours));
}

/// [`estimate_normals`] for the points `which` only (detection needs normals at its sampled
/// contacts, not at every point). `index` must index `cloud.points`.
pub fn estimate_normals_at(
    cloud: &PointCloud,
    index: &CloudIndex,
    k: usize,
    which: &[usize],
) -> Vec<P3> {
    let k = k.max(3);
    normals_with(cloud, index, which, |i| index.nearest(&cloud.points[i], k))
}

/// The normals at `which` from the neighbour lists `neighbours` gives (see [`estimate_normals`]).
fn normals_with(
    cloud: &PointCloud,
    index: &CloudIndex,
    which: &[usize],
    neighbours: impl Fn(usize) -> Vec<usize> + Sync,
) -> Vec<P3> {
    let centroid = crate::geometry::mean(cloud.points.iter().copied().filter(is_finite3));
    let old = cloud
        .normals
        .as_ref()
        .filter(|n| n.len() == cloud.points.len());
    let points = &cloud.points;
    let viewpoints: Vec<P3> = cloud
        .viewpoints
        .iter()
        .copied()
        .filter(is_finite3)
        .collect();
    // Several views fused: which of them could have measured a point is read off their z-buffers.
    let views: Vec<ViewDepth> = if viewpoints.len() >= 2 {
        let spacing = cloud_spacing(points, index, None);
        viewpoints
            .iter()
            .map(|&eye| ViewDepth::new(eye, centroid, spacing, points))
            .collect()
    } else {
        Vec::new()
    };
    which
        .par_iter()
        .map(|&i| {
            let p = points[i];
            if !is_finite3(&p) {
                return [0.0; 3];
            }
            let nb: Vec<P3> = neighbours(i).into_iter().map(|j| points[j]).collect();
            let n = pca(&nb).1[2];
            let toward = if let Some(v) = measuring_view(&views, p, n) {
                sub(v, p)
            } else if let Some(v) = viewpoints
                .iter()
                .min_by(|a, b| dist2(**a, p).total_cmp(&dist2(**b, p)))
            {
                sub(*v, p)
            } else if let Some(o) = old {
                o[i]
            } else {
                sub(p, centroid)
            };
            oriented_toward(n, toward)
        })
        .collect()
}

/// Range tolerance of the visibility test in [`measuring_view`] (m): a measured point lies within
/// ~2σ of the true surface (σ ≈ 0.9 mm at 0.5 m for a D415-class sensor) and 1 mm voxels move it
/// by up to 0.9 mm: 3 mm, the detector's clearance for the same reasons. Walls thinner than this
/// look measured from both sides.
const VISIBILITY_TOLERANCE: f32 = 0.003;

/// The viewpoint that measured `p` in a fused cloud: a surface faces the camera that saw it. Of
/// the views from which `p` is not hidden behind observed surface (a camera behind the surface
/// meets the object's other side first), the one looking most squarely along the surface normal
/// `n`. The nearest viewpoint is no guide with opposing views: on rendered two-view clouds of the
/// thin tools, 40–46 % of the contact normals pointed into the part.
fn measuring_view(views: &[ViewDepth], p: P3, n: P3) -> Option<P3> {
    views
        .iter()
        .filter(|v| !v.hidden(p, VISIBILITY_TOLERANCE))
        .map(|v| {
            let d = sub(v.eye, p);
            (v.eye, dot(n, d).abs() / dot(d, d).sqrt().max(1e-9))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(eye, _)| eye)
}

/// The points with `min <= p <= max` on every axis (normals kept, viewpoints unchanged).
pub fn crop_box(cloud: &PointCloud, min: P3, max: P3) -> PointCloud {
    let keep: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| {
            let p = cloud.points[i];
            (0..3).all(|k| p[k] >= min[k] && p[k] <= max[k])
        })
        .collect();
    subset(cloud, &keep)
}

/// Points a RANSAC hypothesis is first scored on.
const RANSAC_PROBE: usize = 4096;
/// Hypotheses then counted on every point.
const RANSAC_FINALISTS: usize = 16;

/// Smallest share of a level support hypothesis' probed inliers whose normals lie within
/// [`FLAT_NORMAL_DEG`] of the plane's. A table's inliers are the table: flat. A camera at table
/// height sees the table only near itself (grazing incidence drops the rest), and a plane
/// pivoting on that strip, tilted a degree or two, takes the bottom 10–15 mm of the objects
/// half a metre away as inliers too, more of them than the table: their normals lie across the
/// plane (rendered views of the hammer and the screwdriver from table height, told up 2° off:
/// supports 2–19 mm above the table, half of each tool removed with it).
const MIN_FLAT_INLIERS: f32 = 0.8;
const FLAT_NORMAL_DEG: f32 = 30.0;
/// Neighbours of the normals used by the flatness test.
const FLAT_NORMAL_K: usize = 16;

/// Share of the `probe` points within `distance` of `plane` whose `normals` (one per probe
/// point, either sign) lie within [`FLAT_NORMAL_DEG`] of the plane's normal; 1 without inliers.
fn flat_share(
    points: &[P3],
    probe: &[usize],
    normals: &[P3],
    plane: [f32; 4],
    distance: f32,
) -> f32 {
    let cos = FLAT_NORMAL_DEG.to_radians().cos();
    let u = [plane[0], plane[1], plane[2]];
    let (mut inliers, mut flat) = (0usize, 0usize);
    for (&i, n) in probe.iter().zip(normals) {
        if signed_distance(plane, points[i]).abs() <= distance {
            inliers += 1;
            flat += (dot(*n, u).abs() >= cos) as usize;
        }
    }
    if inliers == 0 {
        1.0
    } else {
        flat as f32 / inliers as f32
    }
}

fn count_inliers(points: &[P3], idx: &[usize], plane: [f32; 4], distance: f32) -> usize {
    idx.iter()
        .filter(|&&i| signed_distance(plane, points[i]).abs() <= distance)
        .count()
}

/// Finds the dominant plane by RANSAC (`iterations` random 3-point hypotheses, deterministic per
/// `seed`; inliers within `distance`), refines it by a least-squares fit to its inliers, and
/// returns the cloud without those inliers and the plane `[a, b, c, d]` (`a x + b y + c z + d = 0`,
/// unit normal). The normal points toward the first viewpoint when there is one, else toward the
/// remaining points. Returns the finite points and `None` when no plane is found (fewer than 3
/// points, all collinear, `iterations == 0`, or `distance` not positive).
pub fn remove_plane_ransac(
    cloud: &PointCloud,
    distance: f32,
    iterations: usize,
    seed: u64,
) -> (PointCloud, Option<[f32; 4]>) {
    ransac_plane(cloud, distance, iterations, seed, None)
}

/// Which RANSAC hypotheses may be the table.
#[derive(Clone, Copy)]
enum Support {
    /// Normal within [`UP_TOLERANCE_DEG`] of `up`, at most `max_below` of the probed points
    /// below it.
    Level { up: P3, max_below: f32 },
    /// Any orientation, at most `max_behind` of the probed points on the far side from
    /// `viewpoint`: the camera cannot see through a table.
    Facing { viewpoint: P3, max_behind: f32 },
}

/// Largest share of the rest of the view that may lie behind a found support plane for it to be
/// a credible table: a table carries the scene and nothing stands behind it, while a face of the
/// object taken for the table (a view from table height, where the real table top returns
/// nothing) often has the object behind it. Not always: the hammer's handle face seen from table
/// height has the whole view in front of it and passes; [`carries_scene`] turns it down.
pub const MAX_BEHIND_SUPPORT: f32 = 0.25;

/// Whether a found support plane carries the scene: the centroid of the points more than `band`
/// (m) in front of `plane` (normal toward the camera), projected onto it, lies inside the convex
/// hull of the points within `band` of it. An object resting on a support has its centre of mass
/// over the support; a face of the object taken for the table (a view from table height, where
/// the real table top returns nothing) has the rest of the object beside it, not over it. The
/// hull is that of at most [`SUPPORT_HULL_POINTS`] inliers taken evenly (a hull a little inside
/// the true one). False without points in front of the plane or with fewer than 3 inliers.
pub fn carries_scene(points: &[P3], plane: [f32; 4], band: f32) -> bool {
    let n = [plane[0], plane[1], plane[2]];
    let u = any_perpendicular(n);
    let w = cross(n, u);
    let on_plane = |p: &P3| (dot(*p, u), dot(*p, w));
    let inliers: Vec<&P3> = (points.iter())
        .filter(|p| is_finite3(p) && signed_distance(plane, **p).abs() <= band)
        .collect();
    let step = inliers.len().div_ceil(SUPPORT_HULL_POINTS).max(1);
    let hull = convex_hull(inliers.iter().step_by(step).map(|p| on_plane(p)).collect());
    let in_front = |p: &P3| is_finite3(p) && signed_distance(plane, *p) > band;
    if hull.len() < 3 || !points.iter().any(in_front) {
        return false;
    }
    let (cu, cw) = on_plane(&mean(points.iter().copied().filter(|p| in_front(p))));
    margin_in(&hull, cu, cw) >= 0.0
}

/// Most inliers [`carries_scene`] takes the hull of: bounds the hull's sort, as a table seen from
/// above can hold most of a 300 k-pixel depth image.
pub const SUPPORT_HULL_POINTS: usize = 8192;

/// Share of `points` more than `band` (m) behind `plane` (normal toward the camera).
pub fn behind_share(points: &[P3], plane: [f32; 4], band: f32) -> f32 {
    let behind = points
        .iter()
        .filter(|&&p| signed_distance(plane, p) < -band)
        .count();
    behind as f32 / points.len().max(1) as f32
}

/// Smallest share of the dominant plane's inliers that a plane with the scene in front of it
/// must keep to replace it ([`remove_support_seen_from`]): it is the same table, without the
/// slice of the object; a floor seen past the table's edge shares none of them.
pub const MIN_SHARED_INLIERS: f32 = 0.5;

/// The table of a single view seen from `viewpoint` when the up direction is unknown. A camera
/// at table height sees the table top at grazing incidence, where a depth sensor returns almost
/// nothing but the strip in front of the object; the dominant plane ([`remove_plane_ransac`])
/// then pivots on that strip up through the object, with the object's lower part behind it. So
/// the table is RANSAC's plane with the most inliers among those with at most
/// [`BELOW_SUPPORT_SHARE`] of the points behind them, when it holds [`MIN_TABLE_SHARE`] of the
/// points, else such a plane with up to [`MAX_BELOW_LARGE_TABLE`] behind it that holds
/// [`MIN_LARGE_TABLE_SHARE`]; either only when it keeps [`MIN_SHARED_INLIERS`] of the dominant
/// plane's inliers (the same table: a floor past the table's edge, or the table under a face
/// the dominant plane took, shares none). Else the dominant plane. Returns the cloud without the
/// plane's inliers and the plane, its normal toward `viewpoint`.
pub fn remove_support_seen_from(
    cloud: &PointCloud,
    distance: f32,
    iterations: usize,
    seed: u64,
    viewpoint: P3,
) -> (PointCloud, Option<[f32; 4]>) {
    let (rest, dominant) = remove_plane_ransac(cloud, distance, iterations, seed);
    let dominant = dominant.map(|p| facing_the_viewer(p, &[viewpoint], &[]));
    let Some(plane) = dominant else {
        return (rest, None);
    };
    let on =
        |plane: [f32; 4], p: &P3| is_finite3(p) && signed_distance(plane, *p).abs() <= distance;
    let dominant_inliers: Vec<P3> = cloud
        .points
        .iter()
        .filter(|p| on(plane, p))
        .copied()
        .collect();
    let finite = cloud.points.iter().filter(|p| is_finite3(p)).count();
    let behind = (rest.points.iter())
        .filter(|&&p| signed_distance(plane, p) < -distance)
        .count() as f32;
    for (max_behind, share) in SUPPORT_TIERS {
        // The usual case, a table seen from above: the dominant plane is within the limits, and
        // the constrained search would find it again.
        if behind <= max_behind * finite as f32
            && dominant_inliers.len() as f32 >= share * finite as f32
        {
            return (rest, dominant);
        }
        let limit = Support::Facing {
            viewpoint,
            max_behind,
        };
        let (r, found) = ransac_plane(cloud, distance, iterations, seed, Some(limit));
        let Some(p) = found else { continue };
        let shared = dominant_inliers.iter().filter(|q| on(p, q)).count();
        if (finite - r.points.len()) as f32 >= share * finite as f32
            && shared as f32 >= MIN_SHARED_INLIERS * dominant_inliers.len() as f32
        {
            return (r, Some(facing_the_viewer(p, &[viewpoint], &[])));
        }
    }
    (rest, dominant)
}

/// Largest angle (°) between a table's normal and the given up direction: an IMU or a calibrated
/// camera mount knows gravity within a degree or two, and a table is level within a few more.
pub const UP_TOLERANCE_DEG: f32 = 10.0;
/// Smallest share of the points a level plane must hold to be taken for the table; with fewer (a
/// camera at table height sees no table top) the support is put under the scene instead.
pub const MIN_TABLE_SHARE: f32 = 0.05;
/// Share of the points that may lie below the support (by more than the inlier distance): it
/// carries the scene, so beneath it the camera sees only noise. A level slice through an object
/// seen from the side (a round bottom) holds as many points as the strip of table such a camera
/// sees, but has the object's lowest part below it; the fallback support goes under all but this
/// share (a lone noisy point does not set the table's height).
pub const BELOW_SUPPORT_SHARE: f32 = 0.01;
/// A level plane holding at least this share of the points is the table even with up to
/// [`MAX_BELOW_LARGE_TABLE`] of the view below it (a floor seen past its edge): no slice through
/// an object holds half the view.
pub const MIN_LARGE_TABLE_SHARE: f32 = 0.5;
/// See [`MIN_LARGE_TABLE_SHARE`]: a table carries the scene, so most of the view is on it.
pub const MAX_BELOW_LARGE_TABLE: f32 = 0.25;

/// The table searches' limits, tried in order: (largest share of the points below or behind
/// the plane, smallest share on it): a table with nothing under it, else one holding most of the
/// view with a floor or bin past its edge.
const SUPPORT_TIERS: [(f32, f32); 2] = [
    (BELOW_SUPPORT_SHARE, MIN_TABLE_SHARE),
    (MAX_BELOW_LARGE_TABLE, MIN_LARGE_TABLE_SHARE),
];

/// The table under a scene whose up direction (against gravity, any length) is known: the plane
/// with the most inliers among RANSAC's hypotheses whose normal lies within
/// [`UP_TOLERANCE_DEG`] of `up` (PCL's perpendicular-plane model) and with at most
/// [`BELOW_SUPPORT_SHARE`] of the points below them, when it holds at least [`MIN_TABLE_SHARE`]
/// of the points; else such a plane with up to [`MAX_BELOW_LARGE_TABLE`] below it (a bin or
/// floor past the table's edge) that holds [`MIN_LARGE_TABLE_SHARE`]; else the plane
/// perpendicular to `up` with [`BELOW_SUPPORT_SHARE`] of the points below it, on which the objects
/// rest. (A level floor past the table's edge that holds 5 % of the view is taken for the table:
/// crop it away.) Returns the cloud without the table's points (within `distance`; under the
/// lowest points, those beyond it too) and the plane, its normal along `up`; `None` for a zero or
/// non-finite `up` or a cloud without finite points.
pub fn remove_support_under(
    cloud: &PointCloud,
    distance: f32,
    iterations: usize,
    seed: u64,
    up: P3,
) -> (PointCloud, Option<[f32; 4]>) {
    let n = norm(up);
    if !(n.is_finite() && n > 0.0) {
        return (cloud.clone(), None);
    }
    let up = scale(up, 1.0 / n);
    let mut heights: Vec<f32> = cloud
        .points
        .iter()
        .filter(|p| is_finite3(p))
        .map(|&p| dot(up, p))
        .collect();
    let finite = heights.len();
    // A level table with nothing under it, else one holding most of the view (a bin or floor
    // may show past its edge).
    for (below, share) in SUPPORT_TIERS {
        let limit = Support::Level {
            up,
            max_below: below,
        };
        let (rest, found) = ransac_plane(cloud, distance, iterations, seed, Some(limit));
        if let Some(plane) = found {
            if (finite - rest.points.len()) as f32 >= share * finite as f32 {
                let plane = facing(plane, up);
                let table: Vec<P3> = (cloud.points.iter())
                    .filter(|p| is_finite3(p) && signed_distance(plane, **p).abs() <= distance)
                    .copied()
                    .collect();
                let plane = through_resting_contour(&table, &cloud.points, plane, distance);
                return (off_plane(cloud, plane, distance), Some(plane));
            }
        }
    }
    if heights.is_empty() {
        return (subset(cloud, &[]), None);
    }
    let k = ((heights.len() as f32 * BELOW_SUPPORT_SHARE) as usize).min(heights.len() - 1);
    let (_, &mut low, _) = heights.select_nth_unstable_by(k, f32::total_cmp);
    let plane = [up[0], up[1], up[2], -low];
    let plane = through_resting_contour(&[], &cloud.points, plane, distance);
    (above(cloud, plane, distance), Some(plane))
}

/// Cells (m) in which the lowest point of the objects is taken ([`through_resting_contour`]).
const CONTOUR_CELL: f32 = 0.01;
/// The fit's prior: how far (rad) the table may tilt from the plane it starts from (an IMU's
/// gravity is good to a degree or two), against the depth noise of one point (m, ~1 mm at
/// half a metre).
const TILT_PRIOR_RAD: f64 = 0.035;
const HEIGHT_NOISE_M: f64 = 0.001;

/// The table `plane` (normal up) refitted through the points seen on it (`table`) and the lowest
/// point of the `objects` in each [`CONTOUR_CELL`] within two `distance`s of it: the objects rest
/// on the table, so where they meet it is table too. It matters where the table's inliers do
/// not fix its tilt: a camera at table height sees only a strip of table near itself, half a
/// metre from the objects, or none, and a plane fitted to that strip, or put under the objects
/// square to an up 2° off, lay up to 6.6 mm below the true table under a bar lying there
/// (grippers then reached into the real table). Least squares of the heights with a prior on the
/// tilt ([`TILT_PRIOR_RAD`], [`HEIGHT_NOISE_M`]): points far apart fix it (the strip and the
/// contour half a metre away, or a contour along a bar), a table seen from above keeps its own,
/// and a direction no points span (across a bar's contour line) keeps the plane's.
fn through_resting_contour(
    table: &[P3],
    objects: &[P3],
    plane: [f32; 4],
    distance: f32,
) -> [f32; 4] {
    let u = [plane[0], plane[1], plane[2]];
    let e1 = normalize(crate::geometry::any_perpendicular(u));
    let e2 = cross(u, e1);
    let mut lowest: std::collections::BTreeMap<(i64, i64), (f32, P3)> = Default::default();
    for &p in objects.iter().filter(|p| is_finite3(p)) {
        let h = signed_distance(plane, p);
        if h.abs() > 2.0 * distance {
            continue;
        }
        let cell = (
            (dot(e1, p) / CONTOUR_CELL).floor() as i64,
            (dot(e2, p) / CONTOUR_CELL).floor() as i64,
        );
        let e = lowest.entry(cell).or_insert((h, p));
        if h < e.0 {
            *e = (h, p);
        }
    }
    let points: Vec<P3> = (table.iter().copied())
        .chain(lowest.values().map(|&(_, p)| p))
        .collect();
    if points.len() < 3 {
        return plane;
    }
    // Heights h = d + a x + b y over the plane's own axes, ridge on the tilt (a, b).
    let c = crate::geometry::mean(points.iter().copied());
    let ridge = (HEIGHT_NOISE_M / TILT_PRIOR_RAD).powi(2);
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for p in &points {
        let q = sub(*p, c);
        let v = nalgebra::Vector3::new(1.0, dot(e1, q) as f64, dot(e2, q) as f64);
        m += v * v.transpose();
        r += v * dot(u, q) as f64;
    }
    m[(1, 1)] += ridge;
    m[(2, 2)] += ridge;
    let Some(x) = m.lu().solve(&r) else {
        return plane;
    };
    let n = sub(u, add(scale(e1, x[1] as f32), scale(e2, x[2] as f32)));
    let len = norm(n);
    let refit = [n[0], n[1], n[2], -dot(n, c) - x[0] as f32].map(|v| v / len);
    if refit.iter().all(|v| v.is_finite()) {
        refit
    } else {
        plane
    }
}

/// `plane` (unit normal) turned so that its normal has a positive component along `dir`.
fn facing(plane: [f32; 4], dir: P3) -> [f32; 4] {
    if dot([plane[0], plane[1], plane[2]], dir) < 0.0 {
        plane.map(|v| -v)
    } else {
        plane
    }
}

/// The finite points of `cloud` more than `distance` from `plane` (unit normal) on its normal's
/// side: what is left when a table and everything beyond it are removed.
fn above(cloud: &PointCloud, plane: [f32; 4], distance: f32) -> PointCloud {
    let keep: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| {
            is_finite3(&cloud.points[i]) && signed_distance(plane, cloud.points[i]) > distance
        })
        .collect();
    subset(cloud, &keep)
}

/// The finite points of `cloud` more than `distance` from `plane` (unit normal), either side:
/// the cloud without the plane's inliers.
fn off_plane(cloud: &PointCloud, plane: [f32; 4], distance: f32) -> PointCloud {
    let keep: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| {
            is_finite3(&cloud.points[i]) && signed_distance(plane, cloud.points[i]).abs() > distance
        })
        .collect();
    subset(cloud, &keep)
}

/// [`remove_plane_ransac`]; with a `support` limit, hypotheses outside it are passed over (they
/// still take their random draws).
fn ransac_plane(
    cloud: &PointCloud,
    distance: f32,
    iterations: usize,
    seed: u64,
    support: Option<Support>,
) -> (PointCloud, Option<[f32; 4]>) {
    let min_cos = UP_TOLERANCE_DEG.to_radians().cos();
    let pts = &cloud.points;
    let finite: Vec<usize> = (0..pts.len()).filter(|&i| is_finite3(&pts[i])).collect();
    if finite.len() < 3 || iterations == 0 || !(distance.is_finite() && distance > 0.0) {
        return (subset(cloud, &finite), None);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = finite.len();
    // Hypotheses are ranked by their inliers among a fixed random subset (counting all points for
    // each of hundreds of hypotheses cost 10–20× more); the best few of them are then counted on
    // every point, so the winner is the full-count winner unless it ranked below the finalists on
    // the subset. The subset has its own random stream: the hypotheses are those of a full count.
    let probe: Vec<usize> = if n <= RANSAC_PROBE {
        finite.clone()
    } else {
        let mut probe_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
        (0..RANSAC_PROBE)
            .map(|_| finite[probe_rng.gen_range(0..n)])
            .collect()
    };
    // A level support's inliers must be flat ([`MIN_FLAT_INLIERS`]): normals at the probe.
    let probe_normals = matches!(support, Some(Support::Level { .. }))
        .then(|| estimate_normals_at(cloud, &CloudIndex::new(pts), FLAT_NORMAL_K, &probe));
    let flat = |plane: [f32; 4]| {
        probe_normals
            .as_ref()
            .is_none_or(|ns| flat_share(pts, &probe, ns, plane, distance) >= MIN_FLAT_INLIERS)
    };
    let mut hypotheses: Vec<([f32; 4], usize)> = Vec::new();
    for _ in 0..iterations {
        let a = finite[rng.gen_range(0..n)];
        let b = finite[rng.gen_range(0..n)];
        let c = finite[rng.gen_range(0..n)];
        let nrm = cross(sub(pts[b], pts[a]), sub(pts[c], pts[a]));
        let len = norm(nrm);
        if len.is_nan() || len <= 1e-12 || !len.is_finite() {
            continue;
        }
        let u = scale(nrm, 1.0 / len);
        let plane = [u[0], u[1], u[2], -dot(u, pts[a])];
        let below_share = |plane: [f32; 4]| {
            let below = probe
                .iter()
                .filter(|&&i| signed_distance(plane, pts[i]) < -distance)
                .count();
            below as f32 / probe.len() as f32
        };
        let allowed = match support {
            // Level, with the scene standing on it.
            Some(Support::Level { up, max_below }) => {
                dot(u, up).abs() >= min_cos
                    && below_share(facing(plane, up)) <= max_below
                    && flat(plane)
            }
            // The scene in front of it.
            Some(Support::Facing {
                viewpoint,
                max_behind,
            }) => below_share(facing(plane, sub(viewpoint, pts[a]))) <= max_behind,
            None => true,
        };
        if !allowed {
            continue;
        }
        hypotheses.push((plane, count_inliers(pts, &probe, plane, distance)));
    }
    // Finalists: the best on the subset (a stable sort keeps the drawing order among equals).
    let mut order: Vec<usize> = (0..hypotheses.len()).collect();
    order.sort_by(|&i, &j| hypotheses[j].1.cmp(&hypotheses[i].1));
    order.truncate(RANSAC_FINALISTS);
    order.sort_unstable();
    let mut best: Option<([f32; 4], usize)> = None;
    for i in order {
        let plane = hypotheses[i].0;
        let cnt = count_inliers(pts, &finite, plane, distance);
        if best.is_none_or(|(_, b)| cnt > b) {
            best = Some((plane, cnt));
        }
    }
    let Some((mut plane, cnt)) = best else {
        return (subset(cloud, &finite), None);
    };
    let on = |plane: [f32; 4], p: P3| signed_distance(plane, p).abs() <= distance;
    // Least-squares refinement on the inliers; keep it only if it does not lose inliers.
    let inl: Vec<P3> = finite
        .iter()
        .map(|&i| pts[i])
        .filter(|&p| on(plane, p))
        .collect();
    if inl.len() >= 3 {
        let (c, axes) = pca(&inl);
        let u = axes[2];
        let refined = [u[0], u[1], u[2], -dot(u, c)];
        if refined.iter().all(|v| v.is_finite())
            && count_inliers(pts, &finite, refined, distance) >= cnt
            && flat(refined)
        {
            plane = refined;
        }
    }
    let rest = off_plane(cloud, plane, distance);
    let plane = facing_the_viewer(plane, &cloud.viewpoints, &rest.points);
    (rest, Some(plane))
}

/// Signed distance of `p` from the plane `[a, b, c, d]` (unit normal).
pub fn signed_distance(plane: [f32; 4], p: P3) -> f32 {
    dot([plane[0], plane[1], plane[2]], p) + plane[3]
}

/// `plane` (unit normal) turned so that its normal points toward the first finite viewpoint, else
/// toward the mean of the finite `points`; unchanged when there is neither.
fn facing_the_viewer(plane: [f32; 4], viewpoints: &[P3], points: &[P3]) -> [f32; 4] {
    let toward = match viewpoints.iter().find(|v| is_finite3(v)) {
        Some(v) => signed_distance(plane, *v),
        None => {
            let finite: Vec<P3> = points.iter().filter(|p| is_finite3(p)).copied().collect();
            if finite.is_empty() {
                return plane;
            }
            signed_distance(plane, crate::geometry::mean(finite))
        }
    };
    if toward < 0.0 {
        plane.map(|v| -v)
    } else {
        plane
    }
}

/// The table the user knows (`[a, b, c, d]`, `a x + b y + c z + d = 0`, any scale): its normal made
/// unit and turned toward the first viewpoint (else toward the points), and the cloud without the
/// points within `distance` of it or beyond it. For views where RANSAC cannot find the table, such
/// as a camera at table height that gets no return from the table top. `None` for a plane with a
/// zero or non-finite normal.
pub fn remove_given_plane(
    cloud: &PointCloud,
    plane: [f32; 4],
    distance: f32,
) -> Option<(PointCloud, [f32; 4])> {
    let n = norm([plane[0], plane[1], plane[2]]);
    if !(n.is_finite() && n > 0.0 && plane[3].is_finite()) {
        return None;
    }
    let plane = facing_the_viewer(plane.map(|v| v / n), &cloud.viewpoints, &cloud.points);
    Some((above(cloud, plane, distance), plane))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::{load_cloud, load_pcd, sample_mesh, tests::data, LoadOptions, Units};

    /// Points on the axis-aligned box `[lo, hi]`'s grid of `step` (m).
    fn block(lo: P3, hi: P3, step: f32) -> Vec<P3> {
        let n = |k: usize| ((hi[k] - lo[k]) / step).round() as usize + 1;
        let mut v = Vec::new();
        for i in 0..n(0) {
            for j in 0..n(1) {
                for k in 0..n(2) {
                    let at = |a: usize, t: usize| lo[a] + t as f32 * step;
                    v.push([at(0, i), at(1, j), at(2, k)]);
                }
            }
        }
        v
    }

    #[test]
    fn a_table_carries_the_block_on_it_and_a_face_of_a_hammer_does_not_carry_its_head() {
        // A 30 cm table at z = 0 with a 4 cm block in its middle.
        let mut scene = block([-0.15, -0.15, 0.0], [0.15, 0.15, 0.0], 0.005);
        scene.extend(block([-0.02, -0.02, 0.01], [0.02, 0.02, 0.05], 0.005));
        assert!(carries_scene(&scene, [0.0, 0.0, 1.0, 0.0], 0.003));
        // Seen from table height along -x, a handle's face (x = 0, 20 cm long, 2 cm high) is
        // the largest plane; the head stands beside its end and in front of it. Its centre
        // is not over the face: the face is no table.
        let mut hammer = block([0.0, -0.1, 0.0], [0.0, 0.1, 0.02], 0.002);
        hammer.extend(block([0.01, 0.1, 0.0], [0.03, 0.14, 0.04], 0.002));
        let face = [1.0, 0.0, 0.0, 0.0];
        assert!(behind_share(&hammer, face, 0.003) <= MAX_BEHIND_SUPPORT);
        assert!(!carries_scene(&hammer, face, 0.003));
        // Nothing in front of the plane, or too few inliers: nothing is carried.
        assert!(!carries_scene(&scene[..3721], [0.0, 0.0, 1.0, 0.0], 0.003));
        assert!(!carries_scene(&scene, [0.0, 0.0, 1.0, -0.5], 0.003));
    }

    #[test]
    fn a_known_up_takes_the_horizontal_plane_over_a_larger_wall_or_the_lowest_points() {
        // A 2 × 2 cm² table at z = 0 in front of a 4 × 4 cm² wall at x = 0.05: RANSAC alone
        // takes the wall; told up (+z, any length), the table.
        let mut pts = grid_plane(20, 0.001, 0.0);
        for i in 0..40 {
            for j in 0..40 {
                pts.push([0.05, i as f32 * 0.001, 0.001 + j as f32 * 0.001]);
            }
        }
        let c = PointCloud {
            viewpoints: vec![[-0.5, 0.0, 0.3]],
            ..cloud(pts.clone())
        };
        let wall = remove_plane_ransac(&c, 0.0005, 200, 1).1.unwrap();
        assert!(wall[0].abs() > 0.99, "{wall:?}");
        let (rest, table) = remove_support_under(&c, 0.0005, 200, 1, [0.0, 0.0, 2.0]);
        let table = table.unwrap();
        assert!(table[2] > 0.99 && table[3].abs() < 1e-4, "{table:?}");
        assert_eq!(rest.points.len(), 1600);
        // Without the table no horizontal plane holds 5 % of the points: the support goes under
        // the lowest 1 % (the wall's bottom row, at z = 1 mm), and that row goes with it.
        let c = PointCloud {
            points: pts[400..].to_vec(),
            ..c
        };
        let (rest, under) = remove_support_under(&c, 0.0005, 200, 1, [0.0, 0.0, 1.0]);
        let under = under.unwrap();
        assert_eq!(under, [0.0, 0.0, 1.0, -0.001]);
        assert_eq!(rest.points.len(), 1560);
        assert!(remove_support_under(&c, 0.0005, 200, 1, [0.0; 3])
            .1
            .is_none());
        // A table filling most of the view, with a bin's wall seen past its edge down to 30 cm
        // below (16 % of the view below the table, no level plane in it): still the table.
        let mut pts = grid_plane(40, 0.001, 0.0);
        pts.extend((0..300).map(|i| {
            [
                0.05,
                (i % 15) as f32 * 0.001,
                -0.01 - (i / 15) as f32 * 0.01,
            ]
        }));
        let c = PointCloud {
            viewpoints: vec![[0.0, 0.0, 0.5]],
            ..cloud(pts)
        };
        let (rest, table) = remove_support_under(&c, 0.0005, 200, 1, [0.0, 0.0, 1.0]);
        assert!(table.unwrap()[3].abs() < 1e-4, "{table:?}");
        assert_eq!(rest.points.len(), 300);
    }

    fn grid_plane(n: usize, spacing: f32, z: f32) -> Vec<P3> {
        let mut v = Vec::new();
        for i in 0..n {
            for j in 0..n {
                v.push([i as f32 * spacing, j as f32 * spacing, z]);
            }
        }
        v
    }

    fn cloud(points: Vec<P3>) -> PointCloud {
        PointCloud {
            points,
            normals: None,
            viewpoints: Vec::new(),
        }
    }

    #[test]
    fn knn_matches_brute_force_and_survives_duplicates() {
        // An exact axis-aligned plane and 100 copies of one point: kiddo's plain tree would panic.
        let mut pts = grid_plane(40, 0.01, 0.0);
        pts.extend(std::iter::repeat_n([0.5, 0.5, 0.5], 100));
        pts.push([f32::NAN, 0.0, 0.0]);
        let knn = CloudIndex::new(&pts);
        assert_eq!(knn.len(), pts.len() - 1);
        for q in [[0.105, 0.2, 0.01], [0.5, 0.5, 0.49], [-1.0, 2.0, 3.0]] {
            let got = knn.nearest_with_distances(&q, 7);
            let mut brute: Vec<f32> = pts
                .iter()
                .filter(|p| is_finite3(p))
                .map(|p| dist2(*p, q))
                .collect();
            brute.sort_by(f32::total_cmp);
            let gd: Vec<f32> = got.iter().map(|g| g.1).collect();
            assert_eq!(gd, brute[..7].to_vec());
        }
        assert_eq!(knn.nearest(&[0.5; 3], 150).len(), 150);
    }

    /// The plain voxel grid: a hash map from voxel to its running sums, point by point.
    fn reference_voxels(cloud: &PointCloud, voxel: f32) -> PointCloud {
        let mut slot: rustc_hash::FxHashMap<[i64; 3], usize> = Default::default();
        let mut acc: Vec<([f64; 3], [f64; 3], usize)> = Vec::new();
        let normals = cloud.normals.as_ref();
        for (i, p) in cloud
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| is_finite3(p))
        {
            let key = p.map(|v| (v as f64 / voxel as f64).floor() as i64);
            let s = *slot.entry(key).or_insert_with(|| {
                acc.push(([0.0; 3], [0.0; 3], 0));
                acc.len() - 1
            });
            for k in 0..3 {
                acc[s].0[k] += p[k] as f64;
                if let Some(n) = normals {
                    acc[s].1[k] += n[i][k] as f64;
                }
            }
            acc[s].2 += 1;
        }
        PointCloud {
            points: acc
                .iter()
                .map(|(s, _, c)| s.map(|v| (v / *c as f64) as f32))
                .collect(),
            normals: normals.map(|_| {
                acc.iter()
                    .map(|(_, n, _)| normalize(n.map(|v| v as f32)))
                    .collect()
            }),
            viewpoints: cloud.viewpoints.clone(),
        }
    }

    #[test]
    fn sorted_voxels_equal_the_hash_map_reference_bit_for_bit() {
        // A noisy sheet with normals, a non-finite point, points on voxel boundaries, and far
        // points, shuffled so voxels are met out of order.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pts: Vec<P3> = (0..20_000)
            .map(|_| {
                [
                    rng.gen_range(-0.05..0.05),
                    rng.gen_range(-0.05..0.05),
                    rng.gen_range(-0.002..0.002),
                ]
            })
            .collect();
        pts.extend([[0.002, 0.003, 0.0], [f32::NAN, 0.0, 0.0], [5.0, -7.0, 1.0]]);
        let normals = pts.iter().map(|p| normalize([p[0], p[1], 1.0])).collect();
        let c = PointCloud {
            points: pts,
            normals: Some(normals),
            viewpoints: vec![[0.0, 0.0, 1.0]],
        };
        // A point 3 km away: keys too far apart to pack, the triples are sorted instead.
        let mut far = c.clone();
        far.points.push([3000.0, 0.0, 0.0]);
        far.normals.as_mut().unwrap().push([0.0, 0.0, 1.0]);
        for c in [&c, &far] {
            for voxel in [0.0005, 0.001, 0.003, 0.02] {
                let got = voxel_downsample(c, voxel);
                let want = reference_voxels(c, voxel);
                assert!(got.points.len() > 1, "{voxel}");
                assert!(got == want, "voxel {voxel}: other points or order");
            }
        }
    }

    #[test]
    fn voxel_downsample_dense_plane() {
        // 100 × 100 points over [0, 0.099]² with 1 mm spacing; 1 cm voxels → 10 × 10 cells.
        // Points sit at voxel centres' offsets 0.0005 so no point lies on a boundary.
        let mut pts = grid_plane(100, 0.001, 0.0);
        for p in &mut pts {
            p[0] += 0.0005;
            p[1] += 0.0005;
            p[2] = 0.005;
        }
        let mut c = cloud(pts);
        c.normals = Some(vec![[0.0, 0.0, 2.0]; c.points.len()]);
        let d = voxel_downsample(&c, 0.01);
        assert_eq!(d.points.len(), 100);
        let first = d.points[0];
        assert!(
            (first[0] - 0.005).abs() < 1e-6 && (first[1] - 0.005).abs() < 1e-6,
            "{first:?}"
        );
        assert!(d.normals.unwrap().iter().all(|n| *n == [0.0, 0.0, 1.0]));
        assert_eq!(voxel_downsample(&c, 0.0).points.len(), 10_000);
        assert_eq!(voxel_downsample(&c, 1.0).points.len(), 1);
    }

    #[test]
    fn outliers_removed() {
        let mut pts = grid_plane(30, 0.002, 0.0);
        let far = [[1.0, 1.0, 1.0], [-0.5, 0.2, 0.3], [0.03, 0.03, 0.4]];
        pts.extend(far);
        let c = remove_statistical_outliers(&cloud(pts), 8, 1.0);
        assert_eq!(c.points.len(), 900);
        assert!(far.iter().all(|f| !c.points.contains(f)));
        assert_eq!(
            remove_statistical_outliers(&cloud(vec![[0.0; 3]]), 8, 1.0)
                .points
                .len(),
            1
        );
    }

    /// The statistic by one kd-tree query per point: what [`remove_statistical_outliers`] computed
    /// before the grid, kept as its reference.
    fn reference_outliers(cloud: &PointCloud, k: usize, std_ratio: f32) -> Vec<P3> {
        let knn = CloudIndex::new(&cloud.points);
        let mean_d: Vec<f64> = (0..cloud.points.len())
            .map(|i| {
                let nb = knn.nearest_with_distances(&cloud.points[i], k + 1);
                let ds: Vec<f64> = nb
                    .iter()
                    .filter(|(j, _)| *j != i)
                    .take(k)
                    .map(|(_, d2)| (*d2 as f64).sqrt())
                    .collect();
                ds.iter().sum::<f64>() / ds.len() as f64
            })
            .collect();
        let n = mean_d.len() as f64;
        let mu = mean_d.iter().sum::<f64>() / n;
        let var = mean_d.iter().map(|d| (d - mu) * (d - mu)).sum::<f64>() / (n - 1.0);
        let limit = mu + std_ratio as f64 * var.sqrt();
        (0..cloud.points.len())
            .filter(|&i| mean_d[i] <= limit)
            .map(|i| cloud.points[i])
            .collect()
    }

    /// The grid-based outlier removal keeps exactly the points the kd-tree reference keeps, on
    /// real scans (as `detect` preprocesses them: 1 mm voxels, then k = 16, ratio 2.5) and on a
    /// sheet with far outliers.
    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn grid_outlier_removal_equals_the_kd_tree_reference() {
        let mut clouds: Vec<(String, PointCloud)> = [
            "scenes/gpd/table_mug.pcd",
            "scenes/gpd/krylon.pcd",
            "scenes/graspnet6dof_mustard/object_pc.npy",
            "meshes/ycb/003_cracker_box.ply",
        ]
        .iter()
        .map(|rel| {
            let c = load_cloud(&data(rel), &LoadOptions::default()).unwrap().0;
            (rel.to_string(), voxel_downsample(&c, 0.001))
        })
        .collect();
        let mut sheet = grid_plane(150, 0.001, 0.0);
        sheet.extend([[1.0, 1.0, 1.0], [0.05, 0.05, 0.02], [0.2, -0.1, 0.0]]);
        clouds.push(("sheet".into(), cloud(sheet)));
        for (name, c) in &clouds {
            let got = remove_statistical_outliers(c, 16, 2.5).points;
            let want = reference_outliers(c, 16, 2.5);
            assert_eq!(got.len(), want.len(), "{name}");
            assert!(got == want, "{name}: other points kept");
            assert!(want.len() < c.points.len(), "{name}: nothing removed");
        }
    }

    /// Normals from the grid's neighbour lists are the kd-tree's, bit for bit, on real scans
    /// (1 mm voxels, k = 30 as `detect` uses) and on a synthetic sheet with outliers.
    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn grid_normals_equal_the_kd_tree_normals() {
        let mut clouds: Vec<(String, PointCloud)> = [
            "scenes/gpd/table_mug.pcd",
            "scenes/gpd/krylon.pcd",
            "scenes/graspnet6dof_mustard/object_pc.npy",
            "meshes/ycb/003_cracker_box.ply",
        ]
        .iter()
        .map(|rel| {
            let mut c = load_cloud(&data(rel), &LoadOptions::default()).unwrap().0;
            c.normals = None;
            (rel.to_string(), voxel_downsample(&c, 0.001))
        })
        .collect();
        let mut sheet = grid_plane(150, 0.001, 0.0);
        sheet.extend([[1.0, 1.0, 1.0], [0.05, 0.05, 0.02], [f32::NAN, 0.0, 0.0]]);
        clouds.push(("sheet".into(), cloud(sheet)));
        for (name, c) in &clouds {
            let mut grid = c.clone();
            estimate_normals(&mut grid, 30);
            let index = CloudIndex::new(&c.points);
            let all: Vec<usize> = (0..c.points.len()).collect();
            let tree = estimate_normals_at(c, &index, 30, &all);
            let got = grid.normals.unwrap();
            let differ = got.iter().zip(&tree).filter(|(a, b)| a != b).count();
            assert_eq!(
                differ,
                0,
                "{name}: {differ} of {} normals differ",
                tree.len()
            );
        }
    }

    #[test]
    fn fused_normals_face_the_view_that_measured_them_not_the_nearest() {
        // A 60 mm cube's −x and +x faces, seen by a camera 0.2 m to the −x side and one 1 m to
        // the +x side: every point is nearer the first, but the +x face only the second can see.
        let mut c = PointCloud {
            points: crate::cloud::view_depth::cube_faces_along_x(),
            normals: None,
            viewpoints: vec![[-0.2, 0.0, 0.0], [1.0, 0.0, 0.0]],
        };
        estimate_normals(&mut c, 16);
        let n = c.normals.as_ref().unwrap();
        for (p, n) in c.points.iter().zip(n) {
            assert!(n[0] * p[0].signum() > 0.9, "{p:?}: {n:?}");
        }
        // One viewpoint: no z-buffer, the nearest (only) viewpoint orients.
        c.viewpoints.truncate(1);
        estimate_normals(&mut c, 16);
        assert!(c.normals.as_ref().unwrap().iter().all(|n| n[0] < -0.9));
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn normals_sphere_and_viewpoint() {
        let mesh = crate::cloud::io::tests::sphere(3, false);
        let s = sample_mesh(&mesh, 2000, 5).unwrap();
        // No viewpoint, no normals: away from the centroid.
        let mut c = cloud(s.points.clone());
        estimate_normals(&mut c, 12);
        let ns = c.normals.as_ref().unwrap();
        let good = c
            .points
            .iter()
            .zip(ns)
            .filter(|(p, n)| dot(normalize(**p), **n) > 0.9)
            .count();
        assert!(good > 1950, "{good}");
        // Existing normals keep their sign (here: all inward).
        let mut c = cloud(s.points.clone());
        c.normals = Some(
            s.normals
                .as_ref()
                .unwrap()
                .iter()
                .map(|n| scale(*n, -1.0))
                .collect(),
        );
        estimate_normals(&mut c, 12);
        let inward = c
            .points
            .iter()
            .zip(c.normals.as_ref().unwrap())
            .filter(|(p, n)| dot(**p, **n) < 0.0)
            .count();
        assert!(inward > 1950, "{inward}");
        // A plane at z = 1 seen from the origin: normals point to -z, toward the camera.
        let mut c = cloud(grid_plane(20, 0.01, 1.0));
        c.viewpoints = vec![[0.0; 3]];
        estimate_normals(&mut c, 8);
        assert!(c.normals.unwrap().iter().all(|n| n[2] < -0.999));
        // Real scan: GPD table_mug (camera frame) normals face the camera.
        let mut t = load_pcd(data("scenes/gpd/table_mug.pcd")).unwrap();
        t = voxel_downsample(&t, 0.01);
        estimate_normals(&mut t, 10);
        let ns = t.normals.as_ref().unwrap();
        assert!(t.points.iter().zip(ns).all(|(p, n)| dot(*p, *n) <= 0.0));
    }

    #[test]
    fn crop_keeps_inside() {
        let mut c = cloud(vec![
            [0.0; 3],
            [1.0, 1.0, 1.0],
            [0.5, 0.5, 0.5],
            [2.0, 0.0, 0.0],
        ]);
        c.normals = Some(vec![[0.0, 0.0, 1.0]; 4]);
        let k = crop_box(&c, [0.0; 3], [1.0; 3]);
        assert_eq!(k.points, vec![[0.0; 3], [1.0, 1.0, 1.0], [0.5, 0.5, 0.5]]);
        assert_eq!(k.normals.unwrap().len(), 3);
    }

    #[test]
    fn seen_from_the_camera_a_floor_past_the_table_is_not_the_table() {
        // Camera at the origin looking down +z: a 50 cm table at 0.8 m with a box on it, and a
        // floor at 1.5 m past its edge holding 13 % of the points, behind the table and in front
        // of nothing. The floor passes the "scene in front of it" limit, but shares none of the
        // dominant plane's inliers: the table stays the table.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pts: Vec<P3> = (0..4000)
            .map(|_| [rng.gen_range(-0.25..0.25), rng.gen_range(-0.25..0.25), 0.8])
            .collect();
        pts.extend((0..600).map(|_| [rng.gen_range(0.3..0.5), rng.gen_range(-0.25..0.25), 1.5]));
        pts.extend((0..300).map(|_| {
            let z = rng.gen_range(0.74..0.79);
            [rng.gen_range(-0.02..0.02), rng.gen_range(-0.02..0.02), z]
        }));
        let mut c = cloud(pts);
        c.viewpoints = vec![[0.0; 3]];
        let (_, plane) = remove_support_seen_from(&c, 0.005, 200, 1, [0.0; 3]);
        let plane = plane.expect("plane");
        assert!(
            plane[2] < -0.999 && (plane[3] - 0.8).abs() < 0.003,
            "{plane:?}"
        );
        // Without the floor, the same.
        c.points.retain(|p| p[2] < 1.0);
        let (rest, plane) = remove_support_seen_from(&c, 0.005, 200, 1, [0.0; 3]);
        assert!((plane.unwrap()[3] - 0.8).abs() < 0.003);
        assert_eq!(rest.points.len(), 300);
    }

    #[test]
    fn ransac_removes_table_keeps_object() {
        // A noisy 50 cm table at z = 0.8 (camera looking down +z) and a 4 cm box of points on it.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut pts: Vec<P3> = (0..4000)
            .map(|_| {
                [
                    rng.gen_range(-0.25..0.25),
                    rng.gen_range(-0.25..0.25),
                    0.8 + rng.gen_range(-0.002..0.002),
                ]
            })
            .collect();
        let object: Vec<P3> = (0..600)
            .map(|_| {
                [
                    rng.gen_range(-0.02..0.02),
                    rng.gen_range(-0.02..0.02),
                    rng.gen_range(0.74..0.79),
                ]
            })
            .collect();
        pts.extend(&object);
        let mut c = cloud(pts);
        c.viewpoints = vec![[0.0; 3]];
        let (rest, plane) = remove_plane_ransac(&c, 0.005, 200, 1);
        let plane = plane.expect("plane");
        assert!(plane[2] < -0.999, "{plane:?}"); // normal toward the camera
        assert!((plane[3] - 0.8).abs() < 0.003, "{plane:?}");
        assert!(
            rest.points.len() >= 550 && rest.points.len() <= 600,
            "{}",
            rest.points.len()
        );
        assert!(rest.points.iter().all(|p| p[2] < 0.795));
        // Degenerate inputs.
        assert!(remove_plane_ransac(&cloud(vec![[0.0; 3]; 2]), 0.01, 10, 0)
            .1
            .is_none());
        let line: Vec<P3> = (0..10).map(|i| [i as f32, 0.0, 0.0]).collect();
        assert!(remove_plane_ransac(&cloud(line), 0.01, 10, 0).1.is_none());
        // Deterministic per seed.
        assert_eq!(
            remove_plane_ransac(&c, 0.005, 50, 4),
            remove_plane_ransac(&c, 0.005, 50, 4)
        );
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn ransac_on_real_table_scene() {
        let (c, _) = load_cloud(
            &data("scenes/gpd/table_mug.pcd"),
            &LoadOptions {
                units: Units::Metres,
                ..Default::default()
            },
        )
        .unwrap();
        let c = voxel_downsample(&c, 0.005);
        let (rest, plane) = remove_plane_ransac(&c, 0.01, 300, 0);
        assert!(plane.is_some());
        assert!(
            rest.points.len() < c.points.len() / 2,
            "{} of {}",
            rest.points.len(),
            c.points.len()
        );
        assert!(!rest.points.is_empty());
    }
    #[test]
    fn a_given_plane_removes_its_points_and_those_beyond_it_and_faces_the_camera() {
        let cloud = PointCloud {
            points: vec![
                [0.0, 0.0, 0.002], // on the table (within 5 mm)
                [0.0, 0.0, -0.02], // under it
                [0.0, 0.0, 0.03],  // an object
                [0.1, 0.0, 0.006], // just above the band
            ],
            normals: None,
            viewpoints: vec![[0.0, -0.5, 0.3]],
        };
        // Given upside down and at another scale: turned toward the camera and made unit.
        let (c, p) = remove_given_plane(&cloud, [0.0, 0.0, -2.0, 0.0], 0.005).unwrap();
        assert_eq!(p, [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(c.points, vec![[0.0, 0.0, 0.03], [0.1, 0.0, 0.006]]);
        assert!(remove_given_plane(&cloud, [0.0, 0.0, 0.0, 1.0], 0.005).is_none());
        assert!(remove_given_plane(&cloud, [0.0, f32::NAN, 1.0, 0.0], 0.005).is_none());
    }
}
