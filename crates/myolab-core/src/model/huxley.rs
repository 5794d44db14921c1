//! A virtual muscle that is not a Hill model: Huxley's (1957) two-state cross-bridge model
//! on a grid of bond displacements, with spike-driven calcium activation, sarcomere overlap,
//! a parallel elastic element and the cat-soleus series tendon.
//!
//! ```text
//! bonds:      ∂n/∂t + u·∂n/∂x = f(x)·(α_eff − n) − g(x)·n          x in units of h = 10 nm
//! rates:      f(x) = f1·x            0 ≤ x ≤ 1,  else 0              [1/s]
//!             g(x) = g2              x < 0
//!                  = g1·x            0 ≤ x ≤ 1
//!                  = g1·x + g3·(x−1) x > 1    (g3: fast detachment of over-stretched bonds)
//! sliding:    u = v_f · s0/(h·l_opt)   [h/s], v_f fibre velocity (mm/s, lengthening > 0),
//!             s0 = half-sarcomere length at l_opt
//! force:      F_cb = F_max · M1/M1*,  M1 = ∫ x·n dx,  M1* = ∫ x·n dx at α_eff = 1 isometric
//! calcium:    dc/dt = −c/τ_c, c → c + 1 at every spike of a motor unit (per unit)
//! activation: α_u = c_u^m / (c_u^m + k^m) (cooperative binding), α = Σ_u w_u·α_u
//! overlap:    α_eff = α · max(0, 1 − ((L_f/l_opt − 1)/w)²)
//! tendon:     F_T = F_max·F_SE((L_MT − L_f·cos θ − L_s)/L_s)   (the cat preset's tendon)
//! balance:    F_T = (F_cb + F_PE(L_f))·cos θ
//! ```
//!
//! The balance is kept by solving for the fibre velocity that makes its time derivative
//! `−G/τ_b` (`G = F_T − (F_cb + F_PE)·cos θ`, Baumgarte stabilisation with `τ_b` = 1 ms):
//! `dF_cb/dt = F_max/M1*·(∫x·(f(α_eff − n) − g·n)dx + u·M0)`, `M0 = ∫ n dx`, so the velocity
//! is explicit. Numerics (convergence measured in the tests): operator splitting per step of
//! `dt`. Transport is **exact**: every bond moves with the same `u`, so the grid moves
//! rigidly with the filaments (cell centres `x_i + s(t)`, `s = ∫u dt`), and when the offset
//! passes half a cell the array is shifted by one cell (bonds leaving the window [−2, 4] h
//! are dropped: `g2` and `g3` have detached them by then). What remains is the cell-wise
//! evaluation of the rates, which jump at x = 0 and x = 1, and the splitting in time: halving
//! `dx` and `dt` together reduces the RMS force error at least at first order (test), and the
//! default grid (0.02 h, 50 µs) is within 1 % of F_max of a 16× finer one on a ±4 mm, 5 Hz
//! sine during a tetanus. The reaction is solved exactly per cell at the cell's
//! current position, `n ← α_eff·φ + (n − α_eff·φ)·exp(−(f + g)·dt)`, `φ = f/(f + g)`; the
//! fibre length by explicit Euler. Because the bond equation is linear in `n` with source `α_eff·f`, and all
//! fibres share one velocity, a pool of motor units is exactly one population driven by the
//! weighted sum of the units' activations.
//!
//! Sources: Huxley AF (1957) Prog Biophys 7:255 (rates, bond force); the over-stretch
//! detachment `g3` as in Zahalak (1981) Math Biosci 55:89; calcium with cooperative binding
//! as in Zahalak & Ma (1990) J Biomech Eng 112:52 (one compartment here). Values are myolab
//! choices for a slow muscle (cat soleus), documented in `docs/models.md` §10.

use crate::element::elastic::{PiecewiseExponentialSpring, SlackExponentialSpring};
use crate::element::Elastic;
use crate::signal::LengthProgram;
use crate::trace::Trace;
use crate::{positive, ParamError, SimError};
use serde::{Deserialize, Serialize};

