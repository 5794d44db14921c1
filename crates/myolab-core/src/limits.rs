//! Size limits, checked before any work or allocation (docs/reliability.md).
//!
//! Every generator of samples, steps or spikes estimates its count from its parameters
//! first and refuses, naming the parameter, a count that is not finite or beyond these
//! limits; none of them is reached by a real experiment (the largest in the examples and
//! studies is below 1 % of each). The limits bound memory to about 2 GB and a run's time to
//! minutes, where without them a typing slip (`duration_s = 1e6`, `step_s = 1e-12`) would
//! exhaust memory or hang.

use crate::ParamError;

/// Output samples of one simulation (about 120 bytes each: 1.2 GB).
pub const MAX_OUTPUT_SAMPLES: f64 = 1e7;
/// Output rate of a simulation (Hz).
pub const MAX_OUTPUT_RATE_HZ: f64 = 1e6;
/// Fixed integrator steps of one simulation (about a minute of the slowest model).
pub const MAX_FIXED_STEPS: f64 = 2e8;
/// Accepted steps of an adaptive integrator in one simulation.
pub const MAX_ADAPTIVE_STEPS: u64 = 10_000_000;
/// Stimuli of one train.
pub const MAX_SPIKES: f64 = 1e6;
/// Grid points of a generated signal (band-limited perturbation, activation grid).
pub const MAX_SIGNAL_POINTS: f64 = 16_777_216.0; // 2^24
/// Largest coefficient of variation of a random-interval train's intervals: beyond about 2
/// a gamma-interval train is no longer a spike train (cv 1000 at 10 Hz puts 220,000 spikes
/// in 0.8 s and then a silence).
pub const MAX_CV: f64 = 2.0;

/// `count` as an integer, or the error `reason` on `field` when it is not finite or above
/// `limit`.
pub fn count(
    field: &'static str,
    value: f64,
    count: f64,
    limit: f64,
    reason: &'static str,
) -> Result<usize, ParamError> {
    if count.is_finite() && count <= limit {
        Ok(count.max(0.0).ceil() as usize)
    } else {
        Err(ParamError::new(field, value, reason))
    }
}

/// Output samples of a simulation of `duration_s` at `output_rate_hz` (both checked to be
/// finite and positive first).
pub fn output_samples(duration_s: f64, output_rate_hz: f64) -> Result<usize, ParamError> {
    crate::positive("duration_s", duration_s)?;
    crate::positive("output_rate_hz", output_rate_hz)?;
    if output_rate_hz > MAX_OUTPUT_RATE_HZ {
        return Err(ParamError::new(
            "output_rate_hz",
            output_rate_hz,
            "is above the limit of 1e6 Hz (docs/reliability.md)",
        ));
    }
    count(
        "duration_s",
        duration_s,
        (duration_s * output_rate_hz + 1e-9).floor() + 1.0,
        MAX_OUTPUT_SAMPLES,
        "gives more than 1e7 output samples at this output rate (docs/reliability.md)",
    )
}

/// Steps of a fixed-step integrator of step `step_s` over `duration_s`.
pub fn fixed_steps(duration_s: f64, step_s: f64) -> Result<usize, ParamError> {
    count(
        "step_s",
        step_s,
        duration_s / step_s,
        MAX_FIXED_STEPS,
        "gives more than 2e8 integrator steps over the duration (docs/reliability.md)",
    )
}

/// Spikes of a train of `rate_hz` over `span_s`.
pub fn spikes(rate_hz: f64, span_s: f64) -> Result<usize, ParamError> {
    count(
        "rate_hz",
        rate_hz,
        rate_hz * span_s,
        MAX_SPIKES,
        "gives more than 1e6 stimuli over the train (docs/reliability.md)",
    )
}

/// Points of a signal grid of `span_s` at `rate_hz` points per second; `field` and `value`
/// name the parameter that sets the density.
pub fn signal_points(field: &'static str, value: f64, points: f64) -> Result<usize, ParamError> {
    count(
        field,
        value,
        points,
        MAX_SIGNAL_POINTS,
        "gives a signal of more than 2^24 points (docs/reliability.md)",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_probes_of_the_issue_are_refused_with_their_key() {
        assert_eq!(output_samples(1e6, 1000.0).unwrap_err().field, "duration_s");
        assert_eq!(
            output_samples(1e16, 1000.0).unwrap_err().field,
            "duration_s"
        );
        assert_eq!(
            output_samples(1e300, 1000.0).unwrap_err().field,
            "duration_s"
        );
        assert_eq!(
            output_samples(1.0, 1e9).unwrap_err().field,
            "output_rate_hz"
        );
        assert_eq!(
            output_samples(f64::INFINITY, 1e3).unwrap_err().field,
            "duration_s"
        );
        assert_eq!(fixed_steps(1.0, 1e-12).unwrap_err().field, "step_s");
        assert_eq!(spikes(1e9, 1.0).unwrap_err().field, "rate_hz");
        assert_eq!(output_samples(1.6, 1000.0).unwrap(), 1601);
        assert_eq!(fixed_steps(1.6, 1e-4).unwrap(), 16000);
    }

    proptest! {
        /// A count is accepted exactly when it is finite and within the limit, and what is
        /// accepted is the count rounded up: never an overflowed or saturated value.
        #[test]
        fn size_estimates_accept_only_finite_counts_within_the_limit(
            d in prop_oneof![1e-6f64..1e3, 1e3f64..1e300, Just(f64::INFINITY), Just(f64::NAN)],
            r in prop_oneof![1e-3f64..1e5, 1e5f64..1e12],
        ) {
            let want = (d * r + 1e-9).floor() + 1.0;
            match output_samples(d, r) {
                Ok(n) => {
                    prop_assert!(r <= MAX_OUTPUT_RATE_HZ && want <= MAX_OUTPUT_SAMPLES);
                    prop_assert_eq!(n as f64, want);
                }
                Err(e) => prop_assert!(
                    !d.is_finite() || r > MAX_OUTPUT_RATE_HZ || !(want <= MAX_OUTPUT_SAMPLES),
                    "{e}"
                ),
            }
        }
    }
}
