use super::{check_finite, Integrator, OdeSystem, Stats, StepBudget};
use crate::{positive, ParamError, SimError};

/// Dormand-Prince 5(4) with embedded error estimate and step-size control (Dormand &
/// Prince 1980, J Comput Appl Math 6:19; coefficients as in Hairer, Nørsett & Wanner,
/// *Solving ODEs I*, Table 5.2). The error norm is the RMS over components of
/// `err_i / (atol + rtol·max(|y_i|, |y_new,i|))`; a step is accepted when it is <= 1 and the
/// next step is `h·min(5, max(0.2, 0.9·err^(−1/5)))`. [`Integrator::advance`] never crosses
/// the end of the output interval, so its samples are exact step ends; [`Self::sample`]
/// steps freely and reads the samples from the method's continuous extension (dense output),
/// so many samples can share one step.
#[derive(Debug, Clone)]
pub struct DormandPrince {
    rtol: f64,
    atol: f64,
    h_min: f64,
    h_max: f64,
    h: f64,
    budget: StepBudget,
    stats: Stats,
}

impl DormandPrince {
    pub fn new(rtol: f64, atol: f64, h_max_s: f64) -> Result<Self, ParamError> {
        Ok(Self {
            rtol: positive("rtol", rtol)?,
            atol: positive("atol", atol)?,
            h_min: 1e-12,
            h_max: positive("max_step_s", h_max_s)?,
            h: 0.0,
            budget: StepBudget::default(),
            stats: Stats::default(),
        })
    }

    /// Stop with [`SimError::TooManySteps`] after `max_steps` accepted steps (default
    /// [`crate::limits::MAX_ADAPTIVE_STEPS`]): a run whose tolerance asks for steps near
    /// `h_min` over a long duration would otherwise run for hours.
    pub fn with_max_steps(mut self, max_steps: u64) -> Result<Self, ParamError> {
        self.budget = StepBudget::new(max_steps)?;
        Ok(self)
    }

    /// Count an accepted step ending at `t`.
    #[inline]
    fn accepted(&mut self, t: f64) -> Result<(), SimError> {
        self.budget.accept(&mut self.stats, t)
    }
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// error coefficients: b (5th order) − b̂ (4th order)
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// One Dormand-Prince step of size `h` from `(t, y)` with first stage `k1`: the new state,
/// the seven stages (the last is `f(t + h, y_new)`, the next step's first) and the error
/// norm (RMS of the embedded error over `atol + rtol·max(|y|, |y_new|)`).
struct Attempt<const N: usize> {
    yn: [f64; N],
    k: [[f64; N]; 7],
    err: f64,
}

impl DormandPrince {
    fn attempt<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: &mut S,
        t: f64,
        y: &[f64; N],
        h: f64,
        k1: [f64; N],
    ) -> Attempt<N> {
        let comb = |ks: &[(&[f64; N], f64)]| {
            let mut o = *y;
            for (k, a) in ks {
                for i in 0..N {
                    o[i] += h * a * k[i];
                }
            }
            o
        };
        let k2 = sys.rhs(t + C2 * h, &comb(&[(&k1, A21)]));
        let k3 = sys.rhs(t + C3 * h, &comb(&[(&k1, A31), (&k2, A32)]));
        let k4 = sys.rhs(t + C4 * h, &comb(&[(&k1, A41), (&k2, A42), (&k3, A43)]));
        let k5 = sys.rhs(
            t + C5 * h,
            &comb(&[(&k1, A51), (&k2, A52), (&k3, A53), (&k4, A54)]),
        );
        let k6 = sys.rhs(
            t + h,
            &comb(&[(&k1, A61), (&k2, A62), (&k3, A63), (&k4, A64), (&k5, A65)]),
        );
        let yn = comb(&[(&k1, B1), (&k3, B3), (&k4, B4), (&k5, B5), (&k6, B6)]);
        let k7 = sys.rhs(t + h, &yn);
        let mut err2 = 0.0;
        for i in 0..N {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = self.atol + self.rtol * y[i].abs().max(yn[i].abs());
            err2 += (e / sc) * (e / sc);
        }
        Attempt {
            yn,
            k: [k1, k2, k3, k4, k5, k6, k7],
            err: (err2 / N as f64).sqrt(),
        }
    }

    /// A rejected step of size `h` at `t`: shrink the step (by `factor`, or 5× when the error
    /// is not finite), or fail when it falls below `h_min`.
    fn reject(&mut self, t: f64, h: f64, err: f64, factor: f64) -> Result<(), SimError> {
        self.stats.rejected_steps += 1;
        self.h = h * if err.is_finite() {
            factor.min(1.0)
        } else {
            0.2
        };
        if self.h < self.h_min {
            return Err(SimError::StepTooSmall {
                t_s: t,
                h_min_s: self.h_min,
            });
        }
        Ok(())
    }

