//! Why a detection came back empty, read off its [`DetectStats`], and what to try instead. The
//! pipeline narrows candidates stage by stage (patches → pairs → scores → NMS → collision-free
//! poses); the first stage that left nothing is the reason.
use super::pipeline::DetectStats;

/// The stage that left no candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmptyReason {
    /// No contact had enough surface around it for a patch.
    NoPatch,
    /// Closing-line pairing found no surface across any contact's closing line.
    NoPartner,
    /// All-samples pairing: no two contacts are within the gripper's opening.
    NoPairInOpening,
    /// Pairs were scored but none passed the threshold.
    BelowThreshold,
    /// Every NMS survivor the pose search tried collided (or needed more than the maximum opening).
    AllCollided,
}

impl EmptyReason {
    /// The reason a detection with these stats returned no grasp; `None` when it returned some.
    pub fn of(stats: &DetectStats) -> Option<EmptyReason> {
        if stats.collision_free > 0 {
            return None;
        }
        Some(if stats.patches == 0 {
            EmptyReason::NoPatch
        } else if stats.pairs_total == 0 && stats.partners == 0 {
            EmptyReason::NoPartner
        } else if stats.pairs_scored == 0 {
            EmptyReason::NoPairInOpening
        } else if stats.pairs_graspable == 0 || stats.after_nms == 0 {
            EmptyReason::BelowThreshold
        } else {
            EmptyReason::AllCollided
        })
    }

    /// What happened, with the numbers of `stats`.
    pub fn describe(self, stats: &DetectStats) -> String {
        match self {
            EmptyReason::NoPatch => format!(
                "no patch could be cut: none of the {} sampled contacts has enough surface around it",
                stats.samples
            ),
            EmptyReason::NoPartner => format!(
                "no partner on the closing line: none of the {} contacts has a surface facing it across the gripper's opening (a single view sees only one side of the object)",
                stats.patches
            ),
            EmptyReason::NoPairInOpening => format!(
                "no pair within the gripper's opening: none of the {} ordered pairs of contacts is as far apart as the gripper can span",
                stats.pairs_total
            ),
            EmptyReason::BelowThreshold => format!(
                "no pair passed the threshold: {} pairs scored, none graspable",
                stats.pairs_scored
            ),
            EmptyReason::AllCollided => format!(
                "all NMS survivors collided: {} of {} graspable pairs kept by NMS; each of the {} candidates tried (on a single view also those only pose-less survivors suppressed) collides with the cloud or the table, or needs more than the gripper's maximum opening",
                stats.after_nms, stats.pairs_graspable, stats.poses_tried
            ),
        }
    }

    /// What to try.
    pub fn hint(self) -> &'static str {
        match self {
            EmptyReason::NoPatch => {
                "check --units (a cloud in millimetres read as metres is 1000× too large), use a denser cloud, or lower --voxel-mm"
            }
            EmptyReason::NoPartner => {
                "single view: fuse a second, opposing view with --extrinsic, or try --pairing all-samples"
            }
            EmptyReason::NoPairInOpening => {
                "another --gripper (one whose opening fits the object), check --units, or more --samples"
            }
            EmptyReason::BelowThreshold => {
                "lower --threshold, or try --scorer analytic"
            }
            EmptyReason::AllCollided => {
                "another --gripper, more --top or --samples, or --crop / --remove-plane-mm to drop clutter the gripper hits"
            }
        }
    }
}

/// One line explaining an empty detection and what to try, or `None` when it found grasps.
pub fn explain_empty(stats: &DetectStats) -> Option<String> {
    EmptyReason::of(stats)
        .map(|r| format!("no grasp found: {}; try: {}", r.describe(stats), r.hint()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stats with these counts: patches, partners, pairs total, scored, graspable, after NMS,
    /// poses tried, collision-free.
    fn stats(
        [patches, partners, total, scored, graspable, nms, tried, free]: [usize; 8],
    ) -> DetectStats {
        DetectStats {
            points_in: 10_000,
            points_used: 8_000,
            samples: 200,
            patches,
            partners,
            pairs_total: total,
            pairs_scored: scored,
            pairs_graspable: graspable,
            after_nms: nms,
            poses_tried: tried,
            collision_free: free,
            ..Default::default()
        }
    }

    #[test]
    fn each_empty_stage_is_named_with_a_hint() {
        let cases = [
            (
                stats([0, 0, 0, 0, 0, 0, 0, 0]),
                EmptyReason::NoPatch,
                "--units",
            ),
            (
                stats([190, 0, 0, 0, 0, 0, 0, 0]),
                EmptyReason::NoPartner,
                "--extrinsic",
            ),
            (
                stats([190, 0, 35_910, 0, 0, 0, 0, 0]),
                EmptyReason::NoPairInOpening,
                "--gripper",
            ),
            (
                stats([260, 70, 90, 90, 0, 0, 0, 0]),
                EmptyReason::BelowThreshold,
                "--threshold",
            ),
            (
                stats([260, 70, 90, 90, 12, 4, 4, 0]),
                EmptyReason::AllCollided,
                "--gripper",
            ),
        ];
        for (s, want, flag) in cases {
            assert_eq!(EmptyReason::of(&s), Some(want), "{s:?}");
            let line = explain_empty(&s).unwrap();
            assert!(line.starts_with("no grasp found: "), "{line}");
            assert!(line.contains(flag), "{line} lacks {flag}");
        }
        let msg = explain_empty(&stats([190, 0, 0, 0, 0, 0, 0, 0])).unwrap();
        assert!(msg.contains("single view"), "{msg}");
        let msg = explain_empty(&stats([260, 70, 90, 90, 12, 4, 4, 0])).unwrap();
        assert!(msg.contains("4 of 12") && msg.contains("collided"), "{msg}");
    }

    #[test]
    fn a_detection_with_grasps_needs_no_explanation() {
        let s = stats([260, 70, 90, 90, 12, 4, 4, 3]);
        assert_eq!(EmptyReason::of(&s), None);
        assert_eq!(explain_empty(&s), None);
    }
}
