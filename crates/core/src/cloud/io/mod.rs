//! Loading point clouds, meshes, depth images and camera intrinsics from files, one module per
//! format ([`ply`], [`pcd`], [`npy`], [`mesh`] for OBJ/STL and mesh sampling, [`depth`] for depth
//! images, intrinsics and extrinsics); this module dispatches by extension ([`load_cloud`],
//! [`load_mesh`]), converts [`Units`] and fuses clouds.
//!
//! Every parser here comes from a crate: PLY via `ply-rs-bw`, PCD (ascii, binary and
//! binary_compressed, including its LZF block) via `pcd-rs`, OBJ via `tobj`, STL via `stl_io`,
//! `.npy` via `npyz`, 16-bit PNG via `png` and the gqcnn `.intr` JSON via `serde_json`. These
//! modules only check what the crates return (shapes, counts, finite values, index ranges) and turn
//! it into [`PointCloud`] / [`TriMesh`].
//!
//! Every file error names the file and the problem ([`CoreError::File`], or [`CoreError::Io`] /
//! [`CoreError::Parse`] with the underlying error as its source). Loaders reject a missing or
//! unreadable file, an empty result, a non-finite coordinate in unorganised data (the message
//! names the first bad point index), truncated or malformed data and wrong headers. Organised data
//! (an organised PCD, an `H×W×3` `.npy`, a depth image) marks missing pixels with NaN (or 0 for
//! depth), so those points are dropped instead.
//!
//! Viewpoints: a depth image and organised data are in the camera frame, so their viewpoint is the
//! origin. A PCD's `VIEWPOINT` translation is used unless it lies strictly inside the bounding box
//! of the points (then it is the default `0 0 0` of an object-centred cloud, not a sensor position,
//! and no viewpoint is recorded). PLY and `N×3` `.npy` clouds carry no sensor information, so
//! their viewpoints are empty.
use std::collections::HashMap;
use std::path::Path;

use super::PointCloud;
use crate::camera::{rotate, transform};
use crate::error::{CoreError, Result};
use crate::geometry::{norm, normalize, scale, sub, P3};
use crate::mesh::TriMesh;

pub mod depth;
pub mod mesh;
pub mod npy;
pub mod pcd;
pub mod ply;

pub use crate::camera::{Extrinsics, Intrinsics};
pub use depth::{
    depth_image_size, depth_to_cloud, load_depth, load_extrinsic, load_intrinsics,
    parse_intrinsics, parse_matrix,
};
pub use mesh::{load_obj, load_stl, sample_mesh};
pub(crate) use npy::check_npy_header_length;
pub use npy::{encode_npy_f32, load_npy_points, read_npy_f32};
pub use pcd::load_pcd;
pub use ply::{encode_ply_ascii, load_ply, Loaded};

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

/// Largest point count a cloud file may declare. Detection keeps about 50 bytes per input point
/// while loading and voxelising (≈ 1 GB at 20 M); a larger scan is refused before it is read,
/// with a message saying to crop or down-sample it first.
pub const MAX_POINTS: usize = 20_000_000;

/// The refusal of a file declaring more than [`MAX_POINTS`] points.
pub(crate) fn check_point_count(path: &Path, n: usize) -> Result<()> {
    if n > MAX_POINTS {
        return Err(ferr(
            path,
            format!(
                "{n} points is more than the {MAX_POINTS} supported: crop or down-sample the \
                 scan first (e.g. a 1 mm voxel grid)"
            ),
        ));
    }
    Ok(())
}

impl std::str::FromStr for Units {
    type Err = CoreError;

    /// `m`, `mm` or `auto`.
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "m" => Ok(Units::Metres),
            "mm" => Ok(Units::Millimetres),
            "auto" => Ok(Units::Auto),
            other => Err(CoreError::Config(format!(
                "unknown units `{other}` (m, mm, auto)"
            ))),
        }
    }
}

