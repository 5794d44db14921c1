//! Time integrators behind one trait.
//!
//! A system is `dy/dt = f(t, y)` with a fixed, small state size `N` (1 or 2 for the seed
//! models), so states are stack arrays and nothing allocates in the inner loop.
//!
//! | method | order | stability | use |
//! |---|---|---|---|
//! | [`Rk4`] | 4 | explicit | Perreault et al. (two-element model) |
//! | [`Heun`] | 2 | explicit | Blümel et al. ("improved Euler" + RK2 correction) |
//! | [`DormandPrince`] | 5(4) | explicit, adaptive error control | non-stiff, tolerance-driven |
//! | [`Sdirk2`] | 2 | L-stable implicit (Newton) | stiff: the stick-insect mass-damper |
//! | [`Rodas3`] | 3(2) | L-stable, linearly implicit (Rosenbrock), adaptive or fixed step | stiff, tolerance-driven: no Newton iteration |
//!
//! Every method advances over an output interval `[t0, t1]` in whole internal steps, so the
//! output is sampled at the requested rate whatever the internal step.

mod dopri;
mod explicit;
pub mod linalg;
mod rosenbrock;
mod sdirk;

pub use dopri::DormandPrince;
pub use explicit::{Heun, Rk4};
pub use rosenbrock::Rodas3;
pub use sdirk::Sdirk2;

use crate::{ParamError, SimError};

/// `dy/dt = f(t, y)`.
pub trait OdeSystem<const N: usize> {
    fn rhs(&mut self, t: f64, y: &[f64; N]) -> [f64; N];

    /// `∂f/∂y` (row i, column j = ∂f_i/∂y_j). The default is a forward difference; systems
    /// with an analytic Jacobian override it (and test it against this default).
    fn jacobian(&mut self, t: f64, y: &[f64; N]) -> [[f64; N]; N] {
        finite_difference_jacobian(self, t, y)
    }

    /// `f` and `∂f/∂y` together; systems that share work between them override it.
    fn rhs_and_jacobian(&mut self, t: f64, y: &[f64; N]) -> ([f64; N], [[f64; N]; N]) {
        (self.rhs(t, y), self.jacobian(t, y))
    }

    /// `∂f/∂t` at `(t, y)` from the right, for the linearly implicit methods of
    /// non-autonomous systems; `f = f(t, y)` is given. The inputs (activation, length
    /// program) may have a kink at `t + within_s`, so a difference must stay inside
    /// `[t, t + within_s]`. The default is a forward difference
    /// ([`forward_time_difference`]).
    fn time_derivative(&mut self, t: f64, y: &[f64; N], f: &[f64; N], within_s: f64) -> [f64; N] {
        forward_time_difference(self, t, y, f, within_s)
    }
}

/// `(f(t + δ, y) − f(t, y)) / δ` with `δ = √ε·max(|t|, 1)`, at most half of `within_s`
/// (so that it does not cross a kink of the inputs at the end of the step).
pub fn forward_time_difference<const N: usize, S: OdeSystem<N> + ?Sized>(
    sys: &mut S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
    within_s: f64,
) -> [f64; N] {
    let delta = (f64::EPSILON.sqrt() * t.abs().max(1.0)).min(0.5 * within_s);
    if delta.is_nan() || delta <= 0.0 {
        return [0.0; N];
    }
    // the time actually represented, so that the quotient uses the true increment
    let t1 = t + delta;
    let delta = t1 - t;
    let f1 = sys.rhs(t1, y);
    std::array::from_fn(|i| (f1[i] - f[i]) / delta)
}

/// Forward-difference Jacobian with steps `√ε·max(|y_j|, 1)`.
pub fn finite_difference_jacobian<const N: usize, S: OdeSystem<N> + ?Sized>(
    sys: &mut S,
    t: f64,
    y: &[f64; N],
) -> [[f64; N]; N] {
    let f0 = sys.rhs(t, y);
    let mut jac = [[0.0; N]; N];
    for j in 0..N {
        let h = f64::EPSILON.sqrt() * y[j].abs().max(1.0);
        let mut yp = *y;
        yp[j] += h;
        let f1 = sys.rhs(t, &yp);
        for i in 0..N {
            jac[i][j] = (f1[i] - f0[i]) / h;
        }
    }
    jac
}

