//! The two-element Hill model of Perreault, Heckman & Sandercock (cat soleus): a contractile
//! element (CE) in series with a piecewise-exponential series-elastic element (SE).

use crate::element::elastic::{PiecewiseExponentialSpring, SlackExponentialSpring};
use crate::element::force_length::OttenForceLength;
use crate::element::force_velocity::HillForceVelocity;
use crate::element::table::{HermiteTable, Tabulable};
use crate::element::{Elastic, Eval, ForceLength, ForceVelocity, InvertibleForceVelocity};
use crate::model::{
    bisect, newton_near, solve_bracketed, Drive, ForceUnit, MuscleModel, ParamInfo,
};
use crate::{non_negative, positive, ParamError, SimError};
use serde::{Deserialize, Serialize};

/// Parameters of [`TwoElement`]. Units are in the names. The nine shape parameters are the
/// three of the force-length curve, the four of the force-velocity curve and the two of the
/// series spring; `f_max_n`, the geometry and the capacity floor complete the model. The
/// three `pe_*` parameters describe an optional parallel-elastic element, off by default
/// (`pe_scale = 0`), as in the paper.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TwoElementParams {
    pub f_max_n: f64,
    pub l_opt_mm: f64,
    pub tendon_slack_mm: f64,
    pub pennation_deg: f64,
    pub fl_omega: f64,
    pub fl_beta: f64,
    pub fl_rho: f64,
    pub v_max_lopt_per_s: f64,
    pub fv_curvature: f64,
    pub fv_f_ecc: f64,
    pub fv_ecc_slope_ratio: f64,
    pub tendon_strain_at_fmax: f64,
    pub tendon_k_toe: f64,
    pub force_capacity_floor: f64,
    pub pe_scale: f64,
    pub pe_shape: f64,
    pub pe_slack_lopt: f64,
}

impl TwoElementParams {
    /// Every parameter's name, as in the TOML files and [`Self::field_mut`].
    pub const NAMES: [&'static str; 17] = [
        "f_max_n",
        "l_opt_mm",
        "tendon_slack_mm",
        "pennation_deg",
        "fl_omega",
        "fl_beta",
        "fl_rho",
        "v_max_lopt_per_s",
        "fv_curvature",
        "fv_f_ecc",
        "fv_ecc_slope_ratio",
        "tendon_strain_at_fmax",
        "tendon_k_toe",
        "force_capacity_floor",
        "pe_scale",
        "pe_shape",
        "pe_slack_lopt",
    ];

    /// The parameter called `name`, for fitters that address parameters by name.
    pub fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "f_max_n" => &mut self.f_max_n,
            "l_opt_mm" => &mut self.l_opt_mm,
            "tendon_slack_mm" => &mut self.tendon_slack_mm,
            "pennation_deg" => &mut self.pennation_deg,
            "fl_omega" => &mut self.fl_omega,
            "fl_beta" => &mut self.fl_beta,
            "fl_rho" => &mut self.fl_rho,
            "v_max_lopt_per_s" => &mut self.v_max_lopt_per_s,
            "fv_curvature" => &mut self.fv_curvature,
            "fv_f_ecc" => &mut self.fv_f_ecc,
            "fv_ecc_slope_ratio" => &mut self.fv_ecc_slope_ratio,
            "tendon_strain_at_fmax" => &mut self.tendon_strain_at_fmax,
            "tendon_k_toe" => &mut self.tendon_k_toe,
            "force_capacity_floor" => &mut self.force_capacity_floor,
            "pe_scale" => &mut self.pe_scale,
            "pe_shape" => &mut self.pe_shape,
            "pe_slack_lopt" => &mut self.pe_slack_lopt,
            _ => return None,
        })
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        self.clone().field_mut(name).map(|v| *v)
    }
}

impl Default for TwoElementParams {
    fn default() -> Self {
        super::presets::cat_soleus()
    }
}

