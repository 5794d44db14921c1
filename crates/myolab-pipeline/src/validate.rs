//! `fit` and `validate`: the cat-soleus method on recordings (Perreault et al., II.E-F), as
//! data, and the four-element model (Blümel et al.) fitted and scored on traces the same
//! way. The front ends (the CLI's files and figures, Python's dicts) present these values;
//! they compute nothing of their own.

use crate::error::{ConfigError, Error, Result};
use crate::muscle::{Model, ModelTable};
use crate::plan::{self, ActivationSource, Inverted, Plan, TrialData, WindowActivation};
use myolab_core::activation::{ActivationSignal, StimulusActivation};
use myolab_core::metrics;
use myolab_core::model::history::{EnhancementParams, History, TitinParams};
use myolab_core::model::{FourElementMassless, FourElementParams, TwoElement, TwoElementParams};
use myolab_fit::hill::{HillFit, HillFitted, TraceIntegrator};
use myolab_fit::trace::TraceModel;
use myolab_fit::Options;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// One fitted parameter in the report.
#[derive(Debug, Clone, Serialize)]
pub struct Estimate {
    pub name: String,
    pub value: f64,
    pub std_error: f64,
    pub initial: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct FitReport {
    pub estimates: Vec<Estimate>,
    pub correlation: Vec<Vec<f64>>,
    pub rmse_n: f64,
    pub iterations: usize,
    pub converged: bool,
    pub reason: String,
    pub residuals: usize,
    pub windows: Vec<WindowReport>,
    pub seconds: f64,
    /// Why the fit cannot be trusted as it stands ([`fit_problems`]); empty for a sound fit.
    pub problems: Vec<FitProblem>,
}

/// One reason not to trust a fit: a parameter the data do not determine (and what recording
/// would), a pair that cannot be told apart, or no convergence.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FitProblem {
    /// The parameter concerned, if one.
    pub parameter: Option<String>,
    pub problem: String,
    /// The kind of recording that determines the parameter.
    pub determined_by: Option<&'static str>,
}

impl std::fmt::Display for FitProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(p) = &self.parameter {
            write!(f, "`{p}`: ")?;
        }
        write!(f, "{}", self.problem)?;
        if let Some(d) = self.determined_by {
            write!(f, "; it is determined by {d}")?;
        }
        Ok(())
    }
}

/// The recording that determines a two-element parameter (Perreault et al.'s staged
/// estimation: passive, force-length, series elasticity, force-velocity).
pub fn determined_by(parameter: &str) -> &'static str {
    match parameter {
        "f_max_n" => "an isometric tetanus near optimal length",
        "l_opt_mm" | "fl_omega" | "fl_beta" | "fl_rho" | myolab_fit::hill::LENGTH_OFFSET => {
            "isometric tetani at several lengths, on both sides of the force-length peak"
        }
        "v_max_lopt_per_s" | "fv_curvature" => {
            "shortening at several known speeds under full activation (isovelocity ramps or quick releases)"
        }
        "fv_f_ecc" | "fv_ecc_slope_ratio" => "active lengthening at several known speeds",
        "tendon_slack_mm" | "tendon_strain_at_fmax" | "tendon_k_toe" => {
            "a quick release or quick stretch during a tetanus (series elasticity)"
        }
        "pe_scale" | "pe_shape" | "pe_slack_lopt" => {
            "passive stretches to several lengths beyond the slack length"
        }
        "force_capacity_floor" => "the relaxed muscle's force during a stretch",
        // the four-element model's
        "f_max_mn" => "an isometric tetanus near optimal length",
        "curv_omega" => "isometric tetani at several lengths, on both sides of the force-length peak",
        "k1_un" | "k2_per_mm" => "passive stretches to several lengths",
        "k3_per_mm2" => "a quick release or quick stretch during a tetanus (series elasticity)",
        "c_pos" | "v_max_scale_mm_per_s" => {
            "shortening at several known speeds under full activation (isovelocity ramps or quick releases)"
        }
        "c_neg" | "v_max_neg_mm_per_s" => "active lengthening at several known speeds",
        "gompertz_a" | "gompertz_b" => {
            "shortening at several activation levels (tetani at several stimulation rates, then releases)"
        }
        "damping_shortening_s_per_mm" | "damping_lengthening_s_per_mm" => {
            "fast movements under stimulation, where the damper's force (proportional to the CE's speed) is large"
        }
        "mass_mg" => "nothing a lever records: the characterized four-element model is massless",
        "pennation_deg" => "a measurement of fibre length or angle (force alone does not)",
        "tau_act_s" | "tau_deact_s" | "tau_s" | "pulse_width_s" | "emd_s" => {
            "a twitch and a tetanus (their rise, relaxation and fusion)"
        }
        _ => "a recording in which it changes the force",
    }
}

