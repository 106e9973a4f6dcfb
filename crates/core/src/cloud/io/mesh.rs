//! Meshes: OBJ with `tobj`, STL with `stl_io`, and area-uniform sampling of a mesh's surface.
use std::io::Cursor;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{check_mesh, ferr, one_line, read_bytes};
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use crate::geometry::{add, cross, dot, norm, normalize, scale, sub};
use crate::mesh::TriMesh;

/// Loads an OBJ mesh with `tobj` (polygons triangulated; points and lines ignored; all models of
/// the file merged into one mesh).
pub fn load_obj(path: impl AsRef<Path>) -> Result<TriMesh> {
    let path = path.as_ref();
    if !path.is_file() {
        return Err(ferr(path, "cannot read file: not found or not a file"));
    }
    let opts = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, _materials) =
        tobj::load_obj(path, &opts).map_err(|e| CoreError::parse(path, "malformed OBJ", e))?;
    let mut mesh = TriMesh::default();
    for m in &models {
        let base = mesh.vertices.len();
        let pos = &m.mesh.positions;
        if pos.len() % 3 != 0 {
            return Err(ferr(
                path,
                format!(
                    "malformed OBJ: model '{}' positions not a multiple of 3",
                    m.name
                ),
            ));
        }
        mesh.vertices
            .extend(pos.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        let idx = &m.mesh.indices;
        if idx.len() % 3 != 0 {
            return Err(ferr(
                path,
                format!("malformed OBJ: model '{}' has a non-triangle face", m.name),
            ));
        }
        for t in idx.chunks_exact(3) {
            let off = |v: u32| -> Result<u32> {
                u32::try_from(base + v as usize).map_err(|_| ferr(path, "OBJ too large"))
            };
            mesh.triangles.push([off(t[0])?, off(t[1])?, off(t[2])?]);
        }
    }
    if mesh.triangles.is_empty() {
        return Err(ferr(path, "OBJ has no faces"));
    }
    check_mesh(path, &mesh)?;
    Ok(mesh)
}

/// Loads an STL mesh (ascii or binary) with `stl_io` (identical vertices are merged).
pub fn load_stl(path: impl AsRef<Path>) -> Result<TriMesh> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    let is_ascii = bytes.starts_with(b"solid") && !looks_like_binary_stl(&bytes);
    if !is_ascii {
        // Binary: 80-byte header, u32 count, 50 bytes per triangle. stl_io would report a short
        // file as a bare "unexpected end of file"; say what is missing.
        if bytes.len() < 84 {
            return Err(ferr(
                path,
                format!(
                    "truncated STL: {} bytes, a binary STL header is 84",
                    bytes.len()
                ),
            ));
        }
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        let need = 84 + 50 * count;
        if (bytes.len() as u64) < need {
            return Err(ferr(
                path,
                format!(
                    "truncated STL: header says {count} triangles ({need} bytes), file has {}",
                    bytes.len()
                ),
            ));
        }
    }
    let mut cur = Cursor::new(&bytes[..]);
    let im = stl_io::read_stl(&mut cur)
        .map_err(|e| ferr(path, format!("malformed or truncated STL: {}", one_line(e))))?;
    if im.faces.is_empty() {
        return Err(ferr(path, "empty STL: 0 triangles"));
    }
    let n = im.vertices.len();
    let mut mesh = TriMesh {
        vertices: im.vertices.iter().map(|v| v.0).collect(),
        triangles: Vec::with_capacity(im.faces.len()),
    };
    for (i, f) in im.faces.iter().enumerate() {
        let mut t = [0u32; 3];
        for k in 0..3 {
            let v = f.vertices[k];
            if v >= n {
                return Err(ferr(
                    path,
                    format!("face {i} has vertex index out of range"),
                ));
            }
            t[k] = v as u32;
        }
        mesh.triangles.push(t);
    }
    check_mesh(path, &mesh)?;
    Ok(mesh)
}

