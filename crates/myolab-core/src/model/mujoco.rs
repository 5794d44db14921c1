//! The MuJoCo muscle actuator (MuJoCo 4.0, `engine_util_misc.c`: `mju_muscleGainLength`,
//! `mju_muscleGain`, `mju_muscleBias`, `mju_muscleDynamics`), one pure function per curve,
//! with MuJoCo's parameter layout so values can be copied from a model:
//!
//! ```text
//! gainprm = biasprm = [range0, range1, force, scale, lmin, lmax, vmax, fpmax, fvmax]
//! dynprm  = [tau_act, tau_deact, tausmooth]
//! ```
//!
//! `range` is the operating range of normalised length, `lengthrange` the actuator length
//! range it maps to, so the optimal length is `L0 = (lengthrange1 − lengthrange0)/(range1 −
//! range0)`; normalised length `L = range0 + (len − lengthrange0)/L0`, normalised velocity
//! `V = vel/(L0·vmax)` (lengthening positive). `force < 0` means `scale/acc0`. The tendon is
//! rigid and there is no fibre state: force is algebraic in length, velocity and activation.
//!
//! Sign: MuJoCo's actuator force is `gain·act + bias` with `gain = −F·FL·FV` and
//! `bias = −F·FP` (negative = pulling). myolab reports the **tension** `F·(FL·FV·act + FP)`,
//! which equals MuJoCo's tendon force (`−actuator_force`). Divisions are guarded with
//! MuJoCo's `mjMINVAL = 1e-15`, so degenerate parameters give the same numbers as MuJoCo.

use super::ForceUnit;
use crate::element::{Elastic, Eval, ForceLength, ForceVelocity};
use crate::ParamError;

/// MuJoCo's guard for divisions.
pub const MJ_MINVAL: f64 = 1e-15;

#[inline]
fn guarded(x: f64) -> f64 {
    x.max(MJ_MINVAL)
}

/// Active force-length (`mju_muscleGainLength`): zero outside `[lmin, lmax]`, four
/// quadratic pieces joined at `a = (lmin + 1)/2`, 1 and `b = (1 + lmax)/2`, peak 1 at `L = 1`.
pub fn gain_length(l: f64, lmin: f64, lmax: f64) -> f64 {
    if l < lmin || l > lmax {
        return 0.0;
    }
    let a = 0.5 * (lmin + 1.0);
    let b = 0.5 * (1.0 + lmax);
    if l <= a {
        let x = (l - lmin) / guarded(a - lmin);
        0.5 * x * x
    } else if l <= 1.0 {
        let x = (1.0 - l) / guarded(1.0 - a);
        1.0 - 0.5 * x * x
    } else if l <= b {
        let x = (l - 1.0) / guarded(b - 1.0);
        1.0 - 0.5 * x * x
    } else {
        let x = (lmax - l) / guarded(lmax - b);
        0.5 * x * x
    }
}

/// Force-velocity (from `mju_muscleGain`): 0 for `V ≤ −1`, `(V + 1)²` up to 0, then
/// `fvmax − (y − V)²/y` up to `y = fvmax − 1`, `fvmax` beyond.
pub fn force_velocity(v: f64, fvmax: f64) -> f64 {
    let y = fvmax - 1.0;
    if v <= -1.0 {
        0.0
    } else if v <= 0.0 {
        (v + 1.0) * (v + 1.0)
    } else if v <= y {
        fvmax - (y - v) * (y - v) / guarded(y)
    } else {
        fvmax
    }
}

/// Passive force-length (from `mju_muscleBias`, sign flipped to a tension): 0 up to `L = 1`,
/// a half quadratic to `b = (1 + lmax)/2`, then linear with the same slope.
pub fn passive_length(l: f64, lmax: f64, fpmax: f64) -> f64 {
    let b = 0.5 * (1.0 + lmax);
    if l <= 1.0 {
        0.0
    } else if l <= b {
        let x = (l - 1.0) / guarded(b - 1.0);
        fpmax * 0.5 * x * x
    } else {
        let x = (l - b) / guarded(b - 1.0);
        fpmax * (0.5 + x)
    }
}

/// MuJoCo's quintic sigmoid (`mju_sigmoid`): 0 below 0, 1 above 1, `x³(6x² − 15x + 10)` between.
pub fn sigmoid(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        1.0
    } else {
        x * x * x * (3.0 * x * (2.0 * x - 5.0) + 10.0)
    }
}

