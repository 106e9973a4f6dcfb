//! The rig file: everything `stereo calibrate` measures about one stereo pair, as TOML, so
//! `stereo reconstruct`, `detect --stereo` and `stereo register` need no other calibration input.
//!
//! OpenCV conventions throughout: `K` 3×3 camera matrices, `D` distortion `k1 k2 p1 p2 k3`,
//! `R`/`T` map left-camera coordinates to right-camera coordinates (`x_r = R x_l + T`, metres),
//! `R1 R2 P1 P2 Q` are `stereoRectify`'s outputs (Q maps `(u, v, disparity, 1)` to left-rectified
//! camera coordinates). Pure data: readable without the `stereo` feature (the renderer writes it).
use crate::error::{CoreError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub type M3 = [[f64; 3]; 3];

/// One calibrated, rectified stereo pair.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rig {
    /// Image size in pixels, `[width, height]`; every image fed to the rig must have it.
    pub image_size: [u32; 2],
    pub k1: M3,
    pub d1: Vec<f64>,
    pub k2: M3,
    pub d2: Vec<f64>,
    pub r: M3,
    /// Metres.
    pub t: [f64; 3],
    pub r1: M3,
    pub r2: M3,
    pub p1: [[f64; 4]; 3],
    pub p2: [[f64; 4]; 3],
    pub q: [[f64; 4]; 4],
    /// How the rig was obtained: calibration figures, or the renderer's exact values.
    pub provenance: Provenance,
}

/// Where a rig's numbers come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// `calibrate` or `render` (exact, no calibration error).
    pub source: String,
    /// Stereo RMS reprojection error (px); 0 for a rendered rig.
    pub rms_px: f64,
    /// Per-camera RMS reprojection errors (px).
    pub rms_left_px: f64,
    pub rms_right_px: f64,
    /// Mean |row difference| of the corners of the used pairs after rectification (px).
    pub epipolar_error_px: f64,
    /// Inner corners (columns × rows) and square size (m) of the board.
    pub board: [u32; 2],
    pub square_m: f64,
    /// Image pairs used, `"left | right"`.
    pub pairs_used: Vec<String>,
    /// Pairs dropped, with why.
    pub pairs_rejected: Vec<String>,
}

impl Rig {
    /// Baseline |T| in metres.
    pub fn baseline_m(&self) -> f64 {
        self.t.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// Errors when a number is not finite, the size is zero, or the matrices cannot belong to a
    /// rectified pair (non-positive focal length, zero baseline, Q without a disparity term).
    pub fn validate(&self) -> std::result::Result<(), String> {
        let all = self
            .k1
            .iter()
            .chain(&self.k2)
            .chain(&self.r)
            .chain(&self.r1)
            .chain(&self.r2)
            .flatten()
            .chain(self.d1.iter().chain(&self.d2).chain(&self.t))
            .chain(self.p1.iter().chain(&self.p2).flatten())
            .chain(self.q.iter().flatten());
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err("rig has a non-finite number".into());
        }
        if self.image_size[0] == 0 || self.image_size[1] == 0 {
            return Err("rig image size must be positive".into());
        }
        for (name, k) in [("k1", &self.k1), ("k2", &self.k2)] {
            if !(k[0][0] > 0.0 && k[1][1] > 0.0) {
                return Err(format!("{name} needs positive focal lengths"));
            }
        }
        for (name, d) in [("d1", &self.d1), ("d2", &self.d2)] {
            if ![4, 5, 8, 12, 14].contains(&d.len()) {
                return Err(format!(
                    "{name} has {} coefficients: OpenCV takes 4, 5, 8, 12 or 14",
                    d.len()
                ));
            }
        }
        if self.baseline_m() < 1e-6 {
            return Err("rig baseline |t| is zero".into());
        }
        if self.q[3][2] == 0.0 || self.q[2][3] == 0.0 {
            return Err("rig Q has no disparity-to-depth term (q[3][2] or q[2][3] is 0)".into());
        }
        Ok(())
    }