/// Correlations at or beyond this magnitude mean two parameters cannot be told apart (JᵀJ
/// is near-singular along their combination).
pub const MAX_CORRELATION: f64 = 0.999;

/// Why a fit cannot be trusted (issue 13, "honest fits"): not converged; a standard error
/// that is NaN, zero or larger than the value itself (the data do not determine the
/// parameter: a singular or near-singular JᵀJ); a pair correlated beyond
/// [`MAX_CORRELATION`]; a value on its bound (within 1e-6 of the interval's width, or a
/// positive parameter shrunk below 1e-6 of its start).
pub fn fit_problems(
    free: &[myolab_fit::hill::FreeParameter],
    fit: &myolab_fit::Fit,
) -> Vec<FitProblem> {
    use myolab_fit::Bound;
    let mut out = Vec::new();
    if !fit.converged {
        out.push(FitProblem {
            parameter: None,
            problem: format!(
                "not converged ({} after {} iterations)",
                fit.reason, fit.iterations
            ),
            determined_by: None,
        });
    }
    for (k, f) in free.iter().enumerate() {
        let (v, se) = (fit.params[k], fit.std_errors[k]);
        let problem = if !(se.is_finite() && se > 0.0) {
            Some(format!(
                "standard error {se}: the data do not determine it (JᵀJ is singular)"
            ))
        } else if se > v.abs() {
            Some(format!(
                "{v:.6} ± {se:.4}: the standard error exceeds the value, the data do not determine it"
            ))
        } else {
            let on_bound = match f.bound {
                Bound::Interval(lo, hi) => {
                    let tol = 1e-6 * (hi - lo);
                    if v - lo <= tol {
                        Some(lo)
                    } else if hi - v <= tol {
                        Some(hi)
                    } else {
                        None
                    }
                }
                Bound::Positive if v <= 1e-6 * f.initial.abs() => Some(0.0),
                _ => None,
            };
            on_bound.map(|b| format!("{v:.6} is on its bound {b}: the fit wants it beyond"))
        };
        if let Some(problem) = problem {
            out.push(FitProblem {
                parameter: Some(f.name.clone()),
                problem,
                determined_by: Some(determined_by(&f.name)),
            });
        }
    }
    for k in 0..free.len() {
        for l in k + 1..free.len() {
            let c = fit.correlation[k][l];
            if c.abs() >= MAX_CORRELATION {
                out.push(FitProblem {
                    parameter: Some(format!("{} and {}", free[k].name, free[l].name)),
                    problem: format!(
                        "correlated {c:.4}: the data determine only a combination of the two"
                    ),
                    determined_by: Some(determined_by(&free[k].name)),
                });
            }
        }
    }
    out
}

#[derive(Debug, Clone, Serialize)]
pub struct WindowReport {
    pub window: String,
    pub rmse_n: f64,
}

/// The file `myolab fit` writes: a model table any plan or experiment can load, the
/// length offset, and the fit report.
/// Generic over its model table: the two-element family's ([`FittedModel`], with its history
/// elements) or another seed model's ([`crate::muscle::ModelTable`], muscle files).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FittedFile<M = FittedModel> {
    pub model: M,
    pub length_offset_mm: f64,
    /// How the stimulus becomes activation (muscle files of `myolab characterize`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activation: Option<crate::muscle::ActivationFile>,
    /// How the muscle's recordings are simulated (muscle files of `myolab characterize`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integration: Option<myolab_fit::hill::TraceIntegrator>,
    #[serde(default)]
    pub fit: Option<toml::Value>,
    /// The characterization's report (muscle files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub characterize: Option<toml::Value>,
    /// How the recordings were read (muscle files): the reader options `predict` applies
    /// where its command line gives none ([`crate::muscle::stored_reader`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recordings: Option<myolab_io::csv_source::ColumnMap>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FittedModel {
    pub kind: String,
    pub parameters: TwoElementParams,
    /// The titin element's parameters (`kind = "two_element_titin"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub titin: Option<TitinParams>,
    /// The phenomenological history terms' parameters (`kind = "two_element_enhanced"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enhancement: Option<EnhancementParams>,
}

impl FittedModel {
    /// The two-element model's parameters with `history` beside them, as a file holds them.
    pub fn new(parameters: TwoElementParams, history: Option<History>) -> Self {
        let (titin, enhancement) = match history {
            None => (None, None),
            Some(History::Titin(t)) => (Some(t), None),
            Some(History::Enhancement(e)) => (None, Some(e)),
        };
        Self {
            kind: history.map_or("two_element", |h| h.kind()).into(),
            parameters,
            titin,
            enhancement,
        }
    }

