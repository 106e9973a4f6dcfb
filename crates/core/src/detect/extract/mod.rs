//! Cutting patches out of a real cloud in the layout of [`PatchSpec`] — the step zero-shot transfer
//! hinges on: a patch cut here must look like a synthetic patch of the same surface.
use crate::cloud::index::CloudIndex;
use crate::cloud::PointCloud;
use crate::geometry::{add, any_perpendicular, cross, dot, oriented_toward, pca, scale, sub, P3};
use crate::patch::{Patch, PatchSpec};
use nalgebra::{Matrix3, Vector3};
use tangent_grid::TangentGrid;

mod tangent_grid;

/// How a patch is cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExtractMode {
    /// Physical extent (default): the surface around the contact is resampled onto the spec's
    /// grid in the contact's tangent plane — same side, spacing and order as the generator's
    /// patches whatever the cloud's density.
    Extent,
    /// The thesis: the `spec.points()` nearest cloud points, laid out as rows of the grid by
    /// tangent-plane coordinates. Its physical size follows the cloud's density.
    Nearest,
}

/// Neighbours of a grid node whose heights are fitted by a plane to resample the node.
const FIT_NEIGHBOURS: usize = 8;
/// A patch whose grid is covered by real points on less than this fraction is refused. A contact
/// on a straight border of the observed surface (a face's edge, a thin part's silhouette, the rim
/// of a dropout hole at grazing incidence) covers half its grid; below that the contact itself lies
/// past the border, on invented surface. Detection accepts patches down to that border, since on
/// two-view clouds of thin tools most contacts an antipodal sampler finds sit there.
pub const MIN_COVERAGE: f32 = 0.5;
/// The coverage limit the shipped mechanics model's narrow cylinders were cut with
/// ([`crate::synth`]): kept so that its generator, and the model card's command, reproduce it.
pub const TRAINING_MIN_COVERAGE: f32 = 0.7;
/// Points whose normal is more than 120° from the patch normal face away from the jaw (the back of
/// a thin part). Every face a convex edge or corner presents to the jaw (≤ 90° away, plus normal
/// noise) is kept.
const BACK_FACING_COS: f32 = -0.5;

pub struct PatchExtractor {
    pub spec: PatchSpec,
    pub mode: ExtractMode,
    /// [`ExtractMode::Extent`]: the least covered fraction of the grid accepted.
    pub min_coverage: f32,
}

impl PatchExtractor {
    pub fn new(spec: PatchSpec, mode: ExtractMode) -> Self {
        Self {
            spec,
            mode,
            min_coverage: MIN_COVERAGE,
        }
    }

    /// The patch around cloud point `centre` (whose normal orients it), or `None` where the cloud
    /// has too few points there. `cloud.normals` must be set.
    pub fn extract(&self, cloud: &PointCloud, index: &CloudIndex, centre: usize) -> Option<Patch> {
        let outward = cloud.normals.as_ref()?[centre];
        self.extract_oriented(cloud, index, centre, outward)
    }

    /// [`PatchExtractor::extract`] with the contact's outward normal given.
    pub fn extract_oriented(
        &self,
        cloud: &PointCloud,
        index: &CloudIndex,
        centre: usize,
        outward: P3,
    ) -> Option<Patch> {
        let c = cloud.points[centre];
        match self.mode {
            ExtractMode::Extent => self.extent_patch(cloud, index, c, outward),
            ExtractMode::Nearest => self.nearest_patch(cloud, index, c, outward),
        }
    }

    /// Tangent frame at `c`: a PCA plane of the points within half the patch side, signed by `outward`.
    fn frame(&self, cloud: &PointCloud, idx: &[usize], outward: P3) -> Option<[P3; 3]> {
        if idx.len() < 3 {
            return None;
        }
        let pts: Vec<P3> = idx.iter().map(|&i| cloud.points[i]).collect();
        let n = pca(&pts).1[2];
        let n = oriented_toward(n, outward);
        let e1 = any_perpendicular(n);
        Some([e1, cross(n, e1), n])
    }

