//! Fit and validation plans (`myolab fit`, `myolab validate`): the TOML schema, the
//! recordings it names, and its translation into a [`HillFit`], inverted activations and
//! predictions.
//!
//! Data handling, stated once (also in `docs/validation.md`):
//! - a recording's length is a length change about a reference; the model's muscle-tendon
//!   length is `length_offset_mm + recorded length`;
//! - recorded length is smoothed and differentiated by a quadratic Savitzky-Golay filter over
//!   `smoothing_s` before it drives the model (digitised or transducer noise on the length
//!   would otherwise pass through the stiff tendon into the predicted force); the force used
//!   for the inversion is smoothed the same way, and `dF/dt` comes from the same local fits;
//! - errors are always computed against the raw measured force.

use crate::error::{ConfigError, Error, Result};
use crate::experiment::{BuiltModel, ModelCfg, ModelKind};
use crate::muscle::Model;
use myolab_core::activation::{ActivationSignal, StimulusActivation};
use myolab_core::model::history::History;
use myolab_core::model::two_element::Inversion;
use myolab_core::model::{FourElementMassless, FourElementParams, TwoElement, TwoElementParams};
use myolab_core::signal::smooth::savitzky_golay;
use myolab_fit::hill::{
    FreeParameter, HillFit, SteadyWindow, TraceActivation, TraceBoundary, TraceIntegrator,
    TraceWindow, LENGTH_OFFSET,
};
use myolab_fit::trace::{TraceFit, TraceModel};
use myolab_fit::Bound;
use myolab_io::csv_source::ColumnMap;
use myolab_io::recording::Role;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    #[serde(default)]
    pub name: Option<String>,
    pub model: ModelCfg,
    #[serde(default)]
    pub recordings: RecordingsCfg,
    /// The stimulus-driven activation (the muscle file's `[activation]` table): its kind and
    /// the start (or fixed) values of its parameters, for windows and predictions whose
    /// `activation = { fit = KIND }`. Default: [`default_stimulus_activation`] of that kind.
    #[serde(default)]
    pub activation: Option<crate::muscle::ActivationFile>,
    #[serde(default, rename = "trial")]
    pub trials: Vec<TrialCfg>,
    #[serde(default)]
    pub fit: Option<FitCfg>,
    #[serde(default, rename = "predict")]
    pub predictions: Vec<PredictCfg>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingsCfg {
    /// Default file of every trial.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Muscle-tendon length (mm) at the recording's zero of length. Default 65 mm (the cat
    /// soleus preset's) for the two-element kinds; a four-element plan gives it (see
    /// [`Plan::length_offset_mm`]).
    #[serde(default)]
    pub length_offset_mm: Option<f64>,
    /// Savitzky-Golay window (s) for length, velocity, force and dF/dt.
    #[serde(default = "default_smoothing")]
    pub smoothing_s: f64,
    /// RK4 step (s) of trace windows and predictions.
    #[serde(default = "default_step")]
    pub step_s: f64,
    /// Ceiling of an inverted activation.
    #[serde(default = "default_max_activation")]
    pub max_activation: f64,
}

impl Default for RecordingsCfg {
    fn default() -> Self {
        Self {
            file: None,
            length_offset_mm: None,
            smoothing_s: default_smoothing(),
            step_s: default_step(),
            max_activation: default_max_activation(),
        }
    }
}

