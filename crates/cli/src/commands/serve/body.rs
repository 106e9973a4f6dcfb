//! The cloud in a `POST /detect` body: `.npy`, PLY or PCD (by content type, else by sniffing the
//! first bytes), or JSON arrays. File formats go through the library's loaders unchanged (the same
//! checks as `detect FILE`): they read paths, so the body is written to a private temporary file
//! first, and the temporary name is replaced by `body` in their messages.
use super::error::ApiError;
use rcvgrasp_core::cloud::io::{load_cloud, LoadOptions};
use rcvgrasp_core::cloud::PointCloud;
use rcvgrasp_core::geometry::P3;
use serde::Deserialize;

/// A body format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Npy,
    Ply,
    Pcd,
    Json,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Npy => "npy",
            Format::Ply => "ply",
            Format::Pcd => "pcd",
            Format::Json => "json",
        }
    }

    /// A `format=` query value.
    pub fn parse(s: &str) -> Result<Self, ApiError> {
        match s {
            "npy" => Ok(Format::Npy),
            "ply" => Ok(Format::Ply),
            "pcd" => Ok(Format::Pcd),
            "json" => Ok(Format::Json),
            _ => Err(ApiError::bad_request(format!(
                "unknown format `{s}` (npy, ply, pcd, json)"
            ))),
        }
    }
}

/// The content types taken, and the ones that only say "bytes" (then the body is sniffed).
const TYPES: &str = "application/x-npy, application/x-ply, application/x-pcd, application/json, \
                     or application/octet-stream / text/plain / none to sniff";

/// The format from the `Content-Type` (parameters such as `charset` ignored), else from the
/// body's first bytes.
pub fn format(content_type: Option<&str>, body: &[u8]) -> Result<Format, ApiError> {
    let mime = content_type
        .map(|t| {
            t.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        })
        .unwrap_or_default();
    match mime.as_str() {
        "application/x-npy" | "application/npy" => Ok(Format::Npy),
        "application/x-ply" | "application/ply" | "model/ply" => Ok(Format::Ply),
        "application/x-pcd" | "application/pcd" => Ok(Format::Pcd),
        "application/json" => Ok(Format::Json),
        "" | "application/octet-stream" | "text/plain" => sniff(body),
        other => {
            let hint = if other == "application/x-www-form-urlencoded" {
                " (curl's --data-binary sets it: add -H 'Content-Type: application/x-ply' or the like)"
            } else {
                ""
            };
            Err(ApiError::unsupported(format!(
                "unsupported content type `{other}`{hint}: send {TYPES}"
            )))
        }
    }
}

/// The format by its magic: `\x93NUMPY`, `ply`, a PCD header line, or a JSON object.
fn sniff(body: &[u8]) -> Result<Format, ApiError> {
    let text = body.trim_ascii_start();
    if body.starts_with(b"\x93NUMPY") {
        Ok(Format::Npy)
    } else if body.starts_with(b"ply") {
        Ok(Format::Ply)
    } else if body.starts_with(b"# .PCD") || body.starts_with(b"VERSION") {
        Ok(Format::Pcd)
    } else if text.starts_with(b"{") {
        Ok(Format::Json)
    } else if body.is_empty() {
        Err(ApiError::bad_request(
            "the request body is empty: send a cloud",
        ))
    } else {
        Err(ApiError::unsupported(format!(
            "cannot tell the body's format from its first bytes: send {TYPES}, or format=…"
        )))
    }
}

/// The JSON body: metres, one row per point.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonCloud {
    points: Vec<P3>,
    #[serde(default)]
    normals: Option<Vec<P3>>,
    /// Sensor origins: orient the normals and the approach.
    #[serde(default)]
    viewpoints: Vec<P3>,
}

/// The cloud in `body`, and the loaders' warnings (the units guess).
pub fn decode(
    format: Format,
    body: &[u8],
    opts: &LoadOptions,
) -> Result<(PointCloud, Vec<String>), ApiError> {
    match format {
        Format::Json => {
            // JSON has no NaN or infinity: every number that parses is finite.
            let c: JsonCloud = serde_json::from_slice(body)
                .map_err(|e| ApiError::bad_request(format!("body (json): {e}")))?;
            if let Some(n) = &c.normals {
                if n.len() != c.points.len() {
                    return Err(ApiError::bad_request(format!(
                        "body (json): {} normals for {} points: give one per point",
                        n.len(),
                        c.points.len()
                    )));
                }
            }
            let cloud = PointCloud {
                points: c.points,
                normals: c.normals,
                viewpoints: c.viewpoints,
            };
            Ok((cloud, Vec::new()))
        }
        Format::Npy | Format::Ply | Format::Pcd => {
            let file = tempfile::Builder::new()
                .prefix("rcvgrasp-body-")
                .suffix(&format!(".{}", format.name()))
                .tempfile()
                .map_err(|e| ApiError::internal(format!("cannot buffer the body: {e}")))?;
            std::fs::write(file.path(), body)
                .map_err(|e| ApiError::internal(format!("cannot buffer the body: {e}")))?;
            let tmp = file.path().display().to_string();
            let named = |m: String| m.replace(&tmp, &format!("body ({})", format.name()));
            load_cloud(file.path(), opts)
                .map(|(c, w)| (c, w.into_iter().map(named).collect()))
                .map_err(|e| ApiError::bad_request(named(super::error::chain(&e))))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_type_then_by_magic() {
        assert_eq!(format(Some("application/x-npy"), b"").unwrap(), Format::Npy);
        assert_eq!(
            format(Some("application/json; charset=utf-8"), b"").unwrap(),
            Format::Json
        );
        assert_eq!(format(None, b"ply\nformat").unwrap(), Format::Ply);
        assert_eq!(format(None, b"\x93NUMPY\x01").unwrap(), Format::Npy);
        assert_eq!(
            format(Some("text/plain"), b"VERSION .7").unwrap(),
            Format::Pcd
        );
        assert_eq!(format(None, b"  {\"points\": []}").unwrap(), Format::Json);
        assert_eq!(format(Some("image/png"), b"ply").unwrap_err().status, 415);
        let curl = format(Some("application/x-www-form-urlencoded"), b"ply").unwrap_err();
        assert!(
            curl.message.contains("-H 'Content-Type"),
            "{}",
            curl.message
        );
        assert_eq!(format(None, b"GIF89a").unwrap_err().status, 415);
        assert_eq!(format(None, b"").unwrap_err().status, 400);
    }

    #[test]
    fn json_bodies() {
        let o = LoadOptions::default();
        let (c, _) = decode(Format::Json, br#"{"points": [[0, 0, 1], [1, 2, 3]]}"#, &o).unwrap();
        assert_eq!(c.points, vec![[0.0, 0.0, 1.0], [1.0, 2.0, 3.0]]);
        for bad in [
            &br#"{"points": [[0, 0]]}"#[..],
            br#"{"points": [[0, 0, NaN]]}"#,
            br#"{"points": [[0, 0, 1]], "normals": []}"#,
            br#"{"pts": []}"#,
        ] {
            assert_eq!(decode(Format::Json, bad, &o).unwrap_err().status, 400);
        }
    }

    #[test]
    fn file_errors_name_the_body_not_the_temporary_file() {
        let e = decode(
            Format::Ply,
            b"ply\nformat ascii 1.0\n",
            &LoadOptions::default(),
        )
        .unwrap_err();
        assert_eq!(e.status, 400);
        assert!(e.message.starts_with("body (ply)"), "{}", e.message);
        assert!(!e.message.contains("rcvgrasp-body-"), "{}", e.message);
    }
}
