use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: {message}")]
    Weights { path: PathBuf, message: String },
    #[error(transparent)]
    Core(#[from] rcvgrasp_core::CoreError),
    #[error("{0}")]
    Train(String),
}

pub type Result<T> = std::result::Result<T, ModelError>;
