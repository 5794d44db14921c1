//! OpenSim's `Thelen2003Muscle` (Thelen 2003, J Biomech Eng 125:70, as implemented in
//! OpenSim 4.6): one pure function per curve, property names as in an `.osim` file, SI units
//! (m, m/s, N), lengthening positive, velocities normalised by `max_contraction_velocity ·
//! optimal_fiber_length`.
//!
//! ```text
//! activation:  da/dt = (u − a)/τ,  τ = τ_act·(0.5 + 1.5a) if u > a, τ_deact/(0.5 + 1.5a) else
//!              (a and u clamped to [minimum_activation, 1] and [0, 1])
//! f_AL(l̃)    = exp(−(l̃ − 1)²/KshapeActive)
//! f_PE(l̃)    = (exp(KshapePassive·(l̃ − 1)/FmaxMuscleStrain) − 1)/(exp(KshapePassive) − 1), l̃ > 1
//! f_SE(ε)     = F_toe/(e^3 − 1)·(exp(3ε/ε_toe) − 1) for 0 < ε ≤ ε_toe;  k_lin(ε − ε_toe) + F_toe above
//!              F_toe = 0.33, ε_toe = 99ε0·e³/(166e³ − 67), k_lin = 0.67/(ε0 − ε_toe), ε0 = FmaxTendonStrain
//! pennation:   fixed width h = l_opt·sin φ_opt, sin φ = h/l_M
//! balance:     f_SE = (a·f_AL·f_V + f_PE)·cos φ  ⇒  a·f_AL·f_V = f_SE/cos φ − f_PE
//! inverse FV (Thelen eqs. 6-7, `calcdlceN`), F = a·f_AL·f_V, afl = a·f_AL:
//!   b = afl + F/Af                           (F ≤ afl, shortening)
//!     = (2 + 2/Af)(afl·Flen − F)/(Flen − 1)   (F > afl, lengthening)
//!   v̂ = (0.25 + 0.75a)(F − afl)/b           for 0 < F < fv_linear_extrap_threshold·afl·Flen
//!   else linear extrapolation of v̂(F) from the nearest end of that range
//! ```
//!
//! As in OpenSim, the activation in the inverse force-velocity is the state itself (not
//! clamped), and `f_AL` and `a` must stay positive (OpenSim throws; myolab returns `None`).

use crate::integrate::OdeSystem;
use crate::{positive, ParamError};
use serde::{Deserialize, Serialize};

/// Thelen2003Muscle properties with OpenSim's names (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct ThelenParams {
    pub max_isometric_force: f64,
    pub optimal_fiber_length: f64,
    pub tendon_slack_length: f64,
    pub pennation_angle_at_optimal: f64,
    pub max_contraction_velocity: f64,
    pub activation_time_constant: f64,
    pub deactivation_time_constant: f64,
    pub minimum_activation: f64,
    pub FmaxTendonStrain: f64,
    pub FmaxMuscleStrain: f64,
    pub KshapeActive: f64,
    pub KshapePassive: f64,
    pub Af: f64,
    pub Flen: f64,
    pub fv_linear_extrap_threshold: f64,
}

impl Default for ThelenParams {
    /// OpenSim 4.6's values of the curve properties that an `.osim` file may omit, as the
    /// reference harness recorded them (`shared/reference/opensim_params.json`:
    /// FmaxTendonStrain 0.04, Flen 1.4; older OpenSim sources default to 0.033 and 1.8), with
    /// the harness's geometry and time constants.
    fn default() -> Self {
        Self {
            max_isometric_force: 1000.0,
            optimal_fiber_length: 0.1,
            tendon_slack_length: 0.2,
            pennation_angle_at_optimal: 0.0,
            max_contraction_velocity: 10.0,
            activation_time_constant: 0.015,
            deactivation_time_constant: 0.06,
            minimum_activation: 0.01,
            FmaxTendonStrain: 0.04,
            FmaxMuscleStrain: 0.6,
            KshapeActive: 0.45,
            KshapePassive: 5.0,
            Af: 0.25,
            Flen: 1.4,
            fv_linear_extrap_threshold: 0.95,
        }
    }
}

/// Activation rate (1/s): OpenSim's first-order activation dynamics
/// ([`super::opensim_common::first_order_activation_rate`]).
pub fn activation_derivative(a: f64, u: f64, p: &ThelenParams) -> f64 {
    super::opensim_common::first_order_activation_rate(
        a,
        u,
        p.activation_time_constant,
        p.deactivation_time_constant,
        p.minimum_activation,
    )
}

/// Active force-length multiplier at normalised fibre length `l`.
pub fn active_force_length(l: f64, p: &ThelenParams) -> f64 {
    (-(l - 1.0) * (l - 1.0) / p.KshapeActive).exp()
}

