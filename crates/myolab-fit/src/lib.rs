//! # myolab-fit
//!
//! [`levenberg_marquardt`]: nonlinear least squares for the small problems of muscle-model
//! fitting (a few to a few tens of parameters, up to ~10⁵ residuals), with
//! - **bounds by reparametrisation**: a positive parameter is `p = exp(q)`, an interval
//!   parameter `p = lo + (hi − lo)/(1 + exp(−q))`; the search runs over unbounded `q`, so
//!   every trial point is feasible;
//! - **Marquardt's scaled damping** `(JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr`, λ divided by 3 after an
//!   accepted step and multiplied by 4 after a rejected one;
//! - **uncertainty** at the solution in the original parameters: covariance
//!   `s²·(J_pᵀJ_p)⁻¹` with `s² = Σr²/(m − n)`, standard errors and the correlation matrix;
//!   where runs of residuals had an estimated offset subtracted from their data (a resting
//!   baseline, [`Residuals::estimated_offsets`]), that offset's error too:
//!   `s²·[(JᵀJ)⁻¹ + Σ_g c_g c_gᵀ / n_g]`, `c_g = (JᵀJ)⁻¹ Σ_{i∈g} J_i`, for an offset that is
//!   the mean of `n_g` samples (the delta method, exact for a linear model when the model's
//!   own residuals over those samples sum to zero in every direction, as a model compared
//!   "above its own rest" does).
//!
//! The Jacobian is a forward difference unless the problem supplies one. The same algorithm
//! as Octave's `leasqr`, which Blümel et al. (2012) used, in its standard form (Marquardt
//! 1963; Press et al., *Numerical Recipes*, §15.5).

// Matrix code indexes like the formulas it implements.
#![allow(clippy::needless_range_loop)]

pub mod activation;
pub mod hill;
pub mod nnls;
pub mod trace;

use serde::Serialize;
use thiserror::Error;

/// A least-squares problem: residuals `r(p)` to be driven to zero in the squared sense.
/// `Sync`, so that the Jacobian's columns can be evaluated on several threads
/// ([`Options::threads`]).
pub trait Residuals: Sync {
    fn n_residuals(&self) -> usize;
    /// Fill `r` (length `n_residuals`) at parameters `p`.
    fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String>;
    /// Runs of residuals whose data had one estimated offset subtracted (a recording's
    /// resting baseline, the mean of its first samples), each with the number of samples
    /// that offset is the mean of. The offsets' errors move every residual of a run together,
    /// which the noise-only covariance does not see: with few rest samples and many others
    /// they dominate the standard errors of what sets force levels. Default: none.
    fn estimated_offsets(&self) -> Vec<(std::ops::Range<usize>, usize)> {
        Vec::new()
    }
}

/// Bounds of one parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Bound {
    Free,
    Positive,
    Interval(f64, f64),
}

