use std::path::PathBuf;
use thiserror::Error;

/// Errors of readers and writers. Every variant names the file.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system's error is part of the message (not a `source`), so that
    /// error chains (`anyhow`'s `{:#}`) print it once.
    #[error("{path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{path}:{line}: column {column} (`{name}`): {reason}: `{value}`")]
    Value {
        path: PathBuf,
        line: u64,
        column: usize,
        name: String,
        value: String,
        reason: &'static str,
    },
    #[error("{path}:{line}: {message}")]
    Format {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: {what}")]
    Content { path: PathBuf, what: String },
}

impl IoError {
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        IoError::Io {
            path: path.to_path_buf(),
            cause: source,
        }
    }
}
