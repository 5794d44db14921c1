//! OpenSim's curves as myolab elements: each curve of Thelen2003Muscle,
//! Millard2012EquilibriumMuscle and DeGrooteFregly2016Muscle behind the element trait of its
//! kind ([`ForceLength`], [`ForceVelocity`], [`InvertibleForceVelocity`], [`Elastic`]), so
//! that they can be compared with, fitted like, or composed into myolab's own models.
//!
//! Units are OpenSim's normalised ones: fibre length / optimal fibre length, fibre velocity /
//! (max_contraction_velocity · optimal fibre length), tendon length / tendon slack length,
//! forces / max isometric force. The equations are those of the model modules
//! (`thelen.rs`, `millard_curves.rs`, `degroote.rs`), which these types call; the inverses
//! (`length_at`, `velocity_at`) are closed forms where the curve has one, and the exchanged
//! Bézier curve for Millard's.

use super::{degroote, millard_curves as millard, thelen};
use crate::element::bezier::SegmentedBezier;
use crate::element::{Elastic, Eval, ForceLength, ForceVelocity, InvertibleForceVelocity};
use crate::ParamError;

/// Millard's `ActiveForceLengthCurve`.
#[derive(Debug, Clone, PartialEq)]
pub struct MillardActiveForceLength(SegmentedBezier);

impl MillardActiveForceLength {
    pub fn new(p: &millard::ActiveForceLengthParams) -> Result<Self, ParamError> {
        Ok(Self(millard::active_force_length_curve(p)?))
    }
    pub fn curve(&self) -> &SegmentedBezier {
        &self.0
    }
}

impl ForceLength for MillardActiveForceLength {
    fn force_length(&self, length: f64) -> Eval {
        self.0.eval(length)
    }
}

/// Millard's `ForceVelocityCurve`.
#[derive(Debug, Clone, PartialEq)]
pub struct MillardForceVelocity(SegmentedBezier);

impl MillardForceVelocity {
    pub fn new(p: &millard::ForceVelocityParams) -> Result<Self, ParamError> {
        Ok(Self(millard::force_velocity_curve(p)?))
    }
    pub fn curve(&self) -> &SegmentedBezier {
        &self.0
    }
}

impl ForceVelocity for MillardForceVelocity {
    fn force_velocity(&self, velocity: f64) -> Eval {
        self.0.eval(velocity)
    }
}

/// A monotone Bézier elastic curve with its exact inverse (the exchanged curve).
#[derive(Debug, Clone, PartialEq)]
pub struct BezierElastic {
    curve: SegmentedBezier,
    inverse: SegmentedBezier,
    /// Length at which the force starts to rise.
    slack: f64,
}

impl BezierElastic {
    fn new(curve: SegmentedBezier) -> Result<Self, ParamError> {
        Ok(Self {
            inverse: curve.inverse()?,
            slack: curve.domain().0,
            curve,
        })
    }
    pub fn curve(&self) -> &SegmentedBezier {
        &self.curve
    }
}

impl Elastic for BezierElastic {
    fn elastic_force(&self, length: f64) -> Eval {
        self.curve.eval(length)
    }
    fn length_at(&self, force: f64) -> f64 {
        if force <= 0.0 {
            self.slack
        } else {
            self.inverse.value(force)
        }
    }
}

/// Millard's `FiberForceLengthCurve` (input: normalised fibre length).
pub fn millard_fiber_force_length(
    p: &millard::FiberForceLengthParams,
) -> Result<BezierElastic, ParamError> {
    BezierElastic::new(millard::fiber_force_length_curve(p)?)
}

/// Millard's `TendonForceLengthCurve` (input: normalised tendon length).
pub fn millard_tendon_force_length(
    p: &millard::TendonForceLengthParams,
) -> Result<BezierElastic, ParamError> {
    BezierElastic::new(millard::tendon_force_length_curve(p)?)
}

/// Thelen's Gaussian active force-length curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenActiveForceLength(pub thelen::ThelenParams);

impl ForceLength for ThelenActiveForceLength {
    fn force_length(&self, l: f64) -> Eval {
        Eval::new(
            thelen::active_force_length(l, &self.0),
            thelen::active_force_length_slope(l, &self.0),
        )
    }
}

/// Thelen's exponential passive fibre curve (input: normalised fibre length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenFiberForceLength(pub thelen::ThelenParams);

impl Elastic for ThelenFiberForceLength {
    fn elastic_force(&self, l: f64) -> Eval {
        Eval::new(
            thelen::passive_force_length(l, &self.0),
            thelen::passive_force_length_slope(l, &self.0),
        )
    }
    /// `l = 1 + (ε0/K)·ln(1 + f·(e^K − 1))`.
    fn length_at(&self, f: f64) -> f64 {
        let (k, e0) = (self.0.KshapePassive, self.0.FmaxMuscleStrain);
        if f <= 0.0 {
            1.0
        } else {
            1.0 + e0 / k * (f * (k.exp() - 1.0)).ln_1p()
        }
    }
}

