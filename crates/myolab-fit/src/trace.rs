//! Fitting any seed model to whole recordings driven by their own stimuli: the trace windows
//! of [`crate::hill`] (every sample compared with a simulation through the recording, force
//! above rest), over a model family given by [`TraceModel`]. `myolab characterize` fits the
//! two-element model ([`TwoElement`]) and the four-element model ([`FourElementMassless`])
//! this way; plans, with their steady windows and history elements, use [`crate::hill`].
//!
//! The residual of a sample is `weight · (F_model − F_measured)` in newtons, whatever unit
//! the model computes in (the four-element model's mN are converted), or under an isotonic
//! lever `weight · (L_model − L_measured)` in millimetres ([`crate::hill::TraceBoundary`]).

use crate::hill::{
    above_rest, lever_with_history, observed_hill, rest_offsets, rmse_per_window, sampled_lever,
    sampled_observed, window_inputs, Drive, FreeParameter, TraceIntegrator, TraceWindow,
    LENGTH_OFFSET,
};
use crate::{Bound, Fit, FitError, Options, Residuals};
use myolab_core::activation::{ActivationSignal, StimulusActivation};
use myolab_core::model::{
    FourElement, FourElementMassless, FourElementParams, TwoElement, TwoElementParams,
};
use myolab_core::ParamError;

/// A model family whose parameters a trace fit addresses by name, and whose force it
/// simulates under a recorded length.
pub trait TraceModel: Sized + Sync {
    type Params: Copy + std::fmt::Debug + PartialEq + Send + Sync + serde::Serialize;
    /// The model's kind in files (`[model] kind`).
    const KIND: &'static str;
    /// Every parameter's name.
    fn names() -> &'static [&'static str];
    fn build(p: Self::Params) -> Result<Self, ParamError>;
    fn params(&self) -> &Self::Params;
    fn get(p: &Self::Params, name: &str) -> Option<f64>;
    fn field_mut<'a>(p: &'a mut Self::Params, name: &str) -> Option<&'a mut f64>;
    /// What a window compares, under the drive `d` ([`crate::hill::sampled_observed`]): the
    /// force (N) under length control, the length (mm, before the offset) under an
    /// isotonic lever.
    fn observed(&self, d: &Drive<'_>) -> Result<Vec<f64>, String>;
    /// Under the drive's isotonic lever: the length (mm, before the offset) and the force
    /// (N) at the sample times ([`crate::hill::sampled_lever`]); an error under length
    /// control.
    fn lever(&self, d: &Drive<'_>) -> Result<(Vec<f64>, Vec<f64>), String>;
    /// The force (N) at `times_s` (from 0) under muscle-tendon lengths `lengths_mm` and
    /// activation `act`, from the equilibrium at the first sample.
    fn force_n(
        &self,
        times_s: &[f64],
        lengths_mm: &[f64],
        act: &ActivationSignal,
        integrator: TraceIntegrator,
    ) -> Result<Vec<f64>, String> {
        self.observed(&Drive::length_control(times_s, lengths_mm, act, integrator))
    }
}

impl TraceModel for TwoElement {
    type Params = TwoElementParams;
    const KIND: &'static str = "two_element";
    fn names() -> &'static [&'static str] {
        &TwoElementParams::NAMES
    }
    fn build(p: TwoElementParams) -> Result<Self, ParamError> {
        TwoElement::new(p)
    }
    fn params(&self) -> &TwoElementParams {
        TwoElement::params(self)
    }
    fn get(p: &TwoElementParams, name: &str) -> Option<f64> {
        p.get(name)
    }
    fn field_mut<'a>(p: &'a mut TwoElementParams, name: &str) -> Option<&'a mut f64> {
        p.field_mut(name)
    }
    /// With the activation checked against the capacity floor.
    fn observed(&self, d: &Drive<'_>) -> Result<Vec<f64>, String> {
        observed_hill(self, d)
    }
    fn lever(&self, d: &Drive<'_>) -> Result<(Vec<f64>, Vec<f64>), String> {
        lever_with_history(self, None, d)
    }
}

/// The four-element model in its massless limit, as the Blümel study fits and scores it:
/// the 0.2 mg of the D line relax in about a microsecond (the mass-damper form needs an
/// implicit step for that and changes no force a lever records).
impl TraceModel for FourElementMassless {
    type Params = FourElementParams;
    const KIND: &'static str = "four_element_massless";
    fn names() -> &'static [&'static str] {
        &FourElementParams::NAMES
    }
    fn build(p: FourElementParams) -> Result<Self, ParamError> {
        Ok(FourElement::new(p)?.massless())
    }
    fn params(&self) -> &FourElementParams {
        self.0.params()
    }
    fn get(p: &FourElementParams, name: &str) -> Option<f64> {
        p.get(name)
    }
    fn field_mut<'a>(p: &'a mut FourElementParams, name: &str) -> Option<&'a mut f64> {
        p.field_mut(name)
    }
    fn observed(&self, d: &Drive<'_>) -> Result<Vec<f64>, String> {
        sampled_observed(self, d)
    }
    fn lever(&self, d: &Drive<'_>) -> Result<(Vec<f64>, Vec<f64>), String> {
        sampled_lever(self, d)
    }
}

