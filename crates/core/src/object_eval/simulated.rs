//! Simulated success of the returned grasps (`eval-objects --sim`): each method's top grasps are
//! closed, lifted and shaken on the true mesh ([`crate::simulation`]), so the report shows what a
//! robot would see beside two-point force closure, which the antipodal baseline optimises.
use super::precision::precision_at_k;
use super::protocol::MethodResult;
use crate::detect::gripper::Gripper;
use crate::mechanics::MeshIndex;
use crate::simulation::{run_trials, Actuation, Outcome, SimConfig, SimGrasp, SimObject};
use crate::Result;
use serde::Serialize;

/// The trials of one method's returned grasps on one cloud.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimulatedSuccess {
    /// Per returned grasp, best first.
    pub outcomes: Vec<Outcome>,
    /// Protocol stages each grasp survived (closed, lifted, then the shake stages).
    pub stages_held: Vec<usize>,
    /// Held among the first k, divided by k (missing grasps count as failures, as for P@k).
    pub success_at_1: f64,
    pub success_at_5: f64,
    pub success_at_10: f64,
}

impl SimulatedSuccess {
    fn new(outcomes: Vec<Outcome>, stages_held: Vec<usize>) -> Self {
        let held: Vec<bool> = outcomes.iter().map(|o| *o == Outcome::Held).collect();
        Self {
            success_at_1: precision_at_k(&held, 1),
            success_at_5: precision_at_k(&held, 5),
            success_at_10: precision_at_k(&held, 10),
            outcomes,
            stages_held,
        }
    }

    pub fn success_at(&self, k: usize) -> Option<f64> {
        match k {
            1 => Some(self.success_at_1),
            5 => Some(self.success_at_5),
            10 => Some(self.success_at_10),
            _ => None,
        }
    }
}

/// Simulates the returned grasps of every result of one object as one batch (rayon spreads the
/// trials over the threads) and stores each result's [`SimulatedSuccess`]. Returns the trials run.
pub fn simulate_results(
    results: &mut [MethodResult],
    object: &SimObject,
    index: &MeshIndex,
    gripper: &Gripper,
    act: Actuation,
    cfg: &SimConfig,
) -> Result<usize> {
    let grasps: Vec<SimGrasp> = results
        .iter()
        .flat_map(|r| &r.detected)
        .map(|g| SimGrasp {
            position: g.position,
            rotation: g.rotation,
            width: g.width,
        })
        .collect();
    let batch = run_trials(object, index, gripper, act, &grasps, cfg)?;
    let mut trials = batch.results.into_iter();
    for r in results.iter_mut() {
        let mine: Vec<_> = trials.by_ref().take(r.detected.len()).collect();
        r.simulated = Some(SimulatedSuccess::new(
            mine.iter().map(|t| t.outcome).collect(),
            mine.iter().map(|t| t.stages_held).collect(),
        ));
    }
    Ok(grasps.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn success_at_k_charges_missing_grasps() {
        use Outcome::*;
        let s = SimulatedSuccess::new(vec![Held, Dropped, Held], vec![14, 3, 14]);
        assert_eq!(s.success_at(1), Some(1.0));
        assert_eq!(s.success_at(5), Some(0.4));
        assert_eq!(s.success_at(10), Some(0.2));
        assert_eq!(s.success_at(3), None);
        let none = SimulatedSuccess::new(vec![Missed], vec![0]);
        assert_eq!(none.success_at_1, 0.0);
    }
}