/// Two-element Hill model (Perreault, Heckman & Sandercock, eq. 1), lengths in mm, forces in N.
///
/// ```text
/// state:    L_CE (fibre length, mm)
/// tendon:   L_T = L_MT − L_CE·cos α,  ε = (L_T − L_slack)/L_slack,  F_T = F_max·F_SE(ε)
/// CE:       F_CE·cos α = F_max · max(A·F_LT(L_CE/l_opt)·cos α, δ) · F_FV(v_CE/l_opt)
/// balance:  F_T = F_CE·cos α  ⇒  v_CE = l_opt · F_FV⁻¹( F_SE(ε) / max(A·F_LT·cos α, δ) )
/// ```
///
/// With the optional parallel-elastic element (PE, parallel to the CE along the fibre,
/// [`SlackExponentialSpring`] in fibre strain past `pe_slack_lopt`):
///
/// ```text
/// F_PE     = F_max · pe_scale · (exp(pe_shape·(L_CE/l_opt − pe_slack_lopt)) − 1)   (0 below slack)
/// balance: F_T = F_CE·cos α + F_PE·cos α
///          ⇒ v_CE = l_opt · F_FV⁻¹( max(F_SE(ε) − F̃_PE·cos α, 0) / max(A·F_LT·cos α, δ) )
/// ```
///
/// The PE is myolab's addition for recordings with passive force (Herzog & Leonard 2002,
/// `docs/models.md` §2); with `pe_scale = 0` the model is the paper's. Where the PE alone
/// pulls harder than the tendon, the CE shortens at `v_max` (ratio clamped at 0).
///
/// α is a constant pennation angle (7° for cat soleus; the paper's model has none, and at 7°
/// `cos α = 0.9925`). `δ` (`force_capacity_floor`, default 0.01) keeps the inverse
/// force-velocity defined at zero activation or zero force-length: it changes the model only
/// where `A·F_LT·cos α < δ`, i.e. below 1 % of maximum force capacity, where the CE would
/// otherwise offer no resistance and the equation is singular (the role of Thelen's minimum
/// activation of 0.01). With `A = 0` the muscle then rests with a tendon force of `δ·F_max`
/// at most. Smaller `δ` is allowed and makes the system stiffer (`∂v/∂L_CE ∝ 1/δ`): use
/// the implicit integrator then.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoElement {
    params: TwoElementParams,
    fl: Tabulable<OttenForceLength>,
    fv: HillForceVelocity,
    se: Tabulable<PiecewiseExponentialSpring>,
    pe: SlackExponentialSpring,
    cos_alpha: f64,
}

impl TwoElement {
    pub fn new(params: TwoElementParams) -> Result<Self, ParamError> {
        let p = params;
        positive("f_max_n", p.f_max_n)?;
        positive("l_opt_mm", p.l_opt_mm)?;
        positive("tendon_slack_mm", p.tendon_slack_mm)?;
        non_negative("pennation_deg", p.pennation_deg)?;
        if p.pennation_deg >= 60.0 {
            return Err(ParamError::new(
                "pennation_deg",
                p.pennation_deg,
                "must be < 60°",
            ));
        }
        // δ = 0 is allowed: the balance is then exact wherever A·F_LT·cos α > 0, and runs
        // whose activation touches 0 are refused (`check_activation_range`)
        non_negative("force_capacity_floor", p.force_capacity_floor)?;
        positive("pe_slack_lopt", p.pe_slack_lopt)?;
        if p.force_capacity_floor >= 0.5 {
            return Err(ParamError::new(
                "force_capacity_floor",
                p.force_capacity_floor,
                "must be < 0.5 (it is a regularisation, not a force level)",
            ));
        }
        Ok(Self {
            fl: Tabulable::exact(OttenForceLength::new(p.fl_omega, p.fl_beta, p.fl_rho)?),
            fv: HillForceVelocity::new(
                p.v_max_lopt_per_s,
                p.fv_curvature,
                p.fv_f_ecc,
                p.fv_ecc_slope_ratio,
            )?,
            se: Tabulable::exact(PiecewiseExponentialSpring::new(
                p.tendon_strain_at_fmax,
                p.tendon_k_toe,
            )?),
            pe: SlackExponentialSpring::new(p.pe_scale, p.pe_shape)?,
            cos_alpha: p.pennation_deg.to_radians().cos(),
            params,
        })
    }

    pub fn params(&self) -> &TwoElementParams {
        &self.params
    }

    /// The activations a run may give this model, `min ≤ A ≤ max` over the run: at most 1
    /// (A is a fraction of F_max, Perreault et al.), and, with `δ = 0`, above 0 throughout:
    /// where `A·F_LT·cos α = 0` the balance `F_SE = 0·F_FV(v)` has no solution for a taut
    /// tendon (`v_CE → ∞`), which only the floor regularises.
    pub fn check_activation_range(&self, min: f64, max: f64) -> Result<(), ParamError> {
        if max > 1.0 + 1e-12 {
            return Err(ParamError::new(
                "activation",
                max,
                "the two_element model is defined for activations in [0, 1]",
            ));
        }
        self.check_activation_floor(min)
    }

