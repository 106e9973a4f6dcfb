//! Nearest-neighbour queries over a cloud: one kd-tree type for the whole project.
//!
//! kiddo 5's `ImmutableKdTree` (kiddo 4's trees panic when many points share a coordinate, as on
//! axis-aligned planes or with duplicate points; the test below covers both). Non-finite points
//! are not indexed.
use crate::geometry::P3;
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use std::num::NonZeroUsize;

pub struct CloudIndex {
    tree: ImmutableKdTree<f32, u32, 3, 32>,
    /// Tree item → index in the caller's point slice.
    original: Vec<usize>,
}

fn nz(k: usize) -> NonZeroUsize {
    NonZeroUsize::new(k.max(1)).expect("≥ 1")
}

impl CloudIndex {
    pub fn new(points: &[P3]) -> Self {
        let original: Vec<usize> = (0..points.len())
            .filter(|&i| points[i].iter().all(|v| v.is_finite()))
            .collect();
        let finite: Vec<P3> = original.iter().map(|&i| points[i]).collect();
        Self {
            tree: ImmutableKdTree::new_from_slice(&finite),
            original,
        }
    }
    /// Number of indexed (finite) points.
    pub fn len(&self) -> usize {
        self.original.len()
    }
    pub fn is_empty(&self) -> bool {
        self.original.is_empty()
    }
    /// The `k` nearest points as `(index, squared distance)`, nearest first.
    pub fn nearest_with_distances(&self, q: &P3, k: usize) -> Vec<(usize, f32)> {
        if self.is_empty() || k == 0 {
            return Vec::new();
        }
        let mut out: Vec<(usize, f32)> = self
            .tree
            .nearest_n::<SquaredEuclidean>(q, nz(k.min(self.len())))
            .into_iter()
            .map(|n| (self.original[n.item as usize], n.distance))
            .collect();
        out.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        out
    }
    /// Whether some point lies within `radius` of `q`: the search stops at `radius`,
    /// so it is cheap far from the cloud (a nearest-point query is not).
    pub fn any_within(&self, q: &P3, radius: f32) -> bool {
        !self.is_empty()
            && !self
                .tree
                .nearest_n_within::<SquaredEuclidean>(q, radius * radius, nz(1), false)
                .is_empty()
    }
    /// Indices of the `k` nearest points, nearest first.
    pub fn nearest(&self, q: &P3, k: usize) -> Vec<usize> {
        self.nearest_with_distances(q, k)
            .into_iter()
            .map(|n| n.0)
            .collect()
    }
    /// Distance to the `k`-th nearest point (the farthest point when the cloud is smaller).
    pub fn kth_distance(&self, q: &P3, k: usize) -> f32 {
        self.nearest_with_distances(q, k)
            .last()
            .map_or(0.0, |n| n.1.sqrt())
    }
    /// Indices of all points within `radius`, in no particular order.
    pub fn within(&self, q: &P3, radius: f32) -> Vec<usize> {
        if self.is_empty() {
            return Vec::new();
        }
        self.tree
            .within_unsorted::<SquaredEuclidean>(q, radius * radius)
            .into_iter()
            .map(|n| self.original[n.item as usize])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_aligned_planes_duplicates_and_nan_are_fine() {
        let mut pts: Vec<P3> = (0..10_000)
            .map(|i| [(i % 100) as f32 * 0.001, (i / 100) as f32 * 0.001, 0.0])
            .collect();
        pts.extend(std::iter::repeat_n([0.5; 3], 200));
        pts.push([f32::NAN, 0.0, 0.0]);
        let idx = CloudIndex::new(&pts);
        assert_eq!(idx.len(), pts.len() - 1);
        assert_eq!(idx.nearest(&[0.0101, 0.0, 0.0], 1), vec![10]);
        assert_eq!(idx.within(&[0.5; 3], 1e-6).len(), 200);
        let nb = idx.nearest_with_distances(&[0.05, 0.05, 0.0], 5);
        assert!(nb.windows(2).all(|w| w[0].1 <= w[1].1));
        assert!((idx.kth_distance(&[0.0; 3], 2) - 0.001).abs() < 1e-6);
        for (q, r) in [
            ([0.0101, 0.0, 0.0], 0.0002),
            ([0.0101, 0.0, 0.0], 0.00005),
            ([0.3, 0.2, 0.1], 0.1),
            ([0.3, 0.2, 0.1], 0.5),
        ] {
            let near = idx.nearest_with_distances(&q, 1)[0].1 < r * r;
            assert_eq!(idx.any_within(&q, r), near, "{q:?} {r}");
        }
        assert!(!CloudIndex::new(&[]).any_within(&[0.0; 3], 1.0));
    }
}
