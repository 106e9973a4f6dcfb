//! Loading point clouds, meshes, depth images and camera intrinsics from files.
//!
//! Every parser here comes from a crate: PLY via `ply-rs-bw`, PCD (ascii, binary and
//! binary_compressed, including its LZF block) via `pcd-rs`, OBJ via `tobj`, STL via `stl_io`,
//! `.npy` via `npyz`, 16-bit PNG via `png` and the gqcnn `.intr` JSON via `serde_json`. This module
//! only checks what the crates return (shapes, counts, finite values, index ranges) and turns it
//! into [`PointCloud`] / [`TriMesh`].
//!
//! Every file error is a [`CoreError::File`] naming the file and the problem. Loaders reject a
//! missing or unreadable file, an empty result, a non-finite coordinate in unorganised data (the
//! message names the first bad point index), truncated or malformed data and wrong headers.
//! Organised data (an organised PCD, an `H×W×3` `.npy`, a depth image) marks missing pixels with
//! NaN (or 0 for depth), so those points are dropped instead.
//!
//! Viewpoints: a depth image and organised data are in the camera frame, so their viewpoint is the
//! origin. A PCD's `VIEWPOINT` translation is used unless it lies strictly inside the bounding box
//! of the points (then it is the default `0 0 0` of an object-centred cloud, not a sensor position,
//! and no viewpoint is recorded). PLY and `N×3` `.npy` clouds carry no sensor information, so
//! their viewpoints are empty.
use std::collections::HashMap;
use std::io::{BufReader, Cursor};
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::PointCloud;
use crate::error::{CoreError, Result};
use crate::geometry::{add, cross, dot, norm, normalize, scale, sub, P3};
use crate::mesh::TriMesh;

/// What a PLY file holds: a mesh when it has faces, otherwise a point cloud.
#[derive(Clone, Debug, PartialEq)]
pub enum Loaded {
    Cloud(PointCloud),
    Mesh(TriMesh),
}

/// Length unit of the numbers in a file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Units {
    Metres,
    /// Scale by 0.001.
    Millimetres,
    /// Millimetres when the bounding-box diagonal exceeds [`AUTO_MM_DIAGONAL`] (5 units): no
    /// graspable object is 5 m across, while most are more than 5 mm across.
    #[default]
    Auto,
}

/// A bounding-box diagonal above this (in file units) makes [`Units::Auto`] assume millimetres.
pub const AUTO_MM_DIAGONAL: f32 = 5.0;

/// Options of [`load_cloud`].
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// Surface samples drawn from a mesh file.
    pub mesh_samples: usize,
    /// Seed of the mesh sampler.
    pub seed: u64,
    pub units: Units,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            mesh_samples: 100_000,
            seed: 0,
            units: Units::Auto,
        }
    }
}

/// A 3×3 pinhole camera matrix `[[fx, s, cx], [0, fy, cy], [0, 0, 1]]` (pixels).
pub type Intrinsics = [[f32; 3]; 3];

// ---------------------------------------------------------------------------------------------
// Small helpers

fn ferr(path: &Path, msg: impl std::fmt::Display) -> CoreError {
    CoreError::file(path, msg)
}

/// A crate's multi-line error message on one line.
fn one_line(msg: impl std::fmt::Display) -> String {
    msg.to_string()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| ferr(path, format!("cannot read file: {e}")))
}

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default()
}

fn is_finite3(p: &P3) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// Error at the first non-finite point of unorganised data.
fn check_finite(path: &Path, what: &str, points: &[P3]) -> Result<()> {
    match points.iter().position(|p| !is_finite3(p)) {
        Some(i) => Err(ferr(
            path,
            format!("non-finite {what} at point index {i}: {:?}", points[i]),
        )),
        None => Ok(()),
    }
}

fn check_nonempty(path: &Path, points: &[P3], what: &str) -> Result<()> {
    if points.is_empty() {
        Err(ferr(path, format!("empty point cloud: {what}")))
    } else {
        Ok(())
    }
}

