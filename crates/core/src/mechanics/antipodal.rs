//! The classic antipodal grasp sampler (GPD / Dex-Net style), a baseline for the learned scorer:
//! sample surface points, pair each with the best point opposite it (roughly along −normal,
//! within the gripper's width range), keep pairs inside both friction cones.
use super::contacts::cast_closing_line_indexed;
use super::force_closure::antipodal_angle_deg;
use super::mesh_index::MeshIndex;
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use crate::geometry::{add, norm, normalize, scale, sub, P3};
use crate::mesh::TriMesh;
use rand::SeedableRng;
use std::collections::{HashMap, HashSet};

/// How far (m) a mesh contact may lie from the cloud point it checks: a point farther away means
/// the jaw would meet other geometry first, or the cloud point is off the true surface.
pub const MESH_CONTACT_TOLERANCE: f32 = 0.003;

/// Antipodal pairs `(i, j, score)` of cloud indices, best first, with `score` = cos of the worse
/// friction-cone angle (1 = perfectly antipodal). Up to `samples` seed points are drawn (without
/// replacement, seeded); each keeps its best partner `j` with `min_width ≤ |p_j − p_i| ≤ max_width`
/// and both cone angles ≤ atan(μ). Candidates come from a radius search of `max_width` on a
/// voxel hash grid (see [`RadiusGrid`] for why not kiddo).
/// With `mesh_for_check`, the closing line through the pair is cast on the mesh: both jaws must
/// first touch within [`MESH_CONTACT_TOLERANCE`] of the two points and the mesh contacts must be
/// force-closed too; the score is then the lower of the cloud and mesh scores.
/// Each unordered pair is reported once.
pub fn antipodal_candidates(
    cloud: &PointCloud,
    mesh_for_check: Option<&TriMesh>,
    samples: usize,
    mu: f32,
    min_width: f32,
    max_width: f32,
    seed: u64,
) -> Result<Vec<(usize, usize, f32)>> {
    let normals = cloud
        .normals
        .as_ref()
        .ok_or_else(|| CoreError::Input("antipodal sampling needs normals".into()))?;
    let pts = &cloud.points;
    if normals.len() != pts.len() {
        return Err(CoreError::Input(format!(
            "{} normals for {} points",
            normals.len(),
            pts.len()
        )));
    }
    if pts
        .iter()
        .chain(normals)
        .any(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(CoreError::Input(
            "cloud points and normals must be finite".into(),
        ));
    }
    if !(mu.is_finite() && mu >= 0.0) {
        return Err(CoreError::Config(
            "friction coefficient must be finite and ≥ 0".into(),
        ));
    }
    if !(min_width.is_finite()
        && max_width.is_finite()
        && 0.0 <= min_width
        && min_width <= max_width
        && max_width > 0.0)
    {
        return Err(CoreError::Config(
            "need 0 ≤ min_width ≤ max_width, max_width > 0".into(),
        ));
    }
    let mesh = mesh_for_check.map(MeshIndex::new).transpose()?;
    if pts.is_empty() || samples == 0 {
        return Ok(Vec::new());
    }
    let grid = RadiusGrid::new(pts, max_width);
    let max_angle = mu.atan().to_degrees();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let seeds = rand::seq::index::sample(&mut rng, pts.len(), samples.min(pts.len()));

    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for i in seeds.iter() {
        let (p, n) = (pts[i], normals[i]);
        let mut best: Option<(usize, f32)> = None;
        for j in grid.near(p) {
            let w = norm(sub(pts[j], p));
            if j == i || w < min_width || w > max_width {
                continue;
            }
            let a = antipodal_angle_deg(p, n, pts[j], normals[j]);
            if a <= max_angle && best.is_none_or(|(_, b)| a < b) {
                best = Some((j, a));
            }
        }
        let Some((j, angle)) = best else { continue };
        let mut score = angle.to_radians().cos();
        if let Some(m) = &mesh {
            match mesh_score(m, p, pts[j], max_width, max_angle)? {
                Some(s) => score = score.min(s),
                None => continue,
            }
        }
        if seen.insert((i.min(j), i.max(j))) {
            out.push((i, j, score));
        }
    }
    out.sort_by(|a, b| b.2.total_cmp(&a.2));
    Ok(out)
}

/// Points bucketed in cubes of side `cell`; every point within `cell` of a query lies in the 27
/// cubes around it. Used instead of kiddo 4.2.1's `ImmutableKdTree`, whose construction panics
/// (integer overflow in `calc_pivot`) on clouds with many equal coordinates — exactly what
/// grid-sampled or axis-aligned planar faces produce.
struct RadiusGrid {
    cell: f32,
    cells: HashMap<[i64; 3], Vec<usize>>,
}

impl RadiusGrid {
    fn new(points: &[P3], cell: f32) -> Self {
        let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for (i, &p) in points.iter().enumerate() {
            cells.entry(Self::key(p, cell)).or_default().push(i);
        }
        Self { cell, cells }
    }

    /// `as` saturates, so far-away or huge coordinates cannot overflow.
    fn key(p: P3, cell: f32) -> [i64; 3] {
        p.map(|c| (c / cell).floor() as i64)
    }

