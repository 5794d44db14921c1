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
//! pennation:   fixed width h = l_opt·sin φ_opt, sin φ = h/l_M (up to maximum_pennation_angle)
//! balance:     f_SE = (a·f_AL·f_V + f_PE)·cos φ  ⇒  a·f_AL·f_V = f_SE/cos φ − f_PE
//! inverse FV (Thelen eqs. 6-7, `calcdlceN`), F = a·f_AL·f_V, afl = a·f_AL:
//!   b = afl + F/Af                           (F ≤ afl, shortening)
//!     = (2 + 2/Af)(afl·Flen − F)/(Flen − 1)   (F > afl, lengthening)
//!   v̂ = (0.25 + 0.75a)(F − afl)/b           for 0 < F < fv_linear_extrap_threshold·afl·Flen
//!   else linear extrapolation of v̂(F) from the nearest end of that range
//! ```
//!
//! As in OpenSim (`calcFiberVelocityInfo`), the activation is clamped to
//! [minimum_activation, 1] before the inverse force-velocity, the fibre length is held at or
//! above the pennation model's minimum, and a fibre at that bound does not shorten further.
//! OpenSim's initialisation (`initMuscleState`), which shares the muscle-tendon velocity
//! between fibre and tendon by their stiffnesses, is reproduced step for step in
//! [`Thelen::opensim_initial_fiber_length`].

use super::common::{FixedWidthPennation, MuscleOutputs, OpenSimMuscle};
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
    #[serde(default = "default_maximum_pennation_angle")]
    pub maximum_pennation_angle: f64,
    pub FmaxTendonStrain: f64,
    pub FmaxMuscleStrain: f64,
    pub KshapeActive: f64,
    pub KshapePassive: f64,
    pub Af: f64,
    pub Flen: f64,
    pub fv_linear_extrap_threshold: f64,
}

