//! A patch as stored and scored: grid points with their outward normals.
use super::{PatchSpec, CHANNELS};
use crate::geometry::{cross, mean, normalize, oriented_toward, pca, sub, P3};
use crate::{CoreError, Result};

/// One patch: `spec.points()` points, each `[x, y, z, nx, ny, nz]` (see [`super::CHANNELS`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Patch {
    pub points: Vec<[f32; CHANNELS]>,
}

/// Two patches in one frame; `a` is contact 1, `b` contact 2.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchPair {
    pub a: Patch,
    pub b: Patch,
}

/// Per-point unit normals of a structured grid, from central differences two cells apart (one-sided
/// at the border), turned to agree with `outward`. The generator and the real-cloud extractor both
/// call this, so the normal channel means the same thing in training and at run time.
pub fn grid_normals(xyz: &[P3], grid: usize, outward: P3) -> Vec<P3> {
    let at = |r: usize, c: usize| xyz[r * grid + c];
    let span = |i: usize| (i.saturating_sub(2), (i + 2).min(grid - 1));
    let mut out = Vec::with_capacity(xyz.len());
    for r in 0..grid {
        for c in 0..grid {
            let (c0, c1) = span(c);
            let (r0, r1) = span(r);
            let n = normalize(cross(sub(at(r, c1), at(r, c0)), sub(at(r1, c), at(r0, c))));
            out.push(oriented_toward(n, outward));
        }
    }
    out
}

impl Patch {
    /// Builds a patch from grid xyz, computing the normal channel with [`grid_normals`].
    pub fn from_grid(xyz: &[P3], spec: &PatchSpec, outward: P3) -> Self {
        let normals = grid_normals(xyz, spec.grid, outward);
        let points = xyz
            .iter()
            .zip(&normals)
            .map(|(p, n)| [p[0], p[1], p[2], n[0], n[1], n[2]])
            .collect();
        Self { points }
    }
    pub fn xyz(&self) -> impl Iterator<Item = P3> + '_ {
        self.points.iter().map(|p| [p[0], p[1], p[2]])
    }
    /// The contact point estimated from the points: the mean of the four central grid points.
    pub fn centre(&self, spec: &PatchSpec) -> P3 {
        mean(spec.central_indices().iter().map(|&k| {
            let p = self.points[k];
            [p[0], p[1], p[2]]
        }))
    }
    /// Mean of the normal channel (not unit length): which side of the surface is outside.
    pub fn mean_normal(&self) -> P3 {
        mean(self.points.iter().map(|p| [p[3], p[4], p[5]]))
    }
    /// Outward unit normal of the least-squares plane through all points (PCA), signed by the
    /// normal channel.
    pub fn plane_normal(&self) -> P3 {
        let xyz: Vec<P3> = self.xyz().collect();
        let n = pca(&xyz).1[2];
        oriented_toward(n, self.mean_normal())
    }
    /// Outward unit normal of a PCA plane through the central `window × window` grid points,
    /// signed by the normal channel: the contact's normal, untouched by folds near the border.
    pub fn central_normal(&self, spec: &PatchSpec, window: usize) -> P3 {
        let g = spec.grid;
        let lo = (g - window.min(g)) / 2;
        let central: Vec<P3> = (lo..lo + window.min(g))
            .flat_map(|r| (lo..lo + window.min(g)).map(move |c| r * g + c))
            .map(|k| [self.points[k][0], self.points[k][1], self.points[k][2]])
            .collect();
        let n = pca(&central).1[2];
        oriented_toward(n, self.mean_normal())
    }

    /// Checks the size and that every value is finite.
    pub fn validate(&self, spec: &PatchSpec) -> Result<()> {
        if self.points.len() != spec.points() {
            return Err(CoreError::Input(format!(
                "patch has {} points, the patch spec needs {}",
                self.points.len(),
                spec.points()
            )));
        }
        if let Some(k) = self
            .points
            .iter()
            .position(|p| p.iter().any(|v| !v.is_finite()))
        {
            return Err(CoreError::Input(format!(
                "patch point {k} has a non-finite value"
            )));
        }
        Ok(())
    }
}
