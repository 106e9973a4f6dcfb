//! Classification reports on labelled pairs.
mod report;

pub use report::{evaluate, Confusion, KindStats, Report};
