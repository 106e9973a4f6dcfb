//! `rcvgrasp.load`: every input the CLI reads, through the same library call (`InputSet`).
use crate::arrays::to_bytes;
use crate::errors;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rcvgrasp_core::cloud::inputs::InputSet;
use rcvgrasp_core::cloud::io::Units;
use std::path::PathBuf;

/// Points, normals (or `None`), viewpoints (each float32 rows as bytes) and the loader warnings.
type Loaded = (Py<PyBytes>, Option<Py<PyBytes>>, Py<PyBytes>, Vec<String>);

/// Loads one input as `detect INPUT` would (same units rule, mesh sampling and seed).
#[pyfunction]
#[pyo3(signature = (path, units, mesh_samples, seed, intrinsics, extrinsic))]
pub fn load(
    py: Python<'_>,
    path: PathBuf,
    units: &str,
    mesh_samples: usize,
    seed: u64,
    intrinsics: Option<PathBuf>,
    extrinsic: Option<PathBuf>,
) -> PyResult<Loaded> {
    let units: Units = units.parse().map_err(errors::core)?;
    if !(1_000..=5_000_000).contains(&mesh_samples) {
        return Err(errors::value(format!(
            "mesh_samples must be in 1000..=5000000, got {mesh_samples}"
        )));
    }
    let set = InputSet {
        paths: vec![path],
        intrinsics,
        extrinsics: extrinsic.into_iter().collect(),
        units,
        mesh_samples,
        seed,
    };
    let (cloud, warnings) = py.allow_threads(|| set.load()).map_err(errors::core)?;
    Ok((
        PyBytes::new(py, &to_bytes(&cloud.points)).unbind(),
        cloud
            .normals
            .as_ref()
            .map(|n| PyBytes::new(py, &to_bytes(n)).unbind()),
        PyBytes::new(py, &to_bytes(&cloud.viewpoints)).unbind(),
        warnings,
    ))
}
