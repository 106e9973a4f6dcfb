//! Which pairs of contacts are scored. The thesis pairs the ~200 sampled contacts among
//! themselves, but another sample rarely lies on a contact's closing line, so most contacts get no
//! partner a gripper could actually close on. [`Pairing::ClosingLine`] instead looks along each
//! sampled contact's inward normal for the surfaces the line crosses on the far side, cuts a patch
//! at each and lets the scorer judge the pair.
//!
//! Knobs (set from the sensor, the patch and the gripper, not tuned on objects):
//! - [`LINE_RADIUS`] (2.5 mm): the closing "line" is a thin cylinder. It must be wide enough that
//!   every surface it crosses leaves points in it: 1 mm voxels and a depth camera's ≈ 0.8 mm pixel
//!   footprint at 0.5 m, with dropout holes of a missing point or two, need ≥ 2 spacings. It
//!   should stay well below the 10 mm lateral offset the grasp definition tolerates (METHOD §1) and
//!   the 20 mm patch, so that the partner found is the surface under the same pad (the patch cut
//!   at the crossing re-centres the pair within 2.5 mm of the line).
//! - [`SEARCH_CONE_DEG`] (19.3°): beyond the cylinder, the search widens with distance into a cone
//!   of half-angle atan 0.35, the friction cone of the training labels: every far-side point the
//!   jaw force could be aimed at while staying inside the contact's friction cone is a candidate.
//!   It also absorbs the error of normals estimated on noisy clouds (a few degrees), which tilts
//!   a thin line off the opposite surface on rendered and fused sensor clouds.
//! - [`CROSSING_GAP`] (3 mm): points in the cylinder are sorted along the line and split into
//!   distinct surface crossings wherever consecutive points are farther apart than this. Within
//!   one crossing consecutive points lie less than one cloud spacing (≤ 1 mm voxels, ~2 mm over a
//!   dropped point) apart along the line, whatever the surface's tilt, plus depth noise
//!   (σ ≈ 0.9 mm at 0.5 m, which spreads the crossing but leaves no gaps); walls thinner than 3 mm
//!   merge into one crossing.
//! - [`MAX_PARTNER_ANGLE_DEG`] (45°): a crossing is a partner when its outward normal opposes the
//!   contact's within 45°: a loose prefilter that only drops surfaces a jaw cannot press against
//!   (normals across the line or facing the same way), leaving the friction decision to the scorer
//!   (μ = 0.5 is a cone of 26.6°; 45° leaves room for normal-estimation error on noisy clouds).
//! - The distance range is the gripper's opening range: a crossing nearer than the minimum or
//!   farther than the maximum opening cannot be closed on.
use super::extract::PatchExtractor;
use super::gripper::Gripper;
use crate::cloud::index::CloudIndex;
use crate::cloud::preprocess::estimate_normals_at;
use crate::cloud::PointCloud;
use crate::geometry::{add, dot, norm, scale, sub, P3};
use crate::patch::Patch;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// How candidate pairs are formed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Pairing {
    /// Each sampled contact with the surface crossings on its closing line (this module).
    ClosingLine,
    /// Ordered pairs among the sampled contacts only (the thesis).
    AllSamples,
    /// Both: the thesis' pairs among the samples and each sample with its closing-line partners.
    /// The default: on the dev meshes it returned more valid grasps than either alone, for every
    /// scorer and both clouds (`docs/eval-objects`).
    #[default]
    Both,
}

/// Radius of the cylinder around a closing line (m); see the module doc.
pub const LINE_RADIUS: f32 = 0.0025;
/// Half-angle of the search cone around the closing line (degrees): atan of the training labels'
/// μ = 0.35; see the module doc.
pub const SEARCH_CONE_DEG: f32 = 19.3;
/// Gap along the line that separates two surface crossings (m); see the module doc.
pub const CROSSING_GAP: f32 = 0.003;
/// Largest angle between a partner's outward normal and the contact's inward normal (degrees).
pub const MAX_PARTNER_ANGLE_DEG: f32 = 45.0;

