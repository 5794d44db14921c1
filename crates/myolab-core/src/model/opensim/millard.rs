//! OpenSim's `Millard2012EquilibriumMuscle` (Millard, Uchida, Seth & Delp 2013, J Biomech Eng
//! 135:021005; opensim-core 4.6 `Millard2012EquilibriumMuscle.cpp` and its curve classes),
//! elastic tendon, with OpenSim's property names. SI units (m, m/s, N), lengthening positive,
//! fibre velocity normalised by `max_contraction_velocity · optimal_fiber_length`.
//!
//! ```text
//! curves (segmented quintic Bézier, element::bezier; x = normalised length or velocity):
//!   f_AL   ActiveForceLengthCurve: 5 corners through (x0, y_low) (x01, y01) (x1s, y1s) (1, 1)
//!          (x23, ½) (x3, y_low), x0/x1/x3 = min/transition/max_norm_active_fiber_length,
//!          shoulder half-width 0.05, curviness 1
//!   f_V    ForceVelocityCurve: 4 corners through (−1, 0) (−0.9, ·) (0, 1) (0.9, ·) (1, f_ecc)
//!   f_V⁻¹  the same corners with x and y exchanged and end slopes ½ of the near-vmax slopes
//!   f_PE   FiberForceLengthCurve: 2 corners from (1 + ε0, 0) to (1 + ε1, 1); defaults
//!          k_low 0.2, k_iso 2/(ε1 − ε0), curviness 0.75
//!   f_SE   TendonForceLengthCurve: 2 corners from (1, 0) to the toe end (x_toe, F_toe) on the
//!          line of slope k_iso through (1 + ε_iso, 1); defaults k_iso 1.375/ε_iso,
//!          F_toe 2/3, curviness 0.5
//! activation:  da/dt = (u − a)/τ,  τ = τ_act(0.5 + 1.5a) if u > a, τ_deact/(0.5 + 1.5a) else
//!              (u clamped to [0, 1], a to [minimum_activation, 1])
//! pennation:   fixed width h = l_opt sin φ_opt,  sin φ = h/l_M,  l_T = L − l_M cos φ
//! damped balance (fiber_damping β ≥ 0.001):
//!   (a·f_AL·f_V(ṽ) + f_PE + β·ṽ)·cos φ = f_SE     solved for ṽ in the Bézier parameter of
//!   the f_V segment that holds it (the left side increases with ṽ at least as fast as
//!   β cos φ, so the root is unique)
//! undamped balance (β < 0.001, the classic Hill form): ṽ = f_V⁻¹((f_SE/cos φ − f_PE)/(a·f_AL))
//! clamp:       l_M ≥ l_min = max(min_norm_active_fiber_length·l_opt, h/sin φ_max); at the
//!              bound a shortening fibre stops (ṽ = 0)
//! ```
//!
//! Like OpenSim, the constructor adjusts the curves for the chosen balance: the damped model
//! sets `f_AL`'s minimum value and the slopes at ±vmax to 0, the undamped model raises the
//! minimum value to 0.1 and the slopes at ±vmax to half the near-vmax slopes (OpenSim logs
//! these changes; myolab lists them in [`Millard::adjustments`]). Rigid tendons
//! (`ignore_tendon_compliance`) are not implemented.

use super::common::{
    first_order_activation_rate, FixedWidthPennation, MuscleOutputs, OpenSimMuscle,
};
use super::elements::{
    millard_fiber_force_length, millard_tendon_force_length, BezierElastic,
    MillardActiveForceLength, MillardForceVelocity,
};
pub use super::millard_curves::*;
use crate::element::bezier::SegmentedBezier;
use crate::element::Eval;
use crate::element::{Elastic, ForceLength, ForceVelocity};
use crate::{positive, ParamError};

