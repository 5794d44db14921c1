//! Pieces that OpenSim's Thelen2003Muscle and Millard2012EquilibriumMuscle share (OpenSim 4.6
//! `MuscleFirstOrderActivationDynamicModel`, `MuscleFixedWidthPennationModel`).

use crate::ParamError;

/// OpenSim's first-order activation dynamics (Thelen 2003, eq. 1-2, as OpenSim implements it):
///
/// ```text
/// da/dt = (u − a)/τ,   τ = τ_act·(0.5 + 1.5a)   if u > a
///                      τ = τ_deact/(0.5 + 1.5a) otherwise
/// ```
///
/// with `u` clamped to [0, 1] and `a` to [`min_activation`, 1] before use (so the rate is
/// finite at zero activation). Time constants in seconds, rate in 1/s.
pub fn first_order_activation_rate(
    a: f64,
    u: f64,
    tau_act: f64,
    tau_deact: f64,
    min_activation: f64,
) -> f64 {
    let u = u.clamp(0.0, 1.0);
    let a = a.clamp(min_activation, 1.0);
    let tau = if u > a {
        tau_act * (0.5 + 1.5 * a)
    } else {
        tau_deact / (0.5 + 1.5 * a)
    };
    (u - a) / tau
}

/// Fixed-width pennation: the fibre keeps the height `h = l_opt·sin φ_opt` of its
/// parallelogram, so `sin φ = h/l_M`, up to `maximum_pennation_angle`, reached at the
/// fibre length `h/sin φ_max` (OpenSim's minimum pennated fibre length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedWidthPennation {
    height: f64,
    max_angle: f64,
    min_length: f64,
}

impl FixedWidthPennation {
    pub fn new(
        optimal_fiber_length: f64,
        angle_at_optimal: f64,
        max_angle: f64,
    ) -> Result<Self, ParamError> {
        let right = std::f64::consts::FRAC_PI_2;
        if !(0.0..right).contains(&max_angle) {
            return Err(ParamError::new(
                "maximum_pennation_angle",
                max_angle,
                "must be in [0, π/2)",
            ));
        }
        if !(0.0..=max_angle).contains(&angle_at_optimal) {
            return Err(ParamError::new(
                "pennation_angle_at_optimal",
                angle_at_optimal,
                "must be in [0, maximum_pennation_angle]",
            ));
        }
        let height = optimal_fiber_length * angle_at_optimal.sin();
        let min_length = if max_angle > 0.0 {
            height / max_angle.sin()
        } else {
            0.0
        };
        Ok(Self {
            height,
            max_angle,
            min_length,
        })
    }

    /// Parallelogram height (m).
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Shortest fibre the pennation model allows (m).
    pub fn minimum_fiber_length(&self) -> f64 {
        self.min_length
    }

    /// Pennation angle (rad) at fibre length `lm` (m).
    pub fn angle(&self, lm: f64) -> f64 {
        if self.height <= 0.0 {
            return 0.0;
        }
        let s = self.height / lm;
        if lm > self.min_length && s < self.max_angle.sin() {
            s.asin()
        } else {
            self.max_angle
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activation_rises_slower_at_high_activation_and_falls_faster() {
        let r = |a, u| first_order_activation_rate(a, u, 0.01, 0.04, 0.01);
        assert_eq!(r(0.5, 0.5), 0.0);
        assert!((r(0.0, 1.0) - 0.99 / (0.01 * 0.515)).abs() < 1e-9); // a clamped to 0.01
        assert!((r(1.0, 0.0) + 1.0 / (0.04 / 2.0)).abs() < 1e-9);
        assert!((r(0.5, 2.0) - r(0.5, 1.0)).abs() < 1e-12); // u clamped to 1
    }

    #[test]
    fn pennation_keeps_the_width_and_saturates() {
        let p = FixedWidthPennation::new(0.1, 0.2, 1.4).unwrap();
        assert!((p.angle(0.1) - 0.2).abs() < 1e-15);
        let lm = 0.08;
        assert!((lm * p.angle(lm).sin() - 0.1 * 0.2f64.sin()).abs() < 1e-15);
        assert_eq!(p.angle(0.5 * p.minimum_fiber_length()), 1.4);
        assert!(FixedWidthPennation::new(0.1, 0.2, 1.6).is_err());
    }
}

/// One muscle-tendon unit of OpenSim's kind, driven by an excitation `u(t)` under prescribed
/// muscle-tendon kinematics `(L(t), v(t))` (m, m/s): two states, `[activation, x]`, where
/// `x` is the fibre length (Thelen, Millard) or the normalised tendon force (DeGroote).
pub trait OpenSimMuscle {
    /// OpenSim's class name.
    fn class(&self) -> &'static str;
    /// Name of the second state (OpenSim's state variable name).
    fn second_state(&self) -> &'static str;
    /// The state OpenSim's `equilibrateMuscles` starts from, at activation `a0`.
    fn initial_state(&self, a0: f64, l: f64, v: f64) -> Option<[f64; 2]>;
    /// State derivatives (NaN where the balance is singular).
    fn derivative(&self, y: &[f64; 2], u: f64, l: f64, v: f64) -> [f64; 2];
    /// What OpenSim reports at a state.
    fn outputs(&self, y: &[f64; 2], l: f64, v: f64) -> Option<MuscleOutputs>;
    /// The tendon force alone (N): a function of the lengths, cheaper than [`Self::outputs`].
    fn tendon_force(&self, y: &[f64; 2], l: f64) -> f64;
}

/// The outputs common to OpenSim's muscles (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleOutputs {
    pub activation: f64,
    pub fiber_length: f64,
    pub fiber_velocity: f64,
    pub pennation_angle: f64,
    pub tendon_force: f64,
}

/// An [`OpenSimMuscle`] under excitation `u(t)` and kinematics `(L, v)(t)`, as an ODE.
pub struct OpenSimOde<'a, M: OpenSimMuscle + ?Sized, U: Fn(f64) -> f64, K: Fn(f64) -> (f64, f64)> {
    pub muscle: &'a M,
    pub excitation: U,
    pub kinematics: K,
}

impl<M: OpenSimMuscle + ?Sized, U: Fn(f64) -> f64, K: Fn(f64) -> (f64, f64)>
    crate::integrate::OdeSystem<2> for OpenSimOde<'_, M, U, K>
{
    fn rhs(&mut self, t: f64, y: &[f64; 2]) -> [f64; 2] {
        let (l, v) = (self.kinematics)(t);
        self.muscle.derivative(y, (self.excitation)(t), l, v)
    }
}

#[cfg(test)]
mod muscle_tests {
    use super::*;

    #[test]
    fn the_cheap_tendon_force_is_the_full_one() {
        let th = crate::model::opensim::thelen::Thelen::new(Default::default()).unwrap();
        let mi = crate::model::opensim::millard::Millard::new(Default::default()).unwrap();
        let dg = crate::model::opensim::degroote::DeGroote::new(Default::default()).unwrap();
        let muscles: [&dyn OpenSimMuscle; 3] = [&th, &mi, &dg];
        for m in muscles {
            for (y, l, v) in [([0.5, 0.095], 0.3, 0.1), ([0.2, 0.3], 0.29, -0.05)] {
                let y = if m.second_state() == "fiber_length" {
                    y
                } else {
                    [y[0], y[1] * 2.0]
                };
                let full = m.outputs(&y, l, v).unwrap().tendon_force;
                assert!(
                    (m.tendon_force(&y, l) - full).abs() <= 1e-12 * full.abs().max(1.0),
                    "{}",
                    m.class()
                );
            }
        }
    }
}
