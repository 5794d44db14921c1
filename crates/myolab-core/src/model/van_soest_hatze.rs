//! Van Soest & Bobbert's Hill-type muscle-tendon model with Hatze's length-dependent calcium
//! dynamics, as Reuvers & Kistemaker (2025) estimate and validate it on rat medial
//! gastrocnemius (their `hillmodel.py`, MIT; the equations are re-derived and written here,
//! not copied).
//!
//! Sources:
//! - van Soest AJ, Bobbert MF (1993) The contribution of muscle properties in the control of
//!   explosive movements. Biol Cybern 69:195-204 (contractile element, elastic elements);
//! - Hatze H (1981) Myocybernetic control models of skeletal muscle, pp. 37-41 (the active
//!   state from the free calcium and the CE length), in the modified form of Kistemaker et
//!   al. and Reuvers & Kistemaker;
//! - Reuvers EDHM, Kistemaker DA (2025) Accuracy of experimentally estimated muscle
//!   properties. bioRxiv 10.1101/2025.09.29.678508 (the smooth `b(q)`, the eccentric branch
//!   with `fasymp`, `slopfac`, `vfactmin`, and the exponential force-length tails).
//!
//! **Units: SI throughout** (m, N, s), as the authors' parameter files hold them, so that a
//! lab pastes its estimates in unchanged. Lengths: `lmtc` (muscle-tendon complex) =
//! `lce + lsee`, the parallel element spans the CE (`lpee = lce`). Velocities: positive is
//! lengthening. Forces: positive is tension; `fsee = fce + fpee`.
//!
//! State `y = [γ, l_CE/l_CE,opt]`: γ is the free calcium between the filaments relative to
//! its maximum (Hatze's γ), `q` the active state (the fraction of troponin bound).
//!
//! Equations, each implemented once below:
//! - calcium: `dγ/dt = (s·(1 − γ₀) + γ₀ − γ) / τ`, `τ = τ_act` where `s ≥ γ` else `τ_deact`,
//!   γ taken as `max(γ, γ₀)` ([`VanSoestHatze::calcium_rate`]);
//! - active state: `q = q₀ + (1 − q₀) / (1 + (k_Ca·γ)^{a_act/ln 10} · exp(a_act·B(l)))`,
//!   `B(l) = b₀ + b₁·l + b₂·l²` ([`VanSoestHatze::active_state`]);
//! - force-length: `f_isom = 1 − (l − 1)²/w²` (n = 2) between the lengths where it is 0.1,
//!   continued by exponentials `α·exp(β·l)` with the same value and slope there
//!   ([`VanSoestHatze::force_length`]);
//! - elastic elements: `F = k·(L − L₀)²` beyond slack `L₀`, else 0
//!   ([`VanSoestHatze::see_force`], [`VanSoestHatze::pee_force`]);
//! - force-velocity ([`VanSoestHatze::ce_velocity`], its inverse [`VanSoestHatze::ce_force`]):
//!   concentric `v = b_q·(F − q·F₀)/(F + q·a_l)` with `F₀ = f_isom·F_max`,
//!   `b_q = b/(1 + exp(−22·(q − q_b)))`, `q_b = (ln(1/v_min − 1) + 22·q₀)/22`, and `a_l = a`,
//!   or `a·f_isom` beyond the optimum; eccentric a hyperbola leaving the isometric point with
//!   `1/slopfac` of the concentric slope, towards the force `fasymp·q·F₀` plus a linear
//!   asymptote of slope `1/s_lin`, `s_lin = v_min·b/(slopfac·0.005·0.0975·(F_max + a))`;
//!   where the concentric slope at the isometric point exceeds `s_lin` (low activation),
//!   both branches are the lines of slope `s_lin` and `s_lin/slopfac`.
//!
//! Singularities, handled here (the authors' code leaves them to the integrator):
//! - the concentric hyperbola's pole at `F = −q·a_l` (a CE pushed on by the parallel
//!   element while the tendon is slack): below `F = −q·a_l + 0.01·q·(a_l + F₀)`, where the
//!   shortening velocity is already about `100·b_q`, the relation goes on as its tangent
//!   (continuous value and slope, monotone);
//! - the eccentric square root is real for the parameters the constructor accepts
//!   (`slopfac > 1` keeps its discriminant positive);
//! - `q ≥ q₀ > 0` and `f_isom > 0` everywhere, so no division by the active force vanishes;
//! - a muscle-tendon length at or below the tendon's slack length has no force equilibrium
//!   with a tensed CE: the initial state refuses it ([`VanSoestHatze::equilibrium`]).

use crate::integrate::{Integrator, OdeSystem, Rodas3, Stats};
use crate::{ParamError, SimError};
use serde::{Deserialize, Serialize};

