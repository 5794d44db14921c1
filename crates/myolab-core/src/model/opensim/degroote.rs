//! OpenSim's DeGrooteFregly2016Muscle (De Groote et al. 2016, Ann Biomed Eng 44:2922;
//! opensim-core `DeGrooteFregly2016Muscle.h/.cpp`), explicit tendon dynamics, fibre damping 0,
//! with OpenSim's property names. Lengths in m, velocities in m/s, forces in N, as in OpenSim.
//!
//! ```text
//! f_L(l)  = Σ_{i=1..3} b1i·exp(−½(x − b2i)²/(b3i + b4i·x)²),  x = (l − 1)/w + 1
//! f_PE(l) = (exp(kPE(l − 1)/e0) − exp(kPE(0.2 − 1)/e0)) / (exp(kPE) − exp(kPE(0.2 − 1)/e0))
//! f_V(v)  = d1·ln(d2·v + d3 + sqrt((d2·v + d3)² + 1)) + d4,   v = v_M/(v_max·l_opt)
//! f_V⁻¹(f) = (sinh((f − d4)/d1) − d3)/d2
//! f_T(l̃T) = c1·exp(kT(l̃T − c2)) − c3,  kT = ln((1 + c3)/c1)/(1 + ε_T0 − c2)
//! states: a, F̃T;  l_T = l_Ts·l̃T(F̃T),  l_M cos φ = l_MT − l_T
//! pennation (fixed width h = l_opt·sin φ_opt): l_M = √((l_MT − l_T)² + h²), cos φ = (l_MT − l_T)/l_M
//! balance: F̃T = (a·f_L·f_V + f_PE)·cos φ  ⇒  ṽ_M = f_V⁻¹((F̃T/cos φ − f_PE)/(a·f_L))
//! dF̃T/dt = f_T'(l̃T)·(v_MT − v_M/cos φ)/l_Ts,   v_M = ṽ_M·v_max·l_opt
//! da/dt  = [(f + ½)/(τa(½ + 3a/2)) + (½ − f)(½ + 3a/2)/τd]·(e − a),  f = ½·tanh(b(e − a))
//! ```
//!
//! The division by `a·f_L` is singular at zero activation; OpenSim has the same singularity
//! (it bounds activation below by `minimum activation`); myolab refuses to evaluate it rather
//! than return an infinite velocity (the caller's excitation keeps `a > 0`). Fibre damping and
//! the implicit tendon mode are not implemented.

use super::common::{MuscleOutputs, OpenSimMuscle};
use crate::ParamError;

/// Curve constants of the published model (hard-coded in OpenSim).
pub mod constants {
    pub const B: [[f64; 4]; 3] = [
        [
            0.8150671134243542,
            1.055033428970575,
            0.162384573599574,
            0.063303448465465,
        ],
        [
            0.433004984392647,
            0.71677541339776,
            -0.029947116970696,
            0.200356847296188,
        ],
        [0.1, 1.0, 0.353553390593274, 0.0],
    ];
    pub const KPE: f64 = 4.0;
    pub const MIN_NORM_FIBER_LENGTH: f64 = 0.2;
    pub const C1: f64 = 0.2;
    pub const C2: f64 = 1.0;
    pub const C3: f64 = 0.2;
    pub const D1: f64 = -0.3211346127989808;
    pub const D2: f64 = -8.149;
    pub const D3: f64 = -0.374;
    pub const D4: f64 = 0.8825327733249912;
}
use constants::*;

pub fn active_force_length(l: f64, width_scale: f64) -> f64 {
    let x = (l - 1.0) / width_scale + 1.0;
    B.iter()
        .map(|b| b[0] * (-0.5 * (x - b[1]).powi(2) / (b[2] + b[3] * x).powi(2)).exp())
        .sum()
}

pub fn passive_force_length(l: f64, e0: f64) -> f64 {
    let offset = (KPE * (MIN_NORM_FIBER_LENGTH - 1.0) / e0).exp();
    ((KPE * (l - 1.0) / e0).exp() - offset) / (KPE.exp() - offset)
}

pub fn force_velocity(v: f64) -> f64 {
    let u = D2 * v + D3;
    D1 * (u + (u * u + 1.0).sqrt()).ln() + D4
}

pub fn force_velocity_inverse(f: f64) -> f64 {
    (((f - D4) / D1).sinh() - D3) / D2
}

pub fn tendon_stiffness(strain_at_one_norm_force: f64) -> f64 {
    ((1.0 + C3) / C1).ln() / (1.0 + strain_at_one_norm_force - C2)
}

pub fn tendon_force_length(l: f64, kt: f64) -> f64 {
    C1 * (kt * (l - C2)).exp() - C3
}

pub fn tendon_length_at(f: f64, kt: f64) -> f64 {
    ((f + C3) / C1).ln() / kt + C2
}