fn bbox(points: &[P3]) -> Option<(P3, P3)> {
    let mut it = points.iter().filter(|p| is_finite3(p));
    let first = *it.next()?;
    let (mut lo, mut hi) = (first, first);
    for p in it {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    Some((lo, hi))
}

fn bbox_diagonal(points: &[P3]) -> f32 {
    bbox(points)
        .map(|(lo, hi)| norm(sub(hi, lo)))
        .unwrap_or(0.0)
}

/// Validates a mesh read from `path`: vertices present and finite, indices in range.
fn check_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    if mesh.vertices.is_empty() {
        return Err(ferr(path, "mesh has no vertices"));
    }
    if mesh.triangles.is_empty() {
        return Err(ferr(path, "mesh has no faces"));
    }
    check_finite(path, "vertex coordinate", &mesh.vertices)?;
    let n = mesh.vertices.len();
    if let Some((i, t)) = mesh
        .triangles
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&v| v as usize >= n))
    {
        return Err(ferr(
            path,
            format!("face {i} has vertex index out of range ({t:?}, {n} vertices)"),
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// PLY

/// Loads a PLY file (ascii, binary little or big endian) with `ply-rs-bw`.
///
/// Reads `vertex` elements `x y z` (any numeric type) and, when all three are present,
/// `nx ny nz`. A `face` element with at least one face (list property `vertex_indices` or
/// `vertex_index`; polygons are fan-triangulated) makes the file a [`Loaded::Mesh`]; otherwise it is
/// a [`Loaded::Cloud`] (with normals when present, no viewpoints).
pub fn load_ply(path: impl AsRef<Path>) -> Result<Loaded> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};

    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    let parser = Parser::<DefaultElement>::new();
    let ply = parser
        .read_ply(&mut Cursor::new(&bytes[..]))
        .map_err(|e| ferr(path, format!("malformed or truncated PLY: {}", one_line(e))))?;

    let vdef = ply
        .header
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
    let has_normals = ["nx", "ny", "nz"]
        .iter()
        .all(|p| vdef.properties.contains_key(*p));
    let empty = Vec::new();
    let verts = ply.payload.get("vertex").unwrap_or(&empty);
    if verts.is_empty() {
        return Err(ferr(path, "empty point cloud: PLY has 0 vertices"));
    }

    let scalar = |e: &DefaultElement, key: &str, i: usize| -> Result<f32> {
        e.get(key).and_then(Property::to_f32_lossy).ok_or_else(|| {
            ferr(
                path,
                format!("vertex {i}: property '{key}' is missing or not a number"),
            )
        })
    };
    let mut points = Vec::with_capacity(verts.len());
    let mut normals = Vec::with_capacity(if has_normals { verts.len() } else { 0 });
    for (i, v) in verts.iter().enumerate() {
        points.push([scalar(v, "x", i)?, scalar(v, "y", i)?, scalar(v, "z", i)?]);
        if has_normals {
            normals.push([
                scalar(v, "nx", i)?,
                scalar(v, "ny", i)?,
                scalar(v, "nz", i)?,
            ]);
        }
    }
    check_finite(path, "vertex coordinate", &points)?;

    // Faces.
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    if let Some(fdef) = ply.header.elements.get("face") {
        let key = ["vertex_indices", "vertex_index"]
            .into_iter()
            .find(|k| fdef.properties.contains_key(*k));
        let faces = ply.payload.get("face").unwrap_or(&empty);
        if !faces.is_empty() {
            let key = key.ok_or_else(|| {
                ferr(
                    path,
                    "PLY face element has no 'vertex_indices' or 'vertex_index' list",
                )
            })?;
            triangles.reserve(faces.len());
            for (i, f) in faces.iter().enumerate() {
                let idx = f.get(key).and_then(Property::to_u32_list).ok_or_else(|| {
                    ferr(
                        path,
                        format!("face {i}: '{key}' is not a list of non-negative integers"),
                    )
                })?;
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

// ---------------------------------------------------------------------------------------------
// PCD

fn pcd_field_value(f: &pcd_rs::Field) -> Option<f64> {
    use pcd_rs::Field as F;
    Some(match f {
        F::I8(v) => *v.first()? as f64,
        F::I16(v) => *v.first()? as f64,
        F::I32(v) => *v.first()? as f64,
        F::I64(v) => *v.first()? as f64,
        F::U8(v) => *v.first()? as f64,
        F::U16(v) => *v.first()? as f64,
        F::U32(v) => *v.first()? as f64,
        F::U64(v) => *v.first()? as f64,
        F::F32(v) => *v.first()? as f64,
        F::F64(v) => *v.first()?,
    })
}

/// Loads a PCD file (`DATA ascii`, `binary` or `binary_compressed`) with `pcd-rs`, which also does
/// the LZF decompression of `binary_compressed`.
///
/// Fields `x y z` are required (any numeric type, count 1); `normal_x normal_y normal_z` become
/// normals. Points of an organised cloud (`HEIGHT` > 1) with a non-finite coordinate are dropped;
/// in an unorganised cloud they are an error. The payload size is checked against the header
/// before anything is decoded, so a truncated file is reported as such.
pub fn load_pcd(path: impl AsRef<Path>) -> Result<PointCloud> {
    use pcd_rs::{DataKind, DynReader, PcdMeta};

    let path = path.as_ref();
    let bytes = read_bytes(path)?;

    // Header first, to check the payload size.
    let mut rest: &[u8] = &bytes;
    let meta =
        PcdMeta::from_reader(&mut rest).map_err(|e| ferr(path, format!("bad PCD header: {e}")))?;
    let n = usize::try_from(meta.num_points)
        .map_err(|_| ferr(path, "bad PCD header: POINTS too large"))?;
    if n == 0 {
        return Err(ferr(path, "empty point cloud: PCD header says POINTS 0"));
    }
    if meta.width.checked_mul(meta.height) != Some(meta.num_points) {
        return Err(ferr(
            path,
            format!(
                "bad PCD header: WIDTH {} x HEIGHT {} != POINTS {}",
                meta.width, meta.height, meta.num_points
            ),
        ));
    }
    let organised = meta.height > 1;
    let field_index = |name: &str| -> Option<usize> {
        meta.field_defs
            .iter()
            .position(|f| f.name == name && f.count == 1)
    };
    let ix = ["x", "y", "z"].map(field_index);
    let [Some(xi), Some(yi), Some(zi)] = ix else {
        return Err(ferr(
            path,
            "bad PCD header: fields 'x', 'y', 'z' (count 1) are required",
        ));
    };
    let ni = ["normal_x", "normal_y", "normal_z"].map(field_index);
    let normal_ix = match ni {
        [Some(a), Some(b), Some(c)] => Some([a, b, c]),
        _ => None,
    };
    let too_large = || ferr(path, "bad PCD header: POINTS x field sizes is too large");
    let record_size = meta.field_defs.iter().try_fold(0usize, |acc, f| {
        usize::try_from(f.count)
            .ok()
            .and_then(|c| c.checked_mul(f.kind.byte_size()))
            .and_then(|b| acc.checked_add(b))
    });
    let record_size = record_size.ok_or_else(too_large)?;
    let payload_size = n.checked_mul(record_size).ok_or_else(too_large)?;
    match meta.data {
        DataKind::Binary => {
            if rest.len() < payload_size {
                return Err(ferr(
                    path,
                    format!(
                        "truncated PCD: binary data needs {payload_size} bytes, file has {}",
                        rest.len()
                    ),
                ));
            }
        }
        DataKind::BinaryCompressed => {
            if rest.len() < 8 {
                return Err(ferr(
                    path,
                    "truncated PCD: binary_compressed data has no size words",
                ));
            }
            let compressed = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]) as usize;
            let raw = u32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]) as usize;
            if raw != payload_size {
                return Err(ferr(
                    path,
                    format!("malformed PCD: uncompressed size {raw} != {n} points x {record_size} bytes"),
                ));
            }
            if rest.len() - 8 < compressed {
                return Err(ferr(
                    path,
                    format!(
                        "truncated PCD: compressed block of {compressed} bytes, file has {}",
                        rest.len() - 8
                    ),
                ));
            }
        }
        DataKind::Ascii => {}
    }

    let reader = DynReader::from_bytes(&bytes).map_err(|e| ferr(path, format!("bad PCD: {e}")))?;
    let cap = n.min(bytes.len());
    let mut points = Vec::with_capacity(cap);
    let mut normals = Vec::with_capacity(if normal_ix.is_some() { cap } else { 0 });
    let mut count = 0usize;
    for (i, rec) in reader.enumerate() {
        let rec = rec.map_err(|e| {
            ferr(
                path,
                format!("malformed or truncated PCD at point {i}: {e}"),
            )
        })?;
        count += 1;
        let get = |j: usize| -> Result<f32> {
            rec.0
                .get(j)
                .and_then(pcd_field_value)
                .map(|v| v as f32)
                .ok_or_else(|| {
                    ferr(
                        path,
                        format!("malformed PCD at point {i}: field {j} missing"),
                    )
                })
        };
        let p = [get(xi)?, get(yi)?, get(zi)?];
        let nrm = match normal_ix {
            Some([a, b, c]) => Some([get(a)?, get(b)?, get(c)?]),
            None => None,
        };
        if !is_finite3(&p) {
            if organised {
                continue;
            }
            return Err(ferr(
                path,
                format!("non-finite coordinate at point index {i}: {p:?}"),
            ));
        }
        points.push(p);
        if let Some(nv) = nrm {
            normals.push(nv);
        }
    }
    if count != n {
        return Err(ferr(
            path,
            format!("truncated PCD: header says {n} points, read {count}"),
        ));
    }
    check_nonempty(path, &points, "no finite points in the PCD")?;

    let normals = normal_ix.map(|_| {
        normals
            .into_iter()
            .map(|v| {
                if is_finite3(&v) {
                    normalize(v)
                } else {
                    [0.0; 3]
                }
            })
            .collect()
    });
    let vp = meta.viewpoint;
    let origin = [vp.tx as f32, vp.ty as f32, vp.tz as f32];
    let inside = bbox(&points)
        .map(|(lo, hi)| (0..3).all(|k| origin[k] > lo[k] && origin[k] < hi[k]))
        .unwrap_or(false);
    let viewpoints = if is_finite3(&origin) && (organised || !inside) {
        vec![origin]
    } else {
        Vec::new()
    };
    Ok(PointCloud {
        points,
        normals,
        viewpoints,
    })
}

// ---------------------------------------------------------------------------------------------
// OBJ, STL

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
        tobj::load_obj(path, &opts).map_err(|e| ferr(path, format!("malformed OBJ: {e}")))?;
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
// NPY

/// Checks an `.npy` header before npyz parses it: npyz allocates the header length a file
/// declares (found by fuzzing: 4 GB), and its header parser is exponential in bracket nesting.
/// Layout: magic (6), version (2), then the header length as u16 (version 1) or u32 (2 and 3).
pub(crate) fn check_npy_header_length(path: &Path, bytes: &[u8]) -> Result<()> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(ferr(
            path,
            "bad .npy header: not a .npy file (bad magic bytes)",
        ));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => {
            return Err(ferr(
                path,
                format!("unsupported or truncated .npy version {v}"),
            ))
        }
    };
    if len > bytes.len() - start {
        return Err(ferr(
            path,
            format!(
                "truncated .npy: header says {len} bytes, file has {}",
                bytes.len() - start
            ),
        ));
    }
    // A real header is a dict holding a shape tuple (nesting depth 2). npyz's Python-literal
    // parser backtracks exponentially on deep nesting (fuzzing: 110 brackets took > 15 s).
    let mut depth = 0usize;
    for &c in &bytes[start..start + len] {
        match c {
            b'[' | b'(' | b'{' => depth += 1,
            b']' | b')' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if depth > 4 {
            return Err(ferr(path, "bad .npy header: nested too deeply"));
        }
    }
    Ok(())
}

