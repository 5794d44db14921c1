//! `myolab characterize`: a muscle's model (the two-element model, or the four-element
//! model with `--model four_element`) and stimulus-driven activation, fitted to its own
//! recordings in stages, then jointly.
//!
//! The stages follow the Perreault et al. estimation (passive properties first, then what
//! activation determines, then the force-velocity relation), with the recordings that
//! determine each:
//!
//! | stage | recordings | free parameters |
//! |---|---|---|
//! | passive | passive stretches (no stimulus, moving) | `pe_scale`, `pe_shape` |
//! | force_length | the isometric recordings, when at three or more lengths over at least 0.2 l_opt or with peaks that change by a fifth or more across them | `fl_omega`, `f_max_n`; `fl_beta`, `fl_rho` with five or more lengths over at least 0.3 l_opt; `length_offset_mm` when the isometric recordings sit at two or more lengths |
//! | activation | twitches, tetani (isometric) | `f_max_n`, activation (`tau_act_s`, `tau_deact_s` or `tau_s`, `pulse_width_s`, `emd_s`); `length_offset_mm` as above |
//! | series_elasticity | quick releases (as recognised, or any recording with a step under stimulation of more than 0.01 l_opt within 5 ms between lengths held 45 ms before and after), with the isometric recordings | `tendon_strain_at_fmax` |
//! | force_velocity | work loops, ramps (stimulated, moving) | `v_max_lopt_per_s`, `fv_curvature` where one shortens under stimulation (by more than 0.01 l_opt), and `tendon_strain_at_fmax` when isometric recordings are given and no quick step is; else the lengthening branch's `fv_f_ecc`, `fv_ecc_slope_ratio` (active stretches only); with no isometric recording also the activation stage's |
//! | joint | all | every parameter freed above |
//! | slow_activation | the last stage's, when a tetanus is among them | the last stage's and `slow_fraction`, `tau_slow_s`; kept only when BIC falls by more than 10 with no fit problem ([`Options::slow_activation`]) |
//!
//! The table names the two-element model's parameters; the four-element model's stages free
//! its own (module `family`): passive `k1_un`, `k2_per_mm`; activation `f_max_mn`; force_length
//! `curv_omega` (its curve has no further shape parameter); series elasticity `k3_per_mm2`;
//! force_velocity `v_max_scale_mm_per_s`, `c_pos` (shortening) or `v_max_neg_mm_per_s`,
//! `c_neg` (lengthening only). Its lengths are absolute millimetres (its force-length curve
//! is the stick insect's), its length thresholds fractions of the CE's optimal length at full
//! activation instead of l_opt.
//!
//! Each stimulated recording under length control is fitted over its part from 0.2 s before
//! its first stimulus to 0.2 s after it has relaxed (`data::fitted_part`); its force above rest
//! is measured over the part's rest. The start is the data's where they say something: F_max
//! and the activation constants from the isometric trials, the length offset from their
//! peak force against length (`data::isometric_peak_curve`), l_opt raised from the preset's
//! where the shortest length under stimulation lies farther below that peak. The
//! integration is checked on the recordings against a five times smaller step at the start
//! (a larger difference than a recording tolerates, half its force noise or 2 % of the
//! model's misfit, switches to the smaller step, which the muscle file keeps) and at the
//! fitted values (a problem). Each fit reports its
//! iterations, RMSE and a bound on the time left ([`Options::progress`]).
//!
//! Each stage starts from the previous one's values; the joint fit is the answer, and its
//! standard errors and correlations are the report. Everything not freed stays at the
//! preset's value and is listed as assumed, with the recording that would determine it. A
//! fit with problems (a parameter the data do not determine, a pair that cannot be told
//! apart) is refused unless accepted, as for `myolab fit`.

mod data;
mod family;
mod integration_check;
pub mod van_soest_hatze;

use crate::error::{Error, Result};
use crate::muscle::{Kind, Muscle, MuscleRecording};
use crate::validate::{determined_by, FitReport};
use data::{fitted_part, isometric_peak_curve, peak_variation, FL_PEAK_VARIATION};
use family::Family;
pub use family::ModelKind;
use integration_check::{finer, integration_error, integrator_words};
use myolab_core::activation::{StimulusActivation, StimulusDynamics};
use myolab_core::model::{FourElementMassless, TwoElement};
use myolab_fit::hill::{FreeParameter, TraceIntegrator, LENGTH_OFFSET};
use myolab_fit::trace::{TraceFit, TraceFitted};
use myolab_fit::{Bound, Options as LmOptions, Residuals};
use serde::Serialize;
use std::collections::BTreeMap;

/// The activation dynamics to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    FirstOrder,
    LowPass,
}

impl Dynamics {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "first_order" => Some(Dynamics::FirstOrder),
            "low_pass" => Some(Dynamics::LowPass),
            _ => None,
        }
    }
}

/// What to characterize with.
#[derive(Debug, Clone)]
pub struct Options {
    /// The model to fit.
    pub model: ModelKind,
    /// The preset the fit starts from and keeps where the data say nothing; `None`: the
    /// model's default ([`ModelKind::default_preset`]).
    pub preset: Option<String>,
    pub dynamics: Dynamics,
    /// Muscle-tendon length (mm) at the recordings' zero of length; `None`: the length of the
    /// first isometric recording (else the first recording's reference length: a work loop's
    /// centre, a stretch's or ramp's resting length) is taken as the length at which the fibre
    /// is at l_opt with the tendon at its slack length (the four-element model: the CE at its
    /// optimum under full activation, the series element slack).
    pub length_offset_mm: Option<f64>,
    /// Values the lab supplies (measured, or taken from the literature), by name: the
    /// model's (`l_opt_mm`, `f_max_n`, `tendon_slack_mm`, … of the two-element model) and the
    /// activation's (`tau_act_s`, `emd_s`, …). They replace the preset's and the data-driven
    /// start's, are never fitted, and are reported as given. A given `l_opt_mm` scales the
    /// preset's `tendon_slack_mm` with it unless that is given too.
    pub given: Vec<(String, f64)>,
    pub max_iterations: Option<usize>,
    /// Test the slow activation component where a tetanus is among the recordings (the
    /// `slow_activation` stage; two more fits of the last stage's size).
    pub slow_activation: bool,
    /// How the recordings are simulated (kept in the muscle file, so that `predict`
    /// simulates them the same way): RK4 at 0.1 ms by default; SDIRK2 at 1 ms is about six
    /// times faster on slow movements ([`TraceIntegrator`]).
    pub integrator: TraceIntegrator,
    /// Told each stage as it starts (the CLI prints it on standard error); the pipeline
    /// itself prints nothing.
    pub progress: Option<fn(&str)>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            model: ModelKind::TwoElement,
            preset: None,
            dynamics: Dynamics::FirstOrder,
            length_offset_mm: None,
            given: Vec::new(),
            max_iterations: None,
            slow_activation: true,
            integrator: crate::muscle::DEFAULT_INTEGRATOR,
            progress: None,
        }
    }
}

/// The preset `name` of the family `F`.
fn preset<F: Family>(name: &str) -> Result<F::Params> {
    F::preset(name).ok_or_else(|| {
        Error::Config(crate::ConfigError::new(
            "",
            "preset",
            format!(
                "unknown preset `{name}` for {} (known: {})",
                F::KIND,
                F::preset_names().join(", ")
            ),
        ))
    })
}

/// One stage's fit.
#[derive(Debug, Clone, Serialize)]
pub struct Stage {
    pub name: &'static str,
    pub recordings: Vec<String>,
    pub parameters: Vec<String>,
    pub rmse_n: f64,
    pub iterations: usize,
    pub converged: bool,
}

