//! Reading `detect`'s JSON (`rcvgrasp.grasps/1`) back as grasps to simulate. Anything else — another
//! schema, other units, a pose that is not rigid — is an error naming the file.
use super::trial::{rigid_rotation, SimGrasp};
use crate::detect::gripper::Gripper;
use crate::geometry::P3;
use crate::{CoreError, Result};
use serde::Deserialize;
use std::path::Path;

pub const GRASPS_SCHEMA: &str = "rcvgrasp.grasps/1";

#[derive(Deserialize)]
struct FileGrasp {
    position: P3,
    rotation: [[f32; 3]; 3],
    width: f32,
}

#[derive(Deserialize)]
struct GraspsFile {
    schema: String,
    #[serde(default)]
    units: Option<String>,
    #[serde(default)]
    frame: Option<String>,
    #[serde(default)]
    gripper: Option<Gripper>,
    grasps: Vec<FileGrasp>,
}

/// The grasps of a detect JSON, with the gripper and frame it names.
pub struct DetectGrasps {
    pub grasps: Vec<SimGrasp>,
    pub gripper: Option<Gripper>,
    pub frame: Option<String>,
}

pub fn parse_detect_json(text: &str, path: &Path) -> Result<DetectGrasps> {
    let f: GraspsFile = serde_json::from_str(text).map_err(|e| {
        CoreError::parse(
            path,
            format!("not a detect grasps file ({GRASPS_SCHEMA} JSON)"),
            e,
        )
    })?;
    if f.schema != GRASPS_SCHEMA {
        return Err(CoreError::file(
            path,
            format!("schema is `{}`, expected `{GRASPS_SCHEMA}`", f.schema),
        ));
    }
    if let Some(u) = f.units.as_deref().filter(|u| *u != "metres") {
        return Err(CoreError::file(
            path,
            format!("units are `{u}`, expected metres"),
        ));
    }
    let mut grasps = Vec::with_capacity(f.grasps.len());
    for (i, g) in f.grasps.iter().enumerate() {
        rigid_rotation(&g.rotation)
            .map_err(|e| CoreError::file(path, format!("grasp {i}: {e}")))?;
        if !(g.position.iter().all(|v| v.is_finite()) && g.width.is_finite() && g.width >= 0.0) {
            return Err(CoreError::file(
                path,
                format!("grasp {i}: position or width is not finite and ≥ 0"),
            ));
        }
        grasps.push(SimGrasp {
            position: g.position,
            rotation: g.rotation,
            width: g.width,
        });
    }
    Ok(DetectGrasps {
        grasps,
        gripper: f.gripper,
        frame: f.frame,
    })
}

pub fn load_detect_json(path: &Path) -> Result<DetectGrasps> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CoreError::io(path, "cannot read file", e))?;
    parse_detect_json(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_units_and_rigidity_are_checked() {
        let p = Path::new("g.json");
        let ok = r#"{"schema":"rcvgrasp.grasps/1","units":"metres","grasps":[
            {"position":[0,0,0],"rotation":[[1,0,0],[0,1,0],[0,0,1]],"width":0.05}]}"#;
        assert_eq!(parse_detect_json(ok, p).unwrap().grasps.len(), 1);
        let sheared = ok.replace("[[1,0,0]", "[[1,0.5,0]");
        let e = parse_detect_json(&sheared, p).err().unwrap().to_string();
        assert!(e.contains("g.json") && e.contains("grasp 0"), "{e}");
        let other = ok.replace("grasps/1", "weights/2");
        assert!(parse_detect_json(&other, p).is_err());
        assert!(parse_detect_json("[1, 2]", p)
            .err()
            .unwrap()
            .to_string()
            .contains("not a detect grasps file"));
        let mm = ok.replace("metres", "millimetres");
        assert!(parse_detect_json(&mm, p).is_err());
    }
}
