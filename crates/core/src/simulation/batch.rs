//! Many trials on one object, spread over rayon's threads: every trial owns its world, so the
//! outcomes do not depend on the thread count or order.
use super::config::SimConfig;
use super::gripper_bodies::Actuation;
use super::object_body::SimObject;
use super::trial::{run_trial, SimGrasp, TrialResult};
use crate::detect::gripper::Gripper;
use crate::mechanics::MeshIndex;
use crate::Result;
use rayon::prelude::*;
use std::time::Instant;

/// The outcomes, in grasp order, and how long they took.
#[derive(Clone, Debug)]
pub struct TrialBatch {
    pub results: Vec<TrialResult>,
    pub wall_s: f64,
}

impl TrialBatch {
    pub fn trials_per_s(&self) -> f64 {
        self.results.len() as f64 / self.wall_s.max(1e-9)
    }

    pub fn successes(&self) -> usize {
        self.results.iter().filter(|r| r.success()).count()
    }
}

pub fn run_trials(
    object: &SimObject,
    index: &MeshIndex,
    gripper: &Gripper,
    act: Actuation,
    grasps: &[SimGrasp],
    cfg: &SimConfig,
) -> Result<TrialBatch> {
    cfg.validate()?;
    let t0 = Instant::now();
    let results = grasps
        .par_iter()
        .map(|g| run_trial(object, index, gripper, act, g, cfg))
        .collect::<Result<Vec<_>>>()?;
    Ok(TrialBatch {
        results,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
