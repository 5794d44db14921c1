//! Experiment files: the TOML schema, and its translation into core types.
//!
//! Every table refuses unknown keys, so a misspelt key or a quantity without its unit
//! (`amplitude` instead of `amplitude_mm`) is an error that names the key, its line and the
//! keys that are accepted. Values are checked by the core's constructors; their errors are
//! mapped back to the table and key they came from ([`ConfigError`]).

use crate::error::{ConfigError, Error, Result};
use myolab_core::activation::{ActivationDynamics, ActivationSignal, FirstOrder, LowPass};
use myolab_core::boundary::{Boundary, ServoLever};
use myolab_core::model::presets;
use myolab_core::model::{
    FourElement, FourElementParams, MassReading, TwoElement, TwoElementParams,
};
use myolab_core::signal::length::BandLimitedNoise;
use myolab_core::signal::{Excitation, LengthProgram, SpikeTrain};
use myolab_core::ParamError;
use myolab_io::csv_source::ColumnMap;
use myolab_io::recording::Role;
use myolab_io::IoError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    #[serde(default)]
    pub name: Option<String>,
    pub duration_s: f64,
    #[serde(default = "default_rate")]
    pub output_rate_hz: f64,
    pub model: ModelCfg,
    #[serde(default)]
    pub stimulus: Option<StimulusCfg>,
    pub activation: ActivationCfg,
    pub boundary: BoundaryCfg,
    #[serde(default)]
    pub integrator: Option<IntegratorCfg>,
}

fn default_rate() -> f64 {
    1000.0
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    TwoElement,
    /// The two-element model with the titin element of `model::history::titin`.
    TwoElementTitin,
    /// The two-element model with the phenomenological terms of `model::history::enhancement`.
    TwoElementEnhanced,
    FourElement,
    FourElementMassless,
}

