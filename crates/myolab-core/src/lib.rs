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

/// Why a subnormal value is refused: it passes `> 0`, but its reciprocal is infinite
/// (`tau_deact_s = 5e-324` put NaN in a trace, issue 37).
const SUBNORMAL: &str =
    "is subnormal (below 2.2e-308, where 1/x overflows): no parameter is usable this small";

/// Check that a parameter is finite and strictly positive, and not subnormal.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        if value < f64::MIN_POSITIVE {
            return Err(ParamError::new(field, value, SUBNORMAL));
        }
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite and > 0"))
    }
}

/// Check that a parameter is finite and non-negative (0, or not subnormal).
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        if value > 0.0 && value < f64::MIN_POSITIVE {
            return Err(ParamError::new(field, value, SUBNORMAL));
        }
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite and >= 0"))
    }
}

#[cfg(test)]
mod checks {
    #[test]
    fn subnormal_values_are_refused_where_positive_ones_are_asked_for() {
        assert!(super::positive("x", f64::MIN_POSITIVE).is_ok());
        let e = super::positive("tau_deact_s", 5e-324).unwrap_err();
        assert_eq!(e.field, "tau_deact_s");
        assert!(e.to_string().contains("subnormal"), "{e}");
        assert!(super::non_negative("x", 0.0).is_ok());
        assert!(super::non_negative("x", 1e-320).is_err());
        // through a constructor, as a file's value reaches it
        let e = crate::activation::FirstOrder::new(0.01, 5e-324, 1.0).unwrap_err();
        assert_eq!(e.field, "tau_deact_s");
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
