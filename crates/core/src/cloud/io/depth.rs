//! Depth images (16-bit PNG in millimetres, float `.npy` in metres) back-projected through the
//! pinhole model of [`crate::camera`], and the camera files: intrinsics (3×3 text or gqcnn
//! `.intr` JSON) and 4×4 extrinsics.
use std::path::Path;

use super::{decode_png, extension, ferr};
use crate::camera::{parse_extrinsics, Extrinsics, Intrinsics};
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};

pub use crate::camera::parse_matrix;

/// Parses camera intrinsics text (see [`Intrinsics::parse`]): a 3×3 matrix or a gqcnn `.intr`
/// JSON object.
pub fn parse_intrinsics(text: &str) -> Result<Intrinsics> {
    Intrinsics::parse(text)
}

/// Reads and parses an intrinsics file (see [`Intrinsics::parse`]).
pub fn load_intrinsics(path: impl AsRef<Path>) -> Result<Intrinsics> {
    let path = path.as_ref();
    let text =
        std::fs::read_to_string(path).map_err(|e| CoreError::io(path, "cannot read file", e))?;
    Intrinsics::parse(&text).map_err(|e| e.in_file(path))
}

/// Reads a rigid transform (sensor → target frame): a 4×4 matrix (last row `0 0 0 1`, rotation
/// orthonormal and not a reflection) or an autolab `.tf` file ([`parse_extrinsics`]).
pub fn load_extrinsic(path: impl AsRef<Path>) -> Result<Extrinsics> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|e| CoreError::io(path, "cannot read extrinsic", e))?;
    parse_extrinsics(&text).map_err(|e| CoreError::file(path, e))
}

/// Back-projects a row-major depth image (metres) through pinhole intrinsics `k`
/// ([`Intrinsics::backproject`]): pixel `(u, v)` with depth `z` becomes
/// `((u - cx - s·y')·z/fx, y'·z, z)` with `y' = (v - cy)/fy`. Pixels with depth 0, negative, NaN or
/// infinite are skipped. The viewpoint is the origin (camera frame).
pub fn depth_to_cloud(
    depth: &[f32],
    width: usize,
    height: usize,
    k: Intrinsics,
) -> Result<PointCloud> {
    k.validate().map_err(CoreError::Input)?;
    if width.checked_mul(height) != Some(depth.len()) {
        return Err(CoreError::Input(format!(
            "depth image has {} values, expected {width} x {height}",
            depth.len()
        )));
    }
    let mut points = Vec::new();
    for v in 0..height {
        for u in 0..width {
            let z = depth[v * width + u];
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            points.push(k.backproject(u as f32, v as f32, z));
        }
    }
    if points.is_empty() {
        return Err(CoreError::Input("depth image has no valid pixels".into()));
    }
    Ok(PointCloud {
        points,
        normals: None,
        viewpoints: vec![[0.0; 3]],
    })
}

/// Loads a depth image and back-projects it (see [`depth_to_cloud`]): a 16-bit grayscale PNG in
/// millimetres (0 = no reading), or a float `.npy` in metres of shape `H×W` or `H×W×1`.
pub fn load_depth(path: impl AsRef<Path>, k: Intrinsics) -> Result<PointCloud> {
    let path = path.as_ref();
    let (w, h, depth) = read_depth(path)?;
    depth_to_cloud(&depth, w, h, k).map_err(|e| e.in_file(path))
}

/// The `(width, height)` of a depth image file (see [`load_depth`]).
pub fn depth_image_size(path: impl AsRef<Path>) -> Result<(usize, usize)> {
    read_depth(path.as_ref()).map(|(w, h, _)| (w, h))
}

/// A depth image file as `(width, height, row-major metres)`.
fn read_depth(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    Ok(match extension(path).as_str() {
        "png" => read_depth_png(path)?,
        "npy" => {
            let (shape, values) = super::npy::read_npy_f32(path)?;
            match shape.as_slice() {
                [h, w] | [h, w, 1] => (*w, *h, values),
                _ => {
                    return Err(ferr(
                        path,
                        format!("wrong depth .npy shape {shape:?}: need H×W or H×W×1"),
                    ))
                }
            }
        }
        other => {
            return Err(ferr(
                path,
                format!("unsupported depth image extension '{other}': need .png or .npy"),
            ))
        }
    })
}

