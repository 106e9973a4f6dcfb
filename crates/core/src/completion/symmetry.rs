//! The hidden side of an object seen from one camera, hypothesised by mirror symmetry.
//!
//! Most household objects have a plane of mirror symmetry, and for an object on a table it is
//! usually perpendicular to the table (Bohg et al., ICRA 2011, "Mind the gap"); only such planes
//! are tried when a table is found. A plane parallel to the table was tried for lying objects
//! (tools, a box on its face) and is no longer: it hypothesises only the underside, which rests on
//! the table where no finger can reach (the table is an obstacle), and it won over the upright
//! plane along a tool's axis that puts the far side where the jaws close (rendered single views:
//! hammer, screwdriver and drill P@10 0.00 / 0.07 / 0.05 → 0.17 / 0.23 / 0.11, all 84 views
//! 0.28 → 0.34). A standing object (a mug, a bottle) mirrored top to bottom hypothesised nothing
//! behind it either (GPD's `table_mug.pcd`: that plane won by confirming the upright sides, for
//! any height). Mirroring the observed surface across the right plane puts a copy where the
//! sensor could not look. The plane is searched, not assumed: every candidate is judged by what
//! the sensor saw ([`RangeImage`]):
//!
//! * a mirrored point in **observed empty space** (in front of the surface measured along its ray)
//!   contradicts the measurement; one **outside every measured ray** contradicts the silhouette
//!   (the whole object, hidden side included, projects inside its observed outline) or cannot be
//!   checked; one **below the supporting table** is impossible: these are violations;
//! * a mirrored point **behind** the measured surface is consistent and new: it completes; one
//!   **on** the measured surface is consistent and confirms (a face mirrored onto itself).
//!
//! A plane is acceptable when its violations stay under [`MAX_VIOLATION`] and it completes (puts
//! behind the observed surface) at least [`MIN_HIDDEN`] of the mirrored points — a plane that
//! only maps the visible surface onto itself explains the view but hypothesises nothing (a
//! bottle's plane along the view ray). Only when no plane reaches that, the view has seen most of
//! the object (a tool lying on the table seen from above: its top mirrors onto itself and only
//! the far side of the handle is hidden, 13–21 % of the mirrored points), and a plane that
//! completes [`MIN_HIDDEN_MOSTLY_SEEN`] is acceptable — when the table is credible: "seen from
//! above" needs to know where above is, and a face of the object taken for the table (a view
//! from table height) made such completions put grasps through the real table. Of the
//! acceptable planes, those within [`VIOLATION_SLACK`] of the fewest violations are equally
//! consistent with the view, and of those the one whose mirror image lands most on the
//! *observed* surface is kept: the view itself confirms the symmetry there (a box's side face
//! mapped onto itself, a cylinder's outline onto itself). Planes farther behind also explain the
//! view but are confirmed nowhere (they invent depth), and planes cutting the surface at an edge
//! (a wedge-shaped completion) map little onto it. The confirmation window is symmetric about the
//! measured surface, so it does not bias the plane forward or back. Ties go to the plane that
//! moves the surface least. A cluster without an acceptable plane is left uncompleted, and the
//! caller says so.
//!
//! Normals: a reflection maps the outward normal `n` of an observed point to `n − 2(n·m)m`, the
//! outward normal of the mirrored surface (a reflection keeps inside inside), so hypothesised
//! points carry exact outward normals of the hypothesis and never go through the "toward the
//! viewpoint" orientation, which would point them into the object. Reflection reverses the
//! handedness of point *sets*, but patches are resampled onto a right-handed grid built from the
//! outward normal ([`crate::detect::extract`]), so a patch cut on mirrored points is a patch of the
//! mirrored surface in the same layout the network was trained on (tested in `tests.rs`).
use super::visibility::{RangeImage, Space};
use crate::cloud::preprocess::signed_distance;
use crate::geometry::{add, any_perpendicular, cross, dot, normalize, scale, sub, P3};
use rayon::prelude::*;