/// The muscle, checked, with its curves built.
#[derive(Debug, Clone, PartialEq)]
pub struct Millard {
    p: MillardParams,
    damped: bool,
    // the elements (model/opensim/elements.rs), composed
    afl: MillardActiveForceLength,
    fv: MillardForceVelocity,
    fv_inv: SegmentedBezier,
    fpe: BezierElastic,
    fse: BezierElastic,
    pennation: FixedWidthPennation,
    min_fiber_length: f64,
    adjustments: Vec<String>,
}

/// Everything about the muscle at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MillardState {
    /// Fibre length after the lower clamp (m).
    pub fiber_length: f64,
    pub pennation_angle: f64,
    pub tendon_length: f64,
    pub tendon_force: f64,
    pub active_force_length: f64,
    pub passive_force_length: f64,
    pub force_velocity: f64,
    /// Normalised fibre velocity.
    pub norm_fiber_velocity: f64,
    /// Fibre velocity (m/s); 0 while the fibre is held at its lower bound.
    pub fiber_velocity: f64,
    /// Whether the fibre is at its lower bound and held there.
    pub clamped: bool,
}

impl Millard {
    pub fn new(mut p: MillardParams) -> Result<Self, ParamError> {
        for (n, v) in [
            ("max_isometric_force", p.max_isometric_force),
            ("optimal_fiber_length", p.optimal_fiber_length),
            ("tendon_slack_length", p.tendon_slack_length),
            ("max_contraction_velocity", p.max_contraction_velocity),
            ("activation_time_constant", p.activation_time_constant),
            ("deactivation_time_constant", p.deactivation_time_constant),
        ] {
            positive(n, v)?;
        }
        if !(0.0..1.0).contains(&p.minimum_activation) {
            return Err(ParamError::new(
                "minimum_activation",
                p.minimum_activation,
                "must be in [0, 1)",
            ));
        }
        if p.fiber_damping < 0.0 || !p.fiber_damping.is_finite() {
            return Err(ParamError::new(
                "fiber_damping",
                p.fiber_damping,
                "must be >= 0",
            ));
        }
        let mut adjustments = Vec::new();
        let mut adjust = |what: &str, from: f64, to: f64, target: &mut f64| {
            adjustments.push(format!("{what} was {from} and is now {to}"));
            *target = to;
        };
        let damped = p.fiber_damping >= MIN_NONZERO_DAMPING;
        let fvp = &mut p.ForceVelocityCurve;
        if damped {
            let afl = &mut p.ActiveForceLengthCurve;
            if afl.minimum_value > 0.0 {
                adjust(
                    "ActiveForceLengthCurve minimum_value",
                    afl.minimum_value,
                    0.0,
                    &mut afl.minimum_value,
                );
            }
            if fvp.concentric_slope_at_vmax > 0.0 {
                adjust(
                    "ForceVelocityCurve concentric_slope_at_vmax",
                    fvp.concentric_slope_at_vmax,
                    0.0,
                    &mut fvp.concentric_slope_at_vmax,
                );
            }
            if fvp.eccentric_slope_at_vmax > 0.0 {
                adjust(
                    "ForceVelocityCurve eccentric_slope_at_vmax",
                    fvp.eccentric_slope_at_vmax,
                    0.0,
                    &mut fvp.eccentric_slope_at_vmax,
                );
            }
        } else {
            if p.fiber_damping != 0.0 {
                adjust("fiber_damping", p.fiber_damping, 0.0, &mut p.fiber_damping);
            }
            if p.minimum_activation < 0.01 {
                return Err(ParamError::new(
                    "minimum_activation",
                    p.minimum_activation,
                    "must be >= 0.01 for the undamped (classic Hill) model with an elastic tendon",
                ));
            }
            let afl = &mut p.ActiveForceLengthCurve;
            if afl.minimum_value < 0.1 {
                adjust(
                    "ActiveForceLengthCurve minimum_value",
                    afl.minimum_value,
                    0.1,
                    &mut afl.minimum_value,
                );
            }
            let half_c = 0.5 * fvp.concentric_slope_near_vmax;
            if fvp.concentric_slope_at_vmax < half_c {
                adjust(
                    "ForceVelocityCurve concentric_slope_at_vmax",
                    fvp.concentric_slope_at_vmax,
                    half_c,
                    &mut fvp.concentric_slope_at_vmax,
                );
            }
            let half_e = 0.5 * fvp.eccentric_slope_near_vmax;
            if fvp.eccentric_slope_at_vmax < half_e {
                adjust(
                    "ForceVelocityCurve eccentric_slope_at_vmax",
                    fvp.eccentric_slope_at_vmax,
                    half_e,
                    &mut fvp.eccentric_slope_at_vmax,
                );
            }
        }
        let pennation = FixedWidthPennation::new(
            p.optimal_fiber_length,
            p.pennation_angle_at_optimal,
            p.maximum_pennation_angle,
        )?;
        let min_fiber_length = (p.ActiveForceLengthCurve.min_norm_active_fiber_length
            * p.optimal_fiber_length)
            .max(pennation.minimum_fiber_length())
            .max(SIGNIFICANT_REAL);
        Ok(Self {
            afl: MillardActiveForceLength::new(&p.ActiveForceLengthCurve)?,
            fv: MillardForceVelocity::new(&p.ForceVelocityCurve)?,
            fv_inv: force_velocity_inverse_curve(&p.ForceVelocityCurve)?,
            fpe: millard_fiber_force_length(&p.FiberForceLengthCurve)?,
            fse: millard_tendon_force_length(&p.TendonForceLengthCurve)?,
            damped,
            pennation,
            min_fiber_length,
            adjustments,
            p,
        })
    }

