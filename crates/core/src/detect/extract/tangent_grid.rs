//! The tangent-plane coordinates of the points around one contact, bucketed in a dense square
//! grid, for the nearest points of each of the patch's 1 024 grid nodes. A patch asks one query
//! per node, all within a small window, so square buckets of about two point spacings answer
//! each from a few cells (cheaper than a kd-tree per patch: `benches/preprocess.rs`, `patches`).
//!
//! Exactness: points outside the block of cells at most `r` cells from the query's cell are more
//! than `r` edges away, so the search widens ring by ring until the `k`-th nearest found lies
//! within `r` edges (or every point has been seen); a node still unanswered after
//! [`FAR_RINGS`] rings (off the border of the surface) asks a kd-tree of the same points.
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use std::cell::OnceCell;
use std::num::NonZeroUsize;

/// Rings searched before a query goes to the kd-tree.
const FAR_RINGS: i64 = 2;

pub(super) struct TangentGrid<'a> {
    uv: &'a [[f32; 2]],
    /// For nodes far from every point (off the surface's border), built when first needed: there
    /// the rings would visit most points.
    tree: OnceCell<ImmutableKdTree<f32, u32, 2, 32>>,
    lo: [f32; 2],
    edge: f32,
    side: usize,
    /// Bucket `c` holds `order[start[c]..start[c + 1]]` (buckets in row-major order).
    start: Vec<u32>,
    order: Vec<u32>,
}