/// How well the joint fit reproduces each recording: force above rest, or on an isotonic
/// lever its shortening (`compared`, as [`crate::muscle::Predicted`]).
#[derive(Debug, Clone, Serialize)]
pub struct RecordingFit {
    pub file: String,
    pub kind: Kind,
    pub samples: usize,
    pub stimuli: usize,
    pub compared: &'static str,
    /// The force's RMSE (N), whatever is compared.
    pub rmse_n: f64,
    /// The shortening's RMSE (mm), on an isotonic lever.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rmse_mm: Option<f64>,
    /// Of what is compared.
    pub percent_rms: f64,
}

/// A parameter kept at its preset or assumed value.
#[derive(Debug, Clone, Serialize)]
pub struct Assumed {
    pub name: String,
    pub value: f64,
    pub determined_by: &'static str,
}

/// The result of a characterization.
#[derive(Debug, Clone)]
pub struct Characterization {
    pub muscle: Muscle,
    pub preset: String,
    /// The joint fit's report (estimates with standard errors, correlation matrix, problems).
    pub report: FitReport,
    pub stages: Vec<Stage>,
    pub recordings: Vec<RecordingFit>,
    /// Which recordings determined which parameter.
    pub determined_by: BTreeMap<String, Vec<String>>,
    pub assumed: Vec<Assumed>,
    pub warnings: Vec<String>,
    /// Decisions the characterization made and why (the slow activation component's test).
    pub notes: Vec<String>,
}

impl Characterization {
    /// [`FitReport::check`] on the joint fit: the one rule for a poor fit.
    pub fn check(&self, accept_poor_fit: bool) -> Result<()> {
        self.report.check(accept_poor_fit)
    }

    /// The report's tables, as the muscle file's `[characterize]` holds them.
    fn view(&self) -> ReportView<'_> {
        ReportView {
            model: self.muscle.model.kind(),
            preset: &self.preset,
            force: "above_rest",
            recordings: &self.recordings,
            stages: &self.stages,
            determined_by: &self.determined_by,
            assumed: &self.assumed,
            warnings: &self.warnings,
            notes: &self.notes,
        }
    }

    /// The object `characterize --json` prints (and Python's `characterize` returns): the
    /// `[characterize]` tables with the muscle and the joint fit's report.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self.view()).expect("the report serialises");
        let o = v.as_object_mut().expect("a struct is an object");
        o.insert(
            "length_offset_mm".into(),
            self.muscle.length_offset_mm.into(),
        );
        o.insert(
            "activation".into(),
            serde_json::to_value(crate::muscle::ActivationFile::from(&self.muscle.activation))
                .expect("serialises"),
        );
        o.insert("parameters".into(), self.muscle.model.parameters_json());
        o.insert(
            "fit".into(),
            serde_json::to_value(&self.report).expect("serialises"),
        );
        v
    }

    /// The text of the muscle file, characterized from `recordings`.
    pub fn muscle_file_text(&self, recordings: &[std::path::PathBuf]) -> String {
        let header = format!(
            "Written by `myolab characterize` from {}.\nForces are compared above rest (see docs/characterize.md). Load with `myolab predict THIS_FILE RECORDING...`.",
            recordings
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        crate::muscle::muscle_toml(
            &self.muscle,
            &header,
            Some(toml::Value::Table(crate::validate::report_table(
                &self.report,
            ))),
            Some(self.table()),
        )
    }

    /// The `[characterize]` table of the muscle file (TOML writes a non-finite number as
    /// `nan`/`inf`).
    pub fn table(&self) -> toml::Value {
        toml::Value::try_from(self.view()).expect("the report serialises to TOML")
    }
}

/// The tables of a characterization's report.
#[derive(Serialize)]
struct ReportView<'a> {
    model: &'static str,
    preset: &'a str,
    force: &'static str,
    recordings: &'a [RecordingFit],
    stages: &'a [Stage],
    determined_by: &'a BTreeMap<String, Vec<String>>,
    assumed: &'a [Assumed],
    warnings: &'a [String],
    notes: &'a [String],
}

/// Data-driven starting values: F_max from the largest developed force (none without a
/// stimulated recording), the activation constants from the first twitch's (else
/// tetanus's, else recording's) onset, rise and relaxation, and the fastest shortening under
/// stimulation (from which the family starts its speeds, [`Family::start_speed`]).
struct Start {
    f_max_n: Option<f64>,
    tau_act_s: f64,
    tau_deact_s: f64,
    emd_s: f64,
    fastest_shortening_mm_per_s: f64,
}

