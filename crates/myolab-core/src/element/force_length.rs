//! Active force-length relations.

use super::{ActivationDependent, Eval, ForceLength};
use crate::{positive, ParamError};
use serde::{Deserialize, Serialize};

/// Otten's force-length curve, as fitted to cat soleus by Brown, Scott & Loeb (1996):
///
/// ```text
/// F_LT(l) = exp( -| (l^β - 1) / ω |^ρ ),     l = L_CE / l_opt (dimensionless, > 0)
/// ```
///
/// Sources: Otten E (1987) J Biomech 20:1013 (the form); Brown IE, Scott SH, Loeb GE (1996)
/// J Muscle Res Cell Motil 17:221 (the slow-twitch cat soleus values ω = 1.26, β = 2.30,
/// ρ = 1.62). `F_LT(1) = 1`. For `l <= 0` the curve is evaluated at `l = 0` (the value there,
/// `exp(-ω^-ρ)`, is never reached by a physical fibre; the guard only keeps `l^β` defined).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OttenForceLength {
    omega: f64,
    beta: f64,
    rho: f64,
}

impl OttenForceLength {
    pub fn new(omega: f64, beta: f64, rho: f64) -> Result<Self, ParamError> {
        Ok(Self {
            omega: positive("fl_omega", omega)?,
            beta: positive("fl_beta", beta)?,
            rho: {
                let r = positive("fl_rho", rho)?;
                if r < 1.0 {
                    return Err(ParamError::new(
                        "fl_rho",
                        rho,
                        "must be >= 1 (the curve is not differentiable at l = 1 otherwise)",
                    ));
                }
                r
            },
        })
    }
    pub fn omega(&self) -> f64 {
        self.omega
    }
    pub fn beta(&self) -> f64 {
        self.beta
    }
    pub fn rho(&self) -> f64 {
        self.rho
    }
}

impl ForceLength for OttenForceLength {
    /// `length` is the normalised fibre length `L_CE / l_opt`.
    fn force_length(&self, length: f64) -> Eval {
        // powers through ln/exp: two pow calls cost more than the rest of the model
        if length <= 0.0 {
            let x = -1.0 / self.omega;
            return Eval::new((-(x.abs().powf(self.rho))).exp(), 0.0);
        }
        let ln_l = length.ln();
        let lb = (self.beta * ln_l).exp();
        let x = (lb - 1.0) / self.omega;
        let ax = x.abs();
        if ax == 0.0 {
            return Eval::new(1.0, 0.0);
        }
        let axr = (self.rho * ax.ln()).exp(); // |x|^ρ
        let f = (-axr).exp();
        // dF/dl = −F·ρ·|x|^(ρ−1)·sign(x)·β·l^(β−1)/ω
        let slope = -f * self.rho * (axr / ax) * x.signum() * self.beta * lb / length / self.omega;
        Eval::new(f, slope)
    }
}

/// Constants of eqs. 8-10 of Blümel et al. (2012, Biol Cybern 106:543), "Using
/// individual-muscle specific instead of across-muscle mean data halves muscle simulation
/// error". Lengths in mm.
pub mod bluemel_constants {
    /// Length (mm) at which the sine of eq. 8 has its zero on the long side: eq. 8 writes the
    /// phase as `π/2 + 2.7·ω`.
    pub const L_ZERO_LONG_MM: f64 = 2.7;
    /// Amplitude law of eq. 9: `A_act = 15 · exp(-1.06 · ω)`.
    pub const AMPLITUDE_GAIN: f64 = 15.0;
    pub const AMPLITUDE_RATE: f64 = 1.06;
    /// Width law of eq. 10: `ω = 2.5 + 1 / (curv_ω · (act + 0.05))²` (ω in 1/mm).
    pub const OMEGA_BASE: f64 = 2.5;
    pub const ACT_OFFSET: f64 = 0.05;
}

/// Activation-dependent force-length relation of Blümel et al. (2012), eqs. 8-10:
///
/// ```text
/// ω(act)   = 2.5 + 1 / (curv_ω · (act + 0.05))²                 [1/mm]     (eq. 10)
/// A_act    = 15 · exp(-1.06 · ω)                                 [-]        (eq. 9)
/// F_L      = A_act · [1 + sin(ω·L_CE − (π/2 + 2.7·ω))] / 2       [F/F_max]  (eq. 8)
/// ```
///
/// `L_CE` in mm. Eq. 8 is a sine and therefore periodic; the paper uses one lobe. myolab
/// takes the lobe that contains the measured fibre lengths (about 1.4 mm, Guschlbauer et
/// al. 2007): `L_CE ∈ [2.7 − 2π/ω, 2.7]`, with its peak `A_act` at `L_opt = 2.7 − π/ω`, and
/// sets `F_L = 0` outside it (the curve touches zero with zero slope at both ends, so this
/// choice keeps `F_L` continuously differentiable). At `act = 0`, `ω ≈ 2.5 + 400/curv_ω²`,
/// so `A_act` underflows towards 0: zero activation gives zero active force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BluemelForceLength {
    curv_omega: f64,
}

impl BluemelForceLength {
    pub fn new(curv_omega: f64) -> Result<Self, ParamError> {
        Ok(Self {
            curv_omega: positive("curv_omega", curv_omega)?,
        })
    }
    pub fn curv_omega(&self) -> f64 {
        self.curv_omega
    }
}

