//! Fitting the two-element Hill model ([`TwoElement`]) to recordings.
//!
//! The data are windows of recordings, each compared with the model in one of two ways:
//!
//! - **steady** ([`SteadyWindow`]): every sample is compared with the model's steady state
//!   at the sample's muscle length and velocity ([`TwoElement::steady_state`]) at a constant
//!   activation. This is the classical reading of the standard experiments: the plateau of an
//!   isometric tetanus at several lengths (force-length), a slow passive stretch (passive
//!   force-length), the steady phase of ramp or isotonic contractions (force-velocity). It
//!   needs no integration and costs a few microseconds per sample.
//! - **trace** ([`TraceWindow`]): the model is integrated (RK4) through the window under the
//!   recorded length from its equilibrium at the window's start, and every sample is
//!   compared. This is for dynamic experiments such as quick releases or stretches, which
//!   measure series elasticity. A trace window recorded under an isotonic (servo) lever
//!   ([`TraceBoundary::Isotonic`]) is integrated against the lever instead, and its length
//!   is compared.
//!
//! Parameters are addressed by their names in [`TwoElementParams::NAMES`], plus
//! `length_offset_mm`: the muscle-tendon length at the recording's zero of length (lever
//! recordings give length changes about a reference, and where the reference sits on the
//! force-length curve is itself a quantity to fit). The residual of a sample is
//! `weight · (F_model − F_measured)` in newtons, or, in an isotonic window,
//! `weight · (L_model − L_measured)` in millimetres (the weight converts between them).

use crate::{levenberg_marquardt, Bound, Fit, FitError, Options, Residuals};
use myolab_core::activation::{ActivationSignal, StimulusActivation};
use myolab_core::boundary::{Boundary, ServoLever};
use myolab_core::integrate::{Rk4, Sdirk2};
use myolab_core::model::history::{HillEnhanced, HillTitin, History};
use myolab_core::model::{MuscleModel, TwoElement, TwoElementParams};
use myolab_core::signal::LengthProgram;
use myolab_core::simulate::{simulate, Protocol};

/// The name of the length-offset parameter.
pub const LENGTH_OFFSET: &str = "length_offset_mm";

/// Samples compared with the model's steady state at a constant activation.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyWindow {
    pub name: String,
    pub activation: f64,
    /// Recorded length (mm, before the offset), velocity (mm/s) and force (N) per sample.
    pub lengths_mm: Vec<f64>,
    pub velocities_mm_per_s: Vec<f64>,
    pub forces_n: Vec<f64>,
    pub weight: f64,
}

/// What drives a trace window's activation.
#[derive(Debug, Clone, PartialEq)]
pub enum TraceActivation {
    /// A constant activation throughout the window.
    Constant(f64),
    /// The recording's stimuli (s, on the recording's clock, none before the window's start)
    /// through the problem's [`HillFit::stimulus_activation`].
    Stimuli(Vec<f64>),
}

/// How a trace window is integrated: at a fixed step, so that the force is a smooth function
/// of the parameters (the fits' forward-difference Jacobians need that; an adaptive step
/// sequence would change with them).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum TraceIntegrator {
    /// RK4 at `step_s` (s). The stiff series spring of the cat-soleus model bounds it near
    /// 0.1 ms (RK4's stability limit, `h·|λ| ≤ 2.785`, with `|λ|` up to 2e4/s).
    Rk4 { step_s: f64 },
    /// SDIRK2 (L-stable, implicit, Newton to 1e-12) at `step_s` (s): stable at any step,
    /// accurate where the recording moves slowly (`tests/trace_integrators.rs`: at 1 ms,
    /// on 15 s passive and active 3 mm/s stretches, the Herzog & Leonard protocol, within
    /// 0.01 N of RK4 at 0.1 ms and about six times faster). Not for fast movements (0.15 N
    /// off on the ±8 mm, 5 Hz perturbation, `myolab_core::simulate` tests). RODAS3 at the
    /// same step is faster still but not offered: on the passive stretch, at zero activation
    /// where only the capacity floor holds the fibre, its step-start linearisation jumps
    /// between branches under parameter changes of 1e-7 (forces off by hundreds of newtons),
    /// which ruins the fits' finite-difference Jacobians.
    Sdirk2 { step_s: f64 },
}