/// Margin of violation share within which two planes count as equally supported: one point in 50
/// (edge pixels and noise flip a few points between classes).
pub const VIOLATION_SLACK: f32 = 0.02;
/// Largest share of mirrored points that may contradict the view.
pub const MAX_VIOLATION: f32 = 0.25;
/// Smallest share of mirrored points that must land in hidden space for a useful completion.
pub const MIN_HIDDEN: f32 = 0.25;
/// The same, when no plane reaches [`MIN_HIDDEN`] and the table is credible
/// ([`Scene::min_hidden`]): one mirrored point in ten, still hundreds of points of far side on a
/// cluster of thousands.
pub const MIN_HIDDEN_MOSTLY_SEEN: f32 = 0.10;
/// Points of a cluster used to score each candidate plane (spread by stride).
const SCORE_POINTS: usize = 1500;
/// Points of the first, coarse scoring of every plane; only the planes it cannot rule out are
/// scored again on [`SCORE_POINTS`].
const COARSE_POINTS: usize = 300;
/// How far (share of points) a plane's coarse violation may exceed the coarse fewest, or its
/// coarse hidden share fall short of [`MIN_HIDDEN`], and the plane still be re-scored: 0.08, over
/// three standard errors of a share near 0.2 measured on 300 points.
const COARSE_MARGIN: f32 = 0.08;
/// Plane directions tried: every 10° about the table normal, or within 60° of the view ray.
const AZIMUTH_STEP_DEG: f32 = 10.0;
/// A plane `normal · p = offset` (unit normal).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MirrorPlane {
    pub normal: P3,
    pub offset: f32,
}

impl MirrorPlane {
    /// Signed distance of `p` from the plane (positive on the normal's side).
    pub fn distance(&self, p: P3) -> f32 {
        dot(self.normal, p) - self.offset
    }
    pub fn reflect(&self, p: P3) -> P3 {
        sub(p, scale(self.normal, 2.0 * self.distance(p)))
    }
    pub fn reflect_dir(&self, n: P3) -> P3 {
        sub(n, scale(self.normal, 2.0 * dot(self.normal, n)))
    }
}

/// How a plane was judged.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PlaneScore {
    pub plane: MirrorPlane,
    /// Share of mirrored points behind the observed surface.
    pub hidden: f32,
    /// Share in observed empty space, outside every measured ray, or under the table.
    pub violation: f32,
    /// Mean distance a point moves (m).
    pub displacement: f32,
}

impl PlaneScore {
    /// Share of mirrored points on the observed surface.
    pub fn confirmed(&self) -> f32 {
        (1.0 - self.hidden - self.violation).max(0.0)
    }
    /// Consistent with the view and completing at least `min_hidden` of the mirrored points.
    pub fn completes(&self, min_hidden: f32) -> bool {
        self.violation <= MAX_VIOLATION && self.hidden >= min_hidden
    }
}

/// What the search needs to know about the scene.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    pub image: &'a RangeImage,
    /// The supporting plane `[a, b, c, d]` (`a x + b y + c z + d = 0`, unit normal toward the
    /// camera side), when one was found.
    pub support: Option<[f32; 4]>,
    /// The support is credible: given, or found with the scene in front of it.
    pub credible: bool,
    /// Range tolerance of the visibility test (m).
    pub tol: f32,
}

impl Scene<'_> {
    /// The smallest hidden share a plane must complete: [`MIN_HIDDEN_MOSTLY_SEEN`] when the
    /// support is credible, else [`MIN_HIDDEN`].
    pub fn min_hidden(&self) -> f32 {
        if self.credible {
            MIN_HIDDEN_MOSTLY_SEEN
        } else {
            MIN_HIDDEN
        }
    }

    fn below_support(&self, p: P3) -> bool {
        self.support
            .is_some_and(|s| signed_distance(s, p) < -self.tol)
    }

    /// Whether a hypothesised point contradicts the view, is hidden, or neither.
    pub fn judge(&self, p: P3) -> (bool, bool) {
        if self.below_support(p) {
            return (true, false);
        }
        match self.image.classify(p, self.tol) {
            Space::Empty | Space::Unknown => (true, false),
            Space::Hidden => (false, true),
            Space::Surface => (false, false),
        }
    }
}