/// The two-element plans' length offset when none is given (mm): the cat soleus preset's
/// muscle-tendon length at optimum, about where the shipped recordings' zero lies.
const DEFAULT_TWO_ELEMENT_OFFSET_MM: f64 = 65.0;
fn default_smoothing() -> f64 {
    0.05
}
fn default_step() -> f64 {
    1e-4
}
fn default_max_activation() -> f64 {
    2.0
}
fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialCfg {
    pub name: String,
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Trial selector of a file with several (`43` for columns F43, L43).
    #[serde(default)]
    pub trial: Option<String>,
    #[serde(default)]
    pub columns: BTreeMap<String, String>,
    #[serde(default)]
    pub units: BTreeMap<String, String>,
    /// Gear ratio of the lever (force × G, length ÷ G), any format.
    #[serde(default)]
    pub gear_ratio: Option<f64>,
    /// Multiply the recorded length by −1, any format.
    #[serde(default)]
    pub invert_position: bool,
    /// What the trial is ("isometric at 0 mm", "active stretch 6 → 9 mm"): shown in the
    /// figure titles and the summary.
    #[serde(default)]
    pub condition: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitCfg {
    #[serde(default)]
    pub max_iterations: Option<usize>,
    #[serde(rename = "parameter")]
    pub parameters: Vec<ParamCfg>,
    #[serde(rename = "window")]
    pub windows: Vec<WindowCfg>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamCfg {
    pub name: String,
    #[serde(default)]
    pub min: Option<f64>,
    #[serde(default)]
    pub max: Option<f64>,
    #[serde(default)]
    pub positive: bool,
    /// Start value; default: the model's (or the offset's) value.
    #[serde(default)]
    pub initial: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WindowKind {
    Steady,
    Trace,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum VelocityCfg {
    /// The smoothed derivative of the recorded length.
    #[default]
    Measured,
    /// Zero (isometric plateaus: the length channel's noise is not movement).
    Zero,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowCfg {
    pub trial: String,
    pub start_s: f64,
    pub end_s: f64,
    pub kind: WindowKind,
    pub activation: WindowActivation,
    #[serde(default)]
    pub velocity: VelocityCfg,
    #[serde(default = "one")]
    pub weight: f64,
    /// Use every n-th sample (default 1).
    #[serde(default)]
    pub every: Option<usize>,
    /// The window was recorded under an isotonic (servo) lever, `{ threshold_force_n = F }`
    /// or `{ threshold_force_mn = F }` (trace windows only): the model is held at the
    /// window's first (smoothed) length until its force exceeds the threshold, then yields
    /// at it, and its length is compared with the recorded length (residuals in mm).
    #[serde(default)]
    pub isotonic: Option<IsotonicCfg>,
}

/// What an isotonic fit window's name ends with: its residuals, and so its RMS residual in
/// the report, are lengths in mm (every other window's are forces in N).
pub const ISOTONIC_WINDOW: &str = "(isotonic: length, mm)";

/// The isotonic lever of a fit window: its threshold force, in N or in mN (one of the two),
/// and the length it holds.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsotonicCfg {
    #[serde(default)]
    pub threshold_force_n: Option<f64>,
    #[serde(default)]
    pub threshold_force_mn: Option<f64>,
    /// The length the lever holds (mm, on the recording's scale). Default: the mean recorded
    /// length before the window's first stimulus (the lever holds then), else the window's
    /// first smoothed length.
    #[serde(default)]
    pub set_length_mm: Option<f64>,
}

/// The first samples of `idx` (increasing), those before the first stimulus among them:
/// where the lever holds the muscle at its set length.
fn held<'a>(d: &TrialData, idx: &'a [usize]) -> &'a [usize] {
    let start = d.time_s[idx[0]];
    let first = d.stimuli_s.iter().copied().find(|&t| t >= start);
    let n = idx
        .iter()
        .take_while(|&&k| first.is_some_and(|t| d.time_s[k] < t))
        .count();
    &idx[..n]
}

impl IsotonicCfg {
    /// The lever over the samples `idx` of trial `d`: its threshold and its set length,
    /// `set_length_mm` when given, else the mean raw length of those samples before the
    /// first stimulus among them (the lever holds then), else their first smoothed length.
    /// The samples at rest average the length channel's noise away; one smoothed sample at
    /// the edge keeps enough of it to bias a fit (measured: v_max 8 SE off at 0.005 mm of
    /// noise, `tests/isotonic.rs`).
    pub fn boundary(
        &self,
        d: &TrialData,
        idx: &[usize],
    ) -> std::result::Result<TraceBoundary, String> {
        let set_length_mm = self.set_length_mm.unwrap_or_else(|| {
            let rest = held(d, idx);
            if rest.len() >= 2 {
                rest.iter().map(|&k| d.length_mm[k]).sum::<f64>() / rest.len() as f64
            } else {
                d.smooth_length_mm[idx[0]]
            }
        });
        // the plan's threshold is the lever's setting, an absolute force
        Ok(TraceBoundary::Isotonic {
            set_length_mm,
            threshold_n: self.threshold_n()?,
            threshold_above_rest: false,
        })
    }

    /// How many of the window's first samples its set length is the mean of (0 when the set
    /// length is given, or taken from one smoothed sample): the fit carries that mean's
    /// error into its standard errors ([`TraceWindow::rest_samples`]).
    pub fn set_length_samples(&self, d: &TrialData, idx: &[usize]) -> usize {
        match (self.set_length_mm, held(d, idx).len()) {
            (None, n) if n >= 2 => n,
            _ => 0,
        }
    }

    /// The threshold (N): finite and positive, given once.
    pub fn threshold_n(&self) -> std::result::Result<f64, String> {
        let n = match (self.threshold_force_n, self.threshold_force_mn) {
            (Some(n), None) => n,
            (None, Some(mn)) => mn * 1e-3,
            _ => {
                return Err(
                    "give exactly one of `threshold_force_n` and `threshold_force_mn`".into(),
                )
            }
        };
        if n.is_finite() && n > 0.0 {
            Ok(n)
        } else {
            Err(format!("threshold {n} N: must be finite and positive"))
        }
    }
}

/// A fit window's activation: a constant (`activation = 1.0`), or the trial's stimuli through
/// the plan's stimulus-driven activation, whose parameters can be fitted (`activation = {
/// fit = "first_order" }`; trace windows only).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum WindowActivation {
    Level(f64),
    Stimulus(FitActivation),
}

/// `{ fit = "first_order" | "low_pass" }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitActivation {
    pub fit: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ActivationSource {
    /// Invert the model on this (isometric) trial's force (Perreault et al., II.E).
    Invert(String),
    /// A constant activation.
    Constant(f64),
    /// The trial's own stimuli through the stimulus-driven activation (`first_order` or
    /// `low_pass`) that [fit] fitted, or that the model file or the plan's [activation] gives.
    Fit(String),
}

/// The stimulus-driven activation a plan starts from when its `[activation]` table is absent:
/// first order with `tau_act_s = 0.01`, `tau_deact_s = 0.04` (`low_pass`: `tau_s = 0.02`),
/// an active state of `pulse_width_s = 0.004` per stimulus and `emd_s = 0.002` (values of the
/// order of a mammalian fast muscle at body temperature; start values for a fit, to be
/// replaced by the muscle's own). `kind` is `first_order` or `low_pass`.
pub fn default_stimulus_activation(kind: &str) -> Option<crate::muscle::ActivationFile> {
    use crate::muscle::ActivationFile;
    match kind {
        "first_order" => Some(ActivationFile::FirstOrder {
            tau_act_s: 0.01,
            tau_deact_s: 0.04,
            pulse_width_s: 0.004,
            emd_s: 0.002,
            slow_fraction: None,
            tau_slow_s: None,
        }),
        "low_pass" => Some(ActivationFile::LowPass {
            tau_s: 0.02,
            pulse_width_s: 0.004,
            emd_s: 0.002,
            slow_fraction: None,
            tau_slow_s: None,
        }),
        _ => None,
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictCfg {
    pub trial: String,
    pub activation: ActivationSource,
    /// Scoring window (default: the whole recording).
    #[serde(default)]
    pub start_s: Option<f64>,
    #[serde(default)]
    pub end_s: Option<f64>,
    /// The trial was recorded under an isotonic (servo) lever (as a fit window's
    /// `isotonic`): the model is simulated against the lever and its shortening scored.
    #[serde(default)]
    pub isotonic: Option<IsotonicCfg>,
}

/// A trial's samples: time (s), recorded length (mm) and force (N).
#[derive(Debug, Clone)]
pub struct TrialData {
    pub name: String,
    pub time_s: Vec<f64>,
    pub length_mm: Vec<f64>,
    pub force_n: Vec<f64>,
    /// Smoothed length and its derivative.
    pub smooth_length_mm: Vec<f64>,
    pub velocity_mm_per_s: Vec<f64>,
    /// Stimulus times (s, on the recording's clock) from its stimulus channel, if any.
    pub stimuli_s: Vec<f64>,
}

/// The plan's model: the two-element model, alone (`kind = "two_element"`) or with a history
/// element (`two_element_titin`, `two_element_enhanced`), returned beside it.
pub fn hill_model(cfg: &ModelCfg) -> Result<(TwoElement, Option<History>)> {
    if cfg.curves.is_some() {
        // refused rather than ignored: the fit rebuilds the model from its parameters
        return Err(ConfigError {
            table: "model".into(),
            key: "curves".into(),
            message:
                "applies to `simulate` experiments; plans fit and validate with the exact curves"
                    .into(),
        }
        .into());
    }
    match cfg.build()? {
        BuiltModel::Two(m) => Ok((m, None)),
        BuiltModel::TwoTitin(m) => Ok((m.hill().clone(), Some(History::Titin(*m.titin())))),
        BuiltModel::TwoEnhanced(m) => {
            Ok((m.hill().clone(), Some(History::Enhancement(*m.params()))))
        }
        _ => Err(ConfigError {
            table: "model".into(),
            key: "kind".into(),
            message: "the Hill-model method (inversion, steady windows, history elements) takes two_element, two_element_titin or two_element_enhanced".into(),
        }
        .into()),
    }
}

/// The plan's model, as `fit` and `validate` use it: a two-element kind ([`hill_model`], its
/// history element beside it), or the four-element model in its massless limit
/// (`kind = "four_element_massless"`), fitted to traces only. The four-element model with its
/// D-line mass is refused rather than quietly fitted without it: its 0.2 mg relax in about a
/// microsecond and change no force a lever records (docs/models.md §5.2), so the massless
/// limit is the model the Blümel study fits, and the plan says so by its kind.
pub fn plan_model(cfg: &ModelCfg) -> Result<(Model, Option<History>)> {
    match cfg.kind {
        ModelKind::FourElementMassless => match cfg.build()? {
            BuiltModel::FourMassless(m) => Ok((Model::FourElement(m), None)),
            _ => unreachable!("a four_element_massless [model] builds the massless model"),
        },
        ModelKind::FourElement => Err(ConfigError::new(
            "model",
            "kind",
            "plans fit and validate the four-element model in its massless limit, as the Blümel study fits it: kind = \"four_element_massless\" (the D line's 0.2 mg relax in about a microsecond and change no force a lever records)",
        )
        .into()),
        _ => hill_model(cfg).map(|(m, h)| (Model::TwoElement(m), h)),
    }
}

impl Plan {
    /// The stimulus-driven activation that the plan's windows and predictions name with
    /// `{ fit = KIND }`: the [activation] table, else [`default_stimulus_activation`] of that
    /// kind; one kind for the whole plan. `None` when neither names one.
    pub fn stimulus_activation(&self) -> Result<Option<StimulusActivation>> {
        let mut named: Vec<(String, &str)> = Vec::new();
        if let Some(fit) = &self.fit {
            for (i, w) in fit.windows.iter().enumerate() {
                if let WindowActivation::Stimulus(f) = &w.activation {
                    named.push((format!("fit.window.{i}"), f.fit.as_str()));
                }
            }
        }
        for (i, p) in self.predictions.iter().enumerate() {
            if let ActivationSource::Fit(kind) = &p.activation {
                named.push((format!("predict.{i}"), kind.as_str()));
            }
        }
        for (table, kind) in &named {
            if default_stimulus_activation(kind).is_none() {
                return Err(ConfigError::new(
                    table,
                    "activation",
                    format!("`fit = \"{kind}\"`: known stimulus-driven activations are first_order and low_pass"),
                )
                .into());
            }
        }
        let file = match (&self.activation, named.first()) {
            (Some(a), _) => *a,
            (None, Some((_, kind))) => default_stimulus_activation(kind).expect("checked"),
            (None, None) => return Ok(None),
        };
        if let Some((table, kind)) = named.iter().find(|(_, k)| *k != file.kind()) {
            let given = if self.activation.is_some() {
                "the [activation] table"
            } else {
                "another window or prediction"
            };
            return Err(ConfigError::new(
                table,
                "activation",
                format!(
                    "`fit = \"{kind}\"`, but {given} is {}: a plan has one stimulus-driven activation",
                    file.kind()
                ),
            )
            .into());
        }
        Ok(Some(
            file.build()
                .map_err(|e| ConfigError::param("activation", e))?,
        ))
    }

    /// The muscle-tendon length (mm) at the recordings' zero of length: `[recordings]
    /// length_offset_mm`, else 65 mm for the two-element kinds. A four-element plan must give
    /// it: that model's force-length curve is fixed in absolute mm (its lobe ends at 2.7 mm,
    /// docs/models.md §5.2), so no default suits every muscle.
    pub fn length_offset_mm(&self) -> Result<f64> {
        match (self.recordings.length_offset_mm, self.model.kind) {
            (Some(x), _) if x.is_finite() => Ok(x),
            (Some(x), _) => Err(ConfigError::new(
                "recordings",
                "length_offset_mm",
                format!("{x}: must be a finite length in mm"),
            )
            .into()),
            (None, ModelKind::FourElement | ModelKind::FourElementMassless) => {
                Err(ConfigError::new(
                    "recordings",
                    "length_offset_mm",
                    "absent: the four-element model's lengths are absolute (its force-length curve is fixed in mm); give the muscle-tendon length (mm) at the recordings' zero of length",
                )
                .into())
            }
            (None, _) => Ok(DEFAULT_TWO_ELEMENT_OFFSET_MM),
        }
    }

    /// The kind of the plan's stimulus-driven activation, for messages.
    fn activation_kind(&self) -> &'static str {
        match self.stimulus_activation() {
            Ok(Some(a)) => crate::muscle::ActivationFile::from(&a).kind(),
            _ => "stimulus-driven",
        }
    }

    /// The [[trial]] named `name`, which the key `key` of `table` refers to.
    pub fn trial_cfg(&self, name: &str, table: &str) -> Result<&TrialCfg> {
        self.trial_ref(name, table, "trial")
    }

    /// As [`Self::trial_cfg`], for a reference held by another key (`activation`).
    pub fn trial_ref(&self, name: &str, table: &str, key: &str) -> Result<&TrialCfg> {
        self.trials.iter().find(|t| t.name == name).ok_or_else(|| {
            let known: Vec<_> = self.trials.iter().map(|t| t.name.as_str()).collect();
            ConfigError {
                table: table.into(),
                key: key.into(),
                message: format!(
                    "trial `{name}` is not among the [[trial]] tables (known: {})",
                    known.join(", ")
                ),
            }
            .into()
        })
    }

    /// Every recording the plan reads, resolved from `dir`.
    pub fn input_paths(&self, dir: &Path) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self
            .trials
            .iter()
            .filter_map(|t| t.file.as_ref().or(self.recordings.file.as_ref()))
            .map(|f| crate::experiment::resolve(dir, f))
            .collect();
        if let Some(f) = &self.recordings.file {
            v.push(crate::experiment::resolve(dir, f));
        }
        v.sort();
        v.dedup();
        v
    }

    /// Read every [[trial]] once. Returns the trials by name and the readers' warnings
    /// (`file: warning`, each once).
    pub fn load_trials(&self, dir: &Path) -> Result<(BTreeMap<String, TrialData>, Vec<String>)> {
        let mut out = BTreeMap::new();
        let mut warned = std::collections::BTreeSet::new();
        let mut warnings = Vec::new();
        for (i, t) in self.trials.iter().enumerate() {
            if out.contains_key(&t.name) {
                return Err(ConfigError {
                    table: format!("trial.{i}"),
                    key: "name".into(),
                    message: format!("[[trial]] `{}` is given twice", t.name),
                }
                .into());
            }
            let file = t
                .file
                .as_ref()
                .or(self.recordings.file.as_ref())
                .ok_or_else(|| {
                    ConfigError::new(
                        &format!("trial.{i}"),
                        "file",
                        format!(
                            "[[trial]] `{}`: no `file`, and no [recordings] file",
                            t.name
                        ),
                    )
                })?;
            let path = crate::experiment::resolve(dir, file);
            let map = ColumnMap {
                trial: t.trial.clone(),
                columns: t.columns.clone(),
                units: t.units.clone(),
                gear_ratio: t.gear_ratio,
                invert_position: t.invert_position,
            };
            let rec = myolab_io::open::read_recording(&path, &map)?;
            for w in &rec.header.warnings {
                if warned.insert((path.clone(), w.clone())) {
                    warnings.push(format!("{}: {w}", path.display()));
                }
            }
            let (finfo, force) = rec.channel(Role::Force).ok_or_else(|| {
                Error::input(&path, format!("trial `{}` has no force channel", t.name))
            })?;
            let to_n = crate::recording::newtons_per(&finfo.unit).ok_or_else(|| {
                Error::input(
                    &path,
                    format!(
                        "trial `{}`: force in `{}` cannot be converted to N",
                        t.name, finfo.unit
                    ),
                )
            })?;
            let (_, length) = rec.channel(Role::Length).ok_or_else(|| {
                Error::input(&path, format!("trial `{}` has no length channel", t.name))
            })?;
            // the smoothing window must fit inside the recording (1e9 s was accepted)
            let span = match (rec.time_s.first(), rec.time_s.last()) {
                (Some(a), Some(b)) => b - a,
                _ => 0.0,
            };
            let smoothing = self.recordings.smoothing_s;
            // (0: no smoothing, as a quick release's step needs)
            if !(smoothing.is_finite() && smoothing >= 0.0 && smoothing <= span) {
                return Err(ConfigError::new(
                    "recordings",
                    "smoothing_s",
                    format!(
                        "`smoothing_s` = {smoothing}: must be at least 0 s (0: no smoothing) and at most the length of trial `{}` ({span} s)",
                        t.name
                    ),
                )
                .into());
            }
            let s = savitzky_golay(&rec.time_s, length, self.recordings.smoothing_s, 2)
                .map_err(|e| Error::input(&path, format!("trial `{}`: {e}", t.name)))?;
            out.insert(
                t.name.clone(),
                TrialData {
                    name: t.name.clone(),
                    time_s: rec.time_s.clone(),
                    length_mm: length.to_vec(),
                    force_n: force.iter().map(|f| f * to_n).collect(),
                    smooth_length_mm: s.values,
                    velocity_mm_per_s: s.derivatives,
                    stimuli_s: rec.stimulus_times_s.clone(),
                },
            );
        }
        Ok((out, warnings))
    }

    /// The fitting problem of the [fit] table, for a two-element kind.
    pub fn hill_fit(
        &self,
        fit: &FitCfg,
        base: TwoElementParams,
        data: &BTreeMap<String, TrialData>,
    ) -> Result<HillFit> {
        let stimulus_activation = self.stimulus_activation()?;
        let history = hill_model(&self.model)?.1;
        let free = self.free_parameters(
            fit,
            &TwoElementParams::NAMES,
            &|n| base.get(n),
            stimulus_activation.as_ref(),
            history.as_ref(),
        )?;
        let (steady, trace) = self.fit_windows(fit, data)?;
        Ok(HillFit {
            base,
            length_offset_mm: self.length_offset_mm()?,
            stimulus_activation,
            history,
            free,
            steady,
            trace,
        })
    }

    /// The fitting problem of the [fit] table, for the four-element model (massless): trace
    /// windows only, each compared sample by sample with a simulation through its recorded
    /// length, driven by a constant activation or by the trial's stimuli.
    pub fn four_element_fit(
        &self,
        fit: &FitCfg,
        base: FourElementParams,
        data: &BTreeMap<String, TrialData>,
    ) -> Result<TraceFit<FourElementMassless>> {
        if let Some(i) = fit
            .windows
            .iter()
            .position(|w| w.kind == WindowKind::Steady)
        {
            return Err(ConfigError::new(
                &format!("fit.window.{i}"),
                "kind",
                "a steady window compares with the two-element model's steady state; the four-element model is fitted to whole traces: kind = \"trace\"",
            )
            .into());
        }
        let stimulus_activation = self.stimulus_activation()?;
        let free = self.free_parameters(
            fit,
            <FourElementMassless as TraceModel>::names(),
            &|n| base.get(n),
            stimulus_activation.as_ref(),
            None,
        )?;
        let (_, trace) = self.fit_windows(fit, data)?;
        Ok(TraceFit {
            base,
            length_offset_mm: self.length_offset_mm()?,
            // a plan without stimulus-driven windows drives none by it: any activation does
            stimulus_activation: stimulus_activation.unwrap_or_else(|| {
                default_stimulus_activation("first_order")
                    .expect("a known kind")
                    .build()
                    .expect("the default is valid")
            }),
            free,
            trace,
        })
    }

    /// The [fit] table's free parameters: the model's (`model_names`, each valued by
    /// `model_value`), the length offset, and those of the stimulus activation and the history
    /// element when the plan has them. Refused at the parameter's table: an unknown or
    /// repeated name, bounds given by halves, a start value outside its bounds.
    fn free_parameters(
        &self,
        fit: &FitCfg,
        model_names: &[&str],
        model_value: &dyn Fn(&str) -> Option<f64>,
        stimulus_activation: Option<&StimulusActivation>,
        history: Option<&History>,
    ) -> Result<Vec<FreeParameter>> {
        let mut free: Vec<FreeParameter> = Vec::new();
        for (i, p) in fit.parameters.iter().enumerate() {
            let table = format!("fit.parameter.{i}");
            let err = |key: &str, message: String| -> Error {
                ConfigError {
                    table: table.clone(),
                    key: key.into(),
                    message,
                }
                .into()
            };
            if free.iter().any(|f| f.name == p.name) {
                return Err(err(
                    "name",
                    format!("parameter `{}` is listed twice in [fit]", p.name),
                ));
            }
            let of_activation = stimulus_activation
                .and_then(|a| a.get(&p.name))
                .or_else(|| history.and_then(|h| h.get(&p.name)));
            let of_model = model_value(&p.name);
            if p.name != LENGTH_OFFSET && of_model.is_none() && of_activation.is_none() {
                let activation_names = match stimulus_activation {
                    Some(a) => format!(", and of the {} activation: {}", self.activation_kind(), a.names().join(", ")),
                    None if StimulusActivation::ALL_NAMES.contains(&p.name.as_str()) => {
                        " (an activation parameter: give a window `activation = { fit = \"first_order\" }` or \"low_pass\")".into()
                    }
                    None => String::new(),
                };
                let history_names = history.map_or(String::new(), |h| {
                    format!(", and of {}: {}", h.kind(), h.names().join(", "))
                });
                return Err(ConfigError {
                    table,
                    key: "name".into(),
                    message: format!(
                        "unknown parameter `{}`; fittable: {LENGTH_OFFSET}, {}{activation_names}{history_names}",
                        p.name,
                        model_names.join(", ")
                    ),
                }
                .into());
            }
            let current = if p.name == LENGTH_OFFSET {
                self.length_offset_mm()?
            } else if let Some(v) = of_activation {
                v
            } else {
                of_model.expect("known name")
            };
            let bound = match (p.min, p.max, p.positive) {
                (Some(lo), Some(hi), false) if lo < hi => Bound::Interval(lo, hi),
                (None, None, true) => Bound::Positive,
                (None, None, false) => Bound::Free,
                _ => {
                    return Err(err(
                        if p.min.is_some() { "min" } else { "max" },
                        format!(
                            "parameter `{}`: give `min` and `max` (min < max), or `positive = true`, or neither",
                            p.name
                        ),
                    ))
                }
            };
            let initial = p.initial.unwrap_or(current);
            let inside = match bound {
                Bound::Interval(lo, hi) => initial > lo && initial < hi,
                Bound::Positive => initial > 0.0,
                _ => initial.is_finite(),
            };
            if !(inside && initial.is_finite()) {
                return Err(err(
                    if p.initial.is_some() {
                        "initial"
                    } else {
                        "name"
                    },
                    format!(
                        "parameter `{}`: start value {initial} is not inside its bounds {bound:?}",
                        p.name
                    ),
                ));
            }
            free.push(FreeParameter {
                name: p.name.clone(),
                bound,
                initial,
            });
        }
        Ok(free)
    }

    /// The [fit] table's windows over the loaded trials: steady and trace. Refused at the
    /// window's table: an unknown trial, too few samples, a window outside its recording or
    /// with movement where it declares none, a stimulus-driven window without stimuli or
    /// starting after one.
    fn fit_windows(
        &self,
        fit: &FitCfg,
        data: &BTreeMap<String, TrialData>,
    ) -> Result<(Vec<SteadyWindow>, Vec<TraceWindow>)> {
        let mut steady = Vec::new();
        let mut trace = Vec::new();
        for (i, w) in fit.windows.iter().enumerate() {
            let table = format!("fit.window.{i}");
            self.trial_cfg(&w.trial, &table)?;
            let d = &data[&w.trial];
            let every = match w.every {
                None => 1,
                Some(0) => {
                    return Err(ConfigError {
                        table,
                        key: "every".into(),
                        message: "`every` = 0: use every n-th sample with n >= 1".into(),
                    }
                    .into())
                }
                Some(n) => n,
            };
            // a window's residuals count `weight` times: a negative or zero weight would
            // turn the fit away from the data or drop the window unsaid (issue 37 item 11)
            if !(w.weight.is_finite() && w.weight > 0.0) {
                return Err(ConfigError {
                    table,
                    key: "weight".into(),
                    message: format!(
                        "`weight` = {}: must be finite and > 0 (drop the window to leave it out)",
                        w.weight
                    ),
                }
                .into());
            }
            let idx: Vec<usize> = (0..d.time_s.len())
                .filter(|&k| d.time_s[k] >= w.start_s && d.time_s[k] <= w.end_s)
                .step_by(every)
                .collect();
            if idx.len() < 2 {
                return Err(ConfigError {
                    table,
                    key: "start_s".into(),
                    message: format!(
                        "window {} (trial `{}`): fewer than 2 samples between {} s and {} s (the recording spans {} to {} s)",
                        i + 1,
                        w.trial,
                        w.start_s,
                        w.end_s,
                        d.time_s[0],
                        d.time_s[d.time_s.len() - 1]
                    ),
                }
                .into());
            }
            check_window(i, w, d).map_err(|(key, message)| ConfigError {
                table: table.clone(),
                key: key.into(),
                message,
            })?;
            let boundary = match (&w.isotonic, w.kind) {
                (None, _) => TraceBoundary::Length,
                (Some(_), WindowKind::Steady) => {
                    return Err(ConfigError::new(
                        &table,
                        "isotonic",
                        "applies to kind = \"trace\" windows: the lever's holding and yielding are simulated",
                    )
                    .into())
                }
                (Some(iso), WindowKind::Trace) => iso
                    .boundary(d, &idx)
                    .map_err(|m| ConfigError::new(&table, "isotonic", m))?,
            };
            // absolute forces under length control; under a lever, the samples its set
            // length is the mean of
            let rest_samples = w
                .isotonic
                .as_ref()
                .map_or(0, |iso| iso.set_length_samples(d, &idx));
            let name = match boundary {
                TraceBoundary::Length => format!("{} {}-{} s", w.trial, w.start_s, w.end_s),
                // its residuals are lengths: the name says so wherever the RMSE is shown
                TraceBoundary::Isotonic { .. } => {
                    format!("{} {}-{} s {ISOTONIC_WINDOW}", w.trial, w.start_s, w.end_s)
                }
            };
            let pick = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
            let level = match (&w.activation, w.kind) {
                (WindowActivation::Level(a), _) => Some(*a),
                (WindowActivation::Stimulus(_), WindowKind::Steady) => {
                    return Err(ConfigError::new(
                        &table,
                        "activation",
                        "a steady window compares with the steady state at one activation: give a number, or make it kind = \"trace\" to drive it by the stimuli",
                    )
                    .into())
                }
                (WindowActivation::Stimulus(_), WindowKind::Trace) => None,
            };
            let activation = match level {
                Some(a) => TraceActivation::Constant(a),
                None => {
                    if d.stimuli_s.is_empty() {
                        return Err(ConfigError::new(
                            &table,
                            "activation",
                            format!(
                                "window {} (trial `{}`) is driven by the stimuli, but the recording has no stimulus channel (or no stimulus in it)",
                                i + 1,
                                w.trial
                            ),
                        )
                        .into());
                    }
                    if let Some(t) = d.stimuli_s.iter().find(|&&t| t < w.start_s) {
                        return Err(ConfigError::new(
                            &table,
                            "start_s",
                            format!(
                                "window {} (trial `{}`) starts at {} s, after the stimulus at {t} s: a stimulus-driven window starts at rest, before the first stimulus",
                                i + 1,
                                w.trial,
                                w.start_s
                            ),
                        )
                        .into());
                    }
                    TraceActivation::Stimuli(d.stimuli_s.clone())
                }
            };
            match w.kind {
                WindowKind::Steady => steady.push(SteadyWindow {
                    name,
                    activation: level.expect("steady windows have a level"),
                    lengths_mm: pick(&d.smooth_length_mm),
                    velocities_mm_per_s: match w.velocity {
                        VelocityCfg::Measured => pick(&d.velocity_mm_per_s),
                        VelocityCfg::Zero => vec![0.0; idx.len()],
                    },
                    forces_n: pick(&d.force_n),
                    weight: w.weight,
                }),
                WindowKind::Trace => trace.push(TraceWindow {
                    name,
                    activation,
                    times_s: pick(&d.time_s),
                    // under length control the (smoothed) length drives the model; under an
                    // isotonic lever the raw length is what the model is compared with
                    lengths_mm: match boundary {
                        TraceBoundary::Length => pick(&d.smooth_length_mm),
                        TraceBoundary::Isotonic { .. } => pick(&d.length_mm),
                    },
                    forces_n: pick(&d.force_n),
                    weight: w.weight,
                    integrator: TraceIntegrator::Rk4 {
                        step_s: self.recordings.step_s,
                    },
                    rest_samples,
                    boundary,
                }),
            }
        }
        Ok((steady, trace))
    }
}

/// What a fit window must satisfy besides holding samples: it lies inside its recording
/// (half a sample of slack at each end), and a window that declares `velocity = "zero"`
/// holds no movement: its smoothed length changes by no more than five times the length
/// channel's noise (the SD of raw minus smoothed length in the window), and at most 0.05 mm
/// on a noise-free channel. Returns the key to blame and the message.
fn check_window(i: usize, w: &WindowCfg, d: &TrialData) -> Result<(), (&'static str, String)> {
    let n = d.time_s.len();
    let (t0, t1) = (d.time_s[0], d.time_s[n - 1]);
    let half = 0.5 * (t1 - t0) / (n - 1).max(1) as f64;
    let which = format!(
        "window {} (trial `{}`, {} to {} s)",
        i + 1,
        w.trial,
        w.start_s,
        w.end_s
    );
    if w.end_s > t1 + half {
        return Err((
            "end_s",
            format!("{which} runs past the end of its recording ({t0} to {t1} s)"),
        ));
    }
    if w.start_s < t0 - half {
        return Err((
            "start_s",
            format!("{which} starts before its recording ({t0} to {t1} s)"),
        ));
    }
    if w.kind == WindowKind::Steady && w.velocity == VelocityCfg::Zero {
        let idx: Vec<usize> = (0..n)
            .filter(|&k| d.time_s[k] >= w.start_s && d.time_s[k] <= w.end_s)
            .collect();
        let (lo, hi) = idx
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &k| {
                (a.min(d.smooth_length_mm[k]), b.max(d.smooth_length_mm[k]))
            });
        let resid: Vec<f64> = idx
            .iter()
            .map(|&k| d.length_mm[k] - d.smooth_length_mm[k])
            .collect();
        let mean = resid.iter().sum::<f64>() / resid.len() as f64;
        let sd = (resid.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / resid.len() as f64)
            .sqrt();
        let limit = (5.0 * sd).max(0.05);
        if hi - lo > limit {
            return Err((
                "velocity",
                format!(
                    "{which} declares velocity = \"zero\", but its length changes by {:.3} mm (the channel's noise: SD {sd:.3} mm): the window holds movement; keep it to the plateau, or use velocity = \"measured\"",
                    hi - lo
                ),
            ));
        }
    }
    Ok(())
}