impl Bound {
    fn to_internal(self, p: f64) -> f64 {
        match self {
            Bound::Free => p,
            Bound::Positive => p.ln(),
            Bound::Interval(lo, hi) => {
                let u = (p - lo) / (hi - lo);
                (u / (1.0 - u)).ln()
            }
        }
    }
    /// Parameter and `dp/dq` at internal value `q`.
    fn to_external(self, q: f64) -> (f64, f64) {
        match self {
            Bound::Free => (q, 1.0),
            Bound::Positive => {
                let e = q.exp();
                (e, e)
            }
            Bound::Interval(lo, hi) => {
                let s = 1.0 / (1.0 + (-q).exp());
                (lo + (hi - lo) * s, (hi - lo) * s * (1.0 - s))
            }
        }
    }
    fn admits(self, p: f64) -> bool {
        match self {
            Bound::Free => p.is_finite(),
            Bound::Positive => p.is_finite() && p > 0.0,
            Bound::Interval(lo, hi) => lo < hi && p > lo && p < hi,
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub struct Options {
    pub max_iterations: usize,
    /// Stop when the relative decrease of the cost is below this.
    pub ftol: f64,
    /// Stop when the relative step in the internal parameters is below this.
    pub xtol: f64,
    /// Relative step of the forward-difference Jacobian.
    pub fd_step: f64,
    /// Threads that evaluate the Jacobian's columns (each a full evaluation of the
    /// residuals) side by side: 1 (the default) for a fit that is itself one of many running
    /// in parallel (the studies' tasks), more for one large fit (characterize). The columns
    /// are the same whichever thread computes them, so the fit is too.
    pub threads: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            ftol: 1e-12,
            xtol: 1e-10,
            fd_step: 1e-7,
            threads: 1,
        }
    }
}

impl Options {
    /// These options with the Jacobian evaluated on every thread the machine offers: for
    /// a single large fit, not for fits that already run side by side.
    pub fn on_all_threads(self) -> Self {
        Self {
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            ..self
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum FitError {
    #[error("parameter {index}: initial value {value} is outside its bounds {bound:?}")]
    InitialOutOfBounds {
        index: usize,
        value: f64,
        bound: Bound,
    },
    #[error("{params} parameters but {bounds} bounds")]
    BoundsLength { params: usize, bounds: usize },
    #[error("the residuals could not be evaluated at the initial parameters: {0}")]
    Initial(String),
    #[error("the residuals are not finite at the initial parameters")]
    NonFinite,
    #[error("{residuals} residuals cannot determine {params} parameters")]
    Underdetermined { residuals: usize, params: usize },
}

/// The result of a fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fit {
    pub params: Vec<f64>,
    /// Standard errors: NaN for a parameter the residuals do not depend on (its Jacobian
    /// column vanishes; the others keep theirs), and for all when the rest of JᵀJ is singular.
    pub std_errors: Vec<f64>,
    pub correlation: Vec<Vec<f64>>,
    /// `Σ r²` at the solution.
    pub sum_squares: f64,
    /// `sqrt(Σ r² / m)`.
    pub rmse: f64,
    pub iterations: usize,
    pub converged: bool,
    pub reason: &'static str,
}

struct Internal<'a, P: Residuals + ?Sized> {
    problem: &'a P,
    bounds: &'a [Bound],
}

impl<P: Residuals + ?Sized> Internal<'_, P> {
    fn external(&self, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
        q.iter()
            .zip(self.bounds)
            .map(|(&q, b)| b.to_external(q))
            .unzip()
    }
    fn eval(&self, q: &[f64], r: &mut [f64]) -> Option<f64> {
        let (p, _) = self.external(q);
        self.problem.residuals(&p, r).ok()?;
        let s: f64 = r.iter().map(|x| x * x).sum();
        s.is_finite().then_some(s)
    }
    /// Jacobian with respect to the *external* parameters (row-major m × n), by forward
    /// differences in the external parameters.
    fn jacobian_p(&self, p: &[f64], r0: &[f64], h_rel: f64, threads: usize) -> Option<Vec<f64>> {
        let (m, n) = (r0.len(), p.len());
        // column k: (r(p + h_k e_k) − r(p)) / h_k
        let column = |k: usize| -> Option<Vec<f64>> {
            let h = h_rel * p[k].abs().max(1e-8);
            let mut pk = p.to_vec();
            pk[k] += h;
            let mut r1 = vec![0.0; m];
            self.problem.residuals(&pk, &mut r1).ok()?;
            Some(r1.iter().zip(r0).map(|(a, b)| (a - b) / h).collect())
        };
        let threads = threads.clamp(1, n.max(1));
        let columns: Vec<Option<Vec<f64>>> = if threads == 1 {
            (0..n).map(column).collect()
        } else {
            // thread t takes the columns t, t + threads, …
            let mut out: Vec<Option<Vec<f64>>> = vec![None; n];
            std::thread::scope(|scope| {
                let handles: Vec<_> = (0..threads)
                    .map(|t| {
                        let column = &column;
                        scope.spawn(move || {
                            (t..n)
                                .step_by(threads)
                                .map(|k| (k, column(k)))
                                .collect::<Vec<_>>()
                        })
                    })
                    .collect();
                for h in handles {
                    for (k, c) in h.join().expect("a Jacobian thread panicked") {
                        out[k] = c;
                    }
                }
            });
            out
        };
        let mut j = vec![0.0; m * n];
        for (k, c) in columns.into_iter().enumerate() {
            for (i, v) in c?.into_iter().enumerate() {
                j[i * n + k] = v;
            }
        }
        j.iter().all(|x| x.is_finite()).then_some(j)
    }
}

/// Minimise `Σ r(p)²` from `initial` within `bounds`.
pub fn levenberg_marquardt<P: Residuals + ?Sized>(
    problem: &P,
    initial: &[f64],
    bounds: &[Bound],
    opts: Options,
) -> Result<Fit, FitError> {
    levenberg_marquardt_observed(problem, initial, bounds, opts, &mut |_| {})
}

/// Where a running fit stands, told after each iteration ([`levenberg_marquardt_observed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// Iterations done (each one Jacobian and one or more trial steps).
    pub iteration: usize,
    /// The iteration limit ([`Options::max_iterations`]).
    pub max_iterations: usize,
    /// `√(cost / m)` at the current parameters.
    pub rmse: f64,
}

