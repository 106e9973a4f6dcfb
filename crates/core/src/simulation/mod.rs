//! Simulated grasp execution (rapier3d): close, lift and shake every grasp on the true mesh, as
//! ACRONYM's FleX trials do. [`SimObject`] is built once per mesh (convex decomposition, mass
//! properties); [`run_trial`] runs one grasp; [`run_trials`] runs many across threads.
pub mod acronym;
pub mod batch;
pub mod config;
pub mod grasps_file;
pub mod gripper_bodies;
pub mod object_body;
pub mod protocol;
pub mod trace;
pub mod trial;

#[cfg(test)]
mod tests;

pub use batch::{run_trials, TrialBatch};
pub use config::{default_shake, ShakeKind, ShakeStage, SimConfig};
pub use gripper_bodies::Actuation;
pub use object_body::{check_solid, ObjectShape, SimObject, SolidProblem};
pub use trace::TraceStep;
pub use trial::{rigid_rotation, run_trial, run_trial_traced, Outcome, SimGrasp, TrialResult};