    /// The properties in use (after the adjustments).
    pub fn params(&self) -> &MillardParams {
        &self.p
    }

    /// What the constructor changed, as OpenSim's log would say it.
    pub fn adjustments(&self) -> &[String] {
        &self.adjustments
    }

    /// Whether the damped balance is used.
    pub fn is_damped(&self) -> bool {
        self.damped
    }

    /// Lower bound of the fibre length (m).
    pub fn minimum_fiber_length(&self) -> f64 {
        self.min_fiber_length
    }

    pub fn active_force_length(&self, norm_fiber_length: f64) -> Eval {
        self.afl.force_length(norm_fiber_length)
    }
    pub fn passive_force_length(&self, norm_fiber_length: f64) -> Eval {
        self.fpe.elastic_force(norm_fiber_length)
    }
    pub fn force_velocity(&self, norm_fiber_velocity: f64) -> Eval {
        self.fv.force_velocity(norm_fiber_velocity)
    }
    pub fn force_velocity_inverse(&self, force_velocity: f64) -> Eval {
        self.fv_inv.eval(force_velocity)
    }
    /// At normalised tendon length (tendon length / slack length).
    pub fn tendon_force_length(&self, norm_tendon_length: f64) -> Eval {
        self.fse.elastic_force(norm_tendon_length)
    }

    /// Activation rate (1/s).
    pub fn activation_derivative(&self, a: f64, u: f64) -> f64 {
        first_order_activation_rate(
            a,
            u,
            self.p.activation_time_constant,
            self.p.deactivation_time_constant,
            self.p.minimum_activation,
        )
    }

    /// The muscle at activation state `a` and fibre length state `lm` (m) under
    /// muscle-tendon length `l`. `None` where OpenSim raises: the undamped balance at zero
    /// activation or force-length, or 90° pennation.
    pub fn state(&self, a: f64, lm: f64, l: f64) -> Option<MillardState> {
        let b = self.balance(a, lm, l)?;
        let p = &self.p;
        Some(MillardState {
            fiber_length: b.lm,
            pennation_angle: b.phi,
            tendon_length: b.lt,
            tendon_force: b.fse * p.max_isometric_force,
            active_force_length: b.fal,
            passive_force_length: b.fpe,
            force_velocity: if b.clamped {
                1.0
            } else {
                self.fv.curve().value(b.v)
            },
            norm_fiber_velocity: b.v,
            fiber_velocity: b.v * p.max_contraction_velocity * p.optimal_fiber_length,
            clamped: b.clamped,
        })
    }

