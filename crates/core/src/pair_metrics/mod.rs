//! Classification reports on labelled pairs.
mod calibration;
mod report;

pub use calibration::{Calibration, ReliabilityBin};
pub use report::{evaluate, Confusion, KindStats, Report};