impl<'a> TangentGrid<'a> {
    /// Buckets of about two mean point spacings over the points' bounding square.
    pub fn new(uv: &'a [[f32; 2]]) -> Self {
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in uv {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-6);
        let spacing = (extent * extent / uv.len().max(1) as f32).sqrt();
        // At most 64 buckets a side (a sparse patch needs no more), every point inside one.
        let edge = (2.0 * spacing).max(extent / 63.0);
        let side = (extent / edge).floor() as usize + 1;
        let mut grid = Self {
            uv,
            tree: OnceCell::new(),
            lo,
            edge,
            side,
            start: vec![0; side * side + 1],
            order: vec![0; uv.len()],
        };
        let cells: Vec<usize> = uv.iter().map(|p| grid.bucket(grid.cell(p))).collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..side * side {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.order[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid
    }

    fn cell(&self, p: &[f32; 2]) -> [i64; 2] {
        [0, 1].map(|k| ((p[k] - self.lo[k]) / self.edge).floor() as i64)
    }

    fn bucket(&self, c: [i64; 2]) -> usize {
        c[1] as usize * self.side + c[0] as usize
    }

    /// The points of the cells at most `rings` cells (Chebyshev) from cell `c`, into `block`:
    /// every point within `rings` edges of any point of cell `c`.
    fn gather(&self, c: [i64; 2], rings: i64, block: &mut Block) {
        block.clear();
        for r in 0..=rings {
            self.ring(c, r, |i| {
                let p = self.uv[i as usize];
                block.u.push(p[0]);
                block.v.push(p[1]);
                block.id.push(i);
            });
        }
    }

    /// [`TangentGrid::nearest`] for many nodes at once, `K` neighbours each (same answers). Nodes
    /// are taken bucket by bucket: a bucket's 3 × 3 block of points is gathered once, each node
    /// keeps the points within one edge (the only ones an exact answer can hold) and sorts those
    /// few; a node with fewer than `K` there (near the surface's border) tries the 5 × 5 block
    /// within two edges, gathered once per bucket, and only then asks [`TangentGrid::nearest`].
    /// On the single-view `table_mug` scene this cut the patches stage from 65 to 56 ms.
    pub fn nearest_for_nodes<const K: usize>(&self, nodes: &[[f32; 2]]) -> Vec<[(u32, f32); K]> {
        let mut out = vec![[(0u32, 0f32); K]; nodes.len()];
        let mut by_bucket: Vec<(i64, i64, usize)> = nodes
            .iter()
            .enumerate()
            .map(|(n, q)| {
                let c = self.cell(q);
                (c[1], c[0], n)
            })
            .collect();
        by_bucket.sort_unstable();
        let (mut near1, mut near2) = (Block::default(), Block::default());
        let mut scratch = (Vec::new(), Vec::new());
        let mut fallback = Vec::new();
        for group in by_bucket.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
            let c = [group[0].1, group[0].0];
            self.gather(c, 1, &mut near1);
            near2.clear();
            for &(_, _, n) in group {
                let q = nodes[n];
                if near1.nearest(q, self.edge, &mut scratch, &mut out[n]) {
                    continue;
                }
                // Near the border of the surface: the block two cells out, gathered once.
                if near2.is_empty() {
                    self.gather(c, 2, &mut near2);
                }
                if !near2.nearest(q, 2.0 * self.edge, &mut scratch, &mut out[n]) {
                    self.nearest(q, K, &mut fallback);
                    out[n][..fallback.len()].copy_from_slice(&fallback);
                }
            }
        }
        out
    }

    /// The `k` nearest points to `q` as `(index, squared distance)`, nearest first (ties by
    /// index), written to `out`.
    pub fn nearest(&self, q: [f32; 2], k: usize, out: &mut Vec<(u32, f32)>) {
        out.clear();
        if k == 0 {
            return;
        }
        let c = self.cell(&q);
        let side = self.side as i64;
        let mut r = 0i64;
        loop {
            self.ring(c, r, |i| {
                let p = self.uv[i as usize];
                let (du, dv) = (p[0] - q[0], p[1] - q[1]);
                insert_nearest(out, k, (i, du * du + dv * dv));
            });
            let everything =
                c[0] - r <= 0 && c[1] - r <= 0 && c[0] + r >= side - 1 && c[1] + r >= side - 1;
            let reach = r as f32 * self.edge;
            if everything || (out.len() == k && out[k - 1].1 <= reach * reach) {
                return;
            }
            if r == FAR_RINGS {
                let tree = self
                    .tree
                    .get_or_init(|| ImmutableKdTree::new_from_slice(self.uv));
                let nz = NonZeroUsize::new(k.min(self.uv.len()).max(1)).expect("≥ 1");
                out.clear();
                out.extend(
                    tree.nearest_n::<SquaredEuclidean>(&q, nz)
                        .into_iter()
                        .map(|n| (n.item, n.distance)),
                );
                out.sort_unstable_by(nearer);
                return;
            }
            r += 1;
        }
    }

    /// Calls `visit` with every point of the cells exactly `r` cells (Chebyshev) from cell `c`.
    fn ring(&self, c: [i64; 2], r: i64, mut visit: impl FnMut(u32)) {
        let side = self.side as i64;
        for y in (c[1] - r).max(0)..=(c[1] + r).min(side - 1) {
            let edge_row = y == c[1] - r || y == c[1] + r;
            let step = if edge_row { 1 } else { (2 * r).max(1) as usize };
            for x in (c[0] - r..=c[0] + r).step_by(step) {
                if (0..side).contains(&x) {
                    let b = y as usize * self.side + x as usize;
                    let members = &self.order[self.start[b] as usize..self.start[b + 1] as usize];
                    members.iter().for_each(|&i| visit(i));
                }
            }
        }
    }
}

/// Points of a block of cells as coordinate columns, so a node's distances are one vectorised pass.
#[derive(Default)]
struct Block {
    u: Vec<f32>,
    v: Vec<f32>,
    id: Vec<u32>,
}

impl Block {
    fn clear(&mut self) {
        self.u.clear();
        self.v.clear();
        self.id.clear();
    }

    fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// The `K` nearest points to `q` in [`nearer`]'s order, written to `out`, when at least `K`
    /// of the block's points lie within `reach` (the block then holds every point that near, so
    /// they are the exact answer); `false` otherwise. `scratch`: distances and keys.
    fn nearest<const K: usize>(
        &self,
        q: [f32; 2],
        reach: f32,
        (d2, near): &mut (Vec<f32>, Vec<u64>),
        out: &mut [(u32, f32); K],
    ) -> bool {
        d2.clear();
        d2.extend(
            self.u
                .iter()
                .zip(&self.v)
                .map(|(u, v)| (u - q[0]).powi(2) + (v - q[1]).powi(2)),
        );
        // Branch-free compaction of the points within reach.
        let reach2 = reach * reach;
        near.clear();
        near.resize(d2.len(), 0);
        let mut m = 0;
        for (&d, &i) in d2.iter().zip(&self.id) {
            near[m] = distance_then_index(i, d);
            m += (d <= reach2) as usize;
        }
        if m < K {
            return false;
        }
        near.truncate(m);
        if m > K {
            near.select_nth_unstable(K - 1);
            near.truncate(K);
        }
        near.sort_unstable();
        for (o, &key) in out.iter_mut().zip(near.iter()) {
            *o = (
                (key & 0xffff_ffff) as u32,
                f32::from_bits((key >> 32) as u32),
            );
        }
        true
    }
}

/// One key in [`nearer`]'s order: a non-negative float's bits order like the float, so the
/// squared distance in the high half and the index in the low half sort as integers.
fn distance_then_index(i: u32, d: f32) -> u64 {
    (u64::from(d.to_bits()) << 32) | u64::from(i)
}

/// The answers' order: by squared distance, then by index.
fn nearer(a: &(u32, f32), b: &(u32, f32)) -> std::cmp::Ordering {
    a.1.total_cmp(&b.1).then(a.0.cmp(&b.0))
}

/// Keeps `best` the (at most) `k` nearest seen so far, sorted by distance then index: the few
/// candidates nearer than the current `k`-th are inserted, the rest cost one comparison.
fn insert_nearest(best: &mut Vec<(u32, f32)>, k: usize, n: (u32, f32)) {
    if best.len() == k && nearer(&n, &best[k - 1]).is_ge() {
        return;
    }
    let at = best.partition_point(|b| nearer(b, &n).is_lt());
    best.insert(at, n);
    best.truncate(k);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Same neighbours as a kd-tree for the nodes of a patch, on a scattered disc with a hole and
    /// a dense clump, and on an exact lattice (many ties, broken by index in both).
    #[test]
    fn nearest_equals_a_kd_tree() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut scattered: Vec<[f32; 2]> = (0..700)
            .map(|_| [rng.gen_range(-0.015..0.015), rng.gen_range(-0.015..0.015)])
            .filter(|p: &[f32; 2]| p[0].hypot(p[1]) < 0.015 && p[0].hypot(p[1] - 0.005) > 0.003)
            .collect();
        scattered.extend((0..50).map(|_| [0.01 + rng.gen_range(0.0..1e-4), -0.01]));
        let lattice: Vec<[f32; 2]> = (0..900)
            .map(|i| {
                [
                    (i % 30) as f32 * 0.001 - 0.015,
                    (i / 30) as f32 * 0.001 - 0.015,
                ]
            })
            .collect();
        for uv in [scattered, lattice] {
            let grid = TangentGrid::new(&uv);
            let tree: ImmutableKdTree<f32, u32, 2, 32> = ImmutableKdTree::new_from_slice(&uv);
            let mut out = Vec::new();
            let nodes: Vec<[f32; 2]> = (0..1024)
                .map(|k| {
                    [
                        (k % 32) as f32 * 0.000625 - 0.0097,
                        (k / 32) as f32 * 0.000625 - 0.0097,
                    ]
                })
                .collect();
            let batched = grid.nearest_for_nodes::<8>(&nodes);
            for (q, got) in nodes.iter().zip(&batched) {
                grid.nearest(*q, 8, &mut out);
                assert_eq!(got[..], out[..], "node {q:?}");
            }
            for a in 0..32 {
                for b in 0..32 {
                    let q = [a as f32 * 0.000625 - 0.0097, b as f32 * 0.000625 - 0.0097];
                    for k in [2, 8] {
                        grid.nearest(q, k, &mut out);
                        let want: Vec<f32> = tree
                            .nearest_n::<SquaredEuclidean>(&q, NonZeroUsize::new(k).unwrap())
                            .iter()
                            .map(|n| n.distance)
                            .collect();
                        let got: Vec<f32> = out.iter().map(|n| n.1).collect();
                        assert_eq!(got, want, "node {a},{b}, k {k}");
                    }
                }
            }
        }
    }
}