/// The parameters, named and united exactly as the authors' `parameters_*.json` files hold
/// them (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VanSoestHatzeParams {
    /// Maximal isometric CE force (N).
    pub fmax: f64,
    /// CE optimum length (m).
    pub lce_opt: f64,
    /// SEE slack length (m).
    pub lsee0: f64,
    /// SEE stiffness: `F = ksee·(L − lsee0)²` (N/m²).
    pub ksee: f64,
    /// PEE slack length (m).
    pub lpee0: f64,
    /// PEE stiffness (N/m²).
    pub kpee: f64,
    /// Hill's `a` (N).
    pub a: f64,
    /// Hill's `b` (m/s).
    pub b: f64,
    /// Calcium rise time constant (s).
    pub tact: f64,
    /// Calcium decay time constant (s).
    pub tdeact: f64,
    /// Resting relative calcium γ₀ (1).
    pub gamma_0: f64,
    /// Resting active state q₀ (1).
    pub q0: f64,
    /// Hatze's calcium scale `k_Ca` (1; `kCa` in the authors' files).
    #[serde(rename = "kCa")]
    pub k_ca: f64,
    /// Exponent of the active-state relation (1).
    pub a_act: f64,
    /// Length dependence of the active state: `B(l) = b_act[0] + b_act[1]·l + b_act[2]·l²`.
    pub b_act: [f64; 3],
    /// Width of the force-length parabola (in l_CE,opt).
    pub w: f64,
    /// Exponent of the force-length relation: 2 (the tails are derived for a parabola).
    pub n: f64,
    /// Eccentric force asymptote, relative to the isometric force (1).
    pub fasymp: f64,
    /// Ratio of the concentric to the eccentric slope at the isometric point (1).
    pub slopfac: f64,
    /// `b` at rest relative to `b` at full activation (1).
    pub vfactmin: f64,
}

/// The relative isometric force at which the exponential tails take over (the authors' 10 %).
const TAIL_FORCE: f64 = 0.1;
/// The steepness of the smooth `b(q)` (the authors' 22).
const B_STEEPNESS: f64 = 22.0;
/// Where the concentric hyperbola is continued by its tangent: this fraction of
/// `q·(a_l + F₀)` above its pole.
const POLE_MARGIN: f64 = 0.01;

/// A checked model with its derived constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VanSoestHatze {
    p: VanSoestHatzeParams,
    /// `s_lin` (m/s per N).
    sloplin: f64,
    /// `a_act / ln 10`, the exponent of `k_Ca·γ`.
    a1_act: f64,
    /// `q_b` of the smooth `b(q)`.
    q0_b: f64,
    /// The tails' joins (relative lengths) and their `(α, β)`.
    tail_x: [f64; 2],
    tail: [(f64, f64); 2],
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<f64, ParamError> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, reason))
    }
}

impl VanSoestHatze {
    /// Check the parameters and derive the constants.
    pub fn new(p: VanSoestHatzeParams) -> Result<Self, ParamError> {
        const POS: &str = "must be finite and > 0";
        for (f, v) in [
            ("fmax", p.fmax),
            ("lce_opt", p.lce_opt),
            ("lsee0", p.lsee0),
            ("ksee", p.ksee),
            ("lpee0", p.lpee0),
            ("a", p.a),
            ("b", p.b),
            ("tact", p.tact),
            ("tdeact", p.tdeact),
            ("kCa", p.k_ca),
            ("w", p.w),
        ] {
            // normal numbers only: a subnormal time constant passes "> 0" and overflows
            check(f, v, v.is_normal() && v > 0.0, POS)?;
        }
        check("kpee", p.kpee, p.kpee >= 0.0, "must be finite and >= 0")?;
        check(
            "gamma_0",
            p.gamma_0,
            p.gamma_0 > 0.0 && p.gamma_0 < 1.0,
            "must lie in (0, 1)",
        )?;
        check("q0", p.q0, p.q0 > 0.0 && p.q0 < 1.0, "must lie in (0, 1)")?;
        check(
            "a_act",
            p.a_act,
            p.a_act != 0.0,
            "must be finite and non-zero",
        )?;
        for v in p.b_act {
            check("b_act", v, true, "must be finite")?;
        }
        check(
            "n",
            p.n,
            p.n == 2.0,
            "must be 2: the force-length tails and slope are those of a parabola",
        )?;
        check("fasymp", p.fasymp, p.fasymp > 1.0, "must be finite and > 1")?;
        check(
            "slopfac",
            p.slopfac,
            p.slopfac > 1.0,
            "must be finite and > 1 (the eccentric slope is the flatter one)",
        )?;
        check(
            "vfactmin",
            p.vfactmin,
            p.vfactmin > 0.0 && p.vfactmin < 1.0,
            "must lie in (0, 1)",
        )?;
        let sloplin = p.vfactmin * p.b / (p.slopfac * 0.005 * 0.0975 * (p.fmax + p.a));
        // the tails: where 1 − (x − 1)²/w² = TAIL_FORCE, continued as α·exp(β·x) with the
        // parabola's value and slope there
        let c = -1.0 / (p.w * p.w);
        let dx = ((TAIL_FORCE - 1.0) / c).sqrt();
        let tail_x = [1.0 - dx, 1.0 + dx];
        let tail = tail_x.map(|x| {
            let beta = 2.0 * c * (x - 1.0) / TAIL_FORCE;
            (TAIL_FORCE / (beta * x).exp(), beta)
        });
        Ok(Self {
            p,
            sloplin,
            a1_act: p.a_act / std::f64::consts::LN_10,
            q0_b: ((1.0 / p.vfactmin - 1.0).ln() + p.q0 * B_STEEPNESS) / B_STEEPNESS,
            tail_x,
            tail,
        })
    }

    pub fn params(&self) -> &VanSoestHatzeParams {
        &self.p
    }

