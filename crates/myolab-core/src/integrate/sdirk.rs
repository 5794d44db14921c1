use super::{check_finite, for_each_substep, linalg, Integrator, OdeSystem, Stats};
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
/// iteration (the state is tiny), until the scaled update is below `newton_tol`. A stage
/// whose Newton iteration fails to converge within 12 iterations is solved again by a
/// damped Newton iteration with a line search ([`Sdirk2::stage_damped`]); a step that still
/// fails is retried as two half steps (at most 10 halvings). L-stability makes the step independent of the fast time scales
/// of a stiff system: the stick-insect D-line (mass 0.2 mg, damping) relaxes in about a
/// microsecond, and this method integrates it stably at 1 ms.
#[derive(Debug, Clone)]
pub struct Sdirk2 {
    max_step_s: f64,
    newton_tol: f64,
    stats: Stats,
}

/// The Newton update of a stage: solve `(I − γh J) dz = −r` for the stage residual `r`.
fn newton_direction<const N: usize>(j: &[[f64; N]; N], r: &[f64; N], gh: f64) -> Option<[f64; N]> {
    let mut a = [[0.0; N]; N];
    let mut g = [0.0; N];
    for row in 0..N {
        for c in 0..N {
            a[row][c] = -gh * j[row][c];
        }
        a[row][row] += 1.0;
        g[row] = -r[row];
    }
    linalg::solve(a, g)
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
            let mut r = [0.0; N];
            for i in 0..N {
                r[i] = z[i] - base[i] - gh * f[i];
            }
            let dz = newton_direction(&j, &r, gh)?;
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

    /// The stage solve when plain Newton fails: Newton with a backtracking line search on
    /// the scaled residual `max_i |z_i − base_i − γh f_i(z)| / (1 + |z_i|)` (Armijo with
    /// halvings down to 1/1024), up to 40 iterations. The models' right-hand sides have
    /// kinks (the force-velocity branches and the asymmetric damper meet at v = 0), where
    /// full Newton steps can cycle between branches; damping walks into the kink instead.
    fn stage_damped<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        base: &[f64; N],
        gh: f64,
        guess: [f64; N],
    ) -> Option<[f64; N]> {
        let resid = |z: &[f64; N], f: &[f64; N]| -> ([f64; N], f64) {
            let mut r = [0.0; N];
            let mut n: f64 = 0.0;
            for i in 0..N {
                r[i] = z[i] - base[i] - gh * f[i];
                n = n.max(r[i].abs() / (1.0 + z[i].abs()));
            }
            (r, n)
        };
        let mut z = guess;
        let (f, mut j) = sys.rhs_and_jacobian(t, &z);
        self.stats.rhs_evaluations += 1;
        self.stats.jacobian_evaluations += 1;
        let (mut r, mut rn) = resid(&z, &f);
        if !rn.is_finite() {
            return None;
        }
        for _ in 0..40 {
            self.stats.newton_iterations += 1;
            let dz = newton_direction(&j, &r, gh)?;
            let mut lam = 1.0;
            loop {
                let mut zt = z;
                for i in 0..N {
                    zt[i] += lam * dz[i];
                }
                let (ft, jt) = sys.rhs_and_jacobian(t, &zt);
                self.stats.rhs_evaluations += 1;
                self.stats.jacobian_evaluations += 1;
                let (rt, rtn) = resid(&zt, &ft);
                let last = lam < 1.0 / 1024.0;
                if !rtn.is_finite() && last {
                    return None; // no finite point along the Newton direction
                }
                if rtn.is_finite() && (rtn <= (1.0 - 1e-4 * lam) * rn || last) {
                    if !(rtn < rn) && rtn > self.newton_tol {
                        return None; // stalled: no step reduces the residual
                    }
                    let mut step: f64 = 0.0;
                    for i in 0..N {
                        step = step.max((lam * dz[i]).abs() / (1.0 + zt[i].abs()));
                    }
                    (z, j, r, rn) = (zt, jt, rt, rtn);
                    if step <= self.newton_tol || rn <= self.newton_tol * 1e-3 {
                        return Some(z);
                    }
                    break;
                }
                lam *= 0.5;
            }
        }
        None
    }

    /// One stage: plain Newton (the fast path, and the one every converging case takes),
    /// then the damped solve if it fails.
    fn solve_stage<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        base: &[f64; N],
        gh: f64,
        guess: [f64; N],
    ) -> Option<[f64; N]> {
        self.stage(sys, t, base, gh, guess)
            .or_else(|| self.stage_damped(sys, t, base, gh, guess))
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
            let z1 = self.solve_stage(sys, t + gh, y, gh, *y)?;
            let mut base = *y;
            let mut guess = *y;
            for i in 0..N {
                let k1 = (z1[i] - y[i]) / gh;
                base[i] += (1.0 - GAMMA) * h * k1;
                guess[i] += h * k1;
            }
            self.solve_stage(sys, t + h, &base, gh, guess)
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
        for_each_substep(t0, t1, self.max_step_s, |t, h| {
            *y = self.step(sys, t, y, h, 0)?;
            Ok(())
        })?;
        check_finite(y, t1)
    }
    fn stats(&self) -> Stats {
        self.stats
    }
}
