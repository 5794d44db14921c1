//! Fitting the stick-insect low-pass activation (Blümel et al. 2012, section 3.3): `filter`
//! and `scaling` of eq. 3 to one recording, with the muscle's mechanical and Hill
//! parameters held fixed, by Levenberg-Marquardt on the error of the recorded trace: force
//! in isometric contractions, muscle length (lever position) in isotonic ones, as in the
//! paper's NRMSD.

use crate::{levenberg_marquardt, Bound, Fit, FitError, Options, Residuals};
use myolab_core::activation::{ActivationDynamics, LowPass};
use myolab_core::boundary::Boundary;
use myolab_core::integrate::Rk4;
use myolab_core::model::{FourElementMassless, MuscleModel};
use myolab_core::signal::Excitation;
use myolab_core::simulate::{simulate, Protocol};

/// Which trace a recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observable {
    /// Force (isometric contractions), in the model's force unit.
    Force,
    /// Muscle length in mm (isotonic contractions: the lever position).
    Length,
}

/// The trace of `model` under `boundary` driven by `excitation` through a low-pass filter,
/// against a recorded trace sampled at `output_rate_hz` from t = 0.
pub struct LowPassFit<'a> {
    pub model: &'a FourElementMassless,
    pub excitation: &'a Excitation,
    pub boundary: &'a Boundary,
    pub recorded: &'a [f64],
    pub observable: Observable,
    pub output_rate_hz: f64,
    /// The step `filter` refers to (eq. 4), 1 ms in the paper.
    pub filter_dt_s: f64,
    /// RK4 step (s) of the massless model.
    pub step_s: f64,
}

impl LowPassFit<'_> {
    /// Simulated trace for `filter` and `scaling`.
    pub fn simulate(&self, filter: f64, scaling: f64) -> Result<Vec<f64>, String> {
        let lp =
            LowPass::from_filter(filter, self.filter_dt_s, scaling).map_err(|e| e.to_string())?;
        let act = lp.respond(self.excitation, 0.0);
        let duration = (self.recorded.len() - 1) as f64 / self.output_rate_hz;
        let proto = Protocol {
            activation: &act,
            excitation: None,
            boundary: self.boundary,
            duration_s: duration,
            output_rate_hz: self.output_rate_hz,
        };
        let mut rk = Rk4::new(self.step_s).map_err(|e| e.to_string())?;
        let s = simulate(self.model, &mut rk, &proto).map_err(|e| e.to_string())?;
        let column = match self.observable {
            Observable::Force => format!("force_{}", self.model.force_unit().suffix()),
            Observable::Length => "length_mm".to_string(),
        };
        Ok(s.trace.column(&column).expect("trace column").to_vec())
    }

    /// Fit from the paper's mean values (filter 0.99, scaling 4.91), filter within (0.9, 1).
    pub fn fit(&self) -> Result<Fit, FitError> {
        self.fit_from(0.99, 4.91)
    }

    /// Fit from the given start values.
    pub fn fit_from(&self, filter: f64, scaling: f64) -> Result<Fit, FitError> {
        levenberg_marquardt(
            self,
            &[filter, scaling],
            &[Bound::Interval(0.9, 0.99999), Bound::Positive],
            Options {
                max_iterations: 50,
                ftol: 1e-9,
                xtol: 1e-8,
                ..Options::default()
            },
        )
    }
}

impl Residuals for LowPassFit<'_> {
    fn n_residuals(&self) -> usize {
        self.recorded.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
        let f = self.simulate(p[0], p[1])?;
        for ((ri, fi), mi) in r.iter_mut().zip(&f).zip(self.recorded) {
            *ri = fi - mi;
        }
        Ok(())
    }
}