    /// The history element the file's kind and tables give; refused when they disagree.
    pub fn history(&self) -> std::result::Result<Option<History>, String> {
        let h = match (self.kind.as_str(), self.titin, self.enhancement) {
            ("two_element", None, None) => None,
            ("two_element_titin", Some(t), None) => Some(History::Titin(t)),
            ("two_element_enhanced", None, Some(e)) => Some(History::Enhancement(e)),
            ("two_element" | "two_element_titin" | "two_element_enhanced", _, _) => {
                return Err(format!(
                    "model kind `{}` with [model.titin] {} and [model.enhancement] {}: two_element takes neither table, two_element_titin [model.titin], two_element_enhanced [model.enhancement]",
                    self.kind,
                    if self.titin.is_some() { "given" } else { "absent" },
                    if self.enhancement.is_some() { "given" } else { "absent" }
                ))
            }
            (other, _, _) => {
                return Err(format!(
                    "model kind `{other}`: expected two_element, two_element_titin or two_element_enhanced"
                ))
            }
        };
        if let Some(h) = &h {
            h.check().map_err(|e| e.to_string())?;
        }
        Ok(h)
    }
}

/// A fitted model: the two-element model (or the four-element model, massless), the length
/// offset (mm), the stimulus-driven activation (when the plan has one) and the report.
#[derive(Debug, Clone)]
pub struct Fitted {
    pub model: Model,
    pub length_offset_mm: f64,
    pub activation: Option<StimulusActivation>,
    /// The history element beside the Hill model, when the plan's model has one.
    pub history: Option<History>,
    pub report: FitReport,
}

/// Read and parse a plan; returns the plan and its text (to locate later errors).
pub fn load_plan(path: &Path) -> Result<(Plan, String)> {
    crate::text::load_toml(path)
}

/// Fit the plan's [fit] table to the loaded trials.
pub fn fit_plan(plan: &Plan, data: &BTreeMap<String, TrialData>) -> Result<Fitted> {
    let fit_cfg = plan
        .fit
        .as_ref()
        .ok_or(Error::Plan("the plan has no [fit] table"))?;
    let mut opts = Options::default().on_all_threads();
    if let Some(n) = fit_cfg.max_iterations {
        opts.max_iterations = n;
    }
    let started = std::time::Instant::now();
    let base = match plan::plan_model(&plan.model)?.0 {
        Model::TwoElement(base) => base,
        Model::FourElement(base) => {
            let problem = plan.four_element_fit(fit_cfg, *TraceModel::params(&base), data)?;
            let fitted = problem.run(opts)?;
            let report = FitReport::of_trace(&problem, &fitted, started.elapsed().as_secs_f64());
            // the activation is the plan's only when its windows or predictions name one
            let has_activation = plan.stimulus_activation()?.is_some();
            return Ok(Fitted {
                model: Model::FourElement(fitted.model),
                length_offset_mm: fitted.length_offset_mm,
                activation: has_activation.then_some(fitted.stimulus_activation),
                history: None,
                report,
            });
        }
    };
    let problem = plan.hill_fit(fit_cfg, *base.params(), data)?;
    let fitted = problem.run(opts)?;
    let report = FitReport::new(&problem, &fitted, started.elapsed().as_secs_f64());
    let HillFitted {
        params,
        length_offset_mm,
        stimulus_activation,
        history,
        ..
    } = fitted;
    Ok(Fitted {
        model: Model::TwoElement(TwoElement::new(params)?),
        length_offset_mm,
        activation: stimulus_activation,
        history,
        report,
    })
}

impl FitReport {
    /// The report of `fitted`, the fit of `problem`, which took `seconds`.
    pub fn new(problem: &HillFit, fitted: &HillFitted, seconds: f64) -> Self {
        use myolab_fit::Residuals;
        Self::from_parts(
            &problem.free,
            &fitted.fit,
            problem.n_residuals(),
            &fitted.window_rmse_n,
            seconds,
        )
    }

    /// The report of `fitted`, the trace fit of `problem`, which took `seconds`.
    pub fn of_trace<M: TraceModel>(
        problem: &myolab_fit::trace::TraceFit<M>,
        fitted: &myolab_fit::trace::TraceFitted<M>,
        seconds: f64,
    ) -> Self {
        use myolab_fit::Residuals;
        Self::from_parts(
            &problem.free,
            &fitted.fit,
            problem.n_residuals(),
            &fitted.window_rmse_n,
            seconds,
        )
    }