/// Passive force-length multiplier at normalised fibre length `l`.
pub fn passive_force_length(l: f64, p: &ThelenParams) -> f64 {
    if l > 1.0 {
        ((p.KshapePassive * (l - 1.0) / p.FmaxMuscleStrain).exp() - 1.0)
            / (p.KshapePassive.exp() - 1.0)
    } else {
        0.0
    }
}

/// Toe strain and linear stiffness of the tendon (exact forms of OpenSim's comment).
fn tendon_constants(p: &ThelenParams) -> (f64, f64) {
    let e0 = p.FmaxTendonStrain;
    let e3 = 3f64.exp();
    let e_toe = 99.0 * e0 * e3 / (166.0 * e3 - 67.0);
    (e_toe, 0.67 / (e0 - e_toe))
}

/// Normalised tendon force at tendon strain `strain`.
pub fn tendon_force_length(strain: f64, p: &ThelenParams) -> f64 {
    const F_TOE: f64 = 0.33;
    let (e_toe, k_lin) = tendon_constants(p);
    if strain > e_toe {
        k_lin * (strain - e_toe) + F_TOE
    } else if strain > 0.0 {
        F_TOE / (3f64.exp() - 1.0) * ((3.0 * strain / e_toe).exp() - 1.0)
    } else {
        0.0
    }
}

/// Normalised fibre velocity from `a`, `f_AL` and `F = a·f_AL·f_V` (Thelen eqs. 6-7 with
/// OpenSim's linear extrapolation).
pub fn fiber_velocity(a: f64, fal: f64, f: f64, p: &ThelenParams) -> f64 {
    let afl = a * fal;
    let asy_e = afl * p.Flen;
    let thr = p.fv_linear_extrap_threshold;
    let b_of = |fm: f64| {
        if fm <= afl {
            (afl + fm / p.Af, 1.0 / p.Af)
        } else {
            let k = (2.0 + 2.0 / p.Af) / (p.Flen - 1.0);
            (k * (afl * p.Flen - fm), -k)
        }
    };
    let g = 0.25 + 0.75 * a;
    if f > 0.0 && f < asy_e * thr {
        let (b, _) = b_of(f);
        g * (f - afl) / b
    } else {
        let f0 = if f <= 0.0 { 0.0 } else { thr * asy_e };
        let (b, db) = b_of(f0);
        let v0 = g * (f0 - afl) / b;
        let slope = g / b - g * (f0 - afl) / (b * b) * db;
        v0 + slope * (f - f0)
    }
}

/// The muscle, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Thelen {
    pub p: ThelenParams,
    /// Height of the fixed-width pennation parallelogram (m).
    height: f64,
}

/// Everything about the muscle at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenState {
    pub pennation_angle: f64,
    pub tendon_length: f64,
    pub tendon_force: f64,
    pub active_force_length: f64,
    pub passive_force_length: f64,
    pub force_velocity: f64,
    /// Fibre velocity (m/s).
    pub fiber_velocity: f64,
}

impl Thelen {
    pub fn new(p: ThelenParams) -> Result<Self, ParamError> {
        for (n, v) in [
            ("max_isometric_force", p.max_isometric_force),
            ("optimal_fiber_length", p.optimal_fiber_length),
            ("tendon_slack_length", p.tendon_slack_length),
            ("max_contraction_velocity", p.max_contraction_velocity),
            ("activation_time_constant", p.activation_time_constant),
            ("deactivation_time_constant", p.deactivation_time_constant),
            ("minimum_activation", p.minimum_activation),
            ("FmaxTendonStrain", p.FmaxTendonStrain),
            ("FmaxMuscleStrain", p.FmaxMuscleStrain),
            ("KshapeActive", p.KshapeActive),
            ("KshapePassive", p.KshapePassive),
            ("Af", p.Af),
        ] {
            positive(n, v)?;
        }
        if p.Flen <= 1.0 {
            return Err(ParamError::new("Flen", p.Flen, "must be > 1"));
        }
        if p.fv_linear_extrap_threshold <= 1.0 / p.Flen {
            return Err(ParamError::new(
                "fv_linear_extrap_threshold",
                p.fv_linear_extrap_threshold,
                "must be > 1/Flen",
            ));
        }
        if !(0.0..1.5).contains(&p.pennation_angle_at_optimal) {
            return Err(ParamError::new(
                "pennation_angle_at_optimal",
                p.pennation_angle_at_optimal,
                "must be in [0, 1.5) rad",
            ));
        }
        Ok(Self {
            height: p.optimal_fiber_length * p.pennation_angle_at_optimal.sin(),
            p,
        })
    }