/// The shape of the search around a closing line: a cylinder of `radius` widening by `cone_tan`
/// per metre along the line, its points split into crossings at gaps over `gap` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSearch {
    pub radius: f32,
    pub cone_tan: f32,
    pub gap: f32,
}

impl Default for LineSearch {
    /// The knobs of the module doc.
    fn default() -> Self {
        Self {
            radius: LINE_RADIUS,
            cone_tan: SEARCH_CONE_DEG.to_radians().tan(),
            gap: CROSSING_GAP,
        }
    }
}

/// One place where a closing line passes through the cloud's surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The cloud point of the crossing nearest to the line.
    pub point: usize,
    /// Its distance along the line from the origin (m).
    pub t: f32,
}

/// Surface crossings of the line from `origin` along unit `dir` whose nearest point lies at
/// `t ∈ [t_min, t_max]`, nearest first. Points within `radius + t·cone_tan` of the line with
/// `t ∈ [0, t_max + gap]` are sorted by `t` and split where consecutive ones are more than `gap`
/// apart ([`LineSearch`]); each crossing is represented by its point nearest the line.
pub fn crossings(
    points: &[P3],
    index: &CloudIndex,
    origin: P3,
    dir: P3,
    (t_min, t_max): (f32, f32),
    search: LineSearch,
) -> Vec<Crossing> {
    let LineSearch {
        radius,
        cone_tan,
        gap,
    } = search;
    let reach = t_max + gap;
    // The sphere around the segment's middle that holds the whole widened cylinder.
    let mid = add(origin, scale(dir, reach / 2.0));
    let widest = radius + reach * cone_tan;
    let ball = ((reach / 2.0).powi(2) + widest * widest).sqrt();
    let mut along: Vec<(f32, f32, usize)> = index
        .within(&mid, ball)
        .into_iter()
        .filter_map(|i| {
            let d = sub(points[i], origin);
            let t = dot(d, dir);
            let lateral = norm(sub(d, scale(dir, t)));
            (t >= 0.0 && t <= reach && lateral <= radius + t * cone_tan).then_some((t, lateral, i))
        })
        .collect();
    along.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.2.cmp(&b.2)));
    let mut out = Vec::new();
    let mut k = 0;
    while k < along.len() {
        let mut end = k + 1;
        while end < along.len() && along[end].0 - along[end - 1].0 <= gap {
            end += 1;
        }
        let best = along[k..end]
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a group is never empty");
        if best.0 >= t_min && best.0 <= t_max {
            out.push(Crossing {
                point: best.2,
                t: best.0,
            });
        }
        k = end;
    }
    out
}

/// Partner patches of the sampled contacts and the pairs they form.
#[derive(Debug, Default)]
pub struct Partners {
    /// One patch per distinct partner point.
    pub patches: Vec<Patch>,
    /// The cloud point each partner patch is cut at.
    pub points: Vec<usize>,
    /// `(contact, partner)`: an index into the caller's contacts and one into `patches`.
    pub pairs: Vec<(usize, usize)>,
}

