//! Running an experiment: model × integrator dispatch, and the summary.

use crate::error::{ConfigError, Error, Result};
use crate::experiment::{BuiltModel, Experiment, IntegratorCfg, ModelKind};
use myolab_core::integrate::{DormandPrince, Heun, Integrator, Rk4, Rodas3, Sdirk2, Stats};
use myolab_core::model::MuscleModel;
use myolab_core::simulate::{simulate, Protocol, Simulated};
use myolab_core::ParamError;
use serde::Serialize;
use std::path::Path;

/// The default integrator of each model when the file names none: RK4 at 0.1 ms for the
/// two-element and massless models (RK4 at 1 ms is unstable on large fast perturbations,
/// see BENCHMARKS.md), SDIRK2 at the paper's 1 ms for the stiff mass-damper model.
pub fn default_integrator(kind: ModelKind) -> IntegratorCfg {
    match kind {
        ModelKind::TwoElement
        | ModelKind::TwoElementTitin
        | ModelKind::TwoElementEnhanced
        | ModelKind::FourElementMassless => IntegratorCfg::Rk4 { step_s: 1e-4 },
        ModelKind::FourElement => IntegratorCfg::Sdirk2 {
            step_s: 1e-3,
            newton_tol: 1e-10,
        },
    }
}

/// Everything a run produced.
pub struct RunOutput {
    pub sim: Simulated,
    pub warnings: Vec<String>,
    pub spikes: Vec<f64>,
    pub summary: Summary,
}

#[derive(Debug, Serialize)]
pub struct Summary {
    pub name: String,
    pub model: String,
    pub integrator: String,
    pub duration_s: f64,
    pub samples: usize,
    pub force_column: String,
    pub peak_force: f64,
    pub peak_force_time_s: f64,
    pub final_state: serde_json::Map<String, serde_json::Value>,
    pub stats: Stats,
    pub stimulus_count: usize,
    pub lever_switches_s: Vec<f64>,
    /// What the user should know: short inputs, an explicit method beyond its stability
    /// limit.
    pub warnings: Vec<String>,
}

fn integrate_with<const N: usize, M: MuscleModel<N>>(
    m: &M,
    cfg: &IntegratorCfg,
    proto: &Protocol<'_>,
) -> Result<Simulated> {
    fn go<const N: usize, M: MuscleModel<N>, I: Integrator<N>>(
        m: &M,
        mut i: I,
        p: &Protocol<'_>,
    ) -> Result<Simulated> {
        simulate(m, &mut i, p).map_err(|e| match e {
            myolab_core::SimError::Param(pe) => param_to_config(table_of(pe.field), pe),
            other => other.into(),
        })
    }
    let c = |table: &'static str| move |e: ParamError| param_to_config(table, e);
    match cfg {
        IntegratorCfg::Rk4 { step_s } => go(m, Rk4::new(*step_s).map_err(c("integrator"))?, proto),
        IntegratorCfg::Heun { step_s } => {
            go(m, Heun::new(*step_s).map_err(c("integrator"))?, proto)
        }
        IntegratorCfg::DormandPrince(a) => {
            let i = DormandPrince::new(a.rtol, a.atol, a.max_step_or(proto));
            let i = i.and_then(|i| match a.max_steps {
                Some(n) => i.with_max_steps(n),
                None => Ok(i),
            });
            go(m, i.map_err(c("integrator"))?, proto)
        }
        IntegratorCfg::Sdirk2 { step_s, newton_tol } => go(
            m,
            Sdirk2::new(*step_s, *newton_tol).map_err(c("integrator"))?,
            proto,
        ),
        IntegratorCfg::Rodas3(a) => {
            let i = Rodas3::new(a.rtol, a.atol, a.max_step_or(proto));
            let i = i.and_then(|i| match a.max_steps {
                Some(n) => i.with_max_steps(n),
                None => Ok(i),
            });
            go(m, i.map_err(c("integrator"))?, proto)
        }
    }
}

/// The experiment-file table of a parameter that the simulation driver checks.
fn table_of(field: &str) -> &'static str {
    match field {
        "step_s" | "max_steps" | "max_step_s" => "integrator",
        _ => "",
    }
}

/// A core parameter error from `table` of the experiment file ("" for the root).
fn param_to_config(table: &str, e: ParamError) -> Error {
    ConfigError::param(table, e).into()
}

/// What the built inputs must satisfy for the model they drive: the two-element model is
/// defined for activations in [0, 1] (a fraction of F_max, Perreault et al.); an isotonic
/// threshold above F_max would never let the lever yield (the run would be isometric).
fn check_domain(
    exp: &Experiment,
    model: &BuiltModel,
    inputs: &crate::experiment::Inputs,
) -> Result<()> {
    use crate::experiment::ActivationCfg;
    let hill = match model {
        BuiltModel::Two(m) => Some(m),
        BuiltModel::TwoTitin(m) => Some(m.hill()),
        BuiltModel::TwoEnhanced(m) => Some(m.hill()),
        _ => None,
    };
    if let Some(m) = hill {
        let (lo, hi) = (
            inputs.activation.min_until(exp.duration_s),
            inputs.activation.max_until(exp.duration_s),
        );
        if let Err(e) = m.check_activation_range(lo, hi) {
            let key = match exp.activation {
                ActivationCfg::Constant { .. } => "value",
                ActivationCfg::Prescribed { .. } => "path",
                // the ceiling is set by `scaling`, the floor (δ = 0) by `initial`
                ActivationCfg::LowPass { .. } | ActivationCfg::FirstOrder { .. } if hi > 1.0 => {
                    "scaling"
                }
                ActivationCfg::LowPass { .. } | ActivationCfg::FirstOrder { .. } => "initial",
            };
            return Err(ConfigError {
                table: "activation".into(),
                key: key.into(),
                message: format!("the activation reaches {}: {}", e.value, e.reason),
            }
            .into());
        }
    }
    if let myolab_core::boundary::Boundary::Isotonic(lever) = &inputs.boundary {
        let (f_max, unit) = match model {
            BuiltModel::Two(m) => (m.params().f_max_n, "N"),
            BuiltModel::TwoTitin(m) => (m.hill().params().f_max_n, "N"),
            BuiltModel::TwoEnhanced(m) => (m.hill().params().f_max_n, "N"),
            BuiltModel::Four(m) => (m.params().f_max_mn, "mN"),
            BuiltModel::FourMassless(m) => (m.0.params().f_max_mn, "mN"),
        };
        if lever.threshold_force > f_max {
            return Err(ConfigError {
                table: "boundary".into(),
                key: "threshold_force_mn".into(),
                message: format!(
                    "the lever threshold {} {unit} is above the muscle's F_max ({f_max} {unit}): the lever would never yield",
                    lever.threshold_force
                ),
            }
            .into());
        }
    }
    Ok(())
}