fn start(recs: &[MuscleRecording]) -> Start {
    let stimulated: Vec<&MuscleRecording> =
        recs.iter().filter(|r| !r.stimuli_s.is_empty()).collect();
    let peak = |r: &MuscleRecording| {
        r.developed_n()
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let tetanus = stimulated
        .iter()
        .filter(|r| r.kind == Kind::Tetanus)
        .map(|r| peak(r))
        .fold(f64::NEG_INFINITY, f64::max);
    let any = stimulated
        .iter()
        .map(|r| peak(r))
        .fold(f64::NEG_INFINITY, f64::max);
    let f_max_n = if tetanus.is_finite() && tetanus > 0.0 {
        Some(1.05 * tetanus)
    } else if any.is_finite() && any > 0.0 {
        Some(2.0 * any)
    } else {
        None
    };
    let probe = stimulated
        .iter()
        .find(|r| r.kind == Kind::Twitch)
        .or_else(|| stimulated.iter().find(|r| r.kind == Kind::Tetanus))
        .or(stimulated.first());
    let (mut tau_act_s, mut tau_deact_s, mut emd_s) = (0.01, 0.03, 0.002);
    if let Some(r) = probe {
        let dev = r.developed_n();
        let t_stim = r.stimuli_s[0];
        let t_last = *r.stimuli_s.last().expect("stimulated");
        let p = peak(r);
        if p > 0.0 {
            let after = |from: f64, pred: &dyn Fn(f64) -> bool| {
                r.time_s
                    .iter()
                    .zip(&dev)
                    .find(|(t, f)| **t >= from && pred(**f))
                    .map(|(t, _)| *t)
            };
            if let Some(on) = after(t_stim, &|f| f > 0.05 * p) {
                emd_s = (0.5 * (on - t_stim)).clamp(1e-4, 0.05);
                if let Some(rise) = after(on, &|f| f > 0.63 * p) {
                    tau_act_s = ((rise - on) / 2.0).clamp(5e-4, 0.5);
                }
            }
            // relaxation: from the peak after the last stimulus to 37 % of it
            let (tp, fp) = r
                .time_s
                .iter()
                .zip(&dev)
                .filter(|(t, _)| **t >= t_last)
                .fold((t_last, f64::NEG_INFINITY), |acc, (t, f)| {
                    if *f > acc.1 {
                        (*t, *f)
                    } else {
                        acc
                    }
                });
            if fp > 0.0 {
                if let Some(t37) = after(tp, &|f| f < 0.37 * fp) {
                    tau_deact_s = (t37 - tp).clamp(1e-3, 1.0);
                }
            }
        }
    }
    let v_short = stimulated
        .iter()
        .filter(|r| !r.kind.is_isometric())
        .map(|r| fastest_shortening_under_stimulation(r))
        .fold(0.0, f64::max);
    Start {
        f_max_n,
        tau_act_s,
        tau_deact_s,
        emd_s,
        fastest_shortening_mm_per_s: v_short,
    }
}

/// Whether sample `i` of `r` lies while it is stimulated: from the first stimulus to 50 ms
/// after the last (false throughout for a recording without stimuli).
fn stimulated_at(r: &MuscleRecording, i: usize) -> bool {
    match (r.stimuli_s.first(), r.stimuli_s.last()) {
        (Some(&t0), Some(&t1)) => r.time_s[i] >= t0 && r.time_s[i] <= t1 + 0.05,
        _ => false,
    }
}

/// The fastest shortening (mm/s, ≥ 0) of the muscle-tendon length while stimulated
/// ([`stimulated_at`]), by central differences over 1 % of the recording (which averages out
/// the length channel's noise).
fn fastest_shortening_under_stimulation(r: &MuscleRecording) -> f64 {
    let n = r.time_s.len();
    let k = (n / 100).max(1);
    let mut short = 0.0_f64;
    for i in (k..n.saturating_sub(k)).filter(|&i| stimulated_at(r, i)) {
        let v = (r.length_mm[i + k] - r.length_mm[i - k]) / (r.time_s[i + k] - r.time_s[i - k]);
        short = short.max(-v);
    }
    short
}

/// How far (mm, both ≥ 0) the muscle-tendon length shortens and lengthens while stimulated
/// ([`stimulated_at`]): the largest fall below, and rise above, an earlier value, on the
/// length averaged over 1 % of the recording and less five times the channel's noise (so that
/// a still length with jitter moves by neither).
fn excursions_under_stimulation(r: &MuscleRecording) -> (f64, f64) {
    let n = r.time_s.len();
    let k = (n / 100).max(1);
    let smooth: Vec<f64> = (0..n)
        .filter(|&i| stimulated_at(r, i))
        .map(|i| {
            let (a, b) = (i.saturating_sub(k / 2), (i + k / 2 + 1).min(n));
            r.length_mm[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect();
    let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut short, mut long) = (0.0_f64, 0.0_f64);
    for &x in &smooth {
        hi = hi.max(x);
        lo = lo.min(x);
        short = short.max(hi - x);
        long = long.max(x - lo);
    }
    let noise = 5.0 * crate::muscle::length_noise_mm(&r.length_mm);
    ((short - noise).max(0.0), (long - noise).max(0.0))
}

/// The window of a quick length step (s).
const QUICK_WINDOW_S: f64 = 0.005;

/// How long the length must hold after a quick step (s), to within [`QUICK_HOLD_FRACTION`]
/// of the step.
const QUICK_HOLD_S: f64 = 0.045;
const QUICK_HOLD_FRACTION: f64 = 0.25;

/// The largest quick step (mm) while stimulated ([`stimulated_at`]): a length change within
/// [`QUICK_WINDOW_S`] with the length held for [`QUICK_HOLD_S`] before and after it (within
/// a quarter of the step), less five times the length channel's noise. The holds are what
/// tell a step from a fast movement: a work loop of ±0.5 mm at 10 Hz moves 0.16 mm in 5 ms,
/// a ramp at 135 mm/s 0.68 mm (and its last 5 ms end in a hold, but do not start from one);
/// a threshold on the speed alone counted the loop of a small muscle, whose l_opt is 10 mm,
/// as a step.
fn quickest_step_under_stimulation(r: &MuscleRecording) -> f64 {
    let n = r.time_s.len();
    let noise = 5.0 * crate::muscle::length_noise_mm(&r.length_mm);
    let mut best = 0.0_f64;
    let mut j = 0;
    for i in (0..n).filter(|&i| stimulated_at(r, i)) {
        j = j.max(i);
        while j + 1 < n && r.time_s[j + 1] - r.time_s[i] <= QUICK_WINDOW_S {
            j += 1;
        }
        let step = (r.length_mm[j] - r.length_mm[i]).abs();
        if step - noise <= best {
            continue;
        }
        let tol = QUICK_HOLD_FRACTION * step + noise;
        let held_after = r.time_s[j..]
            .iter()
            .zip(&r.length_mm[j..])
            .take_while(|(t, _)| **t - r.time_s[j] <= QUICK_HOLD_S)
            .all(|(_, l)| (l - r.length_mm[j]).abs() <= tol);
        let held_before = r.time_s[..=i]
            .iter()
            .zip(&r.length_mm[..=i])
            .rev()
            .take_while(|(t, _)| r.time_s[i] - **t <= QUICK_HOLD_S)
            .all(|(_, l)| (l - r.length_mm[i]).abs() <= tol);
        if held_after && held_before {
            best = step - noise;
        }
    }
    best.max(0.0)
}

/// The values a lab supplies ([`Options::given`]), checked: each name once, each value
/// finite and, for the model's, one its constructor accepts; a name that is not the model's
/// is checked against the activation when it is built ([`Given::activation`]).
struct Given(Vec<(String, f64)>);

impl Given {
    fn check<F: Family>(given: &[(String, f64)], base: &F::Params) -> Result<Self> {
        let refuse = |name: &str, m: String| {
            Error::Config(crate::ConfigError::new(
                "given",
                name,
                format!("given: {m}"),
            ))
        };
        let mut seen: Vec<(String, f64)> = Vec::new();
        for (name, value) in given {
            if seen.iter().any(|g| &g.0 == name) {
                return Err(refuse(name, format!("`{name}` is given twice")));
            }
            if name == LENGTH_OFFSET {
                return Err(refuse(
                    name,
                    "the length offset has its own option (--length-offset-mm, length_offset_mm)"
                        .into(),
                ));
            }
            if !value.is_finite() {
                return Err(refuse(
                    name,
                    format!("`{name}` = {value} is not a finite number"),
                ));
            }
            seen.push((name.clone(), *value));
        }
        let g = Self(seen);
        F::build(g.onto::<F>(*base)).map_err(Self::refused)?;
        Ok(g)
    }

    /// The preset made this muscle's ([`Family::scale_to_given`]), then the given values.
    fn onto<F: Family>(&self, mut preset: F::Params) -> F::Params {
        F::scale_to_given(&mut preset, &self.0);
        self.apply::<F>(&mut preset);
        preset
    }

    /// A constructor's refusal of a given value, said as the option's.
    fn refused(e: myolab_core::ParamError) -> Error {
        Error::Config(crate::ConfigError::new(
            "given",
            e.field,
            format!("given: {e}"),
        ))
    }

    fn has(&self, name: &str) -> bool {
        self.0.iter().any(|g| g.0 == name)
    }

    /// The given values of the model written into `p`.
    fn apply<F: Family>(&self, p: &mut F::Params) {
        for (name, v) in &self.0 {
            if let Some(x) = F::field_mut(p, name) {
                *x = *v;
            }
        }
    }

    /// `a` with the given activation values; a name that is neither the model's nor `a`'s
    /// is refused here.
    fn activation<F: Family>(&self, mut a: StimulusActivation) -> Result<StimulusActivation> {
        for (name, v) in &self.0 {
            if F::names().contains(&name.as_str()) {
                continue;
            }
            // neither the model's nor this activation's (names of the other dynamics, such
            // as tau_s beside first_order, land here too)
            if !a.names().contains(&name.as_str()) {
                return Err(Error::Config(crate::ConfigError::new(
                    "given",
                    name,
                    format!(
                        "given: unknown parameter `{name}` = {v} (the {} model's: {}; this activation's: {})",
                        F::KIND,
                        F::names().join(", "),
                        a.names().join(", ")
                    ),
                )));
            }
            a = a
                .with(name, *v)
                .expect("one of its names")
                .map_err(Self::refused)?;
        }
        Ok(a)
    }
}

/// Distinct isometric lengths (2 % of l_opt apart, over at least 0.3 l_opt) from which the
/// force-length stage fits Otten's shape exponents β and ρ as well as the width.
const FL_SHAPE_LENGTHS: usize = 5;

/// A stage to run: its name, recordings and free parameters.
type StagePlan<'a> = (&'static str, Vec<&'a MuscleRecording>, Vec<(String, Bound)>);

/// How many of `lengths` differ from every other counted one by more than `tol`.
fn distinct_lengths(lengths: &[f64], tol: f64) -> usize {
    let mut v = lengths.to_vec();
    v.sort_by(f64::total_cmp);
    let mut n = 0;
    let mut last = f64::NEG_INFINITY;
    for x in v {
        if x - last > tol {
            n += 1;
            last = x;
        }
    }
    n
}

/// The shortest and longest of the recordings' median lengths.
fn lengths_span(rs: &[&MuscleRecording]) -> Option<(f64, f64)> {
    let v: Vec<f64> = rs.iter().map(|r| median_length(r)).collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

fn median_length(r: &MuscleRecording) -> f64 {
    let mut v = r.length_mm.clone();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The recorded length taken as L0 (fibre at l_opt, tendon at its slack length) when the
/// offset is neither given nor determined: an isometric recording's length; a work loop's
/// centre (its median); and for a passive stretch, a ramp or an isotonic contraction (its set
/// length) the length at rest, before the
/// movement, since those depart from the resting length (their median lies partway along the
/// movement: on a 6 mm stretch that put the model's rest 3 mm below the slack of its parallel
/// element, and the passive fit into a degenerate linear spring).
fn reference_length(r: &MuscleRecording) -> f64 {
    match r.kind {
        Kind::Passive | Kind::Ramp | Kind::QuickRelease | Kind::Isotonic => r.rest_length_mm(),
        Kind::Twitch | Kind::Tetanus | Kind::WorkLoop => median_length(r),
    }
}

/// Characterize the muscle of `recs`.
pub fn characterize(recs: &[MuscleRecording], opts: &Options) -> Result<Characterization> {
    match opts.model {
        ModelKind::TwoElement => characterize_as::<TwoElement>(recs, opts),
        ModelKind::FourElement => characterize_as::<FourElementMassless>(recs, opts),
    }
}

fn characterize_as<F: Family>(
    recs: &[MuscleRecording],
    opts: &Options,
) -> Result<Characterization> {
    if recs.is_empty() {
        return Err(Error::Plan("characterize needs at least one recording"));
    }
    let started = std::time::Instant::now();
    let whole = recs;
    let parts: Vec<MuscleRecording> = recs.iter().map(fitted_part).collect();
    let recs = &parts[..];
    let preset_name = opts
        .preset
        .clone()
        .unwrap_or_else(|| opts.model.default_preset().into());
    let preset = preset::<F>(&preset_name)?;
    let given = Given::check::<F>(&opts.given, &preset)?;
    let mut base = given.onto::<F>(preset);
    let isometric: Vec<&MuscleRecording> = recs.iter().filter(|r| r.kind.is_isometric()).collect();
    // the isometric peaks against length, where they trace a curve: its vertex starts the
    // length offset, and the fibre's length scale is raised where the recordings need it
    // (a start from the peaks' width instead changed the length scale of simulated muscles
    // whose preset is the truth, and so the width the fits recover: it is not used)
    let peak_curve = isometric_peak_curve(&isometric);
    let mut notes = Vec::new();
    let mut scale_from_data = false;
    if let (Some(vertex), true) = (peak_curve, F::SCALES_WITH_LENGTH) {
        // a muscle that develops force at a length has a fibre of positive length there:
        // the fibre's optimum lies no closer to zero than the shortest length under
        // stimulation lies below the isometric peak (the tendon's recoil aside). Only ever
        // raised: a preset too short for a lab's ramps has no state there
        let shortest = recs
            .iter()
            .filter(|r| r.lever.is_none())
            .flat_map(|r| {
                (0..r.time_s.len())
                    .filter(|&i| stimulated_at(r, i))
                    .map(|i| r.length_mm[i])
            })
            .fold(f64::INFINITY, f64::min);
        let needed = (vertex - shortest) / F::length_projection(&base);
        let scale_name = F::LENGTH_SCALE;
        if !given.has(scale_name) && needed.is_finite() && needed > F::length_scale_mm(&base) {
            let was = F::length_scale_mm(&base);
            F::set_length_scale_mm(&mut base, needed);
            scale_from_data = true;
            notes.push(format!(
                "started {scale_name} at {needed:.3} mm instead of the preset's {was:.3} mm: the shortest length under stimulation ({shortest:.3} mm on the recordings' scale) lies that far below the isometric peaks' ({vertex:.3} mm), and the fibre must be longer than zero there"
            ));
        }
    }
    let scale = F::length_scale_mm(&base);
    let s = start(recs);
    let mut params = base;
    if let Some(f) = s.f_max_n {
        *F::field_mut(&mut params, F::F_MAX.0).expect("F_max is a parameter") = f / F::F_MAX.1;
    }
    F::start_speed(&mut params, s.fastest_shortening_mm_per_s);
    given.apply::<F>(&mut params);
    let dynamics = match opts.dynamics {
        Dynamics::FirstOrder => StimulusDynamics::FirstOrder {
            tau_act_s: s.tau_act_s,
            tau_deact_s: s.tau_deact_s,
        },
        Dynamics::LowPass => StimulusDynamics::LowPass {
            tau_s: (s.tau_act_s * s.tau_deact_s).sqrt(),
        },
    };
    let mut activation =
        given.activation::<F>(StimulusActivation::new(dynamics, s.emd_s, s.tau_act_s)?)?;
    let reference = isometric.first().copied().unwrap_or(&recs[0]);
    // the peak of the isometric curve is where the fibre is at its optimum
    // (where it lies within half the lengths' spread of them: farther, the parabola's
    // extrapolation is no start)
    let reference_mm = match peak_curve {
        Some(vertex)
            if F::SCALES_WITH_LENGTH
                && lengths_span(&isometric).is_some_and(|(lo, hi)| {
                    vertex > lo - 0.5 * (hi - lo) && vertex < hi + 0.5 * (hi - lo)
                }) =>
        {
            vertex
        }
        _ => reference_length(reference),
    };
    let mut offset = opts
        .length_offset_mm
        .unwrap_or_else(|| F::reference_mtu_mm(&base) - reference_mm);
    let mut warnings: Vec<String> = Vec::new();
    for r in recs {
        for w in &r.warnings {
            warnings.push(format!("{}: {w}", r.path.display()));
        }
    }
    // several lengths among the isometric recordings determine the offset
    let lengths: Vec<f64> = isometric.iter().map(|r| median_length(r)).collect();
    let spread = lengths.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let offset_free = opts.length_offset_mm.is_none() && spread > 0.05 * scale;
    // three or more lengths, over at least a fifth of l_opt, determine the force-length
    // width as well (two fix only a position on the curve)
    let distinct = distinct_lengths(&lengths, 0.02 * scale);
    // or, on the recordings' own scale, where their peaks change by a fifth or more across
    // the lengths: rat 1's four lengths span 0.16 of the preset's l_opt, and their peaks
    // double across them
    let fl_free =
        distinct >= 3 && (spread >= 0.2 * scale || peak_variation(&isometric) >= FL_PEAK_VARIATION);
    // five or more over at least 0.3 l_opt determine the curve's shape too: Otten's
    // exponents β (its skew, how the ascending limb differs from the descending) and ρ (its
    // roundness), which three or four lengths leave to the width
    let fl_shape_free = distinct >= FL_SHAPE_LENGTHS && spread >= 0.3 * scale;

    let act_names: Vec<&str> = activation.names().to_vec();
    let mut stages = Vec::new();
    let mut freed: Vec<(String, Bound)> = Vec::new();
    let mut determined: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let lm = {
        // one fit at a time, each Jacobian column a simulation of every recording: the
        // columns run on all threads
        let mut o = LmOptions::default().on_all_threads();
        if let Some(n) = opts.max_iterations {
            o.max_iterations = n;
        }
        o
    };
    // the integration checked on the recordings at the start, against a finer step: where it
    // is off by more than they tolerate, the finer step is used (and kept in the muscle file)
    let mut integrator = opts.integrator;
    let all_recs: Vec<&MuscleRecording> = recs.iter().collect();
    if let Ok(model) = F::build(params) {
        let model: crate::muscle::Model = model.into();
        if let Some((file, diff, tolerated)) =
            integration_error(&model, offset, &activation, &all_recs, integrator)
        {
            let finer = finer(integrator);
            let say = format!(
                "{} is off by {diff:.3e} N RMS against {} on {file} at the start (it tolerates {tolerated:.3e} N: half its force noise at rest, or 2 % of the model's misfit there): the fit integrates with {} instead",
                integrator_words(integrator),
                integrator_words(finer),
                integrator_words(finer)
            );
            if let Some(p) = opts.progress {
                p(&say);
            }
            notes.push(say);
            integrator = finer;
        }
    }
    let run = Run {
        lm,
        integrator,
        progress: opts.progress,
        stage: "",
    };
    let passive: Vec<&MuscleRecording> = recs
        .iter()
        .filter(|r| r.kind == Kind::Passive && r.length_range_mm() > 0.02)
        .collect();
    let dynamic: Vec<&MuscleRecording> = recs
        .iter()
        .filter(|r| {
            matches!(
                r.kind,
                Kind::WorkLoop | Kind::Ramp | Kind::QuickRelease | Kind::Isotonic
            )
        })
        .collect();
    let mut plan: Vec<StagePlan> = Vec::new();
    if !passive.is_empty() {
        plan.push(("passive", passive.clone(), F::passive(&mut params)));
    }
    let mut act_free: Vec<(String, Bound)> = vec![(F::F_MAX.0.into(), Bound::Positive)];
    act_free.extend(act_names.iter().map(|n| (n.to_string(), Bound::Positive)));
    if !isometric.is_empty() {
        let mut f = act_free.clone();
        if offset_free {
            f.push((LENGTH_OFFSET.into(), Bound::Free));
        }
        // the force-length curve first where the lengths determine it: it anchors the
        // length offset and F_max, which an activation stage under the preset's curve bends
        // to its own purposes (on rat 1 it ran its 200 iterations at 0.80 N, against 0.50 N
        // once the width was fitted)
        // (the two-element model's curve; the four-element model's width depends on the
        // activation, Blümel et al.'s eq. 10, so there the activation comes first: its
        // force-length stage from the preset's activation ran `curv_omega` to 3e12)
        let fl_stage = fl_free.then(|| {
            let mut fl = F::force_length(fl_shape_free);
            fl.insert(1.min(fl.len()), (F::F_MAX.0.into(), Bound::Positive));
            if offset_free {
                fl.push((LENGTH_OFFSET.into(), Bound::Free));
            }
            ("force_length", isometric.clone(), fl)
        });
        let activation_stage = ("activation", isometric.clone(), f);
        match fl_stage {
            Some(fl) if F::SCALES_WITH_LENGTH => {
                plan.push(fl);
                plan.push(activation_stage);
            }
            Some(fl) => {
                plan.push(activation_stage);
                plan.push(fl);
            }
            None => plan.push(activation_stage),
        }
    }
    // quick length steps under stimulation (recordings recognised as quick releases, and
    // releases or stretches of more than 1 % of l_opt within 5 ms, then held) load the series spring more than the fibre can follow: their
    // force steps determine its compliance
    let quick_mm = 0.01 * scale;
    let quick: Vec<&MuscleRecording> = dynamic
        .iter()
        .copied()
        .filter(|r| r.kind == Kind::QuickRelease || quickest_step_under_stimulation(r) > quick_mm)
        .collect();
    if !quick.is_empty() {
        let mut rs = quick.clone();
        rs.extend(isometric.iter().copied());
        plan.push((
            "series_elasticity",
            rs,
            vec![(F::SERIES.0.into(), F::SERIES.1)],
        ));
    }
    if !dynamic.is_empty() {
        // shortening under stimulation determines the Hill hyperbola (v_max, curvature);
        // recordings that only lengthen under stimulation (active stretches) see the
        // lengthening branch only: its asymptote and its slope at rest (one speed fixes one
        // combination of the two, which the fit reports as a correlation)
        let threshold = 0.01 * scale;
        let moves: Vec<(f64, f64)> = dynamic
            .iter()
            .map(|r| excursions_under_stimulation(r))
            .collect();
        let shortens = moves.iter().any(|s| s.0 > threshold);
        let lengthens = moves.iter().any(|s| s.1 > threshold);
        let mut f: Vec<(String, Bound)> = if shortens || !lengthens {
            F::shortening()
        } else {
            F::lengthening()
        };
        if isometric.is_empty() {
            f.extend(act_free.clone());
        }
        // shortening under stimulation also loads and unloads the series spring while the
        // fibre moves: with isometric recordings beside them the loops determine the
        // spring's compliance (tested: a twitch, a tetanus and a loop recover it within
        // 1 SE). A loop alone determines it too, but its fit then took 25 iterations instead
        // of 9 for the same cost (RMSE equal to 1e-6) and predicted held-out loops no better
        // (0.0219 against 0.0214 N), so there it stays assumed. A quick step, where present,
        // has its own stage for it
        if shortens && quick.is_empty() && !isometric.is_empty() {
            f.push((F::SERIES.0.into(), F::SERIES.1));
        }
        plan.push(("force_velocity", dynamic.clone(), f));
    }
    if plan.is_empty() {
        return Err(Error::Plan(
            "none of the recordings determines anything: characterize needs a stimulated recording (twitch, tetanus, work loop, ramp) or a passive stretch",
        ));
    }
    // what the lab gave is not fitted: a stage left with nothing to free is not run
    for (_, _, free) in plan.iter_mut() {
        free.retain(|(n, _)| !given.has(n));
    }
    plan.retain(|p| !p.2.is_empty());
    if plan.is_empty() {
        return Err(Error::Plan(
            "every parameter these recordings determine is given: there is nothing to fit",
        ));
    }

    // the data-driven start, kept for a second joint fit (below)
    let start_point = (params, offset, activation);
    let mut last: Option<(TraceFitted<F>, TraceFit<F>)> = None;
    // the recordings and free parameters of the last stage run (the answer's)
    let mut last_stage: (Vec<&MuscleRecording>, Vec<(String, Bound)>) = (Vec::new(), Vec::new());
    let n_stages = plan.len();
    let all: Vec<&MuscleRecording> = plan.iter().flat_map(|p| p.1.iter().copied()).collect();
    for (name, rs, free) in plan {
        for (p, _) in &free {
            let e = determined.entry(p.clone()).or_default();
            for r in &rs {
                e.push(r.path.display().to_string());
            }
        }
        freed.extend(free.iter().cloned());
        let clock = tell(opts, name, rs.len(), free.len());
        let (fitted, problem) = if free.iter().any(|f| f.0 == "pulse_width_s") {
            // the twitch's and tetanus's fusion trade the active-state width against τ_act and
            // F_max: the cost has more than one valley, so start from three widths
            let mut best: Option<(TraceFitted<F>, TraceFit<F>)> = None;
            for k in [0.5, 1.0, 2.0] {
                let w = k * activation.pulse_width_s();
                let a = activation
                    .with("pulse_width_s", w)
                    .expect("every kind has a width")?;
                let got = fit_stage::<F>(&params, offset, &a, &rs, &free, &run.at(name))?;
                if best.as_ref().is_none_or(|b| got.0.fit.rmse < b.0.fit.rmse) {
                    best = Some(got);
                }
            }
            best.expect("three starts ran")
        } else {
            fit_stage::<F>(&params, offset, &activation, &rs, &free, &run.at(name))?
        };
        params = *fitted.model.params();
        offset = fitted.length_offset_mm;
        activation = fitted.stimulus_activation;
        stages.push(stage_report(name, &rs, &free, &fitted));
        done(opts, stages.last().expect("pushed"), clock);
        last = Some((fitted, problem));
        last_stage = (rs, free);
    }
    if n_stages > 1 {
        let mut free: Vec<(String, Bound)> = Vec::new();
        for f in freed {
            if !free.iter().any(|g| g.0 == f.0) {
                free.push(f);
            }
        }
        let mut rs: Vec<&MuscleRecording> = Vec::new();
        for r in all {
            if !rs.iter().any(|q| std::ptr::eq(*q, r)) {
                rs.push(r);
            }
        }
        // the stages can lead into a valley the joint fit does not leave (an isometric
        // stage fits F_max and activation under the preset's force-velocity curve): the
        // joint fit runs from the stages' end and from the data-driven start, and keeps the
        // lower cost
        let clock = tell(opts, "joint", rs.len(), free.len());
        let staged = fit_stage::<F>(
            &params,
            offset,
            &activation,
            &rs,
            &free,
            &run.at("joint (from the stages)"),
        )?;
        let (p0, o0, a0) = start_point;
        let fresh = fit_stage::<F>(
            &p0,
            o0,
            &a0,
            &rs,
            &free,
            &run.at("joint (from the data's start)"),
        );
        let (fitted, problem) = match fresh {
            Ok(fresh) if fresh.0.fit.rmse < staged.0.fit.rmse => fresh,
            Ok(_) => staged,
            // the data's start can put a recording where the model has no state (rat 1's
            // shortest ramp below its tendon's slack at the start's offset): the stages'
            // end is the answer then
            Err(e) => {
                notes.push(format!(
                    "the joint fit from the data's start did not run ({e}): the joint fit from the stages' end is the answer"
                ));
                staged
            }
        };
        params = *fitted.model.params();
        offset = fitted.length_offset_mm;
        activation = fitted.stimulus_activation;
        stages.push(stage_report("joint", &rs, &free, &fitted));
        done(opts, stages.last().expect("pushed"), clock);
        last = Some((fitted, problem));
        last_stage = (rs, free);
    }
    if !opts.slow_activation {
        notes.push("slow activation component not tested (switched off)".into());
    } else if recs.iter().any(|r| r.kind == Kind::Tetanus) {
        let (rs, free) = &last_stage;
        let current = last.as_ref().expect("at least one stage ran");
        tell(
            opts,
            "slow_activation",
            rs.len(),
            free.len() + SLOW_FREE.len(),
        );
        let (kept, note) = try_slow_component::<F>(
            (&params, offset, &activation),
            rs,
            free,
            &run.at("slow_activation"),
            current,
        )?;
        notes.push(note);
        if let Some(tried) = kept {
            params = *tried.0.model.params();
            offset = tried.0.length_offset_mm;
            activation = tried.0.stimulus_activation;
            let mut f = free.clone();
            f.extend(SLOW_FREE.iter().map(|(n, b)| (n.to_string(), *b)));
            for (p, _) in SLOW_FREE {
                let e = determined.entry(p.to_string()).or_default();
                e.extend(rs.iter().map(|r| r.path.display().to_string()));
            }
            stages.push(stage_report("slow_activation", rs, &f, &tried.0));
            last = Some(tried);
        }
    } else {
        notes.push(
            "slow activation component not tested: no tetanus among the recordings (its relaxation is what determines it)"
                .into(),
        );
    }
    let (fitted, problem) = last.expect("at least one stage ran");
    for d in determined.values_mut() {
        d.sort();
        d.dedup();
    }
    let muscle = Muscle {
        model: F::build(params)?.into(),
        length_offset_mm: offset,
        activation,
        integrator,
    };
    let integration_problem = integration_error(
        &muscle.model,
        offset,
        &muscle.activation,
        &all_recs,
        integrator,
    )
    .map(|(file, diff, tolerated)| crate::validate::FitProblem {
        parameter: None,
        problem: format!(
            "at the fitted values {} is off by {diff:.3e} N RMS against {} on {file} (it tolerates {tolerated:.3e} N: half its force noise at rest, or 2 % of the model's misfit there): the fit's forces are the integration's, not the model's; try a smaller step",
            integrator_words(integrator),
            integrator_words(finer(integrator))
        ),
        determined_by: None,
    });
    let report = FitReport::of_trace(&problem, &fitted, started.elapsed().as_secs_f64());
    let mut recordings: Vec<RecordingFit> = Vec::new();
    for r in whole {
        let p = crate::muscle::predict(&muscle, r)?;
        recordings.push(RecordingFit {
            file: p.file,
            kind: r.kind,
            samples: p.samples,
            stimuli: p.stimuli,
            compared: p.compared,
            rmse_n: p.rmse_force_n,
            rmse_mm: r.lever.map(|_| p.rmse),
            percent_rms: p.percent_rms,
        });
    }
    let mut report = report;
    let moved: Vec<(&str, f64, f64)> = problem
        .free
        .iter()
        .zip(&fitted.fit.params)
        .map(|(p, v)| (p.name.as_str(), p.initial, *v))
        .collect();
    let (honesty, misfits) = honesty_problems(whole, &recordings, &moved);
    report.problems.extend(honesty);
    warnings.extend(misfits);
    report.problems.extend(integration_problem);
    let mut assumed = Vec::new();
    for &name in F::REPORTED {
        if !report.estimates.iter().any(|e| e.name == name) && !given.has(name) {
            assumed.push(Assumed {
                name: name.into(),
                value: F::get(&params, name).expect("one of the model's names"),
                determined_by: if scale_from_data && name == F::LENGTH_SCALE {
                    "the preset's, raised so that the fibre stays longer than zero at the shortest length under stimulation (a start, not fitted)"
                } else {
                    determined_by(name)
                },
            });
        }
    }
    for (name, value) in &given.0 {
        assumed.push(Assumed {
            name: name.clone(),
            value: *value,
            determined_by: "given (--given)",
        });
    }
    if !report.estimates.iter().any(|e| e.name == LENGTH_OFFSET) {
        assumed.push(Assumed {
            name: LENGTH_OFFSET.into(),
            value: offset,
            determined_by: if opts.length_offset_mm.is_some() {
                "given (--length-offset-mm)"
            } else {
                "assumed: the first isometric recording's length (else the first recording's: a work loop's centre, a stretch's resting length) puts the fibre at l_opt with the tendon slack; isometric recordings at several lengths determine it"
            },
        });
    }
    for r in recs
        .iter()
        .filter(|r| r.kind == Kind::Passive && r.length_range_mm() <= 0.02)
    {
        warnings.push(format!(
            "{}: passive and at constant length: it determines nothing and was not fitted",
            r.path.display()
        ));
    }
    Ok(Characterization {
        muscle,
        preset: preset_name,
        report,
        stages,
        recordings,
        determined_by: determined,
        assumed,
        warnings,
        notes,
    })
}

/// The percent RMS above which a fit's own recording counts as not reproduced (100 % is
/// predicting no force at all), when its RMSE is also [`NOISE_MULTIPLE`] times its noise.
const POOR_PERCENT_RMS: f64 = 30.0;
/// How many times its force noise at rest a recording's RMSE may be before it counts as
/// reproduced far worse than its noise allows.
const NOISE_MULTIPLE: f64 = 5.0;

/// What the fit's own statistics do not say (issue 31): recordings of the fit reproduced far
/// worse than their noise allows (RMSE above [`NOISE_MULTIPLE`] times the force noise at
/// rest and percent RMS above [`POOR_PERCENT_RMS`]), pooled over the recordings compared on
/// force; where the pool is, each such recording is a problem (a single work loop at 74.6 %:
/// the fit did not find the muscle), and where the pool is not, each is a warning (rat 1's
/// two-element fit reproduces its 34 recordings together at about 10 % and its two weakest,
/// a 4-pulse train at the shortest length and the shortest release, at 50-170 %: the model's
/// misfit of a recording, which refusing the muscle for would refuse every real one); and,
/// with a problem of the pool, a joint fit that ended where it started (all its free parameters but one within 0.1 % of their starts: a fit that could
/// not move, whose standard errors are then those of a point it never left).
fn honesty_problems(
    recs: &[MuscleRecording],
    fits: &[RecordingFit],
    moved: &[(&str, f64, f64)],
) -> (Vec<crate::validate::FitProblem>, Vec<String>) {
    let mut poor: Vec<String> = Vec::new();
    // pooled over the recordings compared on force: squared error, squared signal, noise
    let (mut sse, mut signal, mut noise2, mut samples) = (0.0, 0.0, 0.0, 0.0);
    for (r, f) in recs.iter().zip(fits) {
        if f.compared != "force_n" {
            continue;
        }
        let rest = &r.force_n[..r.rest_samples.clamp(2, r.force_n.len())];
        let noise = crate::muscle::sample_noise(rest).max(1e-9);
        let n = f.samples as f64;
        sse += n * f.rmse_n * f.rmse_n;
        if f.percent_rms > 0.0 {
            signal += n * (100.0 * f.rmse_n / f.percent_rms).powi(2);
        }
        noise2 += n * noise * noise;
        samples += n;
        if f.rmse_n > NOISE_MULTIPLE * noise && f.percent_rms > POOR_PERCENT_RMS {
            poor.push(format!(
                "{} ({}) is reproduced at {:.1} % RMS (100 % is predicting no force), {:.0} times its force noise at rest",
                f.file,
                f.kind.as_str(),
                f.percent_rms,
                f.rmse_n / noise
            ));
        }
    }
    let pooled_percent = if signal > 0.0 {
        100.0 * (sse / signal).sqrt()
    } else {
        0.0
    };
    let pooled_poor = samples > 0.0
        && pooled_percent > POOR_PERCENT_RMS
        && (sse / samples).sqrt() > NOISE_MULTIPLE * (noise2 / samples).sqrt();
    let mut out = Vec::new();
    let mut warnings = Vec::new();
    for p in &poor {
        if pooled_poor {
            out.push(crate::validate::FitProblem {
                parameter: None,
                problem: format!("{p}: the fit did not find this muscle"),
                determined_by: None,
            });
        } else {
            warnings.push(format!(
                "{p}, while the fit reproduces its recordings together at {pooled_percent:.1} % RMS: the model's misfit of this recording, not a fit that failed (not refused)"
            ));
        }
    }
    let poor = if pooled_poor { poor.len() } else { 0 };
    let n = moved.len();
    let stuck: Vec<&str> = moved
        .iter()
        .filter(|(_, start, end)| ((end - start) / start.abs().max(1e-300)).abs() < 1e-3)
        .map(|(name, ..)| *name)
        .collect();
    if poor > 0 && n >= 2 && stuck.len() + 1 >= n {
        out.push(crate::validate::FitProblem {
            parameter: None,
            problem: format!(
                "the joint fit ended where it started: {} of its {n} parameters moved less than 0.1 % ({}), so its standard errors describe a point it never left; try --integrator sdirk2 (an integration that rings at the recording's rate cannot be fitted), other starting values (--given) or other recordings",
                stuck.len(),
                stuck.join(", ")
            ),
            determined_by: None,
        });
    }
    (out, warnings)
}

#[cfg(test)]
mod honesty_tests {
    use super::*;

    fn recording(force: Vec<f64>) -> MuscleRecording {
        let n = force.len();
        MuscleRecording {
            path: "loop.csv".into(),
            time_s: (0..n).map(|k| k as f64 * 1e-3).collect(),
            length_mm: vec![0.0; n],
            force_n: force,
            stimuli_s: vec![0.05],
            stimulus_ends_s: vec![],
            baseline_n: 0.0,
            rest_samples: 50,
            kind: Kind::WorkLoop,
            lever: None,
            warnings: vec![],
        }
    }

    fn fit(rmse_n: f64, percent_rms: f64) -> RecordingFit {
        RecordingFit {
            file: "loop.csv".into(),
            kind: Kind::WorkLoop,
            samples: 200,
            stimuli: 1,
            compared: "force_n",
            rmse_n,
            rmse_mm: None,
            percent_rms,
        }
    }

    #[test]
    fn a_stuck_fit_that_does_not_reproduce_its_own_recording_is_named_twice() {
        // force noise at rest about 0.01 N (alternating ±0.007)
        let force: Vec<f64> = (0..200)
            .map(|k| if k % 2 == 0 { 0.007 } else { -0.007 })
            .collect();
        let r = [recording(force)];
        let stuck = [
            ("f_max_n", 20.0, 23.0),
            ("v_max_lopt_per_s", 5.0, 5.000_01),
            ("tau_act_s", 0.01, 0.01),
        ];
        let (p, w) = honesty_problems(&r, &[fit(0.5, 74.6)], &stuck);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(w.is_empty());
        assert!(p[0].problem.contains("74.6 % RMS"), "{}", p[0].problem);
        assert!(
            p[1].problem.contains("ended where it started: 2 of its 3"),
            "{}",
            p[1].problem
        );
        // moved, but still not reproducing its recording: named once
        let moving = [
            ("f_max_n", 20.0, 23.0),
            ("v_max_lopt_per_s", 5.0, 6.0),
            ("tau_act_s", 0.01, 0.02),
        ];
        assert_eq!(honesty_problems(&r, &[fit(0.5, 74.6)], &moving).0.len(), 1);
        // at the noise, or a model misfit of a real muscle (18 %): no problem of this kind
        assert!(honesty_problems(&r, &[fit(0.012, 74.6)], &stuck)
            .0
            .is_empty());
        assert!(honesty_problems(&r, &[fit(0.5, 18.0)], &stuck).0.is_empty());
        // one recording poor among well reproduced ones: a warning, not a
        // problem (pooled 24 %); and the stuck test needs a problem of the pool
        let two = [r[0].clone(), r[0].clone()];
        let (p, w) = honesty_problems(&two, &[fit(0.5, 74.6), fit(0.1, 5.0)], &stuck);
        assert!(p.is_empty(), "{p:?}");
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("74.6 % RMS") && w[0].contains("not refused"),
            "{}",
            w[0]
        );
    }
}

/// The slow activation component's parameters when the characterization tests it, with
/// their bounds.
const SLOW_FREE: [(&str, Bound); 2] = [
    ("slow_fraction", Bound::Interval(0.0, 0.9)),
    ("tau_slow_s", Bound::Positive),
];

/// The starts of the slow component's refit: the active-state width (× the last stage's)
/// and the slow part (fraction, time constant in s). On the simulated test muscle (a
/// quarter relaxing with 0.15 s), of the four combinations of widths ×1, ×2 and slow parts
/// (0.1, 0.3 s), (0.2, 0.1 s) three reached the noise and (×1, 0.1, 0.3 s) stopped at five
/// times it; these are two of the three.
const SLOW_STARTS: [(f64, (f64, f64)); 2] = [(1.0, (0.2, 0.1)), (2.0, (0.1, 0.3))];

/// The slow second activation component (Blümel et al.'s diagnosis of their model's misfit,
/// `StimulusActivation::with_slow`): where a tetanus shows the relaxation it changes, the
/// last stage is refitted with it added, and it is kept only when the data clearly ask for
/// it: the Bayesian information criterion `n·ln(RSS/n) + k·ln(n)` (Schwarz 1978, Ann Stat
/// 6:461, for Gaussian residuals; `n` residuals, `k` free parameters) lower by more than 10
/// (Kass & Raftery 1995's "very strong" evidence) and
/// no fit problem. The cost has several valleys (the one-component fit has bent F_max, the
/// active-state width and the time constants to mimic the slow tail, and from there the
/// second component can settle as a fast one), so the refit runs from the last stage's end
/// with each of [`SLOW_STARTS`] and keeps the lowest cost. The kept fit (or `None`) and a note saying what was found.
#[allow(clippy::type_complexity)]
fn try_slow_component<F: Family>(
    (params, offset, activation): (&F::Params, f64, &StimulusActivation),
    rs: &[&MuscleRecording],
    free: &[(String, Bound)],
    run: &Run,
    current: &(TraceFitted<F>, TraceFit<F>),
) -> Result<(Option<(TraceFitted<F>, TraceFit<F>)>, String)> {
    let mut f = free.to_vec();
    f.extend(SLOW_FREE.iter().map(|(n, b)| (n.to_string(), *b)));
    let mut best: Option<(TraceFitted<F>, TraceFit<F>)> = None;
    for (k, (fraction, tau_s)) in SLOW_STARTS {
        let a = activation
            .with("pulse_width_s", k * activation.pulse_width_s())
            .expect("every kind has a width")?
            .with_slow(fraction, tau_s)?;
        let got = fit_stage::<F>(params, offset, &a, rs, &f, run)?;
        if best.as_ref().is_none_or(|b| got.0.fit.rmse < b.0.fit.rmse) {
            best = Some(got);
        }
    }
    let tried = best.expect("at least one start");
    let n = current.1.n_residuals() as f64;
    let bic = |fit: &myolab_fit::Fit, k: usize| n * (fit.rmse * fit.rmse).ln() + k as f64 * n.ln();
    let delta = bic(&tried.0.fit, f.len()) - bic(&current.0.fit, free.len());
    let problems = crate::validate::fit_problems(&tried.1.free, &tried.0.fit);
    let keep = delta < -10.0 && problems.is_empty();
    let note = format!(
        "slow activation component tested on the last stage's {} recording(s): ΔBIC = {delta:.1} (kept when below −10 with no fit problem){}; {}",
        rs.len(),
        if problems.is_empty() {
            String::new()
        } else {
            format!(", fit problems: {}", problems.len())
        },
        if keep { "kept" } else { "not kept" }
    );
    Ok((keep.then_some(tried), note))
}

/// Say that a stage starts; returns its clock for [`done`].
fn tell(opts: &Options, stage: &str, recordings: usize, parameters: usize) -> std::time::Instant {
    if let Some(p) = opts.progress {
        p(&format!(
            "stage {stage}: {recordings} recording(s), {parameters} free parameter(s)…"
        ));
    }
    std::time::Instant::now()
}

/// Say how a stage ended: its RMSE, iterations, whether it converged, and its time.
fn done(opts: &Options, stage: &Stage, clock: std::time::Instant) {
    if let Some(p) = opts.progress {
        p(&format!(
            "stage {}: RMSE {:.4} N after {} iteration(s), {}, {:.1} s",
            stage.name,
            stage.rmse_n,
            stage.iterations,
            if stage.converged {
                "converged"
            } else {
                "not converged"
            },
            clock.elapsed().as_secs_f64()
        ));
    }
}

/// `v` moved just inside an interval bound: a stage that ended on a bound hands its value to
/// the next, whose start must lie strictly inside (the logistic transform is infinite on it).
fn inside(v: f64, b: Bound) -> f64 {
    match b {
        Bound::Interval(lo, hi) => {
            let margin = 1e-6 * (hi - lo);
            v.clamp(lo + margin, hi - margin)
        }
        // a positive value that underflowed to 0 (exp of a very negative internal value)
        Bound::Positive if !(v > 0.0) => 1e-300,
        _ => v,
    }
}

/// How the stages' fits run: the fitter's options, the integrator, and whom to tell.
#[derive(Clone, Copy)]
struct Run<'a> {
    lm: LmOptions,
    integrator: TraceIntegrator,
    progress: Option<fn(&str)>,
    stage: &'a str,
}

impl<'a> Run<'a> {
    fn at(&self, stage: &'a str) -> Self {
        Self { stage, ..*self }
    }

    /// The observer of one fit: a line per iteration, at most one every
    /// [`PROGRESS_EVERY_S`] after the first, with the RMSE and the time left at most (the
    /// iterations left to the limit at the mean time per iteration so far: most fits stop
    /// long before it, so this is a bound, said as one).
    fn observer(&self) -> impl FnMut(myolab_fit::Iteration) + '_ {
        let clock = std::time::Instant::now();
        let mut said = f64::NEG_INFINITY;
        move |it: myolab_fit::Iteration| {
            let Some(p) = self.progress else { return };
            let t = clock.elapsed().as_secs_f64();
            if it.iteration > 1 && t - said < PROGRESS_EVERY_S {
                return;
            }
            said = t;
            let per = t / it.iteration as f64;
            p(&format!(
                "  {}: iteration {}, RMSE {:.4} N, {:.1} s ({:.2} s per iteration; at most {:.0} s left at the limit of {})",
                self.stage,
                it.iteration,
                it.rmse,
                t,
                per,
                per * (it.max_iterations - it.iteration) as f64,
                it.max_iterations
            ));
        }
    }
}

/// The least interval (s) between two progress lines of one fit.
const PROGRESS_EVERY_S: f64 = 5.0;

fn fit_stage<F: Family>(
    params: &F::Params,
    offset: f64,
    activation: &StimulusActivation,
    recs: &[&MuscleRecording],
    free: &[(String, Bound)],
    run: &Run,
) -> Result<(TraceFitted<F>, TraceFit<F>)> {
    let integrator = run.integrator;
    let value = |name: &str| {
        if name == LENGTH_OFFSET {
            offset
        } else {
            activation
                .get(name)
                .or_else(|| F::get(params, name))
                .expect("a known name")
        }
    };
    let problem = TraceFit::<F> {
        base: *params,
        length_offset_mm: offset,
        stimulus_activation: *activation,
        free: free
            .iter()
            .map(|(n, b)| FreeParameter {
                name: n.clone(),
                bound: *b,
                initial: inside(value(n), *b),
            })
            .collect(),
        trace: recs.iter().map(|r| r.window(integrator)).collect(),
    };
    let fitted = problem.run_observed(run.lm, &mut run.observer())?;
    Ok((fitted, problem))
}

fn stage_report<M>(
    name: &'static str,
    rs: &[&MuscleRecording],
    free: &[(String, Bound)],
    f: &TraceFitted<M>,
) -> Stage {
    Stage {
        name,
        recordings: rs.iter().map(|r| r.path.display().to_string()).collect(),
        parameters: free.iter().map(|p| p.0.clone()).collect(),
        rmse_n: f.fit.rmse,
        iterations: f.fit.iterations,
        converged: f.fit.converged,
    }
}