    /// The TOML text of the rig.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("a rig always serialises");
        format!("# rcvgrasp stereo rig (OpenCV conventions; lengths in metres)\n{body}")
    }

    /// Reads and validates a rig file; errors name it.
    pub fn load(path: &Path) -> Result<Rig> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CoreError::io(path, "cannot read rig file", e))?;
        let rig: Rig =
            toml::from_str(&text).map_err(|e| CoreError::parse(path, "malformed rig file", e))?;
        rig.validate().map_err(|m| CoreError::file(path, m))?;
        Ok(rig)
    }

    /// Errors, naming `image` and `rig_path`, when an image of `size` cannot be fed to this rig.
    pub fn check_size(&self, size: [u32; 2], image: &Path, rig_path: &Path) -> Result<()> {
        if size != self.image_size {
            return Err(CoreError::file(
                image,
                format!(
                    "image is {}×{} but the rig {} was calibrated for {}×{}",
                    size[0],
                    size[1],
                    rig_path.display(),
                    self.image_size[0],
                    self.image_size[1]
                ),
            ));
        }
        Ok(())
    }

    /// The rig of an ideal, already rectified pair (identical pinhole cameras `k` without
    /// distortion, right camera `baseline` metres along the left camera's +x): the renderer's
    /// exact calibration, written out as `stereoRectify` would (R1 = R2 = I, zero-disparity Q).
    pub fn ideal(k: M3, image_size: [u32; 2], baseline: f64) -> Rig {
        let (f, cx, cy) = (k[0][0], k[0][2], k[1][2]);
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let p = |tx: f64| {
            [
                [f, 0.0, cx, tx],
                [0.0, k[1][1], cy, 0.0],
                [0.0, 0.0, 1.0, 0.0],
            ]
        };
        Rig {
            image_size,
            k1: k,
            d1: vec![0.0; 5],
            k2: k,
            d2: vec![0.0; 5],
            r: id,
            t: [-baseline, 0.0, 0.0],
            r1: id,
            r2: id,
            p1: p(0.0),
            p2: p(-f * baseline),
            // OpenCV: Q = [[1,0,0,-cx],[0,1,0,-cy],[0,0,0,f],[0,0,-1/Tx,(cx-cx')/Tx]], Tx = -b.
            q: [
                [1.0, 0.0, 0.0, -cx],
                [0.0, 1.0, 0.0, -cy],
                [0.0, 0.0, 0.0, f],
                [0.0, 0.0, 1.0 / baseline, 0.0],
            ],
            provenance: Provenance {
                source: "render".into(),
                rms_px: 0.0,
                rms_left_px: 0.0,
                rms_right_px: 0.0,
                epipolar_error_px: 0.0,
                board: [0, 0],
                square_m: 0.0,
                pairs_used: Vec::new(),
                pairs_rejected: Vec::new(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> M3 {
        [[1000.0, 0.0, 960.0], [0.0, 1000.0, 540.0], [0.0, 0.0, 1.0]]
    }

    #[test]
    fn rig_round_trips_through_toml() {
        let dir = tempfile::tempdir().unwrap();
        let rig = Rig::ideal(k(), [1920, 1080], 0.06);
        let p = dir.path().join("rig.toml");
        std::fs::write(&p, rig.to_toml()).unwrap();
        assert_eq!(Rig::load(&p).unwrap(), rig);
    }

    #[test]
    fn ideal_q_gives_depth_f_b_over_d() {
        let rig = Rig::ideal(k(), [1920, 1080], 0.06);
        // (u, v, d) = (960, 540, 30): depth = f b / d = 2 m.
        let x = [960.0, 540.0, 30.0, 1.0];
        let h: Vec<f64> = (0..4)
            .map(|r| (0..4).map(|c| rig.q[r][c] * x[c]).sum())
            .collect();
        assert!((h[2] / h[3] - 2.0).abs() < 1e-12);
        assert!((h[0] / h[3]).abs() < 1e-12);
    }

    #[test]
    fn bad_rig_files_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, "image_size = [1, 2]\n").unwrap();
        let e = Rig::load(&p).unwrap_err().to_string();
        assert!(
            e.contains("bad.toml") && e.contains("malformed rig file"),
            "{e}"
        );
        let mut rig = Rig::ideal(k(), [1920, 1080], 0.06);
        rig.t = [0.0; 3];
        std::fs::write(&p, rig.to_toml()).unwrap();
        let e = Rig::load(&p).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("baseline"), "{e}");
        let rig = Rig::ideal(k(), [1920, 1080], 0.06);
        let e = rig
            .check_size([640, 480], Path::new("l.png"), Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("l.png") && e.contains("640×480") && e.contains("1920×1080"),
            "{e}"
        );
    }
}
