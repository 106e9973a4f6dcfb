//! `detect`: cloud in, ranked collision-checked grasps out, with per-stage timings.
use super::extract::{ExtractMode, PatchExtractor};
use super::gripper::Gripper;
use super::nms::{patch_radii, suppress, suppress_among_posed, Candidate};
use super::obstacles::{lowest_reachable_contact, unobserved_fraction, Obstacles};
use super::occlusion::{cloud_spacing, Occlusion};
use super::pairing::{closing_line_partners, Pairing};
use super::pose::{grasp_pose_with, GraspPose};
use super::ranking::{rank, Ranking};
use super::sampling::{sample_centres, Sampling};
use super::views::{self, Mode, SingleView, SingleViewSummary, Views};
use crate::cloud::index::CloudIndex;
use crate::cloud::object_mask::ObjectMask;
use crate::cloud::preprocess::{
    crop_box, estimate_normals, estimate_normals_at, remove_given_plane, remove_plane_ransac,
    remove_statistical_outliers, remove_support_seen_from, remove_support_under, signed_distance,
    voxel_downsample,
};
use crate::cloud::PointCloud;
use crate::geometry::{add, mean, norm, normalize, scale, sub, P3};
use crate::patch::{Patch, PatchSpec};
use crate::scorer::PairScorer;
use crate::{CoreError, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::{BTreeMap, HashSet};
use std::sync::Arc;
use std::time::Instant;

/// Candidates whose poses are searched in parallel at a time: a few per core, so little is
/// wasted past the last grasp needed.
const POSE_BATCH: usize = 8;
/// Candidates a single view's second pose round tries at most: ~0.25 s at the ~1.3 ms a try
/// took on 2 cores (the PCL stereo mug). Set from the dev report: every grasp its 84 views got in
/// the second round came within 162 tries.
const MAX_SECOND_POSE_TRIES: usize = 200;

#[derive(Clone, Debug)]
pub struct Preprocess {
    /// Voxel edge for down-sampling (m).
    pub voxel: Option<f32>,
    /// Statistical outlier removal: `(k, std ratio)`.
    pub outliers: Option<(usize, f32)>,
    /// Neighbours for PCA normals (re-estimated unless the input carried normals).
    pub normal_k: usize,
    pub crop: Option<(P3, P3)>,
    /// Remove the dominant plane (table) with this RANSAC inlier distance (m).
    pub remove_plane: Option<f32>,
    /// The table, when the user knows it (`[a, b, c, d]` in the cloud's frame): used instead of
    /// RANSAC, its points (within `remove_plane`, else [`GIVEN_PLANE_BAND`]) and those beyond it
    /// removed.
    pub support_plane: Option<[f32; 4]>,
    /// The direction against gravity in the cloud's frame (an IMU, a calibrated mount), when
    /// known: the table is then searched among level planes with the scene on them only, and put
    /// under the scene when the camera sees no table top ([`remove_support_under`]).
    pub up: Option<P3>,
}

/// Band (m) removed around a given table plane when no `remove_plane` distance is set: 5 mm,
/// about 5σ of a near-range depth sensor's noise at 0.5 m.
pub const GIVEN_PLANE_BAND: f32 = 0.005;

impl Preprocess {
    /// [`Preprocess::geometry`], then normals at every point where the input had none.
    pub fn apply(&self, cloud: PointCloud, seed: u64) -> PointCloud {
        let had_normals = cloud.normals.is_some();
        let mut c = self.geometry(cloud, seed);
        if !had_normals && !c.points.is_empty() {
            estimate_normals(&mut c, self.normal_k);
        }
        c
    }

    /// Crop, down-sample, remove outliers and the table.
    pub fn geometry(&self, cloud: PointCloud, seed: u64) -> PointCloud {
        let c = self.geometry_keeping_plane(cloud);
        self.remove_table(c, seed, None).0
    }

    /// The cloud without its table and the table plane (normal toward the viewpoint, along `up`
    /// when that is known): the given plane when there is one (one with a zero normal, which
    /// `DetectOptions` refuses, removes nothing), else the level one under a known `up`, else
    /// RANSAC's when `remove_plane` is set (on a single view seen from `viewpoint`, the one with
    /// the scene in front of it, [`remove_support_seen_from`]).
    pub fn remove_table(
        &self,
        c: PointCloud,
        seed: u64,
        viewpoint: Option<P3>,
    ) -> (PointCloud, Option<[f32; 4]>) {
        let Some(band) = self.table_band() else {
            return (c, None);
        };
        match (self.support_plane, self.up) {
            (Some(p), _) => match remove_given_plane(&c, p, band) {
                Some((c, p)) => (c, Some(p)),
                None => (c, None),
            },
            (None, Some(up)) => remove_support_under(&c, band, 500, seed, up),
            (None, None) => match viewpoint {
                Some(v) => remove_support_seen_from(&c, band, 500, seed, v),
                None => remove_plane_ransac(&c, band, 500, seed),
            },
        }
    }

    /// The band (m) removed around the table, when one is removed: `remove_plane`, else
    /// [`GIVEN_PLANE_BAND`] when the table or the up direction is given.
    pub fn table_band(&self) -> Option<f32> {
        self.remove_plane
            .or((self.support_plane.is_some() || self.up.is_some()).then_some(GIVEN_PLANE_BAND))
    }

    /// Crop, down-sample and remove outliers (the single-view path removes the table itself,
    /// after it has taken the free space the table shows).
    pub fn geometry_keeping_plane(&self, cloud: PointCloud) -> PointCloud {
        let mut c = cloud;
        if let Some((lo, hi)) = self.crop {
            c = crop_box(&c, lo, hi);
        }
        if let Some(v) = self.voxel {
            c = voxel_downsample(&c, v);
        }
        if let Some((k, r)) = self.outliers {
            c = remove_statistical_outliers(&c, k, r);
        }
        c
    }
}

impl Default for Preprocess {
    fn default() -> Self {
        Self {
            voxel: Some(0.001),
            outliers: Some((16, 2.5)),
            normal_k: 30,
            crop: None,
            remove_plane: None,
            support_plane: None,
            up: None,
        }
    }
}

#[derive(Clone, Debug)]
pub struct DetectConfig {
    pub preprocess: Preprocess,
    pub samples: usize,
    pub sampling: Sampling,
    pub seed: u64,
    pub extract: ExtractMode,
    pub threshold: f32,
    /// NMS overlap factor β and, for [`ExtractMode::Nearest`] patches, the neighbour count whose
    /// distance is a patch's radius.
    pub beta: f32,
    pub radius_k: usize,
    pub top_k: usize,
    /// How candidate pairs are formed: among the samples, along each contact's closing line, or
    /// both.
    pub pairing: Pairing,
    /// For the pairs among the samples ([`Pairing::AllSamples`], [`Pairing::Both`]): score every
    /// ordered pair (the thesis protocol) instead of only those the gripper spans. (Closing-line
    /// pairs are always within the gripper's range.)
    pub all_pairs: bool,
    pub approach_steps: usize,
    /// The order of the graspable candidates through NMS and the pose search.
    pub ranking: Ranking,
    /// One view (completion of the hidden side) or several ([`views`]).
    pub views: Views,
    /// On the single-view path: hypothesise the hidden side (else observed surface only).
    pub completion: bool,
    /// The depth image's object mask (single views only): contacts on its objects only.
    pub mask: Option<Arc<ObjectMask>>,
}

impl Default for DetectConfig {
    fn default() -> Self {
        Self {
            preprocess: Preprocess::default(),
            samples: 200,
            sampling: Sampling::Farthest,
            seed: 0,
            extract: ExtractMode::Extent,
            threshold: 0.5,
            beta: 0.5,
            radius_k: 1024,
            top_k: 10,
            pairing: Pairing::default(),
            all_pairs: false,
            approach_steps: 24,
            ranking: Ranking::default(),
            views: Views::Auto,
            completion: true,
            mask: None,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Grasp {
    /// Grasp probability from the scorer: higher is better.
    pub score: f32,
    pub position: P3,
    pub rotation: [[f32; 3]; 3],
    pub quaternion: [f32; 4],
    /// Jaw opening: the cloud's extent under the pads along the closing axis (see
    /// [`super::pose::place_fingers`]); at least the distance between the contacts.
    pub width: f32,
    pub approach: P3,
    /// The pair the scorer judged (patch centres). When other surface under the pads bulges
    /// past them, the jaws first meet it instead (the opening then exceeds their distance).
    pub contacts: [P3; 2],
    pub contact_normals: [P3; 2],
    /// Per contact: measured (`true`) or on the hypothesised hidden surface (`false`, single
    /// views only).
    pub contacts_observed: [bool; 2],
    /// The object (cluster) grasped, on the single-view path.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cluster: Option<usize>,
    /// Share of the gripper's volume at the pose that the sensor did not see (single views): the
    /// risk of unseen geometry; that part was checked against the hypothesised surface only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gripper_unobserved_fraction: Option<f32>,
}

impl Grasp {
    pub fn new(score: f32, p: GraspPose, contacts: [P3; 2], contact_normals: [P3; 2]) -> Self {
        Self {
            score,
            position: p.position,
            rotation: p.rotation,
            quaternion: p.quaternion,
            width: p.width,
            approach: p.approach,
            contacts,
            contact_normals,
            contacts_observed: [true; 2],
            cluster: None,
            gripper_unobserved_fraction: None,
        }
    }
}

/// The approach to try first at grasp centre `mid`: along the ray from the nearest viewpoint;
/// without one, towards the object's centroid when the cloud came with (outward) normals, else
/// along +z (the camera convention: z forward).
pub fn preferred_approach(cloud: &PointCloud, mid: P3, centroid: P3, had_normals: bool) -> P3 {
    match cloud
        .viewpoints
        .iter()
        .min_by(|a, b| norm(sub(mid, **a)).total_cmp(&norm(sub(mid, **b))))
    {
        Some(v) => normalize(sub(mid, *v)),
        None if had_normals => normalize(sub(centroid, mid)),
        None => [0.0, 0.0, 1.0],
    }
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct DetectStats {
    /// `multi` (two-sided) or `single` (one view: hidden side hypothesised).
    pub views: &'static str,
    pub points_in: usize,
    pub points_used: usize,
    pub samples: usize,
    /// Patches cut: at the sampled contacts, plus at their closing-line partners.
    pub patches: usize,
    /// Closing-line partner patches (0 with [`Pairing::AllSamples`]).
    pub partners: usize,
    /// Candidate pairs: all ordered pairs of sampled patches, plus the closing-line pairs.
    pub pairs_total: usize,
    pub pairs_scored: usize,
    pub pairs_graspable: usize,
    pub after_nms: usize,
    /// NMS survivors the pose search was run on (it stops once `top_k` grasps are found):
    /// `poses_tried − collision_free` were lost to collision or to the maximum opening.
    pub poses_tried: usize,
    pub collision_free: usize,
    /// Single views: objects found, hypothesised points added.
    pub clusters: usize,
    pub hypothesised_points: usize,
    pub timings_ms: BTreeMap<String, f64>,
}

pub struct Detection {
    pub grasps: Vec<Grasp>,
    pub stats: DetectStats,
    /// The cloud after preprocessing (with normals), in the input frame.
    pub cloud: PointCloud,
    /// Every graspable candidate after NMS, before pose search (for evaluation).
    pub kept: Vec<Candidate>,
    pub centres: Vec<P3>,
    pub patches: Vec<Patch>,
    /// Per point of `cloud`: hypothesised, not measured (all false on the two-sided path).
    pub hypothesised: Vec<bool>,
    /// What the single-view path did.
    pub single_view: Option<SingleViewSummary>,
}

struct Clock(BTreeMap<String, f64>, Instant);
impl Clock {
    fn lap(&mut self, stage: &str) {
        self.0
            .insert(stage.to_string(), self.1.elapsed().as_secs_f64() * 1e3);
        self.1 = Instant::now();
    }
}

/// Runs the whole pipeline.
pub fn detect(
    cloud: PointCloud,
    spec: &PatchSpec,
    gripper: &Gripper,
    scorer: &dyn PairScorer,
    cfg: &DetectConfig,
) -> Result<Detection> {
    if cloud.points.is_empty() {
        return Err(CoreError::Input("the point cloud is empty".into()));
    }
    if let Some(i) = cloud
        .points
        .iter()
        .position(|p| p.iter().any(|v| !v.is_finite()))
    {
        return Err(CoreError::Input(format!(
            "point {i} has a non-finite coordinate"
        )));
    }
    let mut clock = Clock(BTreeMap::new(), Instant::now());
    let mut stats = DetectStats {
        points_in: cloud.points.len(),
        ..Default::default()
    };
    let had_normals = cloud.normals.is_some();
    let mode = cfg.views.resolve(&cloud)?;
    let (c, single) = match mode {
        Mode::Multi if cfg.mask.is_some() => {
            return Err(CoreError::Config(
                "an object mask belongs to one depth image: it needs the single-view path \
                 (--views auto or single)"
                    .into(),
            ))
        }
        Mode::Multi => {
            stats.views = "multi";
            let c = cfg.preprocess.geometry(cloud, cfg.seed);
            clock.lap("preprocess");
            (c, None)
        }
        Mode::Single { viewpoint, assumed } => {
            stats.views = "single";
            let c = cfg.preprocess.geometry_keeping_plane(cloud);
            clock.lap("preprocess");
            let (c, sv) = views::prepare(
                c,
                viewpoint,
                assumed,
                &cfg.preprocess,
                cfg.completion,
                cfg.seed,
                cfg.mask.as_deref(),
            )?;
            stats.clusters = sv.summary.clusters.len();
            stats.hypothesised_points = sv.hypothesised.iter().filter(|&&h| h).count();
            clock.lap("single_view");
            (c, Some(sv))
        }
    };
    if c.points.len() < 50 {
        return Err(CoreError::Input(format!(
            "only {} points are left after preprocessing; a patch needs a few hundred",
            c.points.len()
        )));
    }
    stats.points_used = c.points.len();

    let index = CloudIndex::new(&c.points);
    let picks = match single.as_ref().and_then(|sv| sv.contact_points()) {
        Some(keep) => {
            let points: Vec<P3> = keep.iter().map(|&i| c.points[i]).collect();
            sample_centres(&points, cfg.samples, cfg.sampling, cfg.seed)
                .into_iter()
                .map(|k| keep[k])
                .collect()
        }
        None => sample_centres(&c.points, cfg.samples, cfg.sampling, cfg.seed),
    };
    stats.samples = picks.len();
    clock.lap("sampling");
    // Outward normals are needed only at the contacts: estimated there unless the input had them.
    let outward: Vec<P3> = match &c.normals {
        Some(n) => picks.iter().map(|&i| n[i]).collect(),
        None => estimate_normals_at(&c, &index, cfg.preprocess.normal_k, &picks),
    };
    clock.lap("normals");
    let extractor = PatchExtractor::new(*spec, cfg.extract);
    let cut: Vec<(usize, Patch)> = picks
        .par_iter()
        .zip(&outward)
        .filter_map(|(&i, &n)| extractor.extract_oriented(&c, &index, i, n).map(|p| (i, p)))
        .collect();
    let (mut idx, mut patches): (Vec<usize>, Vec<Patch>) = cut.into_iter().unzip();
    if patches.len() < 2 {
        return Err(CoreError::Input(format!(
            "only {} of {} sampled contacts have enough surface around them for a {:.0} mm patch",
            patches.len(),
            picks.len(),
            spec.side * 1e3
        )));
    }
    let n = patches.len();
    let mut centres: Vec<P3> = patches.iter().map(|p| p.centre(spec)).collect();
    clock.lap("patches");
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    if matches!(cfg.pairing, Pairing::AllSamples | Pairing::Both) {
        // Ordered pairs among the sampled contacts that the gripper spans (the thesis), with a
        // patch of slack for estimation error.
        let slack = spec.side / 4.0;
        stats.pairs_total += n * (n - 1);
        pairs = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let d = norm(sub(centres[j], centres[i]));
                cfg.all_pairs
                    || (d >= gripper.min_opening_m - slack && d <= gripper.max_opening_m + slack)
            })
            .collect();
    }
    if matches!(cfg.pairing, Pairing::ClosingLine | Pairing::Both) {
        // Each contact's closing line starts at its patch centre along the patch plane's inward
        // normal: the pad-sized plane is the face a jaw would press on.
        let contacts: Vec<(P3, P3)> = centres
            .iter()
            .zip(&patches)
            .map(|(&c, p)| (c, p.plane_normal()))
            .collect();
        let found = closing_line_partners(
            &c,
            &index,
            &contacts,
            &extractor,
            gripper,
            cfg.preprocess.normal_k,
        );
        stats.partners = found.patches.len();
        centres.extend(found.patches.iter().map(|p| p.centre(spec)));
        idx.extend(&found.points);
        patches.extend(found.patches);
        stats.pairs_total += found.pairs.len();
        pairs.extend(found.pairs.iter().map(|&(k, m)| (k, n + m)));
    }
    stats.patches = patches.len();
    // Single views: each patch's cluster and whether it lies on the hypothesised surface (the
    // majority of the 5 cloud points nearest its centre); pairs stay within one object.
    let origin: Vec<(u32, bool)> = match &single {
        Some(sv) => centres
            .iter()
            .map(|p| patch_origin(&index, sv, *p))
            .collect(),
        None => vec![(0, false); centres.len()],
    };
    if let Some(sv) = &single {
        // On a support plane, pairs with a patch centre lower than the gripper can reach are
        // dropped before scoring too: no pose could take them.
        let floor = lowest_reachable_contact(gripper);
        let reachable = |p: &P3| {
            sv.summary
                .support_plane
                .is_none_or(|s| signed_distance(s, *p) >= floor)
        };
        pairs.retain(|&(i, j)| {
            origin[i].0 == origin[j].0 && reachable(&centres[i]) && reachable(&centres[j])
        });
    }
    let radii = patch_radii(cfg.extract, spec, &index, &c.points, &idx, cfg.radius_k);
    // Each patch's plane normal (a PCA of its grid) once: ranking and the grasps use it per pair.
    let plane_normals: Vec<P3> = patches.par_iter().map(|p| p.plane_normal()).collect();
    clock.lap("pairing");

    stats.pairs_scored = pairs.len();
    let scores = if pairs.is_empty() {
        Vec::new()
    } else {
        // Only the patches in some pair go to the scorer, which may prepare every patch it gets
        // (with closing-line pairing, contacts without a partner are in no pair).
        let mut slot = vec![usize::MAX; patches.len()];
        let mut used: Vec<Patch> = Vec::new();
        let local: Vec<(usize, usize)> = pairs
            .iter()
            .map(|&(i, j)| {
                let mut at = |k: usize| {
                    if slot[k] == usize::MAX {
                        slot[k] = used.len();
                        used.push(patches[k].clone());
                    }
                    slot[k]
                };
                (at(i), at(j))
            })
            .collect();
        scorer.score_candidates(&used, &local)?
    };
    clock.lap("scoring");

    let graspable: Vec<Candidate> = pairs
        .iter()
        .zip(&scores)
        .filter(|(_, &s)| s > cfg.threshold)
        .map(|(&(i, j), &score)| Candidate {
            i,
            j,
            score,
            rank: rank(
                cfg.ranking,
                score,
                [
                    (centres[i], plane_normals[i]),
                    (centres[j], plane_normals[j]),
                ],
            ),
        })
        .collect();
    stats.pairs_graspable = graspable.len();
    let mut kept = suppress(&graspable, &centres, &radii, cfg.beta);
    stats.after_nms = kept.len();
    clock.lap("nms");

    let centroid = mean(c.points.iter().copied());
    let occlusion = Occlusion::new(&c, cloud_spacing(&c.points, &index, cfg.preprocess.voxel));
    let normal_of = |k: usize| plane_normals[k];
    // The pose of one candidate, or `None` when no approach is collision-free.
    let pose_of = |cand: &Candidate| -> Option<Grasp> {
        // A hypothesised contact gets the spare opening (`place_fingers`); off single views
        // nothing is hypothesised.
        let wide = [origin[cand.i].1, origin[cand.j].1];
        let (c1, c2) = (centres[cand.i], centres[cand.j]);
        let preferred = preferred_approach(&c, scale(add(c1, c2), 0.5), centroid, had_normals);
        let obstacles = single.as_ref().map(|sv| Obstacles {
            points: &c.points,
            index: &index,
            hypothesised: &sv.hypothesised,
            support: sv.summary.support_plane,
            image: &sv.image,
            tol: sv.tol,
        });
        let accept = |p: &GraspPose| {
            obstacles.as_ref().is_none_or(|o| o.accept(p, gripper))
                && occlusion.as_ref().is_none_or(|o| o.admits(gripper, p))
        };
        let p = grasp_pose_with(
            &c.points,
            &index,
            c1,
            c2,
            preferred,
            gripper,
            cfg.approach_steps,
            wide,
            &accept,
        )?;
        if p.width < gripper.min_opening_m || p.width > gripper.max_opening_m {
            return None;
        }
        let risk = single
            .as_ref()
            .map(|sv| unobserved_fraction(&p, gripper, &sv.image, sv.tol));
        // The grasp's score is the key it was ranked by (with the friction-margin ranking, the
        // network's probability times the chance that friction holds), so "best first" and
        // "by score" stay the same order for every consumer.
        let mut g = Grasp::new(
            cand.rank,
            p,
            [c1, c2],
            [normal_of(cand.i), normal_of(cand.j)],
        );
        if single.is_some() {
            g.contacts_observed = [!origin[cand.i].1, !origin[cand.j].1];
            g.cluster = Some(origin[cand.i].0 as usize);
            g.gripper_unobserved_fraction = risk;
        }
        Some(g)
    };
    // Candidates are tried best first until `top_k` have a pose: a batch at a time in parallel,
    // taken in order, so the grasps (and `poses_tried`) are those of a one-by-one search.
    let mut grasps = Vec::new();
    let mut posed = Vec::new();
    for batch in kept.chunks(POSE_BATCH) {
        let found: Vec<Option<Grasp>> = batch.par_iter().map(pose_of).collect();
        for (cand, g) in batch.iter().zip(found) {
            if grasps.len() >= cfg.top_k {
                break;
            }
            stats.poses_tried += 1;
            if let Some(g) = g {
                posed.push(*cand);
                grasps.push(g);
            }
        }
        if grasps.len() >= cfg.top_k {
            break;
        }
    }
    if single.is_some() && grasps.len() < cfg.top_k {
        // Single views, every NMS survivor tried and too few posed: the candidates that only
        // survivors without a pose suppressed get their turn, NMS now among the posed ones
        // (`suppress_among_posed`; a thin tool's survivors mostly meet the table).
        let survivors: HashSet<(usize, usize)> = kept.iter().map(|k| (k.i, k.j)).collect();
        let rest: Vec<Candidate> = graspable
            .iter()
            .filter(|k| !survivors.contains(&(k.i, k.j)))
            .copied()
            .collect();
        let (tried, more) = suppress_among_posed(
            &rest,
            (&centres, &radii, cfg.beta),
            &posed,
            (cfg.top_k - grasps.len(), MAX_SECOND_POSE_TRIES, POSE_BATCH),
            pose_of,
        );
        stats.poses_tried += tried.len();
        kept.extend(tried);
        grasps.extend(more);
        // Best first across both rounds (a grasp's score is its ranking key).
        grasps.sort_by(|a, b| b.score.total_cmp(&a.score));
    }
    stats.collision_free = grasps.len();
    clock.lap("poses");
    stats.timings_ms = clock.0;
    let total: f64 = stats.timings_ms.values().sum();
    stats.timings_ms.insert("total".into(), total);
    let (hypothesised, single_view) = match single {
        Some(sv) => (sv.hypothesised, Some(sv.summary)),
        None => (vec![false; c.points.len()], None),
    };
    Ok(Detection {
        grasps,
        stats,
        cloud: c,
        kept,
        centres,
        patches,
        hypothesised,
        single_view,
    })
}

/// The cluster of the cloud point nearest `p` and whether most of the 5 nearest are
/// hypothesised.
fn patch_origin(index: &CloudIndex, sv: &SingleView, p: P3) -> (u32, bool) {
    let near = index.nearest(&p, 5);
    let hyp = near.iter().filter(|&&i| sv.hypothesised[i]).count();
    let cluster = near.first().map_or(0, |&i| sv.cluster[i]);
    (cluster, 2 * hyp > near.len())
}
