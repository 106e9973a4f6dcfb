//! PLY: loading clouds and meshes with `ply-rs-bw`, and the one ASCII PLY writer of the project
//! (fused clouds, grasp markers).
use std::fmt::Write as _;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use ply_rs_bw::ply::{BeginList, Property, PropertyAccess, PropertyAccessResult};

use super::{check_finite, check_mesh, check_point_count, ferr, one_line};
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use crate::geometry::{normalize, P3};
use crate::mesh::TriMesh;

/// What a PLY file holds: a mesh when it has faces, otherwise a point cloud.
#[derive(Clone, Debug, PartialEq)]
pub enum Loaded {
    Cloud(PointCloud),
    Mesh(TriMesh),
}

/// A vertex as the parser fills it: the crate's typed path ([`PropertyAccess`]) instead of its
/// per-element hash map, which took ~1 µs and ~400 bytes per point (`benches/detect.rs`, parse).
#[derive(Default)]
struct PlyVertex {
    /// x y z nx ny nz.
    values: [f32; 6],
    /// A non-numeric (list) value in one of those properties.
    not_a_number: Option<&'static str>,
}

impl PlyVertex {
    fn slot(name: &str) -> Option<(usize, &'static str)> {
        ["x", "y", "z", "nx", "ny", "nz"]
            .into_iter()
            .enumerate()
            .find(|(_, k)| *k == name)
    }
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        Self::default()
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        let Some((slot, key)) = Self::slot(name) else {
            return PropertyAccessResult::Ignored;
        };
        match property.to_f32_lossy() {
            Some(v) => self.values[slot] = v,
            None => self.not_a_number = Some(key),
        }
        PropertyAccessResult::Set
    }
    fn set_float(&mut self, name: &str, v: f32) -> PropertyAccessResult {
        match Self::slot(name) {
            Some((slot, _)) => {
                self.values[slot] = v;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::Ignored,
        }
    }
}

/// A face's vertex indices, from `vertex_indices` or `vertex_index` of any integer type.
#[derive(Default)]
struct PlyFace {
    indices: Vec<u32>,
    /// The list held something other than non-negative integers.
    bad: bool,
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        Self::default()
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if !is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        match property.to_u32_list() {
            Some(v) => self.indices = v,
            None => self.bad = true,
        }
        PropertyAccessResult::Set
    }
    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if is_index_list(name) {
            BeginList::Fill(&mut self.indices)
        } else {
            BeginList::UseSetter
        }
    }
}

