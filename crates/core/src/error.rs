//! Errors of the core library. The binary adds context (which command, which file).
//!
//! Errors caused by another error (an I/O failure, a parser's error) keep it as their
//! [`std::error::Error::source`]: the message names the file and the problem, the source says what
//! went wrong underneath (the CLI prints the whole chain, `path: problem: cause`).
use std::path::{Path, PathBuf};

/// The underlying error of a parse failure.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
    /// Reading or writing `path` failed.
    #[error("{path}: {message}")]
    Io {
        path: PathBuf,
        message: String,
        #[source]
        source: std::io::Error,
    },
    /// The contents of `path` (or, without a path, an input text) do not parse.
    #[error("{}{message}", parse_prefix(.path.as_deref()))]
    Parse {
        path: Option<PathBuf>,
        message: String,
        #[source]
        source: BoxError,
    },
    #[error("invalid input: {0}")]
    Input(String),
    /// The inputs of one run do not fit together (e.g. a transform count that matches no input);
    /// the message says what to give instead.
    #[error("{0}")]
    InputSet(String),
}

fn parse_prefix(path: Option<&Path>) -> String {
    match path {
        Some(p) => format!("{}: ", p.display()),
        None => "invalid input: ".into(),
    }
}

impl CoreError {
    pub fn file(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        CoreError::File {
            path: path.into(),
            message: message.to_string(),
        }
    }

    /// An I/O failure on `path`; `message` says what was being done ("cannot read file").
    pub fn io(
        path: impl Into<PathBuf>,
        message: impl std::fmt::Display,
        source: std::io::Error,
    ) -> Self {
        CoreError::Io {
            path: path.into(),
            message: message.to_string(),
            source,
        }
    }

    /// `path` does not parse; `source` is the parser's error.
    pub fn parse(
        path: impl Into<PathBuf>,
        message: impl std::fmt::Display,
        source: impl Into<BoxError>,
    ) -> Self {
        CoreError::Parse {
            path: Some(path.into()),
            message: message.to_string(),
            source: source.into(),
        }
    }

    /// An input text (not a file) does not parse.
    pub fn input_parse(message: impl std::fmt::Display, source: impl Into<BoxError>) -> Self {
        CoreError::Parse {
            path: None,
            message: message.to_string(),
            source: source.into(),
        }
    }

    /// The error attributed to the file `path` it came from: an [`CoreError::Input`] becomes a
    /// [`CoreError::File`], a path-less parse error gets the path; others are returned unchanged.
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            CoreError::Input(m) => CoreError::file(path, m),
            CoreError::Parse {
                path: None,
                message,
                source,
            } => CoreError::Parse {
                path: Some(path.to_path_buf()),
                message,
                source,
            },
            other => other,
        }
    }
}

pub type Result<T> = std::result::Result<T, CoreError>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn causes_are_kept_as_sources() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = CoreError::io("/a/b.ply", "cannot read file", io);
        assert_eq!(e.to_string(), "/a/b.ply: cannot read file");
        assert_eq!(e.source().unwrap().to_string(), "gone");
        let j = serde_json::from_str::<serde_json::Value>("{").unwrap_err();
        let e = CoreError::input_parse("intrinsics JSON is malformed", j);
        assert_eq!(e.to_string(), "invalid input: intrinsics JSON is malformed");
        let e = e.in_file(Path::new("K.intr"));
        assert_eq!(e.to_string(), "K.intr: intrinsics JSON is malformed");
        assert!(e.source().unwrap().to_string().contains("EOF"));
        let e = CoreError::Input("bad".into()).in_file(Path::new("x"));
        assert_eq!(e.to_string(), "x: bad");
    }
}
