//! Patches: the 32 × 32 structured surface grids a jaw touches, and pairs of them.
mod grid;
mod spec;

pub use grid::{grid_normals, Patch, PatchPair};
pub use spec::PatchSpec;

/// Per-point channels: `x y z` (m) then the unit outward normal `nx ny nz`.
///
/// xyz alone cannot tell the outer faces of a box from the inner walls of a cup (the two look the
/// same); the normal channel, oriented outward (toward the sensor on real clouds), can.
pub const CHANNELS: usize = 6;