fn score_plane(points: &[P3], plane: MirrorPlane, scene: &Scene) -> PlaneScore {
    let (mut hidden, mut bad, mut moved) = (0usize, 0usize, 0.0f32);
    for &p in points {
        let q = plane.reflect(p);
        moved += 2.0 * plane.distance(p).abs();
        let (v, h) = scene.judge(q);
        bad += v as usize;
        hidden += h as usize;
    }
    let n = points.len().max(1) as f32;
    PlaneScore {
        plane,
        hidden: hidden as f32 / n,
        violation: bad as f32 / n,
        displacement: moved / n,
    }
}

/// Normals sampled to find the faces of a cluster ([`face_normals`]).
const FACE_PROBE: usize = 400;
/// A face: this share of the sampled normals within [`FACE_CONE_DEG`] of one direction.
const FACE_SHARE: f32 = 0.15;
const FACE_CONE_DEG: f32 = 10.0;
/// Faces are told apart when their normals differ by more than this.
const FACE_SEPARATION_DEG: f32 = 30.0;

/// The normals of the flat faces the view shows (up to three): the direction with the most
/// sampled normals within [`FACE_CONE_DEG`], the mean of those, then the same among the normals
/// more than [`FACE_SEPARATION_DEG`] from the faces found, while a face holds [`FACE_SHARE`] of
/// them. A box seen at a corner shows two or three faces, and its symmetry planes are parallel
/// to them; the view ray and its rings pass between the faces, and the cluster's principal axes
/// lie between them too, so without these no candidate is the box's plane.
fn face_normals(normals: &[P3]) -> Vec<P3> {
    let cone = FACE_CONE_DEG.to_radians().cos();
    let apart = FACE_SEPARATION_DEG.to_radians().cos();
    let unit: Vec<P3> = normals
        .iter()
        .filter(|n| crate::geometry::norm(**n) > 0.5)
        .copied()
        .collect();
    let mut faces: Vec<P3> = Vec::new();
    while faces.len() < 3 {
        let free: Vec<P3> = unit
            .iter()
            .filter(|n| faces.iter().all(|f| dot(**n, *f) < apart))
            .copied()
            .collect();
        let near = |a: P3| free.iter().filter(move |b| dot(a, **b) >= cone);
        let Some((count, best)) = free
            .iter()
            .map(|&a| (near(a).count(), a))
            .max_by_key(|&(count, _)| count)
        else {
            break;
        };
        if (count as f32) < FACE_SHARE * unit.len() as f32 {
            break;
        }
        faces.push(normalize(near(best).fold([0.0; 3], |s, n| add(s, *n))));
    }
    faces
}

/// The table's unit normal, when there is a table.
fn table_up(support: Option<[f32; 4]>) -> Option<P3> {
    support.map(|s| normalize([s[0], s[1], s[2]]))
}

/// `d` projected into the table plane (its component along `up` removed); `d` without a table.
fn level(d: P3, up: Option<P3>) -> P3 {
    up.map_or(d, |up| sub(d, scale(up, dot(d, up))))
}

/// Candidate plane normals: perpendicular to the table every 10°; without a table, the view ray
/// and rings at 15°–60° around it. Both add the principal axes of the observed surface
/// and the normals of the faces it shows ([`face_normals`]), projected into the table plane when
/// there is one: a box face's normal and a long object's axis are among them exactly, where a
/// 10°–15° grid would miss them.
fn directions(view: P3, support: Option<[f32; 4]>, probe: &[P3], normals: &[P3]) -> Vec<P3> {
    let mut v = grid_directions(view, support);
    let up = table_up(support);
    for a in crate::geometry::pca(probe)
        .1
        .into_iter()
        .chain(face_normals(normals))
    {
        let a = level(a, up);
        if crate::geometry::norm(a) > 1e-3 {
            v.push(normalize(a));
        }
    }
    v
}