/// A float `.npy` array read in C order: `(shape, values as f32)`.
fn read_npy_f32(path: &Path) -> Result<(Vec<usize>, Vec<f32>)> {
    use npyz::{NpyFile, Order};

    let bytes = read_bytes(path)?;
    check_npy_header_length(path, &bytes)?;
    let npy = NpyFile::new(&bytes[..]).map_err(|e| ferr(path, format!("bad .npy header: {e}")))?;
    let shape: Vec<usize> = npy
        .shape()
        .iter()
        .map(|&d| usize::try_from(d))
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| ferr(path, "bad .npy header: dimension too large"))?;
    let total = shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or_else(|| ferr(path, "bad .npy header: array too large"))?;
    let order = npy.order();
    let dtype = npy.dtype();
    let item = match &dtype {
        npyz::DType::Plain(ts) if ts.type_char() == npyz::TypeChar::Float => {
            ts.num_bytes().unwrap_or(0)
        }
        _ => 0,
    };
    if item != 4 && item != 8 {
        return Err(ferr(
            path,
            format!(
                "unsupported .npy dtype {}: need float32 or float64",
                dtype.descr()
            ),
        ));
    }
    if total.checked_mul(item).is_none_or(|b| b > bytes.len()) {
        return Err(ferr(
            path,
            format!(
                "truncated .npy: shape {shape:?} needs {} bytes of data, file has {}",
                total.saturating_mul(item),
                bytes.len()
            ),
        ));
    }
    let values: Vec<f32> = if item == 4 {
        npy.into_vec::<f32>()
    } else {
        npy.into_vec::<f64>()
            .map(|v| v.into_iter().map(|x| x as f32).collect())
    }
    .map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            ferr(
                path,
                format!(
                    "truncated .npy: the file ends before the {total} values of shape {shape:?}"
                ),
            )
        } else {
            ferr(path, format!("malformed .npy data: {e}"))
        }
    })?;
    if values.len() != total {
        return Err(ferr(
            path,
            format!("truncated .npy: {} of {total} values", values.len()),
        ));
    }
    let values = if order == Order::Fortran && shape.len() > 1 {
        // Re-index column-major data into row-major order.
        let mut out = vec![0.0f32; total];
        let mut idx = vec![0usize; shape.len()];
        for (c_pos, slot) in out.iter_mut().enumerate() {
            // idx = multi-index of c_pos in C order
            let mut r = c_pos;
            for d in (0..shape.len()).rev() {
                idx[d] = r % shape[d];
                r /= shape[d];
            }
            let mut f_pos = 0usize;
            for d in (0..shape.len()).rev() {
                f_pos = f_pos * shape[d] + idx[d];
            }
            *slot = values[f_pos];
        }
        out
    } else {
        values
    };
    Ok((shape, values))
}

/// Loads points from a `.npy` float32/float64 array with `npyz`: `N×3` (unorganised: a non-finite
/// value is an error) or `H×W×3` (organised, in the camera frame: points with a non-finite value are
/// dropped and the viewpoint is the origin).
pub fn load_npy_points(path: impl AsRef<Path>) -> Result<PointCloud> {
    let path = path.as_ref();
    let (shape, values) = read_npy_f32(path)?;
    let organised = match shape.as_slice() {
        [_, 3] => false,
        [_, _, 3] => true,
        _ => {
            return Err(ferr(
                path,
                format!("wrong .npy shape {shape:?}: need N×3 or H×W×3 points"),
            ))
        }
    };
    let mut points: Vec<P3> = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if organised {
        points.retain(is_finite3);
        check_nonempty(path, &points, "no finite points in the organised array")?;
    } else {
        check_nonempty(path, &points, "0 rows")?;
        check_finite(path, "coordinate", &points)?;
    }
    Ok(PointCloud {
        points,
        normals: None,
        viewpoints: if organised {
            vec![[0.0; 3]]
        } else {
            Vec::new()
        },
    })
}

// ---------------------------------------------------------------------------------------------
// Depth images and intrinsics

fn check_intrinsics(k: &Intrinsics) -> std::result::Result<(), String> {
    if !k.iter().flatten().all(|v| v.is_finite()) {
        return Err(format!("intrinsics have a non-finite entry: {k:?}"));
    }
    if !(k[0][0] > 0.0 && k[1][1] > 0.0) {
        return Err(format!(
            "intrinsics need fx > 0 and fy > 0, got fx = {}, fy = {}",
            k[0][0], k[1][1]
        ));
    }
    let row = k[2];
    if (row[0]).abs() > 1e-6 || (row[1]).abs() > 1e-6 || (row[2] - 1.0).abs() > 1e-6 {
        return Err(format!(
            "intrinsics last row must be [0, 0, 1], got {row:?}"
        ));
    }
    Ok(())
}

/// Parses camera intrinsics: either a 3×3 matrix as three lines of three numbers (like GraspNet's
/// `K.txt`; commas and brackets are allowed as separators), or a gqcnn/autolab `.intr` JSON object
/// with `_fx`, `_fy`, `_cx`, `_cy` and optional `_skew` (keys without the underscore are accepted
/// too). Errors when it is not 3×3, has non-finite values, `fx`/`fy` ≤ 0, or a last row other than
/// `[0, 0, 1]`.
pub fn parse_intrinsics(text: &str) -> Result<Intrinsics> {
    let trimmed = text.trim();
    let k = if trimmed.starts_with('{') {
        let v: serde_json::Value = serde_json::from_str(trimmed)
            .map_err(|e| CoreError::Input(format!("intrinsics JSON is malformed: {e}")))?;
        let get = |key: &str| -> Result<f32> {
            let val = v.get(format!("_{key}")).or_else(|| v.get(key));
            match val {
                Some(x) => x.as_f64().map(|x| x as f32).ok_or_else(|| {
                    CoreError::Input(format!("intrinsics JSON key '{key}' is not a number"))
                }),
                None => Err(CoreError::Input(format!(
                    "intrinsics JSON has no '_{key}' key"
                ))),
            }
        };
        let skew = match v.get("_skew").or_else(|| v.get("skew")) {
            Some(_) => get("skew")?,
            None => 0.0,
        };
        [
            [get("fx")?, skew, get("cx")?],
            [0.0, get("fy")?, get("cy")?],
            [0.0, 0.0, 1.0],
        ]
    } else {
        parse_matrix::<3, 3>(trimmed, "intrinsics")?
    };
    check_intrinsics(&k).map_err(CoreError::Input)?;
    Ok(k)
}

