//! ACRONYM as published: one grasp file per object (`.h5`) holding the Panda poses, FleX's
//! `object_in_gripper` labels and the mesh it names (`object/file`, scaled by `object/scale`).
//! Read with `hdf5-reader` (pure Rust, no libhdf5).
use crate::error::{CoreError, Result};
use crate::mesh::TriMesh;
use hdf5_reader::Hdf5File;
use std::path::{Path, PathBuf};

/// One ACRONYM grasp file: poses (gripper → scaled mesh, row-major), labels, and the object.
#[derive(Clone, Debug)]
pub struct AcronymFile {
    pub transforms: Vec<[[f32; 4]; 4]>,
    pub object_in_gripper: Vec<bool>,
    /// `object/file` as stored, e.g. `meshes/Mug/10f6….obj`.
    pub object_file: String,
    pub object_scale: f32,
    /// `object/friction`, `object/density`, `object/mass` when present (FleX's settings).
    pub friction: Option<f32>,
    pub density: Option<f32>,
    pub mass: Option<f32>,
    pub gripper: Option<String>,
}

fn h5_err(path: &Path, what: &str, e: impl std::error::Error + Send + Sync + 'static) -> CoreError {
    CoreError::parse(path, format!("ACRONYM grasp file: {what}"), e)
}

/// Reads the datasets ACRONYM's loader (`acronym_tools.load_grasps`) reads, and the object's
/// physical settings when present. Counts must agree; every pose must be finite.
pub fn load_acronym_h5(path: &Path) -> Result<AcronymFile> {
    let f = Hdf5File::open(path).map_err(|e| h5_err(path, "cannot open as HDF5", e))?;
    let ds = |name: &str| f.dataset(name).map_err(|e| h5_err(path, name, e));
    let t = ds("grasps/transforms")?;
    if t.shape().len() != 3 || t.shape()[1] != 4 || t.shape()[2] != 4 {
        return Err(CoreError::file(
            path,
            format!(
                "grasps/transforms has shape {:?}, expected (N, 4, 4)",
                t.shape()
            ),
        ));
    }
    let flat = t
        .read_array::<f64>()
        .map_err(|e| h5_err(path, "grasps/transforms", e))?;
    let flat: Vec<f64> = flat.iter().copied().collect();
    if flat.iter().any(|v| !v.is_finite()) {
        return Err(CoreError::file(
            path,
            "grasps/transforms holds non-finite values",
        ));
    }
    let transforms: Vec<[[f32; 4]; 4]> = flat
        .chunks_exact(16)
        .map(|c| std::array::from_fn(|r| std::array::from_fn(|k| c[r * 4 + k] as f32)))
        .collect();
    let q = "grasps/qualities/flex/object_in_gripper";
    let labels: Vec<bool> = ds(q)?
        .read_array::<i64>()
        .map_err(|e| h5_err(path, q, e))?
        .iter()
        .map(|&v| v != 0)
        .collect();
    if labels.len() != transforms.len() {
        return Err(CoreError::file(
            path,
            format!("{} labels for {} grasps", labels.len(), transforms.len()),
        ));
    }
    let object_file = ds("object/file")?
        .read_string()
        .map_err(|e| h5_err(path, "object/file", e))?;
    let scalar = |name: &str| -> Option<f32> {
        let a = f.dataset(name).ok()?.read_array::<f64>().ok()?;
        a.iter().next().map(|&v| v as f32)
    };
    let object_scale = scalar("object/scale")
        .filter(|s| s.is_finite() && *s > 0.0)
        .ok_or_else(|| CoreError::file(path, "object/scale is missing or not > 0"))?;
    Ok(AcronymFile {
        transforms,
        object_in_gripper: labels,
        object_file,
        object_scale,
        friction: scalar("object/friction"),
        density: scalar("object/density"),
        mass: scalar("object/mass"),
        gripper: f
            .dataset("gripper/type")
            .ok()
            .and_then(|d| d.read_string().ok()),
    })
}

impl AcronymFile {
    /// Where the named mesh is: `object/file` under `mesh_root`, else its file name beside the
    /// `.h5` (how the development data keeps it, prefixed with the category: `Mug_<id>.obj`).
    pub fn mesh_path(&self, h5: &Path, mesh_root: Option<&Path>) -> Option<PathBuf> {
        let named = Path::new(&self.object_file);
        let dir = h5.parent().unwrap_or(Path::new("."));
        let mut tries = Vec::new();
        if let Some(root) = mesh_root {
            tries.push(root.join(named));
        }
        if let Some(name) = named.file_name() {
            tries.push(dir.join(name));
            if let Some(cat) = named.parent().and_then(|p| p.file_name()) {
                let mut n = cat.to_os_string();
                n.push("_");
                n.push(name);
                tries.push(dir.join(n));
            }
        }
        tries.into_iter().find(|p| p.is_file())
    }

    /// The mesh in metres: `object/file` loaded and multiplied by `object/scale`.
    pub fn load_mesh(&self, mesh_path: &Path) -> Result<TriMesh> {
        let mut mesh = crate::cloud::io::load_mesh(mesh_path, crate::cloud::io::Units::Metres)?;
        for v in &mut mesh.vertices {
            for c in v.iter_mut() {
                *c *= self.object_scale;
            }
        }
        Ok(mesh)
    }

    /// Object name for reports: `Mug/10f6e…` from `meshes/Mug/10f6e….obj`.
    pub fn object_name(&self) -> String {
        let p = Path::new(&self.object_file);
        let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned());
        let cat = p
            .parent()
            .and_then(|c| c.file_name())
            .map(|s| s.to_string_lossy().into_owned());
        match (cat, stem) {
            (Some(c), Some(s)) => format!("{c}/{s}"),
            (None, Some(s)) => s,
            _ => self.object_file.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn reads_the_published_mug_file() {
        let dir = crate::cloud::io::tests::data("grasps/acronym");
        let h5 = dir.join("Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5");
        let a = load_acronym_h5(&h5).unwrap();
        assert_eq!(a.transforms.len(), 2000);
        assert_eq!(a.object_in_gripper.iter().filter(|&&s| s).count(), 1290);
        assert_eq!(a.object_name(), "Mug/10f6e09036350e92b3f21f1137c3c347");
        assert_eq!(a.gripper.as_deref(), Some("panda"));
        // The same poses as the converted .npy.
        let (t, ok) = super::super::load_acronym_npy(
            dir.join("Mug_grasps_transforms.npy"),
            dir.join("Mug_grasps_success.npy"),
        )
        .unwrap();
        assert_eq!(ok, a.object_in_gripper);
        assert_eq!(t[17], a.transforms[17]);
        let mesh = a.load_mesh(&a.mesh_path(&h5, None).unwrap()).unwrap();
        let (lo, hi) = mesh.bounds().unwrap();
        assert!(((hi[0] - lo[0]) - 0.076).abs() < 2e-3, "{lo:?} {hi:?}");
        assert!(load_acronym_h5(&dir.join("Mug_grasps_success.npy")).is_err());
    }
}
