//! ACRONYM grasp labels (NVIDIA FleX simulation, Panda gripper): loading the converted `.npy`
//! arrays and mapping each gripper pose to the contacts its jaws make on the object mesh, so the
//! dataset's successes can be compared with our analytic checks.
//!
//! Gripper frame (`acronym_tools.create_gripper_marker`): origin at the Panda hand base, +z is
//! the approach direction, the fingers close along x; the grasp centre between the fingertips is
//! at about (0, 0, 0.10) m. Transforms are gripper-to-object-mesh, in metres, row-major.
use crate::error::{CoreError, Result};
use crate::geometry::{add, cross, dot, norm, scale, sub, P3};
use crate::mechanics::contacts::{cast_closing_line_indexed, Contacts};
use crate::mechanics::mesh_index::MeshIndex;
use crate::mesh::TriMesh;
use std::path::Path;

/// Grasp centre in the Panda gripper frame (finger centre lines span z = 0.066–0.112 m).
pub const ACRONYM_GRASP_CENTRE: P3 = [0.0, 0.0, 0.10];
/// Full Panda opening used by ACRONYM (`gripper/configuration` = 0.04 per finger).
pub const PANDA_MAX_OPENING: f32 = 0.08;

/// Contacts `(p1, n1, p2, n2)` of the jaws of a gripper at `transform` with the given full
/// `opening`, closing along the gripper x axis through the grasp centre; `p1` is on the −x side.
/// `None` when the closing line misses the mesh.
pub fn acronym_grasp_to_contacts(
    mesh: &TriMesh,
    transform: [[f32; 4]; 4],
    opening: f32,
) -> Result<Option<Contacts>> {
    acronym_grasp_to_contacts_indexed(&MeshIndex::new(mesh)?, transform, opening)
}

/// [`acronym_grasp_to_contacts`] on a prebuilt index (all grasps of one object).
pub fn acronym_grasp_to_contacts_indexed(
    index: &MeshIndex,
    transform: [[f32; 4]; 4],
    opening: f32,
) -> Result<Option<Contacts>> {
    validate_transform(&transform)?;
    if !(opening.is_finite() && opening > 0.0) {
        return Err(CoreError::Input("opening must be finite and > 0".into()));
    }
    let t = &transform;
    let col = |c: usize| [t[0][c], t[1][c], t[2][c]];
    let c = ACRONYM_GRASP_CENTRE;
    let centre = add(
        col(3),
        add(
            add(scale(col(0), c[0]), scale(col(1), c[1])),
            scale(col(2), c[2]),
        ),
    );
    // Re-normalise: the pose came from float64 and is only orthonormal to ~1e-7.
    let axis = scale(col(0), 1.0 / norm(col(0)));
    cast_closing_line_indexed(index, centre, axis, opening / 2.0)
}

/// A rigid transform: finite, orthonormal right-handed rotation, bottom row `0 0 0 1`.
fn validate_transform(t: &[[f32; 4]; 4]) -> Result<()> {
    if t.iter().flatten().any(|v| !v.is_finite()) {
        return Err(CoreError::Input("grasp transform is not finite".into()));
    }
    let col = |c: usize| [t[0][c], t[1][c], t[2][c]];
    let (x, y, z) = (col(0), col(1), col(2));
    let tol = 1e-3;
    let rigid = [x, y, z].iter().all(|&a| (norm(a) - 1.0).abs() < tol)
        && dot(x, y).abs() < tol
        && norm(sub(cross(x, y), z)) < 2.0 * tol;
    let bottom = (t[3][0].abs() + t[3][1].abs() + t[3][2].abs() + (t[3][3] - 1.0).abs()) < tol;
    if rigid && bottom {
        Ok(())
    } else {
        Err(CoreError::Input(
            "grasp transform is not a rigid transform".into(),
        ))
    }
}

fn open_npy(path: &Path) -> Result<npyz::NpyFile<std::io::Cursor<Vec<u8>>>> {
    let bytes = std::fs::read(path).map_err(|e| CoreError::file(path, e))?;
    crate::cloud::io::check_npy_header_length(path, &bytes)?;
    let npy =
        npyz::NpyFile::new(std::io::Cursor::new(bytes)).map_err(|e| CoreError::file(path, e))?;
    if npy.order() != npyz::Order::C {
        return Err(CoreError::file(
            path,
            "Fortran-ordered arrays are not supported",
        ));
    }
    Ok(npy)
}

/// Gripper-to-object poses and their success labels.
pub type LabelledGrasps = (Vec<[[f32; 4]; 4]>, Vec<bool>);