/// Parameters of [`Huxley`]; units in the names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HuxleyParams {
    pub f_max_n: f64,
    pub l_opt_mm: f64,
    pub tendon_slack_mm: f64,
    pub pennation_deg: f64,
    pub tendon_strain_at_fmax: f64,
    pub tendon_k_toe: f64,
    /// Half-sarcomere length at `l_opt` (nm).
    pub half_sarcomere_nm: f64,
    pub f1_per_s: f64,
    pub g1_per_s: f64,
    pub g2_per_s: f64,
    pub g3_per_s: f64,
    pub calcium_tau_s: f64,
    pub calcium_half: f64,
    pub calcium_hill: f64,
    /// Width of the overlap parabola (in `l_opt`).
    pub overlap_width: f64,
    pub pe_scale: f64,
    pub pe_shape: f64,
    /// Grid spacing (h) and time step (s).
    pub dx_h: f64,
    pub dt_s: f64,
}

impl Default for HuxleyParams {
    fn default() -> Self {
        let cat = super::presets::cat_soleus();
        Self {
            f_max_n: 25.0,
            l_opt_mm: cat.l_opt_mm,
            tendon_slack_mm: cat.tendon_slack_mm,
            pennation_deg: cat.pennation_deg,
            tendon_strain_at_fmax: cat.tendon_strain_at_fmax,
            tendon_k_toe: cat.tendon_k_toe,
            half_sarcomere_nm: 1250.0,
            f1_per_s: 120.0,
            g1_per_s: 24.0,
            g2_per_s: 580.0,
            g3_per_s: 240.0,
            calcium_tau_s: 0.045,
            calcium_half: 1.2,
            calcium_hill: 2.5,
            overlap_width: 0.7,
            pe_scale: 0.03,
            pe_shape: 7.0,
            dx_h: 0.02,
            dt_s: 5e-5,
        }
    }
}

const X_MIN: f64 = -2.0;
const X_MAX: f64 = 4.0;
const TAU_BALANCE_S: f64 = 1e-3;

/// The Huxley muscle, built.
#[derive(Debug, Clone)]
pub struct Huxley {
    p: HuxleyParams,
    x: Vec<f64>,
    m1_star: f64,
    tendon: PiecewiseExponentialSpring,
    pe: SlackExponentialSpring,
    cos_theta: f64,
    /// `u` per unit fibre velocity: s0/(h·l_opt), h per mm.
    u_per_v: f64,
}

/// Move the bond distribution by `k` cells (towards higher `x` for `k > 0`): bonds that
/// leave the grid are lost (the grid spans −2h to 4h, where none survive), cells that enter
/// it are empty.
fn shift_cells(n: &mut [f64], k: isize) {
    let m = k.unsigned_abs().min(n.len());
    if k > 0 {
        n.rotate_right(m);
        n[..m].fill(0.0);
    } else if k < 0 {
        n.rotate_left(m);
        let len = n.len();
        n[len - m..].fill(0.0);
    }
}

/// [`Huxley::decay_tables`].
struct DecayTables {
    /// `x < 0`: `exp(−g2·dt)`, the same for every cell.
    below: f64,
    /// `0 ≤ x ≤ 1`: `exp(−(f1 + g1)·x_i·dt)`.
    mid: Vec<f64>,
    /// `x > 1`: `exp(−((g1 + g3)·x_i − g3)·dt)`.
    above: Vec<f64>,
    k_mid_dt: f64,
    k_hi_dt: f64,
}

impl DecayTables {
    /// The per-step factors of the two `x`-dependent branches at grid offset `offset`.
    fn at_offset(&self, offset: f64) -> (f64, f64) {
        (
            (-self.k_mid_dt * offset).exp(),
            (-self.k_hi_dt * offset).exp(),
        )
    }

    /// Cell `i`'s factor, its displacement `x_i + offset` being `x` (the branch tests are
    /// those of [`Huxley::rates`]).
    #[inline]
    fn factor(&self, i: usize, x: f64, (s_mid, s_hi): (f64, f64)) -> f64 {
        if x < 0.0 {
            self.below
        } else if x <= 1.0 {
            self.mid[i] * s_mid
        } else {
            self.above[i] * s_hi
        }
    }
}

/// Stimulation of a pool of motor units: each unit's spike times and weight (fraction of
/// fibres; the weights should sum to 1 for a fully recruited muscle).
#[derive(Debug, Clone, PartialEq)]
pub struct Pool {
    pub units: Vec<(f64, Vec<f64>)>,
}

