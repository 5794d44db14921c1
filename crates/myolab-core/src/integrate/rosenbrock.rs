use super::linalg::Lu;
use super::{check_finite, for_each_substep, Integrator, OdeSystem, Stats, StepBudget};
use crate::{positive, ParamError, SimError};

/// RODAS3: a four-stage, third-order, L-stable and stiffly accurate Rosenbrock method with
/// an embedded second-order solution for step control (Sandu, Verwer, Blom, Spee,
/// Carmichael & Potra 1997, "Benchmarking stiff ODE solvers for atmospheric chemistry
/// problems II: Rosenbrock solvers", Atmos Environ 31:3459, Table 1; the form of Hairer &
/// Wanner, *Solving ODEs II*, IV.7). With `G = I/(γh) − J`, `J = ∂f/∂y(t, y)`,
/// `f_t = ∂f/∂t(t, y)`:
///
/// ```text
/// G·K_i = f(t + α_i h, y + Σ_{j<i} a_ij K_j) + Σ_{j<i} (c_ij / h) K_j + γ_i h f_t
/// y_new = y + Σ m_j K_j,     error estimate = K_4
/// ```
///
/// with `γ = 1/2`, `α = (0, 0, 1, 1)`, `γ_i = (1/2, 3/2, 0, 0)`, `a_31 = a_41 = 2`,
/// `a_43 = 1` (others 0), `c_21 = 4`, `c_31 = 1`, `c_32 = −1`, `c_41 = 1`, `c_42 = −1`,
/// `c_43 = −8/3`, `m = (2, 0, 1, 1)`. Stage 2 reuses stage 1's `f` (`a_2j = 0`, `α_2 = 0`),
/// so a step costs three right-hand sides, one Jacobian, one `∂f/∂t` (a forward difference
/// unless the system provides it: one more right-hand side) and one LU factorisation.
///
/// No stage is solved by iteration: the method is linear in each stage, so it cannot fail
/// to converge, and L-stability lets the step follow accuracy alone, not the fast time
/// scales (the stick-insect D line relaxes in about a microsecond). Its order needs the
/// exact Jacobian (the models provide it analytically).
///
/// Adaptive ([`Rodas3::new`]): the error norm is the RMS over components of
/// `K_4,i / (atol + rtol·max(|y_i|, |y_new,i|))`; a step is accepted when it is <= 1 and the
/// next is `h·min(6, max(0.2, 0.9·err^(−1/3)))`. Fixed ([`Rodas3::fixed`]): equal steps of
/// at most `step_s`, for convergence studies. Either way [`Integrator::advance`] never
/// crosses the end of the output interval.
#[derive(Debug, Clone)]
pub struct Rodas3 {
    control: Control,
    h: f64,
    h_min: f64,
    budget: StepBudget,
    stats: Stats,
}

#[derive(Debug, Clone, Copy)]
enum Control {
    Adaptive { rtol: f64, atol: f64, h_max: f64 },
    Fixed { step_s: f64 },
}

const GAMMA: f64 = 0.5;
const C21: f64 = 4.0;
const C31: f64 = 1.0;
const C32: f64 = -1.0;
const C41: f64 = 1.0;
const C42: f64 = -1.0;
const C43: f64 = -8.0 / 3.0;
const GAMMA1: f64 = 0.5;
const GAMMA2: f64 = 1.5;

/// One step's result: the new state and the embedded error estimate (`K_4`).
struct Attempt<const N: usize> {
    yn: [f64; N],
    err: [f64; N],
}

impl Rodas3 {
    /// Adaptive steps of at most `h_max_s`, tolerances `rtol`, `atol`.
    pub fn new(rtol: f64, atol: f64, h_max_s: f64) -> Result<Self, ParamError> {
        Ok(Self::with_control(Control::Adaptive {
            rtol: positive("rtol", rtol)?,
            atol: positive("atol", atol)?,
            h_max: positive("max_step_s", h_max_s)?,
        }))
    }

    /// Equal steps of at most `step_s` over each output interval, without step control.
    pub fn fixed(step_s: f64) -> Result<Self, ParamError> {
        Ok(Self::with_control(Control::Fixed {
            step_s: positive("step_s", step_s)?,
        }))
    }

    fn with_control(control: Control) -> Self {
        Self {
            control,
            h: 0.0,
            h_min: 1e-12,
            budget: StepBudget::default(),
            stats: Stats::default(),
        }
    }

    /// Stop with [`SimError::TooManySteps`] after `max_steps` accepted steps (adaptive
    /// only; default [`crate::limits::MAX_ADAPTIVE_STEPS`]).
    pub fn with_max_steps(mut self, max_steps: u64) -> Result<Self, ParamError> {
        self.budget = StepBudget::new(max_steps)?;
        Ok(self)
    }

