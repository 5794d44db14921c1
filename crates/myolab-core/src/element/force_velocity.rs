//! Force-velocity relations (velocity lengthening-positive everywhere).

use super::{ActivationDependent, Eval, ForceVelocity, InvertibleForceVelocity};
use crate::{positive, ParamError};
use serde::{Deserialize, Serialize};

/// Fraction of the way from the isometric force to the eccentric asymptote at which the
/// lengthening branch of [`HillForceVelocity`] is continued by its tangent (see there).
pub const ECCENTRIC_LINEAR_FROM: f64 = 0.95;

/// Hill's hyperbola for shortening joined to a saturating hyperbola for lengthening.
///
/// `v` is the fibre velocity in optimal lengths per second (`l_opt/s`), lengthening
/// positive; `v_max > 0` is the maximum shortening speed in the same unit.
///
/// ```text
/// shortening, s = −v/v_max ∈ [0, 1]:   F_FV = (1 − s) / (1 + s/k)                 (Hill 1938)
///             s > 1:                    F_FV = 0
/// lengthening, u = v/v_max ≥ 0:         F_FV = F_ecc − (F_ecc − 1) / (1 + b·u)    (u ≤ u_lin)
///             u > u_lin:                tangent line at u_lin
/// b = r_ecc · (1 + 1/k) / (F_ecc − 1),   u_lin = (1/(1 − 0.95) − 1) / b
/// ```
///
/// `k` (Hill's a/F0) is the curvature; `F_ecc` the eccentric asymptote (1.8: Katz 1939);
/// `r_ecc` the ratio of the lengthening to the shortening slope at `v = 0`, so the curve is
/// continuous at `v = 0` with value 1 and has a kink of ratio `r_ecc` there (Katz 1939
/// measured lengthening slopes several times the shortening slope).
///
/// The inverse needed by the two-element model (`F_FV(v) = r`, solved for `v`) is closed
/// form on every branch. Its singularities are handled so that nothing is altered away from
/// them: `r = 0` gives `v = −v_max` exactly; the lengthening hyperbola approaches `F_ecc` only
/// asymptotically (the inverse would diverge), so beyond 95 % of the way to `F_ecc` the curve
/// is continued by its tangent — a region (`u > u_lin`, several `v_max` of lengthening) that no
/// experiment constrains — and the inverse is linear there and finite for every `r`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HillForceVelocity {
    v_max: f64,
    curvature: f64,
    f_ecc: f64,
    ecc_slope_ratio: f64,
    #[serde(skip)]
    b: f64,
    #[serde(skip)]
    u_lin: f64,
    #[serde(skip)]
    f_lin: f64,
    #[serde(skip)]
    slope_lin: f64,
}

impl HillForceVelocity {
    pub fn new(
        v_max: f64,
        curvature: f64,
        f_ecc: f64,
        ecc_slope_ratio: f64,
    ) -> Result<Self, ParamError> {
        positive("v_max_lopt_per_s", v_max)?;
        positive("fv_curvature", curvature)?;
        positive("fv_ecc_slope_ratio", ecc_slope_ratio)?;
        if !(f_ecc.is_finite() && f_ecc > 1.0) {
            return Err(ParamError::new("fv_f_ecc", f_ecc, "must be finite and > 1"));
        }
        let b = ecc_slope_ratio * (1.0 + 1.0 / curvature) / (f_ecc - 1.0);
        let eta = 1.0 - ECCENTRIC_LINEAR_FROM;
        let u_lin = (1.0 / eta - 1.0) / b;
        Ok(Self {
            v_max,
            curvature,
            f_ecc,
            ecc_slope_ratio,
            b,
            u_lin,
            f_lin: f_ecc - (f_ecc - 1.0) * eta,
            slope_lin: (f_ecc - 1.0) * b * eta * eta,
        })
    }

    /// Curvature `k` such that `F_FV(−v_max/2) = f_half` (Scott, Brown & Loeb 1996 report
    /// 0.126 for cat soleus): from `0.5/(1 + 0.5/k) = f_half`.
    pub fn curvature_from_half_speed_force(f_half: f64) -> Result<f64, ParamError> {
        if !(f_half > 0.0 && f_half < 0.5) {
            return Err(ParamError::new(
                "fv_at_half_vmax",
                f_half,
                "must lie in (0, 0.5) for a Hill hyperbola",
            ));
        }
        Ok(0.5 / (0.5 / f_half - 1.0))
    }

