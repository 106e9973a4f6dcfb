//! The pinhole camera model shared by the depth loaders and the renderer: [`Intrinsics`]
//! (back-projection pixel + depth → point and projection point → pixel) and [`Extrinsics`], a rigid
//! sensor → target transform parsed from a 4×4 text matrix.
//!
//! Conventions (OpenCV): the camera looks along +z with x right and y down; pixel `(u, v)` has its
//! centre at integer coordinates; depth is the camera-frame z.
use crate::error::{CoreError, Result};
use crate::geometry::P3;
use nalgebra::{Matrix3, Rotation3, Translation3};

/// Pinhole intrinsics in pixels: the matrix `[[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    pub fx: f32,
    pub fy: f32,
    pub cx: f32,
    pub cy: f32,
    /// Axis skew `k[0][1]` (0 for nearly every camera).
    pub skew: f32,
}

impl Intrinsics {
    /// Intrinsics without skew.
    pub fn new(fx: f32, fy: f32, cx: f32, cy: f32) -> Self {
        Intrinsics {
            fx,
            fy,
            cx,
            cy,
            skew: 0.0,
        }
    }

    /// From a 3×3 camera matrix: errors when an entry is not finite, `fx` or `fy` is not positive,
    /// or the matrix is not `[[fx, s, cx], [0, fy, cy], [0, 0, 1]]` (to 1e-6).
    pub fn from_matrix(k: &[[f32; 3]; 3]) -> std::result::Result<Self, String> {
        if !k.iter().flatten().all(|v| v.is_finite()) {
            return Err(format!("intrinsics have a non-finite entry: {k:?}"));
        }
        if !(k[0][0] > 0.0 && k[1][1] > 0.0) {
            return Err(format!(
                "intrinsics need fx > 0 and fy > 0, got fx = {}, fy = {}",
                k[0][0], k[1][1]
            ));
        }
        let row = k[2];
        if row[0].abs() > 1e-6 || row[1].abs() > 1e-6 || (row[2] - 1.0).abs() > 1e-6 {
            return Err(format!(
                "intrinsics last row must be [0, 0, 1], got {row:?}"
            ));
        }
        if k[1][0].abs() > 1e-6 {
            return Err(format!(
                "intrinsics entry (1,0) must be 0 (upper triangular), got {}",
                k[1][0]
            ));
        }
        Ok(Self::from_matrix_unchecked(k))
    }

    /// The entries of a camera matrix known to be valid (see [`Intrinsics::from_matrix`]); the
    /// lower triangle is ignored.
    pub fn from_matrix_unchecked(k: &[[f32; 3]; 3]) -> Self {
        Intrinsics {
            fx: k[0][0],
            fy: k[1][1],
            cx: k[0][2],
            cy: k[1][2],
            skew: k[0][1],
        }
    }

    /// The 3×3 camera matrix.
    pub fn matrix(&self) -> [[f32; 3]; 3] {
        [
            [self.fx, self.skew, self.cx],
            [0.0, self.fy, self.cy],
            [0.0, 0.0, 1.0],
        ]
    }

    /// Errors when an entry is not finite or `fx`/`fy` is not positive.
    pub fn validate(&self) -> std::result::Result<(), String> {
        Self::from_matrix(&self.matrix()).map(|_| ())
    }

    /// Direction of the ray through pixel `(u, v)` in the camera frame, scaled to z = 1 (so a
    /// point at depth `z` is `ray(u, v) · z`): `((u - cx - s·y)/fx, y, 1)` with `y = (v - cy)/fy`.
    pub fn ray(&self, u: f32, v: f32) -> P3 {
        let y = (v - self.cy) / self.fy;
        let x = (u - self.cx - self.skew * y) / self.fx;
        [x, y, 1.0]
    }

    /// The camera-frame point seen at pixel `(u, v)` with depth `z`.
    pub fn backproject(&self, u: f32, v: f32, z: f32) -> P3 {
        let [x, y, _] = self.ray(u, v);
        [x * z, y * z, z]
    }

