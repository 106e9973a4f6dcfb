#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A weights file (or the built-in weights) that cannot be used; `source_name` says which.
    #[error("{source_name}: {message}")]
    Weights {
        source_name: String,
        message: String,
    },
    /// Network sizes or tensors that do not fit together.
    #[error("invalid network: {0}")]
    Config(String),
    #[error(transparent)]
    Core(#[from] rcvgrasp_core::CoreError),
    #[error("{0}")]
    Train(String),
}

pub type Result<T> = std::result::Result<T, ModelError>;
