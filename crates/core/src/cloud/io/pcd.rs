//! PCD (`DATA ascii`, `binary` and `binary_compressed`) with `pcd-rs`.
use std::path::Path;

use super::{check_nonempty, check_point_count, ferr, is_finite3, read_bytes};
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use crate::geometry::{bounds, normalize, P3};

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

/// The first value of a little-endian field of `kind` at the start of `bytes`.
fn le_value(bytes: &[u8], kind: pcd_rs::ValueKind) -> f64 {
    use pcd_rs::ValueKind as K;
    let b4 = || -> [u8; 4] { bytes[..4].try_into().expect("4 bytes") };
    let b8 = || -> [u8; 8] { bytes[..8].try_into().expect("8 bytes") };
    match kind {
        K::U8 => bytes[0] as f64,
        K::I8 => bytes[0] as i8 as f64,
        K::U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as f64,
        K::I16 => i16::from_le_bytes([bytes[0], bytes[1]]) as f64,
        K::U32 => u32::from_le_bytes(b4()) as f64,
        K::I32 => i32::from_le_bytes(b4()) as f64,
        K::F32 => f32::from_le_bytes(b4()) as f64,
        K::U64 => u64::from_le_bytes(b8()) as f64,
        K::I64 => i64::from_le_bytes(b8()) as f64,
        K::F64 => f64::from_le_bytes(b8()),
    }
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
        PcdMeta::from_reader(&mut rest).map_err(|e| CoreError::parse(path, "bad PCD header", e))?;
    let n = usize::try_from(meta.num_points)
        .map_err(|_| ferr(path, "bad PCD header: POINTS too large"))?;
    if n == 0 {
        return Err(ferr(path, "empty point cloud: PCD header says POINTS 0"));
    }
    check_point_count(path, n)?;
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

    let cap = n.min(bytes.len());
    let mut points = Vec::with_capacity(cap);
    let mut normals = Vec::with_capacity(if normal_ix.is_some() { cap } else { 0 });
    let mut count = 0usize;
    let mut push = |i: usize, p: P3, nrm: Option<P3>| -> Result<()> {
        count += 1;
        if !is_finite3(&p) {
            if organised {
                return Ok(());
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
        Ok(())
    };
    if meta.data == DataKind::Binary {
        // Fixed-size records (size checked above): the fields are read straight from the bytes,
        // without a record object per point (5× faster than the crate's reader on 100 k points,
        // `benches/detect.rs`, parse).
        let mut offsets = Vec::with_capacity(meta.field_defs.len());
        let mut at = 0usize;
        for f in meta.field_defs.iter() {
            offsets.push((at, f.kind));
            at += f.count as usize * f.kind.byte_size();
        }
        let value = |record: &[u8], j: usize| -> f32 {
            let (off, kind) = offsets[j];
            le_value(&record[off..], kind) as f32
        };
        for (i, record) in rest[..payload_size].chunks_exact(record_size).enumerate() {
            let p = [value(record, xi), value(record, yi), value(record, zi)];
            let nrm =
                normal_ix.map(|[a, b, c]| [value(record, a), value(record, b), value(record, c)]);
            push(i, p, nrm)?;
        }
    } else {
        let reader =
            DynReader::from_bytes(&bytes).map_err(|e| CoreError::parse(path, "bad PCD", e))?;
        for (i, rec) in reader.enumerate() {
            let rec = rec.map_err(|e| {
                CoreError::parse(path, format!("malformed or truncated PCD at point {i}"), e)
            })?;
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
            push(i, p, nrm)?;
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
    let inside = bounds(&points)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::load_npy_points;
    use crate::cloud::io::tests::{assert_err, data, tmp, write};

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn pcd_real_files() {
        let k = load_pcd(data("scenes/gpd/krylon.pcd")).unwrap();
        assert_eq!(k.points.len(), 4467);
        // Object-centred: the default viewpoint (origin) is inside the object, so none is kept.
        assert!(k.viewpoints.is_empty());
        let t = load_pcd(data("scenes/gpd/table_mug.pcd")).unwrap();
        assert_eq!(t.points.len(), 104444);
        assert_eq!(t.viewpoints, vec![[0.0; 3]]);
        let (lo, hi) = crate::geometry::bounds(&t.points).unwrap();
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

    /// The direct read of `DATA binary` gives what the crate's reader gives for the same values
    /// written as ascii: mixed field types (i16 x, f64 y, f32 z, u32 rgb between the coordinates
    /// and the normals), an organised cloud with a NaN pixel dropped, normals renormalised.
    #[test]
    fn binary_pcd_reads_like_its_ascii_twin() {
        let dir = tmp();
        let hdr = "VERSION 0.7\nFIELDS x y z rgb normal_x normal_y normal_z\nSIZE 2 8 4 4 4 4 4\n\
                   TYPE I F F U F F F\nCOUNT 1 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 2\n\
                   VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\n";
        let rows: [(i16, f64, f32, u32, [f32; 3]); 4] = [
            (1, 0.25, 0.5, 7, [0.0, 0.0, 2.0]),
            (-3, 1.5, f32::NAN, 8, [1.0, 0.0, 0.0]),
            (2, -0.125, 0.75, 9, [0.0, 3.0, 4.0]),
            (0, 2.0, 1.0, 10, [0.0, -1.0, 0.0]),
        ];
        let mut bin = format!("{hdr}DATA binary\n").into_bytes();
        let mut ascii = format!("{hdr}DATA ascii\n");
        for (x, y, z, rgb, n) in rows {
            bin.extend(x.to_le_bytes());
            bin.extend(y.to_le_bytes());
            bin.extend(z.to_le_bytes());
            bin.extend(rgb.to_le_bytes());
            n.iter().for_each(|v| bin.extend(v.to_le_bytes()));
            ascii += &format!("{x} {y} {z} {rgb} {} {} {}\n", n[0], n[1], n[2]);
        }
        let b = load_pcd(write(&dir, "b.pcd", &bin)).unwrap();
        let a = load_pcd(write(&dir, "a.pcd", ascii.as_bytes())).unwrap();
        assert_eq!(b, a);
        assert_eq!(
            b.points,
            vec![[1.0, 0.25, 0.5], [2.0, -0.125, 0.75], [0.0, 2.0, 1.0]]
        );
        assert_eq!(b.normals.as_ref().unwrap()[1], [0.0, 0.6, 0.8]);
    }

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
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
}