    /// The part of [`Self::check_activation_range`] that every use needs, whatever its
    /// ceiling (the inversion of Perreault et al. allows activations up to 2): with `δ = 0`
    /// the smallest activation `min` of the run must be above 0.
    pub fn check_activation_floor(&self, min: f64) -> Result<(), ParamError> {
        if self.params.force_capacity_floor == 0.0 && !(min > 0.0) {
            return Err(ParamError::new(
                "activation",
                min,
                "with force_capacity_floor = 0 the activation must stay above 0 throughout the run (at zero activation the force balance has no solution); give the activation an initial value above 0, or force_capacity_floor > 0",
            ));
        }
        Ok(())
    }

    /// The same muscle with its force-length curve and its tendon's exponential toe read
    /// from cubic Hermite tables (`element::table`) instead of their transcendental forms: an
    /// explicit option for speed. Force-length: `l = L_CE/l_opt` in [0.2, 2.0], 2¹² cells with a
    /// node at `l = 1`, where Otten's `|x|^ρ` is not twice differentiable (the two cells
    /// around it are evaluated exactly); tendon: the toe `0 < ε ≤ ε_toe`, 2⁹ cells; outside,
    /// the exact curves. Measured bound (tests): values within 1e-10 of F_max (force-length
    /// 4.4e-11, tendon 1.1e-12), slopes within 1e-7 of each curve's largest slope.
    pub fn with_tabulated_curves(mut self) -> Self {
        const FL_LO: f64 = 0.2;
        const FL_CELLS_BELOW_1: usize = 1 << 10;
        let h = (1.0 - FL_LO) / FL_CELLS_BELOW_1 as f64;
        // [0.2, 1] in 2¹⁰ cells, the same step up to 2.0 (1.25·2¹⁰ more cells)
        let cells = FL_CELLS_BELOW_1 + (1.0 / h).round() as usize;
        let fl = self.fl.exact;
        self.fl = Tabulable::exact(fl)
            .with_table(HermiteTable::new(|l| fl.force_length(l), FL_LO, h, cells))
            .exact_within(1.0 - 16.0 * h, 1.0 + 16.0 * h);
        let se = self.se.exact;
        let toe = se.strain_toe();
        // the toe's own slope at ε = 0 (the curve's is 0 from the left: a kink)
        self.se = Tabulable::exact(se).with_table(HermiteTable::new(
            |e| se.elastic_force(e.max(f64::MIN_POSITIVE)),
            0.0,
            toe / 512.0,
            512,
        ));
        self
    }

    /// Whether the curves are read from tables ([`Self::with_tabulated_curves`]).
    pub fn is_tabulated(&self) -> bool {
        self.fl.table().is_some()
    }

    /// Normalised tendon force at a tendon length (mm).
    fn tendon(&self, tendon_mm: f64) -> f64 {
        let ls = self.params.tendon_slack_mm;
        self.se.elastic_force((tendon_mm - ls) / ls).value
    }

    /// Capacity `max(A·F_LT·cos α, δ)` at fibre length `l_ce` (mm).
    fn capacity(&self, act: f64, l_ce: f64) -> f64 {
        if act * self.cos_alpha <= self.params.force_capacity_floor {
            return self.params.force_capacity_floor; // F_LT ≤ 1: the floor holds anyway
        }
        let fl = self.fl.force_length(l_ce / self.params.l_opt_mm).value;
        (act * fl * self.cos_alpha).max(self.params.force_capacity_floor)
    }

    /// Capacity and its derivative with respect to `l_ce` (mm).
    fn capacity_eval(&self, act: f64, l_ce: f64) -> Eval {
        if act * self.cos_alpha <= self.params.force_capacity_floor {
            return Eval::new(self.params.force_capacity_floor, 0.0);
        }
        let fl = self.fl.force_length(l_ce / self.params.l_opt_mm);
        let c = act * fl.value * self.cos_alpha;
        if c >= self.params.force_capacity_floor {
            Eval::new(c, act * fl.slope * self.cos_alpha / self.params.l_opt_mm)
        } else {
            Eval::new(self.params.force_capacity_floor, 0.0)
        }
    }

    /// Normalised parallel force along the tendon, `F̃_PE·cos α`, and its derivative with
    /// respect to `l_ce` (mm).
    fn parallel(&self, l_ce: f64) -> Eval {
        if !self.pe.is_active() {
            return Eval::ZERO;
        }
        let lo = self.params.l_opt_mm;
        let e = self.pe.elastic_force(l_ce / lo - self.params.pe_slack_lopt);
        Eval::new(e.value * self.cos_alpha, e.slope * self.cos_alpha / lo)
    }