    /// The report of `fit`, the fit of `free` to `residuals` residuals, with the RMS
    /// residual (N) per window.
    fn from_parts(
        free: &[myolab_fit::hill::FreeParameter],
        fit: &myolab_fit::Fit,
        residuals: usize,
        window_rmse_n: &[(String, f64)],
        seconds: f64,
    ) -> Self {
        FitReport {
            estimates: free
                .iter()
                .enumerate()
                .map(|(k, f)| Estimate {
                    name: f.name.clone(),
                    value: fit.params[k],
                    std_error: fit.std_errors[k],
                    initial: f.initial,
                })
                .collect(),
            correlation: fit.correlation.clone(),
            rmse_n: fit.rmse,
            iterations: fit.iterations,
            converged: fit.converged,
            reason: fit.reason.to_string(),
            residuals,
            windows: window_rmse_n
                .iter()
                .map(|(window, rmse_n)| WindowReport {
                    window: window.clone(),
                    rmse_n: *rmse_n,
                })
                .collect(),
            seconds,
            problems: fit_problems(free, fit),
        }
    }

    /// The one rule for a poor fit: refused ([`Error::PoorFit`]) unless `accept_poor_fit`.
    pub fn check(&self, accept_poor_fit: bool) -> Result<()> {
        if self.problems.is_empty() || accept_poor_fit {
            return Ok(());
        }
        Err(Error::PoorFit {
            problems: self.problems.iter().map(|p| p.to_string()).collect(),
        })
    }
}

impl Fitted {
    /// The model's kind, as its file's `[model] kind` says it (a history element's kind
    /// names the two-element model with it).
    pub fn kind(&self) -> &'static str {
        self.history.map_or(self.model.kind(), |h| h.kind())
    }

    /// [`FitReport::check`] on this fit's report.
    pub fn check(&self, accept_poor_fit: bool) -> Result<()> {
        self.report.check(accept_poor_fit)
    }
}

/// The text of the file `myolab fit` writes for `fitted` (fitted by the plan at
/// `plan_path`): loadable by [`load_fitted`].
pub fn fitted_toml(fitted: &Fitted, plan_path: &Path) -> String {
    let file = FittedFile {
        model: fitted.model.table(fitted.history),
        length_offset_mm: fitted.length_offset_mm,
        activation: fitted
            .activation
            .as_ref()
            .map(crate::muscle::ActivationFile::from),
        integration: None,
        fit: Some(toml::Value::Table(report_table(&fitted.report))),
        characterize: None,
        recordings: None,
    };
    let mut s = format!(
        "# Written by `myolab fit {}`. [model] and length_offset_mm can be loaded with\n# `myolab validate PLAN --model THIS_FILE`; [fit] is the report.\n",
        plan_path.display()
    );
    s.push_str(&crate::text::compact_floats(
        &toml::to_string(&file).expect("a fitted file serialises"),
    ));
    s
}

/// The report as TOML-friendly data (TOML has no NaN-free guarantee for SEs: NaN is written
/// as the string "nan").
pub fn report_table(r: &FitReport) -> toml::Table {
    let num = |x: f64| {
        if x.is_finite() {
            toml::Value::Float(x)
        } else {
            toml::Value::String(format!("{x}"))
        }
    };
    let mut t = toml::Table::new();
    t.insert("converged".into(), toml::Value::Boolean(r.converged));
    t.insert("reason".into(), toml::Value::String(r.reason.clone()));
    t.insert(
        "iterations".into(),
        toml::Value::Integer(r.iterations as i64),
    );
    t.insert("rmse_n".into(), num(r.rmse_n));
    t.insert("residuals".into(), toml::Value::Integer(r.residuals as i64));
    let mut est = toml::map::Map::new();
    for e in &r.estimates {
        let mut m = toml::map::Map::new();
        m.insert("value".into(), num(e.value));
        m.insert("std_error".into(), num(e.std_error));
        m.insert("initial".into(), num(e.initial));
        est.insert(e.name.clone(), toml::Value::Table(m));
    }
    t.insert("estimates".into(), toml::Value::Table(est));
    t.insert(
        "correlation_order".into(),
        toml::Value::Array(
            r.estimates
                .iter()
                .map(|e| toml::Value::String(e.name.clone()))
                .collect(),
        ),
    );
    t.insert(
        "correlation".into(),
        toml::Value::Array(
            r.correlation
                .iter()
                .map(|row| toml::Value::Array(row.iter().map(|&x| num(x)).collect()))
                .collect(),
        ),
    );
    let mut w = toml::map::Map::new();
    for x in &r.windows {
        w.insert(x.window.clone(), num(x.rmse_n));
    }
    t.insert("window_rmse_n".into(), toml::Value::Table(w));
    t.insert(
        "problems".into(),
        toml::Value::Array(
            r.problems
                .iter()
                .map(|p| toml::Value::String(p.to_string()))
                .collect(),
        ),
    );
    t
}

