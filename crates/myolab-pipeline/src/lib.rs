//! The pipeline behind myolab's front ends: experiment files (`simulate`), fit and
//! validation plans (`fit`, `validate`), their TOML schemas, and the errors that point at
//! the line of the key a refused value came from.
//!
//! The command-line tool and the Python package are two shells over this crate: each reads
//! its arguments, calls these functions, and presents the values they return (files and
//! figures, or Python objects). No front end computes a result of its own.
//!
//! Layering: `myolab-core` (mathematics) → `myolab-io` (readers) → `myolab-fit` (fitting) →
//! `myolab-study` (the runner) → this crate, with `myolab-stats` and `myolab-report` beside. It
//! prints nothing; it writes only the output folders of the studies it is asked to run.

pub mod analyze;
pub mod catalogue;
pub mod characterize;
pub mod compare;
pub mod compare_muscles;
pub mod error;
pub mod experiment;
mod locate;
pub mod muscle;
pub mod osim;
pub mod plan;
pub mod recording;
pub mod run;
pub mod score;
pub mod screen;
pub mod study;
pub mod text;
pub mod validate;
pub mod van_soest_hatze;

pub use error::{ConfigError, Error, Result};
pub use experiment::Experiment;
pub use plan::Plan;
pub use run::{run_experiment, RunOutput, Summary};
pub use text::{load_toml, locate, parse_toml, read_text};