    /// Fibre velocity (m/s) alone: [`Self::state`] without the outputs the dynamics do not
    /// need (the integrators' path).
    pub fn fiber_velocity(&self, a: f64, lm: f64, l: f64) -> Option<f64> {
        let b = self.balance(a, lm, l)?;
        Some(b.v * self.p.max_contraction_velocity * self.p.optimal_fiber_length)
    }

    /// Lengths, multipliers and the normalised fibre velocity from the force balance.
    fn balance(&self, a: f64, lm: f64, l: f64) -> Option<Balance> {
        let p = &self.p;
        let a = a.clamp(p.minimum_activation, 1.0);
        let lm = lm.max(self.min_fiber_length);
        let phi = self.pennation.angle(lm);
        let cos_phi = phi.cos();
        if cos_phi <= SIGNIFICANT_REAL {
            return None;
        }
        let lt = l - lm * cos_phi;
        let ln = lm / p.optimal_fiber_length;
        let fal = self.afl.curve().value(ln);
        let fpe = self.fpe.curve().value(ln);
        let fse = self.fse.curve().value(lt / p.tendon_slack_length);
        let v = if self.damped {
            self.damped_velocity(a, fal, fpe, fse, cos_phi)?
        } else {
            if a <= SIGNIFICANT_REAL || fal <= SIGNIFICANT_REAL {
                return None;
            }
            self.fv_inv.value((fse / cos_phi - fpe) / (a * fal))
        };
        // lm is clamped already: at the bound, a shortening fibre is held
        let clamped = lm <= self.min_fiber_length && v <= 0.0;
        Some(Balance {
            lm,
            phi,
            lt,
            fal,
            fpe,
            fse,
            v: if clamped { 0.0 } else { v },
            clamped,
        })
    }

    /// Tendon force (N) at fibre length `lm` under muscle-tendon length `l`: the length-level
    /// part of [`Self::state`], without the velocity solve.
    pub fn tendon_force(&self, lm: f64, l: f64) -> f64 {
        let lm = lm.max(self.min_fiber_length);
        let lt = l - lm * self.pennation.angle(lm).cos();
        self.fse.curve().value(lt / self.p.tendon_slack_length) * self.p.max_isometric_force
    }

    /// Root of `g(ṽ) = (a·f_AL·f_V(ṽ) + f_PE + β·ṽ)·cos φ − f_SE`. `g' ≥ β cos φ > 0`, so the
    /// root is unique; it is found in the Bézier parameter of the force-velocity segment that
    /// holds it ([`SegmentedBezier::solve_affine`]), to rounding. (OpenSim runs Newton's method
    /// in ṽ from the undamped solution and stops at a residual of 1e-10·F_max.)
    fn damped_velocity(&self, a: f64, fal: f64, fpe: f64, fse: f64, cos_phi: f64) -> Option<f64> {
        let beta = self.p.fiber_damping * cos_phi;
        let v = self
            .fv
            .curve()
            .solve_affine(a * fal * cos_phi, beta, fse - fpe * cos_phi);
        v.is_finite().then_some(v)
    }