impl Units {
    /// Scale factor to metres for numbers whose finite bounding box has the given diagonal, and a
    /// warning naming `path` when [`Units::Auto`] decided on millimetres.
    pub fn scale_for(self, path: &Path, diagonal: f32) -> (f32, Option<String>) {
        match self {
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

    /// Scales `points` to metres in place (see [`Units::scale_for`]; the diagonal is that of
    /// `points`), and `also` by the same factor. Returns the Auto warning, if any.
    fn apply(self, path: &Path, points: &mut [P3], also: &mut [P3]) -> Option<String> {
        let diagonal = crate::geometry::bounds(points)
            .map(|(lo, hi)| norm(sub(hi, lo)))
            .unwrap_or(0.0);
        let (s, warning) = self.scale_for(path, diagonal);
        if s != 1.0 {
            for p in points.iter_mut().chain(also.iter_mut()) {
                *p = scale(*p, s);
            }
        }
        warning
    }
}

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

// ---------------------------------------------------------------------------------------------
// Helpers shared by the format modules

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

/// A PNG decoded as stored (no transformations): its frame's info and pixel bytes. `what` names
/// it in errors ("PNG", "mask PNG"), `io_message` a failed read.
pub(crate) fn decode_png(
    path: &Path,
    what: &str,
    io_message: &str,
) -> Result<(png::OutputInfo, Vec<u8>)> {
    let file = std::fs::File::open(path).map_err(|e| CoreError::io(path, io_message, e))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder
        .read_info()
        .map_err(|e| CoreError::parse(path, format!("bad {what}"), e))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| ferr(path, format!("bad {what}: image too large")))?;
    let mut buf = vec![0u8; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| CoreError::parse(path, format!("malformed or truncated {what}"), e))?;
    Ok((info, buf))
}

fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| CoreError::io(path, "cannot read file", e))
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

/// Validates a mesh read from `path` (see [`TriMesh::validate`]).
fn check_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    mesh.validate().map_err(|problem| ferr(path, problem))
}

// ---------------------------------------------------------------------------------------------
// Dispatch

/// Loads a mesh from `.ply` (with faces), `.obj` or `.stl`, converted to metres.
/// `Units::Auto` scales by 0.001 when the bounding-box diagonal exceeds 5 (silently; use
/// [`load_mesh_with_warnings`] to get the warning).
pub fn load_mesh(path: impl AsRef<Path>, units: Units) -> Result<TriMesh> {
    load_mesh_with_warnings(path, units).map(|(mesh, _)| mesh)
}

/// [`load_mesh`], also returning its warnings: the unit guess of [`Units::Auto`] (the same text
/// [`load_cloud`] gives).
pub fn load_mesh_with_warnings(
    path: impl AsRef<Path>,
    units: Units,
) -> Result<(TriMesh, Vec<String>)> {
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
    let warnings = units.apply(path, &mut mesh.vertices, &mut []);
    Ok((mesh, warnings.into_iter().collect()))
}

/// Loads a point cloud by extension: `.ply` (a cloud, or a mesh that is sampled), `.pcd`, `.npy`
/// (`N×3` or `H×W×3`), `.obj` and `.stl` (sampled with `opts.mesh_samples` points and `opts.seed`),
/// converted to metres by `opts.units`. Returns the cloud and warnings (e.g. the unit guess of
/// [`Units::Auto`]).
pub fn load_cloud(path: &Path, opts: &LoadOptions) -> Result<(PointCloud, Vec<String>)> {
    let sample = |mut mesh: TriMesh| -> Result<(PointCloud, Vec<String>)> {
        let warnings = opts.units.apply(path, &mut mesh.vertices, &mut []);
        let cloud =
            sample_mesh(&mesh, opts.mesh_samples, opts.seed).map_err(|e| e.in_file(path))?;
        Ok((cloud, warnings.into_iter().collect()))
    };
    let mut cloud = match extension(path).as_str() {
        "ply" => match load_ply(path)? {
            Loaded::Mesh(m) => return sample(m),
            Loaded::Cloud(c) => c,
        },
        "obj" => return sample(load_obj(path)?),
        "stl" => return sample(load_stl(path)?),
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
    let warnings = opts
        .units
        .apply(path, &mut cloud.points, &mut cloud.viewpoints);
    Ok((cloud, warnings.into_iter().collect()))
}

// ---------------------------------------------------------------------------------------------
// Frames

/// Applies a rigid transform `t` (`p' = R p + t`) to points and viewpoints; normals are rotated by
/// `R` and renormalised.
pub fn apply_extrinsic(cloud: &mut PointCloud, t: Extrinsics) {
    for p in cloud.points.iter_mut().chain(cloud.viewpoints.iter_mut()) {
        *p = transform(&t, *p);
    }
    if let Some(ns) = &mut cloud.normals {
        for n in ns.iter_mut() {
            *n = normalize(rotate(&t, *n));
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
pub(crate) mod tests;
