//! The object protocol on single views: each mesh on a table, one noisy depth camera at several
//! elevations and azimuths ([`crate::sensing::single_view`]), each method's top grasps judged on
//! the true mesh as in [`super::protocol`] ([`check_grasp`]), plus the table: a grasp whose
//! gripper boxes reach below the table top is invalid (the table is solid in the evaluation too).
//!
//! Methods: `detect` with a pair scorer on the single-view path (table removed, objects
//! clustered, hidden side completed by mirror symmetry), and the antipodal sampler on the same
//! single view, on the observed surface only and on the same completed cloud, both with the same
//! obstacles (table, way in) as `detect`.
use super::antipodal_baseline::antipodal_grasps_with;
use super::physical::{check_grasp, HEADLINE_MU};
use super::precision::precision_at_k;
use crate::cloud::PointCloud;
use crate::detect::gripper::Gripper;
use crate::detect::obstacles::Obstacles;
use crate::detect::pipeline::{detect, DetectConfig, Grasp};
use crate::detect::pose::gripper_boxes;
use crate::detect::views::{prepare, Mode, Views};
use crate::geometry::{add, any_perpendicular, dot, normalize, scale, P3};
use crate::mechanics::MeshIndex;
use crate::patch::PatchSpec;
use crate::scorer::PairScorer;
use crate::{CoreError, Result};
use serde::Serialize;
use std::time::Instant;

