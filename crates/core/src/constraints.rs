//! The grasp constraints of METHOD.md §1 (plus the "outward" check real objects need) as a value.
use crate::geometry::{add, angle_deg, dot, mean, norm, normalize, scale, sub, P3};
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};

/// Jaw-opening range, antipodal tolerance and lateral tolerance of a parallel-jaw grasp.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspConstraints {
    /// Smallest contact distance the jaws can close on (m). Thesis (AgileX Piper): 0.020.
    pub d_min: f32,
    /// Largest contact distance the jaws can open to (m). Thesis: 0.080.
    pub d_max: f32,
    /// Largest angle between `n1` and `-n2` (degrees). Thesis: 8.
    pub max_angle_deg: f32,
    /// Largest lateral offset `‖d − (d·n1) n1‖` (m). Thesis: 5–15 mm; default 10 mm.
    pub max_lateral: f32,
}

impl Default for GraspConstraints {
    fn default() -> Self {
        Self {
            d_min: 0.020,
            d_max: 0.080,
            max_angle_deg: 8.0,
            max_lateral: 0.010,
        }
    }
}

impl GraspConstraints {
    /// Rejects ranges that make no grasp possible or leave the thesis' intervals.
    pub fn validate(&self) -> Result<()> {
        let finite = [self.d_min, self.d_max, self.max_angle_deg, self.max_lateral]
            .iter()
            .all(|v| v.is_finite());
        if !finite {
            return Err(CoreError::Config(
                "grasp constraints must be finite numbers".into(),
            ));
        }
        if self.d_min <= 0.0 {
            return Err(CoreError::Config(format!(
                "Dmin must be > 0 m, got {}",
                self.d_min
            )));
        }
        if self.d_min >= self.d_max {
            return Err(CoreError::Config(format!(
                "Dmin ({} m) must be smaller than Dmax ({} m)",
                self.d_min, self.d_max
            )));
        }
        if !(0.0 < self.max_angle_deg && self.max_angle_deg < 90.0) {
            return Err(CoreError::Config(format!(
                "θ must be in (0°, 90°), got {}°",
                self.max_angle_deg
            )));
        }
        if !(0.005..=0.015).contains(&self.max_lateral) {
            return Err(CoreError::Config(format!(
                "alignment tolerance A must be in [5, 15] mm, got {} mm",
                self.max_lateral * 1e3
            )));
        }
        Ok(())
    }

    /// Which constraints a pair of contacts violates.
    pub fn violations(&self, g: &PairGeometry) -> Violations {
        let mut v = Violations::NONE;
        if g.separation < self.d_min {
            v |= Violations::TOO_CLOSE;
        }
        if g.separation > self.d_max {
            v |= Violations::TOO_WIDE;
        }
        if g.angle_deg > self.max_angle_deg {
            v |= Violations::ANGLE;
        }
        if g.lateral > self.max_lateral {
            v |= Violations::LATERAL;
        }
        if g.outwardness <= 0.0 {
            v |= Violations::FACING;
        }
        v
    }
}

/// The relative geometry of two contacts (centres `c1, c2`, unit outward normals `n1, n2`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairGeometry {
    /// `‖c2 − c1‖` (m).
    pub separation: f32,
    /// Angle between `n1` and `−n2` (degrees); 0 for perfectly antipodal normals.
    pub angle_deg: f32,
    /// `‖d − (d·n1) n1‖` with `d = c2 − c1` (m).
    pub lateral: f32,
    /// `(d̂·n2 − d̂·n1) / 2`: +1 when both normals point away from the other contact (outer faces a
    /// closing gripper can squeeze), −1 when they face each other (inner walls of a cup).
    pub outwardness: f32,
}

impl PairGeometry {
    pub fn measure(c1: P3, n1: P3, c2: P3, n2: P3) -> Self {
        let (n1, n2) = (normalize(n1), normalize(n2));
        let d = sub(c2, c1);
        let along = dot(d, n1);
        let dh = normalize(d);
        Self {
            separation: norm(d),
            angle_deg: angle_deg(n1, scale(n2, -1.0)),
            lateral: norm(sub(d, scale(n1, along))),
            outwardness: 0.5 * (dot(dh, n2) - dot(dh, n1)),
        }
    }
}

