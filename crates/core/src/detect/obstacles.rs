//! What a single-view grasp must also respect besides the points at its final pose:
//! * the **support plane** the table removal took out of the cloud stays solid: no corner of a
//!   gripper box, at the pose or on the way in, may lie below it (so approaches from its far side
//!   are refused too);
//! * the **way in**: the gripper arrives along its approach axis from a pre-grasp pose
//!   [`SWEEP_BACK`] · finger depth behind; the boxes swept on the way must hold no observed point
//!   (a measured surface is certain; the hypothesised one is checked at the final pose);
//! * the **palm stays in sight**: the far finger has to reach behind the object, where the camera
//!   could not look, but the palm never needs to. A palm in hidden space (behind the observed
//!   surface on its ray) sits where the real object may well be: on rendered single views of the
//!   dev meshes, the palm was the gripper part that hit the true object in 53 of 60 colliding
//!   grasps of the mustard bottle and the apple, with no cloud point inside it. More than
//!   [`MAX_HIDDEN_PALM_SAMPLES`] of its face samples hidden refuse the pose;
//! * the **risk**: the share of the gripper's volume at the pose that lies where the sensor could
//!   not look (behind the observed surface, or on no measured ray), reported per grasp.
use super::gripper::Gripper;
use super::occlusion::face_samples;
use super::pose::{
    gripper_boxes, GraspPose, CLEARANCE, MAX_POINTS_IN_GRIPPER, TIP_BEYOND_CONTACTS,
};
use crate::cloud::index::CloudIndex;
use crate::cloud::preprocess::signed_distance;
use crate::completion::{RangeImage, Space};
use crate::geometry::{add, dot, norm, scale, sub, P3};

/// Pre-grasp stand-off along the approach, in finger depths: the fingers come in from a finger
/// length behind the grasp, the usual pre-grasp of a parallel jaw.
pub const SWEEP_BACK: f32 = 1.0;
/// Palm face samples that may lie in hidden space (a lone noisy pixel is tolerated, as
/// [`MAX_POINTS_IN_GRIPPER`] tolerates lone cloud points).
pub const MAX_HIDDEN_PALM_SAMPLES: usize = 3;
/// Samples per box edge of the risk estimate (4³ per box).
const RISK_GRID: usize = 4;

/// The height above the support plane below which a contact cannot be grasped (m): every pose
/// whose closing line passes through a contact lower than this puts a gripper box corner under
/// the plane, which [`Obstacles::accept`] refuses.
///
/// Why: with `a, b, c` the components of the plane's unit normal on the grasp's approach,
/// binormal and closing axes (`|a| + |b| + |c| ≥ 1`), the finger boxes' corners reach, from
/// any point of the closing line between the pads, down by at least `min(tip, depth − tip)·|a|`
/// along the approach (the fingertips past the contact line, or the finger's back end),
/// `width/2·|b|` across the finger, and `(clearance + thickness)·|c|` along the closing axis
/// (the lower finger's outer face): at least the smallest of the four. For the piper: 10 mm.
/// `detect` drops the pairs with such a contact before scoring them (a thin tool lying on the
/// table offers much of its surface there).
pub fn lowest_reachable_contact(g: &Gripper) -> f32 {
    let tip = TIP_BEYOND_CONTACTS;
    tip.min(g.finger_depth_m - tip)
        .min(g.finger_width_m / 2.0)
        .min(CLEARANCE + g.finger_thickness_m)
}

fn axes(p: &GraspPose) -> [P3; 3] {
    let r = p.rotation;
    [0, 1, 2].map(|c| [r[0][c], r[1][c], r[2][c]])
}

fn to_world(p: &GraspPose, l: P3) -> P3 {
    let a = axes(p);
    add(
        p.position,
        add(add(scale(a[0], l[0]), scale(a[1], l[1])), scale(a[2], l[2])),
    )
}

/// The gripper's boxes at `p`, each stretched back along the approach by `back` (m).
fn swept_boxes(p: &GraspPose, g: &Gripper, back: f32) -> [(P3, P3); 3] {
    gripper_boxes(g, p.width).map(|(mut lo, hi)| {
        lo[0] -= back;
        (lo, hi)
    })
}

fn corners((lo, hi): &(P3, P3)) -> impl Iterator<Item = P3> + '_ {
    (0..8).map(move |k| {
        [
            if k & 1 == 0 { lo[0] } else { hi[0] },
            if k & 2 == 0 { lo[1] } else { hi[1] },
            if k & 4 == 0 { lo[2] } else { hi[2] },
        ]
    })
}

