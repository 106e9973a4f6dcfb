//! Assembling the one cloud `detect` runs on from several inputs: point clouds, meshes (sampled)
//! and depth images (with intrinsics), each moved by its sensor → target extrinsic when given, in
//! the units asked for, fused into one frame (the first input's, or the extrinsics' target).
use std::path::{Path, PathBuf};

use super::io::{
    apply_extrinsic, depth_image_size, fuse, load_cloud, load_depth, load_extrinsic,
    load_intrinsics, LoadOptions, Units,
};
use super::object_mask::ObjectMask;
use super::PointCloud;
use crate::error::{CoreError, Result};

/// The inputs of one detection and how to read them.
#[derive(Clone, Debug, PartialEq)]
pub struct InputSet {
    /// Point clouds, meshes or depth images: `.ply .pcd .obj .stl .npy` (`N×3` or `H×W×3`), and
    /// with [`InputSet::intrinsics`], depth images (`.png` 16-bit mm, `.npy` `H×W` metres).
    pub paths: Vec<PathBuf>,
    /// Camera intrinsics (3×3 text or a `.intr` JSON): makes `.png`/`.npy` inputs depth images.
    pub intrinsics: Option<PathBuf>,
    /// One 4×4 sensor → target transform per input, in input order, or none.
    pub extrinsics: Vec<PathBuf>,
    /// Units of the numbers in cloud and mesh files (depth images are always converted by their
    /// format's convention).
    pub units: Units,
    /// Points sampled from a mesh input.
    pub mesh_samples: usize,
    /// Seed of the mesh sampler.
    pub seed: u64,
}

impl InputSet {
    /// Loads and fuses every input. Returns the cloud and the warnings of the loaders (e.g. the
    /// unit guess of [`Units::Auto`]), in input order. Errors name the file they are about.
    pub fn load(&self) -> Result<(PointCloud, Vec<String>)> {
        if !self.extrinsics.is_empty() && self.extrinsics.len() != self.paths.len() {
            return Err(CoreError::InputSet(format!(
                "{} --extrinsic files for {} inputs: give one per input or none",
                self.extrinsics.len(),
                self.paths.len()
            )));
        }
        let k = self.intrinsics.as_ref().map(load_intrinsics).transpose()?;
        let opts = LoadOptions {
            mesh_samples: self.mesh_samples,
            seed: self.seed,
            units: self.units,
        };
        let mut clouds = Vec::with_capacity(self.paths.len());
        let mut warnings = Vec::new();
        for (i, path) in self.paths.iter().enumerate() {
            let ext = path
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_ascii_lowercase();
            let mut c = match (k, ext.as_str()) {
                (Some(k), "png" | "npy") => load_depth(path, k)?,
                (None, "png") => {
                    return Err(CoreError::file(path, "a depth image needs --intrinsics"))
                }
                _ => {
                    let (c, w) = load_cloud(path, &opts)?;
                    warnings.extend(w);
                    c
                }
            };
            if let Some(t) = self.extrinsics.get(i) {
                apply_extrinsic(&mut c, load_extrinsic(t)?);
            }
            clouds.push(c);
        }
        Ok((fuse(clouds), warnings))
    }

    /// The object mask `path` of the one depth image these inputs are (see [`ObjectMask`]), in
    /// the frame [`InputSet::load`] puts the cloud in. Errors unless there is exactly one input
    /// and it is a depth image (with intrinsics), or when the mask does not fit it.
    pub fn load_mask(&self, path: &Path) -> Result<ObjectMask> {
        let is_depth = |p: &PathBuf| {
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            ["png", "npy"].contains(&ext.to_ascii_lowercase().as_str())
        };
        let (Some(k), [depth]) = (&self.intrinsics, self.paths.as_slice()) else {
            return Err(CoreError::InputSet(format!(
                "--mask belongs to one depth image (with --intrinsics); the run has {} inputs{}",
                self.paths.len(),
                if self.intrinsics.is_none() {
                    " and no --intrinsics"
                } else {
                    ""
                }
            )));
        };
        if !is_depth(depth) {
            return Err(CoreError::InputSet(format!(
                "--mask belongs to a depth image (.png or .npy with --intrinsics), not to {}",
                depth.display()
            )));
        }
        let extrinsic = self.extrinsics.first().map(load_extrinsic).transpose()?;
        ObjectMask::load(
            path,
            depth_image_size(depth)?,
            load_intrinsics(k)?,
            extrinsic,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::encode_ply_ascii;
    use crate::cloud::io::tests::{assert_err, tmp, write};

    fn set(paths: Vec<PathBuf>) -> InputSet {
        InputSet {
            paths,
            intrinsics: None,
            extrinsics: Vec::new(),
            units: Units::Metres,
            mesh_samples: 1000,
            seed: 0,
        }
    }

    #[test]
    fn two_inputs_fused_with_extrinsics() {
        let d = tmp();
        let a = write(
            &d,
            "a.ply",
            &encode_ply_ascii("a", &[[0.1, 0.0, 0.0]], None),
        );
        let b = write(
            &d,
            "b.ply",
            &encode_ply_ascii("b", &[[0.0, 0.2, 0.0], [0.0, 0.0, 0.3]], None),
        );
        let identity = write(&d, "id.txt", b"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
        // Second sensor: translated by (0, 0, 1).
        let shifted = write(&d, "up.txt", b"1 0 0 0\n0 1 0 0\n0 0 1 1\n0 0 0 1\n");
        let mut s = set(vec![a, b]);
        s.extrinsics = vec![identity, shifted];
        let (c, warnings) = s.load().unwrap();
        assert!(warnings.is_empty());
        assert_eq!(c.points.len(), 3);
        let close = |p: [f32; 3], q: [f32; 3]| p.iter().zip(q).all(|(x, y)| (x - y).abs() < 1e-6);
        assert!(close(c.points[0], [0.1, 0.0, 0.0]));
        assert!(close(c.points[1], [0.0, 0.2, 1.0]));
        assert!(close(c.points[2], [0.0, 0.0, 1.3]));
    }

    #[test]
    fn auto_units_warning_is_returned() {
        let d = tmp();
        let a = write(
            &d,
            "mm.ply",
            &encode_ply_ascii("mm", &[[0.0; 3], [10.0, 20.0, 30.0]], None),
        );
        let mut s = set(vec![a]);
        s.units = Units::Auto;
        let (c, warnings) = s.load().unwrap();
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("mm.ply") && warnings[0].contains("millimetres"));
        assert!((c.points[1][2] - 0.03).abs() < 1e-6);
    }

    #[test]
    fn extrinsics_count_must_match() {
        let d = tmp();
        let a = write(
            &d,
            "a.ply",
            &encode_ply_ascii("a", &[[0.1, 0.0, 0.0]], None),
        );
        let t = write(&d, "id.txt", b"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
        let mut s = set(vec![a]);
        s.extrinsics = vec![t.clone(), t];
        assert_err(
            s.load(),
            &["2 --extrinsic files for 1 inputs: give one per input or none"],
        );
    }

    #[test]
    fn depth_png_needs_intrinsics() {
        let d = tmp();
        // Never read: the missing intrinsics are refused first.
        let png = write(&d, "depth.png", b"not a png");
        let r = set(vec![png]).load();
        assert_err(r, &["depth.png", "a depth image needs --intrinsics"]);
    }
}