impl TraceIntegrator {
    pub fn step_s(self) -> f64 {
        match self {
            TraceIntegrator::Rk4 { step_s } | TraceIntegrator::Sdirk2 { step_s } => step_s,
        }
    }
}

/// What holds the muscle during a trace window, and so what the window compares.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TraceBoundary {
    /// The lever in length control: the model follows the recorded length, and its force
    /// (N) is compared with the recorded force.
    #[default]
    Length,
    /// The isotonic servo lever of Blümel et al. (2012, section 2.4;
    /// [`myolab_core::boundary::ServoLever`]): it holds the muscle at `set_length_mm` (mm, on
    /// the recording's scale, before the offset) until the muscle's force exceeds
    /// `threshold_n` (N), then yields at that force. The model's length (mm, on the same
    /// scale) is compared with the recorded length. With `threshold_above_rest`, the
    /// threshold is a force above the model's own at rest at the set length (its relaxed
    /// equilibrium under the window's first activation), as `myolab characterize` reads it
    /// from a recording's force above rest; otherwise an absolute force.
    Isotonic {
        set_length_mm: f64,
        threshold_n: f64,
        threshold_above_rest: bool,
    },
}

/// Samples compared with a simulation through the window.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceWindow {
    pub name: String,
    pub activation: TraceActivation,
    /// Sample times (s), recorded length (mm, before the offset) and force (N).
    pub times_s: Vec<f64>,
    pub lengths_mm: Vec<f64>,
    pub forces_n: Vec<f64>,
    pub weight: f64,
    pub integrator: TraceIntegrator,
    /// Compare force above rest: with `rest_samples = n > 0`, the model's force minus its
    /// mean over the window's first `n` samples, against `forces_n`, which the caller gives
    /// as force minus the recording's mean over the same samples. For muscles whose passive
    /// force the model does not carry (a lever's preload); 0 compares absolute forces.
    /// The recording's mean is an estimate: its error (noise / √n) is carried into the
    /// standard errors ([`Residuals::estimated_offsets`]). Under an isotonic lever nothing
    /// is subtracted: `n` says how many first samples the set length is the mean of, whose
    /// error moves every length residual alike and is carried the same way.
    pub rest_samples: usize,
    /// Length control (the force compared) or an isotonic lever (the length compared).
    pub boundary: TraceBoundary,
}

impl TraceWindow {
    /// The recorded signal the window compares the model with: the force (N) under length
    /// control, the length (mm, before the offset) under an isotonic lever.
    pub fn observed(&self) -> &[f64] {
        match self.boundary {
            TraceBoundary::Length => &self.forces_n,
            TraceBoundary::Isotonic { .. } => &self.lengths_mm,
        }
    }
}

/// A parameter to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeParameter {
    pub name: String,
    pub bound: Bound,
    pub initial: f64,
}

/// The fitting problem.
#[derive(Debug, Clone)]
pub struct HillFit {
    pub base: TwoElementParams,
    pub length_offset_mm: f64,
    /// The activation of windows driven by [`TraceActivation::Stimuli`]; its parameters
    /// ([`StimulusActivation::names`]) can be free.
    pub stimulus_activation: Option<StimulusActivation>,
    /// The history element ([`History`]: titin, or the phenomenological terms) that trace
    /// windows simulate with the Hill model, when the model has one; its parameters
    /// ([`History::names`]) can be free. Steady windows need none: at a steady length with a
    /// constant activation nothing has been stretched or shortened.
    pub history: Option<History>,
    pub free: Vec<FreeParameter>,
    pub steady: Vec<SteadyWindow>,
    pub trace: Vec<TraceWindow>,
}

/// A finished fit, with the parameters in the model.
#[derive(Debug, Clone)]
pub struct HillFitted {
    pub params: TwoElementParams,
    pub length_offset_mm: f64,
    pub stimulus_activation: Option<StimulusActivation>,
    pub history: Option<History>,
    pub fit: Fit,
    /// RMS residual (N) per window, in the order steady windows then trace windows.
    pub window_rmse_n: Vec<(String, f64)>,
}