/// An `R × C` matrix written as `R` lines of `C` numbers (commas, brackets and semicolons count as
/// separators). `what` names the matrix in errors.
pub fn parse_matrix<const R: usize, const C: usize>(
    text: &str,
    what: &str,
) -> Result<[[f32; C]; R]> {
    let rows: Vec<Vec<&str>> = text
        .lines()
        .map(|l| {
            l.split(|c: char| c.is_whitespace() || c == ',' || c == '[' || c == ']' || c == ';')
                .filter(|t| !t.is_empty())
                .collect::<Vec<_>>()
        })
        .filter(|r| !r.is_empty())
        .collect();
    if rows.len() != R || rows.iter().any(|r| r.len() != C) {
        let dims: Vec<usize> = rows.iter().map(|r| r.len()).collect();
        return Err(CoreError::Input(format!(
            "{what} must be a {R}×{C} matrix ({R} lines of {C} numbers), got {} lines with {dims:?} numbers",
            rows.len()
        )));
    }
    let mut m = [[0.0f32; C]; R];
    for (i, r) in rows.iter().enumerate() {
        for (j, t) in r.iter().enumerate() {
            m[i][j] = t
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    CoreError::Input(format!(
                        "{what} entry ({i},{j}) '{t}' is not a number or is non-finite"
                    ))
                })?;
        }
    }
    Ok(m)
}

/// Reads a 4×4 rigid transform (sensor → target frame): last row `0 0 0 1`, rotation orthonormal.
pub fn load_extrinsic(path: impl AsRef<Path>) -> Result<[[f32; 4]; 4]> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|e| CoreError::file(path, format!("cannot read extrinsic: {e}")))?;
    let t = parse_matrix::<4, 4>(&text, "extrinsic").map_err(|e| CoreError::file(path, e))?;
    if t[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(CoreError::file(
            path,
            format!("extrinsic last row must be 0 0 0 1, got {:?}", t[3]),
        ));
    }
    for i in 0..3 {
        for j in 0..3 {
            let d: f32 = (0..3).map(|k| t[i][k] * t[j][k]).sum();
            if (d - if i == j { 1.0 } else { 0.0 }).abs() > 1e-3 {
                return Err(CoreError::file(
                    path,
                    "extrinsic rotation part is not orthonormal",
                ));
            }
        }
    }
    Ok(t)
}

/// Reads and parses an intrinsics file (see [`parse_intrinsics`]).
pub fn load_intrinsics(path: impl AsRef<Path>) -> Result<Intrinsics> {
    let path = path.as_ref();
    let text =
        std::fs::read_to_string(path).map_err(|e| ferr(path, format!("cannot read file: {e}")))?;
    parse_intrinsics(&text).map_err(|e| match e {
        CoreError::Input(m) => ferr(path, m),
        other => other,
    })
}

/// Back-projects a row-major depth image (metres) through pinhole intrinsics `k`: pixel `(u, v)`
/// with depth `z` becomes `((u - cx - s·y')·z/fx, y'·z, z)` with `y' = (v - cy)/fy`. Pixels with
/// depth 0, negative, NaN or infinite are skipped. The viewpoint is the origin (camera frame).
pub fn depth_to_cloud(
    depth: &[f32],
    width: usize,
    height: usize,
    k: Intrinsics,
) -> Result<PointCloud> {
    check_intrinsics(&k).map_err(CoreError::Input)?;
    if width.checked_mul(height) != Some(depth.len()) {
        return Err(CoreError::Input(format!(
            "depth image has {} values, expected {width} x {height}",
            depth.len()
        )));
    }
    let (fx, s, cx, fy, cy) = (k[0][0], k[0][1], k[0][2], k[1][1], k[1][2]);
    let mut points = Vec::new();
    for v in 0..height {
        let yn = (v as f32 - cy) / fy;
        for u in 0..width {
            let z = depth[v * width + u];
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            let xn = (u as f32 - cx - s * yn) / fx;
            points.push([xn * z, yn * z, z]);
        }
    }
    if points.is_empty() {
        return Err(CoreError::Input("depth image has no valid pixels".into()));
    }
    Ok(PointCloud {
        points,
        normals: None,
        viewpoints: vec![[0.0; 3]],
    })
}

/// Loads a depth image and back-projects it (see [`depth_to_cloud`]): a 16-bit grayscale PNG in
/// millimetres (0 = no reading), or a float `.npy` in metres of shape `H×W` or `H×W×1`.
pub fn load_depth(path: impl AsRef<Path>, k: Intrinsics) -> Result<PointCloud> {
    let path = path.as_ref();
    let (w, h, depth) = match extension(path).as_str() {
        "png" => read_depth_png(path)?,
        "npy" => {
            let (shape, values) = read_npy_f32(path)?;
            match shape.as_slice() {
                [h, w] | [h, w, 1] => (*w, *h, values),
                _ => {
                    return Err(ferr(
                        path,
                        format!("wrong depth .npy shape {shape:?}: need H×W or H×W×1"),
                    ))
                }
            }
        }
        other => {
            return Err(ferr(
                path,
                format!("unsupported depth image extension '{other}': need .png or .npy"),
            ))
        }
    };
    depth_to_cloud(&depth, w, h, k).map_err(|e| match e {
        CoreError::Input(m) => ferr(path, m),
        other => other,
    })
}

fn read_depth_png(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    let file =
        std::fs::File::open(path).map_err(|e| ferr(path, format!("cannot read file: {e}")))?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder
        .read_info()
        .map_err(|e| ferr(path, format!("bad PNG: {e}")))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| ferr(path, "bad PNG: image too large"))?;
    let mut buf = vec![0u8; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| ferr(path, format!("malformed or truncated PNG: {e}")))?;
    if info.color_type != png::ColorType::Grayscale || info.bit_depth != png::BitDepth::Sixteen {
        return Err(ferr(
            path,
            format!(
                "depth PNG must be 16-bit grayscale (millimetres), got {:?} {:?}",
                info.color_type, info.bit_depth
            ),
        ));
    }
    let (w, h) = (info.width as usize, info.height as usize);
    let line = info.line_size;
    let mut depth = Vec::with_capacity(w * h);
    for v in 0..h {
        let row = &buf[v * line..v * line + 2 * w];
        depth.extend(
            row.chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]) as f32 * 0.001),
        );
    }
    Ok((w, h, depth))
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
    if mesh.triangles.is_empty() {
        return Err(CoreError::Input("sample_mesh: mesh has no faces".into()));
    }
    if let Some(i) = mesh.vertices.iter().position(|p| !is_finite3(p)) {
        return Err(CoreError::Input(format!(
            "sample_mesh: vertex {i} is not finite"
        )));
    }
    let n = mesh.vertices.len();
    if let Some(i) = mesh
        .triangles
        .iter()
        .position(|t| t.iter().any(|&v| v as usize >= n))
    {
        return Err(CoreError::Input(format!(
            "sample_mesh: face {i} has vertex index out of range ({:?}, {n} vertices)",
            mesh.triangles[i]
        )));
    }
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

