//! The one patch layout shared by the synthetic generator and the extractor for real clouds.
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};

/// Layout of a patch: a `grid × grid` lattice of side `side` metres, row-major.
///
/// Point `k = row · grid + col` sits, before any surface displacement, at tangent-plane coordinates
/// `u = (col / (grid − 1) − ½) · side`, `v = (row / (grid − 1) − ½) · side` around the contact point,
/// which lies between the four central points. Patches are stored in the pair's frame; a pair is
/// centred on the centroid of all its points (METHOD.md §2, centroid normalisation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PatchSpec {
    /// Points per side (32 in the thesis).
    pub grid: usize,
    /// Physical side length (m). 20 mm: about a jaw pad (Robotiq 2F-85: 22 mm, Franka: 18 mm).
    pub side: f32,
}

impl Default for PatchSpec {
    fn default() -> Self {
        Self {
            grid: 32,
            side: 0.020,
        }
    }
}

impl PatchSpec {
    pub fn points(&self) -> usize {
        self.grid * self.grid
    }
    /// Distance between neighbouring grid points (m): 0.645 mm by default.
    pub fn spacing(&self) -> f32 {
        self.side / (self.grid - 1) as f32
    }
    /// Normalised in-plane coordinates `(x̂, ŷ) ∈ [−1, 1]²` of grid point `k`.
    pub fn normalised_uv(&self, k: usize) -> (f32, f32) {
        let (row, col) = (k / self.grid, k % self.grid);
        let g = (self.grid - 1) as f32;
        (2.0 * col as f32 / g - 1.0, 2.0 * row as f32 / g - 1.0)
    }
    /// In-plane coordinates `(u, v)` in metres of grid point `k`.
    pub fn uv(&self, k: usize) -> (f32, f32) {
        let (x, y) = self.normalised_uv(k);
        (x * self.side / 2.0, y * self.side / 2.0)
    }
    /// Indices of the 4 grid points around the contact point (the grid has an even side).
    pub fn central_indices(&self) -> [usize; 4] {
        let (a, b) = (self.grid / 2 - 1, self.grid / 2);
        [
            a * self.grid + a,
            a * self.grid + b,
            b * self.grid + a,
            b * self.grid + b,
        ]
    }
    pub fn validate(&self) -> Result<()> {
        if self.grid < 4 || !self.grid.is_multiple_of(2) {
            return Err(CoreError::Config(format!(
                "patch grid must be even and ≥ 4, got {}",
                self.grid
            )));
        }
        if !(self.side.is_finite() && self.side > 0.0) {
            return Err(CoreError::Config(format!(
                "patch side must be > 0 m, got {}",
                self.side
            )));
        }
        Ok(())
    }
}
