//! `rcvgrasp.detect`: arrays in, the `detect --out` JSON and the GraspGroup rows out, through the
//! library's one detection call ([`DetectOptions::run_masked`]) with the GIL released.
use crate::arrays;
use crate::errors;
use crate::gripper::PyGripper;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rcvgrasp_core::camera::{extrinsics_from_matrix, Intrinsics};
use rcvgrasp_core::cloud::io::{load_extrinsic, load_intrinsics};
use rcvgrasp_core::cloud::object_mask::ObjectMask;
use rcvgrasp_core::cloud::PointCloud;
use rcvgrasp_core::detect::options::{parse, DetectOptions};
use rcvgrasp_core::detect::output::{graspgroup_rows, GraspReport};
use rcvgrasp_core::scorer::{AnalyticScorer, PairScorer};
use rcvgrasp_core::{GraspConstraints, PatchSpec};
use rcvgrasp_model::{LearnedScorer, ShippedModel};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The built-in models, decoded once per process (a detection then costs no weight loading).
fn shipped(model: &str) -> PyResult<&'static LearnedScorer> {
    static MECHANICS: OnceLock<LearnedScorer> = OnceLock::new();
    static THESIS: OnceLock<LearnedScorer> = OnceLock::new();
    let (cell, which) = match model {
        "mechanics" => (&MECHANICS, ShippedModel::Mechanics),
        "thesis" => (&THESIS, ShippedModel::Thesis),
        other => {
            return Err(errors::value(format!(
                "unknown model `{other}` (mechanics, thesis)"
            )))
        }
    };
    if let Some(s) = cell.get() {
        return Ok(s);
    }
    let s = LearnedScorer::shipped(which).map_err(errors::model)?;
    Ok(cell.get_or_init(|| s))
}

/// The scorer a detection uses, borrowed when built in.
enum Scorer {
    Shipped(&'static LearnedScorer),
    Owned(Box<dyn PairScorer + Send>),
}

impl Scorer {
    /// As `detect --scorer KIND [--model M] [--weights FILE]` builds it.
    fn new(kind: &str, model: &str, weights: Option<PathBuf>) -> PyResult<Self> {
        match (kind, weights) {
            ("model", None) => Ok(Scorer::Shipped(shipped(model)?)),
            ("model", Some(path)) => Ok(Scorer::Owned(Box::new(
                LearnedScorer::load(&path).map_err(errors::model)?,
            ))),
            ("analytic", _) => Ok(Scorer::Owned(Box::new(AnalyticScorer::new(
                PatchSpec::default(),
                GraspConstraints::default(),
            )))),
            (other, _) => Err(errors::value(format!(
                "unknown scorer `{other}` (model, analytic)"
            ))),
        }
    }