    pub fn v_max(&self) -> f64 {
        self.v_max
    }
    pub fn curvature(&self) -> f64 {
        self.curvature
    }
    pub fn f_ecc(&self) -> f64 {
        self.f_ecc
    }
    pub fn ecc_slope_ratio(&self) -> f64 {
        self.ecc_slope_ratio
    }
}

impl ForceVelocity for HillForceVelocity {
    fn force_velocity(&self, velocity: f64) -> Eval {
        let k = self.curvature;
        if velocity <= 0.0 {
            let s = -velocity / self.v_max;
            if s >= 1.0 {
                return Eval::ZERO;
            }
            let den = 1.0 + s / k;
            let f = (1.0 - s) / den;
            // d/ds = -(1 + 1/k)/den²; ds/dv = -1/v_max
            return Eval::new(f, (1.0 + 1.0 / k) / (den * den) / self.v_max);
        }
        let u = velocity / self.v_max;
        if u <= self.u_lin {
            let den = 1.0 + self.b * u;
            Eval::new(
                self.f_ecc - (self.f_ecc - 1.0) / den,
                (self.f_ecc - 1.0) * self.b / (den * den) / self.v_max,
            )
        } else {
            Eval::new(
                self.f_lin + self.slope_lin * (u - self.u_lin),
                self.slope_lin / self.v_max,
            )
        }
    }
}

impl InvertibleForceVelocity for HillForceVelocity {
    fn velocity_at(&self, ratio: f64) -> Eval {
        let r = ratio.max(0.0);
        let k = self.curvature;
        let (u, du) = if r <= 1.0 {
            let den = 1.0 + r / k;
            (-(1.0 - r) / den, (1.0 + 1.0 / k) / (den * den))
        } else if r <= self.f_lin {
            let gap = self.f_ecc - r;
            (
                ((self.f_ecc - 1.0) / gap - 1.0) / self.b,
                (self.f_ecc - 1.0) / (gap * gap * self.b),
            )
        } else {
            (
                self.u_lin + (r - self.f_lin) / self.slope_lin,
                1.0 / self.slope_lin,
            )
        };
        Eval::new(u * self.v_max, du * self.v_max)
    }
}

/// Activation-dependent force-velocity relation of Blümel et al. (2012), eqs. 11-13, with
/// the sign of the velocity changed to lengthening-positive (`v` in mm/s):
///
/// ```text
/// G(act)      = exp(−exp(−A·(act − B)))                      Gompertz activation factor
/// v_max,pos   = v_max,scale · exp(−act / 0.3)                 [mm/s]              (eq. 12)
/// shortening, x = −v / v_max,pos ≥ 0:
///     F_V = G · [ c_pos·(1 + c_pos) / (x + c_pos) − c_pos ]    (eq. 11), F_V = 0 for x > 1
/// lengthening, y = v / v_max,neg ≥ 0:
///     F_V = c_neg·(1 + c_neg) / (c_neg − y) − c_neg − (1 − G)  (eq. 13)
/// ```
///
/// Reading choices (the printed equations are ambiguous; each is tested):
/// - eq. 11 is printed without brackets; read literally, `F_V(0⁻) = G·(1 + c_pos) − c_pos`
///   differs from `F_V(0⁺) = G` unless `G = 1`. myolab applies `G` to the whole hyperbola,
///   which makes `F_V` continuous at `v = 0` with value `G` on both sides.
/// - eq. 13 is bounded for every `c_neg < 0`; only for `c_neg < −1` does `F_V` *rise* from
///   `G` at `v = 0` to the asymptote `−c_neg − 1 + G` (eccentric force above isometric, as in
///   muscle; for `−1 < c_neg < 0` it would fall). The constructor requires `c_neg < −1`.
/// - eq. 12 is printed as `v_max(act=1)·exp(−act/0.3)`, which does not equal `v_max(act=1)`
///   at `act = 1`; myolab implements the printed law and calls the prefactor
///   `v_max_scale_mm_s`, the value extrapolated to `act = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BluemelForceVelocity {
    gompertz_a: f64,
    gompertz_b: f64,
    c_pos: f64,
    c_neg: f64,
    v_max_scale: f64,
    v_max_neg: f64,
}

