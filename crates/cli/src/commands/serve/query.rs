//! `POST /detect` query parameters: `detect`'s flags under their library names
//! (`?gripper=franka&samples=150&crop=x0,y0,z0,x1,y1,z1&support_plane=a,b,c,d&up=x,y,z`), checked by the
//! library.
use super::body::Format;
use super::error::ApiError;
use rcvgrasp_core::cloud::io::{LoadOptions, Units};
use rcvgrasp_core::detect::gripper::{Gripper, PRESET_NAMES};
use rcvgrasp_core::detect::options::{parse, DetectOptions};
use serde::Deserialize;

/// Every parameter is optional; an unknown one is refused (a typo must not silently do nothing).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// A preset name. Clients cannot name files on the server; its own `--gripper` is the default.
    pub gripper: Option<String>,
    pub samples: Option<usize>,
    pub seed: Option<u64>,
    pub threshold: Option<f32>,
    pub top: Option<usize>,
    pub pairing: Option<String>,
    /// `friction-margin` or `score`.
    pub ranking: Option<String>,
    pub sampling: Option<String>,
    pub patch_mode: Option<String>,
    pub all_pairs: Option<bool>,
    pub voxel_mm: Option<f32>,
    pub keep_outliers: Option<bool>,
    /// `x0,y0,z0,x1,y1,z1` in metres.
    pub crop: Option<String>,
    pub remove_plane_mm: Option<f32>,
    /// `a,b,c,d` of the table plane `a x + b y + c z + d = 0` in metres.
    pub support_plane: Option<String>,
    /// `x,y,z`: the direction against gravity in the cloud's frame.
    pub up: Option<String>,
    /// `m`, `mm` or `auto` (the default, as `detect`), for the file formats.
    pub units: Option<String>,
    pub mesh_samples: Option<usize>,
    /// Overrides the content type: `npy`, `ply`, `pcd`, `json`.
    pub format: Option<String>,
}

/// What one request asks for, checked.
pub struct Request {
    pub gripper: Gripper,
    pub detect: DetectOptions,
    pub load: LoadOptions,
    pub format: Option<Format>,
}

fn bad(e: rcvgrasp_core::CoreError) -> ApiError {
    ApiError::bad_request(e.to_string())
}

/// `N` comma-separated numbers of the parameter `name`, when given.
fn numbers<const N: usize>(name: &str, s: Option<&str>) -> Result<Option<[f32; N]>, ApiError> {
    let Some(s) = s else { return Ok(None) };
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| ApiError::bad_request(format!("{name} `{s}`: not numbers")))?;
    let v: [f32; N] = v.try_into().map_err(|v: Vec<f32>| {
        ApiError::bad_request(format!("{name} needs {N} numbers, got {}", v.len()))
    })?;
    Ok(Some(v))
}

impl Params {
    pub fn check(self, default_gripper: &Gripper) -> Result<Request, ApiError> {
        let gripper = match &self.gripper {
            None => default_gripper.clone(),
            Some(name) => Gripper::preset(name).ok_or_else(|| {
                ApiError::bad_request(format!(
                    "unknown gripper `{name}`: name a preset ({}), or leave it out for the server's `{}`",
                    PRESET_NAMES.join(", "),
                    default_gripper.name
                ))
            })?,
        };
        let d = DetectOptions::default();
        let crop = numbers::<6>("crop", self.crop.as_deref())?;
        let support_plane = numbers::<4>("support_plane", self.support_plane.as_deref())?;
        let up = numbers::<3>("up", self.up.as_deref())?;
        let detect = DetectOptions {
            samples: self.samples.unwrap_or(d.samples),
            sampling: match &self.sampling {
                Some(s) => parse::sampling(s).map_err(bad)?,
                None => d.sampling,
            },
            seed: self.seed.unwrap_or(d.seed),
            patch_mode: match &self.patch_mode {
                Some(s) => parse::patch_mode(s).map_err(bad)?,
                None => d.patch_mode,
            },
            threshold: self.threshold.unwrap_or(d.threshold),
            top: self.top.unwrap_or(d.top),
            pairing: match &self.pairing {
                Some(s) => parse::pairing(s).map_err(bad)?,
                None => d.pairing,
            },
            all_pairs: self.all_pairs.unwrap_or(d.all_pairs),
            ranking: match &self.ranking {
                Some(s) => parse::ranking(s).map_err(bad)?,
                None => d.ranking,
            },
            voxel_mm: self.voxel_mm.unwrap_or(d.voxel_mm),
            keep_outliers: self.keep_outliers.unwrap_or(d.keep_outliers),
            crop,
            remove_plane_mm: self.remove_plane_mm,
            support_plane,
            up,
            views: d.views,
            completion: d.completion,
        };
        detect.config().map_err(bad)?;
        let mesh_samples = self.mesh_samples.unwrap_or(100_000);
        if !(1_000..=5_000_000).contains(&mesh_samples) {
            return Err(ApiError::bad_request(format!(
                "mesh_samples must be in 1000..=5000000, got {mesh_samples}"
            )));
        }
        let units: Units = match &self.units {
            Some(u) => u.parse().map_err(bad)?,
            None => Units::Auto,
        };
        Ok(Request {
            gripper,
            load: LoadOptions {
                mesh_samples,
                seed: detect.seed,
                units,
            },
            detect,
            format: self.format.as_deref().map(Format::parse).transpose()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piper() -> Gripper {
        Gripper::preset("piper").unwrap()
    }

    #[test]
    fn defaults_are_detects() {
        let r = Params::default().check(&piper()).unwrap();
        assert_eq!(r.detect, DetectOptions::default());
        assert_eq!(r.gripper, piper());
        assert_eq!(r.load.units, Units::Auto);
    }

    #[test]
    fn bad_values_are_400_naming_them() {
        let cases = [
            (
                Params {
                    gripper: Some("grippers/piper.toml".into()),
                    ..Default::default()
                },
                "unknown gripper",
            ),
            (
                Params {
                    samples: Some(1),
                    ..Default::default()
                },
                "samples",
            ),
            (
                Params {
                    crop: Some("0,0,0,1,1".into()),
                    ..Default::default()
                },
                "6 numbers",
            ),
            (
                Params {
                    support_plane: Some("0,0,1".into()),
                    ..Default::default()
                },
                "support_plane needs 4 numbers",
            ),
            (
                Params {
                    support_plane: Some("0,0,0,1".into()),
                    ..Default::default()
                },
                "non-zero normal",
            ),
            (
                Params {
                    up: Some("0,0".into()),
                    ..Default::default()
                },
                "up needs 3 numbers",
            ),
            (
                Params {
                    up: Some("0,0,0".into()),
                    ..Default::default()
                },
                "non-zero direction",
            ),
            (
                Params {
                    crop: Some("0,0,a,1,1,1".into()),
                    ..Default::default()
                },
                "not numbers",
            ),
            (
                Params {
                    pairing: Some("x".into()),
                    ..Default::default()
                },
                "pairing",
            ),
            (
                Params {
                    units: Some("inch".into()),
                    ..Default::default()
                },
                "units",
            ),
            (
                Params {
                    mesh_samples: Some(1),
                    ..Default::default()
                },
                "mesh_samples",
            ),
            (
                Params {
                    format: Some("gif".into()),
                    ..Default::default()
                },
                "format",
            ),
        ];
        for (p, what) in cases {
            let e = p.check(&piper()).err().unwrap();
            assert_eq!(e.status, 400);
            assert!(e.message.contains(what), "{}", e.message);
        }
    }
}
