//! Arrays from the Python side: native-endian float32 `bytes`, three per row.
use crate::errors::value;
use pyo3::PyResult;
use rcvgrasp_core::geometry::P3;

/// Rows of three float32 in `bytes`; `what` names the array in errors.
pub fn rows(bytes: &[u8], what: &str) -> PyResult<Vec<P3>> {
    if !bytes.len().is_multiple_of(12) {
        return Err(value(format!(
            "{what}: {} bytes are not whole rows of three float32",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(12)
        .map(|r| {
            let f = |k: usize| f32::from_ne_bytes([r[k], r[k + 1], r[k + 2], r[k + 3]]);
            [f(0), f(4), f(8)]
        })
        .collect())
}

/// The first row of `rows` with a NaN or infinite value.
fn first_non_finite(rows: &[P3]) -> Option<usize> {
    rows.iter().position(|p| p.iter().any(|v| !v.is_finite()))
}

/// Normals for `n` points: finite and non-zero, scaled to unit length where they are not.
pub fn normals(bytes: &[u8], n: usize) -> PyResult<Vec<P3>> {
    let mut rows = rows(bytes, "normals")?;
    if rows.len() != n {
        return Err(value(format!(
            "normals has {} rows for {n} points: give one normal per point",
            rows.len()
        )));
    }
    if let Some(i) = first_non_finite(&rows) {
        return Err(value(format!("normal {i} has a non-finite value")));
    }
    for (i, v) in rows.iter_mut().enumerate() {
        let len = v.iter().map(|x| x * x).sum::<f32>().sqrt();
        if len < 1e-12 {
            return Err(value(format!(
                "normal {i} is zero: a normal needs a direction"
            )));
        }
        // Unit normals (a loader's) are kept bit for bit.
        if (len - 1.0).abs() > 1e-4 {
            *v = v.map(|x| x / len);
        }
    }
    Ok(rows)
}

/// Sensor origins: finite.
pub fn viewpoints(bytes: &[u8]) -> PyResult<Vec<P3>> {
    let rows = rows(bytes, "viewpoint")?;
    if let Some(i) = first_non_finite(&rows) {
        return Err(value(format!("viewpoint {i} has a non-finite value")));
    }
    Ok(rows)
}

/// `rows` as native-endian float32 bytes.
pub fn to_bytes(rows: &[P3]) -> Vec<u8> {
    rows.iter()
        .flatten()
        .flat_map(|v| v.to_ne_bytes())
        .collect()
}
