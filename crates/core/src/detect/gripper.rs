//! The gripper as data: a TOML file or a preset, applied at detection time (never in the weights).
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gripper {
    pub name: String,
    pub min_opening_m: f32,
    pub max_opening_m: f32,
    /// Finger extent across the closing axis.
    pub finger_width_m: f32,
    /// Finger extent along the closing axis.
    pub finger_thickness_m: f32,
    /// Finger length along the approach direction.
    pub finger_depth_m: f32,
    pub palm_depth_m: f32,
    pub palm_width_m: f32,
    /// Largest force each finger presses with (N), for `simulate`; detection does not use it.
    /// Optional so older gripper files still load; simulating without it is an error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finger_force_limit_n: Option<f32>,
    /// Closing speed of each finger (m/s), for `simulate`; optional like the force limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closing_speed_m_s: Option<f32>,
}

const PRESETS: [(&str, &str); 3] = [
    ("piper", include_str!("../../../../grippers/piper.toml")),
    ("franka", include_str!("../../../../grippers/franka.toml")),
    (
        "robotiq-2f85",
        include_str!("../../../../grippers/robotiq-2f85.toml"),
    ),
];

/// The preset names, in the order the docs list them.
pub const PRESET_NAMES: [&str; 3] = ["piper", "franka", "robotiq-2f85"];

impl Gripper {
    /// A preset by name, or `None` when `name` is not one (never reads a file).
    pub fn preset(name: &str) -> Option<Self> {
        PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| Self::parse(text, Path::new(n)).expect("the presets are valid"))
    }

    /// Checks dimensions built in code (a file's are checked by [`Gripper::parse`]).
    pub fn check(&self) -> Result<()> {
        self.validate().map_err(CoreError::Config)
    }

    /// A preset name (`piper`, `franka`, `robotiq-2f85`) or a path to a TOML file.
    pub fn load(name_or_path: &str) -> Result<Self> {
        if let Some((_, text)) = PRESETS.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, Path::new(name_or_path));
        }
        let path = Path::new(name_or_path);
        let text = std::fs::read_to_string(path).map_err(|e| {
            CoreError::file(
                path,
                format!(
                    "not a gripper preset (piper, franka, robotiq-2f85) nor a readable file: {e}"
                ),
            )
        })?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let g: Gripper = toml::from_str(text)
            .map_err(|e| CoreError::file(path, format!("bad gripper file: {e}")))?;
        g.validate().map_err(|m| CoreError::file(path, m))?;
        Ok(g)
    }

    fn validate(&self) -> std::result::Result<(), String> {
        let dims = [
            ("finger_width_m", self.finger_width_m),
            ("finger_thickness_m", self.finger_thickness_m),
            ("finger_depth_m", self.finger_depth_m),
            ("palm_depth_m", self.palm_depth_m),
            ("palm_width_m", self.palm_width_m),
            ("max_opening_m", self.max_opening_m),
        ];
        for (name, v) in dims {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(format!("{name} must be in (0, 1) m, got {v}"));
            }
        }
        if let Some(f) = self.finger_force_limit_n {
            if !(f.is_finite() && f > 0.0 && f <= 10_000.0) {
                return Err(format!(
                    "finger_force_limit_n must be in (0, 10000] N, got {f}"
                ));
            }
        }
        if let Some(v) = self.closing_speed_m_s {
            if !(v.is_finite() && v > 0.0 && v <= 2.0) {
                return Err(format!("closing_speed_m_s must be in (0, 2] m/s, got {v}"));
            }
        }
        if !(self.min_opening_m.is_finite()
            && self.min_opening_m >= 0.0
            && self.min_opening_m < self.max_opening_m)
        {
            return Err(format!(
                "min_opening_m ({}) must be ≥ 0 and below max_opening_m ({})",
                self.min_opening_m, self.max_opening_m
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_load() {
        for (n, _) in PRESETS {
            assert_eq!(Gripper::load(n).unwrap().name, n);
            assert_eq!(Gripper::preset(n), Some(Gripper::load(n).unwrap()));
        }
        assert_eq!(PRESET_NAMES, PRESETS.map(|(n, _)| n));
        assert!(Gripper::preset("grippers/piper.toml").is_none());
        assert_eq!(Gripper::load("piper").unwrap().max_opening_m, 0.08);
        for (n, _) in PRESETS {
            let g = Gripper::load(n).unwrap();
            assert!(g.finger_force_limit_n.is_some() && g.closing_speed_m_s.is_some());
        }
    }

    #[test]
    fn impossible_values_are_refused() {
        let bad = PRESETS[0]
            .1
            .replace("min_opening_m = 0.020", "min_opening_m = 0.2");
        assert!(Gripper::parse(&bad, Path::new("g.toml"))
            .unwrap_err()
            .to_string()
            .contains("min_opening_m"));
        let bad = PRESETS[0]
            .1
            .replace("finger_depth_m = 0.040", "finger_depth_m = -1");
        assert!(Gripper::parse(&bad, Path::new("g.toml")).is_err());
        assert!(Gripper::parse("name = 3", Path::new("g.toml"))
            .unwrap_err()
            .to_string()
            .contains("g.toml"));
        assert!(Gripper::load("/nonexistent/g.toml").is_err());
        let bad = format!("{}\nfinger_force_limit_n = -3\n", PRESETS[1].1);
        assert!(Gripper::parse(&bad, Path::new("g.toml"))
            .unwrap_err()
            .to_string()
            .contains("finger_force_limit_n"));
    }
}
