//! End to end on a box, where the right answer is known: opposite faces 50 and 70 mm apart fit
//! the Piper gripper, the 120 mm pair does not.
use super::*;
use crate::cloud::PointCloud;
use crate::detect::gripper::Gripper;
use crate::detect::pairing::Pairing;
use crate::mechanics::primitives::box_mesh;
use crate::scorer::AnalyticScorer;
use crate::sensing::{mesh_cloud, rendered_cloud, CloudKind, SensorSetup};
use crate::{GraspConstraints, PatchSpec};

fn small_protocol() -> ProtocolConfig {
    let mut cfg = ProtocolConfig::default();
    cfg.detect.samples = 60;
    cfg.true_normal_samples = 30_000;
    cfg.graspable_samples = 1500;
    cfg
}

/// A 50 × 70 × 120 mm box: its truth and mesh cloud under the small protocol with `pairing`.
struct BoxCase {
    gripper: Gripper,
    spec: PatchSpec,
    cfg: ProtocolConfig,
    truth: MeshTruth,
    cloud: PointCloud,
}

impl BoxCase {
    fn new(pairing: Pairing) -> Self {
        let mesh = box_mesh([0.01, -0.02, 0.06], [0.025, 0.035, 0.06]);
        let gripper = Gripper::load("piper").unwrap();
        let mut cfg = small_protocol();
        cfg.detect.pairing = pairing;
        let truth = MeshTruth::new(&mesh, &gripper, &cfg, 7).unwrap();
        let cloud = mesh_cloud(&mesh, 40_000, 7).unwrap();
        Self {
            gripper,
            spec: PatchSpec::default(),
            cfg,
            truth,
            cloud,
        }
    }

    fn evaluate(&self, method: &Method) -> MethodResult {
        evaluate_method(
            &self.cloud,
            CloudKind::Mesh,
            &self.truth,
            method,
            &self.spec,
            &self.gripper,
            &self.cfg,
        )
        .unwrap()
    }

    fn analytic(&self) -> MethodResult {
        let scorer = AnalyticScorer::new(self.spec, GraspConstraints::default());
        self.evaluate(&Method::Scorer(&scorer))
    }
}

#[test]
fn analytic_scorer_on_a_box_keeps_valid_grasps() {
    // The thesis protocol: all ordered pairs among the samples.
    let case = BoxCase::new(Pairing::AllSamples);
    let r = case.analytic();

    // A contact on a corner may have no patch; every other pair is scored, both orders.
    let n = r.patches.unwrap();
    assert!(n >= 55, "{n} patches of 60 contacts");
    assert_eq!(r.pairs_scored, Some(n * (n - 1)), "all ordered pairs");
    assert_eq!(r.pair_scores.len(), n * (n - 1));
    let f = r.fraction_graspable.unwrap();
    assert!(f > 0.0 && f < 0.2, "fraction graspable {f}");
    assert!(r.after_nms.unwrap() >= 2);
    // Kept pairs sit on opposite faces: valid with the box's true normals.
    let v = r.analytic_validity.percent.unwrap();
    assert!(
        v >= 90.0,
        "analytic validity {v} %: {:?}",
        r.analytic_validity.violations
    );
    assert!(!r.grasps.is_empty());
    let p1 = r.precision(1, HEADLINE_MU).unwrap();
    let p10 = r.precision(10, HEADLINE_MU).unwrap();
    assert_eq!(p1, 1.0, "best grasp must hold: {:?}", r.grasps[0].check);
    let valid = r
        .grasps
        .iter()
        .filter(|g| g.check.valid(HEADLINE_MU))
        .count();
    assert!(
        valid * 10 >= r.grasps.len() * 8,
        "{valid} of {} valid",
        r.grasps.len()
    );
    assert!(
        (p10 - valid as f64 / 10.0).abs() < 1e-12,
        "P@10 divides by 10"
    );
    assert!(r.coverage.unwrap() > 0.0);

    // The antipodal baseline on the same cloud also finds face pairs.
    let a = case.evaluate(&Method::Antipodal);
    assert_eq!(a.pairs_scored, None);
    assert!(a.candidates > 10);
    assert!(a.analytic_validity.percent.unwrap() > 50.0);
    assert_eq!(
        a.precision(1, HEADLINE_MU),
        Some(1.0),
        "{:?}",
        a.grasps.first().map(|g| &g.check)
    );

    let report = ObjectReport {
        object: "box".into(),
        mesh: "box".into(),
        graspable_surface_fraction: case.truth.surface.fraction(),
        results: vec![r, a],
        errors: vec![],
    };
    let m = means(std::slice::from_ref(&report));
    assert_eq!(m.len(), 2);
    assert_eq!(m[0].objects, 1);
    assert!(serde_json::to_string(&report)
        .unwrap()
        .contains("precision_at_10"));
}

#[test]
fn rendered_box_cloud_sees_both_sides() {
    let mesh = box_mesh([0.0, 0.0, 0.06], [0.025, 0.035, 0.06]);
    let setup = SensorSetup {
        width: 160,
        height: 120,
        fx: 150.0,
        fy: 150.0,
        cx: 79.5,
        cy: 59.5,
        ..Default::default()
    };
    let c = rendered_cloud(&mesh, &setup, 1).unwrap();
    assert_eq!(c.viewpoints.len(), 2);
    assert!(c.normals.is_none());
    assert!(c.points.iter().any(|p| p[0] < -0.024) && c.points.iter().any(|p| p[0] > 0.024));
    assert!(thesis_row("003_cracker_box").is_some_and(|r| r.kept == 125));
    assert!(thesis_row("ape").is_none());
}

#[test]
fn closing_line_pairs_on_a_box_are_opposite_faces_and_hold() {
    let r = BoxCase::new(Pairing::ClosingLine).analytic();
    // Contacts on the 50 and 70 mm face pairs find a partner; those across 120 mm none.
    let pairs = r.pairs_scored.unwrap();
    assert!(
        pairs > 10 && pairs < 60,
        "{pairs} closing-line pairs for 60 contacts"
    );
    assert!(r.after_nms.unwrap() >= 2);
    let v = r.analytic_validity.percent.unwrap();
    assert!(v >= 90.0, "analytic validity {v} %");
    assert!(!r.grasps.is_empty());
    assert_eq!(r.precision(1, HEADLINE_MU).unwrap(), 1.0);
    let valid = r
        .grasps
        .iter()
        .filter(|g| g.check.valid(HEADLINE_MU))
        .count();
    assert!(
        valid * 10 >= r.grasps.len() * 8,
        "{valid} of {}",
        r.grasps.len()
    );
}
