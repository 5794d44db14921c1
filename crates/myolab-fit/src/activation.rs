//! Fitting the stick-insect low-pass activation (Blümel et al. 2012, section 3.3): `filter`
//! and `scaling` of eq. 3 to one recording, with the muscle's mechanical and Hill
//! parameters held fixed, by Levenberg-Marquardt on the force error.

use crate::{levenberg_marquardt, Bound, Fit, FitError, Options, Residuals};
use myolab_core::activation::{ActivationDynamics, LowPass};
use myolab_core::boundary::Boundary;
use myolab_core::integrate::Rk4;
use myolab_core::model::{FourElementMassless, MuscleModel};
use myolab_core::signal::Excitation;
use myolab_core::simulate::{simulate, Protocol};

/// The force of `model` under `boundary` driven by `excitation` through a low-pass filter,
/// against a recorded force sampled at `output_rate_hz` from t = 0.
pub struct LowPassFit<'a> {
    pub model: &'a FourElementMassless,
    pub excitation: &'a Excitation,
    pub boundary: &'a Boundary,
    pub recorded_force_mn: &'a [f64],
    pub output_rate_hz: f64,
    /// The step `filter` refers to (eq. 4), 1 ms in the paper.
    pub filter_dt_s: f64,
}

impl LowPassFit<'_> {
    /// Simulated force for `filter` and `scaling`.
    pub fn simulate(&self, filter: f64, scaling: f64) -> Result<Vec<f64>, String> {
        let lp =
            LowPass::from_filter(filter, self.filter_dt_s, scaling).map_err(|e| e.to_string())?;
        let act = lp.respond(self.excitation, 0.0);
        let duration = (self.recorded_force_mn.len() - 1) as f64 / self.output_rate_hz;
        let proto = Protocol {
            activation: &act,
            excitation: None,
            boundary: self.boundary,
            duration_s: duration,
            output_rate_hz: self.output_rate_hz,
        };
        let mut rk = Rk4::new(1e-4).map_err(|e| e.to_string())?;
        let s = simulate(self.model, &mut rk, &proto).map_err(|e| e.to_string())?;
        let unit = self.model.force_unit().suffix();
        Ok(s.trace
            .column(&format!("force_{unit}"))
            .expect("force column")
            .to_vec())
    }

    /// Fit from the paper's mean values (filter 0.99, scaling 4.91), filter within (0.9, 1).
    pub fn fit(&self) -> Result<Fit, FitError> {
        levenberg_marquardt(
            self,
            &[0.99, 4.91],
            &[Bound::Interval(0.9, 0.99999), Bound::Positive],
            Options::default(),
        )
    }
}

impl Residuals for LowPassFit<'_> {
    fn n_residuals(&self) -> usize {
        self.recorded_force_mn.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
        let f = self.simulate(p[0], p[1])?;
        for ((ri, fi), mi) in r.iter_mut().zip(&f).zip(self.recorded_force_mn) {
            *ri = fi - mi;
        }
        Ok(())
    }
}