    /// Fibre velocity (mm/s) at which the CE carries the normalised tendon force `f_t`.
    fn fibre_velocity(&self, act: f64, l_ce: f64, f_t: f64) -> f64 {
        self.fibre_velocity_with(act, l_ce, f_t, 0.0)
    }

    /// As [`Self::fibre_velocity`], with a further element in parallel with the CE carrying
    /// the normalised force `extra` along the tendon (a history element's).
    pub(crate) fn fibre_velocity_with(&self, act: f64, l_ce: f64, f_t: f64, extra: f64) -> f64 {
        self.fibre_velocity_scaled(act, l_ce, f_t, extra, 1.0)
    }

    /// As [`Self::fibre_velocity_with`], with the CE's capacity multiplied by `scale` (> 0; a
    /// history-dependent enhancement or depression of the active force).
    pub(crate) fn fibre_velocity_scaled(
        &self,
        act: f64,
        l_ce: f64,
        f_t: f64,
        extra: f64,
        scale: f64,
    ) -> f64 {
        let r =
            (f_t - self.parallel(l_ce).value - extra).max(0.0) / (self.capacity(act, l_ce) * scale);
        self.fv.velocity_at(r).value * self.params.l_opt_mm
    }

    /// The CE's force along the tendon, normalised, when the tendon carries `f_t`: what the
    /// parallel element does not carry.
    pub(crate) fn ce_force_normalised(&self, l_ce: f64, f_t: f64) -> f64 {
        (f_t - self.parallel(l_ce).value).max(0.0)
    }

    /// The normalised tendon force at fibre length `l_ce` (mm) under `drive`.
    pub(crate) fn tendon_force_normalised(&self, drive: Drive, l_ce: f64) -> f64 {
        self.normalised_tendon_force(drive, l_ce)
    }

    /// `cos α` of the (constant) pennation angle.
    pub(crate) fn cos_alpha(&self) -> f64 {
        self.cos_alpha
    }

    /// Normalised tendon force and its derivative with respect to `l_ce`.
    fn tendon_eval(&self, drive: Drive, l_ce: f64) -> Eval {
        match drive {
            Drive::Length { length_mm } => {
                let ls = self.params.tendon_slack_mm;
                let e = self
                    .se
                    .elastic_force((length_mm - l_ce * self.cos_alpha - ls) / ls);
                Eval::new(e.value, -e.slope * self.cos_alpha / ls)
            }
            Drive::Force { force } => Eval::new((force / self.params.f_max_n).max(0.0), 0.0),
        }
    }

    fn normalised_tendon_force(&self, drive: Drive, l_ce: f64) -> f64 {
        self.tendon_eval(drive, l_ce).value
    }

    /// Parameter documentation for `myolab models`.
    pub fn parameter_info() -> Vec<ParamInfo> {
        super::presets::cat_soleus_info()
    }
}

/// Where an inverted activation could not reproduce the force exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Inversion {
    /// The model with this activation carries the force exactly.
    Exact,
    /// The force is at or below what the capacity floor δ carries: every activation in
    /// `[0, δ/(F_LT·cos α)]` gives the same model, and 0 is returned.
    BelowFloor,
    /// The force needs more than the allowed maximum activation (or the CE would have to
    /// shorten at `v_max` or faster); the maximum is returned.
    Clipped,
}

/// One sample of an inverted activation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InvertedSample {
    pub activation: f64,
    pub fibre_length_mm: f64,
    pub fibre_velocity_mm_per_s: f64,
    pub status: Inversion,
}

impl TwoElement {
    /// The steady state at a constant muscle-tendon velocity `v_mt` (mm/s, lengthening
    /// positive) with the tendon length stationary, so that `v_CE = v_MT / cos α`:
    ///
    /// ```text
    /// F_SE(ε(L_MT, L_CE)) = max(A·F_LT(L_CE)·cos α, δ) · F_FV(v_CE/l_opt) + F̃_PE(L_CE)·cos α
    /// ```
    ///
    /// solved for `L_CE` by bracketed Newton. This is the model's prediction for the plateau
    /// of an isometric contraction (`v_mt = 0`), the steady phase of a ramp or isotonic
    /// contraction, and a slow passive stretch (`A = 0`). Returns `(L_CE in mm, force in N)`.
    // negated comparisons: NaN must take the error branch
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn steady_state(
        &self,
        activation: f64,
        length_mm: f64,
        velocity_mm_per_s: f64,
    ) -> Result<(f64, f64), SimError> {
        self.steady_state_near(activation, length_mm, velocity_mm_per_s, None)
    }