    fn get(&self) -> &dyn PairScorer {
        match self {
            Scorer::Shipped(s) => *s,
            Scorer::Owned(s) => s.as_ref(),
        }
    }
}

/// Runs detection; returns the JSON document (`detect --out`'s schema) and the `K×17`
/// GraspGroup rows as float32 bytes.
#[pyfunction]
#[pyo3(signature = (points, normals, viewpoints, gripper, *, scorer, model, weights, samples, seed, threshold, top, pairing, ranking, sampling, patch_mode, all_pairs, voxel_mm, keep_outliers, crop, remove_plane_mm, support_plane, up, frame, inputs, mask=None, mask_shape=None, intrinsics_file=None, intrinsics=None, extrinsic_file=None, extrinsic=None))]
#[allow(clippy::too_many_arguments)] // one argument per keyword of `rcvgrasp.detect`
pub fn detect(
    py: Python<'_>,
    points: &[u8],
    normals: Option<&[u8]>,
    viewpoints: &[u8],
    gripper: &PyGripper,
    scorer: &str,
    model: &str,
    weights: Option<PathBuf>,
    samples: usize,
    seed: u64,
    threshold: f32,
    top: usize,
    pairing: &str,
    ranking: &str,
    sampling: &str,
    patch_mode: &str,
    all_pairs: bool,
    voxel_mm: f32,
    keep_outliers: bool,
    crop: Option<[f32; 6]>,
    remove_plane_mm: Option<f32>,
    support_plane: Option<[f32; 4]>,
    up: Option<[f32; 3]>,
    frame: String,
    inputs: Vec<String>,
    mask: Option<&[u8]>,
    mask_shape: Option<(usize, usize)>,
    intrinsics_file: Option<PathBuf>,
    intrinsics: Option<[[f32; 3]; 3]>,
    extrinsic_file: Option<PathBuf>,
    extrinsic: Option<[[f32; 4]; 4]>,
) -> PyResult<(String, Py<PyBytes>)> {
    let opts = DetectOptions {
        samples,
        sampling: parse::sampling(sampling).map_err(errors::core)?,
        seed,
        patch_mode: parse::patch_mode(patch_mode).map_err(errors::core)?,
        threshold,
        top,
        pairing: parse::pairing(pairing).map_err(errors::core)?,
        ranking: parse::ranking(ranking).map_err(errors::core)?,
        all_pairs,
        voxel_mm,
        keep_outliers,
        crop,
        remove_plane_mm,
        support_plane,
        up,
        // One viewpoint → the single-view path, as in the CLI (`--views auto`).
        ..DetectOptions::default()
    };
    opts.config().map_err(errors::core)?;
    let mask = match mask.zip(mask_shape) {
        Some((labels, (height, width))) => Some(object_mask(
            labels,
            (width, height),
            (intrinsics_file, intrinsics),
            (extrinsic_file, extrinsic),
        )?),
        None => None,
    };
    let points = arrays::rows(points, "points")?;
    let cloud = PointCloud {
        normals: normals
            .map(|n| arrays::normals(n, points.len()))
            .transpose()?,
        viewpoints: arrays::viewpoints(viewpoints)?,
        points,
    };
    let scorer = Scorer::new(scorer, model, weights)?;
    let gripper = &gripper.0;
    let (json, rows) = py
        .allow_threads(|| -> rcvgrasp_core::Result<_> {
            let s = scorer.get();
            let d = opts.run_masked(cloud, mask, gripper, s)?;
            let report = GraspReport::new(
                frame,
                inputs,
                s.name().to_string(),
                gripper,
                &d.grasps,
                &d.stats,
            )
            .with_single_view(d.single_view.as_ref());
            let json = serde_json::to_string_pretty(&report)
                .expect("the report is plain data, it always serialises");
            Ok((json, graspgroup_rows(&d.grasps, gripper)))
        })
        .map_err(errors::core)?;
    let rows: Vec<u8> = rows.iter().flat_map(|v| v.to_ne_bytes()).collect();
    Ok((json, PyBytes::new(py, &rows).unbind()))
}

/// The object mask of `detect(mask=…)`: native-endian `u16` labels of `size` (width, height),
/// the depth camera's intrinsics and its camera → cloud transform, each a file (the CLI's
/// formats) or a matrix.
fn object_mask(
    labels: &[u8],
    (width, height): (usize, usize),
    intrinsics: (Option<PathBuf>, Option<[[f32; 3]; 3]>),
    extrinsic: (Option<PathBuf>, Option<[[f32; 4]; 4]>),
) -> PyResult<ObjectMask> {
    let k = match intrinsics {
        (Some(path), _) => load_intrinsics(path).map_err(errors::core)?,
        (None, Some(k)) => {
            Intrinsics::from_matrix(&k).map_err(|e| errors::value(format!("intrinsics: {e}")))?
        }
        (None, None) => {
            return Err(errors::value(
                "mask needs intrinsics: the depth camera's K (a 3×3 array or its file)",
            ))
        }
    };
    let t = match extrinsic {
        (Some(path), _) => Some(load_extrinsic(path).map_err(errors::core)?),
        (None, Some(t)) => {
            Some(extrinsics_from_matrix(&t).map_err(|e| errors::value(format!("extrinsic: {e}")))?)
        }
        (None, None) => None,
    };
    let labels = labels
        .chunks_exact(2)
        .map(|b| u16::from_ne_bytes([b[0], b[1]]))
        .collect();
    ObjectMask::new(width, height, labels, k, t).map_err(errors::value)
}