/// An activation obtained by inverting the model on a trial's force.
#[derive(Debug, Clone)]
pub struct Inverted {
    pub time_s: Vec<f64>,
    pub activation: Vec<f64>,
    pub below_floor: usize,
    pub clipped: usize,
}

/// Perreault et al. II.E on a recording: smooth the force and take dF/dt from the same local
/// quadratic fits, then invert sample by sample ([`TwoElement::invert_activation`]).
pub fn invert(
    m: &TwoElement,
    offset: f64,
    d: &TrialData,
    smoothing_s: f64,
    max_activation: f64,
) -> Result<Inverted> {
    let f = savitzky_golay(&d.time_s, &d.force_n, smoothing_s, 2)
        .map_err(|e| Error::trial(&d.name, e))?;
    let mut out = Inverted {
        time_s: d.time_s.clone(),
        activation: Vec::with_capacity(d.time_s.len()),
        below_floor: 0,
        clipped: 0,
    };
    for k in 0..d.time_s.len() {
        let s = m.invert_activation(
            offset + d.smooth_length_mm[k],
            d.velocity_mm_per_s[k],
            f.values[k],
            f.derivatives[k],
            max_activation,
        );
        match s.status {
            Inversion::Exact => {}
            Inversion::BelowFloor => out.below_floor += 1,
            Inversion::Clipped => out.clipped += 1,
        }
        out.activation.push(s.activation);
    }
    Ok(out)
}