    /// [`Self::steady_state`] with the Newton iteration started at `guess_fibre_mm` (the
    /// fibre length of a neighbouring sample, say) when it lies inside the bracket; the same
    /// root to the solver's tolerance (1e-13 relative), in fewer steps.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn steady_state_near(
        &self,
        activation: f64,
        length_mm: f64,
        velocity_mm_per_s: f64,
        guess_fibre_mm: Option<f64>,
    ) -> Result<(f64, f64), SimError> {
        let err = SimError::NoSteadyState {
            length_mm,
            velocity_mm_per_s,
            activation,
        };
        let (ls, ca, lo_opt) = (
            self.params.tendon_slack_mm,
            self.cos_alpha,
            self.params.l_opt_mm,
        );
        let act = activation.max(0.0);
        let fv = self
            .fv
            .force_velocity(velocity_mm_per_s / (ca * lo_opt))
            .value;
        let hi = (length_mm - ls) / ca;
        if !(hi > 0.0) || !fv.is_finite() {
            return Err(err);
        }
        let g = |l: f64| {
            let e = self.se.elastic_force((length_mm - l * ca - ls) / ls);
            let c = self.capacity_eval(act, l);
            let p = self.parallel(l);
            (
                e.value - c.value * fv - p.value,
                -e.slope * ca / ls - c.slope * fv - p.slope,
            )
        };
        let near = guess_fibre_mm.and_then(|x0| newton_near(x0, 0.0, hi, g));
        let l = match near {
            Some(l) => l,
            None => {
                // at `lo` the tendon carries more than any CE (≤ F_FV) plus the PE at `hi` can
                let target = fv + self.parallel(hi).value + 0.5;
                let lo = (length_mm - ls * (1.0 + self.se.length_at(target))) / ca;
                solve_bracketed(lo, hi, g).filter(|&l| l > 0.0).ok_or(err)?
            }
        };
        Ok((l, self.tendon(length_mm - l * ca) * self.params.f_max_n))
    }

    /// The activation at which the model carries the measured force `force_n` (N) while the
    /// force changes at `dforce_n_per_s` and the muscle-tendon unit has length `length_mm`
    /// and velocity `velocity_mm_per_s` (Perreault et al., section II.E: "the input required
    /// to cause the Hill model to exactly recreate this force"). The equations are inverted
    /// in closed form, without integration:
    ///
    /// ```text
    /// ε    = F_SE⁻¹(F/F_max),   L_T = L_slack·(1 + ε),   L_CE = (L_MT − L_T)/cos α
    /// dL_T/dt = L_slack · (dF/dt / F_max) / F_SE'(ε)
    /// v_CE = (v_MT − dL_T/dt)/cos α
    /// A    = (F/F_max − F̃_PE(L_CE)·cos α) / (F_LT(L_CE/l_opt)·cos α·F_FV(v_CE/l_opt))
    /// ```
    ///
    /// Singular cases, each reported in [`InvertedSample::status`]: a slack tendon (F ≤ 0) or
    /// a force within what the capacity floor δ carries gives `A = 0` (`BelowFloor`); an
    /// activation above `max_activation`, or a CE that would have to shorten at `v_max` or
    /// faster (`F_FV = 0`), gives `A = max_activation` (`Clipped`).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn invert_activation(
        &self,
        length_mm: f64,
        velocity_mm_per_s: f64,
        force_n: f64,
        dforce_n_per_s: f64,
        max_activation: f64,
    ) -> InvertedSample {
        let (ls, ca, lo_opt, fmax) = (
            self.params.tendon_slack_mm,
            self.cos_alpha,
            self.params.l_opt_mm,
            self.params.f_max_n,
        );
        let f = force_n / fmax;
        if !(f > 0.0) {
            return InvertedSample {
                activation: 0.0,
                fibre_length_mm: (length_mm - ls) / ca,
                fibre_velocity_mm_per_s: velocity_mm_per_s / ca,
                status: Inversion::BelowFloor,
            };
        }
        let strain = self.se.length_at(f);
        let l_ce = (length_mm - ls * (1.0 + strain)) / ca;
        let k_t = self.se.elastic_force(strain).slope; // > 0 for strain > 0
        let v_t = ls * (dforce_n_per_s / fmax) / k_t;
        let v_ce = (velocity_mm_per_s - v_t) / ca;
        let fv = self.fv.force_velocity(v_ce / lo_opt).value;
        let fl = self.fl.force_length(l_ce / lo_opt).value;
        let active = f - self.parallel(l_ce).value;
        let sample = |activation, status| InvertedSample {
            activation,
            fibre_length_mm: l_ce,
            fibre_velocity_mm_per_s: v_ce,
            status,
        };
        if fv <= 0.0 {
            return sample(max_activation, Inversion::Clipped);
        }
        let capacity = active / fv;
        // relative margin: at the floor, round-off must not turn "any A below δ/(F_LT·cos α)"
        // into exactly that bound
        if capacity <= self.params.force_capacity_floor * (1.0 + 1e-9) {
            return sample(0.0, Inversion::BelowFloor);
        }
        let a = capacity / (fl * ca);
        if !(a <= max_activation) {
            return sample(max_activation, Inversion::Clipped);
        }
        sample(a, Inversion::Exact)
    }
}