/// The obstacles of one single view.
pub struct Obstacles<'a> {
    pub points: &'a [P3],
    pub index: &'a CloudIndex,
    /// Per point: hypothesised (not measured).
    pub hypothesised: &'a [bool],
    /// `[a, b, c, d]`, unit normal toward the camera side.
    pub support: Option<[f32; 4]>,
    /// What the camera saw (before the table was removed), and its range tolerance (m).
    pub image: &'a RangeImage,
    pub tol: f32,
}

impl Obstacles<'_> {
    /// Whether the pose (and its way in) clears the support plane and every observed point, with
    /// the palm in sight.
    pub fn accept(&self, p: &GraspPose, g: &Gripper) -> bool {
        let back = SWEEP_BACK * g.finger_depth_m;
        let boxes = swept_boxes(p, g, back);
        if let Some(s) = self.support {
            let below = boxes
                .iter()
                .flat_map(corners)
                .any(|l| signed_distance(s, to_world(p, l)) < 0.0);
            if below {
                return false;
            }
        }
        let palm = gripper_boxes(g, p.width)[2];
        let hidden_palm = face_samples(palm)
            .filter(|&l| matches!(self.image.classify(to_world(p, l), self.tol), Space::Hidden))
            .take(MAX_HIDDEN_PALM_SAMPLES + 1)
            .count();
        if hidden_palm > MAX_HIDDEN_PALM_SAMPLES {
            return false;
        }
        let reach = boxes
            .iter()
            .flat_map(corners)
            .map(norm)
            .fold(0.0f32, f32::max);
        let a = axes(p);
        let hits = self
            .index
            .within(&p.position, reach)
            .into_iter()
            .filter(|&i| !self.hypothesised[i])
            .filter(|&i| {
                let d = sub(self.points[i], p.position);
                let l = [dot(d, a[0]), dot(d, a[1]), dot(d, a[2])];
                boxes
                    .iter()
                    .any(|(lo, hi)| (0..3).all(|k| l[k] >= lo[k] && l[k] <= hi[k]))
            })
            .take(MAX_POINTS_IN_GRIPPER + 1)
            .count();
        hits <= MAX_POINTS_IN_GRIPPER
    }
}