impl HillFit {
    /// The model, offset and stimulus activation at parameter vector `p` (in the order of
    /// `free`).
    pub fn apply(&self, p: &[f64]) -> Result<Applied, String> {
        let mut params = self.base;
        let mut offset = self.length_offset_mm;
        let mut act = self.stimulus_activation;
        let mut history = self.history;
        for (f, &v) in self.free.iter().zip(p) {
            if f.name == LENGTH_OFFSET {
                offset = v;
            } else if let Some(a) = act.as_ref().and_then(|a| a.with(&f.name, v)) {
                act = Some(a.map_err(|e| e.to_string())?);
            } else if let Some(x) = history.as_mut().and_then(|h| h.field_mut(&f.name)) {
                *x = v;
            } else {
                *params
                    .field_mut(&f.name)
                    .ok_or_else(|| format!("unknown parameter `{}`", f.name))? = v;
            }
        }
        let model = TwoElement::new(params).map_err(|e| e.to_string())?;
        if let Some(h) = &history {
            h.check().map_err(|e| e.to_string())?;
        }
        Ok(Applied {
            model,
            offset_mm: offset,
            activation: act,
            history,
        })
    }

    fn window_residuals(&self, a: &Applied, mut out: impl FnMut(f64)) -> Result<(), String> {
        let (m, offset) = (&a.model, a.offset_mm);
        for w in &self.steady {
            // the samples of a window lie close together: each solve starts from the last
            let mut guess = None;
            for i in 0..w.forces_n.len() {
                let (l, f) = m
                    .steady_state_near(
                        w.activation,
                        offset + w.lengths_mm[i],
                        w.velocities_mm_per_s[i],
                        guess,
                    )
                    .map_err(|e| format!("{}: {e}", w.name))?;
                guess = Some(l);
                out(w.weight * (f - w.forces_n[i]));
            }
        }
        for w in &self.trace {
            let f = simulate_trace_with(m, offset, a.activation.as_ref(), a.history.as_ref(), w)?;
            for (fm, fd) in f.iter().zip(w.observed()) {
                out(w.weight * (fm - fd));
            }
        }
        Ok(())
    }

    /// Run Levenberg-Marquardt from the initial values.
    pub fn run(&self, opts: Options) -> Result<HillFitted, FitError> {
        let initial: Vec<f64> = self.free.iter().map(|f| f.initial).collect();
        let bounds: Vec<Bound> = self.free.iter().map(|f| f.bound).collect();
        let fit = levenberg_marquardt(self, &initial, &bounds, opts)?;
        let applied = self.apply(&fit.params).map_err(FitError::Initial)?;
        let mut r = Vec::new();
        self.window_residuals(&applied, |v| r.push(v))
            .map_err(FitError::Initial)?;
        let names = self
            .steady
            .iter()
            .map(|w| (&w.name, w.forces_n.len(), w.weight))
            .chain(
                self.trace
                    .iter()
                    .map(|w| (&w.name, w.forces_n.len(), w.weight)),
            );
        let window_rmse_n = rmse_per_window(&r, names);
        Ok(HillFitted {
            params: *applied.model.params(),
            length_offset_mm: applied.offset_mm,
            stimulus_activation: applied.activation,
            history: applied.history,
            fit,
            window_rmse_n,
        })
    }
}

impl Residuals for HillFit {
    fn n_residuals(&self) -> usize {
        self.steady.iter().map(|w| w.forces_n.len()).sum::<usize>()
            + self.trace.iter().map(|w| w.forces_n.len()).sum::<usize>()
    }

    /// Each trace window compared above rest: its force data are the recording's minus
    /// the mean of its first `rest_samples`.
    fn estimated_offsets(&self) -> Vec<(std::ops::Range<usize>, usize)> {
        let start = self.steady.iter().map(|w| w.forces_n.len()).sum();
        rest_offsets(start, &self.trace)
    }

    fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
        let applied = self.apply(p)?;
        let mut k = 0;
        self.window_residuals(&applied, |v| {
            r[k] = v;
            k += 1;
        })
    }
}