fn read_depth_png(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    let (info, buf) = decode_png(path, "PNG", "cannot read file")?;
    if info.color_type != png::ColorType::Grayscale || info.bit_depth != png::BitDepth::Sixteen {
        return Err(ferr(
            path,
            format!(
                "depth PNG must be 16-bit grayscale (millimetres), got {:?} {:?}",
                info.color_type, info.bit_depth
            ),
        ));
    }
    let (w, h) = (info.width as usize, info.height as usize);
    let line = info.line_size;
    let mut depth = Vec::with_capacity(w * h);
    for v in 0..h {
        let row = &buf[v * line..v * line + 2 * w];
        depth.extend(
            row.chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]) as f32 * 0.001),
        );
    }
    Ok((w, h, depth))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::tests::{assert_err, data, tmp};
    use crate::geometry::bounds;

    #[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
    #[test]
    fn depth_real_files() {
        let k = load_intrinsics(data("scenes/graspnet6dof_cheezit/K.txt")).unwrap();
        assert!((k.fx - 616.365).abs() < 0.01 && (k.cy - 236.6).abs() < 0.01);
        let c = load_depth(data("scenes/graspnet6dof_cheezit/depth.npy"), k).unwrap();
        let n = c.points.len();
        assert!(n > 150_000 && n < 640 * 480 * 7 / 10, "{n}");
        assert_eq!(c.viewpoints, vec![[0.0; 3]]);

        let text = std::fs::read_to_string(data(
            "scenes/gqcnn_primesense_single_object/primesense.intr",
        ))
        .unwrap();
        let k = parse_intrinsics(&text).unwrap();
        assert_eq!(
            k.matrix(),
            [[525.0, 0.0, 319.5], [0.0, 525.0, 239.5], [0.0, 0.0, 1.0]]
        );
        let c = load_depth(data("scenes/gqcnn_primesense_single_object/depth_0.npy"), k).unwrap();
        let (lo, hi) = bounds(&c.points).unwrap();
        assert!(lo[2] >= 0.53 && hi[2] <= 0.83, "{lo:?} {hi:?}");
        let k = load_intrinsics(data("scenes/gqcnn_phoxi_clutter/phoxi.intr")).unwrap();
        let c = load_depth(data("scenes/gqcnn_phoxi_clutter/depth_0.npy"), k).unwrap();
        assert!(c.points.len() < 386 * 516 && c.points.len() > 386 * 516 / 2);
        // Their calibrations (autolab .tf): both cameras look down on the world's table.
        for tf in [
            "scenes/gqcnn_phoxi_clutter/phoxi_to_world.tf",
            "scenes/gqcnn_primesense_single_object/primesense.tf",
        ] {
            let e = load_extrinsic(data(tf)).unwrap();
            let forward = crate::camera::rotate(&e, [0.0, 0.0, 1.0]);
            assert!(forward[2] < -0.9, "{tf}: optical axis {forward:?}");
            let height = e.translation.vector[2];
            assert!((0.4..1.5).contains(&height), "{tf}: camera {height} m up");
        }
    }

    #[test]
    fn depth_png_and_backprojection() {
        let dir = tmp();
        let p = dir.path().join("d.png");
        {
            let f = std::fs::File::create(&p).unwrap();
            let mut enc = png::Encoder::new(std::io::BufWriter::new(f), 4, 2);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Sixteen);
            let mut w = enc.write_header().unwrap();
            let mm: [u16; 8] = [1000, 0, 1000, 1000, 2000, 2000, 0, 2000];
            let bytes: Vec<u8> = mm.iter().flat_map(|v| v.to_be_bytes()).collect();
            w.write_image_data(&bytes).unwrap();
        }
        let k = Intrinsics::new(100.0, 100.0, 1.0, 0.0);
        let c = load_depth(&p, k).unwrap();
        assert_eq!(c.points.len(), 6);
        assert_eq!(c.points[0], [-0.01, 0.0, 1.0]);
        let last = c.points[5];
        assert!((last[0] - 0.04).abs() < 1e-6 && (last[1] - 0.02).abs() < 1e-6 && last[2] == 2.0);
        // An 8-bit PNG is not a millimetre depth image.
        let p8 = dir.path().join("d8.png");
        {
            let f = std::fs::File::create(&p8).unwrap();
            let mut enc = png::Encoder::new(std::io::BufWriter::new(f), 2, 1);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Eight);
            enc.write_header()
                .unwrap()
                .write_image_data(&[1, 2])
                .unwrap();
        }
        assert_err(load_depth(&p8, k), &["d8.png", "16-bit"]);
    }

    #[test]
    fn intrinsics_forms() {
        let k = parse_intrinsics("1 0 2\n0 3 4\n0 0 1\n").unwrap();
        assert_eq!(
            k.matrix(),
            [[1.0, 0.0, 2.0], [0.0, 3.0, 4.0], [0.0, 0.0, 1.0]]
        );
        let k = parse_intrinsics("[[500, 0, 320],\n [0, 500, 240],\n [0, 0, 1]]").unwrap();
        assert_eq!(k.cx, 320.0);
        let k = parse_intrinsics(r#"{"fx": 2, "fy": 3, "cx": 1, "cy": 1}"#).unwrap();
        assert_eq!(k.fy, 3.0);
    }

    #[test]
    fn bad_intrinsics_and_depth() {
        // 30. K not 3×3
        assert_err(parse_intrinsics("1 0 2\n0 3 4\n"), &["3×3"]);
        assert_err(parse_intrinsics("1 0 2 5\n0 3 4\n0 0 1"), &["3×3"]);
        // 31. fx = 0
        assert_err(parse_intrinsics("0 0 2\n0 3 4\n0 0 1"), &["fx"]);
        // 32. non-finite and non-numeric
        assert_err(parse_intrinsics("nan 0 2\n0 3 4\n0 0 1"), &["non-finite"]);
        assert_err(parse_intrinsics("a 0 2\n0 3 4\n0 0 1"), &["not a number"]);
        // 33. JSON missing a key / fy <= 0 / malformed
        assert_err(
            parse_intrinsics(r#"{"_fx": 1, "_cx": 0, "_cy": 0}"#),
            &["_fy"],
        );
        assert_err(
            parse_intrinsics(r#"{"_fx": 1, "_fy": -2, "_cx": 0, "_cy": 0}"#),
            &["fy"],
        );
        assert_err(parse_intrinsics(r#"{"_fx": 1,"#), &["JSON"]);
        // 34. depth_to_cloud with a bad K and a bad size
        let bad_k = Intrinsics::new(0.0, 1.0, 0.0, 0.0);
        assert!(depth_to_cloud(&[1.0; 4], 2, 2, bad_k).is_err());
        let k = Intrinsics::new(1.0, 1.0, 0.0, 0.0);
        assert_err(depth_to_cloud(&[1.0; 3], 2, 2, k), &["expected 2 x 2"]);
        // 35. intrinsics file missing
        assert_err(
            load_intrinsics("/nonexistent/K.txt"),
            &["K.txt", "cannot read"],
        );
        // 36. depth with an unknown extension
        assert_err(load_depth("/tmp/depth.exr", k), &["depth.exr", "extension"]);
    }
}