    fn extent_patch(
        &self,
        cloud: &PointCloud,
        index: &CloudIndex,
        c: P3,
        outward: P3,
    ) -> Option<Patch> {
        let spec = &self.spec;
        let half = spec.side / 2.0;
        let [e1, e2, n] = self.frame(cloud, &index.within(&c, half), outward)?;
        // Everything that can land on the grid: the square's corners are √2·half away.
        let near = index.within(&c, half * 1.5);
        let normals = cloud.normals.as_deref();
        let local: Vec<P3> = near
            .iter()
            // The far side of a thin wall (a mug's inner face 3 mm behind its outer one) faces
            // away from this jaw: it is the other contact's surface, not this patch's.
            .filter(|&&i| normals.is_none_or(|ns| dot(ns[i], n) > BACK_FACING_COS))
            .map(|&i| {
                let d = sub(cloud.points[i], c);
                [dot(d, e1), dot(d, e2), dot(d, n)]
            })
            // Points folding back behind the surface (the far side of a thin part) are not this patch.
            .filter(|p| p[2].abs() < half)
            .collect();
        if local.len() < FIT_NEIGHBOURS {
            return None;
        }
        let uv: Vec<[f32; 2]> = local.iter().map(|p| [p[0], p[1]]).collect();
        let grid = TangentGrid::new(&uv);
        let mut nb = Vec::with_capacity(64);
        // A node counts as covered when a real point lies within one cloud spacing of it.
        let reach = (spec.spacing() * 1.5).max(cloud_spacing(&grid, &uv, &mut nb) * 1.5);
        let nodes: Vec<[f32; 2]> = (0..spec.points())
            .map(|k| {
                let (u, v) = spec.uv(k);
                [u, v]
            })
            .collect();
        let neighbours = grid.nearest_for_nodes::<FIT_NEIGHBOURS>(&nodes);
        // A slope is taken as determined by neighbours spread over more than a quarter of a grid
        // spacing across it (the ridge's scale; ≈ 3 % shrinkage where they span the usual ±1 mm).
        let ridge = FIT_NEIGHBOURS as f64 * (spec.spacing() as f64 / 4.0).powi(2);
        let covered = neighbours
            .iter()
            .filter(|nb| nb[0].1.sqrt() <= reach)
            .count();
        let xyz: Vec<P3> = nodes
            .iter()
            .zip(&neighbours)
            .map(|(&[u, v], nb)| {
                let h = local_height(&local, nb, u, v, ridge, half);
                add(add(c, add(scale(e1, u), scale(e2, v))), scale(n, h))
            })
            .collect();
        if (covered as f32) < self.min_coverage * spec.points() as f32 {
            return None;
        }
        Some(Patch::from_grid(&xyz, spec, n))
    }

    fn nearest_patch(
        &self,
        cloud: &PointCloud,
        index: &CloudIndex,
        c: P3,
        outward: P3,
    ) -> Option<Patch> {
        let spec = &self.spec;
        if index.len() < spec.points() {
            return None;
        }
        let near = index.nearest(&c, spec.points());
        let [e1, e2, n] = self.frame(cloud, &near, outward)?;
        let mut local: Vec<(f32, f32, P3)> = near
            .iter()
            .map(|&i| {
                let d = sub(cloud.points[i], c);
                (dot(d, e1), dot(d, e2), cloud.points[i])
            })
            .collect();
        // Rows by v, each row by u: the row-major order of the spec.
        local.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut xyz = Vec::with_capacity(spec.points());
        for row in local.chunks_mut(spec.grid) {
            row.sort_by(|a, b| a.0.total_cmp(&b.0));
            xyz.extend(row.iter().map(|r| r.2));
        }
        Some(Patch::from_grid(&xyz, spec, n))
    }
}

/// Median distance between neighbouring cloud points in the tangent plane (over at most 64 of them).
fn cloud_spacing(grid: &TangentGrid, uv: &[[f32; 2]], nb: &mut Vec<(u32, f32)>) -> f32 {
    let step = (uv.len() / 64).max(1);
    let mut d: Vec<f32> = uv
        .iter()
        .step_by(step)
        .filter_map(|p| {
            grid.nearest(*p, 2, nb);
            nb.get(1).map(|n| n.1.sqrt())
        })
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// Height of the surface at `(u, v)`: a least-squares plane `h = a + b·du + c·dv` through the
/// neighbours (exact on locally planar surfaces, unlike inverse-distance weighting, which flattens
/// slopes), with the slopes lightly ridge-regularised by `ridge` (m²). Beyond a rim or a thin
/// part's silhouette the neighbours lie almost on a line; unregularised, the slope across that line
/// is fitted to noise, and a node 10 mm away got heights up to metres (beyond 100 mm on 12 % of the
/// ape's patches and 9 % of the ACRONYM mug's). With the ridge an undetermined slope goes to zero: the surface
/// continues flat. The result stays within `limit` of the tangent plane, as every point the
/// patch is cut from does.
fn local_height(local: &[P3], nb: &[(u32, f32)], u: f32, v: f32, ridge: f64, limit: f32) -> f32 {
    let mut m = Matrix3::<f64>::zeros();
    let mut r = Vector3::<f64>::zeros();
    for &(i, _) in nb {
        let p = local[i as usize];
        let x = Vector3::new(1.0, (p[0] - u) as f64, (p[1] - v) as f64);
        m += x * x.transpose();
        r += x * p[2] as f64;
    }
    m[(1, 1)] += ridge;
    m[(2, 2)] += ridge;
    let h = match m
        .try_inverse()
        .map(|inv| inv * r)
        .filter(|s| s[0].is_finite())
    {
        Some(sol) => sol[0] as f32,
        None => {
            let (mut wsum, mut h) = (0.0f32, 0.0f32);
            for &(i, d2) in nb {
                let w = 1.0 / (d2 + 1e-10);
                wsum += w;
                h += w * local[i as usize][2];
            }
            h / wsum
        }
    };
    h.clamp(-limit, limit)
}

#[cfg(test)]
mod tests;
