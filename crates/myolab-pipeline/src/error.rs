//! The pipeline's errors. Each names what the user must change: the file, the table and key
//! of a configuration (located to its line by [`crate::text::locate`]), the trial, the
//! recording.
//!
//! Messages carry their causes in their text rather than as `source`s, so that a chain
//! printer (`anyhow`'s `{:#}`) prints each cause once.

use myolab_core::{ParamError, SimError};
use myolab_io::error::IoError;
use std::path::PathBuf;
use thiserror::Error;

/// A value refused after parsing, with the table (dotted; `predict.2` is the third
/// `[[predict]]`; "" for the root) and key it came from.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{message}")]
pub struct ConfigError {
    pub table: String,
    pub key: String,
    pub message: String,
}

impl ConfigError {
    pub fn new(table: &str, key: &str, message: impl Into<String>) -> Self {
        Self {
            table: table.into(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// A core constructor's refusal of a value of `table`, at the key the core names.
    pub fn param(table: &str, e: ParamError) -> Self {
        Self::new(table, e.field, e.to_string())
    }
}

/// Everything the pipeline can refuse or fail at.
#[derive(Debug, Error)]
pub enum Error {
    /// A value refused after parsing; not yet located in its file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A configuration error located in its file: `file:line: [table] key: message`.
    #[error("{}:{} {}{}{message}", path.display(), line.map_or(String::new(), |l| format!("{l}:")), if table.is_empty() { String::new() } else { format!("[{table}] ") }, if key.is_empty() { String::new() } else { format!("`{key}`: ") })]
    Located {
        path: PathBuf,
        line: Option<usize>,
        table: String,
        key: String,
        message: String,
    },
    /// A TOML file that does not parse or does not fit the schema.
    #[error("{}:{line}:{column}: {}{message}", path.display(), key.as_ref().map_or(String::new(), |k| format!("`{k}`: ")))]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        key: Option<String>,
        message: String,
    },
    /// A configuration file that cannot be read as text.
    #[error("{}: {problem}", path.display())]
    Text { path: PathBuf, problem: String },
    /// A reader's or writer's error (it names its file).
    #[error(transparent)]
    Io(#[from] IoError),
    /// A recording or input file read, but unusable for what it was asked for.
    #[error("{}: {problem}", path.display())]
    Input { path: PathBuf, problem: String },
    /// A trial of a plan that cannot be used or predicted.
    #[error("trial `{trial}`: {problem}")]
    Trial { trial: String, problem: String },
    /// A plan that lacks what the command needs (`[fit]`, `[[predict]]`).
    #[error("{0}")]
    Plan(&'static str),
    /// A characterization that cannot start or run (a start the data do not give, a stage
    /// the fitter refuses).
    #[error("characterize: {0}")]
    Characterize(String),
    /// A model file written by `myolab fit` that cannot be loaded.
    #[error("{}: {problem}", path.display())]
    Fitted { path: PathBuf, problem: String },
    /// A fit with problems (parameters the data do not determine, …), refused unless the
    /// user accepts it.
    #[error("the fit cannot be trusted: {}; nothing written (to accept it: --accept-poor-fit, or accept_poor_fit=True in Python)", problems.join("; "))]
    PoorFit { problems: Vec<String> },
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Fit(#[from] myolab_fit::FitError),
    #[error(transparent)]
    Study(#[from] myolab_study::StudyError),
    #[error(transparent)]
    Stats(#[from] myolab_stats::StatsError),
    /// An error of a run set up by the file `path` (which the message did not name).
    #[error("{}: {inner}", path.display())]
    In { path: PathBuf, inner: Box<Error> },
}

impl Error {
    pub(crate) fn input(path: &std::path::Path, problem: impl Into<String>) -> Self {
        Error::Input {
            path: path.to_path_buf(),
            problem: problem.into(),
        }
    }

    pub(crate) fn trial(trial: &str, problem: impl std::fmt::Display) -> Self {
        Error::Trial {
            trial: trial.to_string(),
            problem: problem.to_string(),
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