/// The two-element file at `path`, whose `[model] kind` is `kind`; another family is
/// refused by its kind.
fn two_element_file(path: &Path, kind: &str) -> Result<(FittedFile, TwoElement)> {
    let bad = |problem: String| Error::Fitted {
        path: path.to_path_buf(),
        problem,
    };
    if !kind.starts_with("two_element") {
        // said as a kind, not as an unknown key of the two-element parameters
        return Err(bad(format!(
            "model kind `{kind}`: expected two_element, two_element_titin, two_element_enhanced or {}",
            <FourElementMassless as TraceModel>::KIND
        )));
    }
    let (f, _): (FittedFile, _) = crate::text::load_toml(path)?;
    f.model.history().map_err(bad)?;
    let m =
        TwoElement::new(f.model.parameters).map_err(|e| bad(format!("[model.parameters] {e}")))?;
    Ok((f, m))
}

/// A model file written by `myolab fit` or `myolab characterize`, loaded.
#[derive(Debug, Clone)]
pub struct LoadedModel {
    pub model: Model,
    pub length_offset_mm: f64,
    /// Its `[activation]` table (stimulus-driven activation), if any.
    pub activation: Option<StimulusActivation>,
    /// Its history element (`two_element_titin`, `two_element_enhanced`), if any.
    pub history: Option<History>,
    /// Its `[integration]` table (muscle files of `myolab characterize`), if any.
    pub integration: Option<TraceIntegrator>,
}

/// Read a file written by `myolab fit` or `myolab characterize`: the model (two-element, with
/// its history element if any, or four-element massless, by the file's `[model] kind`), the
/// length offset (mm), the stimulus-driven activation and the integration when the file has
/// them.
pub fn load_fitted(path: &Path) -> Result<LoadedModel> {
    let bad = |problem: String| Error::Fitted {
        path: path.to_path_buf(),
        problem,
    };
    let kind = crate::muscle::model_kind(path)?;
    let (model, history, length_offset_mm, activation, integration) = if kind
        == <FourElementMassless as TraceModel>::KIND
    {
        let (f, _): (FittedFile<ModelTable<FourElementParams>>, _) = crate::text::load_toml(path)?;
        let m = FourElementMassless::build(f.model.parameters)
            .map_err(|e| bad(format!("[model.parameters] {e}")))?;
        let at = (f.length_offset_mm, f.activation, f.integration);
        (Model::FourElement(m), None, at.0, at.1, at.2)
    } else {
        let (f, m) = two_element_file(path, &kind)?;
        let history = f.model.history().expect("checked by two_element_file");
        let at = (f.length_offset_mm, f.activation, f.integration);
        (Model::TwoElement(m), history, at.0, at.1, at.2)
    };
    let activation = activation
        .map(|a| a.build())
        .transpose()
        .map_err(|e| bad(format!("[activation] {e}")))?;
    Ok(LoadedModel {
        model,
        length_offset_mm,
        activation,
        history,
        integration,
    })
}

/// The fitted model's force through a whole fit trial, driven by the activation the fit used:
/// each fit window's activation inside the window, held from the preceding window between
/// windows (the first window's before it); a trial with a stimulus-driven window is driven by
/// its stimuli through `stimulus_activation` throughout. Returns the force (N) and the
/// activation per sample.
pub fn fitted_curve(
    plan: &Plan,
    m: &Model,
    history: Option<&History>,
    offset: f64,
    stimulus_activation: Option<&StimulusActivation>,
    d: &TrialData,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let driven = plan.fit.as_ref().is_some_and(|f| {
        f.windows
            .iter()
            .any(|w| w.trial == d.name && matches!(w.activation, WindowActivation::Stimulus(_)))
    });
    if let (true, Some(sa)) = (driven, stimulus_activation) {
        let act = sa.signal(&d.stimuli_s)?;
        let pred = plan::predict(m, history, offset, d, &act, plan.recordings.step_s)?;
        return Ok((pred, d.time_s.iter().map(|&t| act.value(t)).collect()));
    }
    let mut windows: Vec<(f64, f64, f64)> = plan
        .fit
        .as_ref()
        .map(|f| {
            f.windows
                .iter()
                .filter(|w| w.trial == d.name)
                .filter_map(|w| match w.activation {
                    WindowActivation::Level(a) => Some((w.start_s, w.end_s, a)),
                    WindowActivation::Stimulus(_) => None,
                })
                .collect()
        })
        .unwrap_or_default();
    windows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (t0, t1) = (d.time_s[0], d.time_s[d.time_s.len() - 1]);
    // the activation at t0: the last window started by then, else the first window's
    let mut current = windows
        .iter()
        .rev()
        .find(|w| w.0 <= t0)
        .or(windows.first())
        .map_or(0.0, |w| w.2);
    let (mut times, mut values) = (vec![t0], vec![current]);
    // a step a microsecond wide at each later window start (the signal interpolates linearly)
    for w in windows.iter().filter(|w| w.0 > t0 && w.0 <= t1) {
        if w.0 < t1 && w.0 - 1e-6 > *times.last().expect("not empty") {
            times.extend([w.0 - 1e-6, w.0]);
            values.extend([current, w.2]);
        }
        current = w.2;
    }
    if t1 > *times.last().expect("not empty") {
        times.push(t1);
        values.push(current);
    }
    let act = ActivationSignal::prescribed(times, values)?;
    let pred = plan::predict(m, history, offset, d, &act, plan.recordings.step_s)?;
    Ok((pred, d.time_s.iter().map(|&t| act.value(t)).collect()))
}

