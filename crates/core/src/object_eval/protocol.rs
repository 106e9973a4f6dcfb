//! The object-level protocol (METHOD §4, plus physical checks the thesis did not run): one method
//! on one cloud of one mesh → the thesis' counts (pairs scored, fraction graspable, after NMS,
//! analytic validity of the kept candidates) and the physical validity of the top grasps on the
//! true mesh (precision@1/5/10 per μ, coverage).
use super::analytic_validity::{analytic_validity, AnalyticValidity};
use super::antipodal_baseline::antipodal_grasps;
use super::coverage::{GraspableSurface, COVERAGE_RADIUS};
use super::physical::{check_grasp, PhysicalCheck, FRICTION_SWEEP, HEADLINE_MU};
use super::precision::precision_at_k;
use super::recording::RecordingScorer;
use super::simulated::SimulatedSuccess;
use super::true_normals::TrueNormals;
use crate::cloud::PointCloud;
use crate::constraints::GraspConstraints;
use crate::detect::gripper::Gripper;
use crate::detect::pipeline::{detect, DetectConfig, Grasp};
use crate::geometry::P3;
use crate::mechanics::MeshIndex;
use crate::mesh::TriMesh;
use crate::patch::PatchSpec;
use crate::scorer::PairScorer;
use crate::sensing::CloudKind;
use crate::{CoreError, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// Everything the protocol fixes. The default is the thesis protocol, except for the pairing
/// (the detector's default, [`crate::detect::pairing::Pairing`]; `all_pairs` applies to the
/// thesis' all-samples pairing).
#[derive(Clone, Debug)]
pub struct ProtocolConfig {
    /// 200 samples, all ordered pairs (with all-samples pairing), threshold 0.5, top 10 grasps.
    pub detect: DetectConfig,
    /// Constraints of the analytic validity check.
    pub constraints: GraspConstraints,
    /// Friction coefficients of the physical check.
    pub mus: Vec<f32>,
    /// Friction cone of the antipodal baseline sampler and of the graspable surface.
    pub antipodal_mu: f32,
    pub coverage_radius: f32,
    /// Mesh samples standing in for the true surface normals.
    pub true_normal_samples: usize,
    /// Mesh samples of the graspable-surface estimate.
    pub graspable_samples: usize,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            detect: DetectConfig {
                samples: 200,
                all_pairs: true,
                threshold: 0.5,
                top_k: 10,
                ..Default::default()
            },
            constraints: GraspConstraints::default(),
            mus: FRICTION_SWEEP.to_vec(),
            antipodal_mu: HEADLINE_MU,
            coverage_radius: COVERAGE_RADIUS,
            true_normal_samples: 100_000,
            graspable_samples: 4000,
        }
    }
}

/// What the checks need to know about the real object, built once per mesh.
pub struct MeshTruth {
    pub index: MeshIndex,
    pub normals: TrueNormals,
    pub surface: GraspableSurface,
}

impl MeshTruth {
    pub fn new(mesh: &TriMesh, gripper: &Gripper, cfg: &ProtocolConfig, seed: u64) -> Result<Self> {
        Ok(Self {
            index: MeshIndex::new(mesh)?,
            normals: TrueNormals::new(mesh, cfg.true_normal_samples, seed ^ 0x5eed)?,
            surface: GraspableSurface::new(
                mesh,
                cfg.graspable_samples,
                gripper,
                cfg.antipodal_mu,
                seed,
            )?,
        })
    }
}

/// A grasp detector under test.
pub enum Method<'a> {
    /// `detect` with this pair scorer.
    Scorer(&'a dyn PairScorer),
    /// The classic antipodal sampler ([`antipodal_grasps`]).
    Antipodal,
}

impl Method<'_> {
    pub fn name(&self) -> String {
        match self {
            Method::Scorer(s) => s.name().to_string(),
            Method::Antipodal => "antipodal".into(),
        }
    }
}