/// Run `f` on the drive of window `w` with the length offset and stimulus activation given;
/// its errors name the window.
fn on_window_drive<T>(
    offset_mm: f64,
    stimulus_activation: &StimulusActivation,
    w: &TraceWindow,
    f: impl FnOnce(&Drive<'_>) -> Result<T, String>,
) -> Result<T, String> {
    let (times, lengths, act) = window_inputs(offset_mm, Some(stimulus_activation), w)?;
    f(&Drive {
        boundary: w.boundary,
        offset_mm,
        times_s: &times,
        lengths_mm: &lengths,
        activation: &act,
        integrator: w.integrator,
    })
    .map_err(|e| format!("{}: {e}", w.name))
}

/// The model's force (N) through window `w` with the length offset and stimulus activation
/// given (its length, mm before the offset, under an isotonic lever); force above rest when
/// the window says so ([`TraceWindow::rest_samples`]).
pub fn simulate_window<M: TraceModel>(
    m: &M,
    offset_mm: f64,
    stimulus_activation: &StimulusActivation,
    w: &TraceWindow,
) -> Result<Vec<f64>, String> {
    let mut f = on_window_drive(offset_mm, stimulus_activation, w, |d| m.observed(d))?;
    above_rest(w, &mut f);
    Ok(f)
}

/// The model through window `w`, which must be on an isotonic lever: its length (mm,
/// before the offset) and its force (N, absolute: the lever compares it with its threshold).
pub fn simulate_lever_window<M: TraceModel>(
    m: &M,
    offset_mm: f64,
    stimulus_activation: &StimulusActivation,
    w: &TraceWindow,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    on_window_drive(offset_mm, stimulus_activation, w, |d| m.lever(d))
}

/// A trace fit: the model family's parameters, the length offset and the stimulus
/// activation's parameters, any of them free.
#[derive(Debug, Clone)]
pub struct TraceFit<M: TraceModel> {
    pub base: M::Params,
    pub length_offset_mm: f64,
    pub stimulus_activation: StimulusActivation,
    pub free: Vec<FreeParameter>,
    pub trace: Vec<TraceWindow>,
}

/// A finished trace fit.
#[derive(Debug, Clone)]
pub struct TraceFitted<M> {
    pub model: M,
    pub length_offset_mm: f64,
    pub stimulus_activation: StimulusActivation,
    pub fit: Fit,
    /// RMS residual (N) per window.
    pub window_rmse_n: Vec<(String, f64)>,
}

impl<M: TraceModel> TraceFit<M> {
    /// The model, offset and activation at parameter vector `p` (in the order of `free`).
    pub fn apply(&self, p: &[f64]) -> Result<(M, f64, StimulusActivation), String> {
        let mut params = self.base;
        let mut offset = self.length_offset_mm;
        let mut act = self.stimulus_activation;
        for (f, &v) in self.free.iter().zip(p) {
            if f.name == LENGTH_OFFSET {
                offset = v;
            } else if let Some(a) = act.with(&f.name, v) {
                act = a.map_err(|e| e.to_string())?;
            } else {
                *M::field_mut(&mut params, &f.name)
                    .ok_or_else(|| format!("unknown parameter `{}`", f.name))? = v;
            }
        }
        Ok((M::build(params).map_err(|e| e.to_string())?, offset, act))
    }

    fn window_residuals(
        &self,
        (m, offset, act): &(M, f64, StimulusActivation),
        mut out: impl FnMut(f64),
    ) -> Result<(), String> {
        for w in &self.trace {
            let f = simulate_window(m, *offset, act, w)?;
            for (fm, fd) in f.iter().zip(w.observed()) {
                out(w.weight * (fm - fd));
            }
        }
        Ok(())
    }

    /// Run Levenberg-Marquardt from the initial values.
    pub fn run(&self, opts: Options) -> Result<TraceFitted<M>, FitError> {
        self.run_observed(opts, &mut |_| {})
    }

    /// [`Self::run`], telling `observe` after each iteration
    /// ([`crate::levenberg_marquardt_observed`]).
    pub fn run_observed(
        &self,
        opts: Options,
        observe: &mut dyn FnMut(crate::Iteration),
    ) -> Result<TraceFitted<M>, FitError> {
        let initial: Vec<f64> = self.free.iter().map(|f| f.initial).collect();
        let bounds: Vec<Bound> = self.free.iter().map(|f| f.bound).collect();
        let fit = crate::levenberg_marquardt_observed(self, &initial, &bounds, opts, observe)?;
        let applied = self.apply(&fit.params).map_err(FitError::Initial)?;
        let mut r = Vec::new();
        self.window_residuals(&applied, |v| r.push(v))
            .map_err(FitError::Initial)?;
        let window_rmse_n = rmse_per_window(
            &r,
            self.trace
                .iter()
                .map(|w| (&w.name, w.forces_n.len(), w.weight)),
        );
        let (model, length_offset_mm, stimulus_activation) = applied;
        Ok(TraceFitted {
            model,
            length_offset_mm,
            stimulus_activation,
            fit,
            window_rmse_n,
        })
    }
}

impl<M: TraceModel> Residuals for TraceFit<M> {
    fn n_residuals(&self) -> usize {
        self.trace.iter().map(|w| w.forces_n.len()).sum()
    }

    /// Each window compared above rest: its force data are the recording's minus the mean
    /// of its first `rest_samples`.
    fn estimated_offsets(&self) -> Vec<(std::ops::Range<usize>, usize)> {
        rest_offsets(0, &self.trace)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hill::{HillFit, TraceActivation};
    use myolab_core::activation::StimulusDynamics;
    use myolab_core::model::presets;

    fn window(rate_hz: f64) -> TraceWindow {
        let t: Vec<f64> = (0..600).map(|k| k as f64 / rate_hz).collect();
        TraceWindow {
            name: "loop".into(),
            activation: TraceActivation::Stimuli(vec![0.02, 0.025, 0.03]),
            lengths_mm: t.iter().map(|x| 0.3 * (30.0 * x).sin()).collect(),
            forces_n: vec![0.0; t.len()],
            times_s: t,
            weight: 1.0,
            integrator: TraceIntegrator::Rk4 { step_s: 1e-4 },
            rest_samples: 50,
            boundary: crate::hill::TraceBoundary::Length,
        }
    }

    fn activation() -> StimulusActivation {
        StimulusActivation::new(
            StimulusDynamics::FirstOrder {
                tau_act_s: 0.01,
                tau_deact_s: 0.04,
            },
            0.003,
            0.004,
        )
        .unwrap()
    }

    fn free(names: &[(&str, f64)]) -> Vec<FreeParameter> {
        names
            .iter()
            .map(|(n, v)| FreeParameter {
                name: n.to_string(),
                bound: Bound::Positive,
                initial: *v,
            })
            .collect()
    }

    #[test]
    fn the_two_element_trace_fit_has_the_residuals_of_the_hill_fit() {
        let p = presets::cat_soleus();
        let w = window(2_000.0);
        let names = [
            ("f_max_n", 20.0),
            ("tau_act_s", 0.012),
            ("v_max_lopt_per_s", 5.0),
        ];
        let trace = TraceFit::<TwoElement> {
            base: p,
            length_offset_mm: 62.0,
            stimulus_activation: activation(),
            free: free(&names),
            trace: vec![w.clone()],
        };
        let hill = HillFit {
            base: p,
            length_offset_mm: 62.0,
            stimulus_activation: Some(activation()),
            history: None,
            free: free(&names),
            steady: vec![],
            trace: vec![w],
        };
        let x = [21.0, 0.011, 4.5];
        let (mut a, mut b) = (vec![0.0; 600], vec![0.0; 600]);
        trace.residuals(&x, &mut a).unwrap();
        hill.residuals(&x, &mut b).unwrap();
        assert_eq!(a, b);
        assert_eq!(trace.estimated_offsets(), hill.estimated_offsets());
        assert!(a.iter().any(|v| v.abs() > 0.1), "the loop is stimulated");
    }

    #[test]
    fn the_four_element_force_is_in_newtons_and_parameters_are_addressed_by_name() {
        let p = presets::stick_insect('A').unwrap();
        let w = window(2_000.0);
        let fit = TraceFit::<FourElementMassless> {
            base: p,
            length_offset_mm: 1.5,
            stimulus_activation: activation(),
            free: free(&[("f_max_mn", 100.0)]),
            trace: vec![w.clone()],
        };
        let (m, offset, act) = fit.apply(&[50.0]).unwrap();
        assert_eq!(TraceModel::params(&m).f_max_mn, 50.0);
        let half = simulate_window(&m, offset, &act, &w).unwrap();
        let (full, ..) = fit.apply(&[100.0]).unwrap();
        let whole = simulate_window(&full, offset, &act, &w).unwrap();
        // force above rest, in N: tens of mN at the peak, and the active part scales with
        // F_max (the passive part, k1 in μN, does not: only close to twice)
        let peak = whole.iter().copied().fold(f64::MIN, f64::max);
        assert!((0.005..0.2).contains(&peak), "peak {peak} N");
        let k = whole.iter().position(|&f| f == peak).unwrap();
        assert!(
            (whole[k] / half[k] - 2.0).abs() < 0.2,
            "{} / {}",
            whole[k],
            half[k]
        );
        assert!(fit.apply(&[-1.0]).is_err());
        let bad = TraceFit::<FourElementMassless> {
            free: free(&[("l_opt_mm", 1.0)]),
            ..fit
        };
        assert!(bad
            .apply(&[1.0])
            .unwrap_err()
            .contains("unknown parameter `l_opt_mm`"));
    }
}
