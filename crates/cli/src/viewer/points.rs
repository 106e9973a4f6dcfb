//! A point set as the page carries it: down-sampled to a stated cap (a browser draws 150 000
//! points smoothly and the file stays a few MB), then base64 of little-endian `f32` xyz.
use base64::Engine;
use rand::SeedableRng;
use rcvgrasp_core::geometry::P3;
use serde::Serialize;

/// At most this many points of one set go into a page.
pub const PAGE_POINT_CAP: usize = 150_000;

#[derive(Clone, Debug, Serialize)]
pub struct PointSet {
    /// Points in the page.
    pub count: usize,
    /// Finite points before down-sampling.
    pub total: usize,
    /// base64 of `count × 3` little-endian `f32`.
    pub positions: String,
    /// base64 of `count × 3` bytes (RGB), when the source has colours; else the page colours by
    /// height.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub colors: Option<String>,
}

/// Indices of `n` items, all of them when `n ≤ cap`, else `cap` drawn uniformly without
/// replacement from a fixed-seed stream (the same page for the same input), in order.
pub fn subsample(n: usize, cap: usize, seed: u64) -> Vec<usize> {
    if n <= cap {
        return (0..n).collect();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut idx = rand::seq::index::sample(&mut rng, n, cap).into_vec();
    idx.sort_unstable();
    idx
}

impl PointSet {
    /// The finite points of `points` (and their colours, same length), at most `cap` of them.
    pub fn new(points: &[P3], colours: Option<&[[u8; 3]]>, cap: usize, seed: u64) -> Self {
        let finite: Vec<usize> = (0..points.len())
            .filter(|&i| points[i].iter().all(|v| v.is_finite()))
            .collect();
        let keep: Vec<usize> = subsample(finite.len(), cap, seed)
            .into_iter()
            .map(|k| finite[k])
            .collect();
        let b64 = base64::engine::general_purpose::STANDARD;
        let xyz: Vec<u8> = keep
            .iter()
            .flat_map(|&i| points[i])
            .flat_map(f32::to_le_bytes)
            .collect();
        let colors = colours
            .filter(|c| c.len() == points.len())
            .map(|c| b64.encode(keep.iter().flat_map(|&i| c[i]).collect::<Vec<u8>>()));
        Self {
            count: keep.len(),
            total: finite.len(),
            positions: b64.encode(xyz),
            colors,
        }
    }
}