/// One predicted grasp and what the mesh says about it.
#[derive(Clone, Debug, Serialize)]
pub struct GraspOutcome {
    pub score: f32,
    pub position: P3,
    pub width: f32,
    pub check: PhysicalCheck,
}

/// The numbers of one method on one cloud.
#[derive(Clone, Debug, Serialize)]
pub struct MethodResult {
    pub cloud: CloudKind,
    pub method: String,
    /// Points after preprocessing.
    pub points_used: usize,
    /// Patches cut (scorers only): `pairs_scored = patches · (patches − 1)` with all pairs.
    pub patches: Option<usize>,
    /// Ordered pairs scored (scorers only; the antipodal sampler scores no pairs).
    pub pairs_scored: Option<usize>,
    pub pairs_graspable: Option<usize>,
    /// `pairs_graspable / pairs_scored` (thesis: ≈ 1.2 %), as a fraction.
    pub fraction_graspable: Option<f64>,
    /// Candidates kept by NMS (scorers only).
    pub after_nms: Option<usize>,
    /// Pairs judged by the analytic check: the NMS survivors, or the antipodal sampler's pairs.
    pub candidates: usize,
    /// Analytic check with the mesh-true outward normals at the contact centres.
    pub analytic_validity: AnalyticValidity,
    /// Analytic check with the normals estimated from the cloud (patch planes / cloud normals).
    pub analytic_validity_cloud_normals: AnalyticValidity,
    /// The collision-free grasps returned (at most `top_k`), best first.
    pub grasps: Vec<GraspOutcome>,
    /// Keyed by μ (e.g. "0.5"); fewer than k grasps count the missing ones as failures.
    pub precision_at_1: BTreeMap<String, f64>,
    pub precision_at_5: BTreeMap<String, f64>,
    pub precision_at_10: BTreeMap<String, f64>,
    /// Graspable surface within `coverage_radius` of a contact of the returned grasps.
    pub coverage: Option<f64>,
    /// The same, counting only the real contacts of grasps valid at μ = 0.5.
    pub coverage_valid: Option<f64>,
    /// Wall time of the detection itself (s), checks excluded.
    pub seconds: f64,
    /// The returned grasps closed, lifted and shaken on the true mesh (`eval-objects --sim`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated: Option<SimulatedSuccess>,
    /// Every pair score the scorer produced (for histograms).
    #[serde(skip)]
    pub pair_scores: Vec<f32>,
    /// The grasps as detected (for pictures).
    #[serde(skip)]
    pub detected: Vec<Grasp>,
}

/// The JSON key of a friction coefficient.
pub fn mu_key(mu: f32) -> String {
    format!("{mu}")
}

impl MethodResult {
    /// Precision@k (1, 5 or 10) at `mu`, if it was measured.
    pub fn precision(&self, k: usize, mu: f32) -> Option<f64> {
        let m = match k {
            1 => &self.precision_at_1,
            5 => &self.precision_at_5,
            10 => &self.precision_at_10,
            _ => return None,
        };
        m.get(&mu_key(mu)).copied()
    }
}

