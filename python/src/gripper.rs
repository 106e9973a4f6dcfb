//! `rcvgrasp.Gripper`: a preset, a TOML file or dimensions given in code, checked by the library.
use crate::errors;
use pyo3::prelude::*;
use rcvgrasp_core::detect::gripper::{Gripper, PRESET_NAMES};
use std::path::PathBuf;

/// A parallel-jaw gripper in metres. It bounds the pairs scored, the grasp width and the
/// collision model (two finger boxes and a palm box).
#[pyclass(name = "Gripper", module = "rcvgrasp", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyGripper(pub Gripper);

#[pymethods]
impl PyGripper {
    /// Dimensions in metres, checked (each in (0, 1) m; min_opening_m below max_opening_m).
    #[new]
    #[pyo3(signature = (*, name, min_opening_m, max_opening_m, finger_width_m, finger_thickness_m, finger_depth_m, palm_depth_m, palm_width_m, finger_force_limit_n=None, closing_speed_m_s=None))]
    #[allow(clippy::too_many_arguments)] // the gripper file's keys and a name
    fn new(
        name: String,
        min_opening_m: f32,
        max_opening_m: f32,
        finger_width_m: f32,
        finger_thickness_m: f32,
        finger_depth_m: f32,
        palm_depth_m: f32,
        palm_width_m: f32,
        finger_force_limit_n: Option<f32>,
        closing_speed_m_s: Option<f32>,
    ) -> PyResult<Self> {
        let g = Gripper {
            name,
            min_opening_m,
            max_opening_m,
            finger_width_m,
            finger_thickness_m,
            finger_depth_m,
            palm_depth_m,
            palm_width_m,
            finger_force_limit_n,
            closing_speed_m_s,
        };
        g.check().map_err(errors::core)?;
        Ok(Self(g))
    }

    /// A built-in preset: `piper`, `franka` or `robotiq-2f85`.
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Gripper::preset(name).map(Self).ok_or_else(|| {
            errors::value(format!(
                "unknown gripper preset `{name}` ({})",
                PRESET_NAMES.join(", ")
            ))
        })
    }

    /// A gripper TOML file (the keys of grippers/*.toml).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text = path.to_string_lossy().into_owned();
        if Gripper::preset(&text).is_some() {
            // `Gripper::load` would take a preset name; a path must be a file.
            return Err(errors::value(format!(
                "`{text}` is a preset name: use Gripper.preset"
            )));
        }
        Gripper::load(&text).map(Self).map_err(errors::core)
    }

    /// The preset names.
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        PRESET_NAMES.to_vec()
    }

    #[getter]
    fn name(&self) -> &str {
        &self.0.name
    }
    #[getter]
    fn min_opening_m(&self) -> f32 {
        self.0.min_opening_m
    }
    #[getter]
    fn max_opening_m(&self) -> f32 {
        self.0.max_opening_m
    }
    #[getter]
    fn finger_width_m(&self) -> f32 {
        self.0.finger_width_m
    }
    #[getter]
    fn finger_thickness_m(&self) -> f32 {
        self.0.finger_thickness_m
    }
    #[getter]
    fn finger_depth_m(&self) -> f32 {
        self.0.finger_depth_m
    }
    #[getter]
    fn palm_depth_m(&self) -> f32 {
        self.0.palm_depth_m
    }
    #[getter]
    fn palm_width_m(&self) -> f32 {
        self.0.palm_width_m
    }

    fn __repr__(&self) -> String {
        let g = &self.0;
        format!(
            "Gripper(name={:?}, min_opening_m={}, max_opening_m={}, finger_width_m={}, finger_thickness_m={}, finger_depth_m={}, palm_depth_m={}, palm_width_m={})",
            g.name,
            g.min_opening_m,
            g.max_opening_m,
            g.finger_width_m,
            g.finger_thickness_m,
            g.finger_depth_m,
            g.palm_depth_m,
            g.palm_width_m
        )
    }
}
