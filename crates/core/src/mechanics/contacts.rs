//! Where parallel jaws really touch a mesh: cast the closing line from both jaws inward and take
//! the first surface each jaw meets (the outermost contacts), with the outward normals there.
use super::mesh_index::MeshIndex;
use crate::error::{CoreError, Result};
use crate::geometry::{add, dot, norm, scale, P3};
use crate::mesh::TriMesh;

/// `(p1, n1, p2, n2)`: contact points and outward unit normals. `p1` is the contact of the jaw
/// on the −axis side, `p2` of the jaw on the +axis side.
pub type Contacts = (P3, P3, P3, P3);

/// Contacts of jaws that start at `centre ± max_half_width·axis` and close along the line through
/// `centre`. Each jaw may sweep the whole opening (an object off-centre is pushed, not missed).
/// `None` when the line misses the mesh inside the opening. `axis` must be (near) unit length.
pub fn cast_closing_line(
    mesh: &TriMesh,
    centre: P3,
    axis: P3,
    max_half_width: f32,
) -> Result<Option<Contacts>> {
    cast_closing_line_indexed(&MeshIndex::new(mesh)?, centre, axis, max_half_width)
}

/// [`cast_closing_line`] on a prebuilt index (many grasps on one mesh).
pub fn cast_closing_line_indexed(
    index: &MeshIndex,
    centre: P3,
    axis: P3,
    max_half_width: f32,
) -> Result<Option<Contacts>> {
    if centre.iter().chain(&axis).any(|v| !v.is_finite()) {
        return Err(CoreError::Input(
            "closing line: centre and axis must be finite".into(),
        ));
    }
    if (norm(axis) - 1.0).abs() > 1e-3 {
        return Err(CoreError::Input(format!(
            "closing line: axis must be unit length, got {}",
            norm(axis)
        )));
    }
    if !(max_half_width.is_finite() && max_half_width > 0.0) {
        return Err(CoreError::Input(
            "closing line: max_half_width must be finite and > 0".into(),
        ));
    }
    let span = 2.0 * max_half_width;
    let start_neg = add(centre, scale(axis, -max_half_width));
    let start_pos = add(centre, scale(axis, max_half_width));
    let Some(h1) = index.ray(start_neg, axis, span) else {
        return Ok(None);
    };
    let Some(h2) = index.ray(start_pos, scale(axis, -1.0), span) else {
        return Ok(None);
    };
    // On a consistent surface the −side contact never lies beyond the +side one; if rounding
    // says otherwise the line only grazed the mesh.
    if dot(h1.point, axis) > dot(h2.point, axis) + 1e-6 {
        return Ok(None);
    }
    Ok(Some((h1.point, h1.normal, h2.point, h2.normal)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::sub;
    use crate::mechanics::primitives::{box_mesh, icosphere};

    #[test]
    fn box_contacts_are_its_faces() {
        let b = box_mesh([0.1, 0.0, 0.0], [0.025, 0.04, 0.06]);
        let (p1, n1, p2, n2) = cast_closing_line(&b, [0.1, 0.01, 0.0], [1.0, 0.0, 0.0], 0.06)
            .unwrap()
            .unwrap();
        assert!((norm(sub(p2, p1)) - 0.05).abs() < 1e-6);
        assert!((p1[0] - 0.075).abs() < 1e-6 && (p2[0] - 0.125).abs() < 1e-6);
        assert!((n1[0] + 1.0).abs() < 1e-6 && (n2[0] - 1.0).abs() < 1e-6);
        // Reversing the axis swaps the jaws.
        let (q1, m1, _, _) = cast_closing_line(&b, [0.1, 0.01, 0.0], [-1.0, 0.0, 0.0], 0.06)
            .unwrap()
            .unwrap();
        assert_eq!((q1, m1), (p2, n2));
    }

    #[test]
    fn off_centre_object_is_still_found_and_misses_are_none() {
        let b = box_mesh([0.03, 0.0, 0.0], [0.01; 3]);
        let c = cast_closing_line(&b, [0.0; 3], [1.0, 0.0, 0.0], 0.05)
            .unwrap()
            .unwrap();
        assert!((c.0[0] - 0.02).abs() < 1e-6 && (c.2[0] - 0.04).abs() < 1e-6);
        assert!(
            cast_closing_line(&b, [0.0, 0.5, 0.0], [1.0, 0.0, 0.0], 0.05)
                .unwrap()
                .is_none()
        );
        // Too narrow an opening to reach the object.
        assert!(
            cast_closing_line(&b, [-0.1, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05)
                .unwrap()
                .is_none()
        );
        assert!(cast_closing_line(&b, [0.0; 3], [0.0; 3], 0.05).is_err());
        assert!(cast_closing_line(&b, [0.0; 3], [1.0, 0.0, 0.0], -1.0).is_err());
    }

    #[test]
    fn sphere_diameter() {
        let s = icosphere([0.0; 3], 0.1, 3);
        let (p1, n1, p2, n2) = cast_closing_line(&s, [0.0; 3], [0.0, 1.0, 0.0], 0.2)
            .unwrap()
            .unwrap();
        assert!((norm(sub(p2, p1)) - 0.2).abs() < 2e-3);
        assert!(n1[1] < -0.99 && n2[1] > 0.99);
    }
}
