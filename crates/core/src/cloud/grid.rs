//! A uniform grid over a cloud for exact k-nearest-neighbour queries on evenly spread points (a
//! voxelised scan), where it answers a query from the 27 cells around the query point instead of
//! descending a kd-tree: the statistical outlier removal asks one such query for every point.
//!
//! Exactness: every point outside the 3 × 3 × 3 block of cells around the query's cell is more
//! than one cell edge away from the query. So when the `k`-th nearest point found in the block
//! lies within one edge, it is the true `k`-th nearest; otherwise
//! [`UniformGrid::nearest_distances_all`] says so and the caller asks the kd-tree
//! ([`super::index::CloudIndex`]).
use crate::geometry::{dot, P3};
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

    /// Number of indexed (finite) points: the length of the ranges [`UniformGrid::cells`] gives.
    pub(crate) fn len(&self) -> usize {
        self.order.len()
    }

    /// The occupied cells, in no particular order: key and range of its points' slots (the
    /// start is unique to the cell).
    pub(crate) fn cells(&self) -> impl Iterator<Item = ([i32; 3], (u32, u32))> + '_ {
        self.cells.iter().map(|(&key, &range)| (key, range))
    }

    /// The range of the cell `key`, when it is occupied.
    pub(crate) fn cell(&self, key: [i32; 3]) -> Option<(u32, u32)> {
        self.cells.get(&key).copied()
    }

    /// The point indices of a cell's range.
    pub(crate) fn members(&self, (a, b): (u32, u32)) -> &[u32] {
        &self.order[a as usize..b as usize]
    }

    /// A grid whose edge is fitted to the cloud's density: a first grid of edge `guess`, then the
    /// edge rescaled so that the median occupied cell holds about [`POINTS_PER_CELL`] points
    /// (on a surface the count grows with the square of the edge).
    /// Up to three rescalings, as a guess far off the density needs more than one. Big clouds
    /// are first fitted on a subsample of at most ~16 k points, whose edge over √stride is the
    /// full cloud's, so the full grid is usually built once. (The edge only sets how many answers
    /// the grid can give exactly; they are exact at any edge.)
    pub fn fitted(points: &[P3], guess: f32) -> Self {
        Self::fitted_for(points, guess, POINTS_PER_CELL)
    }

    /// A grid fitted for queries of `k` neighbours: [`UniformGrid::fitted`] with cells of about
    /// `0.625 k` points (at least [`POINTS_PER_CELL`]), so the disc of one edge holds about `2k`.
    pub fn fitted_for_k(points: &[P3], guess: f32, k: usize) -> Self {
        Self::fitted_for(points, guess, (0.625 * k as f32).max(POINTS_PER_CELL))
    }

    fn fitted_for(points: &[P3], guess: f32, per_cell: f32) -> Self {
        let stride = (points.len() / 16_384).max(1);
        let guess = if stride > 1 {
            let sample: Vec<P3> = points.iter().step_by(stride).copied().collect();
            Self::fitted_to(&sample, guess, per_cell).edge / (stride as f32).sqrt()
        } else {
            guess
        };
        Self::fitted_to(points, guess, per_cell)
    }

    /// [`UniformGrid::fitted_for`] without the subsample.
    fn fitted_to(points: &[P3], guess: f32, per_cell: f32) -> Self {
        let mut grid = Self::new(points, guess);
        for _ in 0..3 {
            let mut counts: Vec<u32> = grid.cells.values().map(|(a, b)| b - a).collect();
            if counts.is_empty() {
                break;
            }
            let mid = counts.len() / 2;
            let median = *counts.select_nth_unstable(mid).1 as f32;
            let edge = grid.edge * (per_cell / median).sqrt();
            if (edge / grid.edge - 1.0).abs() < 0.25 {
                break;
            }
            grid = Self::new(points, edge);
        }
        grid
    }

    /// For every point, the squared distances to its `k` nearest other points, nearest first
    /// (`k` values per point, in point order; points the grid does not index get `NaN`s), and
    /// whether they are exact.
    pub fn nearest_distances_all(&self, points: &[P3], k: usize) -> (Vec<f32>, Vec<bool>) {
        // Squared distances are ≥ +0.0, so their bits order like the floats.
        let (keys, exact) = self.nearest_all(
            points,
            k,
            false,
            u32::MAX,
            |d, _| d.to_bits(),
            None::<fn(u32, u32) -> bool>,
        );
        let distances = keys
            .into_iter()
            .map(|b| {
                if b == u32::MAX {
                    f32::NAN
                } else {
                    f32::from_bits(b)
                }
            })
            .collect();
        (distances, exact)
    }

    /// For every point, the indices of its `k` nearest points, itself included, ordered by
    /// distance then index as [`super::index::CloudIndex::nearest`] orders them (`k` per point,
    /// in point order; `u32::MAX` where not exact), and whether they are exact. Where the `k`-th
    /// and the next point are equally far, which of them the kd-tree keeps is its own choice, so
    /// such points are not exact either (0.07 % of the GPD mug scan's points: its coordinates
    /// are quantised).
    pub fn nearest_indices_all(&self, points: &[P3], k: usize) -> (Vec<u32>, Vec<bool>) {
        let (keys, exact) = self.nearest_all(
            points,
            k,
            true,
            u64::MAX,
            |d, j| (u64::from(d.to_bits()) << 32) | u64::from(j),
            Some(|kth: u64, next: u64| kth >> 32 == next >> 32),
        );
        let indices = keys.into_iter().map(|key| key as u32).collect();
        (indices, exact)
    }

    /// The `k` smallest `key(squared distance, index)` of the points within one edge of each
    /// point (itself only if `with_self`), ascending; `k` times `none` (a key no point has) where
    /// fewer than `k` lie within one edge, or where `tie` holds for the `k`-th key and the next
    /// (not exact). The block of one cell serves all its points, so a cell's 27 neighbours are
    /// looked up once per cell rather than once per point.
    fn nearest_all<K>(
        &self,
        points: &[P3],
        k: usize,
        with_self: bool,
        none: K,
        key: impl Fn(f32, u32) -> K + Sync,
        tie: Option<impl Fn(K, K) -> bool + Sync>,
    ) -> (Vec<K>, Vec<bool>)
    where
        K: Ord + Copy + Send + Sync,
    {
        let mut out = vec![none; points.len() * k];
        let mut exact = vec![false; points.len()];
        if k == 0 {
            return (out, exact);
        }
        let radius2 = self.edge * self.edge;
        // Per cell: its block's points gathered once, as coordinate columns so that each point's
        // distances are one vectorised pass; per point: the keys of the points within one edge
        // (only those can be exact answers), of which the `k` smallest.
        struct Scratch<K> {
            ids: Vec<u32>,
            cols: [Vec<f32>; 3],
            d2: Vec<f32>,
            near: Vec<K>,
        }
        let per_cell: Vec<(u32, Vec<K>)> = self
            .cells
            .par_iter()
            .map_init(
                || Scratch {
                    ids: Vec::new(),
                    cols: Default::default(),
                    d2: Vec::new(),
                    near: Vec::new(),
                },
                |s, (cell, &(a, b))| {
                    s.ids.clear();
                    for dx in -1..=1 {
                        for dy in -1..=1 {
                            for dz in -1..=1 {
                                let at = [cell[0] + dx, cell[1] + dy, cell[2] + dz];
                                if let Some(&(s0, e0)) = self.cells.get(&at) {
                                    s.ids
                                        .extend_from_slice(&self.order[s0 as usize..e0 as usize]);
                                }
                            }
                        }
                    }
                    for (c, col) in s.cols.iter_mut().enumerate() {
                        col.clear();
                        col.extend(s.ids.iter().map(|&j| points[j as usize][c]));
                    }
                    // `k` keys per point of the cell, `MAX` when not exact.
                    let mut found = Vec::with_capacity((b - a) as usize * k);
                    for &i in &self.order[a as usize..b as usize] {
                        let q = points[i as usize];
                        let [xs, ys, zs] = &s.cols;
                        s.d2.clear();
                        s.d2.extend(xs.iter().zip(ys).zip(zs).map(|((x, y), z)| {
                            let d = [x - q[0], y - q[1], z - q[2]];
                            dot(d, d)
                        }));
                        // Branch-free compaction of the points within one edge.
                        s.near.clear();
                        s.near.resize(s.d2.len(), none);
                        let mut m = 0;
                        for (&d, &j) in s.d2.iter().zip(&s.ids) {
                            s.near[m] = key(d, j);
                            m += ((with_self || j != i) && d <= radius2) as usize;
                        }
                        s.near.truncate(m);
                        if s.near.len() < k {
                            found.extend(std::iter::repeat_n(none, k));
                            continue;
                        }
                        if s.near.len() > k {
                            match &tie {
                                // The k + 1 smallest, the (k + 1)-th at index k.
                                Some(tie) => {
                                    s.near.select_nth_unstable(k);
                                    let next = s.near[k];
                                    let kth = *s.near[..k].iter().max().expect("k ≥ 1");
                                    if tie(kth, next) {
                                        found.extend(std::iter::repeat_n(none, k));
                                        continue;
                                    }
                                }
                                None => {
                                    s.near.select_nth_unstable(k - 1);
                                }
                            }
                        }
                        let nearest = &mut s.near[..k];
                        nearest.sort_unstable();
                        found.extend_from_slice(nearest);
                    }
                    (a, found)
                },
            )
            .collect();
        for (a, found) in per_cell {
            let members = &self.order[a as usize..];
            for (&i, nearest) in members.iter().zip(found.chunks_exact(k)) {
                let i = i as usize;
                if nearest[0] != none {
                    exact[i] = true;
                    out[i * k..(i + 1) * k].copy_from_slice(nearest);
                }
            }
        }
        (out, exact)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::index::CloudIndex;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn nearest_index_lists_are_the_kd_tree_lists_or_refused() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut pts: Vec<P3> = (0..20_000)
            .map(|_| {
                let (u, v): (f32, f32) = (rng.gen_range(-0.1..0.1), rng.gen_range(-0.1..0.1));
                [u, v, 0.3 * u * u + rng.gen_range(-0.0005..0.0005)]
            })
            .collect();
        pts.extend((0..20).map(|_| [rng.gen_range(-1.0..1.0), 0.5, rng.gen_range(0.1..1.0)]));
        pts.push([f32::NAN, 0.0, 0.0]);
        let tree = CloudIndex::new(&pts);
        let k = 30;
        let grid = UniformGrid::fitted_for_k(&pts, 0.01, k);
        let (near, exact) = grid.nearest_indices_all(&pts, k);
        let mut answered = 0;
        for (i, q) in pts.iter().enumerate() {
            if exact[i] {
                answered += 1;
                let want: Vec<u32> = tree.nearest(q, k).into_iter().map(|j| j as u32).collect();
                assert_eq!(near[i * k..(i + 1) * k], want[..], "point {i}");
            }
        }
        assert!(!exact[pts.len() - 1] && !exact[20_000]);
        assert!(answered > 19_000, "answered {answered}");
    }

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