/// Activation value (the two-element model has no activation-dependent shape).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Activation(pub f64);

impl MuscleModel<1> for TwoElement {
    type AtActivation = Activation;

    fn at_activation(&self, activation: f64) -> Activation {
        Activation(activation.max(0.0))
    }

    fn derivative(&self, p: &Activation, drive: Drive, y: &[f64; 1]) -> [f64; 1] {
        let f_t = self.normalised_tendon_force(drive, y[0]);
        [self.fibre_velocity(p.0, y[0], f_t)]
    }

    /// `d v_CE / d L_CE = l_opt · (dF_FV⁻¹/dr) · (n'·c − n·c')/c²`, `r = n/c`,
    /// `n = F_T − F_PE·cos α` (0 where clamped).
    fn jacobian(&self, p: &Activation, drive: Drive, y: &[f64; 1]) -> Option<[[f64; 1]; 1]> {
        let ft = self.tendon_eval(drive, y[0]);
        let pe = self.parallel(y[0]);
        let c = self.capacity_eval(p.0, y[0]);
        let num = ft.value - pe.value;
        if num < 0.0 {
            return Some([[0.0]]);
        }
        let dv = self.fv.velocity_at(num / c.value).slope;
        let dr = ((ft.slope - pe.slope) * c.value - num * c.slope) / (c.value * c.value);
        Some([[self.params.l_opt_mm * dv * dr]])
    }

    fn output_force(&self, _p: &Activation, drive: Drive, y: &[f64; 1]) -> f64 {
        self.normalised_tendon_force(drive, y[0]) * self.params.f_max_n
    }

    fn mtu_length(&self, drive: Drive, y: &[f64; 1]) -> f64 {
        match drive {
            Drive::Length { length_mm } => length_mm,
            Drive::Force { force } => {
                let strain = self.se.length_at((force / self.params.f_max_n).max(0.0));
                y[0] * self.cos_alpha + self.params.tendon_slack_mm * (1.0 + strain)
            }
        }
    }

    fn equilibrium(&self, p: &Activation, length_mm: f64) -> Result<[f64; 1], SimError> {
        // v = 0 ⇔ F_SE(ε) = capacity(L_CE) (F_FV(0) = 1). g decreases from > 0 (tendon
        // stretched to twice F_max) to < 0 (tendon slack).
        let ls = self.params.tendon_slack_mm;
        let hi = (length_mm - ls) / self.cos_alpha;
        let lo = (length_mm - ls * (1.0 + self.se.length_at(2.0))) / self.cos_alpha;
        let g = |l: f64| {
            self.tendon(length_mm - l * self.cos_alpha)
                - self.capacity(p.0, l)
                - self.parallel(l).value
        };
        bisect(lo, hi, g)
            .filter(|&l| l > 0.0)
            .map(|l| [l])
            .ok_or(SimError::NoEquilibrium { length_mm })
    }

    fn force_unit(&self) -> ForceUnit {
        ForceUnit::Newton
    }

    fn state_names(&self) -> [&'static str; 1] {
        ["fibre_length_mm"]
    }

