//! The user-facing detection options — what `detect`'s flags, the Python keywords and the server's
//! query parameters name — checked and turned into a [`DetectConfig`], and [`DetectOptions::run`],
//! the one call every front end makes, so the three cannot drift apart.
use super::extract::ExtractMode;
use super::gripper::Gripper;
use super::pairing::Pairing;
use super::pipeline::{detect, DetectConfig, Detection, Preprocess};
use super::ranking::Ranking;
use super::sampling::Sampling;
use super::views::Views;
use crate::cloud::object_mask::ObjectMask;
use crate::cloud::PointCloud;
use crate::geometry::norm;
use crate::scorer::PairScorer;
use crate::{CoreError, Result};
use std::sync::Arc;

/// Bounds on the contact samples: a pair needs two; all-samples pairing scores every ordered pair.
pub const SAMPLES_RANGE: (usize, usize) = (2, 2_000);
/// Bounds on the grasps returned.
pub const TOP_RANGE: (usize, usize) = (1, 1_000);

/// Detection options in user units (millimetres for the preprocessing distances).
#[derive(Clone, Debug, PartialEq)]
pub struct DetectOptions {
    /// Contact centres to sample.
    pub samples: usize,
    pub sampling: Sampling,
    pub seed: u64,
    pub patch_mode: ExtractMode,
    /// Grasp-probability threshold in [0, 1].
    pub threshold: f32,
    /// Grasps to return.
    pub top: usize,
    pub pairing: Pairing,
    /// With all-samples pairing: every ordered pair, not only those the gripper spans.
    pub all_pairs: bool,
    /// Order of the graspable candidates: by score, or by score times the chance that friction holds.
    pub ranking: Ranking,
    /// Voxel size for down-sampling (mm; 0 disables).
    pub voxel_mm: f32,
    /// Skip statistical outlier removal.
    pub keep_outliers: bool,
    /// Workspace crop box in metres: x0, y0, z0, x1, y1, z1.
    pub crop: Option<[f32; 6]>,
    /// Remove the dominant plane with this inlier distance (mm).
    pub remove_plane_mm: Option<f32>,
    /// The table plane `a x + b y + c z + d = 0` in the cloud's frame (metres), when known (a
    /// calibrated workspace): used instead of finding it, its points and those beyond it removed,
    /// and kept as an obstacle on single views.
    pub support_plane: Option<[f32; 4]>,
    /// The direction against gravity in the cloud's frame (x, y, z, any length), when known (a
    /// camera IMU, a calibrated mount): the table is searched among level planes with the scene
    /// on them only, and put under the scene when no table top is seen (a camera at table height).
    pub up: Option<[f32; 3]>,
    /// One view (hidden side hypothesised) or several.
    pub views: Views,
    /// With a single view: complete the hidden side (off: observed pairs only).
    pub completion: bool,
}

impl Default for DetectOptions {
    /// The CLI's defaults.
    fn default() -> Self {
        Self {
            samples: 200,
            sampling: Sampling::Farthest,
            seed: 0,
            patch_mode: ExtractMode::Extent,
            threshold: 0.5,
            top: 10,
            pairing: Pairing::Both,
            all_pairs: false,
            ranking: Ranking::FrictionMargin,
            voxel_mm: 1.0,
            keep_outliers: false,
            crop: None,
            remove_plane_mm: None,
            support_plane: None,
            up: None,
            views: Views::Auto,
            completion: true,
        }
    }
}

fn in_range(name: &str, v: usize, (lo, hi): (usize, usize)) -> Result<()> {
    if v < lo || v > hi {
        return Err(CoreError::Config(format!(
            "{name} must be in {lo}..={hi}, got {v}"
        )));
    }
    Ok(())
}

impl DetectOptions {
    /// The pipeline configuration, after checking every value (the message names the option).
    pub fn config(&self) -> Result<DetectConfig> {
        in_range("samples", self.samples, SAMPLES_RANGE)?;
        in_range("top", self.top, TOP_RANGE)?;
        if !(0.0..=1.0).contains(&self.threshold) {
            return Err(CoreError::Config(format!(
                "threshold must be in [0, 1], got {}",
                self.threshold
            )));
        }
        if !(self.voxel_mm.is_finite() && self.voxel_mm >= 0.0) {
            return Err(CoreError::Config(format!(
                "voxel_mm must be ≥ 0, got {}",
                self.voxel_mm
            )));
        }
        if let Some(d) = self.remove_plane_mm {
            if !(d.is_finite() && d > 0.0) {
                return Err(CoreError::Config(format!(
                    "remove_plane_mm must be > 0, got {d}"
                )));
            }
        }
        if let Some(p) = self.support_plane {
            let n = norm([p[0], p[1], p[2]]);
            if !(p.iter().all(|v| v.is_finite()) && n > 1e-6) {
                return Err(CoreError::Config(format!(
                    "support_plane needs a, b, c, d (a x + b y + c z + d = 0, metres) with a \
                     non-zero normal (a, b, c), got {p:?}"
                )));
            }
        }
        if let Some(u) = self.up {
            if !(u.iter().all(|v| v.is_finite()) && norm(u) > 1e-6) {
                return Err(CoreError::Config(format!(
                    "up needs a finite, non-zero direction x, y, z (against gravity, in the \
                     cloud's frame), got {u:?}"
                )));
            }
        }
        let crop = match self.crop {
            Some(v) if v.iter().any(|x| !x.is_finite()) => {
                return Err(CoreError::Config(format!(
                    "crop needs finite numbers, got {v:?}"
                )))
            }
            Some(v) if v[0] >= v[3] || v[1] >= v[4] || v[2] >= v[5] => {
                return Err(CoreError::Config(format!(
                    "crop needs x0<x1, y0<y1, z0<z1, got {v:?}"
                )))
            }
            Some(v) => Some(([v[0], v[1], v[2]], [v[3], v[4], v[5]])),
            None => None,
        };
        Ok(DetectConfig {
            preprocess: Preprocess {
                voxel: (self.voxel_mm > 0.0).then_some(self.voxel_mm / 1000.0),
                outliers: (!self.keep_outliers).then_some((16, 2.5)),
                crop,
                remove_plane: self.remove_plane_mm.map(|d| d / 1000.0),
                support_plane: self.support_plane,
                up: self.up,
                ..Default::default()
            },
            samples: self.samples,
            sampling: self.sampling,
            seed: self.seed,
            extract: self.patch_mode,
            threshold: self.threshold,
            top_k: self.top,
            pairing: self.pairing,
            all_pairs: self.all_pairs,
            ranking: self.ranking,
            views: self.views,
            completion: self.completion,
            ..Default::default()
        })
    }