/// Thelen's exponential-toe + linear tendon (input: normalised tendon length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenTendonForceLength(pub thelen::ThelenParams);

impl Elastic for ThelenTendonForceLength {
    fn elastic_force(&self, l: f64) -> Eval {
        Eval::new(
            thelen::tendon_force_length(l - 1.0, &self.0),
            thelen::tendon_stiffness(l - 1.0, &self.0),
        )
    }
    /// Inverse of the toe (`ε = ε_toe/3·ln(1 + f(e³ − 1)/F_toe)`) or of the linear part.
    fn length_at(&self, f: f64) -> f64 {
        const F_TOE: f64 = 0.33;
        let e0 = self.0.FmaxTendonStrain;
        let e3 = 3f64.exp();
        let e_toe = 99.0 * e0 * e3 / (166.0 * e3 - 67.0);
        let k_lin = 0.67 / (e0 - e_toe);
        let strain = if f <= 0.0 {
            0.0
        } else if f <= F_TOE {
            e_toe / 3.0 * (f * (e3 - 1.0) / F_TOE).ln_1p()
        } else {
            e_toe + (f - F_TOE) / k_lin
        };
        1.0 + strain
    }
}

/// DeGroote's three-Gaussian active force-length curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeGrooteActiveForceLength {
    pub active_force_width_scale: f64,
}

impl ForceLength for DeGrooteActiveForceLength {
    fn force_length(&self, l: f64) -> Eval {
        use degroote::constants::B;
        let w = self.active_force_width_scale;
        let x = (l - 1.0) / w + 1.0;
        let (mut v, mut d) = (0.0, 0.0);
        for b in B {
            let s = b[2] + b[3] * x;
            let g = b[0] * (-0.5 * (x - b[1]).powi(2) / (s * s)).exp();
            v += g;
            // d/dx of −½(x − b2)²/s²: −(x − b2)/s² + (x − b2)²·b4/s³
            d += g * (-(x - b[1]) / (s * s) + (x - b[1]).powi(2) * b[3] / (s * s * s));
        }
        Eval::new(v, d / w)
    }
}

/// DeGroote's force-velocity curve, with its closed-form inverse.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeGrooteForceVelocity;

impl ForceVelocity for DeGrooteForceVelocity {
    fn force_velocity(&self, v: f64) -> Eval {
        use degroote::constants::{D1, D2, D3};
        let u = D2 * v + D3;
        Eval::new(degroote::force_velocity(v), D1 * D2 / (u * u + 1.0).sqrt())
    }
}

impl InvertibleForceVelocity for DeGrooteForceVelocity {
    /// Defined for every ratio (sinh has no singularity): beyond the curve's range the
    /// inverse keeps its closed form.
    fn velocity_at(&self, ratio: f64) -> Eval {
        use degroote::constants::{D1, D2, D4};
        Eval::new(
            degroote::force_velocity_inverse(ratio),
            ((ratio - D4) / D1).cosh() / (D1 * D2),
        )
    }
}

/// DeGroote's passive fibre curve (input: normalised fibre length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeGrooteFiberForceLength {
    pub passive_fiber_strain_at_one_norm_force: f64,
}

impl Elastic for DeGrooteFiberForceLength {
    fn elastic_force(&self, l: f64) -> Eval {
        use degroote::constants::{KPE, MIN_NORM_FIBER_LENGTH};
        let e0 = self.passive_fiber_strain_at_one_norm_force;
        let offset = (KPE * (MIN_NORM_FIBER_LENGTH - 1.0) / e0).exp();
        let denom = KPE.exp() - offset;
        Eval::new(
            degroote::passive_force_length(l, e0),
            KPE / e0 * (KPE * (l - 1.0) / e0).exp() / denom,
        )
    }
    /// `l = 1 + (e0/kPE)·ln(f·(e^kPE − offset) + offset)`; the curve crosses zero at
    /// `min_norm_fiber_length` (0.2).
    fn length_at(&self, f: f64) -> f64 {
        use degroote::constants::{KPE, MIN_NORM_FIBER_LENGTH};
        let e0 = self.passive_fiber_strain_at_one_norm_force;
        if f <= 0.0 {
            return MIN_NORM_FIBER_LENGTH;
        }
        let offset = (KPE * (MIN_NORM_FIBER_LENGTH - 1.0) / e0).exp();
        1.0 + e0 / KPE * (f * (KPE.exp() - offset) + offset).ln()
    }
}