    fn extra_names(&self) -> &'static [&'static str] {
        &[
            "fibre_velocity_mm_per_s",
            "tendon_length_mm",
            "fl_factor",
            "parallel_force_N",
        ]
    }

    fn extras(&self, p: &Activation, drive: Drive, y: &[f64; 1], out: &mut Vec<f64>) {
        let l_mt = self.mtu_length(drive, y);
        out.push(self.derivative(p, drive, y)[0]);
        out.push(l_mt - y[0] * self.cos_alpha);
        out.push(self.fl.force_length(y[0] / self.params.l_opt_mm).value);
        out.push(self.parallel(y[0]).value * self.params.f_max_n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::ForceVelocity;

    fn model() -> TwoElement {
        TwoElement::new(TwoElementParams::default()).unwrap()
    }

    #[test]
    fn tabulated_curves_stay_within_their_stated_bound() {
        let exact = model();
        let tab = model().with_tabulated_curves();
        assert!(tab.is_tabulated() && !exact.is_tabulated());
        let (mut dv, mut ds, mut max_slope): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for k in 0..=200_000 {
            let l = 0.15 + k as f64 * (2.1 - 0.15) / 200_000.0;
            let (a, b) = (exact.fl.force_length(l), tab.fl.force_length(l));
            dv = dv.max((a.value - b.value).abs());
            ds = ds.max((a.slope - b.slope).abs());
            max_slope = max_slope.max(a.slope.abs());
        }
        println!("force-length: value {dv:.2e}, slope {ds:.2e} of {max_slope:.2}");
        assert!(dv < 1e-10 && ds < 1e-7 * max_slope, "{dv} {ds}");
        let toe = exact.se.exact.strain_toe();
        let (mut dv, mut ds, mut max_slope): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for k in 0..=100_000 {
            let e = -0.01 + k as f64 * (3.0 * toe) / 100_000.0;
            let (a, b) = (exact.se.elastic_force(e), tab.se.elastic_force(e));
            dv = dv.max((a.value - b.value).abs());
            ds = ds.max((a.slope - b.slope).abs());
            max_slope = max_slope.max(a.slope.abs());
        }
        println!("tendon: value {dv:.2e}, slope {ds:.2e} of {max_slope:.2}");
        assert!(dv < 1e-10 && ds < 1e-7 * max_slope, "{dv} {ds}");
    }

    #[test]
    fn a_steady_state_from_a_guess_is_the_bracketed_root() {
        let m = model();
        for (act, len, v) in [
            (1.0, 66.0, 0.0),
            (0.3, 60.0, -20.0),
            (0.0, 70.0, 5.0),
            (0.8, 55.0, 40.0),
        ] {
            let (l, f) = m.steady_state(act, len, v).unwrap();
            // close, far, outside the bracket, not a number: the same root
            for guess in [l + 1e-4, l - 0.5, l * 1.5, -3.0, 1e9, f64::NAN] {
                let (lg, fg) = m.steady_state_near(act, len, v, Some(guess)).unwrap();
                assert!(
                    (lg - l).abs() <= 1e-11 * l && (fg - f).abs() <= 1e-9 * f.abs().max(1e-9),
                    "a = {act}, L = {len}, v = {v}, guess {guess}: {lg} vs {l}, {fg} vs {f}"
                );
            }
        }
        // no steady state stays an error with any guess
        assert!(m.steady_state_near(1.0, 1.0, 0.0, Some(0.5)).is_err());
    }

    #[test]
    fn a_zero_capacity_floor_is_allowed_above_zero_activation_only() {
        let with = |d: f64| {
            TwoElement::new(TwoElementParams {
                force_capacity_floor: d,
                ..TwoElementParams::default()
            })
        };
        assert!(with(-1e-3).is_err());
        let m = with(0.0).unwrap();
        assert!(m.check_activation_range(1e-6, 1.0).is_ok());
        let e = m.check_activation_range(0.0, 1.0).unwrap_err();
        assert_eq!((e.field, e.value), ("activation", 0.0));
        assert!(m.check_activation_range(0.5, 1.2).is_err());
        // with the default floor, zero activation is fine and the ceiling still holds
        let d = model();
        assert!(d.check_activation_range(0.0, 1.0).is_ok());
        assert!(d.check_activation_range(0.0, 1.01).is_err());
        // above zero activation the balance is exact: the equilibrium carries A·F_LT·cos α
        let p = m.at_activation(0.2);
        let y = m.equilibrium(&p, 65.0).unwrap();
        let f = m.output_force(&p, Drive::Length { length_mm: 65.0 }, &y);
        assert!(f > 0.0 && f.is_finite());
        let v = m.derivative(&p, Drive::Length { length_mm: 65.0 }, &y)[0];
        assert!(v.abs() < 1e-6, "at rest: {v} mm/s");
    }

    #[test]
    fn isometric_equilibrium_balances_forces() {
        let m = model();
        for act in [0.0, 0.2, 1.0] {
            let y = m.equilibrium(&Activation(act), 65.0).unwrap();
            let d = m.derivative(&Activation(act), Drive::Length { length_mm: 65.0 }, &y);
            assert!(d[0].abs() < 1e-6, "act {act}: v = {}", d[0]);
        }
    }

    #[test]
    fn tetanic_plateau_equals_fmax_times_force_length_at_equilibrium() {
        let m = model();
        let y = m.equilibrium(&Activation(1.0), 70.0).unwrap();
        let f = m.output_force(&Activation(1.0), Drive::Length { length_mm: 70.0 }, &y);
        let fl = m.fl.force_length(y[0] / m.params.l_opt_mm).value;
        let expect = m.params.f_max_n * fl * m.cos_alpha;
        assert!((f - expect).abs() < 1e-9 * expect, "{f} vs {expect}");
    }

    #[test]
    fn no_nan_or_negative_force_over_a_grid() {
        let m = model();
        for ia in 0..=10 {
            let act = ia as f64 / 10.0;
            for il in 0..=40 {
                let l_mt = 45.0 + il as f64;
                for il_ce in 1..=30 {
                    let l_ce = il_ce as f64 * 2.0;
                    let d =
                        m.derivative(&Activation(act), Drive::Length { length_mm: l_mt }, &[l_ce]);
                    let f = m.output_force(
                        &Activation(act),
                        Drive::Length { length_mm: l_mt },
                        &[l_ce],
                    );
                    assert!(
                        d[0].is_finite() && f.is_finite() && f >= 0.0,
                        "act {act} L_MT {l_mt} L_CE {l_ce}"
                    );
                }
            }
        }
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        let m = model();
        for &(act, l_mt, l_ce) in &[
            (1.0, 65.0, 37.0),
            (0.3, 70.0, 40.0),
            (0.05, 60.0, 33.0),
            (0.6, 72.0, 44.0),
        ] {
            let drive = Drive::Length { length_mm: l_mt };
            let p = Activation(act);
            let j = m.jacobian(&p, drive, &[l_ce]).unwrap()[0][0];
            let h = 1e-6;
            let fd = (m.derivative(&p, drive, &[l_ce + h])[0]
                - m.derivative(&p, drive, &[l_ce - h])[0])
                / (2.0 * h);
            assert!(
                (j - fd).abs() < 1e-5 * fd.abs().max(1.0),
                "act {act}: {j} vs {fd}"
            );
        }
    }

    #[test]
    fn parallel_element_adds_passive_force_and_keeps_the_jacobian_exact() {
        let p = TwoElementParams {
            pe_scale: 0.03,
            pe_shape: 6.0,
            ..Default::default()
        };
        let m = TwoElement::new(p).unwrap();
        let off = model();
        // passive equilibrium at a long length: the PE carries force, the paper's model not
        let y = m.equilibrium(&Activation(0.0), 75.0).unwrap();
        let f = m.output_force(&Activation(0.0), Drive::Length { length_mm: 75.0 }, &y);
        let y0 = off.equilibrium(&Activation(0.0), 75.0).unwrap();
        let f0 = off.output_force(&Activation(0.0), Drive::Length { length_mm: 75.0 }, &y0);
        let x = y[0] / p.l_opt_mm - 1.0;
        let pe = p.f_max_n * 0.03 * ((6.0 * x).exp() - 1.0) * m.cos_alpha;
        assert!(x > 0.0 && (f - f0 - pe).abs() < 0.02 * pe, "{f} {f0} {pe}");
        for &(act, l_mt, l_ce) in &[(1.0, 70.0, 41.0), (0.2, 75.0, 45.0), (0.0, 72.0, 44.0)] {
            let drive = Drive::Length { length_mm: l_mt };
            let a = Activation(act);
            let j = m.jacobian(&a, drive, &[l_ce]).unwrap()[0][0];
            let h = 1e-6;
            let fd = (m.derivative(&a, drive, &[l_ce + h])[0]
                - m.derivative(&a, drive, &[l_ce - h])[0])
                / (2.0 * h);
            assert!(
                (j - fd).abs() < 1e-5 * fd.abs().max(1.0),
                "act {act}: {j} vs {fd}"
            );
        }
        // PE pulling harder than the tendon: the fibre shortens at v_max, finite
        let v = m.derivative(&Activation(0.5), Drive::Length { length_mm: 60.0 }, &[55.0])[0];
        assert!((v + p.v_max_lopt_per_s * p.l_opt_mm).abs() < 1e-9, "{v}");
    }

    #[test]
    fn force_velocity_is_recovered_through_the_model() {
        // for a given tendon force above capacity the fibre must lengthen, below it shorten
        let m = model();
        let y = [38.0];
        let drive = Drive::Force {
            force: 0.5 * m.params.f_max_n,
        };
        let v = m.derivative(&Activation(1.0), drive, &y)[0];
        assert!(v < 0.0);
        let r = m.fv.force_velocity(v / m.params.l_opt_mm).value;
        assert!((r * m.capacity(1.0, 38.0) - 0.5).abs() < 1e-12);
    }
}