// ---------------------------------------------------------------------------------------------
// Dispatch and units

/// Scale factor for `units` given the bounding-box diagonal, and a warning when Auto decided.
fn unit_scale(path: &Path, units: Units, diagonal: f32) -> (f32, Option<String>) {
    match units {
        Units::Metres => (1.0, None),
        Units::Millimetres => (0.001, None),
        Units::Auto if diagonal > AUTO_MM_DIAGONAL => (
            0.001,
            Some(format!(
                "{}: bounding-box diagonal is {diagonal:.1} (> {AUTO_MM_DIAGONAL}), assuming millimetres: scaled by 0.001",
                path.display()
            )),
        ),
        Units::Auto => (1.0, None),
    }
}

fn scale_mesh(mesh: &mut TriMesh, s: f32) {
    if s != 1.0 {
        for v in &mut mesh.vertices {
            *v = scale(*v, s);
        }
    }
}

/// Loads a mesh from `.ply` (with faces), `.obj` or `.stl`, converted to metres.
/// `Units::Auto` scales by 0.001 when the bounding-box diagonal exceeds 5 (silently; use
/// [`load_cloud`] to get the warning).
pub fn load_mesh(path: impl AsRef<Path>, units: Units) -> Result<TriMesh> {
    let path = path.as_ref();
    let mut mesh = match extension(path).as_str() {
        "ply" => match load_ply(path)? {
            Loaded::Mesh(m) => m,
            Loaded::Cloud(_) => {
                return Err(ferr(
                    path,
                    "PLY has no faces: it is a point cloud, not a mesh",
                ))
            }
        },
        "obj" => load_obj(path)?,
        "stl" => load_stl(path)?,
        other => {
            return Err(ferr(
                path,
                format!("unknown mesh extension '{other}': need .ply, .obj or .stl"),
            ))
        }
    };
    let (s, _) = unit_scale(path, units, bbox_diagonal(&mesh.vertices));
    scale_mesh(&mut mesh, s);
    Ok(mesh)
}

/// Loads a point cloud by extension: `.ply` (a cloud, or a mesh that is sampled), `.pcd`, `.npy`
/// (`N×3` or `H×W×3`), `.obj` and `.stl` (sampled with `opts.mesh_samples` points and `opts.seed`),
/// converted to metres by `opts.units`. Returns the cloud and warnings (e.g. the unit guess of
/// [`Units::Auto`]).
pub fn load_cloud(path: &Path, opts: &LoadOptions) -> Result<(PointCloud, Vec<String>)> {
    let mut warnings = Vec::new();
    let sample = |mut mesh: TriMesh, warnings: &mut Vec<String>| -> Result<PointCloud> {
        let (s, w) = unit_scale(path, opts.units, bbox_diagonal(&mesh.vertices));
        warnings.extend(w);
        scale_mesh(&mut mesh, s);
        sample_mesh(&mesh, opts.mesh_samples, opts.seed).map_err(|e| match e {
            CoreError::Input(m) => ferr(path, m),
            other => other,
        })
    };
    let ext = extension(path);
    let cloud = match ext.as_str() {
        "ply" => match load_ply(path)? {
            Loaded::Mesh(m) => return sample(m, &mut warnings).map(|c| (c, warnings)),
            Loaded::Cloud(c) => c,
        },
        "obj" => return sample(load_obj(path)?, &mut warnings).map(|c| (c, warnings)),
        "stl" => return sample(load_stl(path)?, &mut warnings).map(|c| (c, warnings)),
        "pcd" => load_pcd(path)?,
        "npy" => load_npy_points(path)?,
        other => {
            return Err(ferr(
                path,
                format!(
                    "unknown point-cloud extension '{other}': need .ply, .pcd, .npy, .obj or .stl"
                ),
            ))
        }
    };
    let mut cloud = cloud;
    let (s, w) = unit_scale(path, opts.units, bbox_diagonal(&cloud.points));
    warnings.extend(w);
    if s != 1.0 {
        for p in cloud.points.iter_mut().chain(cloud.viewpoints.iter_mut()) {
            *p = scale(*p, s);
        }
    }
    Ok((cloud, warnings))
}

// ---------------------------------------------------------------------------------------------
// Frames

/// Applies a homogeneous transform `t` (row-major, `p' = R p + t`) to points and viewpoints;
/// normals are rotated by `R` and renormalised.
pub fn apply_extrinsic(cloud: &mut PointCloud, t: [[f32; 4]; 4]) {
    let rot = |v: P3| -> P3 {
        [
            t[0][0] * v[0] + t[0][1] * v[1] + t[0][2] * v[2],
            t[1][0] * v[0] + t[1][1] * v[1] + t[1][2] * v[2],
            t[2][0] * v[0] + t[2][1] * v[1] + t[2][2] * v[2],
        ]
    };
    let trans = [t[0][3], t[1][3], t[2][3]];
    for p in cloud.points.iter_mut().chain(cloud.viewpoints.iter_mut()) {
        *p = add(rot(*p), trans);
    }
    if let Some(ns) = &mut cloud.normals {
        for n in ns.iter_mut() {
            *n = normalize(rot(*n));
        }
    }
}