    /// Static equilibrium (OpenSim's initialisation, `computeFiberEquilibrium` with zero
    /// velocity): the fibre length at which `f_SE = (a·f_AL + f_PE)·cos φ` under muscle-tendon
    /// length `l`. Bisection from a short fibre (tendon stretched) to a slack tendon.
    pub fn static_equilibrium(&self, a: f64, l: f64) -> Option<f64> {
        let p = &self.p;
        let a = a.clamp(p.minimum_activation, 1.0);
        let g = |lm: f64| {
            let cos_phi = self.pennation.angle(lm).cos();
            let ln = lm / p.optimal_fiber_length;
            self.fse
                .curve()
                .value((l - lm * cos_phi) / p.tendon_slack_length)
                - (a * self.afl.curve().value(ln) + self.fpe.curve().value(ln)) * cos_phi
        };
        let lo = self.min_fiber_length;
        if g(lo) <= 0.0 {
            return Some(lo); // OpenSim: "at its minimum fiber length"
        }
        let hi = (l - p.tendon_slack_length).max(lo) + p.optimal_fiber_length;
        crate::model::bisect(lo, hi, g)
    }
}

/// What the force balance gives at one state.
struct Balance {
    lm: f64,
    phi: f64,
    lt: f64,
    fal: f64,
    fpe: f64,
    fse: f64,
    /// Normalised fibre velocity.
    v: f64,
    clamped: bool,
}

/// SimTK's `SignificantReal` (ε^(7/8)).
const SIGNIFICANT_REAL: f64 = 1.942_890_293_094_024e-14;