/// Parallel-jaw contact mechanics, the ground truth of the `mechanics` label mode.
///
/// Two flat, rigid pads close along the line `c1 → c2` through the nominal contacts (`d̂` its unit
/// vector; jaw 1 moves along `+d̂` onto contact 1, jaw 2 along `−d̂` onto contact 2). Outward
/// normals point away from the object, so for a box's outer faces `n1 ≈ −d̂`, `n2 ≈ +d̂`.
/// A pair is graspable iff, for both jaws:
/// * **first touch**: among the surface points inside the pad's footprint (a disc of diameter
///   `pad_width` centred on the closing line), the jaw touches those within `compliance` of the
///   first point it meets along its closing direction (the contact region `Rᵢ`); the contact point
///   `pᵢ` is the region point nearest the region's centroid, the contact normal `nᵢ` the
///   normalised mean of the region's normals;
/// * **squeeze in the cone**: `∠(−n1, d̂) ≤ atan μ` and `∠(−n2, −d̂) ≤ atan μ`;
/// * **force closure** (Nguyen): some `q1 ∈ R1`, `q2 ∈ R2` (the pair closest to collinear with
///   `d̂`) with `ê = (q2 − q1)/‖q2 − q1‖` inside both cones: `∠(−n1, ê) ≤ atan μ`,
///   `∠(−n2, −ê) ≤ atan μ`;
/// * **stable under slip**: every surface normal within `slip` of `pᵢ` also has its jaw's
///   squeeze direction inside its cone (a knife edge, a box edge or a crest of radius below
///   `slip / atan μ` ≈ 5.9 mm fails; a convex cylinder or sphere of household radius passes);
/// * **width**: the jaw opening at the first touches, `(p2 − p1)·d̂`, in `[d_min, d_max]`;
/// * **outside**: the normals do not face each other (`(d̂·n2 − d̂·n1)/2 > 0`, else `FACING`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactMechanics {
    /// Friction coefficient μ of the training labels: 0.35 (cone half-angle atan μ ≈ 19.3°),
    /// deliberately below the evaluation's μ = 0.5 (26.6°) and below rubber-on-plastic/cardboard
    /// (0.4–0.8), so what is learned is a margin, not the test's boundary.
    pub mu: f32,
    /// Smallest jaw opening at contact (m): 1 mm, about two depth-noise σ of a near-range sensor,
    /// the thinnest wall whose two faces a cloud still resolves (a mug's 3 mm rim is a pinch grasp
    /// that holds). The gripper's own range is applied at detection time, so one model serves
    /// every gripper.
    pub d_min: f32,
    /// Largest jaw opening at contact (m): 150 mm, wider than common parallel grippers
    /// (Robotiq 2F-140: 140 mm).
    pub d_max: f32,
    /// Pad width (m): 20 mm (Robotiq 2F-85 22 mm, Franka 18 mm), the patch side, so the pad
    /// covers the patch.
    pub pad_width: f32,
    /// Depth (m) below the first touch that still presses on the pad: 0.5 mm, a rubber pad's
    /// compression and about one grid spacing (0.65 mm).
    pub compliance: f32,
    /// Slip distance along the surface (m) the contact must survive: 2 mm, a small
    /// positioning/rolling error of the object in the jaws. The same slip must leave the contact
    /// on the pad ([`PAD_TURN_DEG`]).
    pub slip: f32,
}

impl Default for ContactMechanics {
    fn default() -> Self {
        Self {
            mu: 0.35,
            d_min: 0.001,
            d_max: 0.150,
            pad_width: 0.020,
            compliance: 0.0005,
            slip: 0.002,
        }
    }
}

