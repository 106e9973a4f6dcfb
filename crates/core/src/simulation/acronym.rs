//! ACRONYM's grasps in our trial: a Panda pose (gripper → mesh; +z approach, fingers closing
//! along x, fingertips at z = 0.112 m) becomes our grasp frame (x approach, y closing) with the
//! jaws fully open (80 mm), so FleX's labels can be compared with our simulated outcomes.
use super::trial::SimGrasp;
use crate::datasets::acronym::{acronym_grasp_to_contacts_indexed, PANDA_MAX_OPENING};
use crate::detect::pose::{CLEARANCE, TIP_BEYOND_CONTACTS};
use crate::mechanics::{antipodal_angle_deg, MeshIndex};
use crate::Result;

/// Fingertips of the Panda hand along its approach axis (`acronym_tools`' gripper marker).
pub const PANDA_FINGERTIP_Z: f32 = 0.112;

/// The ACRONYM pose as a [`SimGrasp`] opened to the Panda's 80 mm.
pub fn acronym_sim_grasp(t: &[[f32; 4]; 4]) -> SimGrasp {
    let col = |c: usize| [t[0][c], t[1][c], t[2][c]];
    let (x, y, z) = (col(0), col(1), col(2));
    let d = PANDA_FINGERTIP_Z - TIP_BEYOND_CONTACTS;
    let position = std::array::from_fn(|k| t[k][3] + z[k] * d);
    // Our columns: approach = ACRONYM z, closing = ACRONYM x, binormal = z × x = ACRONYM y.
    let rotation = std::array::from_fn(|r| [z[r], x[r], y[r]]);
    SimGrasp {
        position,
        rotation,
        width: PANDA_MAX_OPENING - 2.0 * CLEARANCE,
    }
}

/// Per grasp: `cos` of the friction-cone angle at the mesh contacts of the closing line (the
/// two-point force-closure check as a score: force-closed at μ iff ≥ cos(atan μ)); `None` when
/// the closing line misses the mesh.
pub fn force_closure_scores(
    index: &MeshIndex,
    transforms: &[[[f32; 4]; 4]],
) -> Result<Vec<Option<f32>>> {
    transforms
        .iter()
        .map(|t| {
            Ok(
                acronym_grasp_to_contacts_indexed(index, *t, PANDA_MAX_OPENING)?
                    .map(|(p1, n1, p2, n2)| antipodal_angle_deg(p1, n1, p2, n2).to_radians().cos()),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panda_pose_maps_to_our_frame() {
        // Identity: approach +z, closing x; the grasp centre 102 mm up the approach.
        let t = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let g = acronym_sim_grasp(&t);
        assert!((g.position[2] - 0.102).abs() < 1e-6);
        assert_eq!(
            g.rotation,
            [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]
        );
        assert!(crate::simulation::rigid_rotation(&g.rotation).is_ok());
    }
}