/// The runs of residuals of trace windows compared above rest, for
/// [`Residuals::estimated_offsets`]: the windows' residuals follow one another from `start`.
pub(crate) fn rest_offsets(
    mut start: usize,
    trace: &[TraceWindow],
) -> Vec<(std::ops::Range<usize>, usize)> {
    let mut runs = Vec::new();
    for w in trace {
        let end = start + w.forces_n.len();
        if w.rest_samples > 0 {
            runs.push((start..end, w.rest_samples.min(w.forces_n.len())));
        }
        start = end;
    }
    runs
}

/// The RMS residual (N, the weights divided out) of each window, whose residuals follow one
/// another in `r`: windows given as (name, samples, weight).
pub(crate) fn rmse_per_window<'a>(
    r: &[f64],
    windows: impl Iterator<Item = (&'a String, usize, f64)>,
) -> Vec<(String, f64)> {
    let mut k = 0;
    let mut out = Vec::new();
    for (name, n, weight) in windows {
        let ss: f64 = r[k..k + n].iter().map(|v| (v / weight).powi(2)).sum();
        out.push((name.clone(), (ss / n.max(1) as f64).sqrt()));
        k += n;
    }
    out
}

/// The model, length offset and stimulus activation at one parameter vector.
#[derive(Debug, Clone)]
pub struct Applied {
    pub model: TwoElement,
    pub offset_mm: f64,
    pub activation: Option<StimulusActivation>,
    pub history: Option<History>,
}

/// The model's force at the window's sample times, integrated with the window's
/// [`TraceIntegrator`] under the recorded length (linearly interpolated) from the equilibrium
/// at the first sample, with the history element `history` beside the Hill model when given;
/// with `rest_samples`, minus the mean force over the first `rest_samples` samples. Under an
/// isotonic lever, the model's length instead ([`TraceWindow::observed`]). (A model without a
/// history element: [`crate::trace::simulate_window`].)
pub fn simulate_trace_with(
    m: &TwoElement,
    offset: f64,
    stimulus_activation: Option<&StimulusActivation>,
    history: Option<&History>,
    w: &TraceWindow,
) -> Result<Vec<f64>, String> {
    let (times, lengths, act) = window_inputs(offset, stimulus_activation, w)?;
    let drive = Drive {
        boundary: w.boundary,
        offset_mm: offset,
        times_s: &times,
        lengths_mm: &lengths,
        activation: &act,
        integrator: w.integrator,
    };
    let mut f =
        observed_with_history(m, history, &drive).map_err(|e| format!("{}: {e}", w.name))?;
    above_rest(w, &mut f);
    Ok(f)
}

/// What a trace window drives its model with: the sample times from 0, the muscle-tendon
/// lengths (`offset` + recorded) and the activation, constant or from the window's stimuli
/// through `stimulus_activation` (every stimulus at or after the window's start: a
/// stimulus-driven window starts at rest).
pub fn window_inputs(
    offset: f64,
    stimulus_activation: Option<&StimulusActivation>,
    w: &TraceWindow,
) -> Result<(Vec<f64>, Vec<f64>, ActivationSignal), String> {
    let t0 = w.times_s[0];
    let times: Vec<f64> = w.times_s.iter().map(|t| t - t0).collect();
    let duration = *times.last().expect("windows are not empty");
    let act = match &w.activation {
        TraceActivation::Constant(a) => {
            ActivationSignal::prescribed(vec![0.0, duration.max(1e-9)], vec![*a; 2])
                .map_err(|e| e.to_string())?
        }
        TraceActivation::Stimuli(times_s) => {
            let sa = stimulus_activation.ok_or_else(|| {
                format!(
                    "{}: the window is driven by stimuli but the problem has no stimulus activation",
                    w.name
                )
            })?;
            if let Some(t) = times_s.iter().find(|&&t| t < t0) {
                return Err(format!(
                    "{}: stimulus at {t} s precedes the window's start at {t0} s (a stimulus-driven window starts at rest)",
                    w.name
                ));
            }
            let rel: Vec<f64> = times_s.iter().map(|t| t - t0).collect();
            sa.signal(&rel).map_err(|e| format!("{}: {e}", w.name))?
        }
    };
    let lengths: Vec<f64> = w.lengths_mm.iter().map(|l| offset + l).collect();
    Ok((times, lengths, act))
}