/// The model's force (N) at a trial's sample times under its (smoothed) recorded length and
/// the activation `act`, integrated by RK4 from the equilibrium at the first sample; the
/// two-element model with its history element when it has one.
pub fn predict(
    m: &Model,
    history: Option<&History>,
    offset: f64,
    d: &TrialData,
    act: &ActivationSignal,
    step_s: f64,
) -> Result<Vec<f64>> {
    let (times, lengths, shifted) = trial_drive(offset, d, act);
    let integrator = TraceIntegrator::Rk4 { step_s };
    match m {
        Model::TwoElement(two) => myolab_fit::hill::force_with_history(
            two, history, &times, &lengths, &shifted, integrator,
        ),
        Model::FourElement(four) => four.force_n(&times, &lengths, &shifted, integrator),
    }
    .map_err(|e| Error::trial(&d.name, format!("prediction: {e}")))
}

/// The model against the isotonic lever `boundary` ([`IsotonicCfg::boundary`]) through a
/// whole trial, driven by the activation `act`, integrated by RK4 at `step_s` from the
/// equilibrium at the set length: its length (mm, on the recording's scale) and force (N)
/// at the trial's samples.
pub fn predict_isotonic(
    m: &Model,
    history: Option<&History>,
    offset: f64,
    d: &TrialData,
    act: &ActivationSignal,
    (boundary, step_s): (TraceBoundary, f64),
) -> Result<(Vec<f64>, Vec<f64>)> {
    let (times, lengths, shifted) = trial_drive(offset, d, act);
    let drive = myolab_fit::hill::Drive {
        boundary,
        offset_mm: offset,
        times_s: &times,
        lengths_mm: &lengths,
        activation: &shifted,
        integrator: TraceIntegrator::Rk4 { step_s },
    };
    match m {
        Model::TwoElement(two) => myolab_fit::hill::lever_with_history(two, history, &drive),
        Model::FourElement(four) => myolab_fit::hill::sampled_lever(four, &drive),
    }
    .map_err(|e| Error::trial(&d.name, format!("prediction: {e}")))
}