    /// The step-size factor after an error norm `err`.
    fn factor(err: f64) -> f64 {
        if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        }
    }
}

// continuous extension of order 4 (Hairer, Nørsett & Wanner, Solving ODEs I, II.6; the
// coefficients of `dopri5`'s `contd5`)
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

impl DormandPrince {
    /// Integrate from `(t0, y0)` to the last of `times` (increasing, all `>= t0`) and call
    /// `out(k, times[k], y)` at every sample, in order. Steps are chosen by the error control
    /// alone (up to `h_max`) and the samples inside a step come from the order-4 continuous
    /// extension
    ///
    /// ```text
    /// y(t + θh) = y0 + θ(Δ + (1 − θ)(h·k1 − Δ + θ(Δ − h·k7 − (h·k1 − Δ) + (1 − θ)·h·Σ d_i k_i)))
    /// ```
    ///
    /// with `Δ = y1 − y0`; its error is of the order of the step's own, so the samples are as
    /// accurate as the tolerance makes the steps. The first stage of each step is the last of
    /// the previous one (FSAL): 6 evaluations per accepted step.
    pub fn sample<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y0: [f64; N],
        times: &[f64],
        mut out: impl FnMut(usize, f64, &[f64; N]),
    ) -> Result<[f64; N], SimError> {
        let Some(&t_end) = times.last() else {
            return Ok(y0);
        };
        let mut y = y0;
        let mut t = t0;
        let mut next = 0;
        while next < times.len() && times[next] <= t0 {
            out(next, times[next], &y);
            next += 1;
        }
        if self.h <= 0.0 {
            self.h = ((t_end - t0) * 0.01).min(self.h_max);
        }
        let mut k1 = sys.rhs(t, &y);
        self.stats.rhs_evaluations += 1;
        while next < times.len() {
            let remaining = t_end - t;
            let mut h = self.h.min(self.h_max);
            let last = h >= remaining * (1.0 - 1e-12);
            if last {
                h = remaining;
            }
            let Attempt { yn, k, err } = self.attempt(sys, t, &y, h, k1);
            let [_, _, k3, k4, k5, k6, k7] = k;
            self.stats.rhs_evaluations += 6;
            let factor = Self::factor(err);
            if !(err <= 1.0 && err.is_finite() && yn.iter().all(|v| v.is_finite())) {
                self.reject(t, h, err, factor)?;
                continue;
            }
            let t_new = if last { t_end } else { t + h };
            // the continuous extension's coefficients, only when a sample falls in the step
            if times[next] <= t_new {
                let mut r2 = [0.0; N];
                let mut r3 = [0.0; N];
                let mut r4 = [0.0; N];
                let mut r5 = [0.0; N];
                for i in 0..N {
                    r2[i] = yn[i] - y[i];
                    r3[i] = h * k1[i] - r2[i];
                    r4[i] = r2[i] - h * k7[i] - r3[i];
                    r5[i] = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                }
                while next < times.len() && times[next] <= t_new {
                    let ts = times[next];
                    let ys = if ts == t_new {
                        yn
                    } else {
                        let th = (ts - t) / h;
                        let th1 = 1.0 - th;
                        std::array::from_fn(|i| {
                            y[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])))
                        })
                    };
                    out(next, ts, &ys);
                    next += 1;
                }
            }
            y = yn;
            k1 = k7;
            t = t_new;
            self.accepted(t)?;
            if !last || factor < 1.0 {
                self.h = (h * factor).min(self.h_max);
            }
        }
        check_finite(&y, t)?;
        Ok(y)
    }
}

impl<const N: usize> Integrator<N> for DormandPrince {
    fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
    ) -> Result<(), SimError> {
        let mut t = t0;
        if self.h <= 0.0 {
            self.h = ((t1 - t0) * 0.1).min(self.h_max);
        }
        while t < t1 {
            let remaining = t1 - t;
            let mut h = self.h.min(self.h_max);
            let last = h >= remaining * (1.0 - 1e-12);
            if last {
                h = remaining;
            }
            let k1 = sys.rhs(t, y);
            let Attempt { yn, err, .. } = self.attempt(sys, t, y, h, k1);
            self.stats.rhs_evaluations += 7;
            let factor = Self::factor(err);
            if err <= 1.0 && err.is_finite() {
                *y = yn;
                t = if last { t1 } else { t + h };
                self.accepted(t)?;
                if !last || factor < 1.0 {
                    self.h = (h * factor).min(self.h_max);
                }
            } else {
                self.reject(t, h, err, factor)?;
            }
        }
        check_finite(y, t1)
    }
    fn stats(&self) -> Stats {
        self.stats
    }
}