/// Runs `method` on `cloud` (in the mesh frame) and checks its output against `truth`.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_method(
    cloud: &PointCloud,
    kind: CloudKind,
    truth: &MeshTruth,
    method: &Method,
    spec: &PatchSpec,
    gripper: &Gripper,
    cfg: &ProtocolConfig,
) -> Result<MethodResult> {
    let true_normal = |p: P3| {
        truth
            .normals
            .at(p)
            .ok_or_else(|| CoreError::Input("a contact centre is not finite".into()))
    };
    let start = Instant::now();
    let mut r = MethodResult {
        cloud: kind,
        method: method.name(),
        points_used: 0,
        patches: None,
        pairs_scored: None,
        pairs_graspable: None,
        fraction_graspable: None,
        after_nms: None,
        candidates: 0,
        analytic_validity: AnalyticValidity::default(),
        analytic_validity_cloud_normals: AnalyticValidity::default(),
        grasps: Vec::new(),
        precision_at_1: BTreeMap::new(),
        precision_at_5: BTreeMap::new(),
        precision_at_10: BTreeMap::new(),
        coverage: None,
        coverage_valid: None,
        seconds: 0.0,
        simulated: None,
        pair_scores: Vec::new(),
        detected: Vec::new(),
    };
    // (c1, true n1, c2, true n2) and the same with the cloud's normals.
    let mut with_true = Vec::new();
    let mut with_cloud = Vec::new();
    match method {
        Method::Scorer(s) => {
            let rec = RecordingScorer::new(*s);
            let d = detect(cloud.clone(), spec, gripper, &rec, &cfg.detect)?;
            r.seconds = start.elapsed().as_secs_f64();
            r.pair_scores = rec.take();
            r.points_used = d.stats.points_used;
            r.patches = Some(d.stats.patches);
            r.pairs_scored = Some(d.stats.pairs_scored);
            r.pairs_graspable = Some(d.stats.pairs_graspable);
            r.fraction_graspable =
                Some(d.stats.pairs_graspable as f64 / d.stats.pairs_scored.max(1) as f64);
            r.after_nms = Some(d.stats.after_nms);
            for c in &d.kept {
                let (c1, c2) = (d.centres[c.i], d.centres[c.j]);
                with_true.push((c1, true_normal(c1)?, c2, true_normal(c2)?));
                with_cloud.push((
                    c1,
                    d.patches[c.i].plane_normal(),
                    c2,
                    d.patches[c.j].plane_normal(),
                ));
            }
            r.detected = d.grasps;
        }
        Method::Antipodal => {
            let c = cfg.detect.preprocess.apply(cloud.clone(), cfg.detect.seed);
            let normals = c.normals.clone().unwrap_or_default();
            let a = antipodal_grasps(
                &c,
                gripper,
                cfg.detect.samples,
                cfg.antipodal_mu,
                cfg.detect.top_k,
                cfg.detect.approach_steps,
                cfg.detect.seed,
            )?;
            r.seconds = start.elapsed().as_secs_f64();
            r.points_used = c.points.len();
            for &(i, j, _) in &a.candidates {
                let (c1, c2) = (c.points[i], c.points[j]);
                with_true.push((c1, true_normal(c1)?, c2, true_normal(c2)?));
                with_cloud.push((c1, normals[i], c2, normals[j]));
            }
            r.detected = a.grasps;
        }
    }
    r.candidates = with_true.len();
    r.analytic_validity = analytic_validity(with_true, &cfg.constraints);
    r.analytic_validity_cloud_normals = analytic_validity(with_cloud, &cfg.constraints);
    r.detected.truncate(cfg.detect.top_k);
    for g in &r.detected {
        r.grasps.push(GraspOutcome {
            score: g.score,
            position: g.position,
            width: g.width,
            check: check_grasp(&truth.index, g, gripper)?,
        });
    }
    for &mu in &cfg.mus {
        let valid: Vec<bool> = r.grasps.iter().map(|g| g.check.valid(mu)).collect();
        r.precision_at_1
            .insert(mu_key(mu), precision_at_k(&valid, 1));
        r.precision_at_5
            .insert(mu_key(mu), precision_at_k(&valid, 5));
        r.precision_at_10
            .insert(mu_key(mu), precision_at_k(&valid, 10));
    }
    let predicted: Vec<P3> = r.detected.iter().flat_map(|g| g.contacts).collect();
    r.coverage = truth.surface.coverage(&predicted, cfg.coverage_radius);
    let real: Vec<P3> = r
        .grasps
        .iter()
        .filter(|g| g.check.valid(HEADLINE_MU))
        .filter_map(|g| g.check.contacts.map(|(p1, _, p2, _)| [p1, p2]))
        .flatten()
        .collect();
    r.coverage_valid = truth.surface.coverage(&real, cfg.coverage_radius);
    Ok(r)
}
