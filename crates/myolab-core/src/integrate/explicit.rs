use super::{check_finite, step_end, substeps, Integrator, OdeSystem, Stats};
use crate::{positive, ParamError, SimError};

/// Classical fourth-order Runge-Kutta with a fixed step (at most `max_step_s`), as used by
/// Perreault, Heckman & Sandercock.
#[derive(Debug, Clone)]
pub struct Rk4 {
    max_step_s: f64,
    stats: Stats,
}

impl Rk4 {
    pub fn new(max_step_s: f64) -> Result<Self, ParamError> {
        Ok(Self {
            max_step_s: positive("step_s", max_step_s)?,
            stats: Stats::default(),
        })
    }
}

#[inline]
fn axpy<const N: usize>(y: &[f64; N], h: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] += h * k[i];
    }
    out
}

/// Cover `[t0, t1]` with equal steps of at most `max_step`; `step(sys, t, t_end, h, y)`
/// advances one of them with `evals` right-hand-side calls.
fn advance_fixed<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    (t0, t1): (f64, f64),
    y: &mut [f64; N],
    max_step: f64,
    (stats, evals): (&mut Stats, u64),
    mut step: impl FnMut(&mut S, f64, f64, f64, &mut [f64; N]),
) -> Result<(), SimError> {
    let (n, h) = substeps(t0, t1, max_step);
    for k in 0..n {
        step(sys, t0 + k as f64 * h, step_end(t0, t1, h, k, n), h, y);
    }
    stats.steps += n as u64;
    stats.rhs_evaluations += evals * n as u64;
    check_finite(y, t1)
}

impl<const N: usize> Integrator<N> for Rk4 {
    fn half_step(&self) -> Option<Self> {
        Some(Self {
            max_step_s: 0.5 * self.max_step_s,
            stats: Stats::default(),
        })
    }
    fn stability_limit(&self) -> Option<f64> {
        Some(2.785)
    }
    fn fixed_step_s(&self) -> Option<f64> {
        Some(self.max_step_s)
    }
    fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
    ) -> Result<(), SimError> {
        advance_fixed(
            sys,
            (t0, t1),
            y,
            self.max_step_s,
            (&mut self.stats, 4),
            |sys, t, t_end, h, y| {
                let k1 = sys.rhs(t, y);
                let k2 = sys.rhs(t + 0.5 * h, &axpy(y, 0.5 * h, &k1));
                let k3 = sys.rhs(t + 0.5 * h, &axpy(y, 0.5 * h, &k2));
                let k4 = sys.rhs(t_end, &axpy(y, h, &k3));
                for i in 0..N {
                    y[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                }
            },
        )
    }
    fn stats(&self) -> Stats {
        self.stats
    }
}

/// "Improved Euler" with the Runge-Kutta 2 correction (Heun's method), as used by Blümel
/// et al. (2012, section 2.6): predictor `y* = y + h·f(t, y)`, corrector
/// `y' = y + h/2·(f(t, y) + f(t + h, y*))`. Second order, explicit, fixed step.
#[derive(Debug, Clone)]
pub struct Heun {
    max_step_s: f64,
    stats: Stats,
}

impl Heun {
    pub fn new(max_step_s: f64) -> Result<Self, ParamError> {
        Ok(Self {
            max_step_s: positive("step_s", max_step_s)?,
            stats: Stats::default(),
        })
    }
}

impl<const N: usize> Integrator<N> for Heun {
    fn half_step(&self) -> Option<Self> {
        Some(Self {
            max_step_s: 0.5 * self.max_step_s,
            stats: Stats::default(),
        })
    }
    fn stability_limit(&self) -> Option<f64> {
        Some(2.0)
    }
    fn fixed_step_s(&self) -> Option<f64> {
        Some(self.max_step_s)
    }
    fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
    ) -> Result<(), SimError> {
        advance_fixed(
            sys,
            (t0, t1),
            y,
            self.max_step_s,
            (&mut self.stats, 2),
            |sys, t, t_end, h, y| {
                let k1 = sys.rhs(t, y);
                let k2 = sys.rhs(t_end, &axpy(y, h, &k1));
                for i in 0..N {
                    y[i] += 0.5 * h * (k1[i] + k2[i]);
                }
            },
        )
    }
    fn stats(&self) -> Stats {
        self.stats
    }
}
