//! A uniform grid over a cloud for exact k-nearest-neighbour queries on evenly spread points (a
//! voxelised scan), where it answers a query from the 27 cells around the query point instead of
//! descending a kd-tree: the statistical outlier removal asks one such query for every point.
//!
//! Exactness: every point outside the 3 × 3 × 3 block of cells around the query's cell is more
//! than one cell edge away from the query. So when the `k`-th nearest point found in the block
//! lies within one edge, it is the true `k`-th nearest; otherwise
//! [`UniformGrid::nearest_distances_all`] says so and the caller asks the kd-tree
//! ([`super::index::CloudIndex`]).
use crate::geometry::{dot, sub, P3};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Occupied cells hold about this many points once the edge is fitted ([`UniformGrid::fitted`]):
/// on a surface, the disc of radius one edge then holds π · 10 ≈ 31 points, enough for the
/// 16 neighbours of the outlier statistic with margin.
const POINTS_PER_CELL: f32 = 10.0;

pub struct UniformGrid {
    edge: f32,
    /// Point indices, grouped by cell.
    order: Vec<u32>,
    /// Cell → its range in `order`.
    cells: FxHashMap<[i32; 3], (u32, u32)>,
}

fn cell_of(p: &P3, edge: f32) -> [i32; 3] {
    p.map(|v| (v / edge).floor() as i32)
}

impl UniformGrid {
    /// A grid of cells of edge `edge` over the finite points of `points`.
    pub fn new(points: &[P3], edge: f32) -> Self {
        let mut keyed: Vec<([i32; 3], u32)> = points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.iter().all(|v| v.is_finite()))
            .map(|(i, p)| (cell_of(p, edge), i as u32))
            .collect();
        keyed.sort_unstable();
        let mut cells = FxHashMap::default();
        cells.reserve(keyed.len() / 4);
        let mut start = 0;
        while start < keyed.len() {
            let key = keyed[start].0;
            let mut end = start + 1;
            while end < keyed.len() && keyed[end].0 == key {
                end += 1;
            }
            cells.insert(key, (start as u32, end as u32));
            start = end;
        }
        Self {
            edge,
            order: keyed.into_iter().map(|(_, i)| i).collect(),
            cells,
        }
    }

    /// A grid whose edge is fitted to the cloud's density: a first grid of edge `guess`, then the
    /// edge rescaled so that the median occupied cell holds about [`POINTS_PER_CELL`] points
    /// (on a surface the count grows with the square of the edge).
    /// Up to three rescalings, as a guess far off the density needs more than one.
    pub fn fitted(points: &[P3], guess: f32) -> Self {
        let mut grid = Self::new(points, guess);
        for _ in 0..3 {
            let mut counts: Vec<u32> = grid.cells.values().map(|(a, b)| b - a).collect();
            if counts.is_empty() {
                break;
            }
            let mid = counts.len() / 2;
            let median = *counts.select_nth_unstable(mid).1 as f32;
            let edge = grid.edge * (POINTS_PER_CELL / median).sqrt();
            if (edge / grid.edge - 1.0).abs() < 0.25 {
                break;
            }
            grid = Self::new(points, edge);
        }
        grid
    }

    /// For every point, the squared distances to its `k` nearest other points, nearest first
    /// (`k` values per point, in point order; points the grid does not index get `NaN`s), and
    /// whether they are exact. The block of one cell serves all its points, so a cell's 27
    /// neighbours are looked up once per cell rather than once per point.
    pub fn nearest_distances_all(&self, points: &[P3], k: usize) -> (Vec<f32>, Vec<bool>) {
        let mut distances = vec![f32::NAN; points.len() * k];
        let mut exact = vec![false; points.len()];
        if k == 0 {
            return (distances, exact);
        }
        let radius2 = self.edge * self.edge;
        // Per cell: its block's points gathered once (ids and coordinates side by side, so the
        // distance loop runs over contiguous memory); per point: the squared distances within one
        // edge (only those can be exact answers), of which the `k` smallest.
        let per_cell: Vec<Vec<(u32, bool, Vec<f32>)>> = self
            .cells
            .par_iter()
            .map_init(
                || (Vec::new(), Vec::new(), Vec::new()),
                |(ids, xyz, ds): &mut (Vec<u32>, Vec<P3>, Vec<f32>), (key, &(a, b))| {
                    ids.clear();
                    for dx in -1..=1 {
                        for dy in -1..=1 {
                            for dz in -1..=1 {
                                let at = [key[0] + dx, key[1] + dy, key[2] + dz];
                                if let Some(&(s, e)) = self.cells.get(&at) {
                                    ids.extend_from_slice(&self.order[s as usize..e as usize]);
                                }
                            }
                        }
                    }
                    xyz.clear();
                    xyz.extend(ids.iter().map(|&j| points[j as usize]));
                    self.order[a as usize..b as usize]
                        .iter()
                        .map(|&i| {
                            let q = points[i as usize];
                            ds.clear();
                            ds.extend(
                                ids.iter()
                                    .zip(xyz.iter())
                                    .filter(|(&j, _)| j != i)
                                    .map(|(_, p)| {
                                        let d = sub(*p, q);
                                        dot(d, d)
                                    })
                                    .filter(|&d| d <= radius2),
                            );
                            if ds.len() < k {
                                return (i, false, Vec::new());
                            }
                            if ds.len() > k {
                                ds.select_nth_unstable_by(k - 1, f32::total_cmp);
                            }
                            let mut nearest = ds[..k].to_vec();
                            nearest.sort_unstable_by(f32::total_cmp);
                            (i, true, nearest)
                        })
                        .collect()
                },
            )
            .collect();
        for (i, ok, nearest) in per_cell.into_iter().flatten() {
            let i = i as usize;
            exact[i] = ok;
            if ok {
                distances[i * k..(i + 1) * k].copy_from_slice(&nearest);
            }
        }
        (distances, exact)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::index::CloudIndex;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn block_answers_are_the_kd_tree_answers_or_refused() {
        // A noisy curved sheet, a dense cluster and a few far outliers.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pts: Vec<P3> = (0..20_000)
            .map(|_| {
                let (u, v): (f32, f32) = (rng.gen_range(-0.1..0.1), rng.gen_range(-0.1..0.1));
                [u, v, 0.3 * u * u + rng.gen_range(-0.0005..0.0005)]
            })
            .collect();
        pts.extend((0..500).map(|_| [0.2 + rng.gen_range(0.0..0.001), 0.2, 0.2]));
        pts.extend((0..20).map(|_| [rng.gen_range(-1.0..1.0), 0.5, rng.gen_range(0.1..1.0)]));
        let tree = CloudIndex::new(&pts);
        let grid = UniformGrid::fitted(&pts, 0.01);
        let (near, exact) = grid.nearest_distances_all(&pts, 16);
        let (mut answered, mut refused) = (0, 0);
        for (i, q) in pts.iter().enumerate() {
            if exact[i] {
                answered += 1;
                let want: Vec<f32> = tree
                    .nearest_with_distances(q, 17)
                    .into_iter()
                    .filter(|(j, _)| *j != i)
                    .take(16)
                    .map(|n| n.1)
                    .collect();
                assert_eq!(near[i * 16..(i + 1) * 16], want[..], "point {i}");
            } else {
                refused += 1;
            }
        }
        // The far outliers must be refused (their neighbours lie outside the block); the sheet
        // must mostly be answered by the grid.
        assert!(refused >= 20, "refused {refused}");
        assert!(answered > 19_000, "answered {answered}");
    }
}