impl ModelKind {
    /// The name the `kind` key takes.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::TwoElement => "two_element",
            ModelKind::TwoElementTitin => "two_element_titin",
            ModelKind::TwoElementEnhanced => "two_element_enhanced",
            ModelKind::FourElement => "four_element",
            ModelKind::FourElementMassless => "four_element_massless",
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCfg {
    pub kind: ModelKind,
    #[serde(default)]
    pub preset: Option<String>,
    #[serde(default)]
    pub parameters: Option<toml::Table>,
    /// How the four-element model's D-line `F = m·a` reads its units: `"physical"`
    /// (default) or `"normalized_force"` (docs/models.md §5.2).
    #[serde(default)]
    pub mass_reading: Option<String>,
    /// The two-element model's curves: `"exact"` (default) or `"tabulated"` (cubic Hermite
    /// tables of the force-length curve and the tendon toe, within 1e-10 of F_max;
    /// docs/models.md §5.1).
    #[serde(default)]
    pub curves: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StimulusCfg {
    ConstantRate {
        rate_hz: f64,
        start_s: f64,
        stop_s: f64,
        #[serde(default)]
        pulse_width_s: Option<f64>,
    },
    RandomInterval {
        rate_hz: f64,
        cv: f64,
        start_s: f64,
        stop_s: f64,
        seed: u64,
        #[serde(default)]
        pulse_width_s: Option<f64>,
    },
    List {
        times_s: Vec<f64>,
        #[serde(default)]
        pulse_width_s: Option<f64>,
    },
    /// A spike-time file (one column of seconds, or CSV with a `trial` column), or any
    /// recording with a stimulus channel or protocol (CSV, Aurora .ddf, OpenSim .sto).
    File {
        path: PathBuf,
        #[serde(default)]
        trial: Option<String>,
        #[serde(default)]
        pulse_width_s: Option<f64>,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActivationCfg {
    /// Blümel et al. eqs. 3-4: give `tau_s`, or `filter` (for `filter_dt_s`, default 1 ms).
    LowPass {
        #[serde(default)]
        tau_s: Option<f64>,
        #[serde(default)]
        filter: Option<f64>,
        #[serde(default)]
        filter_dt_s: Option<f64>,
        scaling: f64,
        #[serde(default)]
        initial: f64,
        /// Which sample of the input eq. 3's `x[n]` is: `"zero_order_hold"` (default, the
        /// input on the step ending at `nΔt`) or `"literal"` (the input at `nΔt`, one step
        /// `filter_dt_s` earlier); docs/models.md §2.
        #[serde(default)]
        eq3_reading: Option<String>,
    },
    FirstOrder {
        tau_act_s: f64,
        tau_deact_s: f64,
        #[serde(default = "one")]
        scaling: f64,
        #[serde(default)]
        initial: f64,
    },
    Prescribed {
        path: PathBuf,
        #[serde(default)]
        column: Option<String>,
    },
    Constant {
        value: f64,
    },
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum BoundaryCfg {
    Isometric {
        length_mm: f64,
    },
    LengthControlled {
        length: LengthCfg,
    },
    Isotonic {
        set_length_mm: f64,
        #[serde(default)]
        threshold_force_mn: Option<f64>,
        #[serde(default)]
        threshold_force_n: Option<f64>,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LengthCfg {
    Constant {
        length_mm: f64,
    },
    Ramp {
        start_mm: f64,
        end_mm: f64,
        speed_mm_per_s: f64,
        #[serde(default)]
        start_s: f64,
    },
    Sine {
        operating_mm: f64,
        amplitude_mm: f64,
        frequency_hz: f64,
        cycles: f64,
        #[serde(default)]
        phase_deg: f64,
        #[serde(default)]
        start_s: f64,
    },
    BandLimited {
        operating_mm: f64,
        peak_mm: f64,
        bandwidth_hz: f64,
        duration_s: f64,
        seed: u64,
        #[serde(default)]
        start_s: f64,
        /// Replay the sequence generated at `bandwidth_hz` at this bandwidth, as Perreault
        /// et al. varied bandwidth: the same sequence on a faster (or slower) clock, lasting
        /// `duration_s·bandwidth_hz/replay_bandwidth_hz`, velocities scaled by the ratio.
        #[serde(default)]
        replay_bandwidth_hz: Option<f64>,
    },
    File {
        path: PathBuf,
        #[serde(default)]
        column: Option<String>,
    },
    /// The length program of a lever file's protocol (its `Sine Wave` step), about the
    /// recording's first length sample, or `operating_mm` when given.
    Protocol {
        path: PathBuf,
        #[serde(default)]
        operating_mm: Option<f64>,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum IntegratorCfg {
    Rk4 {
        step_s: f64,
    },
    Heun {
        step_s: f64,
    },
    DormandPrince(AdaptiveCfg),
    Sdirk2 {
        step_s: f64,
        #[serde(default = "default_newton_tol")]
        newton_tol: f64,
    },
    /// The adaptive Rosenbrock method (`myolab_core::integrate::Rodas3`): L-stable, for
    /// stiff models.
    Rodas3(AdaptiveCfg),
}

/// The settings of an adaptive integrator (Dormand-Prince, RODAS3).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveCfg {
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    #[serde(default = "default_atol")]
    pub atol: f64,
    /// The largest step (default: the output interval).
    #[serde(default)]
    pub max_step_s: Option<f64>,
    /// Accepted steps before the run is stopped (default 1e7, docs/reliability.md).
    #[serde(default)]
    pub max_steps: Option<u64>,
}

impl AdaptiveCfg {
    /// `max_step_s`, or the output interval of `proto`.
    pub fn max_step_or(&self, proto: &myolab_core::simulate::Protocol<'_>) -> f64 {
        self.max_step_s.unwrap_or(1.0 / proto.output_rate_hz)
    }
}

fn default_rtol() -> f64 {
    1e-6
}
fn default_atol() -> f64 {
    1e-9
}
fn default_newton_tol() -> f64 {
    1e-10
}

/// `map_err` helper: a core parameter error from table `table`.
fn cfg(table: &'static str) -> impl Fn(ParamError) -> ConfigError {
    move |e| ConfigError::param(table, e)
}

/// The model, built.
#[derive(Debug, Clone)]
pub enum BuiltModel {
    Two(TwoElement),
    TwoTitin(Box<myolab_core::model::history::HillTitin>),
    TwoEnhanced(Box<myolab_core::model::history::HillEnhanced>),
    Four(FourElement),
    FourMassless(myolab_core::model::FourElementMassless),
}

impl ModelCfg {
    /// The two-element preset the model starts from (default `cat_soleus`;
    /// [`presets::TWO_ELEMENT_PRESETS`]), for every kind built on the two-element model.
    fn two_element_preset(&self) -> Result<TwoElementParams, ConfigError> {
        let name = self.preset.as_deref().unwrap_or("cat_soleus");
        presets::two_element(name).ok_or_else(|| {
            ConfigError::new(
                "model",
                "preset",
                format!(
                    "unknown preset `{name}` for {} (known: {})",
                    self.kind.name(),
                    presets::two_element_names().join(", ")
                ),
            )
        })
    }

    /// The parameters of a history model (`two_element_titin`, `two_element_enhanced`): the
    /// two-element ones (preset `cat_soleus`, overridden) and the history element's (its
    /// defaults, overridden), from one `[model.parameters]` table. `None` for other kinds.
    pub fn hill_history_params(
        &self,
    ) -> Result<Option<(TwoElementParams, myolab_core::model::history::History)>, ConfigError> {
        use myolab_core::model::history::{EnhancementParams, History, TitinParams};
        let (names, default): (&[&str], History) = match self.kind {
            ModelKind::TwoElementTitin => {
                (&TitinParams::NAMES, History::Titin(TitinParams::default()))
            }
            ModelKind::TwoElementEnhanced => (
                &EnhancementParams::NAMES,
                History::Enhancement(EnhancementParams::default()),
            ),
            _ => return Ok(None),
        };
        let base = self.two_element_preset()?;
        let (mut hill, mut own) = (toml::Table::new(), toml::Table::new());
        for (k, v) in self.parameters.iter().flatten() {
            if names.contains(&k.as_str()) {
                own.insert(k.clone(), v.clone());
            } else {
                hill.insert(k.clone(), v.clone());
            }
        }
        let hill: TwoElementParams = overlay(base, Some(&hill)).map_err(|mut e| {
            e.message.push_str(&format!(", {}", names.join(", ")));
            e
        })?;
        let history = match default {
            History::Titin(d) => History::Titin(overlay(d, Some(&own))?),
            History::Enhancement(d) => History::Enhancement(overlay(d, Some(&own))?),
        };
        Ok(Some((hill, history)))
    }

    pub fn build(&self) -> Result<BuiltModel, ConfigError> {
        if self.curves.is_some() && self.kind != ModelKind::TwoElement {
            return Err(ConfigError::new(
                "model",
                "curves",
                "applies only to kind = \"two_element\" (the four-element curves are not tabulated)",
            ));
        }
        let reading = match self.mass_reading.as_deref() {
            None => MassReading::default(),
            Some(_) if self.kind != ModelKind::FourElement => {
                return Err(ConfigError::new(
                    "model",
                    "mass_reading",
                    "applies only to kind = \"four_element\" (the model with a D-line mass)",
                ))
            }
            Some(name) => MassReading::from_name(name).ok_or_else(|| {
                ConfigError::new(
                    "model",
                    "mass_reading",
                    format!("unknown reading `{name}` (known: physical, normalized_force)"),
                )
            })?,
        };
        match self.kind {
            ModelKind::TwoElement => {
                let base = self.two_element_preset()?;
                let p: TwoElementParams = overlay(base, self.parameters.as_ref())?;
                let m =
                    TwoElement::new(p).map_err(|e| ConfigError::param("model.parameters", e))?;
                match self.curves.as_deref() {
                    None | Some("exact") => Ok(BuiltModel::Two(m)),
                    Some("tabulated") => Ok(BuiltModel::Two(m.with_tabulated_curves())),
                    Some(other) => Err(ConfigError::new(
                        "model",
                        "curves",
                        format!("unknown curves `{other}` (known: exact, tabulated)"),
                    )),
                }
            }
            ModelKind::TwoElementTitin | ModelKind::TwoElementEnhanced => {
                use myolab_core::model::history::{HillEnhanced, HillTitin, History};
                let (hill, history) = self.hill_history_params()?.expect("a history kind");
                let bad = |e| ConfigError::param("model.parameters", e);
                Ok(match history {
                    History::Titin(t) => {
                        BuiltModel::TwoTitin(Box::new(HillTitin::new(hill, t).map_err(bad)?))
                    }
                    History::Enhancement(h) => {
                        BuiltModel::TwoEnhanced(Box::new(HillEnhanced::new(hill, h).map_err(bad)?))
                    }
                })
            }
            ModelKind::FourElement | ModelKind::FourElementMassless => {
                let base = match self.preset.as_deref() {
                    None => presets::stick_insect('A').expect("A"),
                    Some(name) => name
                        .strip_prefix("stick_insect_")
                        .filter(|m| m.len() == 1)
                        .and_then(|m| presets::stick_insect(m.chars().next()?))
                        .ok_or_else(|| ConfigError::new("model", "preset", format!("unknown preset `{name}` (known: stick_insect_A … stick_insect_I)")))?,
                };
                let p: FourElementParams = overlay(base, self.parameters.as_ref())?;
                let m =
                    FourElement::new(p).map_err(|e| ConfigError::param("model.parameters", e))?;
                Ok(if self.kind == ModelKind::FourElement {
                    BuiltModel::Four(m.with_mass_reading(reading))
                } else {
                    BuiltModel::FourMassless(m.massless())
                })
            }
        }
    }
}

/// Apply the `[model.parameters]` overrides to a preset, refusing unknown names.
pub fn overlay<T: serde::Serialize + serde::de::DeserializeOwned>(
    base: T,
    over: Option<&toml::Table>,
) -> Result<T, ConfigError> {
    let Some(over) = over else { return Ok(base) };
    let mut table = toml::Table::try_from(&base).expect("parameter structs serialise");
    for (k, v) in over {
        if !table.contains_key(k) {
            let mut known: Vec<_> = table.keys().cloned().collect();
            known.sort();
            return Err(ConfigError::new(
                "model.parameters",
                k,
                format!("unknown parameter `{k}`; known: {}", known.join(", ")),
            ));
        }
        let v = match v {
            toml::Value::Integer(i) => toml::Value::Float(*i as f64),
            toml::Value::Float(_) => v.clone(),
            other => {
                return Err(ConfigError::new(
                    "model.parameters",
                    k,
                    format!("`{k}` must be a number, found {}", other.type_str()),
                ))
            }
        };
        table.insert(k.clone(), v);
    }
    T::deserialize(toml::Value::Table(table))
        .map_err(|e| ConfigError::new("model.parameters", "", e.to_string()))
}

/// Inputs read from files are resolved relative to the experiment file.
pub struct Inputs {
    pub spikes: Option<SpikeTrain>,
    pub excitation: Option<Excitation>,
    pub activation: ActivationSignal,
    pub boundary: Boundary,
    /// Things the user should know that do not stop the run.
    pub warnings: Vec<String>,
}

pub fn resolve(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

impl Experiment {
    /// Every file the experiment reads besides itself, resolved from `dir`.
    pub fn input_paths(&self, dir: &Path) -> Vec<PathBuf> {
        let mut v = Vec::new();
        if let Some(StimulusCfg::File { path, .. }) = &self.stimulus {
            v.push(resolve(dir, path));
        }
        if let ActivationCfg::Prescribed { path, .. } = &self.activation {
            v.push(resolve(dir, path));
        }
        if let BoundaryCfg::LengthControlled {
            length: LengthCfg::File { path, .. } | LengthCfg::Protocol { path, .. },
        } = &self.boundary
        {
            v.push(resolve(dir, path));
        }
        v
    }

    /// Build stimulus, activation and boundary. `dir` is the experiment file's directory;
    /// `force_unit_is_newton` converts the lever threshold to the model's unit.
    pub fn inputs(&self, dir: &Path, force_unit_is_newton: bool) -> Result<Inputs> {
        let grid = 1.0 / self.output_rate_hz;
        let mut warnings = Vec::new();
        let spikes = match &self.stimulus {
            None => None,
            Some(s) => Some(match s {
                StimulusCfg::ConstantRate {
                    rate_hz,
                    start_s,
                    stop_s,
                    pulse_width_s,
                } => (
                    SpikeTrain::constant_rate(*rate_hz, *start_s, *stop_s)
                        .map_err(cfg("stimulus"))?,
                    *pulse_width_s,
                ),
                StimulusCfg::RandomInterval {
                    rate_hz,
                    cv,
                    start_s,
                    stop_s,
                    seed,
                    pulse_width_s,
                } => (
                    SpikeTrain::random_interval(*rate_hz, *cv, *start_s, *stop_s, *seed)
                        .map_err(cfg("stimulus"))?,
                    *pulse_width_s,
                ),
                StimulusCfg::List {
                    times_s,
                    pulse_width_s,
                } => (
                    SpikeTrain::from_times(times_s.clone())
                        .map_err(|e| ConfigError::new("stimulus", "times_s", e.to_string()))?,
                    *pulse_width_s,
                ),
                StimulusCfg::File {
                    path,
                    trial,
                    pulse_width_s,
                } => {
                    let p = resolve(dir, path);
                    let times = read_stimulus_file(&p, trial.as_deref())?;
                    (
                        SpikeTrain::from_times(times)
                            .map_err(|e| Error::input(&p, e.to_string()))?,
                        *pulse_width_s,
                    )
                }
            }),
        };
        let excitation = match &spikes {
            Some((t, w)) => {
                // pulses are snapped to the output grid, but never widened by it: at a coarse
                // output rate a 1 ms pulse must stay 1 ms (the activation would otherwise
                // depend on the output rate)
                let width = w.unwrap_or(1e-3);
                Excitation::check_pulse_width(t, width).map_err(cfg("stimulus"))?;
                let grid = grid.min(width);
                Some(Excitation::from_spikes(t, width, grid).map_err(cfg("stimulus"))?)
            }
            None => None,
        };
        let needs_excitation = |kind: &str| -> Result<&Excitation, ConfigError> {
            excitation.as_ref().ok_or_else(|| {
                ConfigError::new(
                    "activation",
                    "kind",
                    format!("`{kind}` activation needs a [stimulus] table"),
                )
            })
        };
        let activation = match &self.activation {
            ActivationCfg::LowPass {
                tau_s,
                filter,
                filter_dt_s,
                scaling,
                initial,
                eq3_reading,
            } => {
                let lp = match (tau_s, filter) {
                    (Some(t), None) => LowPass::new(*t, *scaling),
                    (None, Some(f)) => {
                        LowPass::from_filter(*f, filter_dt_s.unwrap_or(1e-3), *scaling)
                    }
                    _ => {
                        return Err(ConfigError::new(
                            "activation",
                            "tau_s",
                            "give exactly one of `tau_s` and `filter`",
                        )
                        .into())
                    }
                }
                .map_err(cfg("activation"))?;
                let lp = match eq3_reading.as_deref() {
                    None | Some("zero_order_hold") => lp,
                    Some("literal") => lp
                        .literal_eq3(filter_dt_s.unwrap_or(1e-3))
                        .map_err(cfg("activation"))?,
                    Some(other) => {
                        return Err(ConfigError::new(
                            "activation",
                            "eq3_reading",
                            format!("unknown reading `{other}` (known: zero_order_hold, literal)"),
                        )
                        .into())
                    }
                };
                lp.respond(needs_excitation("low_pass")?, *initial)
            }
            ActivationCfg::FirstOrder {
                tau_act_s,
                tau_deact_s,
                scaling,
                initial,
            } => {
                let fo = FirstOrder::new(*tau_act_s, *tau_deact_s, *scaling)
                    .map_err(cfg("activation"))?;
                fo.respond(needs_excitation("first_order")?, *initial)
            }
            ActivationCfg::Prescribed { path, column } => {
                let p = resolve(dir, path);
                let (t, a) = read_channel(&p, Role::Activation, column.as_deref())?;
                ActivationSignal::prescribed(t, a).map_err(|e| Error::input(&p, e.to_string()))?
            }
            ActivationCfg::Constant { value } => {
                if !(value.is_finite() && *value >= 0.0) {
                    let msg = format!("parameter `value` = {value}: must be finite and >= 0");
                    return Err(ConfigError::new("activation", "value", msg).into());
                }
                ActivationSignal::prescribed(vec![0.0, 1.0], vec![*value, *value]).expect("valid")
            }
        };
        let boundary = match &self.boundary {
            BoundaryCfg::Isometric { length_mm } => {
                Boundary::isometric(*length_mm).map_err(cfg("boundary"))?
            }
            BoundaryCfg::LengthControlled { length } => Boundary::LengthControlled(match length {
                LengthCfg::Constant { length_mm } => {
                    LengthProgram::constant(*length_mm).map_err(cfg("boundary.length"))?
                }
                LengthCfg::Ramp {
                    start_mm,
                    end_mm,
                    speed_mm_per_s,
                    start_s,
                } => LengthProgram::ramp(*start_mm, *end_mm, *speed_mm_per_s, *start_s)
                    .map_err(cfg("boundary.length"))?,
                LengthCfg::Sine {
                    operating_mm,
                    amplitude_mm,
                    frequency_hz,
                    cycles,
                    phase_deg,
                    start_s,
                } => LengthProgram::sine(
                    *operating_mm,
                    *amplitude_mm,
                    *frequency_hz,
                    *cycles,
                    phase_deg.to_radians(),
                    *start_s,
                )
                .map_err(cfg("boundary.length"))?,
                LengthCfg::BandLimited {
                    operating_mm,
                    peak_mm,
                    bandwidth_hz,
                    duration_s,
                    seed,
                    start_s,
                    replay_bandwidth_hz,
                } => {
                    let n = BandLimitedNoise::new(
                        *operating_mm,
                        *peak_mm,
                        *bandwidth_hz,
                        *duration_s,
                        *seed,
                        *start_s,
                    )
                    .map_err(cfg("boundary.length"))?;
                    LengthProgram::BandLimited(match replay_bandwidth_hz {
                        None => n,
                        Some(b) => n.replayed_at(*b).map_err(cfg("boundary.length"))?,
                    })
                }
                LengthCfg::File { path, column } => {
                    let p = resolve(dir, path);
                    let (t, l) = read_channel(&p, Role::Length, column.as_deref())?;
                    if let Some(&end) = t.last() {
                        if end < self.duration_s {
                            warnings.push(format!(
                                "{}: the length recording ends at {end} s, before the run's {} s: its last length is held",
                                p.display(),
                                self.duration_s
                            ));
                        }
                    }
                    LengthProgram::sampled(t, l).map_err(|e| Error::input(&p, e.to_string()))?
                }
                LengthCfg::Protocol { path, operating_mm } => {
                    let p = resolve(dir, path);
                    let rec = myolab_io::open::read_recording(&p, &ColumnMap::default())?;
                    let op = match operating_mm {
                        Some(v) => *v,
                        None => rec.channel(Role::Length).and_then(|(_, v)| v.first().copied()).ok_or_else(|| {
                            Error::input(&p, "no length channel to take the operating length from; give `operating_mm`")
                        })?,
                    };
                    myolab_io::recording::protocol_length_program(&rec.header.protocol, op)
                        .map_err(cfg("boundary.length"))?
                        .ok_or_else(|| Error::input(&p, "the protocol has no `Sine Wave` step"))?
                }
            }),
            BoundaryCfg::Isotonic {
                set_length_mm,
                threshold_force_mn,
                threshold_force_n,
            } => {
                let th = match (threshold_force_mn, threshold_force_n) {
                    (Some(mn), None) => {
                        if force_unit_is_newton {
                            mn * 1e-3
                        } else {
                            *mn
                        }
                    }
                    (None, Some(n)) => {
                        if force_unit_is_newton {
                            *n
                        } else {
                            n * 1e3
                        }
                    }
                    _ => {
                        let msg =
                            "give exactly one of `threshold_force_mn` and `threshold_force_n`";
                        return Err(ConfigError::new("boundary", "threshold_force_mn", msg).into());
                    }
                };
                Boundary::Isotonic(ServoLever::new(*set_length_mm, th).map_err(cfg("boundary"))?)
            }
        };
        Ok(Inputs {
            spikes: spikes.map(|s| s.0),
            excitation,
            activation,
            boundary,
            warnings,
        })
    }
}

/// Time and values of the channel with `role` (or the column named `column`) of a
/// recording in any format the readers take. Lengths come in mm.
fn read_channel(path: &Path, role: Role, column: Option<&str>) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut map = ColumnMap::default();
    if let Some(c) = column {
        map.columns.insert(role.as_str().to_string(), c.to_string());
    }
    let rec = myolab_io::open::read_recording(path, &map)?;
    let (_, values) = rec.channel(role).ok_or_else(|| {
        Error::input(
            path,
            format!(
                "no {} channel (channels: {})",
                role.as_str(),
                rec.header
                    .channels
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })?;
    Ok((rec.time_s.clone(), values.to_vec()))
}

/// Spike times from a spike-time file (one column, or time and `trial` columns) or from a
/// recording's stimulus channel or protocol. A CSV whose header has more than one column
/// besides `trial` is taken to be a recording.
pub fn read_stimulus_file(path: &Path, trial: Option<&str>) -> Result<Vec<f64>> {
    use myolab_io::recording::Format;
    let is_recording = match myolab_io::open::detect(path)? {
        Format::AuroraDdf | Format::OpensimStorage => true,
        Format::Csv => {
            // only the header is read here (streamed, with the readers' line limit): a
            // stimulus "file" may be anything, /dev/zero included
            let file = std::fs::File::open(path).map_err(|e| IoError::io(path, e))?;
            let mut lines =
                myolab_io::csvline::LineReader::new(std::io::BufReader::new(file), path);
            let mut header = String::new();
            while let Some(l) = lines.next_line()? {
                if !l.trim().is_empty() && !l.trim_start().starts_with('#') {
                    header = l.to_string();
                    break;
                }
            }
            header
                .split([',', '\t', ';'])
                .filter(|f| !f.trim().eq_ignore_ascii_case("trial"))
                .count()
                > 1
        }
    };
    if is_recording {
        let map = ColumnMap {
            trial: trial.map(str::to_string),
            ..Default::default()
        };
        let rec = myolab_io::open::read_recording(path, &map)?;
        if rec.stimulus_times_s.is_empty() {
            return Err(Error::input(
                path,
                "the recording has no stimulus channel or protocol with stimuli",
            ));
        }
        return Ok(rec.stimulus_times_s);
    }
    let file = std::fs::File::open(path).map_err(|e| IoError::io(path, e))?;
    let trials = myolab_io::spikes::read_spike_trials(std::io::BufReader::new(file), path)?;
    match (trial, trials.len()) {
        (None, 1) => Ok(trials.into_values().next().expect("one trial")),
        (Some(t), _) => trials.get(t).cloned().ok_or_else(|| {
            Error::input(
                path,
                format!(
                    "no trial `{t}` (trials: {})",
                    trials.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        }),
        (None, _) => Err(Error::input(
            path,
            format!(
                "spikes of {} trials ({}): choose one with `trial`",
                trials.len(),
                trials.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        )),
    }
}

/// Set `value` at the dotted key `key` of `table` (`model.parameters.f_max_n`), creating the
/// tables on the way: how a sweep overrides one experiment.
pub fn set_dotted(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), ConfigError> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ConfigError::new(
            "",
            key,
            format!("override `{key}`: not a dotted key"),
        ));
    }
    let (last, path) = parts.split_last().expect("split gives one part at least");
    let mut t = table;
    for (i, p) in path.iter().enumerate() {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry.as_table_mut().ok_or_else(|| {
            ConfigError::new(
                &path[..i].join("."),
                p,
                format!(
                    "override `{key}`: `{}` is not a table",
                    path[..=i].join(".")
                ),
            )
        })?;
    }
    t.insert(last.to_string(), value);
    Ok(())
}

/// An experiment from its table (parsed from TOML, or from a Python dict) with dotted-key
/// overrides applied in order.
pub fn experiment_from_table(
    mut table: toml::Table,
    overrides: &[(String, toml::Value)],
) -> Result<Experiment> {
    for (k, v) in overrides {
        set_dotted(&mut table, k, v.clone())?;
    }
    Experiment::deserialize(toml::Value::Table(table))
        .map_err(|e| ConfigError::new("", "", e.message().to_string()).into())
}

/// An experiment from the TOML `text` of the file `path` (which names it in errors), with
/// overrides; without overrides the errors carry their line and column.
pub fn experiment_from_text(
    path: &Path,
    text: &str,
    overrides: &[(String, toml::Value)],
) -> Result<Experiment> {
    if overrides.is_empty() {
        return crate::text::parse_toml(path, text);
    }
    let table: toml::Table = crate::text::parse_toml(path, text)?;
    experiment_from_table(table, overrides)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn dotted_overrides_set_nested_keys_and_create_tables() {
        let mut t = table("duration_s = 1.0\n[model]\nkind = \"two_element\"\n");
        set_dotted(&mut t, "model.parameters.f_max_n", toml::Value::Float(30.0)).unwrap();
        set_dotted(&mut t, "duration_s", toml::Value::Float(2.0)).unwrap();
        assert_eq!(t["model"]["parameters"]["f_max_n"].as_float(), Some(30.0));
        assert_eq!(t["model"]["kind"].as_str(), Some("two_element"));
        assert_eq!(t["duration_s"].as_float(), Some(2.0));
    }

    #[test]
    fn an_override_through_a_value_is_refused_naming_it() {
        let mut t = table("duration_s = 1.0\n");
        let e = set_dotted(&mut t, "duration_s.x", toml::Value::Float(1.0)).unwrap_err();
        assert_eq!(e.key, "duration_s");
        assert!(e.message.contains("`duration_s` is not a table"), "{e}");
        let e = set_dotted(&mut t, "a..b", toml::Value::Float(1.0)).unwrap_err();
        assert!(e.message.contains("not a dotted key"), "{e}");
    }

    #[test]
    fn overridden_experiments_equal_edited_files() {
        let text = "duration_s = 0.2\n[model]\nkind = \"two_element\"\n[activation]\nkind = \"constant\"\nvalue = 0.5\n[boundary]\nkind = \"isometric\"\nlength_mm = 65.0\n";
        let over = [("activation.value".to_string(), toml::Value::Float(0.8))];
        let a = experiment_from_text(Path::new("e.toml"), text, &over).unwrap();
        let edited = text.replace("value = 0.5", "value = 0.8");
        let b = experiment_from_text(Path::new("e.toml"), &edited, &[]).unwrap();
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        let bad = [("boundary.lenght_mm".to_string(), toml::Value::Float(1.0))];
        let e = experiment_from_text(Path::new("e.toml"), text, &bad).unwrap_err();
        assert!(e.to_string().contains("unknown field `lenght_mm`"), "{e}");
    }
}