    /// Relative isometric CE force `f_isom(l)` and its slope `df/dl`, `l = l_CE/l_CE,opt`.
    pub fn force_length(&self, lcerel: f64) -> (f64, f64) {
        let [x0, x1] = self.tail_x;
        if lcerel < x0 || lcerel > x1 {
            let (alpha, beta) = self.tail[usize::from(lcerel > x1)];
            let f = alpha * (beta * lcerel).exp();
            (f, beta * f)
        } else {
            let c = -1.0 / (self.p.w * self.p.w);
            let d = lcerel - 1.0;
            (c * d * d + 1.0, 2.0 * c * d)
        }
    }

    /// Hatze's active state `q(γ, l)` (1), with γ below γ₀ taken as γ₀. The power is taken
    /// through its logarithm, so that `(k_Ca·γ)^{a_act/ln 10}` (about e⁷⁰ at rest) cannot
    /// overflow on its own.
    pub fn active_state(&self, gamma: f64, lcerel: f64) -> f64 {
        let p = &self.p;
        let g = gamma.max(p.gamma_0);
        let b = p.b_act[0] + p.b_act[1] * lcerel + p.b_act[2] * lcerel * lcerel;
        let e = self.a1_act * (p.k_ca * g).ln() + p.a_act * b;
        p.q0 + (1.0 - p.q0) / (1.0 + e.exp())
    }

    /// `dγ/dt` (1/s) under stimulation `stim` (0 or 1; the authors' blocks).
    pub fn calcium_rate(&self, gamma: f64, stim: f64) -> f64 {
        let p = &self.p;
        let g = gamma.max(p.gamma_0);
        let tau = if stim >= g { p.tact } else { p.tdeact };
        (stim * (1.0 - p.gamma_0) - g + p.gamma_0) / tau
    }

    /// SEE force (N) and stiffness (N/m) at SEE length `lsee` (m).
    pub fn see_force(&self, lsee: f64) -> (f64, f64) {
        quadratic_spring(self.p.ksee, lsee - self.p.lsee0)
    }

    /// PEE force (N) and stiffness (N/m) at PEE length `lpee` (m).
    pub fn pee_force(&self, lpee: f64) -> (f64, f64) {
        quadratic_spring(self.p.kpee, lpee - self.p.lpee0)
    }

    /// The force-velocity constants at `(q, l)`: `F₀` (N), `a_l` (N), `b_q` (m/s) and the
    /// concentric slope at the isometric point `dv/dF` (m/s per N).
    fn fv_at(&self, q: f64, lcerel: f64) -> (f64, f64, f64, f64) {
        let p = &self.p;
        let fisom = self.force_length(lcerel).0;
        let f0 = fisom * p.fmax;
        let a = if lcerel > 1.0 { p.a * fisom } else { p.a };
        let b = p.b / (1.0 + (-B_STEEPNESS * (q - self.q0_b)).exp());
        (f0, a, b, b / (q * (f0 + a)))
    }

    /// Where the concentric hyperbola `v = b_q·(F − qF₀)/(F + q·a_l)` is continued by its
    /// tangent (the module's singularities): the force `F_lim` [`POLE_MARGIN`]`·q·(a_l + F₀)`
    /// above its pole, the velocity there (m/s) and the slope `dv/dF` there (m/s per N).
    fn pole(q: f64, f0: f64, a: f64, b: f64) -> (f64, f64, f64) {
        let f_lim = -q * a + POLE_MARGIN * q * (a + f0);
        let v_lim = b * (f_lim - q * f0) / (f_lim + q * a);
        let slope = b * q * (a + f0) / (f_lim + q * a).powi(2);
        (f_lim, v_lim, slope)
    }

    /// The eccentric hyperbola's constants `(p1, p2, p3, p4)`: `F(v) = p2/(p1 + v) − p3 − p4·v`.
    fn eccentric(&self, q: f64, f0: f64, slope_con: f64) -> [f64; 4] {
        let p = &self.p;
        let s_as = 1.0 / self.sloplin;
        let den = s_as - p.slopfac / slope_con;
        let excess = q * f0 * (p.fasymp - 1.0);
        [
            -excess / den,
            excess * excess / den,
            -p.fasymp * q * f0,
            -s_as,
        ]
    }

    /// CE velocity (m/s, lengthening positive) at CE force `fce` (N), active state `q` and
    /// relative length `lcerel`: the force-velocity relation solved for the velocity
    /// (the authors' `Fce2Vce`, with the pole continued as the module says).
    pub fn ce_velocity(&self, fce: f64, q: f64, lcerel: f64) -> f64 {
        let (f0, a, b, slope_con) = self.fv_at(q, lcerel);
        let qf0 = q * f0;
        // low activation: both branches are lines (the authors' "defective" cases)
        let linear = slope_con > self.sloplin;
        if fce <= qf0 {
            if linear {
                return self.sloplin * (fce - qf0);
            }
            let (f_lim, v_lim, slope) = Self::pole(q, f0, a, b);
            if fce >= f_lim {
                b * (fce - qf0) / (fce + q * a)
            } else {
                v_lim + slope * (fce - f_lim)
            }
        } else {
            if linear {
                return self.sloplin / self.p.slopfac * (fce - qf0);
            }
            let [p1, p2, p3, p4] = self.eccentric(q, f0, slope_con);
            let r = fce + p3 - p1 * p4;
            let disc = (r * r + 4.0 * p2 * p4).max(0.0);
            -(fce + p3 + p1 * p4 + disc.sqrt()) / (2.0 * p4)
        }
    }