impl OpenSimMuscle for Millard {
    fn tendon_force(&self, y: &[f64; 2], l: f64) -> f64 {
        Millard::tendon_force(self, y[1], l)
    }
    fn class(&self) -> &'static str {
        "Millard2012EquilibriumMuscle"
    }
    fn second_state(&self) -> &'static str {
        "fiber_length"
    }
    /// OpenSim's `computeFiberEquilibrium` without velocity: the static equilibrium.
    fn initial_state(&self, a0: f64, l: f64, _v: f64) -> Option<[f64; 2]> {
        Some([a0, self.static_equilibrium(a0, l)?])
    }
    fn derivative(&self, y: &[f64; 2], u: f64, l: f64, _v: f64) -> [f64; 2] {
        [
            self.activation_derivative(y[0], u),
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
    use crate::element::testing::check_slope;

    #[test]
    fn curves_pass_their_defining_points() {
        let m = Millard::new(MillardParams::default()).unwrap();
        assert!((m.active_force_length(1.0).value - 1.0).abs() < 1e-12);
        assert!(m.active_force_length(0.3).value.abs() < 1e-15);
        assert!((m.force_velocity(0.0).value - 1.0).abs() < 1e-12);
        assert!((m.force_velocity(0.0).slope - 5.0).abs() < 1e-6);
        assert!((m.force_velocity(1.5).value - 1.4).abs() < 1e-12);
        assert!((m.passive_force_length(1.7).value - 1.0).abs() < 1e-12);
        assert!((m.tendon_force_length(1.049).value - 1.0).abs() < 1e-12);
        assert_eq!(m.tendon_force_length(0.99).value, 0.0);
        for x in [0.5, 0.8, 0.97, 1.1, 1.5] {
            check_slope(|x| m.active_force_length(x), x, 1e-6, 1e-6);
            check_slope(|x| m.passive_force_length(x), x, 1e-6, 1e-6);
        }
        for v in [-0.95, -0.5, 0.0, 0.5, 0.95] {
            check_slope(|v| m.force_velocity(v), v, 1e-6, 1e-6);
            // the inverse curve has other end slopes, which move its near-vmax points, so it
            // inverts the forward curve only approximately (OpenSim uses it for a first guess)
            let f = m.force_velocity(v).value;
            assert!((m.force_velocity_inverse(f).value - v).abs() < 0.05, "{v}");
        }
    }

    #[test]
    fn fast_curve_evaluation_equals_a_bisection_on_every_curve() {
        // the one-Newton-step shortcut of SegmentedBezier::locate, checked on the curves it
        // serves, at default and at extreme curviness
        for curviness in [None, Some(0.0), Some(1.0)] {
            let mut p = MillardParams::default();
            if let Some(c) = curviness {
                p.ForceVelocityCurve.concentric_curviness = c;
                p.ForceVelocityCurve.eccentric_curviness = c;
                p.FiberForceLengthCurve.stiffness_at_low_force = Some(0.2);
                p.FiberForceLengthCurve.stiffness_at_one_norm_force = Some(2.0 / 0.7);
                p.FiberForceLengthCurve.curviness = Some(c);
                p.TendonForceLengthCurve.stiffness_at_one_norm_force = Some(1.375 / 0.049);
                p.TendonForceLengthCurve.norm_force_at_toe_end = Some(2.0 / 3.0);
                p.TendonForceLengthCurve.curviness = Some(c);
            }
            let curves = [
                active_force_length_curve(&p.ActiveForceLengthCurve).unwrap(),
                force_velocity_curve(&p.ForceVelocityCurve).unwrap(),
                force_velocity_inverse_curve(&p.ForceVelocityCurve).unwrap(),
                fiber_force_length_curve(&p.FiberForceLengthCurve).unwrap(),
                tendon_force_length_curve(&p.TendonForceLengthCurve).unwrap(),
            ];
            for c in &curves {
                let (x0, x1) = c.domain();
                for k in 0..=4000 {
                    let x = x0 + (x1 - x0) * k as f64 / 4000.0;
                    let (fast, slow) = (c.value(x), c.value_by_bisection(x));
                    // both sides solve x(u) = x to 100 ε in x (OpenSim's tolerance), which
                    // moves y by up to the slope times that
                    let slope = c.eval(x).slope.abs();
                    let tol = 1e-13 * slow.abs().max(1.0) + slope * 200.0 * f64::EPSILON;
                    assert!(
                        (fast - slow).abs() <= tol,
                        "{x}: {fast} vs {slow} (slope {slope})"
                    );
                }
            }
        }
    }

    #[test]
    fn damped_velocity_satisfies_the_balance_and_undamped_adjusts_its_curves() {
        let m = Millard::new(MillardParams::default()).unwrap();
        assert!(m.is_damped() && m.adjustments()[0].contains("minimum_value"));
        for (a, lm) in [(0.5, 0.095), (0.01, 0.105), (1.0, 0.09), (0.3, 0.08)] {
            let s = m.state(a, lm, 0.3).unwrap();
            let lhs = a * s.active_force_length * s.force_velocity
                + s.passive_force_length
                + 0.1 * s.norm_fiber_velocity;
            assert!((lhs * 1000.0 - s.tendon_force).abs() < 1e-9, "{a} {lm}");
        }
        let u = Millard::new(MillardParams {
            fiber_damping: 0.0,
            ..MillardParams::default()
        })
        .unwrap();
        assert!(!u.is_damped() && u.params().ForceVelocityCurve.concentric_slope_at_vmax == 0.125);
        let s = u.state(0.5, 0.095, 0.3).unwrap();
        let f = 0.5 * s.active_force_length * s.force_velocity + s.passive_force_length;
        assert!((f * 1000.0 - s.tendon_force).abs() < 1e-8);
    }

    #[test]
    fn a_shortening_fibre_stops_at_its_lower_bound() {
        // undamped, so that the short fibre still pulls (minimum_value 0.1)
        let m = Millard::new(MillardParams {
            fiber_damping: 0.0,
            ..MillardParams::default()
        })
        .unwrap();
        let lmin = m.minimum_fiber_length();
        assert!((lmin - 0.04441).abs() < 1e-15);
        // a slack tendon (L = 0.2 m) lets the active fibre shorten at its lower bound: held
        let free = m.state(1.0, 1.2 * lmin, 0.2).unwrap();
        assert!(!free.clamped && free.fiber_velocity < 0.0);
        let s = m.state(1.0, lmin, 0.2).unwrap();
        assert!(s.force_velocity == 1.0);
        assert!(s.clamped && s.fiber_velocity == 0.0 && s.fiber_length == lmin);
    }
}