/// OpenSim's `calcActivationDerivative`.
pub fn activation_derivative(a: f64, e: f64, tau_act: f64, tau_deact: f64, smoothing: f64) -> f64 {
    let z = 0.5 + 1.5 * a;
    let f = 0.5 * (smoothing * (e - a)).tanh();
    ((f + 0.5) / (tau_act * z) + (0.5 - f) * z / tau_deact) * (e - a)
}

/// DeGrooteFregly2016Muscle properties (OpenSim names).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DeGrooteParams {
    pub max_isometric_force: f64,
    pub optimal_fiber_length: f64,
    pub tendon_slack_length: f64,
    /// Pennation angle at the optimal fibre length (rad).
    #[serde(default)]
    pub pennation_angle_at_optimal: f64,
    pub max_contraction_velocity: f64,
    pub activation_time_constant: f64,
    pub deactivation_time_constant: f64,
    pub activation_dynamics_smoothing: f64,
    pub active_force_width_scale: f64,
    pub passive_fiber_strain_at_one_norm_force: f64,
    pub tendon_strain_at_one_norm_force: f64,
}

impl Default for DeGrooteParams {
    /// OpenSim 4.6's defaults (`Muscle` and `DeGrooteFregly2016Muscle::constructProperties`);
    /// the reference harness uses them unchanged.
    fn default() -> Self {
        Self {
            max_isometric_force: 1000.0,
            optimal_fiber_length: 0.1,
            tendon_slack_length: 0.2,
            pennation_angle_at_optimal: 0.0,
            max_contraction_velocity: 10.0,
            activation_time_constant: 0.015,
            deactivation_time_constant: 0.06,
            activation_dynamics_smoothing: 0.1,
            active_force_width_scale: 1.0,
            passive_fiber_strain_at_one_norm_force: 0.6,
            tendon_strain_at_one_norm_force: 0.049,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct DeGroote {
    pub p: DeGrooteParams,
    kt: f64,
    /// Fibre width `l_opt·sin φ_opt` (m).
    width: f64,
    /// `f_PE`'s offset and denominator (they depend on the properties only).
    pe_offset: f64,
    pe_denom: f64,
}

/// Everything at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeGrooteState {
    pub fiber_length: f64,
    pub pennation_angle: f64,
    pub norm_fiber_velocity: f64,
    pub tendon_force: f64,
    pub active_fiber_force: f64,
    pub passive_fiber_force: f64,
    pub norm_tendon_force_derivative: f64,
}

impl DeGroote {
    pub fn new(p: DeGrooteParams) -> Result<Self, ParamError> {
        crate::positive("max_isometric_force", p.max_isometric_force)?;
        crate::positive("optimal_fiber_length", p.optimal_fiber_length)?;
        crate::positive("tendon_slack_length", p.tendon_slack_length)?;
        crate::positive("max_contraction_velocity", p.max_contraction_velocity)?;
        crate::positive("activation_time_constant", p.activation_time_constant)?;
        crate::positive("deactivation_time_constant", p.deactivation_time_constant)?;
        crate::positive(
            "activation_dynamics_smoothing",
            p.activation_dynamics_smoothing,
        )?;
        crate::positive("active_force_width_scale", p.active_force_width_scale)?;
        crate::positive(
            "passive_fiber_strain_at_one_norm_force",
            p.passive_fiber_strain_at_one_norm_force,
        )?;
        crate::positive(
            "tendon_strain_at_one_norm_force",
            p.tendon_strain_at_one_norm_force,
        )?;
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&p.pennation_angle_at_optimal) {
            return Err(ParamError::new(
                "pennation_angle_at_optimal",
                p.pennation_angle_at_optimal,
                "must be in [0, π/2)",
            ));
        }
        let e0 = p.passive_fiber_strain_at_one_norm_force;
        let pe_offset = (KPE * (MIN_NORM_FIBER_LENGTH - 1.0) / e0).exp();
        Ok(Self {
            kt: tendon_stiffness(p.tendon_strain_at_one_norm_force),
            width: p.optimal_fiber_length * p.pennation_angle_at_optimal.sin(),
            pe_offset,
            pe_denom: KPE.exp() - pe_offset,
            p,
        })
    }

    pub fn tendon_stiffness(&self) -> f64 {
        self.kt
    }

    /// Fibre state for activation `a`, normalised tendon force `ft`, muscle-tendon length
    /// and speed. `None` where the balance is singular (`a·f_L = 0`).
    pub fn state(&self, a: f64, ft: f64, mtu_length: f64, mtu_speed: f64) -> Option<DeGrooteState> {
        let p = &self.p;
        let lt = p.tendon_slack_length * tendon_length_at(ft, self.kt);
        let (lm, cos_phi) = self.fiber_geometry(mtu_length - lt)?;
        let l = lm / p.optimal_fiber_length;
        let fl = active_force_length(l, p.active_force_width_scale);
        // passive_force_length with its constants cached
        let fpe = ((KPE * (l - 1.0) / p.passive_fiber_strain_at_one_norm_force).exp()
            - self.pe_offset)
            / self.pe_denom;
        let cap = a * fl;
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // also catches NaN
        if !(cap > 0.0) {
            return None;
        }
        let fv = (ft / cos_phi - fpe) / cap;
        let v = force_velocity_inverse(fv);
        let vm = v * p.max_contraction_velocity * p.optimal_fiber_length;
        // f_T' = c1·kT·exp(kT(l̃T − c2)) = kT·(F̃T + c3) on the curve
        let dft_dl = self.kt * (ft + C3);
        Some(DeGrooteState {
            fiber_length: lm,
            pennation_angle: if self.width == 0.0 {
                0.0
            } else {
                (self.width / lm).asin()
            },
            norm_fiber_velocity: v,
            tendon_force: ft * p.max_isometric_force,
            active_fiber_force: cap * fv * p.max_isometric_force, // = F̃T/cos φ − f_PE by the balance
            passive_fiber_force: fpe * p.max_isometric_force,
            norm_tendon_force_derivative: dft_dl * (mtu_speed - vm / cos_phi)
                / p.tendon_slack_length,
        })
    }

    /// Fibre length and cos φ from the fibre length along the tendon (OpenSim's
    /// `calcMuscleLengthInfo`); `None` when the fibre has no length along the tendon.
    fn fiber_geometry(&self, along_tendon: f64) -> Option<(f64, f64)> {
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // also catches NaN
        if !(along_tendon > 0.0) {
            return None;
        }
        if self.width == 0.0 {
            return Some((along_tendon, 1.0));
        }
        let lm = along_tendon.hypot(self.width);
        Some((lm, along_tendon / lm))
    }

    /// OpenSim's initial equilibrium: the tendon force balanced with the tendon length held
    /// momentarily constant, so that the fibre moves with the muscle-tendon unit along the
    /// tendon (`v_M = v_MT·cos φ`). Bisection on `F̃T ∈ (0, 5)`.
    pub fn equilibrium_tendon_force(&self, a: f64, mtu_length: f64, mtu_speed: f64) -> Option<f64> {
        let p = &self.p;
        let v_scale = p.max_contraction_velocity * p.optimal_fiber_length;
        // g(ft) = (a·f_L·f_V + f_PE)·cos φ − ft at the fibre length that ft implies; decreasing
        let g = |ft: f64| {
            let lt = p.tendon_slack_length * tendon_length_at(ft, self.kt);
            let Some((lm, cos_phi)) = self.fiber_geometry(mtu_length - lt) else {
                return -ft;
            };
            let l = lm / p.optimal_fiber_length;
            (a * active_force_length(l, p.active_force_width_scale)
                * force_velocity(mtu_speed * cos_phi / v_scale)
                + passive_force_length(l, p.passive_fiber_strain_at_one_norm_force))
                * cos_phi
                - ft
        };
        crate::model::bisect(1e-12, 5.0, g)
    }
}

impl OpenSimMuscle for DeGroote {
    fn tendon_force(&self, y: &[f64; 2], _l: f64) -> f64 {
        y[1] * self.p.max_isometric_force
    }
    fn class(&self) -> &'static str {
        "DeGrooteFregly2016Muscle"
    }
    fn second_state(&self) -> &'static str {
        "normalized_tendon_force"
    }
    fn initial_state(&self, a0: f64, l: f64, v: f64) -> Option<[f64; 2]> {
        Some([a0, self.equilibrium_tendon_force(a0, l, v)?])
    }
    fn derivative(&self, y: &[f64; 2], u: f64, l: f64, v: f64) -> [f64; 2] {
        let p = &self.p;
        [
            activation_derivative(
                y[0],
                u,
                p.activation_time_constant,
                p.deactivation_time_constant,
                p.activation_dynamics_smoothing,
            ),
            self.state(y[0], y[1], l, v)
                .map_or(f64::NAN, |s| s.norm_tendon_force_derivative),
        ]
    }
    fn outputs(&self, y: &[f64; 2], l: f64, v: f64) -> Option<MuscleOutputs> {
        let s = self.state(y[0], y[1], l, v)?;
        Some(MuscleOutputs {
            activation: y[0],
            fiber_length: s.fiber_length,
            fiber_velocity: s.norm_fiber_velocity
                * self.p.max_contraction_velocity
                * self.p.optimal_fiber_length,
            pennation_angle: s.pennation_angle,
            tendon_force: s.tendon_force,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverses_round_trip() {
        for v in [-0.9, -0.3, 0.0, 0.4, 0.9] {
            assert!((force_velocity_inverse(force_velocity(v)) - v).abs() < 1e-12);
        }
        let kt = tendon_stiffness(0.049);
        assert!((kt - 36.566519780164384).abs() < 1e-12);
        for l in [1.0, 1.02, 1.049] {
            assert!((tendon_length_at(tendon_force_length(l, kt), kt) - l).abs() < 1e-12);
        }
        assert!((tendon_force_length(1.049, kt) - 1.0).abs() < 1e-12);
    }
}