/// Activation rate (`mju_muscleDynamics`): `da/dt = (u − a)/τ` with `u = clamp(ctrl, 0, 1)`,
/// `τ_act·(0.5 + 1.5·â)` when rising and `τ_deact/(0.5 + 1.5·â)` when falling
/// (`â = clamp(a, 0, 1)`; Millard et al. 2013), blended by the sigmoid over a width
/// `tausmooth` around `u = a` when `tausmooth > 0`.
pub fn activation_rate(ctrl: f64, act: f64, dynprm: &[f64; 3]) -> f64 {
    let u = ctrl.clamp(0.0, 1.0);
    let a = act.clamp(0.0, 1.0);
    let tau_act = dynprm[0] * (0.5 + 1.5 * a);
    let tau_deact = dynprm[1] / (0.5 + 1.5 * a);
    let width = dynprm[2];
    let d = u - act;
    let tau = if width < MJ_MINVAL {
        if d > 0.0 {
            tau_act
        } else {
            tau_deact
        }
    } else {
        tau_deact + (tau_act - tau_deact) * sigmoid(d / width + 0.5)
    };
    d / guarded(tau)
}

/// The MuJoCo muscle with its `gainprm` and `lengthrange`; lengths in the actuator's length
/// unit (m in MuJoCo models; myolab's experiment files use mm, scaled by the caller), force in N.
#[derive(Debug, Clone, PartialEq)]
pub struct MujocoMuscle {
    prm: [f64; 9],
    lengthrange: [f64; 2],
    force: f64,
    l0: f64,
}

/// Forces of the muscle at one instant (tensions, N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MujocoForces {
    pub active: f64,
    pub passive: f64,
    pub total: f64,
    pub norm_length: f64,
    pub norm_velocity: f64,
}

impl MujocoMuscle {
    pub fn new(gainprm: [f64; 9], lengthrange: [f64; 2], acc0: f64) -> Result<Self, ParamError> {
        for (i, v) in gainprm.iter().enumerate() {
            if !v.is_finite() {
                const NAMES: [&str; 9] = [
                    "range0", "range1", "force", "scale", "lmin", "lmax", "vmax", "fpmax", "fvmax",
                ];
                return Err(ParamError::new(NAMES[i], *v, "must be finite"));
            }
        }
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // also rejects NaN
        if !(lengthrange[1] > lengthrange[0]) {
            return Err(ParamError::new(
                "lengthrange1",
                lengthrange[1],
                "must exceed lengthrange0",
            ));
        }
        let force = if gainprm[2] < 0.0 {
            gainprm[3] / guarded(acc0)
        } else {
            gainprm[2]
        };
        let l0 = (lengthrange[1] - lengthrange[0]) / guarded(gainprm[1] - gainprm[0]);
        Ok(Self {
            prm: gainprm,
            lengthrange,
            force,
            l0,
        })
    }

    /// Optimal length `L0` in actuator length units.
    pub fn optimal_length(&self) -> f64 {
        self.l0
    }

    pub fn force_unit(&self) -> ForceUnit {
        ForceUnit::Newton
    }

    /// Tensions at actuator length `len`, velocity `vel` and activation `act`.
    pub fn forces(&self, len: f64, vel: f64, act: f64) -> MujocoForces {
        let p = &self.prm;
        let l = p[0] + (len - self.lengthrange[0]) / guarded(self.l0);
        let v = vel / guarded(self.l0 * p[6]);
        let active = self.force * gain_length(l, p[4], p[5]) * force_velocity(v, p[8]) * act;
        let passive = self.force * passive_length(l, p[5], p[7]);
        MujocoForces {
            active,
            passive,
            total: active + passive,
            norm_length: l,
            norm_velocity: v,
        }
    }
}

/// One row of [`euler_rollout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MujocoRow {
    pub t: f64,
    pub act: f64,
    pub forces: MujocoForces,
}