/// How far (degrees) the surface must turn between the closing line and a pressed region near the
/// pad's rim for the contact to count as off the pad: 5°, far below the 13° of a 75 mm can gripped
/// 14 mm off its axis. The generator's waves tilt a face's normal by up to 5.7°, so a waved face
/// pressed at the rim can count too: on augmented planes tilted 0–19° the rule is the only
/// negative reason for 6.4 % of pairs (scratch count, 3 000 pairs), those with waves or the mild
/// curvature the augmentation adds.
pub const PAD_TURN_DEG: f32 = 5.0;

/// What [`ContactMechanics::evaluate`] measured (angles in degrees, lengths in m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MechanicsGeometry {
    /// Jaw opening at the first touches, `(p2 − p1)·d̂`.
    pub width: f32,
    /// `∠(−n1, d̂)`, `∠(−n2, −d̂)`.
    pub squeeze_deg: [f32; 2],
    /// The force-closure line's angles `∠(−n1, ê)`, `∠(−n2, −ê)`.
    pub line_deg: [f32; 2],
    /// Largest squeeze angle of the normals within `slip` of each contact.
    pub slip_deg: [f32; 2],
    /// Distance of each pressed region's centre from the closing line, i.e. from the pad's
    /// centre (m; 0 when a pad meets nothing).
    pub pad_offset: [f32; 2],
    /// Angle between each pressed region's normal and the surface normal where the closing line
    /// meets the surface (degrees): how far the surface turns under the pad.
    pub pad_turn_deg: [f32; 2],
    /// Contact points `p1, p2` and contact normals `n1, n2`.
    pub contacts: [P3; 2],
    pub normals: [P3; 2],
    /// `(d̂·n2 − d̂·n1)/2` of the contact normals.
    pub outwardness: f32,
}

/// One jaw's contact: region points (indices), contact point, normal, first-touch depth.
struct JawContact {
    region: Vec<usize>,
    /// Centre of the pressed region: where the resultant of a uniform pad pressure acts.
    centroid: P3,
    point: P3,
    normal: P3,
    touch: P3,
}

impl ContactMechanics {
    pub fn validate(&self) -> Result<()> {
        let v = [
            self.mu,
            self.d_min,
            self.d_max,
            self.pad_width,
            self.compliance,
            self.slip,
        ];
        if v.iter().any(|x| !x.is_finite() || *x <= 0.0) || self.d_min >= self.d_max {
            return Err(CoreError::Config(
                "contact mechanics: every value must be > 0 and d_min < d_max".into(),
            ));
        }
        Ok(())
    }

    /// Half-angle of the friction cone (degrees).
    pub fn cone_deg(&self) -> f32 {
        self.mu.atan().to_degrees()
    }

    /// The contact of the jaw moving along `dir` onto `surface` (points with outward normals),
    /// the closing line passing through `origin`.
    fn jaw(&self, surface: &[(P3, P3)], origin: P3, dir: P3) -> Option<JawContact> {
        let r = self.pad_width / 2.0;
        let foot: Vec<(usize, f32)> = surface
            .iter()
            .enumerate()
            .filter_map(|(i, (p, _))| {
                let q = sub(*p, origin);
                let a = dot(q, dir);
                (norm(sub(q, scale(dir, a))) <= r).then_some((i, a))
            })
            .collect();
        let (first, a0) = foot.iter().copied().min_by(|x, y| x.1.total_cmp(&y.1))?;
        let region: Vec<usize> = foot
            .iter()
            .filter(|(_, a)| *a <= a0 + self.compliance)
            .map(|(i, _)| *i)
            .collect();
        let centroid = mean(region.iter().map(|&i| surface[i].0));
        let point = region
            .iter()
            .map(|&i| surface[i].0)
            .min_by(|x, y| norm(sub(*x, centroid)).total_cmp(&norm(sub(*y, centroid))))?;
        let normal = normalize(
            region
                .iter()
                .fold([0.0; 3], |acc, &i| add(acc, surface[i].1)),
        );
        Some(JawContact {
            region,
            centroid,
            point,
            normal,
            touch: surface[first].0,
        })
    }