fn grid_directions(view: P3, support: Option<[f32; 4]>) -> Vec<P3> {
    let step = AZIMUTH_STEP_DEG.to_radians();
    match table_up(support) {
        Some(up) => {
            let e1 = normalize(any_perpendicular(up));
            let e2 = cross(up, e1);
            (0..(180.0 / AZIMUTH_STEP_DEG) as usize)
                .map(|k| {
                    let a = k as f32 * step;
                    add(scale(e1, a.cos()), scale(e2, a.sin()))
                })
                .collect()
        }
        None => {
            let e1 = normalize(any_perpendicular(view));
            let e2 = cross(view, e1);
            let mut v = vec![view];
            for tilt_deg in [15.0f32, 30.0, 45.0, 60.0] {
                let t = tilt_deg.to_radians();
                let ring = (360.0 / (2.0 * AZIMUTH_STEP_DEG * (tilt_deg / 15.0).min(2.0))) as usize;
                for k in 0..ring {
                    let a = k as f32 / ring as f32 * std::f32::consts::TAU;
                    let side = add(scale(e1, a.cos()), scale(e2, a.sin()));
                    v.push(normalize(add(scale(view, t.cos()), scale(side, t.sin()))));
                }
            }
            v
        }
    }
}

/// Every candidate plane for the cluster `points` (offsets across the cluster's extent along each
/// direction, [`planes_along`]); `normals` (outward, any number, may be empty) give the faces'
/// directions ([`face_normals`]).
pub fn candidate_planes(points: &[P3], normals: &[P3], scene: &Scene) -> Vec<MirrorPlane> {
    if points.is_empty() {
        return Vec::new();
    }
    let probe = spread(points, SCORE_POINTS);
    let centroid = crate::geometry::mean(probe.iter().copied());
    let view = normalize(sub(centroid, scene.image.viewpoint));
    let dirs = directions(view, scene.support, &probe, &spread(normals, FACE_PROBE));
    planes_along(&probe, &dirs)
}

/// Planes with each normal of `dirs`, offset across the extent of `probe` along it in steps of
/// 1 mm or 1/64 of the extent.
fn planes_along(probe: &[P3], dirs: &[P3]) -> Vec<MirrorPlane> {
    dirs.iter()
        .flat_map(|&m| {
            let (lo, hi) = span(probe, m);
            let ds = ((hi - lo) / 64.0).max(0.001);
            let n = ((hi - lo) / ds) as usize + 1;
            (0..=n).map(move |k| MirrorPlane {
                normal: m,
                offset: lo + k as f32 * ds,
            })
        })
        .collect()
}

/// Two faces count as at right angles when their normals are within this of perpendicular.
const SQUARE_TOL_DEG: f32 = 10.0;

/// Two faces the view shows at right angles ([`face_normals`]): a box seen at an edge. With a
/// table both must be upright (within [`SQUARE_TOL_DEG`] of parallel to it): a lid or top at
/// right angles to one side is what a bottle shows too, and only two side faces tell that the
/// object has two perpendicular mirror planes across the table.
fn box_faces(normals: &[P3], support: Option<[f32; 4]>) -> Option<(P3, P3)> {
    let off = SQUARE_TOL_DEG.to_radians().sin();
    let up = table_up(support);
    let upright = |f: &P3| up.is_none_or(|up| dot(*f, up).abs() < off);
    let faces: Vec<P3> = face_normals(&spread(normals, FACE_PROBE))
        .into_iter()
        .filter(upright)
        .collect();
    faces.iter().enumerate().find_map(|(i, a)| {
        faces[i + 1..]
            .iter()
            .find(|b| dot(*a, **b).abs() < off)
            .map(|b| (*a, *b))
    })
}

