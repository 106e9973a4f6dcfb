//! Is a predicted grasp physically valid on the true mesh? The cloud a detector sees is not the
//! object, so each grasp is re-checked against the mesh it was simulated from:
//! 1. the closing line through the grasp centre along the closing axis is cast on the mesh from
//!    jaws opened to the gripper's maximum ([`cast_closing_line_indexed`]): where the jaws really
//!    touch;
//! 2. the opening between those contacts must lie in the gripper's range;
//! 3. the gripper boxes at the detector's pose and opening must not touch the mesh
//!    ([`collides_with_mesh`]);
//! 4. the real contacts must be force-closed ([`force_closure`]): two point contacts with Coulomb
//!    friction hold iff the line between them lies inside both friction cones of half-angle
//!    atan(μ) around the inward mesh normals (no torsional friction, rigid bodies).
use crate::detect::gripper::Gripper;
use crate::detect::pipeline::Grasp;
use crate::geometry::{norm, normalize, P3};
use crate::mechanics::contacts::cast_closing_line_indexed;
use crate::mechanics::{antipodal_angle_deg, collides_with_mesh, force_closure, MeshIndex};
use crate::Result;
use serde::Serialize;

/// Friction coefficients of the sweep; 0.5 is the headline value, 0.3 a slippery object (the
/// physical-quality target is set there too).
pub const FRICTION_SWEEP: [f32; 5] = [0.2, 0.3, 0.4, 0.5, 0.8];
/// The friction coefficient the headline numbers use.
pub const HEADLINE_MU: f32 = 0.5;

/// The outcome of the checks for one grasp.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhysicalCheck {
    /// Real contacts `(p1, n1, p2, n2)` with outward mesh normals; `None` when the closing line
    /// misses the mesh.
    pub contacts: Option<(P3, P3, P3, P3)>,
    /// Distance between the real contacts (m).
    pub opening: Option<f32>,
    pub opening_ok: bool,
    pub collides: bool,
    /// The larger friction-cone angle of the real contacts (degrees).
    pub antipodal_angle_deg: Option<f32>,
}

impl PhysicalCheck {
    /// Valid for friction `mu`: contacts found, opening in range, no collision, force-closed.
    pub fn valid(&self, mu: f32) -> bool {
        self.failure(mu).is_none()
    }

    /// Why the grasp is invalid for friction `mu` (the first check it fails, in words for the
    /// report pages), or `None` when it is valid.
    pub fn failure(&self, mu: f32) -> Option<&'static str> {
        match self.contacts {
            None => Some("no contact"),
            Some(_) if self.collides => Some("collision"),
            Some(_) if !self.opening_ok => Some("opening out of range"),
            Some((p1, n1, p2, n2)) if !force_closure(p1, n1, p2, n2, mu) => {
                Some("outside the friction cone")
            }
            Some(_) => None,
        }
    }
}

/// Runs the checks of the module doc for `grasp` (rotation columns: approach, closing axis, …).
pub fn check_grasp(index: &MeshIndex, grasp: &Grasp, gripper: &Gripper) -> Result<PhysicalCheck> {
    let r = grasp.rotation;
    let axis = normalize([r[0][1], r[1][1], r[2][1]]);
    let contacts =
        cast_closing_line_indexed(index, grasp.position, axis, gripper.max_opening_m / 2.0)?;
    let collides = collides_with_mesh(index, grasp.position, r, grasp.width, gripper)?;
    let opening = contacts.map(|(p1, _, p2, _)| norm(crate::geometry::sub(p2, p1)));
    let opening_ok =
        opening.is_some_and(|w| w >= gripper.min_opening_m && w <= gripper.max_opening_m + 1e-5);
    Ok(PhysicalCheck {
        contacts,
        opening,
        opening_ok,
        collides,
        antipodal_angle_deg: contacts.map(|(p1, n1, p2, n2)| antipodal_angle_deg(p1, n1, p2, n2)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::primitives::box_mesh;

    fn grasp(position: P3, width: f32) -> Grasp {
        // Approach −z (from above), close along x.
        let rotation = [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]];
        Grasp {
            score: 0.9,
            position,
            rotation,
            quaternion: [0.0, 0.0, 0.0, 1.0],
            width,
            approach: [0.0, 0.0, -1.0],
            contacts: [[0.0; 3]; 2],
            contact_normals: [[0.0; 3]; 2],
            contacts_observed: [true; 2],
            cluster: None,
            gripper_unobserved_fraction: None,
        }
    }

    #[test]
    fn box_side_grasp_is_valid_and_misses_are_not() {
        let idx = MeshIndex::new(&box_mesh([0.0; 3], [0.025, 0.04, 0.04])).unwrap();
        let g = Gripper::load("piper").unwrap();
        // Just below the top face, across the 50 mm: fingers outside the faces, palm above the box.
        let c = check_grasp(&idx, &grasp([0.0, 0.0, 0.035], 0.05), &g).unwrap();
        assert!((c.opening.unwrap() - 0.05).abs() < 1e-5);
        assert!(!c.collides);
        assert!(FRICTION_SWEEP.iter().all(|&mu| c.valid(mu)));
        // Too narrow an opening: the fingers cut the faces.
        let narrow = check_grasp(&idx, &grasp([0.0, 0.0, 0.035], 0.03), &g).unwrap();
        assert!(narrow.collides && !narrow.valid(0.8));
        assert_eq!(narrow.failure(0.8), Some("collision"));
        assert_eq!(c.failure(0.5), None);
        // Beside the box: nothing to close on.
        let miss = check_grasp(&idx, &grasp([0.0, 0.2, 0.035], 0.05), &g).unwrap();
        assert!(miss.contacts.is_none() && !miss.valid(0.8));
        assert_eq!(miss.failure(0.8), Some("no contact"));
        // The closing axis turned 30° about the approach: the closing line meets the faces
        // outside a μ = 0.2 cone (11.3°) but inside a μ = 0.8 one (38.7°); at 70 mm the fingers
        // clear the box.
        let (s30, c30) = (0.5f32, 0.75f32.sqrt());
        let mut tilted = grasp([0.0, 0.0, 0.035], 0.07);
        tilted.rotation = [[0.0, c30, s30], [0.0, s30, -c30], [-1.0, 0.0, 0.0]];
        let t = check_grasp(&idx, &tilted, &g).unwrap();
        assert!(t.contacts.is_some() && !t.collides && t.opening_ok, "{t:?}");
        assert_eq!(t.failure(0.2), Some("outside the friction cone"));
        assert_eq!(t.failure(0.8), None);
    }
}
