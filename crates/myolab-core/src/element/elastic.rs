//! Elastic elements: series elasticity (tendon, SE) and parallel passive elasticity (PE).

use super::{Elastic, Eval};
use crate::{positive, ParamError};
use serde::{Deserialize, Serialize};

/// Normalised force at which the exponential toe of [`PiecewiseExponentialSpring`] joins its
/// linear part (0.33, as in Thelen 2003).
pub const TOE_FORCE: f64 = 0.33;

/// Piecewise-exponential series-elastic spring (exponential toe, then linear), the form used
/// for cat soleus by Sandercock & Heckman (1997, J Neurophysiol 77:1538) and, with these
/// names, by Thelen (2003, J Biomech Eng 125:70):
///
/// ```text
/// ε = (L_T − L_slack)/L_slack                                    (strain, dimensionless)
/// F_SE(ε) = 0                                                     ε ≤ 0
///         = F_toe · (exp(k_toe·ε/ε_toe) − 1)/(exp(k_toe) − 1)     0 < ε ≤ ε_toe
///         = k_lin·(ε − ε_toe) + F_toe                             ε > ε_toe      [F/F_max]
/// ```
///
/// with `F_toe = 0.33` and `ε_toe`, `k_lin` chosen so that the curve is continuously
/// differentiable and passes through `F_SE(ε_0) = 1`, `ε_0` being the strain at maximum
/// isometric force: `S = F_toe·k_toe·e^k_toe/(e^k_toe − 1)`, `ε_toe = S·ε_0/(1 − F_toe + S)`,
/// `k_lin = S/ε_toe` (for `k_toe = 3` these are Thelen's 0.609·ε_0 and 1.712/ε_0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PiecewiseExponentialSpring {
    strain_at_fmax: f64,
    k_toe: f64,
    #[serde(skip)]
    strain_toe: f64,
    #[serde(skip)]
    k_lin: f64,
    /// `F_toe / (exp(k_toe) − 1)`
    #[serde(skip)]
    toe_scale: f64,
}

impl PiecewiseExponentialSpring {
    pub fn new(strain_at_fmax: f64, k_toe: f64) -> Result<Self, ParamError> {
        positive("tendon_strain_at_fmax", strain_at_fmax)?;
        positive("tendon_k_toe", k_toe)?;
        let e = k_toe.exp();
        let s = TOE_FORCE * k_toe * e / (e - 1.0);
        let strain_toe = s * strain_at_fmax / (1.0 - TOE_FORCE + s);
        Ok(Self {
            strain_at_fmax,
            k_toe,
            strain_toe,
            k_lin: s / strain_toe,
            toe_scale: TOE_FORCE / k_toe.exp_m1(),
        })
    }
    pub fn strain_at_fmax(&self) -> f64 {
        self.strain_at_fmax
    }
    pub fn k_toe(&self) -> f64 {
        self.k_toe
    }
    pub fn strain_toe(&self) -> f64 {
        self.strain_toe
    }
}

impl Elastic for PiecewiseExponentialSpring {
    /// `length` is the strain ε; the force is in units of F_max.
    fn elastic_force(&self, strain: f64) -> Eval {
        if strain <= 0.0 {
            Eval::ZERO
        } else if strain <= self.strain_toe {
            let c = self.toe_scale;
            let e = (self.k_toe * strain / self.strain_toe).exp();
            Eval::new(c * (e - 1.0), c * e * self.k_toe / self.strain_toe)
        } else {
            Eval::new(
                self.k_lin * (strain - self.strain_toe) + TOE_FORCE,
                self.k_lin,
            )
        }
    }

    fn length_at(&self, force: f64) -> f64 {
        if force <= 0.0 {
            0.0
        } else if force <= TOE_FORCE {
            self.strain_toe / self.k_toe * (force * self.k_toe.exp_m1() / TOE_FORCE).ln_1p()
        } else {
            self.strain_toe + (force - TOE_FORCE) / self.k_lin
        }
    }
}