/// Build and run an experiment; `dir` resolves its relative paths.
pub fn run_experiment(exp: &Experiment, dir: &Path) -> Result<RunOutput> {
    // sizes before anything is built (the same checks as the driver's, made early so that
    // no stimulus or perturbation of an impossible run is generated)
    myolab_core::limits::output_samples(exp.duration_s, exp.output_rate_hz)
        .map_err(|e| param_to_config("", e))?;
    let icfg = exp
        .integrator
        .clone()
        .unwrap_or_else(|| default_integrator(exp.model.kind));
    if let IntegratorCfg::Rk4 { step_s }
    | IntegratorCfg::Heun { step_s }
    | IntegratorCfg::Sdirk2 { step_s, .. } = icfg
    {
        if step_s.is_finite() && step_s > 0.0 {
            myolab_core::limits::fixed_steps(exp.duration_s, step_s)
                .map_err(|e| param_to_config("integrator", e))?;
        }
        // the fixed-step methods step at most one output interval (every method ends an
        // interval in whole steps): a longer step the file gives would silently be the
        // interval's (issue 37 item 8: 5 and 20 ms ran as 1 ms, 10.57 N off the 0.1 ms run)
        let interval = 1.0 / exp.output_rate_hz;
        if exp.integrator.is_some() && step_s > interval * (1.0 + 1e-9) {
            return Err(ConfigError::new(
                "integrator",
                "step_s",
                format!(
                    "step_s = {step_s} s is longer than the output interval ({interval} s at {} Hz): a fixed-step method steps at most one output interval, so the run would not be at {step_s} s; give step_s ≤ {interval}, or lower output_rate_hz",
                    exp.output_rate_hz
                ),
            )
            .into());
        }
    }
    let model = exp.model.build()?;
    let newton = matches!(
        model,
        BuiltModel::Two(_) | BuiltModel::TwoTitin(_) | BuiltModel::TwoEnhanced(_)
    );
    let inputs = exp.inputs(dir, newton)?;
    check_domain(exp, &model, &inputs)?;
    let proto = Protocol {
        activation: &inputs.activation,
        excitation: inputs.excitation.as_ref(),
        boundary: &inputs.boundary,
        duration_s: exp.duration_s,
        output_rate_hz: exp.output_rate_hz,
    };
    let sim = match &model {
        BuiltModel::Two(m) => integrate_with(m, &icfg, &proto)?,
        BuiltModel::TwoTitin(m) => integrate_with(m.as_ref(), &icfg, &proto)?,
        BuiltModel::TwoEnhanced(m) => integrate_with(m.as_ref(), &icfg, &proto)?,
        BuiltModel::Four(m) => integrate_with(m, &icfg, &proto)?,
        BuiltModel::FourMassless(m) => integrate_with(m, &icfg, &proto)?,
    };
    let (force_column, force) = sim
        .trace
        .column_starting("force_")
        .expect("every trace has a force column");
    let (imax, &fmax) =
        force.iter().enumerate().fold(
            (0, &f64::NEG_INFINITY),
            |best, x| if x.1 > best.1 { x } else { best },
        );
    let time = sim.trace.column("time_s").expect("time column");
    let mut final_state = serde_json::Map::new();
    for (name, col) in sim.trace.names().iter().zip(sim.trace.columns()) {
        final_state.insert(
            name.clone(),
            serde_json::json!(col.last().copied().unwrap_or(f64::NAN)),
        );
    }
    let mut warnings = inputs.warnings.clone();
    if let Some(st) = &sim.stability {
        warnings.push(st.to_string());
    }
    let summary = Summary {
        name: exp.name.clone().unwrap_or_else(|| "experiment".into()),
        model: exp.model.kind.name().to_string(),
        integrator: format!("{icfg:?}"),
        duration_s: exp.duration_s,
        samples: sim.trace.len(),
        force_column: force_column.to_string(),
        peak_force: fmax,
        peak_force_time_s: time[imax],
        final_state,
        stats: sim.stats,
        stimulus_count: inputs.spikes.as_ref().map_or(0, |s| s.len()),
        lever_switches_s: sim.lever_switches_s.clone(),
        warnings: warnings.clone(),
    };
    Ok(RunOutput {
        warnings,
        spikes: inputs
            .spikes
            .map(|s| s.times_s().to_vec())
            .unwrap_or_default(),
        sim,
        summary,
    })
}