    /// CE force (N) at CE velocity `vce` (m/s), active state `q`, relative length `lcerel`:
    /// the force-velocity relation itself (the authors' `Vce2Fce`; for the tests of
    /// [`Self::ce_velocity`] and for tables).
    pub fn ce_force(&self, vce: f64, q: f64, lcerel: f64) -> f64 {
        let (f0, a, b, slope_con) = self.fv_at(q, lcerel);
        let qf0 = q * f0;
        let linear = slope_con > self.sloplin;
        if vce <= 0.0 {
            if linear {
                qf0 + vce / self.sloplin
            } else {
                let (f_lim, v_lim, slope) = Self::pole(q, f0, a, b);
                if vce >= v_lim {
                    q * (b * f0 + a * vce) / (b - vce)
                } else {
                    f_lim + (vce - v_lim) / slope
                }
            }
        } else if linear {
            qf0 + vce * self.p.slopfac / self.sloplin
        } else {
            let [p1, p2, p3, p4] = self.eccentric(q, f0, slope_con);
            (p2 - (p3 + p4 * vce) * (p1 + vce)) / (p1 + vce)
        }
    }

    /// The state derivative `[dγ/dt, d(l_CE/l_CE,opt)/dt]` at muscle-tendon length `lmtc`
    /// (m) under stimulation `stim`.
    pub fn derivative(&self, stim: f64, lmtc: f64, y: &[f64; 2]) -> [f64; 2] {
        let [gamma, lcerel] = *y;
        let q = self.active_state(gamma, lcerel);
        let lce = lcerel * self.p.lce_opt;
        let fce = self.see_force(lmtc - lce).0 - self.pee_force(lce).0;
        [
            self.calcium_rate(gamma, stim),
            self.ce_velocity(fce, q, lcerel) / self.p.lce_opt,
        ]
    }

    /// The force at the far end: the SEE force (N) at `lmtc` (m) and relative CE length.
    pub fn output_force(&self, lmtc: f64, lcerel: f64) -> f64 {
        self.see_force(lmtc - lcerel * self.p.lce_opt).0
    }

    /// The relative CE length at which the CE (at active state `q(γ, l)`, isometric) and
    /// the PEE balance the SEE at muscle-tendon length `lmtc` (m): the initial state of
    /// every simulation (the authors' `ForceEQ`, solved here to machine precision by a
    /// safeguarded Newton iteration on the bracket where the SEE is taut).
    pub fn equilibrium(&self, lmtc: f64, gamma: f64) -> Result<f64, SimError> {
        let p = &self.p;
        let no_eq = SimError::NoEquilibrium {
            length_mm: lmtc * 1e3,
        };
        // the CE lengths at which the SEE is taut: below lmtc − lsee0
        let hi = (lmtc - p.lsee0) / p.lce_opt;
        if !(hi > 0.0 && hi.is_finite()) {
            return Err(no_eq);
        }
        // g(l) = F_SEE − F_CE − F_PEE: positive at l → 0 (a stretched tendon), ≤ 0 where the
        // tendon goes slack; its slope from the elements' stiffnesses
        let g = |l: f64| {
            let lce = l * p.lce_opt;
            let (fs, ks) = self.see_force(lmtc - lce);
            let (fp, kp) = self.pee_force(lce);
            let (fl, dfl) = self.force_length(l);
            let q = self.active_state(gamma, l);
            let dq = {
                let h = 1e-7;
                (self.active_state(gamma, l + h) - self.active_state(gamma, l - h)) / (2.0 * h)
            };
            let fce = q * fl * p.fmax;
            let dfce = (dq * fl + q * dfl) * p.fmax;
            (fs - fce - fp, -ks * p.lce_opt - dfce - kp * p.lce_opt)
        };
        super::solve_bracketed(1e-9 * hi, hi, g).ok_or(no_eq)
    }

