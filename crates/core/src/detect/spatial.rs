//! A kd-tree over a cloud's points (kiddo), with the queries the pipeline needs.
use crate::geometry::P3;
use kiddo5::immutable::float::kdtree::ImmutableKdTree;
use kiddo5::SquaredEuclidean;
use std::num::NonZeroUsize;

fn nz(k: usize) -> NonZeroUsize {
    NonZeroUsize::new(k.max(1)).expect("≥ 1")
}

pub struct CloudIndex {
    tree: ImmutableKdTree<f32, u32, 3, 32>,
    len: usize,
}

impl CloudIndex {
    pub fn new(points: &[P3]) -> Self {
        Self {
            tree: ImmutableKdTree::new_from_slice(points),
            len: points.len(),
        }
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Indices of the `k` nearest points, nearest first.
    pub fn nearest(&self, q: &P3, k: usize) -> Vec<usize> {
        if self.len == 0 {
            return Vec::new();
        }
        self.tree
            .nearest_n::<SquaredEuclidean>(q, nz(k.min(self.len)))
            .into_iter()
            .map(|n| n.item as usize)
            .collect()
    }
    /// Distance to the `k`-th nearest point (the farthest point when the cloud is smaller).
    pub fn kth_distance(&self, q: &P3, k: usize) -> f32 {
        if self.len == 0 {
            return 0.0;
        }
        let n = self
            .tree
            .nearest_n::<SquaredEuclidean>(q, nz(k.min(self.len)));
        n.last().map_or(0.0, |n| n.distance.sqrt())
    }
    /// Indices of all points within `radius`.
    pub fn within(&self, q: &P3, radius: f32) -> Vec<usize> {
        self.tree
            .within_unsorted::<SquaredEuclidean>(q, radius * radius)
            .into_iter()
            .map(|n| n.item as usize)
            .collect()
    }
}
