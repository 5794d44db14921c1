//! What a muscle lab computes from its lever recordings: twitch and tetanus kinetics
//! ([`isometric`]) and work-loop work and power ([`workloop`]), with the signal processing
//! they rest on ([`filter`]: Butterworth low-pass and zero-phase filtering; [`peaks`]:
//! peak finding).
//!
//! The definitions are those of workloopR 1.1.4 (Baliga & Senthivasan, rOpenSci; GPL-3),
//! which labs use and trust: each function here states the definition it implements and
//! where myolab's reading of it is a choice. The code is myolab's own, written from the
//! documented behaviour (docs/analysis.md). Indices are 0-based here; workloopR's are
//! 1-based, and its time base puts sample `n` (1-based) at `n / fs`.

pub mod filter;
pub mod isometric;
pub mod peaks;
pub mod workloop;

/// An analysis that cannot be carried out on its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("{what}: {reason}")]
    Input { what: &'static str, reason: String },
}

impl AnalysisError {
    pub(crate) fn input(what: &'static str, reason: impl Into<String>) -> Self {
        Self::Input {
            what,
            reason: reason.into(),
        }
    }
}
