//! `.npy` arrays: point clouds (`N×3`, `H×W×3`) and depth images read with `npyz`, and the one
//! `.npy` writer of the project.
use std::path::Path;

use super::{check_finite, check_nonempty, check_point_count, ferr, is_finite3, read_bytes};
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use crate::geometry::P3;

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
pub fn read_npy_f32(path: &Path) -> Result<(Vec<usize>, Vec<f32>)> {
    use npyz::{NpyFile, Order};

    let bytes = read_bytes(path)?;
    check_npy_header_length(path, &bytes)?;
    let npy = NpyFile::new(&bytes[..]).map_err(|e| CoreError::parse(path, "bad .npy header", e))?;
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
            CoreError::parse(
                path,
                format!(
                    "truncated .npy: the file ends before the {total} values of shape {shape:?}"
                ),
                e,
            )
        } else {
            CoreError::parse(path, "malformed .npy data", e)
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
        [_, _] | [_, _, 1] => {
            return Err(ferr(
                path,
                format!("wrong .npy shape {shape:?}: need N×3 or H×W×3 points (an H×W depth image needs --intrinsics)"),
            ))
        }
        _ => {
            return Err(ferr(
                path,
                format!("wrong .npy shape {shape:?}: need N×3 or H×W×3 points"),
            ))
        }
    };
    check_point_count(path, values.len() / 3)?;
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

/// A NumPy `.npy` (format 1.0) of little-endian float32 `values` in C order with the given
/// `shape`, byte for byte as `numpy.save` writes it (header padded with spaces to a multiple of
/// 64 bytes and ended by a newline). Panics when `values` does not hold `shape`'s product.
pub fn encode_npy_f32(shape: &[usize], values: &[f32]) -> Vec<u8> {
    assert_eq!(
        shape.iter().product::<usize>(),
        values.len(),
        "values do not fill shape {shape:?}"
    );
    let dims = match shape {
        [n] => format!("{n},"),
        _ => shape
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join(", "),
    };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({dims}), }}");
    // Magic (6) + version (2) + length (2) + header + '\n' must be a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * values.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::cloud::io::tests::{assert_err, data, tmp, write};
    use crate::cloud::io::{load_cloud, load_depth, LoadOptions};
    use npyz::WriterBuilder;
    use std::path::PathBuf;

    #[test]
    fn written_npy_reads_back() {
        let dir = tmp();
        let vals: Vec<f32> = (0..6).map(|i| i as f32 * 0.5 - 1.0).collect();
        for shape in [vec![6], vec![2, 3], vec![1, 2, 3]] {
            let bytes = encode_npy_f32(&shape, &vals);
            assert_eq!((bytes.len() - 4 * vals.len()) % 64, 0);
            let p = write(&dir, "w.npy", &bytes);
            assert_eq!(read_npy_f32(&p).unwrap(), (shape, vals.clone()));
        }
        let bytes = encode_npy_f32(&[2, 3], &vals);
        assert!(String::from_utf8_lossy(&bytes[..128]).contains("'shape': (2, 3), }"));
        let bytes = encode_npy_f32(&[0, 17], &[]);
        let p = write(&dir, "empty.npy", &bytes);
        assert_eq!(read_npy_f32(&p).unwrap(), (vec![0, 17], vec![]));
    }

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

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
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

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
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
        let k = Intrinsics::new(1.0, 1.0, 0.0, 0.0);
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
}
