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
        fn quadratic_monotone_and_invertible(a in 0.0f64..1.0, b in 0.0f64..1.0) {
            let q = QuadraticSpring::new(80.0).unwrap();
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(q.elastic_force(lo).value <= q.elastic_force(hi).value);
            prop_assert!((q.length_at(q.elastic_force(hi).value) - hi).abs() < 1e-12);
        }
    }
}