    /// Which mechanics conditions the pair violates, and what was measured. `surfaces` are the
    /// true (noise-free) surface samples around each contact with their outward unit normals,
    /// `c1, c2` the nominal contacts whose line the jaws close along.
    pub fn evaluate(
        &self,
        surfaces: [&[(P3, P3)]; 2],
        c1: P3,
        c2: P3,
    ) -> (Violations, MechanicsGeometry) {
        let d = normalize(sub(c2, c1));
        let cone = self.cone_deg();
        let mut v = Violations::NONE;
        let j1 = self.jaw(surfaces[0], c1, d);
        let j2 = self.jaw(surfaces[1], c1, scale(d, -1.0));
        let (Some(j1), Some(j2)) = (j1, j2) else {
            // A pad that meets nothing holds nothing.
            let g = MechanicsGeometry {
                width: 0.0,
                squeeze_deg: [180.0; 2],
                line_deg: [180.0; 2],
                slip_deg: [180.0; 2],
                pad_offset: [0.0; 2],
                pad_turn_deg: [0.0; 2],
                contacts: [c1, c2],
                normals: [[0.0; 3]; 2],
                outwardness: 0.0,
            };
            return (Violations::FRICTION, g);
        };
        let width = dot(sub(j2.touch, j1.touch), d);
        let squeeze = [
            angle_deg(scale(j1.normal, -1.0), d),
            angle_deg(j2.normal, d),
        ];
        // Force closure: the region points closest to collinear with d̂ (regions subsampled to
        // ≤ 64 points each, plenty for a 20 mm pad).
        let pick = |r: &[usize], s: &[(P3, P3)]| -> Vec<P3> {
            let step = r.len().div_ceil(64).max(1);
            r.iter().step_by(step).map(|&i| s[i].0).collect()
        };
        let (r1, r2) = (pick(&j1.region, surfaces[0]), pick(&j2.region, surfaces[1]));
        let mut best = (f32::INFINITY, j1.point, j2.point);
        for &q1 in &r1 {
            for &q2 in &r2 {
                let e = sub(q2, q1);
                let lat = norm(sub(e, scale(d, dot(e, d))));
                if lat < best.0 {
                    best = (lat, q1, q2);
                }
            }
        }
        let e = normalize(sub(best.2, best.1));
        let line = [
            angle_deg(scale(j1.normal, -1.0), e),
            angle_deg(j2.normal, e),
        ];
        // Slip: every normal within `slip` of the contact point, against its jaw's squeeze.
        let slip_of = |surface: &[(P3, P3)], p: P3, push: P3| -> f32 {
            surface
                .iter()
                .filter(|(q, _)| norm(sub(*q, p)) <= self.slip)
                .map(|(_, n)| angle_deg(scale(*n, -1.0), push))
                .fold(0.0, f32::max)
        };
        let slip = [
            slip_of(surfaces[0], j1.point, d),
            slip_of(surfaces[1], j2.point, scale(d, -1.0)),
        ];
        // Off the pad: the pressed region centred within `slip` of the pad's rim on a surface that
        // turns under the pad (the surface's crest lies beyond the rim, so a slip or roll takes
        // the contact off). A flat face tilted within the cone also meets the pad at its rim, but
        // the squeeze turns it flat against the pad instead.
        let off_line = |p: P3| {
            let q = sub(p, c1);
            norm(sub(q, scale(d, dot(q, d))))
        };
        let turn = |j: &JawContact, surface: &[(P3, P3)], c: P3| {
            surface
                .iter()
                .min_by(|a, b| norm(sub(a.0, c)).total_cmp(&norm(sub(b.0, c))))
                .map_or(0.0, |s| angle_deg(j.normal, s.1))
        };
        let pad_offset = [off_line(j1.centroid), off_line(j2.centroid)];
        let pad_turn_deg = [turn(&j1, surfaces[0], c1), turn(&j2, surfaces[1], c2)];
        let on_pad = self.pad_width / 2.0 - self.slip;
        let off_pad = (0..2).any(|k| pad_offset[k] > on_pad && pad_turn_deg[k] > PAD_TURN_DEG);
        let outwardness = 0.5 * (dot(d, j2.normal) - dot(d, j1.normal));
        if width < self.d_min {
            v |= Violations::TOO_CLOSE;
        }
        if width > self.d_max {
            v |= Violations::TOO_WIDE;
        }
        if outwardness <= 0.0 {
            v |= Violations::FACING;
        }
        if squeeze.iter().chain(&line).any(|&a| a.is_nan() || a > cone) {
            v |= Violations::FRICTION;
        }
        if slip.iter().any(|&a| a.is_nan() || a > cone) || off_pad {
            v |= Violations::UNSTABLE;
        }
        let g = MechanicsGeometry {
            width,
            squeeze_deg: squeeze,
            line_deg: line,
            slip_deg: slip,
            pad_offset,
            pad_turn_deg,
            contacts: [j1.point, j2.point],
            normals: [j1.normal, j2.normal],
            outwardness,
        };
        (v, g)
    }
}