/// Quadratic series-elastic spring of Blümel et al. (2012), eq. 6:
/// `F_SE = k3 · L_SE²` for `L_SE > 0`, and 0 for a slack element (`L_SE ≤ 0`).
/// `L_SE` in mm, `k3` in F_max/mm² (the model works in forces normalised to F_max).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuadraticSpring {
    k3: f64,
}

impl QuadraticSpring {
    pub fn new(k3: f64) -> Result<Self, ParamError> {
        Ok(Self {
            k3: positive("k3_per_mm2", k3)?,
        })
    }
    pub fn k3(&self) -> f64 {
        self.k3
    }
}

impl Elastic for QuadraticSpring {
    fn elastic_force(&self, length: f64) -> Eval {
        if length <= 0.0 {
            Eval::ZERO
        } else {
            Eval::new(self.k3 * length * length, 2.0 * self.k3 * length)
        }
    }
    fn length_at(&self, force: f64) -> f64 {
        (force.max(0.0) / self.k3).sqrt()
    }
}

/// Exponential parallel-elastic element of Blümel et al. (2012), eq. 7:
/// `F_P = k1 · exp(k2 · L_CE)`, `L_CE` in mm, `k2` in 1/mm, `k1` in the force unit the
/// caller chose (Table 1 gives μN; the four-element model normalises by F_max).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExponentialSpring {
    k1: f64,
    k2: f64,
}

impl ExponentialSpring {
    pub fn new(k1: f64, k2: f64) -> Result<Self, ParamError> {
        Ok(Self {
            k1: crate::non_negative("k1", k1)?,
            k2: positive("k2_per_mm", k2)?,
        })
    }
    pub fn k1(&self) -> f64 {
        self.k1
    }
    pub fn k2(&self) -> f64 {
        self.k2
    }
}

impl Elastic for ExponentialSpring {
    fn elastic_force(&self, length: f64) -> Eval {
        let f = self.k1 * (self.k2 * length).exp();
        Eval::new(f, self.k2 * f)
    }
    fn length_at(&self, force: f64) -> f64 {
        if self.k1 == 0.0 || force <= 0.0 {
            f64::NEG_INFINITY
        } else {
            (force / self.k1).ln() / self.k2
        }
    }
}

/// Parallel-elastic element with a slack length: an exponential that starts at zero force
/// at the slack length and is zero below it,
///
/// ```text
/// x    = l − l_slack                      (strain past slack, in the caller's length unit)
/// F_PE = k · (exp(s·x) − 1)               x > 0
///      = 0                                x ≤ 0
/// ```
///
/// `k` (force unit of the caller; F_max in the two-element model) sets the level and `s`
/// (per length unit) the shape. `k = 0` switches the element off, which is the form of the
/// two-element model in Perreault et al., who model no parallel element. The curve is
/// continuous at slack with a slope step from 0 to `k·s`: a kink the Newton solves handle,
/// because they are bracketed. The inverse is closed form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlackExponentialSpring {
    k: f64,
    s: f64,
}

impl SlackExponentialSpring {
    pub fn new(k: f64, s: f64) -> Result<Self, ParamError> {
        Ok(Self {
            k: crate::non_negative("pe_scale", k)?,
            s: positive("pe_shape", s)?,
        })
    }
    /// Whether the element carries force at all (`k > 0`).
    pub fn is_active(&self) -> bool {
        self.k > 0.0
    }
}