/// A trial's name as a file stem: letters, digits, `-` and `_` kept, anything else `_`.
pub fn file_stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A trial's name with its condition, when the plan gives one: `F45 (active stretch 6 → 9 mm)`.
pub fn trial_title(plan: &Plan, trial: &str) -> String {
    match plan
        .trials
        .iter()
        .find(|t| t.name == trial)
        .and_then(|t| t.condition.as_deref())
    {
        Some(c) => format!("{trial} ({c})"),
        None => trial.to_string(),
    }
}

/// One predicted trial in the summary.
#[derive(Debug, Clone, Serialize)]
pub struct TrialScore {
    pub name: String,
    pub activation: String,
    /// What `percent_rms` and `nrmsd` score: `force_n` (the force under the recorded
    /// length), or `shortening_mm` (an isotonic trial: the shortening from the lever's set
    /// length, which the model predicts against the lever).
    pub compared: &'static str,
    pub percent_rms: f64,
    pub nrmsd: f64,
    /// The force's RMSE (N), in either case (an isotonic trial's force is the lever's
    /// threshold while it yields).
    pub rmse_n: f64,
    /// The shortening's RMSE (mm), isotonic trials only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rmse_mm: Option<f64>,
    pub samples: usize,
    pub window_s: [f64; 2],
    pub inverted_below_floor: usize,
    pub inverted_clipped: usize,
    /// The figure's file name in the output folder.
    pub plot: String,
}

/// What `validate` reports (`validation.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Validation {
    pub plan: String,
    pub model: String,
    pub length_offset_mm: f64,
    pub fit: Option<FitReport>,
    pub trials: Vec<TrialScore>,
}

/// One [[predict]] table's prediction, sample by sample over its whole trial.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub trial: String,
    /// Predicted force (N) at each of the trial's samples.
    pub force_n: Vec<f64>,
    /// The activation that drove it, at each sample.
    pub activation: Vec<f64>,
    /// Predicted length (mm, on the recording's scale) at each sample: isotonic trials only.
    pub length_mm: Option<Vec<f64>>,
}

/// Where `validate` takes its model from.
#[derive(Debug, Clone, Copy)]
pub enum ModelSource<'a> {
    /// A file written by `myolab fit`.
    File(&'a Path),
    /// The plan's [fit] when it has one, else its [model] as given.
    Plan,
}

/// Everything `validate` produced.
#[derive(Debug, Clone)]
pub struct ValidationRun {
    pub validation: Validation,
    /// The model that predicted (loaded, fitted or the plan's).
    pub model: Model,
    /// The fitted model, when the plan's [fit] made it.
    pub fitted: Option<Fitted>,
    /// Per [[predict]] table, in order.
    pub predictions: Vec<Prediction>,
    /// The inverted activations, by source trial.
    pub inverted: BTreeMap<String, Inverted>,
}

/// The error of an `invert` prediction (at `table`) with a model that is not two-element.
fn invert_refused(table: &str, src: &str, kind: &str) -> Error {
    ConfigError::new(
        table,
        "activation",
        format!("`invert = \"{src}\"` inverts the two-element model (Perreault et al., II.E); a {kind} model is driven by a constant or by the trial's stimuli (`activation = {{ fit = \"low_pass\" }}`)"),
    )
    .into()
}

