//! # myolab-core
//!
//! The pure mathematics of myolab. Data flows one way through this crate:
//!
//! ```text
//! spike times ──► pulse raster / excitation ──► activation dynamics ──► activation signal
//!   (signal)          (signal::Excitation)        (activation)          (activation::ActivationSignal)
//!                                                                              │
//! length program / boundary condition (boundary) ──► muscle model (model) ◄────┘
//!                                                    integrated by (integrate)
//!                                                              │
//!                                                              ▼
//!                                 Trace (trace) ──► metrics (metrics) against a recording
//! ```
//!
//! Units are carried in names (`_s`, `_mm`, `_mn`, `_n`); every curve documents its own
//! input and output units and its source. Equations are collected, with their sources, in
//! `docs/models.md` at the repository root; each equation is implemented exactly once, in
//! the `element` module (curves) or the model it belongs to (force balance).
//!
//! Nothing in this crate reads files, prints or spawns threads.

pub mod activation;
pub mod analysis;
pub mod boundary;
pub mod element;
pub mod error;
pub mod integrate;
pub mod limits;
pub mod metrics;
pub mod model;
pub mod signal;
pub mod simulate;
pub mod trace;

pub use error::{ParamError, SimError};

/// Check that a parameter is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite and > 0"))
    }
}

/// Check that a parameter is finite and non-negative.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite and >= 0"))
    }
}

/// Check that a parameter is finite.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite"))
    }
}