/// A set of violated constraints (bit flags; `CURVATURE` comes from the generator, not from contacts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Violations(pub u16);

impl Violations {
    pub const NONE: Self = Self(0);
    pub const TOO_CLOSE: Self = Self(1);
    pub const TOO_WIDE: Self = Self(2);
    pub const ANGLE: Self = Self(4);
    pub const LATERAL: Self = Self(8);
    pub const FACING: Self = Self(16);
    pub const CURVATURE: Self = Self(32);
    /// Mechanics labels: a jaw's squeeze direction or the line between the contacts leaves a
    /// friction cone (see [`ContactMechanics`]).
    pub const FRICTION: Self = Self(64);
    /// Mechanics labels: a slip of [`ContactMechanics::slip`] along the surface takes the normal
    /// out of the friction cone (edges, corners, tight crests), or off the pad.
    pub const UNSTABLE: Self = Self(128);
    pub const ALL: [(Self, &'static str); 8] = [
        (Self::TOO_CLOSE, "too_close"),
        (Self::TOO_WIDE, "too_wide"),
        (Self::ANGLE, "angle"),
        (Self::LATERAL, "lateral"),
        (Self::FACING, "facing"),
        (Self::CURVATURE, "curvature"),
        (Self::FRICTION, "friction"),
        (Self::UNSTABLE, "unstable"),
    ];

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }
    pub fn count(self) -> u32 {
        self.0.count_ones()
    }
    pub fn names(self) -> Vec<&'static str> {
        Self::ALL
            .iter()
            .filter(|(f, _)| self.contains(*f))
            .map(|(_, n)| *n)
            .collect()
    }
}