    /// Simulate a recording as the authors do: driven by the muscle-tendon length `lmtc_m`
    /// (m, at `time_s`, linear between samples) and stimulation blocks `blocks` (`stim = 1`
    /// for `start ≤ t ≤ end`, s), from rest (γ = γ₀, the CE in force equilibrium at the
    /// first sample's length). Integrated by adaptive RODAS3 ([`Rodas3`]) at `tol`, with
    /// every sample interval and block edge a step boundary (the length is a broken line and
    /// the stimulation a step: the solution's derivatives jump there). Returns the SEE force
    /// (N) per sample.
    pub fn simulate(
        &self,
        time_s: &[f64],
        lmtc_m: &[f64],
        blocks: &[(f64, f64)],
        tol: Tolerance,
    ) -> Result<Simulated, SimError> {
        if time_s.len() != lmtc_m.len() || time_s.len() < 2 {
            return Err(SimError::BadInput {
                field: "lmtc",
                reason: "needs at least two samples, one length per time",
            });
        }
        if let Some(k) = time_s.windows(2).position(|w| !(w[1] > w[0])) {
            return Err(SimError::NonFinite {
                t_s: time_s[k + 1],
                what: "time (must increase strictly)",
            });
        }
        if let Some(k) = lmtc_m.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(SimError::NonFinite {
                t_s: time_s[k],
                what: "muscle-tendon length (must be finite and > 0)",
            });
        }
        let mut integrator = Rodas3::new(tol.rtol, tol.atol, tol.max_step_s)?;
        let gamma0 = self.p.gamma_0;
        let mut y = [gamma0, self.equilibrium(lmtc_m[0], gamma0)?];
        let n = time_s.len();
        let mut out = Simulated {
            fsee_n: Vec::with_capacity(n),
            gamma: Vec::with_capacity(n),
            lcerel: Vec::with_capacity(n),
            stats: Stats::default(),
        };
        let push = |y: &[f64; 2], lmtc: f64, out: &mut Simulated| {
            out.fsee_n.push(self.output_force(lmtc, y[1]));
            out.gamma.push(y[0]);
            out.lcerel.push(y[1]);
        };
        push(&y, lmtc_m[0], &mut out);
        let mut edges: Vec<f64> = blocks.iter().flat_map(|&(a, b)| [a, b]).collect();
        edges.sort_by(f64::total_cmp);
        let mut next_edge = 0;
        for k in 0..n - 1 {
            let (t0, t1) = (time_s[k], time_s[k + 1]);
            let slope = (lmtc_m[k + 1] - lmtc_m[k]) / (t1 - t0);
            let mut a = t0;
            while next_edge < edges.len() && edges[next_edge] <= t0 {
                next_edge += 1;
            }
            loop {
                let b = match edges.get(next_edge) {
                    Some(&e) if e < t1 => {
                        next_edge += 1;
                        e
                    }
                    _ => t1,
                };
                if b > a {
                    let mid = 0.5 * (a + b);
                    let stim = if blocks.iter().any(|&(s, e)| mid >= s && mid <= e) {
                        1.0
                    } else {
                        0.0
                    };
                    let mut sys = Driven {
                        model: self,
                        stim,
                        t0,
                        l0: lmtc_m[k],
                        slope,
                    };
                    integrator.advance(&mut sys, a, b, &mut y)?;
                }
                if b >= t1 {
                    break;
                }
                a = b;
            }
            push(&y, lmtc_m[k + 1], &mut out);
        }
        out.stats = Integrator::<2>::stats(&integrator);
        Ok(out)
    }
}

/// The source of rat 1's estimates (the defaults).
const RAT1: &str = "Reuvers & Kistemaker 2025, rat GMe1, improved method (parameters_IM.json)";
/// The source of the fixed shape constants.
const FIXED: &str = "van Soest & Bobbert 1993; Hatze 1981, as fixed by Reuvers & Kistemaker 2025";

impl VanSoestHatzeParams {
    /// Rat 1's estimates by Reuvers & Kistemaker's improved method (their
    /// `parameters_IM.json`), the defaults that `myolab models` lists; a lab gives its own.
    pub const RAT1_IMPROVED: Self = Self {
        fmax: 15.510878632570194,
        lce_opt: 0.013719357341294466,
        lsee0: 0.028811150372587746,
        ksee: 951567.1740157832,
        lpee0: 0.015131694134827046,
        kpee: 28730.458669497304,
        a: 8.818430927017342,
        b: 0.08188559283646284,
        tact: 0.05515244185831401,
        tdeact: 0.02708746050857011,
        gamma_0: 1e-5,
        q0: 0.005,
        k_ca: 8e-6,
        a_act: -7.369163055099003,
        b_act: [5.170927028993413, 0.5955111970420514, 0.0],
        w: 0.5,
        n: 2.0,
        fasymp: 1.5,
        slopfac: 2.0,
        vfactmin: 0.1,
    };
}

impl VanSoestHatzeParams {
    /// The parameters Reuvers & Kistemaker estimate (the others are the model's fixed shape
    /// constants), by their file names, in one table: what `characterize` frees.
    pub const ESTIMATED: [&'static str; 10] = [
        "fmax", "lce_opt", "lsee0", "ksee", "lpee0", "kpee", "a", "b", "tact", "tdeact",
    ];

    /// The estimated parameter `name` of [`Self::ESTIMATED`], to read or set.
    pub fn estimated_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "fmax" => &mut self.fmax,
            "lce_opt" => &mut self.lce_opt,
            "lsee0" => &mut self.lsee0,
            "ksee" => &mut self.ksee,
            "lpee0" => &mut self.lpee0,
            "kpee" => &mut self.kpee,
            "a" => &mut self.a,
            "b" => &mut self.b,
            "tact" => &mut self.tact,
            "tdeact" => &mut self.tdeact,
            _ => return None,
        })
    }

    /// The estimated parameter `name`'s value.
    pub fn estimated(&self, name: &str) -> Option<f64> {
        let mut copy = *self;
        copy.estimated_mut(name).map(|v| *v)
    }
}