/// A binary STL may also start with "solid"; it is binary when its size matches its count.
fn looks_like_binary_stl(bytes: &[u8]) -> bool {
    bytes.len() >= 84 && {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        bytes.len() as u64 == 84 + 50 * count
    }
}

// ---------------------------------------------------------------------------------------------
// Mesh sampling

/// Signed volume of a closed mesh (positive when its triangles wind counter-clockwise seen from
/// outside). Indices must be in range.
fn signed_volume(mesh: &TriMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            dot(a, cross(b, c)) as f64 / 6.0
        })
        .sum()
}

/// Area-weighted uniform samples on the surface of `mesh`, deterministic per `seed`
/// (`ChaCha8Rng`). Each point carries its triangle's winding normal, flipped for every triangle
/// when the mesh's signed volume is negative, so a closed mesh gets outward normals. Viewpoints are
/// empty. Errors for `count == 0`, a mesh without vertices or faces, non-finite vertices,
/// out-of-range indices, or zero total area.
pub fn sample_mesh(mesh: &TriMesh, count: usize, seed: u64) -> Result<PointCloud> {
    if count == 0 {
        return Err(CoreError::Input(
            "sample_mesh: sample count must be > 0".into(),
        ));
    }
    mesh.validate()
        .map_err(|problem| CoreError::Input(format!("sample_mesh: {problem}")))?;
    let mut cum = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0f64;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        total += 0.5 * norm(cross(sub(b, a), sub(c, a))) as f64;
        cum.push(total);
    }
    if !(total > 0.0 && total.is_finite()) {
        return Err(CoreError::Input(
            "sample_mesh: mesh has zero total area".into(),
        ));
    }
    let sign = if signed_volume(mesh) < 0.0 { -1.0 } else { 1.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = Vec::with_capacity(count);
    let mut normals = Vec::with_capacity(count);
    for _ in 0..count {
        let r = rng.gen::<f64>() * total;
        let ti = cum.partition_point(|&c| c <= r).min(cum.len() - 1);
        let [a, b, c] = mesh.triangles[ti].map(|i| mesh.vertices[i as usize]);
        let (r1, r2): (f32, f32) = (rng.gen(), rng.gen());
        let s = r1.sqrt();
        let p = add(
            add(scale(a, 1.0 - s), scale(b, s * (1.0 - r2))),
            scale(c, s * r2),
        );
        points.push(p);
        normals.push(scale(normalize(cross(sub(b, a), sub(c, a))), sign));
    }
    Ok(PointCloud {
        points,
        normals: Some(normals),
        viewpoints: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::tests::{assert_err, data, sorted_extents, sphere, tmp, write};
    use crate::cloud::io::{load_cloud, load_mesh, LoadOptions, Units};

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn ply_acronym_mug_and_obj_stl() {
        let ply = load_mesh(data("grasps/acronym/Mug_scaled_metres.ply"), Units::Metres).unwrap();
        let obj = load_obj(data(
            "grasps/acronym/Mug_10f6e09036350e92b3f21f1137c3c347.obj",
        ))
        .unwrap();
        assert_eq!((obj.vertices.len(), obj.triangles.len()), (1167, 2334));
        assert_eq!(ply.triangles.len(), 2334);
        let e = sorted_extents(&ply.vertices);
        assert!(
            (e[0] - 0.076).abs() < 0.002 && (e[2] - 0.101).abs() < 0.002,
            "{e:?}"
        );
        let stl = load_stl(data("grasps/acronym/franka_gripper_collision_mesh.stl")).unwrap();
        assert!(stl.triangles.len() > 100 && !stl.vertices.is_empty());
        assert_eq!(stl.triangles.len(), (13284 - 84) / 50);
        let (c, _) = load_cloud(
            &data("grasps/acronym/franka_gripper_collision_mesh.stl"),
            &LoadOptions {
                mesh_samples: 500,
                seed: 3,
                units: Units::Metres,
            },
        )
        .unwrap();
        assert_eq!(c.points.len(), 500);
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn sample_sphere_normals_outward_and_deterministic() {
        // Octahedron subdivided and projected to a unit sphere.
        let mesh = sphere(3, false);
        let c = sample_mesh(&mesh, 3000, 7).unwrap();
        let ns = c.normals.as_ref().unwrap();
        assert!(c.viewpoints.is_empty());
        for (p, n) in c.points.iter().zip(ns) {
            assert!(dot(normalize(*p), *n) > 0.9, "{p:?} {n:?}");
            assert!(norm(*p) < 1.0 + 1e-4 && norm(*p) > 0.9);
        }
        assert_eq!(c, sample_mesh(&mesh, 3000, 7).unwrap());
        assert_ne!(c.points, sample_mesh(&mesh, 3000, 8).unwrap().points);
        // Inverted winding: still outward.
        let inv = sphere(3, true);
        let c = sample_mesh(&inv, 500, 1).unwrap();
        for (p, n) in c.points.iter().zip(c.normals.as_ref().unwrap()) {
            assert!(dot(normalize(*p), *n) > 0.9);
        }
        // Real YCB apple: normals point away from its centre.
        let apple = load_mesh(data("meshes/ycb/013_apple.ply"), Units::Metres).unwrap();
        let c = sample_mesh(&apple, 2000, 0).unwrap();
        let centre = crate::geometry::mean(apple.vertices.iter().copied());
        let outward = c
            .points
            .iter()
            .zip(c.normals.as_ref().unwrap())
            .filter(|(p, n)| dot(sub(**p, centre), **n) > 0.0)
            .count();
        assert!(outward > 1900, "{outward}");
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn bad_mesh_inputs() {
        let dir = tmp();
        // 37. sample_mesh: no faces, out-of-range index, zero area, zero count
        let no_faces = TriMesh {
            vertices: vec![[0.0; 3]; 3],
            triangles: vec![],
        };
        assert_err(sample_mesh(&no_faces, 10, 0), &["no faces"]);
        let oob = TriMesh {
            vertices: vec![[0.0; 3]; 3],
            triangles: vec![[0, 1, 3]],
        };
        assert_err(sample_mesh(&oob, 10, 0), &["out of range"]);
        let flat = TriMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        assert_err(sample_mesh(&flat, 10, 0), &["zero total area"]);
        let tri = TriMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        assert_err(sample_mesh(&tri, 0, 0), &["count"]);
        // 38. OBJ with no faces
        let p = write(&dir, "nofaces.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        assert_err(load_obj(&p), &["nofaces.obj", "no faces"]);
        // 39. OBJ with a bad index / garbage
        let p = write(&dir, "badidx.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
        assert_err(load_obj(&p), &["badidx.obj"]);
        let p = write(&dir, "nanv.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
        assert_err(load_obj(&p), &["nanv.obj"]);
        // 40. STL truncated (binary, real file cut)
        let stl = std::fs::read(data("grasps/acronym/franka_gripper_collision_mesh.stl")).unwrap();
        let p = write(&dir, "trunc.stl", &stl[..stl.len() - 30]);
        assert_err(load_stl(&p), &["trunc.stl", "truncated"]);
        let p = write(&dir, "tiny.stl", &stl[..40]);
        assert_err(load_stl(&p), &["tiny.stl", "truncated"]);
        // 41. ascii STL with a malformed facet
        let p = write(&dir, "bad_ascii.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\nendloop\nendfacet\nendsolid x\n");
        assert_err(load_stl(&p), &["bad_ascii.stl"]);
        // 42. STL with zero triangles
        let mut empty = vec![0u8; 80];
        empty.extend(0u32.to_le_bytes());
        let p = write(&dir, "empty.stl", &empty);
        assert_err(load_stl(&p), &["empty.stl", "0 triangles"]);
    }
}