/// Share of the gripper's volume at `p` (a 4 × 4 × 4 grid per box) that the sensor did not see:
/// behind the observed surface or on no measured ray.
pub fn unobserved_fraction(p: &GraspPose, g: &Gripper, image: &RangeImage, tol: f32) -> f32 {
    let mut unseen = 0usize;
    let mut total = 0usize;
    for (lo, hi) in gripper_boxes(g, p.width) {
        for i in 0..RISK_GRID {
            for j in 0..RISK_GRID {
                for k in 0..RISK_GRID {
                    let f = |t: usize| (t as f32 + 0.5) / RISK_GRID as f32;
                    let l = [
                        lo[0] + (hi[0] - lo[0]) * f(i),
                        lo[1] + (hi[1] - lo[1]) * f(j),
                        lo[2] + (hi[2] - lo[2]) * f(k),
                    ];
                    total += 1;
                    if matches!(
                        image.classify(to_world(p, l), tol),
                        Space::Hidden | Space::Unknown
                    ) {
                        unseen += 1;
                    }
                }
            }
        }
    }
    unseen as f32 / total.max(1) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A top-down grasp (approach −z) at height `z` above a table z = 0 seen from above.
    fn pose(z: f32) -> GraspPose {
        GraspPose {
            position: [0.0, 0.0, z],
            // Columns: approach (0, 0, −1), closing (1, 0, 0), binormal (0, 1, 0)… x × y.
            rotation: [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
            quaternion: [0.0, 0.0, 0.0, 1.0],
            width: 0.04,
            approach: [0.0, 0.0, -1.0],
        }
    }

    /// A camera 0.5 m above the origin; a 30 cm table at z = 0 (2 mm grid) and whatever else it saw.
    const EYE: P3 = [0.0, 0.0, 0.5];
    fn seen(extra: &[P3]) -> RangeImage {
        let mut pts: Vec<P3> = (0..150 * 150)
            .map(|k| {
                [
                    -0.15 + (k % 150) as f32 * 0.002,
                    -0.15 + (k / 150) as f32 * 0.002,
                    0.0,
                ]
            })
            .collect();
        pts.extend_from_slice(extra);
        RangeImage::new(&pts, EYE).unwrap()
    }

    #[test]
    fn the_table_stays_solid_and_observed_points_block_the_way_in() {
        let g = Gripper::load("piper").unwrap();
        let table = Some([0.0, 0.0, 1.0, 0.0]);
        let none: Vec<P3> = vec![[1.0, 1.0, 1.0]];
        let idx = CloudIndex::new(&none);
        let image = seen(&[]);
        let obs = Obstacles {
            points: &none,
            index: &idx,
            hypothesised: &[false],
            support: table,
            image: &image,
            tol: 0.003,
        };
        // Fingertips reach 10 mm past the centre: at 30 mm they clear the table, at 5 mm not.
        assert!(obs.accept(&pose(0.03), &g));
        assert!(!obs.accept(&pose(0.005), &g));
        // From under the table (approach +z): refused whatever the height.
        let mut up = pose(-0.03);
        up.rotation = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]];
        assert!(!obs.accept(&up, &g));
        // Observed points 50 mm behind the fingers' back (the palm spans 30 mm behind them): clear
        // of the gripper at the pose, in its way in; the same points hypothesised do not block
        // (they are checked at the pose only).
        let back = 0.03 + g.finger_depth_m - 0.01;
        let lid: Vec<P3> = (0..5)
            .map(|k| [0.024 + k as f32 * 0.001, 0.0, back + 0.05])
            .collect();
        let idx = CloudIndex::new(&lid);
        let mut o = Obstacles {
            points: &lid,
            index: &idx,
            hypothesised: &[false; 5],
            support: table,
            image: &image,
            tol: 0.003,
        };
        assert!(!o.accept(&pose(0.03), &g));
        o.hypothesised = &[true; 5];
        assert!(o.accept(&pose(0.03), &g));
    }

    #[test]
    fn a_palm_behind_observed_surface_is_refused() {
        let g = Gripper::load("piper").unwrap();
        let none: Vec<P3> = vec![[1.0, 1.0, 1.0]];
        let idx = CloudIndex::new(&none);
        // The camera also saw a 16 cm plate at z = 0.2: the palm under it (z = 60–90 mm, behind
        // the fingers' back) sits in space the camera could not look into.
        let plate: Vec<P3> = (0..80 * 80)
            .map(|k| {
                [
                    -0.08 + (k % 80) as f32 * 0.002,
                    -0.08 + (k / 80) as f32 * 0.002,
                    0.2,
                ]
            })
            .collect();
        let (open, covered) = (seen(&[]), seen(&plate));
        let mut o = Obstacles {
            points: &none,
            index: &idx,
            hypothesised: &[false],
            support: None,
            image: &open,
            tol: 0.003,
        };
        assert!(o.accept(&pose(0.03), &g));
        o.image = &covered;
        assert!(!o.accept(&pose(0.03), &g));
    }

    #[test]
    fn no_pose_through_a_contact_below_the_reachable_height_clears_the_table() {
        use crate::geometry::{cross, normalize};
        use rand::{Rng, SeedableRng};
        let none: Vec<P3> = vec![[1.0, 1.0, 1.0]];
        let idx = CloudIndex::new(&none);
        let image = seen(&[]);
        let table = [0.0, 0.0, 1.0, 0.0];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let unit = |rng: &mut rand_chacha::ChaCha8Rng| {
            normalize([0; 3].map(|_| rng.gen_range(-1.0f32..1.0)))
        };
        for name in ["piper", "franka", "robotiq-2f85"] {
            let g = Gripper::load(name).unwrap();
            let floor = lowest_reachable_contact(&g);
            assert!(
                floor > 0.0 && floor <= TIP_BEYOND_CONTACTS,
                "{name}: {floor}"
            );
            let obs = Obstacles {
                points: &none,
                index: &idx,
                hypothesised: &[false],
                support: Some(table),
                image: &image,
                tol: 0.003,
            };
            let mut accepted_above = 0;
            for _ in 0..20_000 {
                // A random frame, opening and contact between the jaws, the contact at a random
                // height up to twice the floor.
                let x = unit(&mut rng);
                let y = normalize(cross(x, unit(&mut rng)));
                let z = cross(x, y);
                let width = rng.gen_range(g.min_opening_m..g.max_opening_m);
                let along = rng.gen_range(-width / 2.0..width / 2.0);
                let h = rng.gen_range(0.0..2.0 * floor);
                // The centre between the jaws, the contact `along` from it on the closing line.
                let position = [-y[0] * along, -y[1] * along, h - y[2] * along];
                let p = GraspPose {
                    position,
                    rotation: [0, 1, 2].map(|r| [x[r], y[r], z[r]]),
                    quaternion: [0.0, 0.0, 0.0, 1.0],
                    width,
                    approach: x,
                };
                let ok = obs.accept(&p, &g);
                assert!(!ok || h >= floor, "{name}: accepted at {h} < {floor}");
                accepted_above += ok as usize;
            }
            // The bound is not vacuous: poses above it do clear the table.
            assert!(accepted_above > 100, "{name}: {accepted_above}");
        }
    }
}
