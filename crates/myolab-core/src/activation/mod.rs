//! Activation dynamics: excitation (0/1 pulses or a continuous command) → activation.
//!
//! Activation never depends on the mechanics in either paper, so it is computed once per
//! simulation as an [`ActivationSignal`] that the mechanics reads at any time. For the two
//! first-order models the signal is the *exact* solution for a piecewise-constant
//! excitation (a chain of exponentials), so it does not depend on the integrator's step.

mod first_order;
mod low_pass;
mod signal;
mod stimulated;

pub use first_order::FirstOrder;
pub use low_pass::LowPass;
pub use signal::ActivationSignal;
pub use stimulated::{StimulusActivation, StimulusDynamics};

use crate::signal::Excitation;

/// One activation-dynamics model.
pub trait ActivationDynamics {
    /// The activation produced by `excitation`, starting from `initial` at t = 0.
    fn respond(&self, excitation: &Excitation, initial: f64) -> ActivationSignal;
}

/// Solve `da/dt = (target − a)/τ` piecewise, where each excitation segment gives a target
/// and a time constant (which may depend on whether `a` rises or falls).
fn exponential_chain(
    excitation: &Excitation,
    initial: f64,
    mut target_and_tau: impl FnMut(f64, f64) -> (f64, f64),
) -> ActivationSignal {
    let mut starts = Vec::new();
    let mut a0 = Vec::new();
    let mut targets = Vec::new();
    let mut inv_tau = Vec::new();
    let mut a = initial;
    let mut segs = excitation.segments().peekable();
    // before the first excitation segment the excitation is 0
    if let Some(&(s0, _)) = segs.peek() {
        if s0 > 0.0 {
            let (tg, tau) = target_and_tau(0.0, a);
            starts.push(0.0);
            a0.push(a);
            targets.push(tg);
            inv_tau.push(1.0 / tau);
            a = tg + (a - tg) * (-s0 / tau).exp();
        }
    }
    while let Some((s, u)) = segs.next() {
        let (tg, tau) = target_and_tau(u, a);
        starts.push(s);
        a0.push(a);
        targets.push(tg);
        inv_tau.push(1.0 / tau);
        if let Some(&(next, _)) = segs.peek() {
            a = tg + (a - tg) * (-(next - s) / tau).exp();
        }
    }
    ActivationSignal::exponential(starts, a0, targets, inv_tau)
}

#[cfg(test)]
mod tests;
