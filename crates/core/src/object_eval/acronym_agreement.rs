//! Does the scorer agree with physics simulation? ACRONYM's FleX success labels for the mug:
//! each gripper pose → the contacts its jaws make on the mesh ([`acronym_grasp_to_contacts_indexed`])
//! → the two patches cut at the nearest points of a dense mesh sampling (Extent mode, the sampling's
//! outward normals) → the pair scored. Ranking quality (ROC AUC over the mapped grasps) and
//! accuracy at the threshold (over all grasps; a grasp that maps to no contacts or patches is
//! predicted negative) are reported with the counts of unmapped grasps.
use super::auc::rank_auc;
use crate::cloud::index::CloudIndex;
use crate::cloud::io::sample_mesh;
use crate::datasets::acronym::{acronym_grasp_to_contacts_indexed, PANDA_MAX_OPENING};
use crate::detect::extract::{ExtractMode, PatchExtractor};
use crate::geometry::{norm, sub};
use crate::mechanics::{antipodal_angle_deg, MeshIndex};
use crate::mesh::TriMesh;
use crate::patch::{Patch, PatchSpec};
use crate::scorer::PairScorer;
use crate::{CoreError, Result};
use rayon::prelude::*;
use serde::Serialize;

/// The patch pairs of a set of labelled grasps, ready for any scorer.
pub struct AcronymPatches {
    pub patches: Vec<Patch>,
    /// Pairs of indices into `patches`, one per mapped grasp.
    pub pairs: Vec<(usize, usize)>,
    /// Per grasp: its index in `pairs`, or `None` when it maps to no patch pair.
    pub pair_of: Vec<Option<usize>>,
    pub labels: Vec<bool>,
    /// Per grasp: the friction-cone angle of its mesh contacts (degrees), when it has contacts.
    pub angles: Vec<Option<f32>>,
    /// Per grasp: the distance between its mesh contacts (m), when it has contacts.
    pub openings: Vec<Option<f32>>,
    /// Grasps whose closing line misses the mesh.
    pub no_contacts: usize,
    /// Grasps with contacts where a patch could not be cut.
    pub no_patch: usize,
}

/// Maps every grasp of `transforms` (ACRONYM gripper → mesh poses) to a patch pair on `mesh`.
pub fn acronym_patches(
    mesh: &TriMesh,
    transforms: &[[[f32; 4]; 4]],
    labels: &[bool],
    spec: &PatchSpec,
    cloud_samples: usize,
    seed: u64,
) -> Result<AcronymPatches> {
    if transforms.len() != labels.len() {
        return Err(CoreError::Input(format!(
            "{} grasps for {} labels",
            transforms.len(),
            labels.len()
        )));
    }
    let index = MeshIndex::new(mesh)?;
    let cloud = sample_mesh(mesh, cloud_samples, seed)?;
    let kd = CloudIndex::new(&cloud.points);
    let extractor = PatchExtractor::new(*spec, ExtractMode::Extent);
    let cut = |p| -> Option<Patch> {
        let i = *kd.nearest(&p, 1).first()?;
        extractor.extract(&cloud, &kd, i)
    };
    type Mapped = (Option<(f32, f32)>, Option<(Patch, Patch)>);
    let per_grasp: Vec<Mapped> = transforms
        .par_iter()
        .map(|t| -> Result<_> {
            let Some((p1, n1, p2, n2)) =
                acronym_grasp_to_contacts_indexed(&index, *t, PANDA_MAX_OPENING)?
            else {
                return Ok((None, None));
            };
            let angle = antipodal_angle_deg(p1, n1, p2, n2);
            Ok((Some((angle, norm(sub(p2, p1)))), cut(p1).zip(cut(p2))))
        })
        .collect::<Result<_>>()?;
    let mut out = AcronymPatches {
        patches: Vec::new(),
        pairs: Vec::new(),
        pair_of: Vec::new(),
        labels: labels.to_vec(),
        angles: Vec::new(),
        openings: Vec::new(),
        no_contacts: 0,
        no_patch: 0,
    };
    for (contact, pair) in per_grasp {
        out.angles.push(contact.map(|c| c.0));
        out.openings.push(contact.map(|c| c.1));
        match (contact, pair) {
            (None, _) => {
                out.no_contacts += 1;
                out.pair_of.push(None);
            }
            (Some(_), None) => {
                out.no_patch += 1;
                out.pair_of.push(None);
            }
            (Some(_), Some((a, b))) => {
                let k = out.patches.len();
                out.patches.push(a);
                out.patches.push(b);
                out.pair_of.push(Some(out.pairs.len()));
                out.pairs.push((k, k + 1));
            }
        }
    }
    Ok(out)
}

impl AcronymPatches {
    /// Per-grasp scores of `scorer` (one batched call), `None` for unmapped grasps.
    pub fn score(&self, scorer: &dyn PairScorer) -> Result<Vec<Option<f32>>> {
        let s = if self.pairs.is_empty() {
            Vec::new()
        } else {
            scorer.score_candidates(&self.patches, &self.pairs)?
        };
        Ok(self.pair_of.iter().map(|k| k.map(|k| s[k])).collect())
    }

