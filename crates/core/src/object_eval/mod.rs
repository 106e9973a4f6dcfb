//! Object-level evaluation on real meshes: the thesis protocol (METHOD §4: 200 contacts, all
//! ordered pairs, threshold 0.5, NMS, analytic check of the survivors) on mesh-sampled and
//! rendered two-view clouds, plus what the thesis did not measure: whether the top grasps hold on
//! the true mesh ([`physical`]), how much graspable surface they span ([`coverage`]), two baselines
//! (the analytic scorer, the antipodal sampler) and agreement with ACRONYM's simulated labels.
pub mod acronym_agreement;
pub mod analytic_validity;
pub mod antipodal_baseline;
pub mod auc;
pub mod coverage;
pub mod markdown;
pub mod physical;
pub mod precision;
pub mod protocol;
pub mod protocol_notes;
pub mod recording;
pub mod simulated;
pub mod single_view;
pub mod summary;
pub mod true_normals;

#[cfg(test)]
mod tests;

pub use acronym_agreement::{acronym_patches, agreement, AcronymAgreement, AcronymPatches};
pub use analytic_validity::{analytic_validity, AnalyticValidity};
pub use auc::rank_auc;
pub use coverage::{GraspableSurface, COVERAGE_RADIUS};
pub use physical::{check_grasp, PhysicalCheck, FRICTION_SWEEP, HEADLINE_MU};
pub use precision::precision_at_k;
pub use protocol::{evaluate_method, mu_key, MeshTruth, Method, MethodResult, ProtocolConfig};
pub use simulated::{simulate_results, SimulatedSuccess};
pub use summary::{means, thesis_row, EvalReport, MeanRow, ObjectReport, THESIS_TABLE_4_1};