impl VanSoestHatze {
    /// Every parameter with its unit, default (rat 1's improved-method value), what it
    /// rests on, meaning and source, for `myolab models`. One row per key of the muscle
    /// file's `[model.parameters]` (`b_act`'s three coefficients as `b_act[0]` … `b_act[2]`).
    pub fn parameter_info() -> Vec<super::ParamInfo> {
        use super::Basis::{Assumed, Measured};
        let d = VanSoestHatzeParams::RAT1_IMPROVED;
        let row = |name, unit, default, basis, meaning, source| super::ParamInfo {
            name,
            unit,
            default,
            basis,
            meaning,
            source,
        };
        vec![
            row(
                "fmax",
                "N",
                d.fmax,
                Measured,
                "maximal isometric CE force",
                RAT1,
            ),
            row(
                "lce_opt",
                "m",
                d.lce_opt,
                Measured,
                "CE optimum length",
                RAT1,
            ),
            row("lsee0", "m", d.lsee0, Measured, "SEE slack length", RAT1),
            row(
                "ksee",
                "N/m^2",
                d.ksee,
                Measured,
                "SEE stiffness: F = ksee·(L − lsee0)²",
                RAT1,
            ),
            row("lpee0", "m", d.lpee0, Measured, "PEE slack length", RAT1),
            row(
                "kpee",
                "N/m^2",
                d.kpee,
                Measured,
                "PEE stiffness: F = kpee·(L − lpee0)²",
                RAT1,
            ),
            row(
                "a",
                "N",
                d.a,
                Measured,
                "Hill's a (concentric force-velocity)",
                RAT1,
            ),
            row(
                "b",
                "m/s",
                d.b,
                Measured,
                "Hill's b at full activation",
                RAT1,
            ),
            row(
                "tact",
                "s",
                d.tact,
                Measured,
                "calcium rise time constant",
                RAT1,
            ),
            row(
                "tdeact",
                "s",
                d.tdeact,
                Measured,
                "calcium decay time constant",
                RAT1,
            ),
            row(
                "gamma_0",
                "1",
                d.gamma_0,
                Assumed,
                "resting relative calcium γ₀",
                FIXED,
            ),
            row("q0", "1", d.q0, Assumed, "resting active state q₀", FIXED),
            row("kCa", "1", d.k_ca, Assumed, "Hatze's calcium scale", FIXED),
            row(
                "a_act",
                "1",
                d.a_act,
                Assumed,
                "exponent of the active-state relation",
                RAT1,
            ),
            row(
                "b_act[0]",
                "1",
                d.b_act[0],
                Assumed,
                "length dependence of the active state, constant term",
                RAT1,
            ),
            row(
                "b_act[1]",
                "1",
                d.b_act[1],
                Assumed,
                "length dependence of the active state, per l_CE/l_CE,opt",
                RAT1,
            ),
            row(
                "b_act[2]",
                "1",
                d.b_act[2],
                Assumed,
                "length dependence of the active state, per (l_CE/l_CE,opt)²",
                RAT1,
            ),
            row(
                "w",
                "l_CE,opt",
                d.w,
                Assumed,
                "width of the force-length parabola",
                FIXED,
            ),
            row(
                "n",
                "1",
                d.n,
                Assumed,
                "force-length exponent (2 only: the tails are a parabola's)",
                FIXED,
            ),
            row(
                "fasymp",
                "1",
                d.fasymp,
                Assumed,
                "eccentric force asymptote relative to the isometric force",
                FIXED,
            ),
            row(
                "slopfac",
                "1",
                d.slopfac,
                Assumed,
                "concentric ÷ eccentric slope at the isometric point",
                FIXED,
            ),
            row(
                "vfactmin",
                "1",
                d.vfactmin,
                Assumed,
                "b at rest ÷ b at full activation",
                FIXED,
            ),
        ]
    }
}

/// `F = k·e²` for `e > 0`, else 0; returns force and stiffness.
fn quadratic_spring(k: f64, elongation: f64) -> (f64, f64) {
    if elongation > 0.0 {
        (k * elongation * elongation, 2.0 * k * elongation)
    } else {
        (0.0, 0.0)
    }
}

/// Integration tolerances of [`VanSoestHatze::simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
    pub max_step_s: f64,
}

impl Default for Tolerance {
    /// rtol 1e-7, atol 1e-9, steps of at most 1 ms: the authors' Radau used rtol 1e-6,
    /// atol 1e-9 and 1 ms; RODAS3 is third order, so it is held a decade tighter (its force
    /// is within 1e-4 N of a run at rtol 1e-10 on an isometric tetanus, tested, and within
    /// 2.1e-6 of F_max of the authors' simulations of the rat recordings).
    fn default() -> Self {
        Self {
            rtol: 1e-7,
            atol: 1e-9,
            max_step_s: 1e-3,
        }
    }
}

/// What [`VanSoestHatze::simulate`] returns: per sample the SEE force (N), γ and the
/// relative CE length, and the integrator's work.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulated {
    pub fsee_n: Vec<f64>,
    pub gamma: Vec<f64>,
    pub lcerel: Vec<f64>,
    pub stats: Stats,
}

/// The model over one piece of a sample interval: the length a line, the stimulation held.
struct Driven<'a> {
    model: &'a VanSoestHatze,
    stim: f64,
    t0: f64,
    l0: f64,
    slope: f64,
}

impl OdeSystem<2> for Driven<'_> {
    fn rhs(&mut self, t: f64, y: &[f64; 2]) -> [f64; 2] {
        self.model
            .derivative(self.stim, self.l0 + self.slope * (t - self.t0), y)
    }
}

