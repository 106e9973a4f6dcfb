//! Choosing contact centres on a cloud (`--samples N`), seeded.
use crate::cloud::farthest::farthest_points_into;
use crate::geometry::P3;
use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// Farthest-point sampling from a random start: even coverage of the surface.
    Farthest,
    /// Uniform random points (the thesis).
    Uniform,
}

/// `n` distinct point indices (fewer when the cloud is smaller).
pub fn sample_centres(points: &[P3], n: usize, how: Sampling, seed: u64) -> Vec<usize> {
    let n = n.min(points.len());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    if n == 0 {
        return Vec::new();
    }
    match how {
        Sampling::Uniform => sample(&mut rng, points.len(), n).into_vec(),
        Sampling::Farthest => {
            let (xs, ys, zs): (Vec<f32>, Vec<f32>, Vec<f32>) =
                points.iter().map(|p| (p[0], p[1], p[2])).collect();
            let start = rng.gen_range(0..points.len());
            let (mut dist, mut out) = (Vec::new(), Vec::with_capacity(n));
            farthest_points_into(&xs, &ys, &zs, start, n, &mut dist, &mut out);
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn farthest_sampling_spreads_and_is_seeded() {
        let pts: Vec<P3> = (0..1000).map(|i| [i as f32 * 0.001, 0.0, 0.0]).collect();
        let a = sample_centres(&pts, 3, Sampling::Farthest, 4);
        assert_eq!(a, sample_centres(&pts, 3, Sampling::Farthest, 4));
        let mut xs: Vec<f32> = a.iter().map(|&i| pts[i][0]).collect();
        xs.sort_by(f32::total_cmp);
        assert!(
            xs[0] < 0.01 || xs[2] > 0.99,
            "the ends of the line are chosen: {xs:?}"
        );
        let u = sample_centres(&pts, 50, Sampling::Uniform, 4);
        let set: std::collections::HashSet<_> = u.iter().collect();
        assert_eq!(set.len(), 50);
    }
}