/// Loads a PLY file (ascii, binary little or big endian) with `ply-rs-bw`, streamed from the file
/// into typed vertices and faces.
///
/// Reads `vertex` elements `x y z` (any numeric type) and, when all three are present,
/// `nx ny nz`. A `face` element with at least one face (list property `vertex_indices` or
/// `vertex_index`; polygons are fan-triangulated) makes the file a [`Loaded::Mesh`]; otherwise it is
/// a [`Loaded::Cloud`] (with normals when present, no viewpoints).
pub fn load_ply(path: impl AsRef<Path>) -> Result<Loaded> {
    use ply_rs_bw::parser::{Parser, Reader};
    use ply_rs_bw::ply::DefaultElement;

    let path = path.as_ref();
    let file = File::open(path).map_err(|e| CoreError::io(path, "cannot read file", e))?;
    let mut reader = Reader::new(BufReader::with_capacity(1 << 20, file));
    let malformed = |e: ply_rs_bw::parser::ParseError| {
        ferr(path, format!("malformed or truncated PLY: {}", one_line(e)))
    };
    let vertex_parser = Parser::<PlyVertex>::new();
    let header = vertex_parser.read_header(&mut reader).map_err(malformed)?;
    let vdef = header
        .elements
        .get("vertex")
        .ok_or_else(|| ferr(path, "PLY has no 'vertex' element"))?;
    for p in ["x", "y", "z"] {
        if !vdef.properties.contains_key(p) {
            return Err(ferr(
                path,
                format!("PLY vertex element has no '{p}' property"),
            ));
        }
    }
    check_point_count(path, vdef.count)?;
    let has_normals = ["nx", "ny", "nz"]
        .iter()
        .all(|p| vdef.properties.contains_key(*p));
    let mut verts: Vec<PlyVertex> = Vec::new();
    let mut faces: Vec<PlyFace> = Vec::new();
    let mut face_key = None;
    // Elements are stored one after another in header order; the others are read and dropped.
    for (name, def) in &header.elements {
        match name.as_str() {
            "vertex" => {
                verts = vertex_parser
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(malformed)?
            }
            "face" => {
                face_key = ["vertex_indices", "vertex_index"]
                    .into_iter()
                    .find(|k| def.properties.contains_key(*k));
                faces = Parser::<PlyFace>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(malformed)?
            }
            _ => {
                Parser::<DefaultElement>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(malformed)?;
            }
        }
    }
    if verts.is_empty() {
        return Err(ferr(path, "empty point cloud: PLY has 0 vertices"));
    }
    if let Some((i, key)) = verts
        .iter()
        .enumerate()
        .find_map(|(i, v)| v.not_a_number.map(|k| (i, k)))
    {
        return Err(ferr(
            path,
            format!("vertex {i}: property '{key}' is missing or not a number"),
        ));
    }
    let points: Vec<P3> = verts
        .iter()
        .map(|v| [v.values[0], v.values[1], v.values[2]])
        .collect();
    let normals: Vec<P3> = if has_normals {
        verts
            .iter()
            .map(|v| [v.values[3], v.values[4], v.values[5]])
            .collect()
    } else {
        Vec::new()
    };
    drop(verts);
    check_finite(path, "vertex coordinate", &points)?;

    // Faces.
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    if !faces.is_empty() {
        let key = face_key.ok_or_else(|| {
            ferr(
                path,
                "PLY face element has no 'vertex_indices' or 'vertex_index' list",
            )
        })?;
        triangles.reserve(faces.len());
        for (i, f) in faces.iter().enumerate() {
            if f.bad {
                return Err(ferr(
                    path,
                    format!("face {i}: '{key}' is not a list of non-negative integers"),
                ));
            }
            let idx = &f.indices;
            if idx.len() < 3 {
                return Err(ferr(
                    path,
                    format!("face {i} has {} vertices (need 3 or more)", idx.len()),
                ));
            }
            for j in 1..idx.len() - 1 {
                triangles.push([idx[0], idx[j], idx[j + 1]]);
            }
        }
    }

    if triangles.is_empty() {
        let normals = if has_normals {
            check_finite(path, "normal", &normals)?;
            Some(normals.into_iter().map(normalize).collect())
        } else {
            None
        };
        Ok(Loaded::Cloud(PointCloud {
            points,
            normals,
            viewpoints: Vec::new(),
        }))
    } else {
        let mesh = TriMesh {
            vertices: points,
            triangles,
        };
        check_mesh(path, &mesh)?;
        Ok(Loaded::Mesh(mesh))
    }
}