/// A box seen at an edge ([`box_faces`]) hides the two faces opposite the two it shows, and a
/// single mirror plane hypothesises one: of the planes parallel to the faces seen, the one
/// [`choose_plane`] keeps, and the best perpendicular to it that completes too. Only these planes
/// are tried: the general search ([`select_plane`]) keeps planes across the view ray behind such
/// a box, which contradict the view a little less (GraspNet's cheezit cloud: 0.9–2 % of the
/// mirrored points against the box's own 3–5 %) and complete it into a diamond no jaw spans.
/// `None` when the view shows no box edge or neither of its planes completes.
pub fn select_box_planes(
    points: &[P3],
    normals: &[P3],
    scene: &Scene,
) -> Option<(PlaneScore, Option<PlaneScore>)> {
    let (a, b) = box_faces(normals, scene.support)?;
    let up = table_up(scene.support);
    let dirs = [a, b].map(|d| normalize(level(d, up)));
    let probe = spread(points, SCORE_POINTS);
    let scored = score_planes(&planes_along(&probe, &dirs), &probe, scene);
    let min_hidden = scene.min_hidden();
    let first = choose_plane(&scored, min_hidden).filter(|s| s.completes(min_hidden))?;
    let off = SQUARE_TOL_DEG.to_radians().sin();
    let across: Vec<PlaneScore> = scored
        .into_iter()
        .filter(|s| dot(s.plane.normal, first.plane.normal).abs() < off)
        .collect();
    let second = choose_plane(&across, min_hidden).filter(|s| s.completes(min_hidden));
    Some((first, second))
}

/// The smallest and largest `m · p` over `points`.
fn span(points: &[P3], m: P3) -> (f32, f32) {
    points.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        let t = dot(m, *p);
        (lo.min(t), hi.max(t))
    })
}

/// About `n` of `points`, spread by stride.
fn spread(points: &[P3], n: usize) -> Vec<P3> {
    let step = (points.len() / n).max(1);
    points.iter().step_by(step).copied().collect()
}

/// `planes` scored on `probe`, each independently: in parallel, in the same order.
fn score_planes(planes: &[MirrorPlane], probe: &[P3], scene: &Scene) -> Vec<PlaneScore> {
    planes
        .par_iter()
        .map(|&plane| score_plane(probe, plane, scene))
        .collect()
}

/// [`choose_plane`] over [`candidate_planes`], each scored on [`SCORE_POINTS`] of the cluster.
/// The 1 200–4 400 candidates are first scored on [`COARSE_POINTS`]; for each of the two hidden
/// shares a plane may complete ([`MIN_HIDDEN`], [`Scene::min_hidden`]), a plane is dropped
/// there only when its violations exceed the coarse fewest among those that could complete that
/// share, or its hidden share falls short of it, by more than [`COARSE_MARGIN`]. Tested to
/// choose the same planes as [`select_plane_exhaustive`] wherever either completes; a cluster
/// that gets no completion may report another rejected plane (scoring every plane for the report
/// alone took most of a cluttered view's time).
pub fn select_plane(points: &[P3], normals: &[P3], scene: &Scene) -> Option<PlaneScore> {
    let planes = candidate_planes(points, normals, scene);
    let coarse = score_planes(&planes, &spread(points, COARSE_POINTS), scene);
    let mut finalist = vec![false; planes.len()];
    for min_hidden in [MIN_HIDDEN, scene.min_hidden()] {
        let possible = |s: &PlaneScore| s.hidden >= min_hidden - COARSE_MARGIN;
        let fewest = coarse
            .iter()
            .filter(|s| possible(s))
            .map(|s| s.violation)
            .fold(f32::MAX, f32::min);
        for (keep, s) in finalist.iter_mut().zip(&coarse) {
            *keep |= possible(s) && s.violation <= fewest + VIOLATION_SLACK + COARSE_MARGIN;
        }
    }
    let finalists: Vec<MirrorPlane> = coarse
        .iter()
        .zip(&finalist)
        .filter(|(_, &keep)| keep)
        .map(|(s, _)| s.plane)
        .collect();
    choose_plane(
        &score_planes(&finalists, &spread(points, SCORE_POINTS), scene),
        scene.min_hidden(),
    )
}

/// [`choose_plane`] over every candidate scored on [`SCORE_POINTS`]: the reference
/// [`select_plane`] must agree with.
#[cfg(test)]
pub fn select_plane_exhaustive(points: &[P3], normals: &[P3], scene: &Scene) -> Option<PlaneScore> {
    let planes = candidate_planes(points, normals, scene);
    choose_plane(
        &score_planes(&planes, &spread(points, SCORE_POINTS), scene),
        scene.min_hidden(),
    )
}

