//! Library errors as Python exceptions: files (`OSError`) apart from bad values (`ValueError`),
//! with the whole message chain the CLI would print (`path: problem: cause`).
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;
use rcvgrasp_core::CoreError;
use rcvgrasp_model::ModelError;

/// `e` and its sources, joined as the CLI prints them.
fn chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        msg.push_str(&format!(": {s}"));
        source = s.source();
    }
    msg
}

pub fn core(e: CoreError) -> PyErr {
    let msg = chain(&e);
    match e {
        CoreError::File { .. } | CoreError::Io { .. } | CoreError::Parse { path: Some(_), .. } => {
            PyOSError::new_err(msg)
        }
        CoreError::Config(_)
        | CoreError::Input(_)
        | CoreError::InputSet(_)
        | CoreError::Parse { path: None, .. } => PyValueError::new_err(msg),
    }
}

/// A weights file that cannot be used is a file error; the rest cannot come from user input.
pub fn model(e: ModelError) -> PyErr {
    let msg = chain(&e);
    match e {
        ModelError::Core(c) => core(c),
        ModelError::Weights { .. } => PyOSError::new_err(msg),
        ModelError::Config(_) | ModelError::Train(_) => PyRuntimeError::new_err(msg),
    }
}

pub fn value(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}