/// Fit or load the model, obtain each [[predict]]'s activation, predict and score it.
/// `plan_path` names the plan in the report.
pub fn validate(
    plan: &Plan,
    plan_path: &Path,
    data: &BTreeMap<String, TrialData>,
    source: ModelSource<'_>,
    accept_poor_fit: bool,
) -> Result<ValidationRun> {
    if plan.predictions.is_empty() {
        return Err(Error::Plan("the plan has no [[predict]] tables"));
    }
    // an inversion needs the two-element model: refused before any fit
    let inversions = |kind: &str| -> Result<()> {
        if kind.starts_with("two_element") {
            return Ok(());
        }
        let first = plan
            .predictions
            .iter()
            .enumerate()
            .find_map(|(i, p)| match &p.activation {
                ActivationSource::Invert(src) => Some((i, src)),
                _ => None,
            });
        match first {
            Some((i, src)) => Err(invert_refused(&format!("predict.{i}"), src, kind)),
            None => Ok(()),
        }
    };
    if matches!(source, ModelSource::Plan) {
        inversions(plan.model.kind.name())?;
    }
    let (m, offset, stimulus_activation, history, fitted, model_desc) = match source {
        ModelSource::File(mf) => {
            let l = load_fitted(mf)?;
            inversions(l.model.kind())?;
            (
                l.model,
                l.length_offset_mm,
                l.activation,
                l.history,
                None,
                mf.display().to_string(),
            )
        }
        ModelSource::Plan if plan.fit.is_some() => {
            let f = fit_plan(plan, data)?;
            f.check(accept_poor_fit)?;
            (
                f.model.clone(),
                f.length_offset_mm,
                f.activation,
                f.history,
                Some(f),
                "fitted by the plan's [fit]".to_string(),
            )
        }
        ModelSource::Plan => {
            let (m, history) = plan::plan_model(&plan.model)?;
            (
                m,
                plan.length_offset_mm()?,
                plan.stimulus_activation()?,
                history,
                None,
                "the plan's [model]".to_string(),
            )
        }
    };
    let mut inverted: BTreeMap<String, Inverted> = BTreeMap::new();
    let mut scores = Vec::new();
    let mut predictions = Vec::new();
    for (i, p) in plan.predictions.iter().enumerate() {
        let table = format!("predict.{i}");
        plan.trial_cfg(&p.trial, &table)?;
        let d = &data[&p.trial];
        let (act, label, floor, clipped) = match &p.activation {
            ActivationSource::Invert(src) => {
                plan.trial_ref(src, &table, "activation")?;
                let Model::TwoElement(two) = &m else {
                    return Err(invert_refused(&table, src, m.kind()));
                };
                if !inverted.contains_key(src) {
                    let inv = plan::invert(
                        two,
                        offset,
                        &data[src],
                        plan.recordings.smoothing_s,
                        plan.recordings.max_activation,
                    )?;
                    inverted.insert(src.clone(), inv);
                }
                let inv = &inverted[src];
                (
                    ActivationSignal::prescribed(inv.time_s.clone(), inv.activation.clone())?,
                    format!("inverted from {src}"),
                    inv.below_floor,
                    inv.clipped,
                )
            }
            ActivationSource::Constant(a) => {
                // the model's own domain check, as `simulate` applies it (issue 37 item 6:
                // `constant = 2.0` predicted 43 N at 698 % RMS here)
                if let Model::TwoElement(two) = &m {
                    two.check_activation_range(*a, *a).map_err(|e| {
                        ConfigError::new(&table, "activation", format!("`constant = {a}`: {e}"))
                    })?;
                }
                (
                    ActivationSignal::prescribed(
                        vec![d.time_s[0], d.time_s[d.time_s.len() - 1]],
                        vec![*a; 2],
                    )?,
                    format!("constant {a}"),
                    0,
                    0,
                )
            }
            ActivationSource::Fit(kind) => {
                let sa = stimulus_activation.as_ref().ok_or_else(|| {
                    ConfigError::new(
                        &table,
                        "activation",
                        format!("`fit = \"{kind}\"`: the model file has no [activation] table (fit it with a plan whose windows are stimulus-driven, or use `myolab characterize`)"),
                    )
                })?;
                let has = crate::muscle::ActivationFile::from(sa).kind();
                if has != kind {
                    return Err(ConfigError::new(
                        &table,
                        "activation",
                        format!("`fit = \"{kind}\"`, but the model's activation is {has}"),
                    )
                    .into());
                }
                if d.stimuli_s.is_empty() {
                    return Err(ConfigError::new(
                        &table,
                        "activation",
                        format!("[[predict]] `{}` is driven by its stimuli, but its recording has no stimulus channel (or no stimulus in it)", p.trial),
                    )
                    .into());
                }
                (
                    sa.signal(&d.stimuli_s)?,
                    format!("{kind} activation from its {} stimuli", d.stimuli_s.len()),
                    0,
                    0,
                )
            }
        };
        let lever = p
            .isotonic
            .map(|iso| iso.boundary(d, &(0..d.time_s.len()).collect::<Vec<usize>>()))
            .transpose()
            .map_err(|e| ConfigError::new(&table, "isotonic", e))?;
        let (pred, pred_length) = match lever {
            None => (
                plan::predict(
                    &m,
                    history.as_ref(),
                    offset,
                    d,
                    &act,
                    plan.recordings.step_s,
                )?,
                None,
            ),
            Some(b) => {
                let (l, f) = plan::predict_isotonic(
                    &m,
                    history.as_ref(),
                    offset,
                    d,
                    &act,
                    (b, plan.recordings.step_s),
                )?;
                (f, Some(l))
            }
        };
        let (lo, hi) = (
            p.start_s.unwrap_or(f64::NEG_INFINITY),
            p.end_s.unwrap_or(f64::INFINITY),
        );
        let idx: Vec<usize> = (0..d.time_s.len())
            .filter(|&k| d.time_s[k] >= lo && d.time_s[k] <= hi)
            .collect();
        if idx.len() < 2 {
            return Err(ConfigError::new(
                &table,
                if p.start_s.is_some() { "start_s" } else { "end_s" },
                format!(
                    "[[predict]] `{}`: fewer than 2 samples in its scoring window (the recording spans {} to {} s)",
                    p.trial,
                    d.time_s[0],
                    d.time_s[d.time_s.len() - 1]
                ),
            )
            .into());
        }
        let pick = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let force = metrics::score(&pick(&d.force_n), &pick(&pred))
            .map_err(|e| Error::trial(&p.trial, e))?;
        // under the lever the model's length is what it predicts: scored as shortening from
        // the set length, whose zero is the lever's, not the recording's arbitrary one
        let shortening = match (lever, &pred_length) {
            (Some(myolab_fit::hill::TraceBoundary::Isotonic { set_length_mm, .. }), Some(l)) => {
                let from_set = |v: &[f64]| {
                    idx.iter()
                        .map(|&k| set_length_mm - v[k])
                        .collect::<Vec<f64>>()
                };
                Some(
                    metrics::score(&from_set(&d.length_mm), &from_set(l))
                        .map_err(|e| Error::trial(&p.trial, format!("shortening: {e}")))?,
                )
            }
            _ => None,
        };
        let scored = shortening.as_ref().unwrap_or(&force);
        scores.push(TrialScore {
            name: p.trial.clone(),
            activation: label,
            compared: if shortening.is_some() {
                "shortening_mm"
            } else {
                "force_n"
            },
            percent_rms: scored.percent_rms,
            nrmsd: scored.nrmsd_percent,
            rmse_n: force.rmse,
            rmse_mm: shortening.as_ref().map(|s| s.rmse),
            samples: idx.len(),
            window_s: [d.time_s[idx[0]], d.time_s[idx[idx.len() - 1]]],
            inverted_below_floor: floor,
            inverted_clipped: clipped,
            plot: format!("{}.svg", file_stem(&p.trial)),
        });
        predictions.push(Prediction {
            trial: p.trial.clone(),
            activation: d.time_s.iter().map(|&t| act.value(t)).collect(),
            force_n: pred,
            length_mm: pred_length,
        });
    }
    Ok(ValidationRun {
        validation: Validation {
            plan: plan_path.display().to_string(),
            model: model_desc,
            length_offset_mm: offset,
            fit: fitted.as_ref().map(|f| f.report.clone()),
            trials: scores,
        },
        model: m,
        fitted,
        predictions,
        inverted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_file_round_trips_and_names_every_parameter() {
        let fitted = Fitted {
            model: Model::TwoElement(
                TwoElement::new(myolab_core::model::presets::cat_soleus()).unwrap(),
            ),
            length_offset_mm: 64.0,
            activation: None,
            history: None,
            report: FitReport {
                estimates: vec![Estimate {
                    name: myolab_fit::hill::LENGTH_OFFSET.into(),
                    value: 64.0,
                    std_error: f64::NAN,
                    initial: 65.0,
                }],
                correlation: vec![vec![1.0]],
                rmse_n: 0.1,
                iterations: 3,
                converged: true,
                reason: "ftol".into(),
                residuals: 10,
                windows: vec![],
                seconds: 0.0,
                problems: vec![],
            },
        };
        let text = fitted_toml(&fitted, Path::new("plan.toml"));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.toml");
        std::fs::write(&p, &text).unwrap();
        let l = load_fitted(&p).unwrap();
        let (m2, off) = (l.model, l.length_offset_mm);
        assert!(l.activation.is_none() && l.history.is_none());
        assert_eq!(m2.parameters_json(), fitted.model.parameters_json());
        assert_eq!(off, 64.0);
        let table: toml::Table = toml::from_str(&text).unwrap();
        let params = table["model"]["parameters"].as_table().unwrap();
        let mut keys: Vec<_> = params.keys().cloned().collect();
        keys.sort();
        let mut names: Vec<_> = TwoElementParams::NAMES
            .iter()
            .map(|s| s.to_string())
            .collect();
        names.sort();
        assert_eq!(keys, names, "TwoElementParams::NAMES must list every field");
    }
}
