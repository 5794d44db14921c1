use super::{check_finite, linalg, substeps, Integrator, OdeSystem, Stats};
use crate::{positive, ParamError, SimError};

/// γ of Alexander's two-stage SDIRK method, `1 − 1/√2`.
const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// Alexander's two-stage, second-order, L-stable, stiffly accurate SDIRK method
/// (Alexander 1977, SIAM J Numer Anal 14:1006), with a fixed step of at most `max_step_s`:
///
/// ```text
/// z1 = y + γh·f(t + γh, z1)
/// z2 = y + (1 − γ)h·k1 + γh·f(t + h, z2),     k1 = (z1 − y)/(γh)
/// y_{n+1} = z2
/// ```
///
/// Each stage is solved by Newton's method with the system's Jacobian, re-evaluated every
/// iteration (the state is tiny), until the scaled update is below `newton_tol`. A step whose
/// Newton iteration fails to converge within 12 iterations is retried as two half steps
/// (at most 10 halvings). L-stability makes the step independent of the fast time scales
/// of a stiff system: the stick-insect D-line (mass 0.2 mg, damping) relaxes in about a
/// microsecond, and this method integrates it stably at 1 ms.
#[derive(Debug, Clone)]
pub struct Sdirk2 {
    max_step_s: f64,
    newton_tol: f64,
    stats: Stats,
}

impl Sdirk2 {
    pub fn new(max_step_s: f64, newton_tol: f64) -> Result<Self, ParamError> {
        Ok(Self {
            max_step_s: positive("step_s", max_step_s)?,
            newton_tol: positive("newton_tol", newton_tol)?,
            stats: Stats::default(),
        })
    }

    fn stage<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        base: &[f64; N],
        gh: f64,
        guess: [f64; N],
    ) -> Option<[f64; N]> {
        let mut z = guess;
        for _ in 0..12 {
            let (f, j) = sys.rhs_and_jacobian(t, &z);
            self.stats.rhs_evaluations += 1;
            self.stats.jacobian_evaluations += 1;
            self.stats.newton_iterations += 1;
            let mut a = [[0.0; N]; N];
            let mut g = [0.0; N];
            for r in 0..N {
                for c in 0..N {
                    a[r][c] = -gh * j[r][c];
                }
                a[r][r] += 1.0;
                g[r] = -(z[r] - base[r] - gh * f[r]);
            }
            let dz = linalg::solve(a, g)?;
            let mut norm: f64 = 0.0;
            for i in 0..N {
                z[i] += dz[i];
                norm = norm.max(dz[i].abs() / (1.0 + z[i].abs()));
            }
            if !norm.is_finite() {
                return None;
            }
            if norm <= self.newton_tol {
                return Some(z);
            }
        }
        None
    }

    fn step<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64; N],
        h: f64,
        depth: u32,
    ) -> Result<[f64; N], SimError> {
        let gh = GAMMA * h;
        let attempt = (|| {
            let z1 = self.stage(sys, t + gh, y, gh, *y)?;
            let mut base = *y;
            let mut guess = *y;
            for i in 0..N {
                let k1 = (z1[i] - y[i]) / gh;
                base[i] += (1.0 - GAMMA) * h * k1;
                guess[i] += h * k1;
            }
            self.stage(sys, t + h, &base, gh, guess)
        })();
        match attempt {
            Some(z2) => {
                self.stats.steps += 1;
                Ok(z2)
            }
            None if depth < 10 => {
                self.stats.rejected_steps += 1;
                let mid = self.step(sys, t, y, 0.5 * h, depth + 1)?;
                self.step(sys, t + 0.5 * h, &mid, 0.5 * h, depth + 1)
            }
            None => Err(SimError::NewtonFailed { t_s: t }),
        }
    }
}

impl<const N: usize> Integrator<N> for Sdirk2 {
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
        let (n, h) = substeps(t0, t1, self.max_step_s);
        for k in 0..n {
            let t = t0 + k as f64 * h;
            // the last step ends exactly at t1 (see step_end)
            let h_k = super::step_end(t0, t1, h, k, n) - t;
            *y = self.step(sys, t, y, h_k, 0)?;
        }
        check_finite(y, t1)
    }
    fn stats(&self) -> Stats {
        self.stats
    }
}
