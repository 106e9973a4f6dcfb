//! The grasp constraints of METHOD.md §1 (plus the "outward" check real objects need) as a value.
use crate::geometry::{angle_deg, dot, norm, normalize, scale, sub, P3};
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
    pub const ALL: [(Self, &'static str); 6] = [
        (Self::TOO_CLOSE, "too_close"),
        (Self::TOO_WIDE, "too_wide"),
        (Self::ANGLE, "angle"),
        (Self::LATERAL, "lateral"),
        (Self::FACING, "facing"),
        (Self::CURVATURE, "curvature"),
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
}
