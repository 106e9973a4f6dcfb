//! rcvgrasp core: everything that does not need a deep-learning framework.
//!
//! Data flow: [`synth`] makes labelled [`patch::PatchPair`]s for training, [`dataset`] stores them,
//! a [`scorer::PairScorer`] judges pairs, and [`eval`] turns judgements into a report.
//! Every length is in metres.

pub mod camera;
pub mod cloud;
pub mod constraints;
pub mod dataset;
pub mod detect;
pub mod error;
pub mod eval;
pub mod evaluation;
pub mod geometry;
pub mod io_util;
pub mod mesh;
pub mod objects;
pub mod patch;
pub mod scorer;
pub mod synth;

pub use constraints::{GraspConstraints, PairGeometry, Violations};
pub use error::{CoreError, Result};
pub use patch::{Patch, PatchPair, PatchSpec, CHANNELS};