    /// Mapped grasps with label `label` whose contacts are closer than `width` (m).
    pub fn mapped_narrower_than(&self, width: f32, label: bool) -> usize {
        self.pair_of
            .iter()
            .zip(&self.openings)
            .zip(&self.labels)
            .filter(|((k, o), &l)| k.is_some() && l == label && o.is_some_and(|o| o < width))
            .count()
    }

    /// Per-grasp `cos` of the mesh contacts' friction-cone angle (the analytic physics check as a
    /// score; force-closed at μ iff ≥ cos(atan μ)), on the same mapped grasps as the scorers.
    pub fn force_closure_scores(&self) -> Vec<Option<f32>> {
        self.pair_of
            .iter()
            .zip(&self.angles)
            .map(|(k, a)| k.and(*a).map(|a| a.to_radians().cos()))
            .collect()
    }
}

/// Agreement of one predictor with the labels.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AcronymAgreement {
    pub predictor: String,
    pub grasps: usize,
    pub successes: usize,
    pub mapped: usize,
    pub unmapped: usize,
    /// ROC AUC over the mapped grasps; `None` when they hold only one class.
    pub auc: Option<f64>,
    pub threshold: f32,
    /// Over all grasps, unmapped ones predicted negative.
    pub accuracy: f64,
    /// Over the mapped grasps only.
    pub accuracy_mapped: Option<f64>,
    pub true_positives: usize,
    pub false_positives: usize,
    pub true_negatives: usize,
    pub false_negatives: usize,
}

/// Compares per-grasp `scores` (`None` = unmapped) with `labels` at `threshold` (score > threshold
/// predicts success).
pub fn agreement(
    predictor: &str,
    scores: &[Option<f32>],
    labels: &[bool],
    threshold: f32,
) -> Result<AcronymAgreement> {
    if scores.len() != labels.len() {
        return Err(CoreError::Input(format!(
            "{} scores for {} labels",
            scores.len(),
            labels.len()
        )));
    }
    let (mut tp, mut fp, mut tn, mut fn_) = (0, 0, 0, 0);
    let (mut ms, mut ml) = (Vec::new(), Vec::new());
    let mut mapped_correct = 0usize;
    for (s, &l) in scores.iter().zip(labels) {
        let predicted = s.is_some_and(|s| s > threshold);
        match (predicted, l) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, false) => tn += 1,
            (false, true) => fn_ += 1,
        }
        if let Some(s) = s {
            ms.push(*s);
            ml.push(l);
            mapped_correct += (predicted == l) as usize;
        }
    }
    let n = labels.len();
    Ok(AcronymAgreement {
        predictor: predictor.to_string(),
        grasps: n,
        successes: labels.iter().filter(|&&l| l).count(),
        mapped: ms.len(),
        unmapped: n - ms.len(),
        auc: rank_auc(&ms, &ml)?,
        threshold,
        accuracy: (tp + tn) as f64 / n.max(1) as f64,
        accuracy_mapped: (!ms.is_empty()).then(|| mapped_correct as f64 / ms.len() as f64),
        true_positives: tp,
        false_positives: fp,
        true_negatives: tn,
        false_negatives: fn_,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unmapped_grasps_are_predicted_negative() {
        let scores = [Some(0.9), Some(0.2), None, Some(0.7), None];
        let labels = [true, false, true, false, false];
        let a = agreement("m", &scores, &labels, 0.5).unwrap();
        assert_eq!((a.mapped, a.unmapped, a.successes), (3, 2, 2));
        // Correct: 0.9/true, 0.2/false, None/false; wrong: None/true, 0.7/false.
        assert_eq!(
            (
                a.true_positives,
                a.false_positives,
                a.true_negatives,
                a.false_negatives
            ),
            (1, 1, 2, 1)
        );
        assert!((a.accuracy - 0.6).abs() < 1e-12);
        assert!((a.accuracy_mapped.unwrap() - 2.0 / 3.0).abs() < 1e-12);
        // Mapped: positive 0.9 beats both negatives (0.2, 0.7): AUC 1.
        assert_eq!(a.auc, Some(1.0));
        assert!(agreement("m", &scores, &labels[..2], 0.5).is_err());
    }

    #[test]
    fn box_grasp_maps_to_a_patch_pair() {
        let mesh = crate::mechanics::primitives::box_mesh([0.0; 3], [0.025, 0.04, 0.04]);
        // Close along x through the box centre (ACRONYM grasp centre is 0.10 m along +z).
        let t = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, -0.10],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let beside = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.5],
            [0.0, 0.0, 1.0, -0.10],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let p = acronym_patches(
            &mesh,
            &[t, beside],
            &[true, false],
            &PatchSpec::default(),
            40_000,
            1,
        )
        .unwrap();
        assert_eq!(p.pairs.len(), 1);
        assert_eq!(p.no_contacts, 1);
        assert_eq!(p.pair_of, vec![Some(0), None]);
        let fc = p.force_closure_scores();
        assert!(fc[0].unwrap() > 0.999 && fc[1].is_none());
    }
}