    /// `f`, `J` and `f_t` at the start of a step (shared by its retries).
    fn linearise<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64; N],
        within_s: f64,
    ) -> Linearisation<N> {
        let (f, j) = sys.rhs_and_jacobian(t, y);
        let ft = sys.time_derivative(t, y, &f, within_s);
        self.stats.rhs_evaluations += 2;
        self.stats.jacobian_evaluations += 1;
        Linearisation { f, j, ft }
    }

    /// One step of size `h` from `(t, y)`; `None` when `G` is singular or a stage is not
    /// finite.
    fn attempt<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64; N],
        h: f64,
        lin: &Linearisation<N>,
    ) -> Option<Attempt<N>> {
        let inv_gh = 1.0 / (GAMMA * h);
        let mut g = [[0.0; N]; N];
        for (r, row) in g.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = -lin.j[r][c];
            }
            row[r] += inv_gh;
        }
        let lu = Lu::factor(g)?;
        let inv_h = 1.0 / h;
        let k1 = lu.solve(&std::array::from_fn(|i| lin.f[i] + GAMMA1 * h * lin.ft[i]));
        let k2 = lu.solve(&std::array::from_fn(|i| {
            lin.f[i] + C21 * inv_h * k1[i] + GAMMA2 * h * lin.ft[i]
        }));
        let y3: [f64; N] = std::array::from_fn(|i| y[i] + 2.0 * k1[i]);
        let f3 = sys.rhs(t + h, &y3);
        let k3 = lu.solve(&std::array::from_fn(|i| {
            f3[i] + inv_h * (C31 * k1[i] + C32 * k2[i])
        }));
        let y4: [f64; N] = std::array::from_fn(|i| y3[i] + k3[i]);
        let f4 = sys.rhs(t + h, &y4);
        let k4 = lu.solve(&std::array::from_fn(|i| {
            f4[i] + inv_h * (C41 * k1[i] + C42 * k2[i] + C43 * k3[i])
        }));
        self.stats.rhs_evaluations += 2;
        let yn: [f64; N] = std::array::from_fn(|i| y4[i] + k4[i]);
        if yn.iter().chain(&k4).all(|v| v.is_finite()) {
            Some(Attempt { yn, err: k4 })
        } else {
            None
        }
    }

    fn error_norm<const N: usize>(rtol: f64, atol: f64, y: &[f64; N], a: &Attempt<N>) -> f64 {
        let s: f64 = y
            .iter()
            .zip(&a.yn)
            .zip(&a.err)
            .map(|((y, yn), e)| {
                let q = e / (atol + rtol * y.abs().max(yn.abs()));
                q * q
            })
            .sum();
        (s / N as f64).sqrt()
    }

    fn reject(&mut self, t: f64, h: f64, factor: f64) -> Result<(), SimError> {
        self.stats.rejected_steps += 1;
        self.h = h * factor.min(1.0);
        if self.h < self.h_min {
            return Err(SimError::StepTooSmall {
                t_s: t,
                h_min_s: self.h_min,
            });
        }
        Ok(())
    }
}

struct Linearisation<const N: usize> {
    f: [f64; N],
    j: [[f64; N]; N],
    ft: [f64; N],
}

impl<const N: usize> Integrator<N> for Rodas3 {
    fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
    ) -> Result<(), SimError> {
        let (rtol, atol, h_max) = match self.control {
            Control::Fixed { step_s } => {
                let n = for_each_substep(t0, t1, step_s, |t, h| {
                    let lin = self.linearise(sys, t, y, h);
                    let a = self
                        .attempt(sys, t, y, h, &lin)
                        .ok_or(SimError::NonFinite {
                            t_s: t,
                            what: "Rosenbrock stage",
                        })?;
                    *y = a.yn;
                    Ok(())
                })?;
                self.stats.steps += n as u64;
                return check_finite(y, t1);
            }
            Control::Adaptive { rtol, atol, h_max } => (rtol, atol, h_max),
        };
        let mut t = t0;
        if self.h <= 0.0 {
            self.h = ((t1 - t0) * 0.1).min(h_max);
        }
        let mut lin: Option<Linearisation<N>> = None;
        while t < t1 {
            let remaining = t1 - t;
            let mut h = self.h.min(h_max);
            let last = h >= remaining * (1.0 - 1e-12);
            if last {
                h = remaining;
            }
            let l = match lin.take() {
                Some(l) => l,
                None => self.linearise(sys, t, y, remaining),
            };
            let attempt = self.attempt(sys, t, y, h, &l);
            let err = attempt
                .as_ref()
                .map_or(f64::INFINITY, |a| Self::error_norm(rtol, atol, y, a));
            let factor = if err == 0.0 {
                6.0
            } else if err.is_finite() {
                (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 6.0)
            } else {
                0.2
            };
            match attempt {
                Some(a) if err <= 1.0 => {
                    *y = a.yn;
                    t = if last { t1 } else { t + h };
                    self.budget.accept(&mut self.stats, t)?;
                    // a step cut short by the interval's end keeps the controller's step
                    if !last || factor < 1.0 {
                        self.h = (h * factor).min(h_max);
                    }
                }
                _ => {
                    // the retry starts from the same point: f, J and f_t stay valid
                    lin = Some(l);
                    self.reject(t, h, factor)?;
                }
            }
        }
        check_finite(y, t1)
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn fixed_step_s(&self) -> Option<f64> {
        match self.control {
            Control::Fixed { step_s } => Some(step_s),
            Control::Adaptive { .. } => None,
        }
    }
}