/// [`levenberg_marquardt`], telling `observe` where it stands after each iteration (for
/// progress reports; the fit is the same).
pub fn levenberg_marquardt_observed<P: Residuals + ?Sized>(
    problem: &P,
    initial: &[f64],
    bounds: &[Bound],
    opts: Options,
    observe: &mut dyn FnMut(Iteration),
) -> Result<Fit, FitError> {
    let n = initial.len();
    let m = problem.n_residuals();
    if bounds.len() != n {
        return Err(FitError::BoundsLength {
            params: n,
            bounds: bounds.len(),
        });
    }
    if m < n {
        return Err(FitError::Underdetermined {
            residuals: m,
            params: n,
        });
    }
    for (i, (&v, &b)) in initial.iter().zip(bounds).enumerate() {
        if !b.admits(v) {
            return Err(FitError::InitialOutOfBounds {
                index: i,
                value: v,
                bound: b,
            });
        }
    }
    let sys = Internal { problem, bounds };
    let mut q: Vec<f64> = initial
        .iter()
        .zip(bounds)
        .map(|(&p, b)| b.to_internal(p))
        .collect();
    let mut r = vec![0.0; m];
    problem
        .residuals(initial, &mut r)
        .map_err(FitError::Initial)?;
    let mut cost = r.iter().map(|x| x * x).sum::<f64>();
    if !cost.is_finite() {
        return Err(FitError::NonFinite);
    }
    let mut lambda = 1e-3;
    let mut reason = "iteration limit";
    let mut converged = false;
    let mut iterations = 0;
    let mut r_try = vec![0.0; m];
    'outer: while iterations < opts.max_iterations {
        if iterations > 0 {
            observe(Iteration {
                iteration: iterations,
                max_iterations: opts.max_iterations,
                rmse: (cost / m as f64).sqrt(),
            });
        }
        iterations += 1;
        let (p, dpdq) = sys.external(&q);
        let Some(jp) = sys.jacobian_p(&p, &r, opts.fd_step, opts.threads) else {
            reason = "Jacobian not finite";
            break;
        };
        // J_q = J_p · diag(dp/dq); normal equations
        let mut a = vec![vec![0.0; n]; n];
        let mut g = vec![0.0; n];
        for i in 0..m {
            for k in 0..n {
                let jk = jp[i * n + k] * dpdq[k];
                g[k] += jk * r[i];
                for l in 0..=k {
                    a[k][l] += jk * jp[i * n + l] * dpdq[l];
                }
            }
        }
        for k in 0..n {
            for l in 0..k {
                a[l][k] = a[k][l];
            }
        }
        if g.iter().all(|x| x.abs() < 1e-300) {
            converged = true;
            reason = "zero gradient";
            break;
        }
        loop {
            let mut damped = a.clone();
            for k in 0..n {
                damped[k][k] += lambda * a[k][k].max(1e-12);
            }
            let rhs: Vec<f64> = g.iter().map(|x| -x).collect();
            let Some(delta) = solve(damped, rhs) else {
                lambda *= 4.0;
                if lambda > 1e16 {
                    reason = "singular normal equations";
                    break 'outer;
                }
                continue;
            };
            let q_try: Vec<f64> = q.iter().zip(&delta).map(|(a, d)| a + d).collect();
            match sys.eval(&q_try, &mut r_try) {
                Some(c) if c < cost => {
                    let rel_f = (cost - c) / cost.max(1e-300);
                    let step = delta.iter().map(|d| d * d).sum::<f64>().sqrt();
                    let size = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                    q = q_try;
                    std::mem::swap(&mut r, &mut r_try);
                    cost = c;
                    lambda = (lambda / 3.0).max(1e-12);
                    if rel_f < opts.ftol {
                        converged = true;
                        reason = "relative cost change below ftol";
                        break 'outer;
                    }
                    if step < opts.xtol * (size + opts.xtol) {
                        converged = true;
                        reason = "step below xtol";
                        break 'outer;
                    }
                    break;
                }
                _ => {
                    lambda *= 4.0;
                    if lambda > 1e16 {
                        // no decrease possible along any damped direction: a minimum
                        converged = true;
                        reason = "no further decrease";
                        break 'outer;
                    }
                }
            }
        }
    }
    let (p, _) = sys.external(&q);
    let offsets = problem.estimated_offsets();
    let (std_errors, correlation) = uncertainty(
        &sys,
        &p,
        &r,
        (m, cost),
        &offsets,
        (opts.fd_step, opts.threads),
    );
    Ok(Fit {
        params: p,
        std_errors,
        correlation,
        sum_squares: cost,
        rmse: (cost / m as f64).sqrt(),
        iterations,
        converged,
        reason,
    })
}