/// An ASCII PLY of `points` (`x y z` as float, shortest round-trip formatting), with a
/// `red green blue` uchar colour per point when `colours` is given (it must be as long as
/// `points`) and a `comment` header line when `comment` is not empty.
pub fn encode_ply_ascii(comment: &str, points: &[P3], colours: Option<&[[u8; 3]]>) -> Vec<u8> {
    if let Some(c) = colours {
        assert_eq!(c.len(), points.len(), "one colour per point");
    }
    let mut s = String::with_capacity(points.len() * if colours.is_some() { 40 } else { 30 });
    s.push_str("ply\nformat ascii 1.0\n");
    if !comment.is_empty() {
        let _ = writeln!(s, "comment {comment}");
    }
    let _ = write!(
        s,
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        points.len()
    );
    if colours.is_some() {
        s.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    s.push_str("end_header\n");
    for (i, p) in points.iter().enumerate() {
        match colours {
            Some(c) => {
                let c = c[i];
                let _ = writeln!(s, "{} {} {} {} {} {}", p[0], p[1], p[2], c[0], c[1], c[2]);
            }
            None => {
                let _ = writeln!(s, "{} {} {}", p[0], p[1], p[2]);
            }
        }
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::tests::{assert_err, data, sorted_extents, tmp, write};
    use crate::cloud::io::{load_mesh, Units, MAX_POINTS};

    /// A file declaring more points than the supported range is refused from its header, before
    /// any payload is read (the file holds no payload at all).
    #[test]
    fn too_many_points_is_refused_from_the_header() {
        let dir = tmp();
        let header = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\n\
             property float x\nproperty float y\nproperty float z\nend_header\n",
            MAX_POINTS + 1
        );
        let p = write(&dir, "huge.ply", header.as_bytes());
        assert_err(load_ply(&p).map(|_| ()), &["huge.ply", "supported", "crop"]);
    }

    #[test]
    fn written_ply_reads_back() {
        let dir = tmp();
        let pts = [[0.5, -1.0, 2.25], [0.0, 0.1, 3.0]];
        let plain = encode_ply_ascii("a comment", &pts, None);
        let text = String::from_utf8(plain.clone()).unwrap();
        assert!(text.starts_with("ply\nformat ascii 1.0\ncomment a comment\nelement vertex 2\n"));
        match load_ply(write(&dir, "plain.ply", &plain)).unwrap() {
            Loaded::Cloud(c) => assert_eq!(c.points, pts.to_vec()),
            _ => panic!("cloud expected"),
        }
        let coloured = encode_ply_ascii("", &pts, Some(&[[1, 2, 3], [255, 0, 40]]));
        let text = String::from_utf8(coloured.clone()).unwrap();
        assert!(text
            .ends_with("property uchar blue\nend_header\n0.5 -1 2.25 1 2 3\n0 0.1 3 255 0 40\n"));
        match load_ply(write(&dir, "coloured.ply", &coloured)).unwrap() {
            Loaded::Cloud(c) => assert_eq!(c.points, pts.to_vec()),
            _ => panic!("cloud expected"),
        }
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn ply_ycb_meshes() {
        for name in ["003_cracker_box", "013_apple", "048_hammer"] {
            let m = match load_ply(data(&format!("meshes/ycb/{name}.ply"))).unwrap() {
                Loaded::Mesh(m) => m,
                Loaded::Cloud(_) => panic!("{name} should be a mesh"),
            };
            assert_eq!(m.vertices.len(), 8194, "{name}");
            assert_eq!(m.triangles.len(), 16384, "{name}");
        }
        let m = load_mesh(data("meshes/ycb/003_cracker_box.ply"), Units::Auto).unwrap();
        let e = sorted_extents(&m.vertices);
        assert!(
            (e[0] - 0.072).abs() < 0.003 && (e[2] - 0.213).abs() < 0.003,
            "{e:?}"
        );
    }

    const PLY_OK: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

    #[test]
    fn ply_ok_binary_and_cloud() {
        let dir = tmp();
        // The same triangle as binary big and little endian.
        for (fmt, be) in [("binary_big_endian", true), ("binary_little_endian", false)] {
            let mut b = format!("ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar int vertex_index\nend_header\n").into_bytes();
            let verts: [[f32; 6]; 3] = [
                [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                [0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            ];
            for v in verts.iter().flatten() {
                b.extend(if be { v.to_be_bytes() } else { v.to_le_bytes() });
            }
            b.push(3);
            for i in 0..3i32 {
                b.extend(if be { i.to_be_bytes() } else { i.to_le_bytes() });
            }
            let p = write(&dir, &format!("{fmt}.ply"), &b);
            match load_ply(&p).unwrap() {
                Loaded::Mesh(m) => {
                    assert_eq!(m.vertices[1], [1.0, 0.0, 0.0]);
                    assert_eq!(m.triangles, vec![[0, 1, 2]]);
                }
                _ => panic!("mesh expected"),
            }
            // Truncated binary.
            let p = write(&dir, &format!("trunc_{fmt}.ply"), &b[..b.len() - 7]);
            assert_err(load_ply(&p), &[&format!("trunc_{fmt}.ply")]);
        }
        // A cloud with normals (no faces), and a quad that is fan-triangulated.
        let p = write(&dir, "cloud.ply", b"ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n0 0 0 0 0 2\n1 1 1 0 3 0\n");
        match load_ply(&p).unwrap() {
            Loaded::Cloud(c) => {
                assert_eq!(c.points.len(), 2);
                assert_eq!(c.normals.unwrap(), vec![[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]);
            }
            _ => panic!("cloud expected"),
        }
        let quad = PLY_OK
            .replace("element vertex 3", "element vertex 4")
            .replace("0 1 0\n3 0 1 2", "0 1 0\n1 1 0\n4 0 1 3 2");
        let p = write(&dir, "quad.ply", quad.as_bytes());
        match load_ply(&p).unwrap() {
            Loaded::Mesh(m) => assert_eq!(m.triangles, vec![[0, 1, 3], [0, 3, 2]]),
            _ => panic!(),
        }
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn bad_ply_inputs() {
        let dir = tmp();
        let ok = write(&dir, "ok.ply", PLY_OK.as_bytes());
        assert!(load_ply(&ok).is_ok());
        // 1. truncated (a real YCB file cut in half)
        let ycb = std::fs::read(data("meshes/ycb/013_apple.ply")).unwrap();
        let p = write(&dir, "trunc.ply", &ycb[..ycb.len() / 2]);
        assert_err(load_ply(&p), &["trunc.ply", "truncated"]);
        assert!(!load_ply(&p).unwrap_err().to_string().contains('\n'));
        // 2. wrong header (not a PLY)
        let p = write(&dir, "notply.ply", b"plx\nformat ascii 1.0\nend_header\n");
        assert_err(load_ply(&p), &["notply.ply", "PLY"]);
        // 3. header cut before end_header
        let p = write(
            &dir,
            "noend.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
        );
        assert_err(load_ply(&p), &["noend.ply"]);
        // 4. NaN vertex (ascii: ply-rs rejects the token itself)
        let p = write(
            &dir,
            "nan.ply",
            PLY_OK.replace("1 0 0\n", "nan 0 0\n").as_bytes(),
        );
        assert_err(load_ply(&p), &["nan.ply"]);
        // 5. NaN / infinite vertex in a binary mesh and cloud
        for (name, bad, faces) in [
            ("nan_bin.ply", f32::NAN, true),
            ("inf_bin.ply", f32::INFINITY, false),
        ] {
            let mut b = format!(
                "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n{}end_header\n",
                if faces { "element face 1\nproperty list uchar int vertex_indices\n" } else { "" }
            )
            .into_bytes();
            for v in [0.0f32, 0.0, 0.0, 1.0, bad, 0.0, 0.0, 1.0, 0.0] {
                b.extend(v.to_le_bytes());
            }
            if faces {
                b.push(3);
                for i in 0..3i32 {
                    b.extend(i.to_le_bytes());
                }
            }
            let p = write(&dir, name, &b);
            assert_err(load_ply(&p), &[name, "non-finite", "index 1"]);
        }
        // 6. empty PLY (0 vertices)
        let p = write(&dir, "empty.ply", b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
        assert_err(load_ply(&p), &["empty.ply", "empty"]);
        // 7. no z property
        let p = write(&dir, "noz.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n");
        assert_err(load_ply(&p), &["noz.ply", "'z'"]);
        // 8. face index out of range
        let p = write(
            &dir,
            "range.ply",
            PLY_OK.replace("3 0 1 2", "3 0 1 7").as_bytes(),
        );
        assert_err(load_ply(&p), &["range.ply", "out of range"]);
        // 9. a face with 2 vertices
        let p = write(
            &dir,
            "twoface.ply",
            PLY_OK.replace("3 0 1 2", "2 0 1").as_bytes(),
        );
        assert_err(load_ply(&p), &["twoface.ply", "face 0"]);
        // 10. garbage in a vertex line
        let p = write(
            &dir,
            "garbage.ply",
            PLY_OK.replace("1 0 0\n", "1 abc 0\n").as_bytes(),
        );
        assert_err(load_ply(&p), &["garbage.ply"]);
        // 11. a PLY cloud is not a mesh
        let p = write(&dir, "cloud.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n");
        assert_err(load_mesh(&p, Units::Metres), &["cloud.ply", "no faces"]);
    }
}
