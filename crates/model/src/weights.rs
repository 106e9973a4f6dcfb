//! The weights file: a JSON header (architecture, patch spec, constraints, training summary)
//! followed by burn's burnpack bytes. The header is checked before any tensor is touched, so a
//! file for another architecture or patch spec is refused with a message that says which.
use crate::network::{Net, NetConfig};
use crate::{ModelError, Result};
use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use rcvgrasp_core::{GraspConstraints, PatchSpec};
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::Path;

const MAGIC: &[u8; 12] = b"RCVGRASP-W1\n";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeightsHeader {
    pub net: NetConfig,
    pub spec: PatchSpec,
    pub constraints: GraspConstraints,
    /// Free-form training summary (command, seed, pairs seen, validation accuracy…).
    pub training: serde_json::Value,
}

fn err(path: &Path, m: impl std::fmt::Display) -> ModelError {
    ModelError::Weights {
        path: path.to_path_buf(),
        message: m.to_string(),
    }
}

/// Writes `net` with `header` to `path` atomically (temporary file, then rename).
pub fn save(net: &Net, header: &WeightsHeader, path: &Path) -> Result<()> {
    let json = serde_json::to_vec(header).expect("header serialises");
    let body = net
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| err(path, format!("cannot pack weights: {e:?}")))?;
    let mut bytes = Vec::with_capacity(MAGIC.len() + 8 + json.len() + body.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&json);
    bytes.extend_from_slice(&body);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|e| err(dir, format!("cannot create folder: {e}")))?;
    }
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, &bytes)
        .and_then(|_| fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = fs::remove_file(&tmp);
            err(path, format!("cannot write weights: {e}"))
        })
}

/// Reads only the header.
pub fn read_header(path: &Path) -> Result<(WeightsHeader, Vec<u8>)> {
    let bytes = fs::read(path).map_err(|e| err(path, format!("cannot read weights file: {e}")))?;
    if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
        return Err(err(path, "not an rcvgrasp weights file (bad magic bytes)"));
    }
    let n = u64::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 8].try_into().unwrap()) as usize;
    let start = MAGIC.len() + 8;
    if n > bytes.len() - start {
        return Err(err(
            path,
            "weights file is truncated (header runs past the end)",
        ));
    }
    let header: WeightsHeader = serde_json::from_slice(&bytes[start..start + n])
        .map_err(|e| err(path, format!("corrupt weights header: {e}")))?;
    Ok((header, bytes[start + n..].to_vec()))
}

/// Loads a network, refusing a file whose patch spec differs from `spec`.
pub fn load(path: &Path, spec: &PatchSpec, device: &Device) -> Result<(Net, WeightsHeader)> {
    let (header, body) = read_header(path)?;
    if header.spec != *spec {
        return Err(err(
            path,
            format!(
                "weights were trained for patch spec {:?}, this run uses {:?}",
                header.spec, spec
            ),
        ));
    }
    let record = ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(body))
        .map_err(|e| err(path, format!("corrupt or truncated weights body: {e:?}")))?;
    let net = Net::new(&header.net, device)
        .try_load_record(record)
        .map_err(|e| {
            err(
                path,
                format!("weights do not fit the architecture in the header: {e:?}"),
            )
        })?;
    Ok((net, header))
}