/// With the window's `rest_samples = n > 0`, the model's force `f` made force above its rest:
/// minus its mean over the first `n` samples.
pub fn above_rest(w: &TraceWindow, f: &mut [f64]) {
    if w.rest_samples > 0 && w.boundary == TraceBoundary::Length {
        let n = w.rest_samples.min(f.len());
        let f0 = f[..n].iter().sum::<f64>() / n as f64;
        f.iter_mut().for_each(|v| *v -= f0);
    }
}

/// A model built on the two-element Hill model: the Hill model itself, or it with a history
/// element ([`HillTitin`]). Fits and predictions check the activation against its capacity
/// floor and simulate it.
pub trait HillBased<const N: usize>: MuscleModel<N> {
    fn hill(&self) -> &TwoElement;
}

impl HillBased<1> for TwoElement {
    fn hill(&self) -> &TwoElement {
        self
    }
}

impl HillBased<2> for HillTitin {
    fn hill(&self) -> &TwoElement {
        HillTitin::hill(self)
    }
}

impl HillBased<3> for HillEnhanced {
    fn hill(&self) -> &TwoElement {
        HillEnhanced::hill(self)
    }
}

/// How a window's model is driven: the boundary, the length offset (mm), the sample times
/// (s, from 0), the muscle-tendon lengths (mm, offset included; followed under length
/// control), the activation and the integrator.
#[derive(Debug, Clone, Copy)]
pub struct Drive<'a> {
    pub boundary: TraceBoundary,
    pub offset_mm: f64,
    pub times_s: &'a [f64],
    pub lengths_mm: &'a [f64],
    pub activation: &'a ActivationSignal,
    pub integrator: TraceIntegrator,
}

impl<'a> Drive<'a> {
    /// The drive of a lever in length control: the model follows `lengths_mm` (mm,
    /// muscle-tendon) at `times_s` (s, from 0).
    pub fn length_control(
        times_s: &'a [f64],
        lengths_mm: &'a [f64],
        activation: &'a ActivationSignal,
        integrator: TraceIntegrator,
    ) -> Self {
        Drive {
            boundary: TraceBoundary::Length,
            offset_mm: 0.0,
            times_s,
            lengths_mm,
            activation,
            integrator,
        }
    }
}

/// [`force_at_samples`] of the Hill model `m`, with the history element `history` beside it
/// when given: the one place that turns a [`History`] into its model.
pub fn force_with_history(
    m: &TwoElement,
    history: Option<&History>,
    times_s: &[f64],
    lengths_mm: &[f64],
    act: &ActivationSignal,
    integrator: TraceIntegrator,
) -> Result<Vec<f64>, String> {
    observed_with_history(
        m,
        history,
        &Drive::length_control(times_s, lengths_mm, act, integrator),
    )
}

/// A computation on a Hill-based model of any state size: [`with_history`] runs it on the
/// two-element model alone or with its history element, the one place that turns a
/// [`History`] into its model.
pub trait HillTask {
    type Output;
    fn run<const N: usize, M: HillBased<N>>(&self, m: &M) -> Result<Self::Output, String>;
}

/// Run `task` on the Hill model `m`, with the history element `history` beside it when given.
pub fn with_history<T: HillTask>(
    m: &TwoElement,
    history: Option<&History>,
    task: &T,
) -> Result<T::Output, String> {
    match history {
        None => task.run(m),
        Some(History::Titin(h)) => HillTitin::new(*m.params(), *h)
            .map_err(|e| e.to_string())
            .and_then(|x| task.run(&x)),
        Some(History::Enhancement(h)) => HillEnhanced::new(*m.params(), *h)
            .map_err(|e| e.to_string())
            .and_then(|x| task.run(&x)),
    }
}

/// What a window compares ([`sampled_observed`]) of the Hill model `m` with the history
/// element `history` beside it when given, the activation checked against the capacity
/// floor.
pub fn observed_with_history(
    m: &TwoElement,
    history: Option<&History>,
    d: &Drive<'_>,
) -> Result<Vec<f64>, String> {
    struct Observed<'a, 'b>(&'a Drive<'b>);
    impl HillTask for Observed<'_, '_> {
        type Output = Vec<f64>;
        fn run<const N: usize, M: HillBased<N>>(&self, m: &M) -> Result<Vec<f64>, String> {
            observed_hill(m, self.0)
        }
    }
    with_history(m, history, &Observed(d))
}

