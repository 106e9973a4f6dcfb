//! Non-maximum suppression of candidate pairs, exactly as METHOD.md §5.
use super::extract::ExtractMode;
use crate::cloud::index::CloudIndex;
use crate::geometry::{norm, sub, P3};
use crate::patch::PatchSpec;
use rayon::prelude::*;

/// A scored ordered pair of contact indices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub i: usize,
    pub j: usize,
    /// Grasp probability (higher is better).
    pub score: f32,
    /// The key NMS orders by ([`super::ranking`]): the score, or the score weighted by the
    /// chance that friction holds the pair.
    pub rank: f32,
}

/// Keeps the best candidates (by `rank`); a later `(i, j)` is suppressed by a kept `(p, q)` when
/// it is the same pair in either order, or when both contacts overlap in either pairing, overlap
/// meaning `‖ci − cp‖ < β (ri + rp)`. Candidates sharing only one contact survive. Returns the kept
/// candidates, best first (ties broken by input order).
pub fn suppress(cands: &[Candidate], centres: &[P3], radii: &[f32], beta: f32) -> Vec<Candidate> {
    let mut kept = Suppressor::new(centres, radii, beta);
    for &k in &best_first(cands) {
        if !kept.suppresses(&cands[k]) {
            kept.keep(cands[k]);
        }
    }
    kept.kept
}

/// NMS among grasps that can be executed: candidates go best first to `pose`; one that overlaps
/// (as in [`suppress`]) an accepted candidate — one of `accepted_before` or one `pose` accepted — is
/// skipped, one whose `pose` is `None` suppresses nothing. Stops at `limit` accepted or
/// `max_tries` offered. Returns the offered candidates, in order, and the accepted poses.
///
/// [`suppress`] then posing its survivors (the thesis) lets a candidate that cannot be executed
/// (every approach collides) suppress its executable neighbours: on a single view of a thin
/// tool most NMS survivors collide with the table or the observed surface, and their neighbours
/// were never tried. The poses are searched `batch` at a time in parallel; a candidate that an
/// earlier one of its batch turned out to suppress is dropped, so the result is that of a
/// one-by-one search.
pub fn suppress_among_posed<T: Send>(
    cands: &[Candidate],
    (centres, radii, beta): (&[P3], &[f32], f32),
    accepted_before: &[Candidate],
    (limit, max_tries, batch): (usize, usize, usize),
    pose: impl Fn(&Candidate) -> Option<T> + Sync,
) -> (Vec<Candidate>, Vec<T>) {
    let order = best_first(cands);
    let mut accepted = Suppressor::new(centres, radii, beta);
    for &c in accepted_before {
        accepted.keep(c);
    }
    let mut tried = Vec::new();
    let mut poses = Vec::new();
    let mut next = order.iter().map(|&k| cands[k]).peekable();
    while poses.len() < limit && tried.len() < max_tries && next.peek().is_some() {
        let room = (max_tries - tried.len()).min(batch);
        let mut offered = Vec::with_capacity(room);
        for c in next.by_ref() {
            if !accepted.suppresses(&c) {
                offered.push(c);
                if offered.len() == room {
                    break;
                }
            }
        }
        let found: Vec<Option<T>> = offered.par_iter().map(&pose).collect();
        for (c, p) in offered.into_iter().zip(found) {
            if poses.len() >= limit || accepted.suppresses(&c) {
                continue;
            }
            tried.push(c);
            if let Some(p) = p {
                accepted.keep(c);
                poses.push(p);
            }
        }
    }
    (tried, poses)
}

/// Candidate indices by `rank`, best first, ties in input order.
fn best_first(cands: &[Candidate]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..cands.len()).collect();
    order.sort_by(|&a, &b| cands[b].rank.total_cmp(&cands[a].rank).then(a.cmp(&b)));
    order
}

