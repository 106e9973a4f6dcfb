//! rcvgrasp core: everything that does not need a deep-learning framework.
//!
//! Data flow: [`synth`] makes labelled [`patch::PatchPair`]s for training, [`dataset`] stores them,
//! a [`scorer::PairScorer`] judges pairs, and [`pair_metrics`] turns judgements on labelled pairs
//! into an accuracy report. At run time [`cloud`] loads and preprocesses a point cloud and
//! [`detect`] turns it into ranked grasps. On real meshes, [`sensing`] simulates the depth sensor,
//! [`mechanics`] checks grasps against the true mesh, [`datasets`] loads ACRONYM's labels, and
//! [`object_eval`] runs the object-level protocol over all of them. [`stereo`] turns camera pairs
//! into clouds (OpenCV, behind the `stereo` feature).
//! Every length is in metres.

pub mod camera;
pub mod cloud;
pub mod completion;
pub mod constraints;
pub mod dataset;
pub mod datasets;
pub mod detect;
pub mod error;
pub mod geometry;
pub mod io_util;
pub mod mechanics;
pub mod mesh;
pub mod object_eval;
pub mod pair_metrics;
pub mod patch;
pub mod scorer;
pub mod sensing;
pub mod simulation;
pub mod stereo;
pub mod synth;

pub use constraints::{GraspConstraints, PairGeometry, Violations};
pub use error::{CoreError, Result};
pub use patch::{Patch, PatchPair, PatchSpec, CHANNELS};