impl Pool {
    /// All fibres stimulated together (electrical nerve stimulation).
    pub fn single(spikes: Vec<f64>) -> Self {
        Self {
            units: vec![(1.0, spikes)],
        }
    }
}

impl Huxley {
    pub fn new(p: HuxleyParams) -> Result<Self, ParamError> {
        for (name, v) in [
            ("f_max_n", p.f_max_n),
            ("l_opt_mm", p.l_opt_mm),
            ("tendon_slack_mm", p.tendon_slack_mm),
            ("half_sarcomere_nm", p.half_sarcomere_nm),
            ("f1_per_s", p.f1_per_s),
            ("g1_per_s", p.g1_per_s),
            ("g2_per_s", p.g2_per_s),
            ("calcium_tau_s", p.calcium_tau_s),
            ("calcium_half", p.calcium_half),
            ("calcium_hill", p.calcium_hill),
            ("overlap_width", p.overlap_width),
            ("dx_h", p.dx_h),
            ("dt_s", p.dt_s),
        ] {
            positive(name, v)?;
        }
        crate::non_negative("g3_per_s", p.g3_per_s)?;
        if p.dx_h > 0.25 {
            return Err(ParamError::new(
                "dx_h",
                p.dx_h,
                "must be <= 0.25 h to resolve the attachment range",
            ));
        }
        // the grid is sized before it is allocated (docs/reliability.md)
        let n = crate::limits::signal_points("dx_h", p.dx_h, ((X_MAX - X_MIN) / p.dx_h).round())?;
        let dx = (X_MAX - X_MIN) / n as f64;
        let x: Vec<f64> = (0..n).map(|i| X_MIN + (i as f64 + 0.5) * dx).collect();
        // isometric bonds at α_eff = 1: n = f/(f + g) on [0, 1]
        let m1_star: f64 = x
            .iter()
            .filter(|&&x| (0.0..=1.0).contains(&x))
            .map(|&x| x * p.f1_per_s * x / ((p.f1_per_s + p.g1_per_s) * x) * dx)
            .sum();
        Ok(Self {
            tendon: PiecewiseExponentialSpring::new(p.tendon_strain_at_fmax, p.tendon_k_toe)?,
            pe: SlackExponentialSpring::new(p.pe_scale, p.pe_shape)?,
            cos_theta: p.pennation_deg.to_radians().cos(),
            u_per_v: p.half_sarcomere_nm / (10.0 * p.l_opt_mm),
            p,
            x,
            m1_star,
        })
    }

    pub fn params(&self) -> &HuxleyParams {
        &self.p
    }

    /// Attachment and detachment rates (1/s) at bond displacement `x` (h).
    fn rates(&self, x: f64) -> (f64, f64) {
        let p = &self.p;
        if x < 0.0 {
            (0.0, p.g2_per_s)
        } else if x <= 1.0 {
            (p.f1_per_s * x, p.g1_per_s * x)
        } else {
            (0.0, p.g1_per_s * x + p.g3_per_s * (x - 1.0))
        }
    }

    /// The decay factors `exp(−(f + g)(x_i + offset)·dt)` of every cell, factorised: on each
    /// branch of [`Self::rates`] the rate sum is linear in `x`, so the factor is a per-cell
    /// table times one exponential per step and branch (two per step instead of one per
    /// cell; equal to the direct exponential to rounding, tested).
    fn decay_tables(&self, dt: f64) -> DecayTables {
        let p = &self.p;
        let (k_mid, k_hi) = (p.f1_per_s + p.g1_per_s, p.g1_per_s + p.g3_per_s);
        DecayTables {
            below: (-p.g2_per_s * dt).exp(),
            mid: self.x.iter().map(|&x| (-k_mid * x * dt).exp()).collect(),
            above: self
                .x
                .iter()
                .map(|&x| (-(k_hi * x - p.g3_per_s) * dt).exp())
                .collect(),
            k_mid_dt: k_mid * dt,
            k_hi_dt: k_hi * dt,
        }
    }

    fn dx(&self) -> f64 {
        (X_MAX - X_MIN) / self.x.len() as f64
    }