/// What drives a whole trial's prediction: its sample times from 0, its muscle-tendon
/// lengths (`offset` + smoothed recorded length) and the activation `act` on that clock.
fn trial_drive(
    offset: f64,
    d: &TrialData,
    act: &ActivationSignal,
) -> (Vec<f64>, Vec<f64>, ActivationSignal) {
    let t0 = d.time_s[0];
    let times: Vec<f64> = d.time_s.iter().map(|t| t - t0).collect();
    let lengths: Vec<f64> = d.smooth_length_mm.iter().map(|l| offset + l).collect();
    let shifted = shift_activation(act, t0, &times);
    (times, lengths, shifted)
}

/// The activation on the trial's own clock (which starts at 0 in the simulation): sampled
/// at the trial's times, so that activation and length share one time base.
fn shift_activation(act: &ActivationSignal, t0: f64, times: &[f64]) -> ActivationSignal {
    let values: Vec<f64> = times.iter().map(|&t| act.value(t + t0).max(0.0)).collect();
    ActivationSignal::prescribed(times.to_vec(), values).expect("sampled activation is valid")
}

/// Where a plan's relative paths are resolved from.
pub fn plan_dir(path: &Path) -> PathBuf {
    path.parent().unwrap_or(Path::new(".")).to_path_buf()
}