    /// The muscle at activation `a` and fibre length `lm` (m) under muscle-tendon length `l`;
    /// `None` where OpenSim raises (zero activation or force-length, 90° pennation).
    pub fn state(&self, a: f64, lm: f64, l: f64) -> Option<ThelenState> {
        let p = &self.p;
        if lm.is_nan() || lm <= self.height || a <= f64::EPSILON {
            return None;
        }
        let phi = (self.height / lm).asin();
        let cos_phi = phi.cos();
        let lt = l - lm * cos_phi;
        let fse = tendon_force_length(lt / p.tendon_slack_length - 1.0, p);
        let ln = lm / p.optimal_fiber_length;
        let fal = active_force_length(ln, p);
        let fpe = passive_force_length(ln, p);
        if fal <= f64::EPSILON || cos_phi <= f64::EPSILON {
            return None;
        }
        let afalfv = fse / cos_phi - fpe;
        let v =
            fiber_velocity(a, fal, afalfv, p) * p.max_contraction_velocity * p.optimal_fiber_length;
        Some(ThelenState {
            pennation_angle: phi,
            tendon_length: lt,
            tendon_force: fse * p.max_isometric_force,
            active_force_length: fal,
            passive_force_length: fpe,
            force_velocity: afalfv / (a * fal),
            fiber_velocity: v,
        })
    }

    /// The static equilibrium fibre length (zero fibre velocity: `f_SE = (a·f_AL + f_PE)·cos φ`)
    /// at activation `a` and muscle-tendon length `l`, by bisection. OpenSim's initialisation
    /// gives the same answer when the muscle-tendon unit is still (its Newton iteration then
    /// solves this equation); when it moves, OpenSim shares the velocity between fibre and
    /// tendon by a stiffness heuristic, which myolab does not reproduce.
    pub fn static_equilibrium(&self, a: f64, l: f64) -> Option<f64> {
        let p = &self.p;
        let g = |lm: f64| {
            let phi = (self.height / lm).asin();
            let lt = l - lm * phi.cos();
            let ln = lm / p.optimal_fiber_length;
            tendon_force_length(lt / p.tendon_slack_length - 1.0, p)
                - (a * active_force_length(ln, p) + passive_force_length(ln, p)) * phi.cos()
        };
        // g > 0 at a short fibre (tendon stretched), < 0 with a slack tendon
        let lo = self.height.max(1e-6 * p.optimal_fiber_length) * (1.0 + 1e-9);
        let hi = (l - p.tendon_slack_length).max(lo) + p.optimal_fiber_length;
        super::bisect(lo, hi, g)
    }
}

/// `[a, l_M]` under excitation `u(t)` and muscle-tendon kinematics `L(t)`.
pub struct ThelenOde<'a, U: Fn(f64) -> f64, K: Fn(f64) -> f64> {
    pub muscle: &'a Thelen,
    pub excitation: U,
    pub length: K,
}

impl<U: Fn(f64) -> f64, K: Fn(f64) -> f64> OdeSystem<2> for ThelenOde<'_, U, K> {
    fn rhs(&mut self, t: f64, y: &[f64; 2]) -> [f64; 2] {
        let da = activation_derivative(y[0], (self.excitation)(t), &self.muscle.p);
        let v = self
            .muscle
            .state(y[0], y[1], (self.length)(t))
            .map_or(f64::NAN, |s| s.fiber_velocity);
        [da, v]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tendon_passes_through_one_at_its_strain_and_is_continuous_at_the_toe() {
        let p = ThelenParams::default();
        assert!((tendon_force_length(0.04, &p) - 1.0).abs() < 1e-12);
        let (e_toe, _) = tendon_constants(&p);
        let below = tendon_force_length(e_toe * (1.0 - 1e-12), &p);
        let above = tendon_force_length(e_toe * (1.0 + 1e-12), &p);
        assert!((below - above).abs() < 1e-9 && (below - 0.33).abs() < 1e-9);
    }

    #[test]
    fn inverse_force_velocity_is_continuous_at_its_joins_and_zero_at_isometric() {
        let p = ThelenParams::default();
        let (a, fal) = (0.7, 0.9);
        assert!(fiber_velocity(a, fal, a * fal, &p).abs() < 1e-15);
        let thr = p.fv_linear_extrap_threshold * a * fal * p.Flen;
        for x in [0.0, thr] {
            let l = fiber_velocity(a, fal, x - 1e-10, &p);
            let r = fiber_velocity(a, fal, x + 1e-10, &p);
            assert!((l - r).abs() < 1e-7, "join at {x}: {l} vs {r}");
        }
        // monotone in force
        let mut last = f64::NEG_INFINITY;
        for k in -10..=140 {
            let v = fiber_velocity(a, fal, k as f64 * 0.01, &p);
            assert!(v > last);
            last = v;
        }
    }
}