    /// Sarcomere overlap factor at fibre length `l_f` (mm).
    pub fn overlap(&self, l_f: f64) -> f64 {
        let z = (l_f / self.p.l_opt_mm - 1.0) / self.p.overlap_width;
        (1.0 - z * z).max(0.0)
    }

    /// Activation of one unit at calcium level `c`.
    pub fn activation_of_calcium(&self, c: f64) -> f64 {
        let cm = c.max(0.0).powf(self.p.calcium_hill);
        cm / (cm + self.p.calcium_half.powf(self.p.calcium_hill))
    }

    /// Tendon force (N) and stiffness (N/mm) at tendon length `l_t` (mm).
    fn tendon_force(&self, l_t: f64) -> (f64, f64) {
        let ls = self.p.tendon_slack_mm;
        let e = self.tendon.elastic_force((l_t - ls) / ls);
        (e.value * self.p.f_max_n, e.slope * self.p.f_max_n / ls)
    }

    /// Parallel force (N) and stiffness (N/mm) at fibre length `l_f`.
    fn parallel(&self, l_f: f64) -> (f64, f64) {
        let e = self.pe.elastic_force(l_f / self.p.l_opt_mm - 1.0);
        (
            e.value * self.p.f_max_n,
            e.slope * self.p.f_max_n / self.p.l_opt_mm,
        )
    }