impl Default for ThelenParams {
    /// OpenSim 4.6's defaults, as its Python package reports them for a new
    /// `Thelen2003Muscle()`: the `Muscle` geometry (1000 N, 0.1 m, 0.2 m, 10 l_opt/s), τ
    /// 0.015/0.050 s, and the curve properties recorded by the reference harness
    /// (`shared/reference/opensim_params.json`: FmaxTendonStrain 0.04, Flen 1.4; older OpenSim
    /// sources default to 0.033 and 1.8). The reference harness sets τ_deact = 0.060 s.
    fn default() -> Self {
        Self {
            max_isometric_force: 1000.0,
            optimal_fiber_length: 0.1,
            tendon_slack_length: 0.2,
            pennation_angle_at_optimal: 0.0,
            max_contraction_velocity: 10.0,
            activation_time_constant: 0.015,
            deactivation_time_constant: 0.05,
            minimum_activation: 0.01,
            maximum_pennation_angle: default_maximum_pennation_angle(),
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

/// OpenSim's default: acos(0.1).
fn default_maximum_pennation_angle() -> f64 {
    0.1f64.acos()
}

/// Activation rate (1/s): OpenSim's first-order activation dynamics
/// ([`super::common::first_order_activation_rate`]).
pub fn activation_derivative(a: f64, u: f64, p: &ThelenParams) -> f64 {
    super::common::first_order_activation_rate(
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

/// d f_SE/dε (`calcDfseDtlN`).
pub fn tendon_stiffness(strain: f64, p: &ThelenParams) -> f64 {
    const F_TOE: f64 = 0.33;
    let (e_toe, k_lin) = tendon_constants(p);
    if strain > e_toe {
        k_lin
    } else if strain > 0.0 {
        F_TOE / (3f64.exp() - 1.0) * (3.0 / e_toe) * (3.0 * strain / e_toe).exp()
    } else {
        0.0
    }
}

/// d f_AL/dl̃ (`calcDfalDlceN`).
pub fn active_force_length_slope(l: f64, p: &ThelenParams) -> f64 {
    -2.0 * (l - 1.0) / p.KshapeActive * active_force_length(l, p)
}

/// d f_PE/dl̃ (`calcDfpeDlceN`).
pub fn passive_force_length_slope(l: f64, p: &ThelenParams) -> f64 {
    if l > 1.0 {
        p.KshapePassive / p.FmaxMuscleStrain
            * (p.KshapePassive * (l - 1.0) / p.FmaxMuscleStrain).exp()
            / (p.KshapePassive.exp() - 1.0)
    } else {
        0.0
    }
}

/// `(v̂, dv̂/dF)` of the inverse force-velocity relation at `F = a·f_AL·f_V`
/// (`calcdlceN` and `calcDdlceDaFalFv`).
fn fiber_velocity_and_slope(a: f64, fal: f64, f: f64, p: &ThelenParams) -> (f64, f64) {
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
    let slope_at = |f0: f64| {
        let (b, db) = b_of(f0);
        g / b - g * (f0 - afl) / (b * b) * db
    };
    if f > 0.0 && f < asy_e * thr {
        let (b, _) = b_of(f);
        (g * (f - afl) / b, slope_at(f))
    } else {
        let f0 = if f <= 0.0 { 0.0 } else { thr * asy_e };
        let (b, _) = b_of(f0);
        let s0 = slope_at(f0);
        (g * (f0 - afl) / b + s0 * (f - f0), s0)
    }
}

/// The force-velocity multiplier at normalised fibre velocity `v` (`calcfvInv`: Newton's
/// method on [`fiber_velocity`] from f_V = 1 until the velocity residual is below
/// `tolerance`, then one more step, as OpenSim does). `None` if it does not converge.
pub fn force_velocity_at(
    a: f64,
    fal: f64,
    v: f64,
    tolerance: f64,
    p: &ThelenParams,
) -> Option<f64> {
    let mut f = a * fal;
    for _ in 0..100 {
        let (v1, dv) = fiber_velocity_and_slope(a, fal, f, p);
        let err = v1 - v;
        if dv.abs() > SIGNIFICANT_REAL {
            f -= err / dv;
        }
        if err.abs() < tolerance {
            return Some((f / (a * fal)).max(0.0));
        }
    }
    None
}

/// SimTK's `SignificantReal` (ε^(7/8)).
const SIGNIFICANT_REAL: f64 = 1.942_890_293_094_024e-14;

/// Normalised fibre velocity from `a`, `f_AL` and `F = a·f_AL·f_V` (Thelen eqs. 6-7 with
/// OpenSim's linear extrapolation).
pub fn fiber_velocity(a: f64, fal: f64, f: f64, p: &ThelenParams) -> f64 {
    fiber_velocity_and_slope(a, fal, f, p).0
}

/// The muscle, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Thelen {
    pub p: ThelenParams,
    pennation: FixedWidthPennation,
}

/// Everything about the muscle at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenState {
    /// Fibre length after the lower clamp (m).
    pub fiber_length: f64,
    pub pennation_angle: f64,
    pub tendon_length: f64,
    pub tendon_force: f64,
    pub active_force_length: f64,
    pub passive_force_length: f64,
    pub force_velocity: f64,
    /// Fibre velocity (m/s); 0 while the fibre is held at its lower bound.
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
        let pennation = FixedWidthPennation::new(
            p.optimal_fiber_length,
            p.pennation_angle_at_optimal,
            p.maximum_pennation_angle,
        )?;
        Ok(Self { pennation, p })
    }

    /// Shortest fibre (m): the pennation model's bound.
    pub fn minimum_fiber_length(&self) -> f64 {
        self.pennation.minimum_fiber_length()
    }

    /// The muscle at activation `a` and fibre length `lm` (m) under muscle-tendon length `l`;
    /// `None` where the balance is singular (zero force-length, 90° pennation).
    pub fn state(&self, a: f64, lm: f64, l: f64) -> Option<ThelenState> {
        let p = &self.p;
        if lm.is_nan() {
            return None;
        }
        let a = a.clamp(p.minimum_activation, 1.0);
        let lm = lm.max(self.minimum_fiber_length());
        let phi = self.pennation.angle(lm);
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
        let vn = fiber_velocity(a, fal, afalfv, p);
        let clamped = lm <= self.minimum_fiber_length() && vn <= 0.0;
        Some(ThelenState {
            fiber_length: lm,
            pennation_angle: phi,
            tendon_length: lt,
            tendon_force: fse * p.max_isometric_force,
            active_force_length: fal,
            passive_force_length: fpe,
            force_velocity: if clamped { 1.0 } else { afalfv / (a * fal) },
            fiber_velocity: if clamped {
                0.0
            } else {
                vn * p.max_contraction_velocity * p.optimal_fiber_length
            },
        })
    }

    /// Tendon force (N) at fibre length `lm` under muscle-tendon length `l`: the length-level
    /// part of [`Self::state`], without the velocity.
    pub fn tendon_force(&self, lm: f64, l: f64) -> f64 {
        let lm = lm.max(self.minimum_fiber_length());
        let lt = l - lm * self.pennation.angle(lm).cos();
        tendon_force_length(lt / self.p.tendon_slack_length - 1.0, &self.p)
            * self.p.max_isometric_force
    }

    /// The static equilibrium fibre length (zero fibre velocity: `f_SE = (a·f_AL + f_PE)·cos φ`)
    /// at activation `a` and muscle-tendon length `l`, by bisection. When the muscle-tendon
    /// unit is still, OpenSim's initialisation ([`Self::opensim_initial_fiber_length`]) solves
    /// the same equation.
    pub fn static_equilibrium(&self, a: f64, l: f64) -> Option<f64> {
        let p = &self.p;
        let g = |lm: f64| {
            let cos_phi = self.pennation.angle(lm).cos();
            let lt = l - lm * cos_phi;
            let ln = lm / p.optimal_fiber_length;
            tendon_force_length(lt / p.tendon_slack_length - 1.0, p)
                - (a * active_force_length(ln, p) + passive_force_length(ln, p)) * cos_phi
        };
        // g > 0 at a short fibre (tendon stretched), < 0 with a slack tendon
        let lo = self
            .minimum_fiber_length()
            .max(1e-6 * p.optimal_fiber_length)
            * (1.0 + 1e-9);
        let hi = (l - p.tendon_slack_length).max(lo) + p.optimal_fiber_length;
        crate::model::bisect(lo, hi, g)
    }

    /// OpenSim 4.6's initial fibre length (`Thelen2003Muscle::initMuscleState`, called by
    /// `computeInitialFiberEquilibrium` with a tolerance of 1e-8·F_max N and 20 iterations),
    /// reproduced step for step because its answer depends on its path: a damped Newton
    /// iteration on the force balance `(a·f_AL·f_V + f_PE)·F_max·cos φ = f_SE·F_max` in the
    /// fibre length, where `f_V` comes from sharing the muscle-tendon velocity `v` between
    /// the tendon and the fibre in proportion to their stiffnesses
    /// (`v_T = k_M/(k_M + k_T)·v`), re-estimated after each step and lagging it by one. For
    /// `v = 0` it converges to [`Self::static_equilibrium`]. `a` is the activation state
    /// (not clamped, as OpenSim passes it); `None` if the iteration does not converge.
    pub fn opensim_initial_fiber_length(&self, a: f64, l: f64, v: f64) -> Option<f64> {
        let p = &self.p;
        let (fiso, tsl, ofl) = (
            p.max_isometric_force,
            p.tendon_slack_length,
            p.optimal_fiber_length,
        );
        let vmax = p.max_contraction_velocity;
        let h = self.pennation.height();
        let tol = (1e-8 * fiso).max(SIGNIFICANT_REAL * 10.0);
        const MAX_ITER: usize = 20;
        let sqrt_eps = f64::EPSILON.sqrt();
        let lmin = self.minimum_fiber_length();

        // position level: a slightly stretched tendon to begin with
        let mut lce = ((l - 1.01 * tsl).powi(2) + h * h).sqrt();
        let position = |lce: f64| {
            let phi = self.pennation.angle(lce);
            let cos_phi = phi.cos();
            (phi, cos_phi, l - lce * cos_phi)
        };
        let multipliers = |lce: f64, tl: f64| {
            let (ln, tn) = (lce / ofl, tl / tsl);
            (
                tendon_force_length(tn - 1.0, p),
                active_force_length(ln, p),
                passive_force_length(ln, p),
            )
        };
        // (dFmAT/dlce, dFmAT/dlceAT, dFt/dtl, dFt/dlce) at (lce, fv)
        let partials = |lce: f64, phi: f64, cos_phi: f64, tl: f64, fm: f64, fv: f64| {
            let ln = lce / ofl;
            let dfm = (a * fv * active_force_length_slope(ln, p)
                + passive_force_length_slope(ln, p))
                * fiso
                / ofl;
            let (h2, l2) = (h * h, lce * lce);
            let dcos = h2 / (l2 * lce * (1.0 - h2 / l2).sqrt());
            let dfm_at = dfm * cos_phi + fm * dcos;
            let dft_dtl = tendon_stiffness(tl / tsl - 1.0, p) * fiso / tsl;
            let dphi = -h / (l2 * (1.0 - (h / lce).powi(2)).sqrt());
            let dtl_dlce = -cos_phi + lce * phi.sin() * dphi;
            (dfm_at, dfm_at * cos_phi, dft_dtl, dft_dtl * dtl_dlce)
        };
        let velocity = |dfm_at_at: f64, dft_dtl: f64, tl: f64, cos_phi: f64, fal: f64| {
            let dtl = if (dfm_at_at + dft_dtl).abs() > SIGNIFICANT_REAL && tl > tsl {
                dfm_at_at / (dfm_at_at + dft_dtl) * v
            } else {
                v
            };
            let vn = (v - dtl) * cos_phi / (vmax * ofl);
            force_velocity_at(a, fal, vn, tol, p)
        };
        let ferr = |fal: f64, fv: f64, fpe: f64, cos_phi: f64, fse: f64| {
            let fm = (a * fal * fv + fpe) * fiso;
            (fm * cos_phi - fse * fiso, fm)
        };

        let (mut phi, mut cos_phi, mut tl) = position(lce);
        let (mut fse, mut fal, mut fpe) = multipliers(lce, tl);
        let mut fv = 1.0;
        // OpenSim's first estimate of the partials runs before any force: Fm = 0
        let (_, dfm_at_at, dft_dtl, _) = partials(lce, phi, cos_phi, tl, 0.0, fv);
        fv = velocity(dfm_at_at, dft_dtl, tl, cos_phi, fal)?;
        let (mut err, mut fm) = ferr(fal, fv, fpe, cos_phi, fse);
        let (mut dfm_at, _, _, mut dft_dlce) = partials(lce, phi, cos_phi, tl, fm, fv);
        let (mut err_prev, mut lce_prev) = (err, lce);
        let mut iter = 0;
        while err.abs() > tol && iter < MAX_ITER {
            let derr = dfm_at - dft_dlce;
            let mut step = 1.0;
            while err.abs() >= err_prev.abs() {
                let delta = -step * err_prev / derr;
                if delta.abs() > SIGNIFICANT_REAL {
                    lce = lce_prev + delta;
                } else {
                    // stagnated: approach from the other side
                    lce = lce_prev - delta.signum() * sqrt_eps;
                    step = 0.0;
                }
                lce = lce.max(lmin);
                (phi, cos_phi, tl) = position(lce);
                (fse, fal, fpe) = multipliers(lce, tl);
                (err, fm) = ferr(fal, fv, fpe, cos_phi, fse);
                if step <= sqrt_eps {
                    break;
                }
                step *= 0.5;
            }
            err_prev = err;
            lce_prev = lce;
            let (dfm_at_at, dft_dtl);
            (dfm_at, dfm_at_at, dft_dtl, dft_dlce) = partials(lce, phi, cos_phi, tl, fm, fv);
            fv = velocity(dfm_at_at, dft_dtl, tl, cos_phi, fal)?;
            iter += 1;
        }
        if err.abs() < tol {
            Some(lce)
        } else if lce <= lmin {
            Some(lmin) // OpenSim warns: the fibre is at its lower bound
        } else {
            None
        }
    }
}

impl OpenSimMuscle for Thelen {
    fn tendon_force(&self, y: &[f64; 2], l: f64) -> f64 {
        Thelen::tendon_force(self, y[1], l)
    }
    fn class(&self) -> &'static str {
        "Thelen2003Muscle"
    }
    fn second_state(&self) -> &'static str {
        "fiber_length"
    }
    fn initial_state(&self, a0: f64, l: f64, v: f64) -> Option<[f64; 2]> {
        Some([a0, self.opensim_initial_fiber_length(a0, l, v)?])
    }
    fn derivative(&self, y: &[f64; 2], u: f64, l: f64, _v: f64) -> [f64; 2] {
        [
            activation_derivative(y[0], u, &self.p),
            self.state(y[0], y[1], l)
                .map_or(f64::NAN, |s| s.fiber_velocity),
        ]
    }
    fn outputs(&self, y: &[f64; 2], l: f64, _v: f64) -> Option<MuscleOutputs> {
        let s = self.state(y[0], y[1], l)?;
        Some(MuscleOutputs {
            activation: y[0],
            fiber_length: s.fiber_length,
            fiber_velocity: s.fiber_velocity,
            pennation_angle: s.pennation_angle,
            tendon_force: s.tendon_force,
        })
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