/// Work counters of an integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evaluations: u64,
    pub jacobian_evaluations: u64,
    pub newton_iterations: u64,
}

/// An integration method.
pub trait Integrator<const N: usize> {
    /// Advance `y` from `t0` to `t1`.
    fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
    ) -> Result<(), SimError>;

    fn stats(&self) -> Stats;

    /// The fixed step of a fixed-step method (so that a run's step count can be checked
    /// before it starts, [`crate::limits::fixed_steps`]); `None` for adaptive methods,
    /// which bound their own step count.
    fn fixed_step_s(&self) -> Option<f64> {
        None
    }

    /// The largest `h·|λ|` on the negative real axis for which an explicit method is stable
    /// (RK4 2.785, Heun 2); `None` for methods that bound it themselves (implicit, or
    /// adaptive). The driver checks the run against it ([`crate::simulate::Stability`]).
    fn stability_limit(&self) -> Option<f64> {
        None
    }

    /// A fresh copy of a fixed-step method with half its step (for step doubling), or
    /// `None`.
    fn half_step(&self) -> Option<Self>
    where
        Self: Sized,
    {
        None
    }
}

/// Number of equal internal steps of at most `max_step` that cover `[t0, t1]`.
pub(crate) fn substeps(t0: f64, t1: f64, max_step: f64) -> (usize, f64) {
    let span = t1 - t0;
    let n = ((span / max_step) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    (n, span / n as f64)
}

/// End time of substep `k` of `n`: exactly `t1` for the last one, so that the next
/// interval starts at the bit-identical time (activation caches then hit).
#[inline]
pub(crate) fn step_end(t0: f64, t1: f64, h: f64, k: usize, n: usize) -> f64 {
    if k + 1 == n {
        t1
    } else {
        t0 + (k + 1) as f64 * h
    }
}

/// Run `step(t, h)` over the equal substeps of at most `max_step` that cover `[t0, t1]`
/// (the last ends exactly at `t1`, [`step_end`]); the number of substeps.
pub(crate) fn for_each_substep(
    t0: f64,
    t1: f64,
    max_step: f64,
    mut step: impl FnMut(f64, f64) -> Result<(), SimError>,
) -> Result<usize, SimError> {
    let (n, h) = substeps(t0, t1, max_step);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        step(t, step_end(t0, t1, h, k, n) - t)?;
    }
    Ok(n)
}

/// The accepted-step budget of an adaptive method ([`crate::limits::MAX_ADAPTIVE_STEPS`]
/// unless set): a run whose tolerance asks for steps near the smallest over a long duration
/// would otherwise run for hours.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepBudget(u64);

impl Default for StepBudget {
    fn default() -> Self {
        Self(crate::limits::MAX_ADAPTIVE_STEPS)
    }
}

impl StepBudget {
    pub(crate) fn new(max_steps: u64) -> Result<Self, ParamError> {
        if max_steps == 0 {
            return Err(ParamError::new("max_steps", 0.0, "must be at least 1"));
        }
        Ok(Self(max_steps))
    }

    /// Count an accepted step ending at `t`; [`SimError::TooManySteps`] past the budget.
    pub(crate) fn accept(self, stats: &mut Stats, t: f64) -> Result<(), SimError> {
        stats.steps += 1;
        if stats.steps > self.0 {
            return Err(SimError::TooManySteps {
                t_s: t,
                max_steps: self.0,
            });
        }
        Ok(())
    }
}

pub(crate) fn check_finite<const N: usize>(y: &[f64; N], t: f64) -> Result<(), SimError> {
    if y.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SimError::NonFinite {
            t_s: t,
            what: "integrator state",
        })
    }
}

#[cfg(test)]
mod tests;

/// `y' = −y`: the workload of every benchmark's baseline (1000 RK4 steps of 1 ms), which
/// measures the integrator's own overhead so that benchmark figures can be given as ratios
/// on a shared, noisy machine (BENCHMARKS.md).
pub struct Decay;

impl OdeSystem<1> for Decay {
    fn rhs(&mut self, _t: f64, y: &[f64; 1]) -> [f64; 1] {
        [-y[0]]
    }
}
