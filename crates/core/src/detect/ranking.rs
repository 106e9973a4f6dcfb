//! The order in which graspable candidates go through NMS and the pose search.
//!
//! The learned score is a calibrated probability that the pair holds at the training friction
//! (μ = 0.35 for the mechanics labels); far inside the friction cone and at its edge it reads the
//! same ≈ 1, so ordering by score alone puts pairs that hold only at μ ≥ 0.35 among those that hold
//! at any friction. The pad material and the object's surface are unknown at run time, so
//! [`Ranking::FrictionMargin`] weights the score by the probability that the friction suffices:
//! with `θ` the larger angle between the closing line and a contact's inward normal (measured on
//! the patches' planes), the pair slips unless `μ ≥ tan θ`; under a uniform prior for μ over
//! household pad/object pairs, [`MU_PRIOR`] (0.2 for smooth plastic on metal pads to 1.0 for rubber
//! pads), that probability is `(μ_hi − tan θ) / (μ_hi − μ_lo)`, clamped to [0, 1]: 1 up to 11°,
//! 0.63 at 26° (tan = 0.5). Each grasp reports the key it was ranked by as its score, so the
//! output's order and its scores agree.
use crate::geometry::{dot, normalize, sub, P3};

/// How candidates are ordered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ranking {
    /// By the scorer's probability (the thesis).
    Score,
    /// By the probability times the chance that an unknown friction coefficient holds the pair.
    #[default]
    FrictionMargin,
}

/// Range of the uniform friction prior (see the module notes).
pub const MU_PRIOR: (f32, f32) = (0.2, 1.0);

/// The probability, under [`MU_PRIOR`], that friction holds contacts `c1`, `c2` with outward
/// normals `n1`, `n2` closed along the line between them.
pub fn friction_suffices(c1: P3, n1: P3, c2: P3, n2: P3) -> f32 {
    let u = normalize(sub(c2, c1));
    // cos of each contact's angle between its inward normal and the squeeze it receives.
    let cos = (-dot(normalize(n1), u)).min(dot(normalize(n2), u));
    if cos <= 0.0 {
        return 0.0;
    }
    let tan = (1.0 - cos * cos).max(0.0).sqrt() / cos;
    let (lo, hi) = MU_PRIOR;
    ((hi - tan) / (hi - lo)).clamp(0.0, 1.0)
}

/// The NMS key of a candidate with `score` under `ranking`.
pub fn rank(ranking: Ranking, score: f32, contacts: [(P3, P3); 2]) -> f32 {
    match ranking {
        Ranking::Score => score,
        Ranking::FrictionMargin => {
            let [(c1, n1), (c2, n2)] = contacts;
            score * friction_suffices(c1, n1, c2, n2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligned_pairs_keep_their_score_oblique_ones_lose_by_the_friction_they_need() {
        let (c1, c2) = ([0.0, 0.0, 0.0], [0.05, 0.0, 0.0]);
        let tilt = |deg: f32| {
            let a = deg.to_radians();
            [a.cos(), a.sin(), 0.0]
        };
        // Antipodal, and within the prior's lowest μ (atan 0.2 = 11.3°): certain.
        assert_eq!(
            friction_suffices(c1, [-1.0, 0.0, 0.0], c2, [1.0, 0.0, 0.0]),
            1.0
        );
        assert_eq!(friction_suffices(c1, [-1.0, 0.0, 0.0], c2, tilt(10.0)), 1.0);
        // tan 26.57° = 0.5: (1 − 0.5) / 0.8.
        let p = friction_suffices(c1, [-1.0, 0.0, 0.0], c2, tilt(26.565));
        assert!((p - 0.625).abs() < 1e-3, "{p}");
        // Beyond atan 1.0 = 45°, or a contact facing away: no friction in the prior holds it.
        assert_eq!(friction_suffices(c1, [-1.0, 0.0, 0.0], c2, tilt(50.0)), 0.0);
        assert_eq!(
            friction_suffices(c1, [1.0, 0.0, 0.0], c2, [1.0, 0.0, 0.0]),
            0.0
        );
        let n = [(c1, [-1.0, 0.0, 0.0]), (c2, tilt(26.565))];
        assert_eq!(rank(Ranking::Score, 0.9, n), 0.9);
        assert!((rank(Ranking::FrictionMargin, 0.9, n) - 0.5625).abs() < 1e-3);
    }
}