impl std::ops::BitOr for Violations {
    type Output = Self;
    fn bitor(self, o: Self) -> Self {
        Self(self.0 | o.0)
    }
}
impl std::ops::BitOrAssign for Violations {
    fn bitor_assign(&mut self, o: Self) {
        self.0 |= o.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_faces_are_feasible_and_cup_walls_are_not() {
        let c = GraspConstraints::default();
        let outer = PairGeometry::measure(
            [0.0; 3],
            [-1.0, 0.0, 0.0],
            [0.05, 0.0, 0.0],
            [1.0, 0.0, 0.0],
        );
        assert!(c.violations(&outer).is_empty());
        let inner = PairGeometry::measure(
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.05, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
        );
        assert_eq!(c.violations(&inner), Violations::FACING);
    }

    #[test]
    fn each_constraint_trips_alone() {
        let c = GraspConstraints::default();
        let g = |x: f32, y: f32, n2: P3| {
            PairGeometry::measure([0.0; 3], [-1.0, 0.0, 0.0], [x, y, 0.0], n2)
        };
        assert_eq!(
            c.violations(&g(0.01, 0.0, [1.0, 0.0, 0.0])),
            Violations::TOO_CLOSE
        );
        assert_eq!(
            c.violations(&g(0.09, 0.0, [1.0, 0.0, 0.0])),
            Violations::TOO_WIDE
        );
        assert_eq!(
            c.violations(&g(0.05, 0.012, [1.0, 0.0, 0.0])),
            Violations::LATERAL
        );
        let tilted = [20f32.to_radians().cos(), 20f32.to_radians().sin(), 0.0];
        assert_eq!(c.violations(&g(0.05, 0.0, tilted)), Violations::ANGLE);
    }

    #[test]
    fn inconsistent_ranges_are_rejected() {
        let bad = GraspConstraints {
            d_min: 0.09,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("Dmin"));
        let bad = GraspConstraints {
            max_lateral: 0.02,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        assert!(GraspConstraints::default().validate().is_ok());
    }

    /// A 75 mm can (axis z) gripped along the chord `y = offset`: each jaw's surface is the can's
    /// side within 15 mm of its contact, sampled every 0.5 mm.
    fn can_chord(offset: f32) -> (Violations, MechanicsGeometry) {
        let r = 0.0375f32;
        let x = (r * r - offset * offset).sqrt();
        let side = |sign: f32| -> Vec<(P3, P3)> {
            let c = [sign * x, offset, 0.0];
            let mut s = Vec::new();
            for i in 0..720 {
                let a = i as f32 / 720.0 * std::f32::consts::TAU;
                for k in -30..=30 {
                    let p = [r * a.cos(), r * a.sin(), k as f32 * 0.0005];
                    if norm(sub(p, c)) <= 0.015 {
                        s.push((p, [a.cos(), a.sin(), 0.0]));
                    }
                }
            }
            s
        };
        let (a, b) = (side(-1.0), side(1.0));
        ContactMechanics::default().evaluate([&a, &b], [-x, offset, 0.0], [x, offset, 0.0])
    }

    #[test]
    fn a_can_gripped_off_centre_rolls_off_the_pads_and_a_tilted_face_does_not() {
        // Through the axis the pads press at their centres.
        let (v, g) = can_chord(0.0);
        assert_eq!(v, Violations::NONE, "{g:?}");
        assert!(g.pad_offset.iter().all(|&o| o < 0.001), "{g:?}");
        // 14 mm off the axis the can's crest lies beyond the 10 mm pad: the pads press near their
        // rim (the 0.5 mm compliance region centred 8.1 mm out), within the cone (9°), on a
        // surface that turns 13° under the pad: a 2 mm slip or roll takes the contact off.
        let (v, g) = can_chord(0.014);
        assert_eq!(v, Violations::UNSTABLE, "{g:?}");
        assert!(g.pad_offset.iter().all(|&o| o > 0.008), "{g:?}");
        assert!(g.squeeze_deg.iter().all(|&a| a < 10.0), "{g:?}");
        assert!(g.pad_turn_deg.iter().all(|&a| a > 10.0), "{g:?}");
        // 5 mm off the axis the crest is well inside the pad.
        let (v, g) = can_chord(0.005);
        assert_eq!(v, Violations::NONE, "{g:?}");
        // Two flat faces, one tilted 15°: its pad presses at the rim too, but the face does not
        // turn under the pad (the squeeze turns the object flat against it).
        let tilt = 15f32.to_radians();
        let n1 = [-tilt.cos(), tilt.sin(), 0.0];
        let (t, u) = ([tilt.sin(), tilt.cos(), 0.0], [0.0, 0.0, 1.0]);
        let face = |origin: P3, n: P3, t: P3| -> Vec<(P3, P3)> {
            let mut s = Vec::new();
            for i in -30..=30 {
                for j in -30..=30 {
                    let p = add(
                        origin,
                        add(scale(t, i as f32 * 0.0005), scale(u, j as f32 * 0.0005)),
                    );
                    s.push((p, n));
                }
            }
            s
        };
        let a = face([0.0; 3], n1, t);
        let b = face([0.05, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let (v, g) = ContactMechanics::default().evaluate([&a, &b], [0.0; 3], [0.05, 0.0, 0.0]);
        assert_eq!(v, Violations::NONE, "{g:?}");
        assert!(g.pad_offset[0] > 0.008 && g.pad_turn_deg[0] < 1.0, "{g:?}");
    }
}