    /// Simulate under a muscle-tendon length program and a stimulated pool, from rest
    /// (no bonds, no calcium) with the fibre at its passive balance. Output columns:
    /// `time_s, length_mm, force_N, activation, fibre_length_mm, fibre_velocity_mm_per_s,
    /// attached` (fraction of sites bound, `M0`).
    pub fn simulate(
        &self,
        length: &LengthProgram,
        pool: &Pool,
        duration_s: f64,
        output_rate_hz: f64,
    ) -> Result<Trace, SimError> {
        crate::limits::output_samples(duration_s, output_rate_hz)?;
        // every step updates the whole grid: the work is steps × grid points
        crate::limits::count(
            "dt_s",
            self.p.dt_s,
            duration_s / self.p.dt_s * self.x.len() as f64,
            crate::limits::MAX_FIXED_STEPS * 10.0,
            "gives more than 2e9 grid updates over the duration (docs/reliability.md)",
        )?;
        let p = &self.p;
        let dt = p.dt_s;
        let dx = self.dx();
        let nc = self.x.len();
        let mut n = vec![0.0; nc];
        let mut rates = vec![(0.0, 0.0); nc];
        let mut offset = 0.0;
        // passive balance: tendon force = PE force (bisection on the fibre length)
        let l_mt0 = length.eval(0.0).0;
        let mut l_f = {
            let g = |l: f64| {
                self.tendon_force(l_mt0 - l * self.cos_theta).0
                    - self.parallel(l).0 * self.cos_theta
            };
            let (mut lo, mut hi) = (
                0.2 * p.l_opt_mm,
                (l_mt0 - p.tendon_slack_mm) / self.cos_theta,
            );
            if hi.is_nan() || hi <= lo {
                return Err(SimError::NoEquilibrium { length_mm: l_mt0 });
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if g(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let mut calcium = vec![0.0; pool.units.len()];
        let mut next_spike = vec![0usize; pool.units.len()];
        let names = [
            "time_s",
            "length_mm",
            "force_N",
            "activation",
            "fibre_length_mm",
            "fibre_velocity_mm_per_s",
            "attached",
        ];
        let n_out = (duration_s * output_rate_hz + 1e-9).floor() as usize + 1;
        let mut trace = Trace::with_capacity(names.iter().map(|s| s.to_string()).collect(), n_out);
        let steps = (duration_s / dt).round() as usize;
        let out_every = 1.0 / output_rate_hz;
        let mut next_out = 0usize;
        let decay_c = (-dt / p.calcium_tau_s).exp();
        let decay = self.decay_tables(dt);
        let mut v_f = 0.0;
        for step in 0..=steps {
            let t = step as f64 * dt;
            // activation at t (spikes up to t included)
            let mut alpha = 0.0;
            for (u, (w, spikes)) in pool.units.iter().enumerate() {
                while next_spike[u] < spikes.len() && spikes[next_spike[u]] <= t + 0.5 * dt {
                    calcium[u] += 1.0;
                    next_spike[u] += 1;
                }
                alpha += w * self.activation_of_calcium(calcium[u]);
            }
            let (l_mt, v_mt) = length.eval(t);
            // the bond moments in one pass (the same sums, in the same order)
            let (s0, s1) = n.iter().zip(&self.x).fold((0.0, 0.0), |(s0, s1), (n, x)| {
                (s0 + n, s1 + n * (x + offset))
            });
            let (m0, m1) = (s0 * dx, s1 * dx);
            let f_cb = p.f_max_n * m1 / self.m1_star;
            let (f_pe, k_pe) = self.parallel(l_f);
            let (f_t, k_t) = self.tendon_force(l_mt - l_f * self.cos_theta);
            if next_out < n_out && t + 1e-12 >= next_out as f64 * out_every {
                trace.push_row(&[t, l_mt, f_t, alpha, l_f, v_f, m0]);
                next_out += 1;
            }
            if step == steps {
                break;
            }
            let a_eff = alpha * self.overlap(l_f);
            // the rates at the current positions and ∫ x·(f(α_eff − n) − g n) dx, in one pass
            let mut r = 0.0;
            for ((rt, &x), &ni) in rates.iter_mut().zip(&self.x).zip(&n) {
                let xs = x + offset;
                *rt = self.rates(xs);
                r += xs * (rt.0 * (a_eff - ni) - rt.1 * ni);
            }
            let r = r * dx;
            let gap = f_t - (f_cb + f_pe) * self.cos_theta;
            let c = self.u_per_v;
            let num =
                k_t * v_mt - self.cos_theta * p.f_max_n * r / self.m1_star + gap / TAU_BALANCE_S;
            let den = k_t * self.cos_theta
                + self.cos_theta * (p.f_max_n * c * m0 / self.m1_star + k_pe)
                + 1e-6;
            v_f = num / den;
            if !v_f.is_finite() {
                return Err(SimError::NonFinite {
                    t_s: t,
                    what: "fibre velocity",
                });
            }
            // reaction at the current positions, exact per cell
            let step_factors = decay.at_offset(offset);
            for i in 0..nc {
                let (f, g) = rates[i];
                let k = f + g;
                if k > 0.0 {
                    let eq = a_eff * f / k;
                    let e = decay.factor(i, self.x[i] + offset, step_factors);
                    n[i] = eq + (n[i] - eq) * e;
                }
            }
            // exact transport: the grid moves with the filaments, by whole cells once the
            // offset passes half a cell (counted first, then one shift: a fast stretch moves
            // many cells per step, and shifting one cell at a time cost 75 % of the run)
            offset += v_f * c * dt;
            let (mut right, mut left) = (0usize, 0usize);
            while offset >= 0.5 * dx {
                right += 1;
                offset -= dx;
            }
            while offset < -0.5 * dx {
                left += 1;
                offset += dx;
            }
            shift_cells(&mut n, right as isize - left as isize);
            for c in calcium.iter_mut() {
                *c *= decay_c;
            }
            l_f += v_f * dt;
        }
        Ok(trace)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iso(m: &Huxley, rate: f64, dur: f64) -> Trace {
        let spikes: Vec<f64> = (0..(rate * dur) as usize)
            .map(|k| 0.05 + k as f64 / rate)
            .collect();
        m.simulate(
            &LengthProgram::constant(65.0).unwrap(),
            &Pool::single(spikes),
            dur,
            1000.0,
        )
        .unwrap()
    }

    fn mean_late(t: &Trace, col: &str, from: f64) -> f64 {
        let ts = t.column("time_s").unwrap();
        let v = t.column(col).unwrap();
        let k: Vec<f64> = ts
            .iter()
            .zip(v)
            .filter(|(t, _)| **t >= from)
            .map(|(_, v)| *v)
            .collect();
        k.iter().sum::<f64>() / k.len() as f64
    }

    #[test]
    fn tetanic_isometric_force_is_near_fmax_and_balanced() {
        let m = Huxley::new(HuxleyParams::default()).unwrap();
        let t = iso(&m, 100.0, 1.0);
        let f = mean_late(&t, "force_N", 0.7);
        assert!(f > 0.8 * 25.0 && f < 1.05 * 25.0, "tetanic force {f}");
    }

    #[test]
    fn force_frequency_curve_is_sigmoidal_and_fuses_by_30_hz() {
        let m = Huxley::new(HuxleyParams::default()).unwrap();
        let rates = [2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0];
        let mut forces = Vec::new();
        let mut ripple = Vec::new();
        for &r in &rates {
            let t = iso(&m, r, 1.5);
            let f = mean_late(&t, "force_N", 1.0);
            let ts = t.column("time_s").unwrap();
            let fs = t.column("force_N").unwrap();
            let late: Vec<f64> = ts
                .iter()
                .zip(fs)
                .filter(|(t, _)| **t >= 1.0)
                .map(|(_, f)| *f)
                .collect();
            let (lo, hi) = late
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            forces.push(f);
            ripple.push((hi - lo) / hi.max(1e-9));
        }
        // monotone, convex at low rates, concave at high rates (one inflection)
        for w in forces.windows(2) {
            assert!(w[1] > w[0], "{forces:?}");
        }
        let slope = |i: usize| (forces[i + 1] - forces[i]) / (rates[i + 1] - rates[i]);
        assert!(slope(1) > slope(0), "convex at low rates: {forces:?}");
        assert!(slope(6) < slope(4), "concave at high rates: {forces:?}");
        // unfused at 10 Hz, nearly fused from 30 Hz
        assert!(ripple[2] > 0.3, "10 Hz ripple {}", ripple[2]);
        assert!(ripple[5] < 0.15, "30 Hz ripple {}", ripple[5]);
    }

    /// Steady shortening force-velocity relation, by isovelocity ramps at full activation.
    fn force_velocity(m: &Huxley, speeds: &[f64]) -> Vec<f64> {
        speeds
            .iter()
            .map(|&v| {
                let spikes: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
                let prog = LengthProgram::ramp(70.0, 70.0 - 0.35 * v, v, 0.6).unwrap();
                let t = m
                    .simulate(&prog, &Pool::single(spikes), 0.6 + 0.35, 2000.0)
                    .unwrap();
                // late in the ramp, the force is steady; correct for overlap at that length
                let ts = t.column("time_s").unwrap();
                let k = ts.iter().position(|&x| x >= 0.6 + 0.3).unwrap();
                let lf = t.column("fibre_length_mm").unwrap()[k];
                t.column("force_N").unwrap()[k] / m.overlap(lf)
            })
            .collect()
    }

    #[test]
    fn steady_shortening_force_velocity_is_close_to_a_hill_hyperbola() {
        let m = Huxley::new(HuxleyParams::default()).unwrap();
        let speeds = [5.0, 10.0, 20.0, 40.0, 60.0, 80.0];
        let f = force_velocity(&m, &speeds);
        let f0 = force_velocity(&m, &[1e-3])[0];
        // Hill: (F + a)(v + b) = (F0 + a)·b; fit a, b by least squares on a grid
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for ia in 1..200 {
            let a = f0 * ia as f64 * 0.005;
            for ib in 1..400 {
                let b = ib as f64 * 0.5;
                let e: f64 = speeds
                    .iter()
                    .zip(&f)
                    .map(|(&v, &fm)| ((f0 + a) * b / (v + b) - a - fm).powi(2))
                    .sum();
                if e < best.0 {
                    best = (e, a, b);
                }
            }
        }
        let rms = (best.0 / speeds.len() as f64).sqrt();
        assert!(
            rms < 0.03 * f0,
            "Hill fit RMS {rms} N of F0 {f0} (a/F0 {}, b {})",
            best.1 / f0,
            best.2
        );
        for w in f.windows(2) {
            assert!(w[1] < w[0], "force falls with speed: {f:?}");
        }
    }

    #[test]
    fn force_after_a_stretch_differs_from_the_isometric_force_at_that_length() {
        let m = Huxley::new(HuxleyParams::default()).unwrap();
        let spikes: Vec<f64> = (0..150).map(|k| k as f64 * 0.01).collect();
        let pool = Pool::single(spikes);
        // stretch 62 → 65 mm at 30 mm/s ending at 0.9 s; isometric at 65 mm
        let stretched = m
            .simulate(
                &LengthProgram::ramp(62.0, 65.0, 30.0, 0.8).unwrap(),
                &pool,
                1.2,
                1000.0,
            )
            .unwrap();
        let isometric = m
            .simulate(&LengthProgram::constant(65.0).unwrap(), &pool, 1.2, 1000.0)
            .unwrap();
        let at = |t: &Trace, s: f64| {
            let k = t
                .column("time_s")
                .unwrap()
                .iter()
                .position(|&x| x >= s)
                .unwrap();
            t.column("force_N").unwrap()[k]
        };
        let (a, b) = (at(&stretched, 0.93), at(&isometric, 0.93));
        assert!(
            (a - b).abs() > 0.05 * b,
            "30 ms after the stretch: {a} vs isometric {b}"
        );
        // and the difference is a transient, decaying with the bond kinetics
        let (a2, b2) = (at(&stretched, 1.15), at(&isometric, 1.15));
        assert!((a2 - b2).abs() < (a - b).abs(), "{a2} vs {b2}");
    }

    #[test]
    fn a_shift_by_k_cells_is_k_shifts_by_one() {
        let base: Vec<f64> = (1..=7).map(f64::from).collect();
        for k in -9isize..=9 {
            let mut one = base.clone();
            for _ in 0..k.unsigned_abs() {
                if k > 0 {
                    one.rotate_right(1);
                    one[0] = 0.0;
                } else {
                    one.rotate_left(1);
                    one[6] = 0.0;
                }
            }
            let mut once = base.clone();
            shift_cells(&mut once, k);
            assert_eq!(once, one, "k = {k}");
        }
    }

    #[test]
    fn factorised_decay_equals_the_direct_exponential() {
        let m = Huxley::new(HuxleyParams::default()).unwrap();
        let dt = m.p.dt_s;
        let t = m.decay_tables(dt);
        let dx = m.dx();
        let mut worst: f64 = 0.0;
        for j in 0..=40 {
            let offset = -0.5 * dx + j as f64 * dx / 40.0;
            let s = t.at_offset(offset);
            for (i, &x) in m.x.iter().enumerate() {
                let (f, g) = m.rates(x + offset);
                if f + g > 0.0 {
                    let direct = (-(f + g) * dt).exp();
                    worst = worst.max((t.factor(i, x + offset, s) - direct).abs() / direct);
                }
            }
        }
        assert!(worst < 1e-13, "relative difference {worst:e}");
    }

    #[test]
    fn grid_and_step_refinement_converges() {
        // a demanding case: a tetanus with a 5 Hz sine of ±4 mm (up to 125 mm/s)
        let run = |dx: f64, dt: f64| {
            let p = HuxleyParams {
                dx_h: dx,
                dt_s: dt,
                ..HuxleyParams::default()
            };
            let m = Huxley::new(p).unwrap();
            let spikes: Vec<f64> = (0..80).map(|k| k as f64 * 0.01).collect();
            let prog = LengthProgram::sine(62.0, 4.0, 5.0, 2.0, 0.0, 0.3).unwrap();
            let t = m
                .simulate(&prog, &Pool::single(spikes), 0.7, 1000.0)
                .unwrap();
            t.column("force_N").unwrap().to_vec()
        };
        let fine = run(0.0025, 6.25e-6);
        // RMS over the trace: the maximum is dominated by time shifts of steep edges
        let err = |f: &[f64]| {
            (f.iter()
                .zip(&fine)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                / f.len() as f64)
                .sqrt()
        };
        // halving dx and dt together
        let e: Vec<f64> = [(0.04, 1e-4), (0.02, 5e-5), (0.01, 2.5e-5)]
            .iter()
            .map(|&(dx, dt)| err(&run(dx, dt)))
            .collect();
        eprintln!("RMS force error against dx = 0.0025 h, dt = 6.25 µs: {e:?} N");
        for w in e.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                order > 0.7,
                "errors must fall at least at first order: {e:?}"
            );
        }
        // the default (dx = 0.02 h, dt = 50 µs) is within 1 % of F_max (RMS)
        let d = HuxleyParams::default();
        assert_eq!((d.dx_h, d.dt_s), (0.02, 5e-5));
        assert!(e[1] < 0.01 * 25.0, "default grid error {} N", e[1]);
    }
}