/// [`sampled_lever`] of the Hill model `m` with the history element `history` beside it when
/// given, the activation checked against the capacity floor.
pub fn lever_with_history(
    m: &TwoElement,
    history: Option<&History>,
    d: &Drive<'_>,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    struct Lever<'a, 'b>(&'a Drive<'b>);
    impl HillTask for Lever<'_, '_> {
        type Output = (Vec<f64>, Vec<f64>);
        fn run<const N: usize, M: HillBased<N>>(
            &self,
            m: &M,
        ) -> Result<(Vec<f64>, Vec<f64>), String> {
            check_floor(m, self.0)?;
            sampled_lever(m, self.0)
        }
    }
    with_history(m, history, &Lever(d))
}

/// The drive's activation against the Hill model's capacity floor.
fn check_floor<const N: usize, M: HillBased<N>>(m: &M, d: &Drive<'_>) -> Result<(), String> {
    let duration = *d.times_s.last().ok_or("no samples")?;
    m.hill()
        .check_activation_floor(d.activation.min_until(duration))
        .map_err(|e| e.to_string())
}

/// [`sampled_observed`] of a Hill-based model, its activation checked against the capacity
/// floor first.
pub fn observed_hill<const N: usize, M: HillBased<N>>(
    m: &M,
    d: &Drive<'_>,
) -> Result<Vec<f64>, String> {
    check_floor(m, d)?;
    sampled_observed(m, d)
}

/// Any model's signal that a window compares, at the sample times: under length control the
/// force (N, [`sampled_force_n`]); under an isotonic lever the length ([`sampled_lever`]).
pub fn sampled_observed<const N: usize, M: MuscleModel<N>>(
    m: &M,
    d: &Drive<'_>,
) -> Result<Vec<f64>, String> {
    match d.boundary {
        TraceBoundary::Length => {
            sampled_force_n(m, d.times_s, d.lengths_mm, d.activation, d.integrator)
        }
        // the length alone: a fit's residuals need no force column
        TraceBoundary::Isotonic { .. } => {
            let [l] = sampled_columns(
                m,
                d.times_s,
                &lever_boundary(m, d)?,
                d.activation,
                d.integrator,
                ["length_mm"],
            )?;
            Ok(l.into_iter().map(|x| x - d.offset_mm).collect())
        }
    }
}

/// The drive's isotonic lever ([`myolab_core::boundary::ServoLever`]), its set length made
/// absolute and its threshold converted to the model's force unit. An error for a drive
/// under length control.
fn lever_boundary<const N: usize, M: MuscleModel<N>>(
    m: &M,
    d: &Drive<'_>,
) -> Result<Boundary, String> {
    let TraceBoundary::Isotonic {
        set_length_mm,
        threshold_n,
        threshold_above_rest,
    } = d.boundary
    else {
        return Err("a lever's trace needs an isotonic drive".into());
    };
    let set = d.offset_mm + set_length_mm;
    let rest = if threshold_above_rest {
        let p = m.at_activation(d.activation.value(0.0));
        let y = m.equilibrium(&p, set).map_err(|e| e.to_string())?;
        m.output_force(&p, myolab_core::model::Drive::Length { length_mm: set }, &y)
    } else {
        0.0
    };
    let lever = ServoLever::new(set, threshold_n / m.force_unit().in_newtons() + rest)
        .map_err(|e| e.to_string())?;
    Ok(Boundary::Isotonic(lever))
}

/// Any model against the drive's isotonic lever ([`myolab_core::boundary::ServoLever`], its
/// threshold converted to the model's force unit), from the equilibrium at the set length:
/// the muscle-tendon length minus the offset (mm, on the recording's scale) and the force
/// (N) at the sample times. An error for a drive under length control.
pub fn sampled_lever<const N: usize, M: MuscleModel<N>>(
    m: &M,
    d: &Drive<'_>,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let unit = m.force_unit();
    let force = format!("force_{}", unit.suffix());
    let [l, f] = sampled_columns(
        m,
        d.times_s,
        &lever_boundary(m, d)?,
        d.activation,
        d.integrator,
        ["length_mm", force.as_str()],
    )?;
    let to_n = unit.in_newtons();
    Ok((
        l.into_iter().map(|x| x - d.offset_mm).collect(),
        f.into_iter().map(|x| to_n * x).collect(),
    ))
}