    /// The pixel `(u, v)` a camera-frame point projects to; `None` for points not in front of the
    /// camera (z ≤ 0 or not finite).
    pub fn project(&self, p: P3) -> Option<[f32; 2]> {
        if !(p[2] > 0.0 && p[2].is_finite()) {
            return None;
        }
        let (x, y) = (p[0] / p[2], p[1] / p[2]);
        Some([self.fx * x + self.skew * y + self.cx, self.fy * y + self.cy])
    }

    /// Parses intrinsics text: either a 3×3 matrix as three lines of three numbers (like
    /// GraspNet's `K.txt`; commas and brackets are allowed as separators), or a gqcnn/autolab
    /// `.intr` JSON object with `_fx`, `_fy`, `_cx`, `_cy` and optional `_skew` (keys without the
    /// underscore are accepted too). Errors when it is not 3×3, has non-finite values, `fx`/`fy`
    /// ≤ 0, or a last row other than `[0, 0, 1]`.
    pub fn parse(text: &str) -> Result<Self> {
        let trimmed = text.trim();
        let k = if trimmed.starts_with('{') {
            let v: serde_json::Value = serde_json::from_str(trimmed)
                .map_err(|e| CoreError::input_parse("intrinsics JSON is malformed", e))?;
            let get = |key: &str| -> Result<f32> {
                let val = v.get(format!("_{key}")).or_else(|| v.get(key));
                match val {
                    Some(x) => x.as_f64().map(|x| x as f32).ok_or_else(|| {
                        CoreError::Input(format!("intrinsics JSON key '{key}' is not a number"))
                    }),
                    None => Err(CoreError::Input(format!(
                        "intrinsics JSON has no '_{key}' key"
                    ))),
                }
            };
            let skew = match v.get("_skew").or_else(|| v.get("skew")) {
                Some(_) => get("skew")?,
                None => 0.0,
            };
            [
                [get("fx")?, skew, get("cx")?],
                [0.0, get("fy")?, get("cy")?],
                [0.0, 0.0, 1.0],
            ]
        } else {
            parse_matrix::<3, 3>(trimmed, "intrinsics")?
        };
        Self::from_matrix(&k).map_err(CoreError::Input)
    }
}

/// A rigid sensor → target transform, `p' = R p + t`. nalgebra's isometry with the rotation kept as
/// a matrix ([`nalgebra::IsometryMatrix3`]), so the parsed numbers are applied exactly as written
/// (a unit quaternion would round a 90° rotation's zeros to ~1e-8).
pub type Extrinsics = nalgebra::IsometryMatrix3<f32>;

/// Tolerance of the orthonormality check of [`extrinsics_from_matrix`].
const RIGID_TOL: f32 = 1e-3;

/// A 4×4 homogeneous matrix (row-major, translation in column 3) as a rigid transform. Errors when
/// the last row is not `0 0 0 1`, the rotation part is not orthonormal (to 1e-3) or it is a
/// reflection (determinant < 0): a non-rigid matrix would silently distort the cloud.
pub fn extrinsics_from_matrix(t: &[[f32; 4]; 4]) -> std::result::Result<Extrinsics, String> {
    if !t.iter().flatten().all(|v| v.is_finite()) {
        return Err("extrinsic has a non-finite entry".into());
    }
    if t[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(format!(
            "extrinsic last row must be 0 0 0 1, got {:?}",
            t[3]
        ));
    }
    for i in 0..3 {
        for j in 0..3 {
            let d: f32 = (0..3).map(|k| t[i][k] * t[j][k]).sum();
            if (d - if i == j { 1.0 } else { 0.0 }).abs() > RIGID_TOL {
                return Err("extrinsic rotation part is not orthonormal".into());
            }
        }
    }
    let r = Matrix3::from_fn(|i, j| t[i][j]);
    if r.determinant() < 0.0 {
        return Err(
            "extrinsic rotation part is a reflection (determinant < 0), not a rigid motion".into(),
        );
    }
    Ok(Extrinsics::from_parts(
        Translation3::new(t[0][3], t[1][3], t[2][3]),
        Rotation3::from_matrix_unchecked(r),
    ))
}