/// The kept candidates, listed by their contacts: a suppressor has a contact at or overlapping
/// the candidate's first one, so only the kept candidates at those patches need a look.
struct Suppressor<'a> {
    centres: &'a [P3],
    radii: &'a [f32],
    beta: f32,
    /// Per patch: the patches at or overlapping it (built on first use).
    near: Vec<Option<Vec<usize>>>,
    at_contact: Vec<Vec<usize>>,
    kept: Vec<Candidate>,
}

impl<'a> Suppressor<'a> {
    fn new(centres: &'a [P3], radii: &'a [f32], beta: f32) -> Self {
        let n = centres.len();
        Self {
            centres,
            radii,
            beta,
            near: vec![None; n],
            at_contact: vec![Vec::new(); n],
            kept: Vec::new(),
        }
    }

    fn overlap(&self, a: usize, b: usize) -> bool {
        norm(sub(self.centres[a], self.centres[b])) < self.beta * (self.radii[a] + self.radii[b])
    }

    fn suppresses(&mut self, c: &Candidate) -> bool {
        if self.near[c.i].is_none() {
            let near = (0..self.centres.len())
                .filter(|&b| b == c.i || self.overlap(c.i, b))
                .collect();
            self.near[c.i] = Some(near);
        }
        let near = self.near[c.i].as_ref().expect("built above");
        near.iter().any(|&q| {
            self.at_contact[q].iter().any(|&m| {
                let m = self.kept[m];
                let same = (c.i == m.i && c.j == m.j) || (c.i == m.j && c.j == m.i);
                same || (self.overlap(c.i, m.i) && self.overlap(c.j, m.j))
                    || (self.overlap(c.i, m.j) && self.overlap(c.j, m.i))
            })
        })
    }

    fn keep(&mut self, c: Candidate) {
        self.at_contact[c.i].push(self.kept.len());
        if c.j != c.i {
            self.at_contact[c.j].push(self.kept.len());
        }
        self.kept.push(c);
    }
}