impl Elastic for SlackExponentialSpring {
    /// `length` is the strain past slack `x`.
    fn elastic_force(&self, x: f64) -> Eval {
        if x <= 0.0 || self.k == 0.0 {
            Eval::ZERO
        } else {
            let e = (self.s * x).exp();
            Eval::new(self.k * (e - 1.0), self.k * self.s * e)
        }
    }
    fn length_at(&self, force: f64) -> f64 {
        if force <= 0.0 || self.k == 0.0 {
            0.0
        } else {
            (force / self.k).ln_1p() / self.s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::testing::check_slope;
    use proptest::prelude::*;

    #[test]
    fn tendon_reaches_fmax_at_its_strain_and_matches_thelen_constants() {
        let t = PiecewiseExponentialSpring::new(0.046, 3.0).unwrap();
        assert!((t.elastic_force(0.046).value - 1.0).abs() < 1e-12);
        assert!((t.strain_toe() / 0.046 - 0.609).abs() < 1e-3);
        assert!((t.elastic_force(0.046).slope * 0.046 - 1.712).abs() < 1e-3);
        // C1 at the toe
        let e = t.strain_toe();
        let below = t.elastic_force(e * (1.0 - 1e-12));
        let above = t.elastic_force(e * (1.0 + 1e-12));
        assert!((below.slope - above.slope).abs() < 1e-6 * above.slope);
    }

    #[test]
    fn springs_slopes_match_finite_differences() {
        let t = PiecewiseExponentialSpring::new(0.046, 3.0).unwrap();
        for &e in &[0.005, 0.02, 0.04, 0.08] {
            check_slope(|x| t.elastic_force(x), e, 1e-8, 1e-6);
        }
        let q = QuadraticSpring::new(100.0).unwrap();
        check_slope(|x| q.elastic_force(x), 0.05, 1e-7, 1e-6);
        let p = ExponentialSpring::new(1.53e-3, 4.87).unwrap();
        check_slope(|x| p.elastic_force(x), 1.5, 1e-7, 1e-6);
        let pe = SlackExponentialSpring::new(0.05, 8.0).unwrap();
        for &x in &[0.01, 0.1, 0.3] {
            check_slope(|x| pe.elastic_force(x), x, 1e-8, 1e-6);
        }
    }

    #[test]
    fn slack_spring_is_zero_at_and_below_slack_and_off_at_zero_scale() {
        let pe = SlackExponentialSpring::new(0.05, 8.0).unwrap();
        assert_eq!(pe.elastic_force(0.0), Eval::ZERO);
        assert_eq!(pe.elastic_force(-0.2), Eval::ZERO);
        assert!(pe.elastic_force(1e-9).value < 1e-9);
        let off = SlackExponentialSpring::new(0.0, 8.0).unwrap();
        assert!(!off.is_active());
        assert_eq!(off.elastic_force(0.5), Eval::ZERO);
        assert!(SlackExponentialSpring::new(-0.1, 8.0).is_err());
        assert!(SlackExponentialSpring::new(0.1, 0.0).is_err());
    }

    proptest! {
        #[test]
        fn tendon_monotone_and_invertible(a in -0.1f64..0.2, b in -0.1f64..0.2) {
            let t = PiecewiseExponentialSpring::new(0.046, 3.0).unwrap();
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(t.elastic_force(lo).value <= t.elastic_force(hi).value);
            if hi > 0.0 {
                let f = t.elastic_force(hi).value;
                prop_assert!((t.length_at(f) - hi).abs() < 1e-12 * (1.0 + hi));
            }
        }

        #[test]
        fn slack_spring_monotone_and_invertible(a in -0.2f64..0.5, b in -0.2f64..0.5) {
            let pe = SlackExponentialSpring::new(0.05, 8.0).unwrap();
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(pe.elastic_force(lo).value <= pe.elastic_force(hi).value);
            if hi > 0.0 {
                let f = pe.elastic_force(hi).value;
                prop_assert!((pe.length_at(f) - hi).abs() < 1e-12 * (1.0 + hi));
            }
        }

        #[test]
        fn quadratic_monotone_and_invertible(a in 0.0f64..1.0, b in 0.0f64..1.0) {
            let q = QuadraticSpring::new(80.0).unwrap();
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(q.elastic_force(lo).value <= q.elastic_force(hi).value);
            prop_assert!((q.length_at(q.elastic_force(hi).value) - hi).abs() < 1e-12);
        }
    }
}