/// The model's force (N) at sample times `times_s` (starting at 0) under the muscle-tendon
/// lengths `lengths_mm` (linearly interpolated between samples) and activation `act` (on
/// the same clock), integrated by RK4 at `step_s` from the equilibrium at the first sample,
/// and interpolated linearly from the integrator's grid to the sample times.
pub fn force_at_samples<const N: usize, M: HillBased<N>>(
    m: &M,
    times_s: &[f64],
    lengths_mm: &[f64],
    act: &ActivationSignal,
    step_s: f64,
) -> Result<Vec<f64>, String> {
    force_at_samples_with(m, times_s, lengths_mm, act, TraceIntegrator::Rk4 { step_s })
}

/// [`force_at_samples`] with the integrator given.
pub fn force_at_samples_with<const N: usize, M: HillBased<N>>(
    m: &M,
    times_s: &[f64],
    lengths_mm: &[f64],
    act: &ActivationSignal,
    integrator: TraceIntegrator,
) -> Result<Vec<f64>, String> {
    observed_hill(
        m,
        &Drive::length_control(times_s, lengths_mm, act, integrator),
    )
}

/// Any model's force (N, converted from the model's unit) at sample times `times_s`
/// (starting at 0) under the muscle-tendon lengths `lengths_mm` (linearly interpolated
/// between samples) and activation `act`, integrated with `integrator` from the equilibrium
/// at the first sample and interpolated linearly from the integrator's grid to the samples.
pub fn sampled_force_n<const N: usize, M: MuscleModel<N>>(
    m: &M,
    times_s: &[f64],
    lengths_mm: &[f64],
    act: &ActivationSignal,
    integrator: TraceIntegrator,
) -> Result<Vec<f64>, String> {
    let prog =
        LengthProgram::sampled(times_s.to_vec(), lengths_mm.to_vec()).map_err(|e| e.to_string())?;
    let unit = m.force_unit();
    let force = format!("force_{}", unit.suffix());
    let [f] = sampled_columns(
        m,
        times_s,
        &Boundary::LengthControlled(prog),
        act,
        integrator,
        [force.as_str()],
    )?;
    let to_n = unit.in_newtons();
    Ok(f.into_iter().map(|x| to_n * x).collect())
}

/// The simulation's columns `columns` at sample times `times_s` (from 0), the model held by
/// `boundary` and driven by `act`, integrated with `integrator` from the equilibrium at the
/// boundary's initial length and interpolated linearly from the integrator's grid.
fn sampled_columns<const N: usize, M: MuscleModel<N>, const C: usize>(
    m: &M,
    times_s: &[f64],
    boundary: &Boundary,
    act: &ActivationSignal,
    integrator: TraceIntegrator,
    columns: [&str; C],
) -> Result<[Vec<f64>; C], String> {
    let duration = *times_s.last().ok_or("no samples")?;
    let rate = 1.0 / integrator.step_s();
    let proto = Protocol {
        activation: act,
        excitation: None,
        boundary,
        duration_s: duration,
        output_rate_hz: rate,
    };
    let sim = match integrator {
        TraceIntegrator::Rk4 { step_s } => {
            simulate(m, &mut Rk4::new(step_s).map_err(|e| e.to_string())?, &proto)
        }
        TraceIntegrator::Sdirk2 { step_s } => simulate(
            m,
            &mut Sdirk2::new(step_s, 1e-12).map_err(|e| e.to_string())?,
            &proto,
        ),
    }
    .map_err(|e| e.to_string())?;
    let ts = sim.trace.column("time_s").expect("time column");
    Ok(columns.map(|c| {
        let ys = sim.trace.column(c).expect("a simulated column");
        times_s
            .iter()
            .map(|&t| {
                let k = ((t * rate) as usize).min(ts.len() - 2);
                let u = ((t - ts[k]) / (ts[k + 1] - ts[k])).clamp(0.0, 1.0);
                ys[k] + u * (ys[k + 1] - ys[k])
            })
            .collect()
    }))
}