fn uncertainty<P: Residuals + ?Sized>(
    sys: &Internal<'_, P>,
    p: &[f64],
    r: &[f64],
    (m, cost): (usize, f64),
    offsets: &[(std::ops::Range<usize>, usize)],
    (h, threads): (f64, usize),
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = p.len();
    let nan = (vec![f64::NAN; n], vec![vec![f64::NAN; n]; n]);
    let Some(jp) = sys.jacobian_p(p, r, h, threads) else {
        return nan;
    };
    // a parameter whose Jacobian column vanishes does not change the residuals: the data do
    // not determine it (its SE is NaN), and it is left out of the inversion so that the
    // others' uncertainties are still reported
    let norms: Vec<f64> = (0..n)
        .map(|k| {
            (0..m)
                .map(|i| jp[i * n + k] * jp[i * n + k])
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let largest = norms.iter().copied().fold(0.0, f64::max);
    let kept: Vec<usize> = (0..n)
        .filter(|&k| norms[k].is_finite() && norms[k] > 1e-12 * largest)
        .collect();
    if kept.is_empty() {
        return nan;
    }
    let nk = kept.len();
    let mut a = vec![vec![0.0; nk]; nk];
    for i in 0..m {
        for (kk, &k) in kept.iter().enumerate() {
            for (ll, &l) in kept.iter().enumerate() {
                a[kk][ll] += jp[i * n + k] * jp[i * n + l];
            }
        }
    }
    let Some(mut inv) = invert(a) else {
        return nan;
    };
    // each estimated offset δ_g (variance s²/n_g) shifts the solution by c_g·δ_g
    let mut added = Vec::with_capacity(offsets.len());
    for (run, n_g) in offsets {
        if *n_g == 0 || run.end > m {
            continue;
        }
        let sum: Vec<f64> = kept
            .iter()
            .map(|&k| run.clone().map(|i| jp[i * n + k]).sum())
            .collect();
        let c: Vec<f64> = (0..nk)
            .map(|kk| (0..nk).map(|ll| inv[kk][ll] * sum[ll]).sum())
            .collect();
        added.push((c, *n_g as f64));
    }
    for (c, n_g) in &added {
        for kk in 0..nk {
            for ll in 0..nk {
                inv[kk][ll] += c[kk] * c[ll] / n_g;
            }
        }
    }
    let s2 = if m > n {
        cost / (m - n) as f64
    } else {
        f64::NAN
    };
    let (mut se, mut corr) = nan;
    for (kk, &k) in kept.iter().enumerate() {
        se[k] = (s2 * inv[kk][kk]).sqrt();
        for (ll, &l) in kept.iter().enumerate() {
            corr[k][l] = inv[kk][ll] / (inv[kk][kk] * inv[ll][ll]).sqrt();
        }
    }
    (se, corr)
}

/// `x` with `A·x = b` for a small dense `A`, by Gaussian elimination with partial pivoting;
/// `None` when `A` is singular (a zero or non-finite pivot).
pub fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let piv = (c..n).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[piv][c].abs() < 1e-300 || !a[piv][c].is_finite() {
            return None;
        }
        a.swap(c, piv);
        b.swap(c, piv);
        for row in c + 1..n {
            let f = a[row][c] / a[c][c];
            for col in c..n {
                a[row][col] -= f * a[c][col];
            }
            b[row] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|col| a[row][col] * x[col]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

fn invert(a: Vec<Vec<f64>>) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut cols = Vec::with_capacity(n);
    for k in 0..n {
        let mut e = vec![0.0; n];
        e[k] = 1.0;
        cols.push(solve(a.clone(), e)?);
    }
    Some(
        (0..n)
            .map(|i| (0..n).map(|j| cols[j][i]).collect())
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two recordings of `F = a·x + b·x²` (x from 0 to 1) compared above rest: each
    /// recording's data minus the mean of its first `REST` samples, the model minus its own
    /// mean there. The rest lies where the model is not zero, so the baseline's error moves
    /// the estimates.
    struct AboveRest {
        data: Vec<Vec<f64>>,
        x: Vec<f64>,
    }
    const REST: usize = 10;

    impl AboveRest {
        fn model(&self, p: &[f64], k: usize) -> Vec<f64> {
            // the second recording at twice the scale: the two offsets act differently
            let scale = 1.0 + k as f64;
            let f: Vec<f64> = self
                .x
                .iter()
                .map(|x| scale * (p[0] * x + p[1] * x * x))
                .collect();
            let rest = f[..REST].iter().sum::<f64>() / REST as f64;
            f.iter().map(|v| v - rest).collect()
        }
    }

    impl Residuals for AboveRest {
        fn n_residuals(&self) -> usize {
            2 * self.x.len()
        }
        fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
            let n = self.x.len();
            for k in 0..2 {
                for (i, (m, d)) in self.model(p, k).iter().zip(&self.data[k]).enumerate() {
                    r[k * n + i] = m - d;
                }
            }
            Ok(())
        }
        fn estimated_offsets(&self) -> Vec<(std::ops::Range<usize>, usize)> {
            let n = self.x.len();
            vec![(0..n, REST), (n..2 * n, REST)]
        }
    }

    #[test]
    fn standard_errors_carry_the_error_of_an_estimated_baseline() {
        // Monte Carlo: 400 noisy data sets, the spread of the estimates against the reported
        // standard errors, with the baselines' error (as fitted) and without (as before)
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let n = 200;
        let x: Vec<f64> = (0..n).map(|i| 0.3 + i as f64 / n as f64).collect();
        let truth = [2.0, -1.0];
        let noise = Normal::new(0.0, 0.05).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let (mut est, mut se) = (vec![Vec::new(), Vec::new()], vec![0.0; 2]);
        let mut se_noise_only = [0.0; 2];
        let draws = 400;
        for _ in 0..draws {
            let mut data = Vec::new();
            for k in 0..2 {
                let scale = 1.0 + k as f64;
                let raw: Vec<f64> = x
                    .iter()
                    .map(|x| scale * (truth[0] * x + truth[1] * x * x) + noise.sample(&mut rng))
                    .collect();
                let b = raw[..REST].iter().sum::<f64>() / REST as f64;
                data.push(raw.iter().map(|v| v - b).collect());
            }
            let problem = AboveRest { data, x: x.clone() };
            let fit = levenberg_marquardt(
                &problem,
                &[1.0, 0.0],
                &[Bound::Free, Bound::Free],
                Options::default(),
            )
            .unwrap();
            let sys = Internal {
                problem: &problem,
                bounds: &[Bound::Free, Bound::Free],
            };
            let mut r = vec![0.0; 2 * n];
            problem.residuals(&fit.params, &mut r).unwrap();
            let (se0, _) = uncertainty(
                &sys,
                &fit.params,
                &r,
                (2 * n, fit.sum_squares),
                &[],
                (1e-7, 1),
            );
            for k in 0..2 {
                est[k].push(fit.params[k]);
                se[k] += fit.std_errors[k] / draws as f64;
                se_noise_only[k] += se0[k] / draws as f64;
            }
        }
        for k in 0..2 {
            let mean = est[k].iter().sum::<f64>() / draws as f64;
            let sd = (est[k].iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (draws - 1) as f64)
                .sqrt();
            // the SD of a sample SD of 400 is about 3.5 % of it
            assert!(
                (se[k] / sd - 1.0).abs() < 0.12,
                "p{k}: SE {} against SD {sd}",
                se[k]
            );
            assert!(
                se_noise_only[k] < 0.8 * sd,
                "p{k}: noise-only SE {} against SD {sd}",
                se_noise_only[k]
            );
            println!(
                "p{k}: SD {sd:.5}, SE {:.5}, noise-only SE {:.5}",
                se[k], se_noise_only[k]
            );
        }
    }

    #[test]
    fn reparametrisation_round_trips() {
        for b in [Bound::Free, Bound::Positive, Bound::Interval(0.9, 1.0)] {
            for p in [0.95, 0.9999, 0.91] {
                let (back, d) = b.to_external(b.to_internal(p));
                assert!((back - p).abs() < 1e-12, "{b:?} {p}");
                let q = b.to_internal(p);
                let fd = (b.to_external(q + 1e-7).0 - b.to_external(q - 1e-7).0) / 2e-7;
                assert!((fd - d).abs() < 1e-6 * d.abs().max(1e-3));
            }
        }
    }

    #[test]
    fn rosenbrock_converges() {
        struct Rosen;
        impl Residuals for Rosen {
            fn n_residuals(&self) -> usize {
                2
            }
            fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
                r[0] = 10.0 * (p[1] - p[0] * p[0]);
                r[1] = 1.0 - p[0];
                Ok(())
            }
        }
        let f = levenberg_marquardt(
            &Rosen,
            &[-1.2, 1.0],
            &[Bound::Free, Bound::Free],
            Options::default(),
        )
        .unwrap();
        assert!(f.converged, "{}", f.reason);
        assert!(
            (f.params[0] - 1.0).abs() < 1e-6 && (f.params[1] - 1.0).abs() < 1e-6,
            "{:?}",
            f.params
        );
    }

    #[test]
    fn the_jacobian_on_several_threads_gives_the_same_fit_bit_for_bit() {
        // three parameters on 1, 2, 3 and 8 threads (more threads than columns: clamped)
        struct Exp3;
        impl Residuals for Exp3 {
            fn n_residuals(&self) -> usize {
                50
            }
            fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
                for (i, ri) in r.iter_mut().enumerate() {
                    let t = i as f64 / 10.0;
                    let y = 2.0 * (-0.7 * t).exp() + 0.3 + 0.01 * (i as f64 * 1.3).sin();
                    *ri = p[0] * (-p[1] * t).exp() + p[2] - y;
                }
                Ok(())
            }
        }
        let run = |threads| {
            levenberg_marquardt(
                &Exp3,
                &[1.0, 0.2, 0.0],
                &[Bound::Positive, Bound::Positive, Bound::Free],
                Options {
                    threads,
                    ..Options::default()
                },
            )
            .unwrap()
        };
        let one = run(1);
        assert!(
            one.converged && (one.params[1] - 0.7).abs() < 0.01,
            "{one:?}"
        );
        for threads in [2, 3, 8] {
            assert_eq!(run(threads), one, "{threads} threads");
        }
    }

    #[test]
    fn bad_starts_are_refused() {
        struct One;
        impl Residuals for One {
            fn n_residuals(&self) -> usize {
                1
            }
            fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
                r[0] = p[0];
                Ok(())
            }
        }
        assert!(matches!(
            levenberg_marquardt(&One, &[-1.0], &[Bound::Positive], Options::default()),
            Err(FitError::InitialOutOfBounds { index: 0, .. })
        ));
        assert!(matches!(
            levenberg_marquardt(
                &One,
                &[1.0, 1.0],
                &[Bound::Free, Bound::Free],
                Options::default()
            ),
            Err(FitError::Underdetermined { .. })
        ));
    }

    #[test]
    fn a_parameter_the_residuals_ignore_gets_nan_and_the_others_keep_their_errors() {
        // y = a·x + noise-free offsets; `b` never enters the residuals
        struct Line;
        impl Residuals for Line {
            fn n_residuals(&self) -> usize {
                20
            }
            fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
                for (i, ri) in r.iter_mut().enumerate() {
                    let x = i as f64;
                    // a small deterministic misfit so that s² > 0
                    let y = 2.0 * x + if i % 2 == 0 { 0.1 } else { -0.1 };
                    *ri = p[0] * x - y;
                }
                Ok(())
            }
        }
        let f = levenberg_marquardt(
            &Line,
            &[1.0, 5.0],
            &[Bound::Free, Bound::Free],
            Options::default(),
        )
        .unwrap();
        assert!((f.params[0] - 2.0).abs() < 1e-3, "{:?}", f.params);
        assert!(f.std_errors[1].is_nan(), "{:?}", f.std_errors);
        // the slope's SE is that of a one-parameter fit: s/sqrt(Σx²), s² = Σr²/(m − n)
        let sxx: f64 = (0..20).map(|i| (i * i) as f64).sum();
        let s2 = f.sum_squares / (20.0 - 2.0);
        let expected = (s2 / sxx).sqrt();
        assert!(
            (f.std_errors[0] - expected).abs() < 1e-6 * expected,
            "{} vs {expected}",
            f.std_errors[0]
        );
        assert_eq!(f.correlation[0][0], 1.0);
        assert!(f.correlation[0][1].is_nan());
    }
}