/// A detector under test on a single view.
pub enum SingleMethod<'a> {
    /// `detect` (single-view path) with this scorer.
    Scorer(&'a dyn PairScorer),
    /// The same, told the true table plane (`--support-plane`, a calibrated workspace) instead of
    /// finding it.
    ScorerTableGiven(&'a dyn PairScorer),
    /// The same, told only which way is up (`--up`, a camera IMU or a calibrated mount),
    /// [`UP_ERROR_DEG`] off the truth, and finding the table itself.
    ScorerUpGiven(&'a dyn PairScorer),
    /// The antipodal sampler on the observed surface only.
    AntipodalObserved,
    /// The antipodal sampler on the completed cloud `detect` builds.
    AntipodalCompleted,
}

impl SingleMethod<'_> {
    pub fn name(&self) -> String {
        match self {
            SingleMethod::Scorer(s) => s.name().to_string(),
            SingleMethod::ScorerTableGiven(s) => format!("{} (table given)", s.name()),
            SingleMethod::ScorerUpGiven(s) => format!("{} (up given)", s.name()),
            SingleMethod::AntipodalObserved => "antipodal (observed only)".into(),
            SingleMethod::AntipodalCompleted => "antipodal (completed)".into(),
        }
    }
}

/// One method on one view of one object.
#[derive(Clone, Debug, Serialize)]
pub struct SingleViewRow {
    pub object: String,
    pub elevation_deg: f32,
    pub azimuth_deg: f32,
    pub method: String,
    /// Collision-free grasps returned (at most `top_k`).
    pub returned: usize,
    /// Of those, valid on the true mesh at μ = 0.5 and clear of the table.
    pub valid: usize,
    /// Returned grasps whose gripper reaches below the table top.
    pub through_table: usize,
    /// Returned grasps with at least one hypothesised contact.
    pub with_hypothesised_contact: usize,
    /// Returned grasps, and of those the valid ones, by their number of hypothesised contacts
    /// (0, 1, 2): how far each kind of grasp can be trusted.
    pub returned_by_hypothesised: [usize; 3],
    pub valid_by_hypothesised: [usize; 3],
    /// Why the invalid ones failed on the mesh, first reason only: the closing line misses the
    /// object, the real opening is outside the gripper's range, the gripper hits the object,
    /// the real contacts are not force-closed at μ = 0.5.
    pub failed_miss: usize,
    pub failed_opening: usize,
    pub failed_collision: usize,
    pub failed_force_closure: usize,
    /// P@10 at μ = 0.5 (missing grasps count as failures).
    pub precision_at_10: f64,
    pub seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// How far (°) the up direction given to [`SingleMethod::ScorerUpGiven`] is off the table's
/// normal: an IMU's gravity or a mount's calibration is off by a degree or two.
pub const UP_ERROR_DEG: f32 = 2.0;

/// The table's normal (`plane`, normal up) tilted by [`UP_ERROR_DEG`].
pub(crate) fn tilted_up(plane: [f32; 4]) -> P3 {
    let n = normalize([plane[0], plane[1], plane[2]]);
    let (s, c) = UP_ERROR_DEG.to_radians().sin_cos();
    normalize(add(scale(n, c), scale(any_perpendicular(n), s)))
}

/// Whether a corner of the gripper's boxes lies below the plane `[a, b, c, d]` (normal up).
pub fn crosses_plane(g: &Grasp, gripper: &Gripper, plane: [f32; 4]) -> bool {
    let n = [plane[0], plane[1], plane[2]];
    let axes = [0, 1, 2].map(|c| [g.rotation[0][c], g.rotation[1][c], g.rotation[2][c]]);
    gripper_boxes(gripper, g.width).iter().any(|(lo, hi)| {
        (0..8).any(|k| {
            let l = [
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            ];
            let w: P3 = std::array::from_fn(|r| {
                g.position[r] + axes[0][r] * l[0] + axes[1][r] * l[1] + axes[2][r] * l[2]
            });
            dot(n, w) + plane[3] < -1e-4
        })
    })
}

/// The grasps of `method` on the single view `cloud`, best first (at most `cfg.top_k`), and
/// whether each has a hypothesised contact.
pub fn single_view_grasps(
    cloud: &PointCloud,
    method: &SingleMethod,
    spec: &PatchSpec,
    gripper: &Gripper,
    cfg: &DetectConfig,
    antipodal_mu: f32,
) -> Result<Vec<Grasp>> {
    let cfg = DetectConfig {
        views: Views::Single,
        ..cfg.clone()
    };
    match method {
        SingleMethod::Scorer(s)
        | SingleMethod::ScorerTableGiven(s)
        | SingleMethod::ScorerUpGiven(s) => {
            Ok(detect(cloud.clone(), spec, gripper, *s, &cfg)?.grasps)
        }
        SingleMethod::AntipodalObserved | SingleMethod::AntipodalCompleted => {
            let Mode::Single { viewpoint, assumed } = cfg.views.resolve(cloud)? else {
                return Err(CoreError::Input("not a single view".into()));
            };
            let c = cfg.preprocess.geometry_keeping_plane(cloud.clone());
            let complete = matches!(method, SingleMethod::AntipodalCompleted);
            let (c, sv) = prepare(
                c,
                viewpoint,
                assumed,
                &cfg.preprocess,
                complete,
                cfg.seed,
                None,
            )?;
            let support = sv.summary.support_plane;
            let accept = |p: &crate::detect::pose::GraspPose, index: &_| {
                Obstacles {
                    points: &c.points,
                    index,
                    hypothesised: &sv.hypothesised,
                    support,
                    image: &sv.image,
                    tol: sv.tol,
                }
                .accept(p, gripper)
            };
            let a = antipodal_grasps_with(
                &c,
                gripper,
                (
                    cfg.samples,
                    antipodal_mu,
                    cfg.top_k,
                    cfg.approach_steps,
                    cfg.seed,
                ),
                Some(&sv.hypothesised),
                &accept,
            )?;
            // The sampler's contacts are cloud points: hypothesised where the point is.
            let index = crate::cloud::index::CloudIndex::new(&c.points);
            let hyp = |p: P3| {
                index
                    .nearest(&p, 1)
                    .first()
                    .is_some_and(|&i| sv.hypothesised[i])
            };
            Ok(a.grasps
                .into_iter()
                .map(|mut g| {
                    g.contacts_observed = [!hyp(g.contacts[0]), !hyp(g.contacts[1])];
                    g
                })
                .collect())
        }
    }
}

/// Runs `method` on one view and judges its grasps on `mesh` and the table `plane`.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_single_view(
    object: &str,
    (elevation_deg, azimuth_deg): (f32, f32),
    cloud: &PointCloud,
    plane: [f32; 4],
    mesh: &MeshIndex,
    method: &SingleMethod,
    spec: &PatchSpec,
    gripper: &Gripper,
    cfg: &DetectConfig,
) -> SingleViewRow {
    let start = Instant::now();
    let mut row = SingleViewRow {
        object: object.to_string(),
        elevation_deg,
        azimuth_deg,
        method: method.name(),
        returned: 0,
        valid: 0,
        through_table: 0,
        with_hypothesised_contact: 0,
        returned_by_hypothesised: [0; 3],
        valid_by_hypothesised: [0; 3],
        failed_miss: 0,
        failed_opening: 0,
        failed_collision: 0,
        failed_force_closure: 0,
        precision_at_10: 0.0,
        seconds: 0.0,
        error: None,
    };
    let mut cfg = cfg.clone();
    match method {
        SingleMethod::ScorerTableGiven(_) => cfg.preprocess.support_plane = Some(plane),
        SingleMethod::ScorerUpGiven(_) => cfg.preprocess.up = Some(tilted_up(plane)),
        _ => {}
    }
    let cfg = &cfg;
    let judged =
        single_view_grasps(cloud, method, spec, gripper, cfg, HEADLINE_MU).and_then(|gs| {
            row.seconds = start.elapsed().as_secs_f64();
            gs.iter()
                .take(cfg.top_k)
                .map(|g| {
                    let table = crosses_plane(g, gripper, plane);
                    let c = check_grasp(mesh, g, gripper)?;
                    let ok = c.valid(HEADLINE_MU) && !table;
                    let why: u8 = if c.contacts.is_none() {
                        1
                    } else if !c.opening_ok {
                        2
                    } else if c.collides {
                        3
                    } else if !c.valid(HEADLINE_MU) {
                        4
                    } else {
                        0
                    };
                    let hypothesised = g.contacts_observed.iter().filter(|&&o| !o).count();
                    Ok((ok, table, hypothesised, why))
                })
                .collect::<Result<Vec<_>>>()
        });
    match judged {
        Ok(v) => {
            row.returned = v.len();
            row.valid = v.iter().filter(|x| x.0).count();
            row.through_table = v.iter().filter(|x| x.1).count();
            for x in &v {
                row.returned_by_hypothesised[x.2] += 1;
                row.valid_by_hypothesised[x.2] += x.0 as usize;
            }
            row.with_hypothesised_contact =
                row.returned_by_hypothesised[1] + row.returned_by_hypothesised[2];
            let count = |k: u8| v.iter().filter(|x| x.3 == k).count();
            row.failed_miss = count(1);
            row.failed_opening = count(2);
            row.failed_collision = count(3);
            row.failed_force_closure = count(4);
            let valid: Vec<bool> = v.iter().map(|x| x.0).collect();
            row.precision_at_10 = precision_at_k(&valid, 10);
        }
        Err(e) => row.error = Some(e.to_string()),
    }
    row
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::GraspConstraints;
    use crate::detect::pipeline::Preprocess;
    use crate::mechanics::primitives::box_mesh;
    use crate::scorer::AnalyticScorer;
    use crate::sensing::single_view::single_view_cloud;
    use crate::sensing::SensorSetup;

    #[test]
    fn a_box_on_a_table_seen_once_is_grasped_validly_and_never_through_the_table() {
        let mesh = box_mesh([0.0, 0.0, 0.05], [0.03, 0.02, 0.05]);
        let (cloud, plane) =
            single_view_cloud(&mesh, &SensorSetup::default(), 30.0, 40.0, 3).unwrap();
        let truth = MeshIndex::new(&mesh).unwrap();
        let g = Gripper::load("piper").unwrap();
        let spec = PatchSpec::default();
        let scorer = AnalyticScorer::new(spec, GraspConstraints::default());
        let cfg = DetectConfig {
            preprocess: Preprocess {
                remove_plane: Some(0.005),
                ..Default::default()
            },
            ..Default::default()
        };
        for m in [
            SingleMethod::Scorer(&scorer),
            SingleMethod::AntipodalObserved,
            SingleMethod::AntipodalCompleted,
        ] {
            let r = evaluate_single_view(
                "box",
                (30.0, 40.0),
                &cloud,
                plane,
                &truth,
                &m,
                &spec,
                &g,
                &cfg,
            );
            assert!(r.error.is_none(), "{:?}", r.error);
            assert_eq!(r.through_table, 0, "{}", r.method);
            if !matches!(m, SingleMethod::AntipodalObserved) {
                assert!(r.valid >= 1, "{}: {r:?}", r.method);
            }
        }
    }
}
