//! The classic antipodal sampler as a complete detector, so it can be judged exactly like the
//! learned pipeline: [`antipodal_candidates`] on the same cloud (its normals, no mesh), each pair
//! turned into a gripper pose collision-free against the cloud ([`grasp_pose`], approach from the
//! nearest viewpoint as in `detect`), best antipodal score first, up to `top_k` grasps.
use crate::cloud::index::CloudIndex;
use crate::cloud::PointCloud;
use crate::detect::gripper::Gripper;
use crate::detect::occlusion::{cloud_spacing, Occlusion};
use crate::detect::pipeline::{preferred_approach, Grasp};
use crate::detect::pose::{grasp_pose_with, GraspPose};
use crate::geometry::{add, mean, scale};
use crate::mechanics::antipodal_candidates;
use crate::{CoreError, Result};

pub struct AntipodalGrasps {
    /// `(i, j, cos of the worse cone angle)` into the cloud, best first.
    pub candidates: Vec<(usize, usize, f32)>,
    pub grasps: Vec<Grasp>,
}

/// Runs the baseline on `cloud` (normals required). `samples` seeds, cone half-angle atan(`mu`).
pub fn antipodal_grasps(
    cloud: &PointCloud,
    gripper: &Gripper,
    samples: usize,
    mu: f32,
    top_k: usize,
    approach_steps: usize,
    seed: u64,
) -> Result<AntipodalGrasps> {
    antipodal_grasps_with(
        cloud,
        gripper,
        (samples, mu, top_k, approach_steps, seed),
        None,
        &|_, _| true,
    )
}

/// [`antipodal_grasps`] where a pose must also pass `accept(pose, index)` (the single-view
/// obstacles: support plane, way in), the other arguments being `(samples, mu, top_k,
/// approach_steps, seed)`. `hypothesised` marks the cloud points that are not measured: a
/// contact there gets the spare opening, as in `detect` ([`crate::detect::pose::place_fingers`]).
pub fn antipodal_grasps_with(
    cloud: &PointCloud,
    gripper: &Gripper,
    (samples, mu, top_k, approach_steps, seed): (usize, f32, usize, usize, u64),
    hypothesised: Option<&[bool]>,
    accept: &dyn Fn(&GraspPose, &CloudIndex) -> bool,
) -> Result<AntipodalGrasps> {
    let normals = cloud
        .normals
        .as_ref()
        .ok_or_else(|| CoreError::Input("the antipodal baseline needs cloud normals".into()))?;
    let candidates = antipodal_candidates(
        cloud,
        None,
        samples,
        mu,
        gripper.min_opening_m,
        gripper.max_opening_m,
        seed,
    )?;
    let pts = &cloud.points;
    let index = CloudIndex::new(pts);
    let centroid = mean(pts.iter().copied());
    // The same unseen-space rule as `detect`, so both are judged by one collision model.
    let occlusion = Occlusion::new(cloud, cloud_spacing(pts, &index, None));
    let mut grasps = Vec::new();
    for &(i, j, score) in &candidates {
        if grasps.len() >= top_k {
            break;
        }
        let (c1, c2) = (pts[i], pts[j]);
        let preferred = preferred_approach(cloud, scale(add(c1, c2), 0.5), centroid, true);
        let ok = |p: &GraspPose| {
            accept(p, &index) && occlusion.as_ref().is_none_or(|o| o.admits(gripper, p))
        };
        let wide = hypothesised.map_or([false; 2], |h| [h[i], h[j]]);
        let Some(p) = grasp_pose_with(
            pts,
            &index,
            c1,
            c2,
            preferred,
            gripper,
            approach_steps,
            wide,
            &ok,
        ) else {
            continue;
        };
        grasps.push(Grasp::new(score, p, [c1, c2], [normals[i], normals[j]]));
    }
    Ok(AntipodalGrasps { candidates, grasps })
}
