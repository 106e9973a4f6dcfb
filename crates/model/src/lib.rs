//! The learned pair scorer: a siamese PointNet++ over patches (METHOD.md §3).
//!
//! Inference is plain Rust and needs no deep-learning framework:
//! - [`config`]: the network's sizes, validated on load;
//! - [`preprocess`]: each patch in its own frame, FPS + kNN grouping;
//! - [`weights`]: the safetensors weights file with its JSON header;
//! - [`grouping`]: the fast, bit-identical FPS + kNN grouping inference uses;
//! - [`inference`]: [`inference::FastNet`], the network as sgemm layers;
//! - [`scorer`]: [`LearnedScorer`], the core `PairScorer` implementation, and the built-in weights;
//! - [`run`]: a training run's config, state and metrics (plain data).
//!
//! Training needs burn's autodiff and sits behind the `train` feature:
//! [`network`] (the burn modules), [`batch`], [`burn_bridge`] (burn ↔ weights tensors, the burn
//! reference paths) and [`train`] (the loop).
pub mod config;
pub mod error;
pub mod grouping;
pub mod inference;
pub mod preprocess;
pub mod run;
pub mod scorer;
pub mod weights;

#[cfg(feature = "train")]
pub mod batch;
#[cfg(feature = "train")]
pub mod burn_bridge;
#[cfg(feature = "train")]
pub mod network;
#[cfg(feature = "train")]
pub mod train;

pub use config::NetConfig;
pub use error::{ModelError, Result};
pub use scorer::{LearnedScorer, ShippedModel};
