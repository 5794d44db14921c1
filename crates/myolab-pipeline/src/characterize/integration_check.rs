//! The integration checked on the recordings (issue 31): RK4 at 0.1 ms rang at 2.5 kHz on a
//! mouse muscle's 10 kHz recordings, and a fit cannot move through that.

use crate::muscle::{Model, MuscleRecording};
use myolab_core::activation::StimulusActivation;
use myolab_fit::hill::TraceIntegrator;

/// How much finer the reference of the integration check steps ([`integration_error`]).
pub(super) const CHECK_REFINEMENT: f64 = 5.0;
/// The integration error a recording tolerates: this fraction of its force noise at rest
/// ([`crate::muscle::sample_noise`]), or of [`INTEGRATION_FLOOR`] of its peak force above
/// rest where the noise is smaller (a noiseless recording), or
/// [`INTEGRATION_MISFIT_FRACTION`] of the model's misfit, whichever is largest.
pub(super) const INTEGRATION_NOISE_FRACTION: f64 = 0.5;
pub(super) const INTEGRATION_FLOOR: f64 = 1e-4;
/// Nor is an integration error that small beside the model's own misfit: this fraction of
/// the RMS difference between the (finely integrated) model and the recording. On rat 1 the
/// fitted muscle's RK4 at 0.1 ms was 7e-4 N off on one recording, three times half its
/// noise and 1/800 of that recording's misfit.
pub(super) const INTEGRATION_MISFIT_FRACTION: f64 = 0.02;

/// The integration's error on the recordings (issue 31: RK4 at 0.1 ms rang at 2.5 kHz on
/// a mouse muscle's 10 kHz recordings, and a fit cannot move through that): each
/// length-controlled recording simulated with `integrator` and with the same method at a
/// [`CHECK_REFINEMENT`] times smaller step ([`finer`]), the RMS difference against what the recording
/// tolerates. `Some((file, difference_n, tolerated_n))` for the worst recording whose
/// difference exceeds its tolerance, `None` when every one is within it.
pub(super) fn integration_error(
    model: &Model,
    offset: f64,
    activation: &StimulusActivation,
    recs: &[&MuscleRecording],
    integrator: TraceIntegrator,
) -> Option<(String, f64, f64)> {
    let fine = finer(integrator);
    let mut worst: Option<(String, f64, f64)> = None;
    for r in recs.iter().filter(|r| r.lever.is_none()) {
        let (Ok(a), Ok(b)) = (
            model.simulate(offset, activation, &r.window(integrator)),
            model.simulate(offset, activation, &r.window(fine)),
        ) else {
            // a simulation that fails is the fit's to report
            continue;
        };
        let rms = |d: &mut dyn Iterator<Item = f64>| {
            let (s, n) = d.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
            (s / n.max(1) as f64).sqrt()
        };
        let diff = rms(&mut a.iter().zip(&b).map(|(x, y)| x - y));
        let developed = r.developed_n();
        let misfit = rms(&mut b.iter().zip(&developed).map(|(x, y)| x - y));
        let rest = &r.force_n[..r.rest_samples.clamp(2, r.force_n.len())];
        let peak = developed.iter().fold(0.0_f64, |m, f| m.max(f.abs()));
        let tolerated = (INTEGRATION_NOISE_FRACTION
            * crate::muscle::sample_noise(rest).max(INTEGRATION_FLOOR * peak))
        .max(INTEGRATION_MISFIT_FRACTION * misfit);
        if diff > tolerated && worst.as_ref().is_none_or(|w| diff / tolerated > w.1 / w.2) {
            worst = Some((r.path.display().to_string(), diff, tolerated));
        }
    }
    worst
}

/// The same method at a [`CHECK_REFINEMENT`] times smaller step.
pub(super) fn finer(i: TraceIntegrator) -> TraceIntegrator {
    match i {
        TraceIntegrator::Rk4 { step_s } => TraceIntegrator::Rk4 {
            step_s: step_s / CHECK_REFINEMENT,
        },
        TraceIntegrator::Sdirk2 { step_s } => TraceIntegrator::Sdirk2 {
            step_s: step_s / CHECK_REFINEMENT,
        },
    }
}

/// An integrator in words.
pub(super) fn integrator_words(i: TraceIntegrator) -> String {
    match i {
        TraceIntegrator::Rk4 { step_s } => format!("RK4 at {} ms", step_s * 1e3),
        TraceIntegrator::Sdirk2 { step_s } => format!("SDIRK2 at {} ms", step_s * 1e3),
    }
}