/// For each contact `(centre, outward normal)`, the crossings of its closing line (along the
/// inward normal) at distances within the gripper's opening range whose outward normal opposes
/// the contact's within [`MAX_PARTNER_ANGLE_DEG`], each with a patch cut by `extractor`. Normals
/// are the cloud's where it has them, else PCA over `normal_k` neighbours oriented toward the
/// viewpoint ([`estimate_normals_at`], as for the sampled contacts). A point that partners
/// several contacts gets one patch.
pub fn closing_line_partners(
    cloud: &PointCloud,
    index: &CloudIndex,
    contacts: &[(P3, P3)],
    extractor: &PatchExtractor,
    gripper: &Gripper,
    normal_k: usize,
) -> Partners {
    let range = (gripper.min_opening_m, gripper.max_opening_m);
    let found: Vec<Vec<Crossing>> = contacts
        .par_iter()
        .map(|&(c, n)| {
            crossings(
                &cloud.points,
                index,
                c,
                scale(n, -1.0),
                range,
                LineSearch::default(),
            )
        })
        .collect();
    // Distinct crossing points, in a deterministic order, with their normals.
    let mut slot: BTreeMap<usize, usize> = BTreeMap::new();
    for x in found.iter().flatten() {
        let next = slot.len();
        slot.entry(x.point).or_insert(next);
    }
    let mut at: Vec<usize> = vec![0; slot.len()];
    for (&p, &s) in &slot {
        at[s] = p;
    }
    let normals: Vec<P3> = match &cloud.normals {
        Some(n) => at.iter().map(|&i| n[i]).collect(),
        None => estimate_normals_at(cloud, index, normal_k, &at),
    };
    // The partner's outward normal must point back along the line, towards the contact: the far
    // side's outward normal is the contact's inward one.
    let min_cos = MAX_PARTNER_ANGLE_DEG.to_radians().cos();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (k, xs) in found.iter().enumerate() {
        let inward = scale(contacts[k].1, -1.0);
        for x in xs {
            let s = slot[&x.point];
            if dot(normals[s], inward) >= min_cos && !pairs.contains(&(k, s)) {
                pairs.push((k, s));
            }
        }
    }
    // Patches only where a pair needs one.
    let mut wanted = vec![false; at.len()];
    for &(_, s) in &pairs {
        wanted[s] = true;
    }
    let cut: Vec<Option<Patch>> = (0..at.len())
        .into_par_iter()
        .map(|s| {
            wanted[s]
                .then(|| extractor.extract_oriented(cloud, index, at[s], normals[s]))
                .flatten()
        })
        .collect();
    let mut out = Partners::default();
    let mut patch_of: Vec<Option<usize>> = vec![None; at.len()];
    for (s, p) in cut.into_iter().enumerate() {
        if let Some(p) = p {
            patch_of[s] = Some(out.patches.len());
            out.patches.push(p);
            out.points.push(at[s]);
        }
    }
    out.pairs = pairs
        .into_iter()
        .filter_map(|(k, s)| patch_of[s].map(|m| (k, m)))
        .collect();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::extract::ExtractMode;
    use crate::geometry::normalize;
    use crate::patch::PatchSpec;

    /// An axis-aligned box surface sampled on a 1 mm grid, with outward normals.
    fn box_cloud(half: P3) -> PointCloud {
        crate::mechanics::antipodal::tests::box_cloud(half, 0.001)
    }

    fn piper() -> Gripper {
        Gripper::load("piper").unwrap()
    }

    #[test]
    fn every_contact_on_a_face_finds_the_opposite_face() {
        // 50 mm across x (inside the 20–80 mm opening), 120 mm across y and z (beyond it).
        let c = box_cloud([0.025, 0.06, 0.06]);
        let index = CloudIndex::new(&c.points);
        let ex = PatchExtractor::new(PatchSpec::default(), ExtractMode::Extent);
        let normals = c.normals.as_ref().unwrap();
        // Contacts on the −x face away from its border (a patch needs surface around it).
        let picks: Vec<usize> = (0..c.points.len())
            .filter(|&i| {
                let p = c.points[i];
                p[0] < -0.0249 && p[1].abs() < 0.04 && p[2].abs() < 0.04
            })
            .step_by(97)
            .collect();
        assert!(picks.len() > 20);
        let contacts: Vec<(P3, P3)> = picks.iter().map(|&i| (c.points[i], normals[i])).collect();
        let p = closing_line_partners(&c, &index, &contacts, &ex, &piper(), 30);
        for (k, &(q, _)) in contacts.iter().enumerate() {
            let mine: Vec<usize> = p.pairs.iter().filter(|x| x.0 == k).map(|x| x.1).collect();
            assert_eq!(mine.len(), 1, "contact {q:?}: {mine:?}");
            let partner = c.points[p.points[mine[0]]];
            assert!((partner[0] - 0.025).abs() < 1e-5, "{partner:?}");
            let lateral = norm([0.0, partner[1] - q[1], partner[2] - q[2]]);
            assert!(lateral <= LINE_RADIUS + 1e-6, "{lateral}");
            assert!((norm(sub(partner, q)) - 0.05).abs() < LINE_RADIUS);
        }
        // Contacts on the ±y faces look across 120 mm: beyond the opening, no partner.
        let far: Vec<(P3, P3)> = (0..c.points.len())
            .filter(|&i| {
                let p = c.points[i];
                p[1] > 0.0599 && p[0].abs() < 0.01 && p[2].abs() < 0.03
            })
            .step_by(31)
            .map(|i| (c.points[i], normals[i]))
            .collect();
        assert!(!far.is_empty());
        let none = closing_line_partners(&c, &index, &far, &ex, &piper(), 30);
        assert!(none.pairs.is_empty(), "{:?}", none.pairs);
    }

    #[test]
    fn a_cylinder_contact_finds_the_diametrically_opposite_side() {
        // Radius 30 mm (60 mm across), without normals: they are estimated (away from the centroid).
        let r = 0.03;
        let mut points = Vec::new();
        for a in 0..377 {
            let th = a as f32 / 377.0 * std::f32::consts::TAU;
            for h in 0..=80 {
                points.push([r * th.cos(), r * th.sin(), -0.04 + h as f32 * 0.001]);
            }
        }
        let c = PointCloud {
            points,
            normals: None,
            viewpoints: vec![],
        };
        let index = CloudIndex::new(&c.points);
        let ex = PatchExtractor::new(PatchSpec::default(), ExtractMode::Extent);
        let contacts: Vec<(P3, P3)> = (0..12)
            .map(|k| {
                let th = k as f32 / 12.0 * std::f32::consts::TAU;
                let n = [th.cos(), th.sin(), 0.0];
                (scale(n, r), normalize(n))
            })
            .collect();
        let p = closing_line_partners(&c, &index, &contacts, &ex, &piper(), 30);
        for (k, &(q, _)) in contacts.iter().enumerate() {
            let mine: Vec<usize> = p.pairs.iter().filter(|x| x.0 == k).map(|x| x.1).collect();
            assert_eq!(mine.len(), 1, "contact {k}");
            let partner = c.points[p.points[mine[0]]];
            assert!(
                (norm(sub(partner, q)) - 2.0 * r).abs() < 0.002,
                "{partner:?}"
            );
        }
    }

    #[test]
    fn crossings_are_split_by_gaps_and_ranged() {
        // Three thin walls across the line at 5, 30 and 90 mm (the last beyond 80 mm).
        let mut pts = Vec::new();
        for x in [0.005f32, 0.03, 0.09] {
            for a in -10..=10 {
                for b in -10..=10 {
                    pts.push([x, a as f32 * 0.001, b as f32 * 0.001]);
                    // A second layer 1 mm deeper: the same crossing.
                    pts.push([x + 0.001, a as f32 * 0.001, b as f32 * 0.001]);
                }
            }
        }
        let idx = CloudIndex::new(&pts);
        let all = crossings(
            &pts,
            &idx,
            [0.0; 3],
            [1.0, 0.0, 0.0],
            (0.0, 0.1),
            LineSearch {
                radius: 0.0025,
                cone_tan: 0.0,
                gap: 0.003,
            },
        );
        let ts: Vec<f32> = all.iter().map(|x| x.t).collect();
        assert_eq!(ts.len(), 3, "{ts:?}");
        let ranged = crossings(
            &pts,
            &idx,
            [0.0; 3],
            [1.0, 0.0, 0.0],
            (0.02, 0.08),
            LineSearch {
                radius: 0.0025,
                cone_tan: 0.0,
                gap: 0.003,
            },
        );
        assert_eq!(ranged.len(), 1);
        assert!((ranged[0].t - 0.03).abs() < 1e-6);
    }
}
