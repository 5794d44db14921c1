use super::{exponential_chain, ActivationDynamics, ActivationSignal};
use crate::signal::Excitation;
use crate::{positive, ParamError};
use serde::{Deserialize, Serialize};

/// First-order activation with separate activation and deactivation time constants:
///
/// ```text
/// da/dt = (g·u − a) / τ,     τ = τ_act if g·u > a (rising), τ_deact otherwise (falling)
/// ```
///
/// `u` is the excitation (dimensionless; pulses are 0/1), `g` a gain (`scaling`, default 1),
/// time constants in seconds. This is the constant-τ form of the activation dynamics of
/// Zajac (1989, Crit Rev Biomed Eng 17:359); OpenSim's Thelen2003 and MuJoCo scale τ with
/// activation, and those variants belong to the peer models. Within a segment of constant
/// excitation `a` approaches its target monotonically, so the rising/falling choice is fixed
/// per segment and the piecewise-exponential solution is exact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FirstOrder {
    tau_act_s: f64,
    tau_deact_s: f64,
    scaling: f64,
}

impl FirstOrder {
    pub fn new(tau_act_s: f64, tau_deact_s: f64, scaling: f64) -> Result<Self, ParamError> {
        Ok(Self {
            tau_act_s: positive("tau_act_s", tau_act_s)?,
            tau_deact_s: positive("tau_deact_s", tau_deact_s)?,
            scaling: positive("scaling", scaling)?,
        })
    }
    pub fn tau_act_s(&self) -> f64 {
        self.tau_act_s
    }
    pub fn tau_deact_s(&self) -> f64 {
        self.tau_deact_s
    }
    pub fn scaling(&self) -> f64 {
        self.scaling
    }
}

impl ActivationDynamics for FirstOrder {
    fn respond(&self, excitation: &Excitation, initial: f64) -> ActivationSignal {
        exponential_chain(excitation, initial, |u, a| {
            let target = self.scaling * u;
            let tau = if target > a {
                self.tau_act_s
            } else {
                self.tau_deact_s
            };
            (target, tau)
        })
    }
}