/// Activation constant of eq. 12 (dimensionless).
pub const BLUEMEL_VMAX_ACT_CONSTANT: f64 = 0.3;

impl BluemelForceVelocity {
    pub fn new(
        gompertz_a: f64,
        gompertz_b: f64,
        c_pos: f64,
        c_neg: f64,
        v_max_scale: f64,
        v_max_neg: f64,
    ) -> Result<Self, ParamError> {
        positive("gompertz_a", gompertz_a)?;
        // B is the activation at the Gompertz factor's inflection: below zero, a muscle
        // without activation would already carry a large part of its force
        crate::non_negative("gompertz_b", gompertz_b)?;
        positive("c_pos", c_pos)?;
        if !(c_neg.is_finite() && c_neg < -1.0) {
            return Err(ParamError::new(
                "c_neg",
                c_neg,
                "must be < -1 (only then does eccentric force rise above isometric in eq. 13)",
            ));
        }
        positive("v_max_scale_mm_per_s", v_max_scale)?;
        positive("v_max_neg_mm_per_s", v_max_neg)?;
        Ok(Self {
            gompertz_a,
            gompertz_b,
            c_pos,
            c_neg,
            v_max_scale,
            v_max_neg,
        })
    }
    pub fn gompertz_a(&self) -> f64 {
        self.gompertz_a
    }
    pub fn gompertz_b(&self) -> f64 {
        self.gompertz_b
    }
    pub fn c_pos(&self) -> f64 {
        self.c_pos
    }
    pub fn c_neg(&self) -> f64 {
        self.c_neg
    }
    pub fn v_max_scale(&self) -> f64 {
        self.v_max_scale
    }
    pub fn v_max_neg(&self) -> f64 {
        self.v_max_neg
    }
}

/// [`BluemelForceVelocity`] at one activation value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BluemelForceVelocityAt {
    /// Gompertz factor `G(act)`: the isometric value of `F_V`.
    pub g: f64,
    /// `v_max,pos(act)` in mm/s.
    pub v_max_pos: f64,
    pub c_pos: f64,
    pub c_neg: f64,
    pub v_max_neg: f64,
}

impl ActivationDependent for BluemelForceVelocity {
    type At = BluemelForceVelocityAt;
    fn at_activation(&self, activation: f64) -> BluemelForceVelocityAt {
        let act = activation.max(0.0);
        BluemelForceVelocityAt {
            g: (-(-self.gompertz_a * (act - self.gompertz_b)).exp()).exp(),
            v_max_pos: self.v_max_scale * (-act / BLUEMEL_VMAX_ACT_CONSTANT).exp(),
            c_pos: self.c_pos,
            c_neg: self.c_neg,
            v_max_neg: self.v_max_neg,
        }
    }
}