    /// Checks the options, then detects grasps on `cloud` with `scorer` (on the patches it was
    /// trained on) for `gripper`.
    pub fn run(
        &self,
        cloud: PointCloud,
        gripper: &Gripper,
        scorer: &dyn PairScorer,
    ) -> Result<Detection> {
        self.run_masked(cloud, None, gripper, scorer)
    }

    /// [`DetectOptions::run`] on a depth image's cloud with its object mask, if any: contacts
    /// on the mask's objects only ([`ObjectMask`]).
    pub fn run_masked(
        &self,
        cloud: PointCloud,
        mask: Option<ObjectMask>,
        gripper: &Gripper,
        scorer: &dyn PairScorer,
    ) -> Result<Detection> {
        let cfg = DetectConfig {
            mask: mask.map(Arc::new),
            ..self.config()?
        };
        detect(cloud, &scorer.patch_spec(), gripper, scorer, &cfg)
    }
}

/// Parses the option spellings shared by the CLI, Python and the server.
pub mod parse {
    use super::*;

    fn unknown(what: &str, got: &str, known: &str) -> CoreError {
        CoreError::Config(format!("unknown {what} `{got}` ({known})"))
    }

    /// `fps` or `uniform`.
    pub fn sampling(s: &str) -> Result<Sampling> {
        match s {
            "fps" => Ok(Sampling::Farthest),
            "uniform" => Ok(Sampling::Uniform),
            _ => Err(unknown("sampling", s, "fps, uniform")),
        }
    }

    /// `both`, `closing-line` or `all-samples`.
    pub fn pairing(s: &str) -> Result<Pairing> {
        match s {
            "both" => Ok(Pairing::Both),
            "closing-line" => Ok(Pairing::ClosingLine),
            "all-samples" => Ok(Pairing::AllSamples),
            _ => Err(unknown("pairing", s, "both, closing-line, all-samples")),
        }
    }

    /// `friction-margin` or `score`.
    pub fn ranking(s: &str) -> Result<Ranking> {
        match s {
            "friction-margin" => Ok(Ranking::FrictionMargin),
            "score" => Ok(Ranking::Score),
            _ => Err(unknown("ranking", s, "friction-margin, score")),
        }
    }

    /// `extent` or `nearest`.
    pub fn patch_mode(s: &str) -> Result<ExtractMode> {
        match s {
            "extent" => Ok(ExtractMode::Extent),
            "nearest" => Ok(ExtractMode::Nearest),
            _ => Err(unknown("patch_mode", s, "extent, nearest")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_pipeline_defaults() {
        let c = DetectOptions::default().config().unwrap();
        let d = DetectConfig::default();
        assert_eq!(c.samples, d.samples);
        assert_eq!(c.top_k, d.top_k);
        assert_eq!(c.preprocess.voxel, d.preprocess.voxel);
        assert_eq!(c.preprocess.outliers, d.preprocess.outliers);
        assert_eq!(c.pairing, d.pairing);
        assert_eq!(c.ranking, d.ranking);
    }

    #[test]
    fn bad_values_name_the_option() {
        let cases: [(DetectOptions, &str); 6] = [
            (
                DetectOptions {
                    samples: 1,
                    ..Default::default()
                },
                "samples",
            ),
            (
                DetectOptions {
                    top: 0,
                    ..Default::default()
                },
                "top",
            ),
            (
                DetectOptions {
                    threshold: 1.5,
                    ..Default::default()
                },
                "threshold",
            ),
            (
                DetectOptions {
                    voxel_mm: f32::NAN,
                    ..Default::default()
                },
                "voxel_mm",
            ),
            (
                DetectOptions {
                    crop: Some([0.0, 0.0, 0.0, -1.0, 1.0, 1.0]),
                    ..Default::default()
                },
                "crop",
            ),
            (
                DetectOptions {
                    remove_plane_mm: Some(-2.0),
                    ..Default::default()
                },
                "remove_plane_mm",
            ),
        ];
        for (o, name) in cases {
            let e = o.config().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }

    #[test]
    fn spellings_parse() {
        assert_eq!(
            parse::pairing("closing-line").unwrap(),
            Pairing::ClosingLine
        );
        assert_eq!(parse::sampling("uniform").unwrap(), Sampling::Uniform);
        assert_eq!(parse::patch_mode("nearest").unwrap(), ExtractMode::Nearest);
        assert!(parse::pairing("some")
            .unwrap_err()
            .to_string()
            .contains("some"));
    }
}