/// Concatenates clouds that are already in one frame. Normals are kept only when every non-empty
/// input has them; viewpoints are all kept (exact duplicates once).
pub fn fuse(clouds: Vec<PointCloud>) -> PointCloud {
    let all_normals = clouds
        .iter()
        .all(|c| c.points.is_empty() || c.normals.is_some());
    let mut out = PointCloud::default();
    let mut normals = Vec::new();
    let mut seen: HashMap<[u32; 3], ()> = HashMap::new();
    for c in clouds {
        if all_normals {
            if let Some(n) = &c.normals {
                normals.extend(n.iter().copied().take(c.points.len()));
            }
        }
        out.points.extend(c.points);
        for v in c.viewpoints {
            if seen.insert(v.map(f32::to_bits), ()).is_none() {
                out.viewpoints.push(v);
            }
        }
    }
    if all_normals && !out.points.is_empty() && normals.len() == out.points.len() {
        out.normals = Some(normals);
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use npyz::WriterBuilder;
    use std::io::Write;
    use std::path::PathBuf;

    #[test]
    fn a_corrupt_npy_header_length_is_refused_without_allocating_it() {
        // Found by fuzzing: a version-2 header claiming 4 GB made npyz allocate it.
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("huge-header.npy");
        let mut b = b"\x93NUMPY\x02\x00".to_vec();
        b.extend(0xffff_ff7bu32.to_le_bytes());
        b.extend(b"{'descr': '<f4'}");
        std::fs::write(&p, b).unwrap();
        let e = load_npy_points(&p).unwrap_err().to_string();
        assert!(
            e.contains("huge-header.npy") && e.contains("truncated"),
            "{e}"
        );
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        let h = format!("{{'descr': '<f4', 'shape': {}", "[".repeat(40));
        b.extend((h.len() as u16).to_le_bytes());
        b.extend(h.as_bytes());
        std::fs::write(&p, b).unwrap();
        let e = load_npy_points(&p).unwrap_err().to_string();
        assert!(e.contains("nested"), "{e}");
    }

    /// The path of a data file shared with the project.
    pub(crate) fn data(rel: &str) -> PathBuf {
        // The shared data folder sits beside the repository (as in CI).
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")).join(rel)
    }

    fn tmp() -> tempfile::TempDir {
        tempfile::tempdir().expect("tempdir")
    }

    fn write(dir: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
        let p = dir.path().join(name);
        let mut f = std::fs::File::create(&p).expect("create");
        f.write_all(bytes).expect("write");
        p
    }

    /// Asserts an error whose message contains every one of `needles`.
    #[track_caller]
    fn assert_err<T>(r: Result<T>, needles: &[&str]) {
        let msg = match r {
            Ok(_) => panic!("expected an error containing {needles:?}, got Ok"),
            Err(e) => e.to_string(),
        };
        for n in needles {
            assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
        }
    }

    fn extents(points: &[P3]) -> P3 {
        let (lo, hi) = bbox(points).unwrap();
        sub(hi, lo)
    }

    // ---- real files ---------------------------------------------------------------------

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
        let e = extents(&m.vertices);
        let mut e = e.to_vec();
        e.sort_by(f32::total_cmp);
        assert!(
            (e[0] - 0.072).abs() < 0.003 && (e[2] - 0.213).abs() < 0.003,
            "{e:?}"
        );
    }

    #[test]
    fn ply_linemod_ape_and_auto_units() {
        let m = match load_ply(data("meshes/linemod/ape.ply")).unwrap() {
            Loaded::Mesh(m) => m,
            _ => panic!("ape should be a mesh"),
        };
        assert_eq!((m.vertices.len(), m.triangles.len()), (5841, 11678));
        let opts = LoadOptions {
            mesh_samples: 2000,
            ..Default::default()
        };
        let (c, warnings) = load_cloud(&data("meshes/linemod/ape.ply"), &opts).unwrap();
        assert_eq!(c.points.len(), 2000);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("millimetres") && warnings[0].contains("ape.ply"));
        let e = extents(&c.points);
        assert!(e.iter().all(|&v| v > 0.06 && v < 0.095), "{e:?}");
        // Explicit metres keeps the numbers; YCB (metres) under Auto has no warning.
        let (c, w) = load_cloud(
            &data("meshes/linemod/ape.ply"),
            &LoadOptions {
                units: Units::Metres,
                mesh_samples: 100,
                seed: 1,
            },
        )
        .unwrap();
        assert!(w.is_empty() && extents(&c.points)[2] > 50.0);
        let (_, w) = load_cloud(&data("meshes/ycb/013_apple.ply"), &opts).unwrap();
        assert!(w.is_empty(), "{w:?}");
        let mm = load_mesh(data("meshes/linemod/ape.ply"), Units::Millimetres).unwrap();
        assert!((extents(&mm.vertices)[2] - 0.09177).abs() < 0.001);
    }

    #[test]
    fn ply_acronym_mug_and_obj_stl() {
        let ply = load_mesh(data("grasps/acronym/Mug_scaled_metres.ply"), Units::Metres).unwrap();
        let obj = load_obj(data(
            "grasps/acronym/Mug_10f6e09036350e92b3f21f1137c3c347.obj",
        ))
        .unwrap();
        assert_eq!((obj.vertices.len(), obj.triangles.len()), (1167, 2334));
        assert_eq!(ply.triangles.len(), 2334);
        let e = extents(&ply.vertices);
        let mut e = e.to_vec();
        e.sort_by(f32::total_cmp);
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

    #[test]
    fn pcd_real_files() {
        let k = load_pcd(data("scenes/gpd/krylon.pcd")).unwrap();
        assert_eq!(k.points.len(), 4467);
        // Object-centred: the default viewpoint (origin) is inside the object, so none is kept.
        assert!(k.viewpoints.is_empty());
        let t = load_pcd(data("scenes/gpd/table_mug.pcd")).unwrap();
        assert_eq!(t.points.len(), 104444);
        assert_eq!(t.viewpoints, vec![[0.0; 3]]);
        let (lo, hi) = bbox(&t.points).unwrap();
        assert!(lo[2] > 0.68 && hi[2] < 1.0, "{lo:?} {hi:?}");

        let s = load_pcd(data(
            "scenes/pcl_table_scene_mug_stereo/table_scene_mug_stereo_textured.pcd",
        ))
        .unwrap();
        let npy = load_npy_points(data("scenes/pcl_table_scene_mug_stereo/xyz.npy")).unwrap();
        // binary_compressed, organised, ~32 % NaN: the same points as the converted .npy.
        assert!(
            s.points.len() > 150_000 && s.points.len() < 250_000,
            "{}",
            s.points.len()
        );
        assert_eq!(s.points.len(), npy.points.len());
        assert_eq!(s.points[1000], npy.points[1000]);
        assert_eq!(s.viewpoints, vec![[0.0; 3]]);
    }

    #[test]
    fn npy_real_files() {
        let c = load_npy_points(data("scenes/graspnet6dof_cheezit/object_pc.npy")).unwrap();
        assert_eq!(c.points.len(), 34325);
        assert!(c.points.iter().all(|p| p[2] > 0.1));
        let c = load_npy_points(data("scenes/graspnet6dof_mustard/object_pc.npy")).unwrap();
        assert_eq!(c.points.len(), 24040);
        let (c, w) = load_cloud(
            &data("scenes/graspnet6dof_cheezit/object_pc.npy"),
            &LoadOptions::default(),
        )
        .unwrap();
        assert!(w.is_empty() && c.points.len() == 34325);
    }

    #[test]
    fn depth_real_files() {
        let k = load_intrinsics(data("scenes/graspnet6dof_cheezit/K.txt")).unwrap();
        assert!((k[0][0] - 616.365).abs() < 0.01 && (k[1][2] - 236.6).abs() < 0.01);
        let c = load_depth(data("scenes/graspnet6dof_cheezit/depth.npy"), k).unwrap();
        let n = c.points.len();
        assert!(n > 150_000 && n < 640 * 480 * 7 / 10, "{n}");
        assert_eq!(c.viewpoints, vec![[0.0; 3]]);

        let text = std::fs::read_to_string(data(
            "scenes/gqcnn_primesense_single_object/primesense.intr",
        ))
        .unwrap();
        let k = parse_intrinsics(&text).unwrap();
        assert_eq!(
            k,
            [[525.0, 0.0, 319.5], [0.0, 525.0, 239.5], [0.0, 0.0, 1.0]]
        );
        let c = load_depth(data("scenes/gqcnn_primesense_single_object/depth_0.npy"), k).unwrap();
        let (lo, hi) = bbox(&c.points).unwrap();
        assert!(lo[2] >= 0.53 && hi[2] <= 0.83, "{lo:?} {hi:?}");
        let k = load_intrinsics(data("scenes/gqcnn_phoxi_clutter/phoxi.intr")).unwrap();
        let c = load_depth(data("scenes/gqcnn_phoxi_clutter/depth_0.npy"), k).unwrap();
        assert!(c.points.len() < 386 * 516 && c.points.len() > 386 * 516 / 2);
    }

    #[test]
    fn depth_png_and_backprojection() {
        let dir = tmp();
        let p = dir.path().join("d.png");
        {
            let f = std::fs::File::create(&p).unwrap();
            let mut enc = png::Encoder::new(std::io::BufWriter::new(f), 4, 2);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Sixteen);
            let mut w = enc.write_header().unwrap();
            let mm: [u16; 8] = [1000, 0, 1000, 1000, 2000, 2000, 0, 2000];
            let bytes: Vec<u8> = mm.iter().flat_map(|v| v.to_be_bytes()).collect();
            w.write_image_data(&bytes).unwrap();
        }
        let k = [[100.0, 0.0, 1.0], [0.0, 100.0, 0.0], [0.0, 0.0, 1.0]];
        let c = load_depth(&p, k).unwrap();
        assert_eq!(c.points.len(), 6);
        assert_eq!(c.points[0], [-0.01, 0.0, 1.0]);
        let last = c.points[5];
        assert!((last[0] - 0.04).abs() < 1e-6 && (last[1] - 0.02).abs() < 1e-6 && last[2] == 2.0);
        // An 8-bit PNG is not a millimetre depth image.
        let p8 = dir.path().join("d8.png");
        {
            let f = std::fs::File::create(&p8).unwrap();
            let mut enc = png::Encoder::new(std::io::BufWriter::new(f), 2, 1);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Eight);
            enc.write_header()
                .unwrap()
                .write_image_data(&[1, 2])
                .unwrap();
        }
        assert_err(load_depth(&p8, k), &["d8.png", "16-bit"]);
    }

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

    pub(crate) fn sphere(levels: usize, invert: bool) -> TriMesh {
        let mut v: Vec<P3> = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let mut t: Vec<[u32; 3]> = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        for _ in 0..levels {
            let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
            let mut nt = Vec::new();
            for tri in &t {
                let mut m = [0u32; 3];
                for k in 0..3 {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    let key = (a.min(b), a.max(b));
                    m[k] = *mid.entry(key).or_insert_with(|| {
                        v.push(normalize(scale(add(v[a as usize], v[b as usize]), 0.5)));
                        (v.len() - 1) as u32
                    });
                }
                nt.push([tri[0], m[0], m[2]]);
                nt.push([tri[1], m[1], m[0]]);
                nt.push([tri[2], m[2], m[1]]);
                nt.push(m);
            }
            t = nt;
        }
        if invert {
            for tri in &mut t {
                tri.swap(1, 2);
            }
        }
        TriMesh {
            vertices: v,
            triangles: t,
        }
    }

    #[test]
    fn extrinsic_and_fuse() {
        let mut c = PointCloud {
            points: vec![[1.0, 0.0, 0.0]],
            normals: Some(vec![[1.0, 0.0, 0.0]]),
            viewpoints: vec![[0.0; 3]],
        };
        // Rotate 90° about z, then translate by (0, 0, 1).
        let t = [
            [0.0, -1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        apply_extrinsic(&mut c, t);
        assert_eq!(c.points[0], [0.0, 1.0, 1.0]);
        assert_eq!(c.normals.as_ref().unwrap()[0], [0.0, 1.0, 0.0]);
        assert_eq!(c.viewpoints[0], [0.0, 0.0, 1.0]);
        let d = PointCloud {
            points: vec![[5.0; 3], [6.0; 3]],
            normals: None,
            viewpoints: vec![[0.0, 0.0, 1.0], [2.0; 3]],
        };
        let f = fuse(vec![c.clone(), d]);
        assert_eq!(f.points.len(), 3);
        assert!(f.normals.is_none());
        assert_eq!(f.viewpoints.len(), 2);
        let f = fuse(vec![c.clone(), c.clone()]);
        assert_eq!(f.normals.as_ref().unwrap().len(), 2);
    }

    #[test]
    fn intrinsics_forms() {
        let k = parse_intrinsics("1 0 2\n0 3 4\n0 0 1\n").unwrap();
        assert_eq!(k, [[1.0, 0.0, 2.0], [0.0, 3.0, 4.0], [0.0, 0.0, 1.0]]);
        let k = parse_intrinsics("[[500, 0, 320],\n [0, 500, 240],\n [0, 0, 1]]").unwrap();
        assert_eq!(k[0][2], 320.0);
        let k = parse_intrinsics(r#"{"fx": 2, "fy": 3, "cx": 1, "cy": 1}"#).unwrap();
        assert_eq!(k[1][1], 3.0);
    }

    // ---- bad input ----------------------------------------------------------------------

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

    #[test]
    fn bad_pcd_inputs() {
        let dir = tmp();
        let hdr = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n";
        let ok = format!("{hdr}DATA ascii\n0 0 0\n1 0 0\n0 1 0\n");
        assert_eq!(
            load_pcd(write(&dir, "ok.pcd", ok.as_bytes()))
                .unwrap()
                .points
                .len(),
            3
        );
        // 12. bad header (no FIELDS)
        let p = write(
            &dir,
            "hdr.pcd",
            b"VERSION 0.7\nSIZE 4 4 4\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n0 0 0\n",
        );
        assert_err(load_pcd(&p), &["hdr.pcd", "header"]);
        // 13. not a PCD at all
        let p = write(&dir, "junk.pcd", b"hello world\n");
        assert_err(load_pcd(&p), &["junk.pcd"]);
        // 14. truncated ascii (2 of 3 points)
        let p = write(
            &dir,
            "trunc.pcd",
            format!("{hdr}DATA ascii\n0 0 0\n1 0 0\n").as_bytes(),
        );
        assert_err(load_pcd(&p), &["trunc.pcd"]);
        // 15. truncated binary
        let mut b = format!("{hdr}DATA binary\n").into_bytes();
        b.extend([0u8; 30]);
        let p = write(&dir, "truncbin.pcd", &b);
        assert_err(load_pcd(&p), &["truncbin.pcd", "truncated"]);
        // 16. truncated binary_compressed (the real file cut)
        let real = std::fs::read(data(
            "scenes/pcl_table_scene_mug_stereo/table_scene_mug_stereo_textured.pcd",
        ))
        .unwrap();
        // (the file ends in 3901 bytes of padding after the LZF block)
        let p = write(&dir, "trunccomp.pcd", &real[..real.len() - 10_000]);
        assert_err(load_pcd(&p), &["trunccomp.pcd", "truncated"]);
        // 17. corrupt LZF block
        let mut bad = real.clone();
        let start = real.len() - 200_000;
        for b in &mut bad[start..start + 5000] {
            *b = 0xff;
        }
        let p = write(&dir, "corrupt.pcd", &bad);
        assert_err(load_pcd(&p), &["corrupt.pcd"]);
        // 18. NaN in an unorganised cloud
        let p = write(
            &dir,
            "nan.pcd",
            format!("{hdr}DATA ascii\n0 0 0\n1 0 0\nnan 1 0\n").as_bytes(),
        );
        assert_err(load_pcd(&p), &["nan.pcd", "index 2"]);
        // 19. POINTS 0
        let p = write(&dir, "empty.pcd", b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n");
        assert_err(load_pcd(&p), &["empty.pcd", "empty"]);
        // 20. no z field
        let p = write(&dir, "noz.pcd", b"VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0\n");
        assert_err(load_pcd(&p), &["noz.pcd", "'z'"]);
        // 21. WIDTH x HEIGHT != POINTS
        let p = write(&dir, "wh.pcd", ok.replace("WIDTH 3", "WIDTH 5").as_bytes());
        assert_err(load_pcd(&p), &["wh.pcd", "POINTS"]);
        // An organised cloud with NaN drops the point instead.
        let org = ok
            .replace("WIDTH 3\nHEIGHT 1", "WIDTH 1\nHEIGHT 3")
            .replace("1 0 0\n0 1 0", "nan nan nan\n0 1 0");
        let c = load_pcd(write(&dir, "org.pcd", org.as_bytes())).unwrap();
        assert_eq!(c.points.len(), 2);
    }

    #[test]
    fn bad_npy_inputs() {
        let dir = tmp();
        let npy = |name: &str, shape: &[u64], vals: &[f32]| -> PathBuf {
            let mut bytes = Vec::new();
            {
                let mut w = npyz::WriteOptions::new()
                    .default_dtype()
                    .shape(shape)
                    .writer(&mut bytes)
                    .begin_nd()
                    .unwrap();
                w.extend(vals.iter().copied()).unwrap();
                w.finish().unwrap();
            }
            write(&dir, name, &bytes)
        };
        let ok = npy("ok.npy", &[2, 3], &[0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
        assert_eq!(load_npy_points(&ok).unwrap().points[1], [1.0, 2.0, 3.0]);
        // 22. wrong shape N×2
        let p = npy("n2.npy", &[3, 2], &[0.0; 6]);
        assert_err(load_npy_points(&p), &["n2.npy", "shape"]);
        // 23. NaN
        let p = npy("nan.npy", &[2, 3], &[0.0, 0.0, 0.0, 1.0, f32::NAN, 3.0]);
        assert_err(load_npy_points(&p), &["nan.npy", "index 1"]);
        // 24. truncated
        let full = std::fs::read(data("scenes/graspnet6dof_cheezit/object_pc.npy")).unwrap();
        let p = write(&dir, "trunc.npy", &full[..full.len() - 100]);
        assert_err(load_npy_points(&p), &["trunc.npy", "truncated"]);
        // 25. not an npy
        let p = write(&dir, "junk.npy", b"\x93NUMPX garbage");
        assert_err(load_npy_points(&p), &["junk.npy", "header"]);
        // 26. integer dtype
        let mut bytes = Vec::new();
        {
            let mut w = npyz::WriteOptions::new()
                .default_dtype()
                .shape(&[1, 3])
                .writer(&mut bytes)
                .begin_nd()
                .unwrap();
            w.extend([1i32, 2, 3]).unwrap();
            w.finish().unwrap();
        }
        let p = write(&dir, "int.npy", &bytes);
        assert_err(load_npy_points(&p), &["int.npy", "dtype"]);
        // 27. 0 rows
        let p = npy("zero.npy", &[0, 3], &[]);
        assert_err(load_npy_points(&p), &["zero.npy", "empty"]);
        // An organised array drops NaN rows; an all-NaN one is empty.
        let org = npy("org.npy", &[1, 2, 3], &[f32::NAN, 0.0, 0.0, 1.0, 1.0, 1.0]);
        assert_eq!(load_npy_points(&org).unwrap().points, vec![[1.0, 1.0, 1.0]]);
        let p = npy("allnan.npy", &[1, 1, 3], &[f32::NAN; 3]);
        assert_err(load_npy_points(&p), &["allnan.npy", "no finite"]);
        // 28. depth .npy of the wrong shape
        let k = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let p = npy("depth3.npy", &[1, 2, 3], &[1.0; 6]);
        assert_err(load_depth(&p, k), &["depth3.npy", "shape"]);
        // 29. depth with no valid pixel
        let p = npy(
            "nodepth.npy",
            &[2, 2],
            &[0.0, f32::NAN, f32::INFINITY, -1.0],
        );
        assert_err(load_depth(&p, k), &["nodepth.npy", "no valid"]);
    }

    #[test]
    fn bad_intrinsics_and_depth() {
        // 30. K not 3×3
        assert_err(parse_intrinsics("1 0 2\n0 3 4\n"), &["3×3"]);
        assert_err(parse_intrinsics("1 0 2 5\n0 3 4\n0 0 1"), &["3×3"]);
        // 31. fx = 0
        assert_err(parse_intrinsics("0 0 2\n0 3 4\n0 0 1"), &["fx"]);
        // 32. non-finite and non-numeric
        assert_err(parse_intrinsics("nan 0 2\n0 3 4\n0 0 1"), &["non-finite"]);
        assert_err(parse_intrinsics("a 0 2\n0 3 4\n0 0 1"), &["not a number"]);
        // 33. JSON missing a key / fy <= 0 / malformed
        assert_err(
            parse_intrinsics(r#"{"_fx": 1, "_cx": 0, "_cy": 0}"#),
            &["_fy"],
        );
        assert_err(
            parse_intrinsics(r#"{"_fx": 1, "_fy": -2, "_cx": 0, "_cy": 0}"#),
            &["fy"],
        );
        assert_err(parse_intrinsics(r#"{"_fx": 1,"#), &["JSON"]);
        // 34. depth_to_cloud with a bad K and a bad size
        let bad_k = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(depth_to_cloud(&[1.0; 4], 2, 2, bad_k).is_err());
        let k = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_err(depth_to_cloud(&[1.0; 3], 2, 2, k), &["expected 2 x 2"]);
        // 35. intrinsics file missing
        assert_err(
            load_intrinsics("/nonexistent/K.txt"),
            &["K.txt", "cannot read"],
        );
        // 36. depth with an unknown extension
        assert_err(load_depth("/tmp/depth.exr", k), &["depth.exr", "extension"]);
    }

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

    #[test]
    fn bad_paths_and_extensions() {
        // 43. nonexistent files, for every loader
        let missing = Path::new("/nonexistent/dir/missing_file.ply");
        assert_err(load_ply(missing), &["missing_file.ply", "cannot read"]);
        assert_err(load_pcd("/nonexistent/a.pcd"), &["a.pcd", "cannot read"]);
        assert_err(load_obj("/nonexistent/a.obj"), &["a.obj"]);
        assert_err(load_stl("/nonexistent/a.stl"), &["a.stl", "cannot read"]);
        assert_err(
            load_npy_points("/nonexistent/a.npy"),
            &["a.npy", "cannot read"],
        );
        assert_err(
            load_depth(
                "/nonexistent/d.png",
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            ),
            &["d.png", "cannot read"],
        );
        assert_err(
            load_cloud(missing, &LoadOptions::default()),
            &["missing_file.ply"],
        );
        // 44. unknown extension
        let dir = tmp();
        let p = write(&dir, "cloud.xyz", b"0 0 0\n");
        assert_err(
            load_cloud(&p, &LoadOptions::default()),
            &["cloud.xyz", "unknown"],
        );
        assert_err(load_mesh(&p, Units::Metres), &["cloud.xyz", "unknown"]);
        let p = write(&dir, "noext", b"0 0 0\n");
        assert_err(
            load_cloud(&p, &LoadOptions::default()),
            &["noext", "unknown"],
        );
        // 45. a mesh sampled with 0 samples through load_cloud names the file
        let opts = LoadOptions {
            mesh_samples: 0,
            ..Default::default()
        };
        assert_err(
            load_cloud(&data("meshes/ycb/013_apple.ply"), &opts),
            &["013_apple.ply", "count"],
        );
    }
}
