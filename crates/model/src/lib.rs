//! The learned pair scorer: a siamese PointNet++ over patches (METHOD.md §3), its training and
//! inference. Built on burn's `flex` CPU backend.
//!
//! - [`preprocess`]: each patch in its own frame, FPS + kNN grouping (plain Rust, no autodiff);
//! - [`network`]: encoder φ, pair head, and the split first layer that makes "encode once" work;
//! - [`weights`]: the weights file with its architecture header;
//! - [`inference`]: [`inference::FastNet`], a plain-Rust (sgemm) inference copy of the network;
//! - [`scorer`]: [`LearnedScorer`], the core `PairScorer` implementation;
//! - [`train`]: the training loop.
pub mod batch;
pub mod error;
pub mod inference;
pub mod network;
pub mod preprocess;
pub mod scorer;
pub mod train;
pub mod weights;

pub use error::{ModelError, Result};
pub use network::{Net, NetConfig};
pub use scorer::LearnedScorer;