/// DeGroote's exponential tendon (input: normalised tendon length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeGrooteTendonForceLength {
    /// The stiffness `kT` ([`degroote::tendon_stiffness`]).
    pub kt: f64,
}

impl Elastic for DeGrooteTendonForceLength {
    fn elastic_force(&self, l: f64) -> Eval {
        use degroote::constants::{C1, C2};
        Eval::new(
            degroote::tendon_force_length(l, self.kt),
            C1 * self.kt * (self.kt * (l - C2)).exp(),
        )
    }
    /// Zero force at `l̃T = 1` (`c1 = c3`, `c2 = 1`); the curve goes slightly negative
    /// below, as in OpenSim.
    fn length_at(&self, f: f64) -> f64 {
        degroote::tendon_length_at(f.max(0.0), self.kt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::testing::check_slope;
    use proptest::prelude::*;

    fn elastics() -> Vec<(&'static str, Box<dyn Elastic>, f64, f64)> {
        let t = thelen::ThelenParams::default();
        let m = millard::MillardParams::default();
        vec![
            (
                "millard fibre",
                Box::new(millard_fiber_force_length(&m.FiberForceLengthCurve).unwrap()),
                1.0,
                1.9,
            ),
            (
                "millard tendon",
                Box::new(millard_tendon_force_length(&m.TendonForceLengthCurve).unwrap()),
                1.0,
                1.08,
            ),
            (
                "thelen fibre",
                Box::new(ThelenFiberForceLength(t)),
                1.0,
                1.8,
            ),
            (
                "thelen tendon",
                Box::new(ThelenTendonForceLength(t)),
                1.0,
                1.06,
            ),
            (
                "degroote fibre",
                Box::new(DeGrooteFiberForceLength {
                    passive_fiber_strain_at_one_norm_force: 0.6,
                }),
                0.25,
                1.8,
            ),
            (
                "degroote tendon",
                Box::new(DeGrooteTendonForceLength {
                    kt: degroote::tendon_stiffness(0.049),
                }),
                1.0,
                1.06,
            ),
        ]
    }

    #[test]
    fn slopes_match_finite_differences() {
        let t = thelen::ThelenParams::default();
        let m = millard::MillardParams::default();
        let afl = MillardActiveForceLength::new(&m.ActiveForceLengthCurve).unwrap();
        let fv = MillardForceVelocity::new(&m.ForceVelocityCurve).unwrap();
        for k in 0..30 {
            let l = 0.5 + k as f64 * 0.04;
            check_slope(|x| afl.force_length(x), l, 1e-6, 1e-6);
            check_slope(
                |x| ThelenActiveForceLength(t).force_length(x),
                l,
                1e-6,
                1e-6,
            );
            check_slope(
                |x| {
                    DeGrooteActiveForceLength {
                        active_force_width_scale: 1.2,
                    }
                    .force_length(x)
                },
                l,
                1e-6,
                1e-6,
            );
            let v = -0.95 + k as f64 * 0.065;
            check_slope(|x| fv.force_velocity(x), v, 1e-6, 1e-6);
            check_slope(|x| DeGrooteForceVelocity.force_velocity(x), v, 1e-6, 1e-6);
        }
        for (name, e, lo, hi) in elastics() {
            for k in 1..20 {
                let l = lo + (hi - lo) * k as f64 / 20.0;
                check_slope(|x| e.elastic_force(x), l, 1e-7, 1e-5);
                let _ = name;
            }
        }
        for f in [0.1, 0.5, 1.0, 1.5] {
            check_slope(|x| DeGrooteForceVelocity.velocity_at(x), f, 1e-6, 1e-6);
        }
    }

    proptest! {
        #[test]
        fn length_at_inverts_every_elastic_curve(s in 0.01f64..0.99) {
            for (name, e, lo, hi) in elastics() {
                let l = lo + (hi - lo) * s;
                let f = e.elastic_force(l).value;
                prop_assume!(f > 1e-9);
                let back = e.length_at(f);
                prop_assert!((back - l).abs() < 1e-9, "{name}: {l} -> {f} -> {back}");
            }
        }

        #[test]
        fn force_velocity_curves_increase_and_invert(v in -0.99f64..0.99, dv in 1e-4f64..0.01) {
            let fv = MillardForceVelocity::new(&Default::default()).unwrap();
            prop_assert!(fv.force_velocity(v + dv).value > fv.force_velocity(v).value);
            let g = DeGrooteForceVelocity;
            prop_assert!(g.force_velocity(v + dv).value > g.force_velocity(v).value);
            let f = g.force_velocity(v).value;
            prop_assert!((g.velocity_at(f).value - v).abs() < 1e-12);
        }
    }
}
