//! The weights file: safetensors (one `f32` tensor per dense layer, named by its dotted path,
//! weights `[d_in, d_out]`, biases `[d_out]`) with a JSON header in the safetensors metadata
//! under `rcvgrasp`: architecture, patch spec, label convention, training provenance.
//!
//! Reading needs no deep-learning framework, so inference (`detect`, the library, the Python
//! package) builds without burn. The header is validated before any tensor is touched, then every
//! tensor the architecture needs is checked for presence, shape and finite values.
use crate::config::NetConfig;
use crate::{ModelError, Result};
use rcvgrasp_core::io_util::write_atomic;
use rcvgrasp_core::{GraspConstraints, PatchSpec};
use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensors;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The header's schema name; a file with another one is refused.
pub const WEIGHTS_SCHEMA: &str = "rcvgrasp.weights/2";
/// Metadata key of the JSON header.
const HEADER_KEY: &str = "rcvgrasp";
/// What a raw network output means.
pub const LABEL_CONVENTION: &str =
    "thesis: logit of P(not graspable); grasp probability = 1 - sigmoid(logit)";

/// Everything a weights file says about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeightsHeader {
    pub schema: String,
    pub net: NetConfig,
    /// The patches the network was trained on: detection cuts exactly these.
    pub spec: PatchSpec,
    /// The constraints of the training labels (for the thesis labels: what the network learned).
    pub constraints: GraspConstraints,
    pub label_convention: String,
    /// Free-form training provenance (command, seed, pairs seen, validation accuracy…).
    pub training: serde_json::Value,
}

impl WeightsHeader {
    pub fn new(
        net: NetConfig,
        spec: PatchSpec,
        constraints: GraspConstraints,
        training: serde_json::Value,
    ) -> Self {
        Self {
            schema: WEIGHTS_SCHEMA.into(),
            net,
            spec,
            constraints,
            label_convention: LABEL_CONVENTION.into(),
            training,
        }
    }
}

/// One `f32` tensor: its shape and row-major values.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedTensor {
    pub shape: Vec<usize>,
    pub values: Vec<f32>,
}

/// Tensors by dotted parameter path (`encoder.sa1.layers.0.weight`, …).
pub type Tensors = BTreeMap<String, NamedTensor>;

fn weights_error(source: &str, message: impl std::fmt::Display) -> ModelError {
    ModelError::Weights {
        source_name: source.to_string(),
        message: message.to_string(),
    }
}

/// Serialises `tensors` with `header` into safetensors bytes.
pub fn to_bytes(tensors: &Tensors, header: &WeightsHeader) -> Vec<u8> {
    let raw: Vec<(String, Vec<usize>, Vec<u8>)> = tensors
        .iter()
        .map(|(name, t)| {
            let bytes = t.values.iter().flat_map(|v| v.to_le_bytes()).collect();
            (name.clone(), t.shape.clone(), bytes)
        })
        .collect();
    let views: Vec<(String, TensorView)> = raw
        .iter()
        .map(|(name, shape, bytes)| {
            let view = TensorView::new(Dtype::F32, shape.clone(), bytes).expect("shape fits data");
            (name.clone(), view)
        })
        .collect();
    let json = serde_json::to_string(header).expect("header serialises");
    let meta = HashMap::from([(HEADER_KEY.to_string(), json)]);
    safetensors::serialize(views, &Some(meta)).expect("in-memory serialisation")
}

/// Writes a weights file atomically (a reader never sees half a file).
pub fn save(tensors: &Tensors, header: &WeightsHeader, path: &Path) -> Result<()> {
    Ok(write_atomic(path, &to_bytes(tensors, header))?)
}

/// Reads and validates the header and every tensor the header's architecture needs.
/// `source` names the bytes in error messages (a path, or `built-in weights`).
pub fn from_bytes(bytes: &[u8], source: &str) -> Result<(WeightsHeader, Tensors)> {
    let (_, meta) = SafeTensors::read_metadata(bytes).map_err(|e| {
        weights_error(
            source,
            format!("not a safetensors weights file, or truncated ({e:?})"),
        )
    })?;
    let json = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get(HEADER_KEY))
        .ok_or_else(|| weights_error(source, "safetensors file without an rcvgrasp header"))?;
    let header: WeightsHeader = serde_json::from_str(json)
        .map_err(|e| weights_error(source, format!("corrupt weights header: {e}")))?;
    if header.schema != WEIGHTS_SCHEMA {
        return Err(weights_error(
            source,
            format!(
                "weights schema `{}`, this build reads `{WEIGHTS_SCHEMA}`",
                header.schema
            ),
        ));
    }
    header
        .spec
        .validate()
        .map_err(|e| weights_error(source, format!("bad patch spec in header: {e}")))?;
    header
        .net
        .validate(&header.spec)
        .map_err(|e| weights_error(source, format!("bad architecture in header: {e}")))?;
    let file = SafeTensors::deserialize(bytes)
        .map_err(|e| weights_error(source, format!("corrupt tensor data ({e:?})")))?;
    let mut tensors = Tensors::new();
    for (layer, d_in, d_out) in header.net.layers() {
        for (suffix, shape) in [("weight", vec![d_in, d_out]), ("bias", vec![d_out])] {
            let name = format!("{layer}.{suffix}");
            let view = file
                .tensor(&name)
                .map_err(|_| weights_error(source, format!("tensor `{name}` is missing")))?;
            if view.dtype() != Dtype::F32 || view.shape() != shape.as_slice() {
                return Err(weights_error(
                    source,
                    format!(
                        "tensor `{name}` is {:?} {:?}, the architecture needs F32 {shape:?}",
                        view.dtype(),
                        view.shape()
                    ),
                ));
            }
            let values: Vec<f32> = view
                .data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            if values.iter().any(|v| !v.is_finite()) {
                return Err(weights_error(
                    source,
                    format!("tensor `{name}` holds a non-finite value"),
                ));
            }
            tensors.insert(name, NamedTensor { shape, values });
        }
    }
    Ok((header, tensors))
}

/// [`from_bytes`] on a file.
pub fn load(path: &Path) -> Result<(WeightsHeader, Tensors)> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| weights_error(&name, format!("cannot read weights file: {e}")))?;
    from_bytes(&bytes, &name)
}
