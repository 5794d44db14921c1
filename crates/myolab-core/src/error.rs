//! Error values of the core crate. Every error names the offending field and value so that
//! a front end can point the user at the line of the input file that set it.

use thiserror::Error;

/// A parameter that a checked constructor refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("parameter `{field}` = {value}: {reason}")]
pub struct ParamError {
    /// Name of the parameter, as it is spelt in experiment files.
    pub field: &'static str,
    /// The value that was refused.
    pub value: f64,
    /// Why it was refused.
    pub reason: &'static str,
}

impl ParamError {
    pub fn new(field: &'static str, value: f64, reason: &'static str) -> Self {
        Self {
            field,
            value,
            reason,
        }
    }
}

/// A simulation that could not be carried out or did not finish.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("the state became non-finite at t = {t_s} s ({what})")]
    NonFinite { t_s: f64, what: &'static str },
    #[error("the adaptive integrator needed a step below {h_min_s} s at t = {t_s} s")]
    StepTooSmall { t_s: f64, h_min_s: f64 },
    #[error("the adaptive integrator took more than {max_steps} steps (reached t = {t_s} s); loosen rtol/atol or raise max_steps")]
    TooManySteps { t_s: f64, max_steps: u64 },
    #[error("Newton iteration of the implicit integrator did not converge at t = {t_s} s")]
    NewtonFailed { t_s: f64 },
    #[error("no equilibrium found for the initial state at muscle length {length_mm} mm")]
    NoEquilibrium { length_mm: f64 },
    #[error("no steady state at muscle length {length_mm} mm, velocity {velocity_mm_per_s} mm/s, activation {activation}")]
    NoSteadyState {
        length_mm: f64,
        velocity_mm_per_s: f64,
        activation: f64,
    },
    #[error("input `{field}` is empty or too short: {reason}")]
    BadInput {
        field: &'static str,
        reason: &'static str,
    },
}