/// Pulse trains from the pulses of a stimulus channel, as the authors drive their model
/// (`get_stim` of their `helpers.py`): a pulse starts a new train where the gap from the
/// previous pulse's end to its start exceeds the median pulse width (here 1.5 times it, so
/// that a width that varies by one sample does not split a train); a train is one block
/// from its first pulse's start to its last pulse's end. `pulses` are `(start, end)` times
/// (s), in order.
pub fn pulse_trains(pulses: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if pulses.is_empty() {
        return Vec::new();
    }
    let mut widths: Vec<f64> = pulses.iter().map(|(a, b)| b - a).collect();
    widths.sort_by(f64::total_cmp);
    let median = widths[widths.len() / 2];
    let mut trains = vec![pulses[0]];
    for w in pulses.windows(2) {
        let last = trains.last_mut().expect("not empty");
        if w[1].0 - w[0].1 > 1.5 * median {
            trains.push(w[1]);
        } else {
            last.1 = w[1].1;
        }
    }
    trains
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn rat1() -> VanSoestHatzeParams {
        VanSoestHatzeParams::RAT1_IMPROVED
    }

    fn model() -> VanSoestHatze {
        VanSoestHatze::new(rat1()).unwrap()
    }

    #[test]
    fn force_length_is_one_at_optimum_continuous_at_the_tails_and_its_slope_matches() {
        let m = model();
        assert_eq!(m.force_length(1.0), (1.0, 0.0));
        for &x in &m.tail_x {
            let (below, above) = (m.force_length(x - 1e-12), m.force_length(x + 1e-12));
            assert!((below.0 - TAIL_FORCE).abs() < 1e-9 && (above.0 - TAIL_FORCE).abs() < 1e-9);
            assert!((below.1 - above.1).abs() < 1e-8, "{below:?} {above:?}");
        }
        for i in 0..200 {
            let x = 0.2 + i as f64 * 0.01;
            let h = 1e-6;
            let fd = (m.force_length(x + h).0 - m.force_length(x - h).0) / (2.0 * h);
            assert!((fd - m.force_length(x).1).abs() < 1e-6, "x {x}");
            assert!(m.force_length(x).0 > 0.0);
        }
    }

    #[test]
    fn active_state_spans_q0_to_one_and_rises_with_calcium() {
        let m = model();
        let rest = m.active_state(1e-5, 1.0);
        assert!((rest - 0.005).abs() < 1e-6, "{rest}");
        let full = m.active_state(1.0, 1.0);
        assert!(full > 0.9 && full < 1.0, "{full}");
        let mut last = 0.0;
        for i in 0..=100 {
            let q = m.active_state(1e-5 + i as f64 / 100.0, 1.0);
            assert!(q >= last);
            last = q;
        }
        // the direct form of the authors' code, where it does not overflow
        let (g, l) = (0.3, 1.1);
        let p = rat1();
        let b = p.b_act[0] + p.b_act[1] * l;
        let direct = p.q0
            + (1.0 - p.q0) / (1.0 + (p.k_ca * g).powf(p.a_act.exp().log10()) * (p.a_act * b).exp());
        assert!((m.active_state(g, l) - direct).abs() < 1e-12);
    }

    #[test]
    fn calcium_rises_with_tact_and_falls_with_tdeact() {
        let m = model();
        let p = rat1();
        assert!((m.calcium_rate(1e-5, 1.0) - (1.0 - 1e-5) / p.tact).abs() < 1e-9);
        assert!((m.calcium_rate(0.5, 0.0) - (1e-5 - 0.5) / p.tdeact).abs() < 1e-12);
        // below γ₀ (integration overshoot) it stays put
        assert_eq!(m.calcium_rate(1e-6, 0.0), 0.0);
    }

    #[test]
    fn force_velocity_inverse_round_trips_on_both_branches_and_both_activation_regimes() {
        let m = model();
        for &q in &[0.005, 0.02, 0.1, 0.5, 1.0] {
            for &l in &[0.6, 0.9, 1.0, 1.2, 1.5] {
                let (f0, ..) = m.fv_at(q, l);
                for k in -40..=40 {
                    let v = k as f64 * 0.005; // −0.2 … 0.2 m/s
                    let f = m.ce_force(v, q, l);
                    let back = m.ce_velocity(f, q, l);
                    assert!(
                        (back - v).abs() < 1e-9 * (1.0 + v.abs()),
                        "q {q} l {l} v {v}: F {f} → v {back}"
                    );
                    // shortening develops less than the isometric force, lengthening more
                    if v < 0.0 {
                        assert!(f < q * f0 + 1e-12);
                    } else if v > 0.0 {
                        assert!(f > q * f0 - 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn force_velocity_is_continuous_and_monotone_through_the_isometric_point_and_the_pole() {
        let m = model();
        for &(q, l) in &[(1.0, 1.0), (0.3, 0.8), (0.005, 1.0), (0.8, 1.3)] {
            let (f0, a, ..) = m.fv_at(q, l);
            let lo = -q * a - 0.5 * q * (a + f0);
            let mut last = f64::NEG_INFINITY;
            for i in 0..=4000 {
                let f = lo + i as f64 / 4000.0 * (2.0 * q * f0 - lo);
                let v = m.ce_velocity(f, q, l);
                assert!(
                    v.is_finite() && v >= last,
                    "q {q} l {l} F {f}: {v} after {last}"
                );
                last = v;
            }
            let v0 = m.ce_velocity(q * f0, q, l);
            assert!(v0.abs() < 1e-12);
        }
    }

    #[test]
    fn equilibrium_balances_the_elements() {
        let m = model();
        let p = rat1();
        for &lmtc in &[0.040, 0.0455, 0.048] {
            let l = m.equilibrium(lmtc, p.gamma_0).unwrap();
            let lce = l * p.lce_opt;
            let fce = m.active_state(p.gamma_0, l) * m.force_length(l).0 * p.fmax;
            let residual = m.see_force(lmtc - lce).0 - fce - m.pee_force(lce).0;
            assert!(residual.abs() < 1e-9, "{residual}");
            // and the derivative there is zero: a state at rest
            assert!(m.derivative(0.0, lmtc, &[p.gamma_0, l])[1].abs() < 1e-6);
        }
        assert!(matches!(
            m.equilibrium(0.02, p.gamma_0),
            Err(SimError::NoEquilibrium { .. })
        ));
    }

    #[test]
    fn every_estimated_parameter_has_one_place_and_a_catalogue_row() {
        let mut p = rat1();
        let rows: Vec<&str> = VanSoestHatze::parameter_info()
            .iter()
            .map(|r| r.name)
            .collect();
        for (k, name) in VanSoestHatzeParams::ESTIMATED.iter().enumerate() {
            *p.estimated_mut(name).unwrap() = k as f64 + 0.5;
            assert!(rows.contains(name), "{name}");
        }
        for (k, name) in VanSoestHatzeParams::ESTIMATED.iter().enumerate() {
            assert_eq!(p.estimated(name), Some(k as f64 + 0.5), "{name}");
        }
        assert!(p.estimated("w").is_none());
    }

    #[test]
    fn the_catalogue_has_one_row_per_file_key() {
        let names: Vec<&str> = VanSoestHatze::parameter_info()
            .iter()
            .map(|p| p.name)
            .collect();
        let keys = [
            "fmax", "lce_opt", "lsee0", "ksee", "lpee0", "kpee", "a", "b", "tact", "tdeact",
            "gamma_0", "q0", "kCa", "a_act", "b_act[0]", "b_act[1]", "b_act[2]", "w", "n",
            "fasymp", "slopfac", "vfactmin",
        ];
        assert_eq!(names, keys);
    }

    #[test]
    fn constructor_names_the_refused_parameter() {
        let mut p = rat1();
        p.n = 3.0;
        assert_eq!(VanSoestHatze::new(p).unwrap_err().field, "n");
        let mut p = rat1();
        p.tact = 5e-324;
        assert_eq!(VanSoestHatze::new(p).unwrap_err().field, "tact");
        let mut p = rat1();
        p.slopfac = 1.0;
        assert_eq!(VanSoestHatze::new(p).unwrap_err().field, "slopfac");
        let mut p = rat1();
        p.b_act[2] = f64::NAN;
        assert_eq!(VanSoestHatze::new(p).unwrap_err().field, "b_act");
    }

    #[test]
    fn trains_group_pulses_as_the_authors_do() {
        // 100 Hz pulses 5 ms wide, 4 of them, then 3 more after 0.5 s
        let mut pulses: Vec<(f64, f64)> = (0..4)
            .map(|k| (0.1 + 0.01 * k as f64, 0.105 + 0.01 * k as f64))
            .collect();
        pulses.extend((0..3).map(|k| (0.6 + 0.01 * k as f64, 0.6055 + 0.01 * k as f64)));
        let t = pulse_trains(&pulses);
        assert_eq!(t.len(), 2);
        assert_eq!(t[0], (0.1, 0.135));
        assert!((t[1].1 - 0.6255).abs() < 1e-12);
        assert!(pulse_trains(&[]).is_empty());
    }

    /// An isometric tetanus at a constant length: the force rises to the model's own
    /// isometric steady state (q·F_iso + F_PEE at the balanced CE length) and the
    /// integration converges (the force at rtol 1e-7 against 1e-10).
    #[test]
    fn isometric_tetanus_reaches_the_steady_state_and_converges() {
        let m = model();
        let n = 2001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 5e-4).collect();
        let l = vec![0.0455; n];
        let blocks = [(0.1, 0.8)];
        let run = |rtol| {
            m.simulate(
                &t,
                &l,
                &blocks,
                Tolerance {
                    rtol,
                    atol: 1e-12,
                    max_step_s: 1e-3,
                },
            )
            .unwrap()
        };
        let (a, b) = (run(1e-7), run(1e-10));
        let worst = a
            .fsee_n
            .iter()
            .zip(&b.fsee_n)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "{worst}");
        // at 0.8 s the calcium has had 13 time constants: γ ≈ 1, forces balanced
        let k = 1600;
        let (g, lc) = (b.gamma[k], b.lcerel[k]);
        assert!((g - 1.0).abs() < 1e-4, "{g}");
        let p = rat1();
        let lce = lc * p.lce_opt;
        let want = m.active_state(g, lc) * m.force_length(lc).0 * p.fmax + m.pee_force(lce).0;
        assert!(
            (b.fsee_n[k] - want).abs() < 1e-3,
            "{} vs {want}",
            b.fsee_n[k]
        );
        // relaxed at the end
        assert!(b.fsee_n[n - 1] < 0.2 * b.fsee_n[k]);
    }
}