/// Reads the ACRONYM transforms (`(N, 4, 4)`, float64 or float32) and success labels (`(N,)`,
/// uint8, bool or int64; nonzero = success), e.g. `Mug_grasps_transforms.npy` and
/// `Mug_grasps_success.npy`. Counts and shapes must agree.
pub fn load_acronym_npy(
    transforms_path: impl AsRef<Path>,
    success_path: impl AsRef<Path>,
) -> Result<LabelledGrasps> {
    let (tp, sp) = (transforms_path.as_ref(), success_path.as_ref());
    let npy = open_npy(tp)?;
    let shape = npy.shape().to_vec();
    if shape.len() != 3 || shape[1] != 4 || shape[2] != 4 {
        return Err(CoreError::file(
            tp,
            format!("expected shape (N, 4, 4), got {shape:?}"),
        ));
    }
    let flat: Vec<f32> = match npy.try_data::<f64>() {
        Ok(r) => r
            .map(|v| v.map(|v| v as f32))
            .collect::<std::io::Result<_>>(),
        Err(npy) => match npy.try_data::<f32>() {
            Ok(r) => r.collect(),
            Err(npy) => {
                return Err(CoreError::file(
                    tp,
                    format!("expected float64 or float32, got {}", npy.dtype().descr()),
                ))
            }
        },
    }
    .map_err(|e| CoreError::file(tp, e))?;
    let transforms: Vec<[[f32; 4]; 4]> = flat
        .chunks_exact(16)
        .map(|c| std::array::from_fn(|r| std::array::from_fn(|k| c[r * 4 + k])))
        .collect();

    let npy = open_npy(sp)?;
    let n = shape[0];
    if npy.shape() != [n] {
        return Err(CoreError::file(
            sp,
            format!("expected shape ({n},), got {:?}", npy.shape()),
        ));
    }
    let success: Vec<bool> = match npy.try_data::<u8>() {
        Ok(r) => r.map(|v| v.map(|v| v != 0)).collect::<std::io::Result<_>>(),
        Err(npy) => match npy.try_data::<bool>() {
            Ok(r) => r.collect(),
            Err(npy) => match npy.try_data::<i64>() {
                Ok(r) => r.map(|v| v.map(|v| v != 0)).collect(),
                Err(npy) => {
                    return Err(CoreError::file(
                        sp,
                        format!("expected uint8, bool or int64, got {}", npy.dtype().descr()),
                    ))
                }
            },
        },
    }
    .map_err(|e| CoreError::file(sp, e))?;
    if transforms.len() != success.len() {
        return Err(CoreError::file(sp, "file is shorter than its header says"));
    }
    Ok((transforms, success))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::force_closure::force_closure;
    use crate::mechanics::primitives::box_mesh;

    #[test]
    fn hand_made_grasp_hits_the_box_faces() {
        let b = box_mesh([0.3, 0.1, -0.2], [0.03, 0.02, 0.04]);
        // Identity rotation: approach +z, close along x; put the grasp centre at the box centre.
        let t = [
            [1.0, 0.0, 0.0, 0.3],
            [0.0, 1.0, 0.0, 0.1],
            [0.0, 0.0, 1.0, -0.2 - 0.10],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let (p1, n1, p2, n2) = acronym_grasp_to_contacts(&b, t, PANDA_MAX_OPENING)
            .unwrap()
            .unwrap();
        assert!((p1[0] - 0.27).abs() < 1e-5 && (p2[0] - 0.33).abs() < 1e-5);
        assert!((p1[1] - 0.1).abs() < 1e-5 && (p1[2] + 0.2).abs() < 1e-5);
        assert!(n1[0] < -0.999 && n2[0] > 0.999);
        // Too narrow to reach both faces from outside is still found (jaws sweep the opening),
        // but a grasp beside the box is not.
        let mut beside = t;
        beside[1][3] = 0.3;
        assert!(acronym_grasp_to_contacts(&b, beside, PANDA_MAX_OPENING)
            .unwrap()
            .is_none());
        let mut shear = t;
        shear[0][1] = 0.5;
        assert!(acronym_grasp_to_contacts(&b, shear, PANDA_MAX_OPENING).is_err());
    }

    fn load_obj_scaled(path: &str, s: f32) -> TriMesh {
        let (models, _) = tobj::load_obj(path, &tobj::GPU_LOAD_OPTIONS).unwrap();
        let mut mesh = TriMesh::default();
        for m in models {
            let base = mesh.vertices.len() as u32;
            mesh.vertices.extend(
                m.mesh
                    .positions
                    .chunks_exact(3)
                    .map(|p| [p[0] * s, p[1] * s, p[2] * s]),
            );
            mesh.triangles.extend(
                m.mesh
                    .indices
                    .chunks_exact(3)
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
        }
        mesh
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn real_mug_successes_map_to_contacts() {
        let dir = crate::cloud::io::tests::data("grasps/acronym");
        let (t, ok) = load_acronym_npy(
            dir.join("Mug_grasps_transforms.npy"),
            dir.join("Mug_grasps_success.npy"),
        )
        .unwrap();
        assert_eq!(t.len(), 2000);
        assert_eq!(ok.iter().filter(|&&s| s).count(), 1290);
        let mesh = load_obj_scaled(
            &dir.join("Mug_10f6e09036350e92b3f21f1137c3c347.obj")
                .display()
                .to_string(),
            0.000_268_245_78,
        );
        let index = MeshIndex::new(&mesh).unwrap();
        let (mut hit, mut closed, mut total) = (0, 0, 0);
        for (tf, _) in t.iter().zip(&ok).filter(|(_, &s)| s) {
            total += 1;
            if let Some((p1, n1, p2, n2)) =
                acronym_grasp_to_contacts_indexed(&index, *tf, PANDA_MAX_OPENING).unwrap()
            {
                hit += 1;
                assert!(norm(sub(p2, p1)) <= PANDA_MAX_OPENING + 1e-4);
                closed += force_closure(p1, n1, p2, n2, 0.5) as usize;
            }
        }
        eprintln!("mug: {hit}/{total} successful grasps touch at two contacts, {closed} force-closed at μ = 0.5");
        assert!(2 * hit >= total, "{hit}/{total}");
        assert!(load_acronym_npy(
            dir.join("Mug_grasps_success.npy"),
            dir.join("Mug_grasps_success.npy")
        )
        .is_err());
        assert!(
            load_acronym_npy(dir.join("missing.npy"), dir.join("Mug_grasps_success.npy")).is_err()
        );
    }
}