/// The 4×4 homogeneous matrix (row-major) of `e`.
pub fn extrinsics_matrix(e: &Extrinsics) -> [[f32; 4]; 4] {
    let (r, t) = (e.rotation.matrix(), e.translation.vector);
    [
        [r[(0, 0)], r[(0, 1)], r[(0, 2)], t[0]],
        [r[(1, 0)], r[(1, 1)], r[(1, 2)], t[1]],
        [r[(2, 0)], r[(2, 1)], r[(2, 2)], t[2]],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

/// Parses a rigid transform (sensor → target): 4 lines of 4 numbers (see [`parse_matrix`] and
/// [`extrinsics_from_matrix`]), or the `.tf` files of Berkeley's autolab (gqcnn, Dex-Net
/// calibrations): a line naming the from frame, one naming the to frame, the translation, then
/// the rotation's three rows.
pub fn parse_extrinsics(text: &str) -> Result<Extrinsics> {
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let names_frame = |l: &str| l.split_whitespace().count() == 1 && l.parse::<f32>().is_err();
    let t = if lines.len() == 6 && names_frame(lines[0]) && names_frame(lines[1]) {
        let what = format!("extrinsic ({} → {} .tf)", lines[0], lines[1]);
        let [t] = parse_matrix::<1, 3>(lines[2], &format!("{what} translation"))?;
        let r = parse_matrix::<3, 3>(&lines[3..].join("\n"), &format!("{what} rotation"))?;
        std::array::from_fn(|i| match i {
            3 => [0.0, 0.0, 0.0, 1.0],
            _ => [r[i][0], r[i][1], r[i][2], t[i]],
        })
    } else {
        parse_matrix::<4, 4>(text, "extrinsic")?
    };
    extrinsics_from_matrix(&t).map_err(CoreError::Input)
}

/// `R v` (a direction: no translation), computed row by row as written.
pub fn rotate(e: &Extrinsics, v: P3) -> P3 {
    let r = e.rotation.matrix();
    [
        r[(0, 0)] * v[0] + r[(0, 1)] * v[1] + r[(0, 2)] * v[2],
        r[(1, 0)] * v[0] + r[(1, 1)] * v[1] + r[(1, 2)] * v[2],
        r[(2, 0)] * v[0] + r[(2, 1)] * v[1] + r[(2, 2)] * v[2],
    ]
}

/// `R p + t`.
pub fn transform(e: &Extrinsics, p: P3) -> P3 {
    let t = e.translation.vector;
    let q = rotate(e, p);
    [q[0] + t[0], q[1] + t[1], q[2] + t[2]]
}

/// An `R × C` matrix written as `R` lines of `C` numbers (commas, brackets and semicolons count as
/// separators). `what` names the matrix in errors.
pub fn parse_matrix<const R: usize, const C: usize>(
    text: &str,
    what: &str,
) -> Result<[[f32; C]; R]> {
    let rows: Vec<Vec<&str>> = text
        .lines()
        .map(|l| {
            l.split(|c: char| c.is_whitespace() || c == ',' || c == '[' || c == ']' || c == ';')
                .filter(|t| !t.is_empty())
                .collect::<Vec<_>>()
        })
        .filter(|r| !r.is_empty())
        .collect();
    if rows.len() != R || rows.iter().any(|r| r.len() != C) {
        let dims: Vec<usize> = rows.iter().map(|r| r.len()).collect();
        return Err(CoreError::Input(format!(
            "{what} must be a {R}×{C} matrix ({R} lines of {C} numbers), got {} lines with {dims:?} numbers",
            rows.len()
        )));
    }
    let mut m = [[0.0f32; C]; R];
    for (i, r) in rows.iter().enumerate() {
        for (j, t) in r.iter().enumerate() {
            m[i][j] = t
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    CoreError::Input(format!(
                        "{what} entry ({i},{j}) '{t}' is not a number or is non-finite"
                    ))
                })?;
        }
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_inverts_backproject() {
        let k = Intrinsics {
            skew: 0.5,
            ..Intrinsics::new(600.0, 610.0, 320.0, 240.0)
        };
        for (u, v, z) in [(0.0, 0.0, 0.5), (320.0, 240.0, 1.0), (639.0, 17.0, 2.5)] {
            let p = k.backproject(u, v, z);
            assert_eq!(p[2], z);
            let [pu, pv] = k.project(p).unwrap();
            assert!((pu - u).abs() < 1e-3 && (pv - v).abs() < 1e-3, "{pu} {pv}");
        }
        assert_eq!(k.project([0.0, 0.0, 0.0]), None);
        assert_eq!(k.project([0.0, 0.0, -1.0]), None);
        assert_eq!(Intrinsics::from_matrix(&k.matrix()), Ok(k));
    }

    #[test]
    fn intrinsics_matrix_checks() {
        let ok = [[1.0, 0.0, 2.0], [0.0, 3.0, 4.0], [0.0, 0.0, 1.0]];
        assert!(Intrinsics::from_matrix(&ok).is_ok());
        let mut lower = ok;
        lower[1][0] = 0.5;
        assert!(Intrinsics::from_matrix(&lower)
            .unwrap_err()
            .contains("(1,0)"));
        let mut row = ok;
        row[2][2] = 2.0;
        assert!(Intrinsics::from_matrix(&row)
            .unwrap_err()
            .contains("last row"));
        assert!(Intrinsics::new(0.0, 1.0, 0.0, 0.0).validate().is_err());
    }

    #[test]
    fn extrinsics_are_rigid() {
        let t = [
            [0.0, -1.0, 0.0, 0.5],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let e = extrinsics_from_matrix(&t).unwrap();
        assert_eq!(extrinsics_matrix(&e), t);
        assert_eq!(transform(&e, [1.0, 0.0, 0.0]), [0.5, 1.0, 1.0]);
        assert_eq!(rotate(&e, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]);
        let text = "0 -1 0 0.5\n1 0 0 0\n0 0 1 1\n0 0 0 1\n";
        assert_eq!(parse_extrinsics(text).unwrap(), e);
        // A reflection, a scale and a shear are not rigid.
        let mut mirror = t;
        mirror[2][2] = -1.0;
        let m = extrinsics_from_matrix(&mirror).unwrap_err();
        assert!(m.contains("reflection"), "{m}");
        let mut scaled = t;
        scaled[0][1] = -2.0;
        assert!(extrinsics_from_matrix(&scaled)
            .unwrap_err()
            .contains("orthonormal"));
        let mut bottom = t;
        bottom[3][0] = 1.0;
        assert!(extrinsics_from_matrix(&bottom)
            .unwrap_err()
            .contains("last row"));
        assert!(parse_extrinsics("1 0 0\n0 1 0\n0 0 1\n")
            .unwrap_err()
            .to_string()
            .contains("4×4"));
    }

    #[test]
    fn autolab_tf_files_read_as_the_same_transform() {
        let tf = "phoxi\nworld\n0.5 0 1\n0 -1 0\n1 0 0\n0 0 1\n";
        let e = parse_extrinsics("0 -1 0 0.5\n1 0 0 0\n0 0 1 1\n0 0 0 1\n").unwrap();
        assert_eq!(parse_extrinsics(tf).unwrap(), e);
        // Its errors name the part that is wrong.
        let short = parse_extrinsics("phoxi\nworld\n0.5 0\n0 -1 0\n1 0 0\n0 0 1\n");
        assert!(short.unwrap_err().to_string().contains("translation"));
        let shear = parse_extrinsics("phoxi\nworld\n0 0 0\n1 0.5 0\n0 1 0\n0 0 1\n");
        assert!(shear.unwrap_err().to_string().contains("orthonormal"));
    }
}
