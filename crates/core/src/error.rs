//! Errors of the core library. The binary adds context (which command, which file).
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
    #[error("invalid input: {0}")]
    Input(String),
}

impl CoreError {
    pub fn file(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        CoreError::File {
            path: path.into(),
            message: message.to_string(),
        }
    }
}

pub type Result<T> = std::result::Result<T, CoreError>;