/// [`BluemelForceLength`] at one activation value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BluemelForceLengthAt {
    /// ω of eq. 10, in 1/mm.
    pub omega: f64,
    /// A_act of eq. 9 (peak of the curve, in units of F_max).
    pub amplitude: f64,
}

impl BluemelForceLengthAt {
    /// Length of the peak, `2.7 − π/ω` (mm).
    pub fn optimal_length_mm(&self) -> f64 {
        bluemel_constants::L_ZERO_LONG_MM - std::f64::consts::PI / self.omega
    }
}

impl ActivationDependent for BluemelForceLength {
    type At = BluemelForceLengthAt;
    fn at_activation(&self, activation: f64) -> BluemelForceLengthAt {
        use bluemel_constants::*;
        let act = activation.max(0.0);
        let w = self.curv_omega * (act + ACT_OFFSET);
        let omega = OMEGA_BASE + 1.0 / (w * w);
        BluemelForceLengthAt {
            omega,
            amplitude: AMPLITUDE_GAIN * (-AMPLITUDE_RATE * omega).exp(),
        }
    }
}

impl ForceLength for BluemelForceLengthAt {
    /// `length` is `L_CE` in mm.
    fn force_length(&self, length: f64) -> Eval {
        use bluemel_constants::L_ZERO_LONG_MM;
        let lo = L_ZERO_LONG_MM - 2.0 * std::f64::consts::PI / self.omega;
        if !(lo..=L_ZERO_LONG_MM).contains(&length) {
            return Eval::ZERO;
        }
        let phase =
            self.omega * length - (std::f64::consts::FRAC_PI_2 + L_ZERO_LONG_MM * self.omega);
        let (s, c) = phase.sin_cos();
        Eval::new(
            self.amplitude * (1.0 + s) * 0.5,
            self.amplitude * self.omega * c * 0.5,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::testing::check_slope;
    use proptest::prelude::*;

    fn cat() -> OttenForceLength {
        OttenForceLength::new(1.26, 2.30, 1.62).unwrap()
    }

    #[test]
    fn otten_peaks_at_optimal_length() {
        assert_eq!(cat().force_length(1.0).value, 1.0);
        assert!(cat().force_length(0.9).value < 1.0);
        assert!(cat().force_length(1.1).value < 1.0);
    }

    #[test]
    fn otten_slope_matches_finite_difference() {
        for &l in &[0.5, 0.8, 0.99, 1.01, 1.2, 1.6] {
            check_slope(|x| cat().force_length(x), l, 1e-6, 1e-6);
        }
    }

    #[test]
    fn otten_rejects_bad_parameters() {
        assert_eq!(
            OttenForceLength::new(-1.0, 2.3, 1.62).unwrap_err().field,
            "fl_omega"
        );
        assert!(OttenForceLength::new(1.0, 2.3, 0.5).is_err());
        assert!(OttenForceLength::new(1.0, f64::NAN, 1.5).is_err());
    }

    #[test]
    fn bluemel_lobe_peaks_at_one_near_full_activation() {
        let fl = BluemelForceLength::new(4.37).unwrap().at_activation(1.0);
        let lopt = fl.optimal_length_mm();
        assert!((lopt - 1.467).abs() < 0.01, "L_opt = {lopt}");
        let peak = fl.force_length(lopt).value;
        assert!((peak - fl.amplitude).abs() < 1e-12);
        assert!(
            (fl.amplitude - 1.0).abs() < 0.02,
            "A_act(1) = {}",
            fl.amplitude
        );
        assert_eq!(fl.force_length(2.71).value, 0.0);
        assert_eq!(fl.force_length(0.2).value, 0.0);
    }

    #[test]
    fn bluemel_zero_activation_gives_negligible_force() {
        let fl = BluemelForceLength::new(4.37).unwrap().at_activation(0.0);
        assert!(fl.amplitude < 1e-9);
        assert!(fl.force_length(fl.optimal_length_mm()).value < 1e-9);
    }

    #[test]
    fn bluemel_slope_matches_finite_difference() {
        let fl = BluemelForceLength::new(6.93).unwrap().at_activation(0.4);
        for &l in &[0.9, 1.2, 1.5, 1.8, 2.2, 2.6] {
            check_slope(|x| fl.force_length(x), l, 1e-6, 1e-6);
        }
    }

    proptest! {
        #[test]
        fn otten_is_unimodal(a in 0.05f64..0.999, b in 0.05f64..0.999) {
            let fl = cat();
            // increasing below l = 1, decreasing above
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(fl.force_length(lo).value <= fl.force_length(hi).value + 1e-15);
            prop_assert!(fl.force_length(1.0 + lo).value >= fl.force_length(1.0 + hi).value - 1e-15);
        }

        #[test]
        fn bluemel_is_bounded_and_unimodal(act in 0.0f64..2.0, curv in 3.0f64..8.0,
                                           a in 0.0f64..1.0, b in 0.0f64..1.0) {
            let fl = BluemelForceLength::new(curv).unwrap().at_activation(act);
            let lopt = fl.optimal_length_mm();
            let half = std::f64::consts::PI / fl.omega;
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            let v = |x: f64| fl.force_length(x).value;
            prop_assert!(v(lopt - hi * half) <= v(lopt - lo * half) + 1e-12);
            prop_assert!(v(lopt + hi * half) <= v(lopt + lo * half) + 1e-12);
            prop_assert!(v(lopt) <= fl.amplitude + 1e-12 && v(lopt - hi * half) >= 0.0);
        }
    }
}