impl ForceVelocity for BluemelForceVelocityAt {
    fn force_velocity(&self, velocity: f64) -> Eval {
        if velocity <= 0.0 {
            let x = -velocity / self.v_max_pos;
            if x >= 1.0 {
                return Eval::ZERO;
            }
            let c = self.c_pos;
            let den = x + c;
            let f = self.g * (c * (1.0 + c) / den - c);
            // dF/dx = -G c(1+c)/den²; dx/dv = -1/v_max,pos
            Eval::new(f, self.g * c * (1.0 + c) / (den * den) / self.v_max_pos)
        } else {
            let y = velocity / self.v_max_neg;
            let c = self.c_neg;
            let den = c - y;
            let f = c * (1.0 + c) / den - c - (1.0 - self.g);
            Eval::new(f, c * (1.0 + c) / (den * den) / self.v_max_neg)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::testing::check_slope;
    use proptest::prelude::*;

    fn cat() -> HillForceVelocity {
        let k = HillForceVelocity::curvature_from_half_speed_force(0.126).unwrap();
        HillForceVelocity::new(4.65, k, 1.8, 2.0).unwrap()
    }

    fn insect(act: f64) -> BluemelForceVelocityAt {
        BluemelForceVelocity::new(15.0, 0.2, 0.25, -1.5, 40.0, 10.0)
            .unwrap()
            .at_activation(act)
    }

    #[test]
    fn hill_hits_published_points() {
        let fv = cat();
        assert!((fv.force_velocity(0.0).value - 1.0).abs() < 1e-15);
        assert!((fv.force_velocity(-4.65 / 2.0).value - 0.126).abs() < 1e-12);
        assert_eq!(fv.force_velocity(-4.65).value, 0.0);
        assert!(fv.force_velocity(1e3).value > 1.8 * 0.95);
    }

    #[test]
    fn hill_is_continuous_at_zero_with_the_stated_kink() {
        let fv = cat();
        let eps = 1e-9;
        let below = fv.force_velocity(-eps);
        let above = fv.force_velocity(eps);
        assert!((below.value - above.value).abs() < 1e-8);
        assert!((above.slope / below.slope - 2.0).abs() < 1e-6);
    }

    #[test]
    fn hill_slopes_match_finite_differences() {
        let fv = cat();
        for &v in &[-4.0, -2.0, -0.5, 0.3, 2.0, 50.0] {
            check_slope(|x| fv.force_velocity(x), v, 1e-6, 1e-6);
        }
    }

    #[test]
    fn hill_inverse_handles_its_ends() {
        let fv = cat();
        assert_eq!(fv.velocity_at(0.0).value, -4.65);
        assert_eq!(fv.velocity_at(-3.0).value, -4.65);
        assert!((fv.velocity_at(1.0).value).abs() < 1e-15);
        for r in [0.3, 1.2, 1.7, 1.9] {
            check_slope(|x| fv.velocity_at(x), r, 1e-7, 1e-6);
        }
        for r in [1.79, 1.8, 2.0, 1e6] {
            let v = fv.velocity_at(r).value;
            assert!(v.is_finite() && v > 0.0, "r = {r}: v = {v}");
        }
    }

    #[test]
    fn bluemel_is_continuous_at_zero_and_equals_gompertz() {
        for act in [0.0, 0.1, 0.3, 1.0] {
            let fv = insect(act);
            let l = fv.force_velocity(1e-10).value;
            let s = fv.force_velocity(-1e-10).value;
            assert!((l - s).abs() < 1e-9, "act {act}: {s} vs {l}");
            assert!((fv.force_velocity(0.0).value - fv.g).abs() < 1e-12);
        }
    }

    #[test]
    fn bluemel_zero_at_vmax_and_bounded_lengthening() {
        let fv = insect(0.5);
        assert!(fv.force_velocity(-fv.v_max_pos).value.abs() < 1e-12);
        let top = -fv.c_neg - 1.0 + fv.g;
        assert!(fv.force_velocity(1e9).value < top);
        assert!(fv.force_velocity(1e9).value > top - 1e-6);
    }

    #[test]
    fn bluemel_slopes_match_finite_differences() {
        let fv = insect(0.4);
        for &v in &[-3.0, -1.0, -0.1, 0.1, 1.0, 30.0] {
            check_slope(|x| fv.force_velocity(x), v, 1e-7, 1e-6);
        }
    }

    #[test]
    fn bluemel_rejects_unbounded_lengthening() {
        let e = BluemelForceVelocity::new(15.0, 0.2, 0.25, -0.5, 40.0, 10.0).unwrap_err();
        assert_eq!(e.field, "c_neg");
    }

    proptest! {
        #[test]
        fn hill_is_monotone_and_inverse_round_trips(a in -6.0f64..40.0, b in -6.0f64..40.0) {
            let fv = cat();
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(fv.force_velocity(lo).value <= fv.force_velocity(hi).value);
            if hi > -fv.v_max() {
                let r = fv.force_velocity(hi).value;
                let v = fv.velocity_at(r).value;
                prop_assert!((v - hi).abs() <= 1e-9 * (1.0 + hi.abs()), "{hi} -> {r} -> {v}");
            }
        }

        #[test]
        fn bluemel_is_monotone_and_non_negative(act in 0.0f64..1.5, a in -50.0f64..50.0, b in -50.0f64..50.0) {
            let fv = insect(act);
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            let (flo, fhi) = (fv.force_velocity(lo).value, fv.force_velocity(hi).value);
            prop_assert!(flo >= 0.0 && flo <= fhi + 1e-15);
        }
    }
}