/// The plane the module doc selects (completing [`MIN_HIDDEN`], else `min_hidden`), or, when none
/// is acceptable, the one with the fewest violations among those that complete anything (the
/// caller reports it and does not complete).
pub fn choose_plane(scored: &[PlaneScore], min_hidden: f32) -> Option<PlaneScore> {
    let best = |min_hidden: f32| {
        let fewest = scored
            .iter()
            .filter(|s| s.completes(min_hidden))
            .map(|s| s.violation)
            .fold(f32::MAX, f32::min);
        scored
            .iter()
            .filter(|s| s.completes(min_hidden) && s.violation <= fewest + VIOLATION_SLACK)
            .max_by(|a, b| {
                a.confirmed()
                    .total_cmp(&b.confirmed())
                    .then(b.displacement.total_cmp(&a.displacement))
            })
    };
    best(MIN_HIDDEN)
        .or_else(|| best(min_hidden))
        .or_else(|| {
            scored
                .iter()
                .filter(|s| s.hidden > 0.0)
                .min_by(|a, b| a.violation.total_cmp(&b.violation))
        })
        .copied()
}

/// The cluster `points` (outward `normals`) mirrored across `plane`: points and their outward
/// normals, before the view check and dedupe of [`super::keep_consistent`].
pub fn mirror_images(points: &[P3], normals: &[P3], plane: &MirrorPlane) -> Vec<(P3, P3)> {
    points
        .iter()
        .zip(normals)
        .map(|(&p, &n)| (plane.reflect(p), plane.reflect_dir(n)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points filling a box `[0, x] × [0, y] × [0, z]` on a table `z = 0`, every 5 mm.
    fn block(x: f32, y: f32, z: f32) -> Vec<P3> {
        let n = |l: f32| (l / 0.005) as usize + 1;
        let mut v = Vec::new();
        for i in 0..n(x) {
            for j in 0..n(y) {
                for k in 0..n(z) {
                    v.push([i as f32 * 0.005, j as f32 * 0.005, k as f32 * 0.005]);
                }
            }
        }
        v
    }

    #[test]
    fn the_faces_of_a_box_seen_at_a_corner_are_found_and_a_ball_has_none() {
        // Two side faces and the top, 2° of scatter; then normals spread over a hemisphere.
        let wobble = |k: usize| 0.035 * ((k as f32 * 2.4).sin());
        let mut box_normals = Vec::new();
        for k in 0..400 {
            let w = wobble(k);
            box_normals.push(match k % 4 {
                0 | 1 => normalize([1.0, w, -w]),
                2 => normalize([w, 1.0, w]),
                _ => normalize([-w, w, 1.0]),
            });
        }
        let faces = face_normals(&box_normals);
        assert_eq!(faces.len(), 3, "{faces:?}");
        assert!(faces[0][0] > 0.999, "the largest face first: {faces:?}");
        for axis in [1, 2] {
            assert!(faces.iter().any(|f| f[axis] > 0.999), "{faces:?}");
        }
        let ball: Vec<P3> = (0..400)
            .map(|k| {
                let (a, b) = (k as f32 * 2.399, (k as f32 + 0.5) / 400.0);
                let r = (1.0 - b * b).sqrt();
                [r * a.cos(), r * a.sin(), b]
            })
            .collect();
        assert!(face_normals(&ball).is_empty());
    }

    #[test]
    fn with_a_table_every_plane_is_perpendicular_to_it() {
        let table = Some([0.0, 0.0, 1.0, 0.0]);
        let view = normalize([1.0, 0.0, -1.0]);
        // A mug standing (100 mm tall, 80 mm wide) and a hammer lying (30 mm tall, 200 mm long).
        for points in [block(0.08, 0.08, 0.10), block(0.20, 0.04, 0.03)] {
            let d = directions(view, table, &points, &[]);
            assert!(d.len() >= 18);
            assert!(d.iter().all(|m| m[2].abs() < 1e-5), "{d:?}");
        }
        // Without a table the view ray itself is a candidate.
        assert!(directions(view, None, &block(0.08, 0.08, 0.10), &[]).contains(&view));
    }
}