    /// Indices of the points in the 27 cubes around `p` (a superset of those within `cell`).
    fn near(&self, p: P3) -> impl Iterator<Item = usize> + '_ {
        let k = Self::key(p, self.cell);
        (-1i64..=1)
            .flat_map(move |a| (-1i64..=1).flat_map(move |b| (-1i64..=1).map(move |c| [a, b, c])))
            .filter_map(move |d| {
                self.cells.get(&[
                    k[0].saturating_add(d[0]),
                    k[1].saturating_add(d[1]),
                    k[2].saturating_add(d[2]),
                ])
            })
            .flatten()
            .copied()
    }
}

/// Mesh score of the pair (cos of the worse mesh cone angle) if the real jaws touch at the two
/// points and hold; `None` otherwise.
fn mesh_score(m: &MeshIndex, p: P3, q: P3, max_width: f32, max_angle: f32) -> Result<Option<f32>> {
    let d = sub(q, p);
    let axis = normalize(d);
    let centre = add(p, scale(d, 0.5));
    // Start the jaws a little outside the points even when the pair spans the full opening.
    let half = (max_width / 2.0).max(norm(d) / 2.0) + MESH_CONTACT_TOLERANCE;
    let Some((c1, n1, c2, n2)) = cast_closing_line_indexed(m, centre, axis, half)? else {
        return Ok(None);
    };
    if norm(sub(c1, p)) > MESH_CONTACT_TOLERANCE || norm(sub(c2, q)) > MESH_CONTACT_TOLERANCE {
        return Ok(None);
    }
    let a = antipodal_angle_deg(c1, n1, c2, n2);
    Ok((a <= max_angle).then(|| a.to_radians().cos()))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::dot;
    use crate::mechanics::primitives::box_mesh;

    /// A grid-sampled box surface with outward normals.
    pub(crate) fn box_cloud(half: P3, step: f32) -> PointCloud {
        let mut points = Vec::new();
        let mut normals = Vec::new();
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let nu = (2.0 * half[u] / step).round() as usize;
            let nv = (2.0 * half[v] / step).round() as usize;
            for s in [-1.0f32, 1.0] {
                for a in 0..=nu {
                    for b in 0..=nv {
                        let mut p = [0.0; 3];
                        p[axis] = s * half[axis];
                        p[u] = -half[u] + a as f32 * step;
                        p[v] = -half[v] + b as f32 * step;
                        let mut n = [0.0; 3];
                        n[axis] = s;
                        points.push(p);
                        normals.push(n);
                    }
                }
            }
        }
        PointCloud {
            points,
            normals: Some(normals),
            viewpoints: vec![],
        }
    }

    #[test]
    fn box_pairs_cross_opposite_faces() {
        let half = [0.025, 0.04, 0.06];
        let cloud = box_cloud(half, 0.005);
        let mesh = box_mesh([0.0; 3], half);
        for check in [None, Some(&mesh)] {
            let pairs = antipodal_candidates(&cloud, check, 150, 0.3, 0.01, 0.085, 42).unwrap();
            assert!(pairs.len() > 30, "only {} pairs", pairs.len());
            let n = cloud.normals.as_ref().unwrap();
            for &(i, j, s) in &pairs {
                assert!(dot(n[i], n[j]) < -0.99, "normals not opposite");
                let w = norm(sub(cloud.points[j], cloud.points[i]));
                // Across x (0.05) or y (0.08); z (0.12) exceeds the opening.
                assert!(
                    (w - 0.05).abs() < 0.01 || (w - 0.08).abs() < 0.01,
                    "width {w}"
                );
                assert!(s > 0.95 && s <= 1.0);
            }
            assert!(
                pairs.windows(2).all(|w| w[0].2 >= w[1].2),
                "sorted best first"
            );
        }
        // Deterministic for a seed.
        let a = antipodal_candidates(&cloud, None, 50, 0.3, 0.01, 0.085, 1).unwrap();
        assert_eq!(
            a,
            antipodal_candidates(&cloud, None, 50, 0.3, 0.01, 0.085, 1).unwrap()
        );
    }

    #[test]
    fn mesh_check_rejects_pairs_blocked_by_other_geometry() {
        let half = [0.025, 0.04, 0.06];
        let cloud = box_cloud(half, 0.005);
        // The real object is wider than the cloud says: no jaw touches where the cloud claims.
        let wider = box_mesh([0.0; 3], [0.035, 0.05, 0.06]);
        let pairs = antipodal_candidates(&cloud, Some(&wider), 100, 0.3, 0.01, 0.085, 3).unwrap();
        assert!(pairs.is_empty(), "{} pairs survived", pairs.len());
    }

    #[test]
    fn rejects_bad_input() {
        let mut cloud = box_cloud([0.02; 3], 0.01);
        assert!(antipodal_candidates(&cloud, None, 10, 0.3, 0.05, 0.01, 0).is_err());
        assert!(antipodal_candidates(&cloud, None, 10, -0.3, 0.0, 0.1, 0).is_err());
        cloud.normals = None;
        assert!(antipodal_candidates(&cloud, None, 10, 0.3, 0.0, 0.1, 0).is_err());
        let empty = PointCloud {
            normals: Some(vec![]),
            ..PointCloud::default()
        };
        assert!(antipodal_candidates(&empty, None, 10, 0.3, 0.0, 0.1, 0)
            .unwrap()
            .is_empty());
    }
}