/// MuJoCo's step with prescribed kinematics and the Euler integrator, as the reference
/// harness runs it: at `t_n = n·dt` the force uses `act_n`, then
/// `act_{n+1} = act_n + dt·activation_rate(ctrl(t_n), act_n)`, clamped to [0, 1] (MuJoCo's
/// muscle `actrange`). Rows are at `t_n` before the step; activation starts at `ctrl(0)`.
pub fn euler_rollout(
    muscle: &MujocoMuscle,
    dynprm: &[f64; 3],
    dt: f64,
    steps: usize,
    kinematics: impl Fn(f64) -> (f64, f64),
    ctrl: impl Fn(f64) -> f64,
) -> Vec<MujocoRow> {
    let mut act = ctrl(0.0).clamp(0.0, 1.0);
    let mut rows = Vec::with_capacity(steps + 1);
    for n in 0..=steps {
        let t = n as f64 * dt;
        let (len, vel) = kinematics(t);
        rows.push(MujocoRow {
            t,
            act,
            forces: muscle.forces(len, vel, act),
        });
        act = (act + dt * activation_rate(ctrl(t), act, dynprm)).clamp(0.0, 1.0);
    }
    rows
}

/// [`gain_length`] as a myolab force-length element (normalised length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MujocoForceLength {
    pub lmin: f64,
    pub lmax: f64,
}

impl ForceLength for MujocoForceLength {
    fn force_length(&self, l: f64) -> Eval {
        let (lmin, lmax) = (self.lmin, self.lmax);
        let a = 0.5 * (lmin + 1.0);
        let b = 0.5 * (1.0 + lmax);
        let slope = if l < lmin || l > lmax {
            0.0
        } else if l <= a {
            (l - lmin) / guarded(a - lmin).powi(2)
        } else if l <= 1.0 {
            (1.0 - l) / guarded(1.0 - a).powi(2)
        } else if l <= b {
            -(l - 1.0) / guarded(b - 1.0).powi(2)
        } else {
            -(lmax - l) / guarded(lmax - b).powi(2)
        };
        Eval::new(gain_length(l, lmin, lmax), slope)
    }
}

/// [`force_velocity`] as a myolab force-velocity element (velocity in `L0·vmax` per second).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MujocoForceVelocity {
    pub fvmax: f64,
}

impl ForceVelocity for MujocoForceVelocity {
    fn force_velocity(&self, v: f64) -> Eval {
        let y = self.fvmax - 1.0;
        let slope = if v <= -1.0 || v > y {
            0.0
        } else if v <= 0.0 {
            2.0 * (v + 1.0)
        } else {
            2.0 * (y - v) / guarded(y)
        };
        Eval::new(force_velocity(v, self.fvmax), slope)
    }
}

/// [`passive_length`] as a myolab elastic element (normalised length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MujocoPassive {
    pub lmax: f64,
    pub fpmax: f64,
}

impl Elastic for MujocoPassive {
    fn elastic_force(&self, l: f64) -> Eval {
        let b = 0.5 * (1.0 + self.lmax);
        let w = guarded(b - 1.0);
        let slope = if l <= 1.0 {
            0.0
        } else if l <= b {
            self.fpmax * (l - 1.0) / (w * w)
        } else {
            self.fpmax / w
        };
        Eval::new(passive_length(l, self.lmax, self.fpmax), slope)
    }
    fn length_at(&self, force: f64) -> f64 {
        let b = 0.5 * (1.0 + self.lmax);
        if force <= 0.0 {
            1.0
        } else if force <= 0.5 * self.fpmax {
            1.0 + (b - 1.0) * (2.0 * force / self.fpmax).sqrt()
        } else {
            b + (b - 1.0) * (force / self.fpmax - 0.5)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::testing::check_slope;

    #[test]
    fn element_slopes_match_finite_differences() {
        let fl = MujocoForceLength {
            lmin: 0.5,
            lmax: 1.6,
        };
        for &l in &[0.6, 0.8, 0.95, 1.1, 1.4] {
            check_slope(|x| fl.force_length(x), l, 1e-7, 1e-6);
        }
        let fv = MujocoForceVelocity { fvmax: 1.2 };
        for &v in &[-0.7, -0.2, 0.05, 0.15] {
            check_slope(|x| fv.force_velocity(x), v, 1e-7, 1e-6);
        }
        let fp = MujocoPassive {
            lmax: 1.6,
            fpmax: 1.3,
        };
        for &l in &[1.1, 1.25, 1.5] {
            check_slope(|x| fp.elastic_force(x), l, 1e-7, 1e-6);
            assert!((fp.length_at(fp.elastic_force(l).value) - l).abs() < 1e-12);
        }
    }

    #[test]
    fn sigmoid_is_the_quintic_smoothstep() {
        assert_eq!((sigmoid(-1.0), sigmoid(0.5), sigmoid(2.0)), (0.0, 0.5, 1.0));
        assert!((sigmoid(0.25) - 0.103515625).abs() < 1e-15);
    }
}