/// The NMS radius of each patch cut at `points[idx[k]]` (METHOD §5: "the patch radius"). The
/// thesis' patch ([`ExtractMode::Nearest`]) is the `k` nearest points, so its radius is the
/// distance to the last of them. An [`ExtractMode::Extent`] patch is a fixed square whatever the
/// density: its radius is that of the disc of equal area, side/√π. The k-NN distance would follow
/// the density instead: on a sparse rendered cloud of a thin tool the 1 024th neighbour lies across
/// the object, and NMS kept one or two grasps of fifty graspable.
pub fn patch_radii(
    mode: ExtractMode,
    spec: &PatchSpec,
    index: &CloudIndex,
    points: &[P3],
    idx: &[usize],
    k: usize,
) -> Vec<f32> {
    match mode {
        ExtractMode::Extent => vec![spec.side / std::f32::consts::PI.sqrt(); idx.len()],
        ExtractMode::Nearest => idx
            .iter()
            .map(|&i| index.kth_distance(&points[i], k))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Contacts 0–1 at one end, 2–3 at the other, 4 far away; radius 10 mm each (β = 0.5 → overlap
    /// below 10 mm).
    fn scene() -> (Vec<P3>, Vec<f32>) {
        let c = vec![
            [0.0, 0.0, 0.0],
            [0.005, 0.0, 0.0],
            [0.05, 0.0, 0.0],
            [0.055, 0.0, 0.0],
            [0.0, 0.2, 0.0],
        ];
        (c, vec![0.01; 5])
    }
    /// `n` contacts `step` apart on a line (radius 11.3 mm each), every ordered pair with a
    /// pseudo-random score in steps of 1/`levels`.
    fn contacts_on_a_line(
        n: usize,
        step: f32,
        levels: usize,
    ) -> (Vec<P3>, Vec<f32>, Vec<Candidate>) {
        let centres = (0..n).map(|k| [k as f32 * step, 0.0, 0.0]).collect();
        let mut cands = Vec::new();
        for i in 0..n {
            for j in (0..n).filter(|&j| j != i) {
                let score = ((i * 7919 + j * 104_729) % levels) as f32 / levels as f32;
                cands.push(cand(i, j, score));
            }
        }
        (centres, vec![0.0113; n], cands)
    }

    fn cand(i: usize, j: usize, score: f32) -> Candidate {
        Candidate {
            i,
            j,
            score,
            rank: score,
        }
    }

    #[test]
    fn the_same_pair_is_suppressed() {
        let (c, r) = scene();
        let kept = suppress(&[cand(0, 2, 0.9), cand(0, 2, 0.8)], &c, &r, 0.5);
        assert_eq!(kept, vec![cand(0, 2, 0.9)]);
    }

    #[test]
    fn the_reversed_pair_is_suppressed() {
        let (c, r) = scene();
        let kept = suppress(&[cand(2, 0, 0.7), cand(0, 2, 0.9)], &c, &r, 0.5);
        assert_eq!(kept, vec![cand(0, 2, 0.9)]);
    }

    #[test]
    fn both_contacts_overlapping_suppress() {
        let (c, r) = scene();
        let kept = suppress(&[cand(0, 2, 0.9), cand(1, 3, 0.8)], &c, &r, 0.5);
        assert_eq!(kept, vec![cand(0, 2, 0.9)]);
    }

    #[test]
    fn both_contacts_overlapping_in_swapped_pairing_suppress() {
        let (c, r) = scene();
        let kept = suppress(&[cand(0, 2, 0.9), cand(3, 1, 0.8)], &c, &r, 0.5);
        assert_eq!(kept, vec![cand(0, 2, 0.9)]);
    }

    #[test]
    fn sharing_one_contact_survives() {
        let (c, r) = scene();
        let kept = suppress(
            &[cand(0, 2, 0.9), cand(0, 4, 0.8), cand(1, 4, 0.7)],
            &c,
            &r,
            0.5,
        );
        // (0,4) shares contact 0 with (0,2) but its other end is far: kept. (1,4) overlaps (0,4) at
        // both ends (1≈0, 4=4): suppressed.
        assert_eq!(kept, vec![cand(0, 2, 0.9), cand(0, 4, 0.8)]);
    }

    #[test]
    fn overlap_needs_beta_times_the_radii() {
        let (c, _) = scene();
        // With 2 mm radii, 5 mm apart is no overlap (β(ri + rj) = 2 mm).
        let kept = suppress(&[cand(0, 2, 0.9), cand(1, 3, 0.8)], &c, &[0.002; 5], 0.5);
        assert_eq!(kept.len(), 2);
    }

    #[test]
    fn best_first_regardless_of_input_order() {
        let (c, r) = scene();
        let kept = suppress(&[cand(1, 3, 0.5), cand(0, 2, 0.9)], &c, &r, 0.5);
        assert_eq!(kept, vec![cand(0, 2, 0.9)]);
    }

    #[test]
    fn extent_patches_have_one_radius_whatever_the_density() {
        let spec = PatchSpec::default();
        // A 10 cm square sheet at 1 mm and at 4 mm spacing.
        let sheet = |step: f32| -> Vec<P3> {
            let n = (0.1 / step) as usize;
            (0..n * n)
                .map(|k| [(k % n) as f32 * step, (k / n) as f32 * step, 0.0])
                .collect()
        };
        for step in [0.001, 0.004] {
            let pts = sheet(step);
            let index = CloudIndex::new(&pts);
            let idx = [pts.len() / 2 + (0.05 / step) as usize];
            let r = patch_radii(ExtractMode::Extent, &spec, &index, &pts, &idx, 1024);
            assert!((r[0] - spec.side / std::f32::consts::PI.sqrt()).abs() < 1e-7);
            // The thesis' radius grows with the spacing: ~18 mm at 1 mm, past 70 mm at 4 mm.
            let t = patch_radii(ExtractMode::Nearest, &spec, &index, &pts, &idx, 1024);
            assert!(t[0] > 0.017 && t[0] > 15.0 * step, "{step}: {}", t[0]);
        }
    }

    #[test]
    fn the_contact_lists_give_the_same_survivors_as_comparing_with_every_kept_one() {
        // 60 contacts on a 10 cm line, every ordered pair with a pseudo-random score.
        let (centres, radii, cands) = contacts_on_a_line(60, 0.0017, 1000);
        let kept = suppress(&cands, &centres, &radii, 0.5);
        // The plain definition: each candidate against every kept one.
        let mut order: Vec<usize> = (0..cands.len()).collect();
        order.sort_by(|&a, &b| cands[b].rank.total_cmp(&cands[a].rank).then(a.cmp(&b)));
        let ov =
            |a: usize, b: usize| norm(sub(centres[a], centres[b])) < 0.5 * (radii[a] + radii[b]);
        let mut plain: Vec<Candidate> = Vec::new();
        for k in order {
            let c = cands[k];
            if !plain.iter().any(|m| {
                (c.i == m.i && c.j == m.j)
                    || (c.i == m.j && c.j == m.i)
                    || (ov(c.i, m.i) && ov(c.j, m.j))
                    || (ov(c.i, m.j) && ov(c.j, m.i))
            }) {
                plain.push(c);
            }
        }
        assert!(kept.len() > 20);
        assert_eq!(kept, plain);
    }

    #[test]
    fn among_posed_a_candidate_without_a_pose_suppresses_nothing() {
        let (c, r) = scene();
        // (0,2) is best but has no pose; (1,3) overlaps it at both ends and is taken instead.
        let cands = [cand(0, 2, 0.9), cand(1, 3, 0.8), cand(0, 4, 0.7)];
        let pose = |k: &Candidate| (k.i != 0 || k.j != 2).then_some((k.i, k.j));
        let (tried, posed) = suppress_among_posed(&cands, (&c, &r, 0.5), &[], (10, 100, 8), pose);
        assert_eq!(tried, cands.to_vec());
        assert_eq!(posed, vec![(1, 3), (0, 4)]);
        // The thesis' order drops (1,3) before any pose is looked for.
        assert_eq!(
            suppress(&cands, &c, &r, 0.5),
            vec![cand(0, 2, 0.9), cand(0, 4, 0.7)]
        );
        // A candidate accepted before (an earlier round's grasp) suppresses as a posed one does.
        let (tried, posed) = suppress_among_posed(
            &cands[1..],
            (&c, &r, 0.5),
            &[cand(0, 2, 0.95)],
            (10, 100, 8),
            |k: &Candidate| Some((k.i, k.j)),
        );
        assert_eq!((tried, posed), (vec![cand(0, 4, 0.7)], vec![(0, 4)]));
    }

    #[test]
    fn among_posed_equals_the_thesis_nms_when_everything_has_a_pose_and_batches_change_nothing() {
        let (centres, radii, cands) = contacts_on_a_line(40, 0.0023, 997);
        let nms = suppress(&cands, &centres, &radii, 0.5);
        let all = |k: &Candidate| Some(*k);
        let (tried, posed) = suppress_among_posed(
            &cands,
            (&centres, &radii, 0.5),
            &[],
            (usize::MAX, usize::MAX, 8),
            all,
        );
        assert!(nms.len() > 10);
        assert_eq!((&tried, &posed), (&nms, &nms));
        // Every third candidate without a pose, the limit and the try budget: one at a time and
        // eight at a time agree.
        let some = |k: &Candidate| (!(k.i + 2 * k.j).is_multiple_of(3)).then_some(*k);
        for (limit, tries) in [(10, usize::MAX), (usize::MAX, 25), (7, 9)] {
            let geometry = (&centres[..], &radii[..], 0.5);
            let one = suppress_among_posed(&cands, geometry, &[], (limit, tries, 1), some);
            let eight = suppress_among_posed(&cands, geometry, &[], (limit, tries, 8), some);
            assert_eq!(one, eight);
            assert!(one.1.len() <= limit && one.0.len() <= tries);
            assert!(one.1.iter().all(|k| !(k.i + 2 * k.j).is_multiple_of(3)));
        }
    }
}
