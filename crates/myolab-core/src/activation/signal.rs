use crate::signal::length::{check_samples, interpolate};
use crate::ParamError;
use std::cell::Cell;

/// Activation as a function of time (dimensionless, >= 0).
#[derive(Debug, Clone, PartialEq)]
pub struct ActivationSignal {
    kind: Kind,
    /// Index of the segment last looked up: the integrators ask for nearly increasing times,
    /// so most look-ups are O(1).
    hint: Cell<usize>,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    /// `a(t) = target_i + (a0_i − target_i)·exp(−(t − start_i)/τ_i)` on `[start_i, start_{i+1})`.
    Exponential {
        starts: Vec<f64>,
        a0: Vec<f64>,
        target: Vec<f64>,
        inv_tau: Vec<f64>,
    },
    /// A prescribed trace, linearly interpolated and held outside its span.
    Sampled { times_s: Vec<f64>, values: Vec<f64> },
    /// `(1 − f)·a(t) + f·b(t)` of two exponential responses to the same excitation.
    Mix {
        a: Box<ActivationSignal>,
        b: Box<ActivationSignal>,
        f: f64,
    },
}

impl ActivationSignal {
    pub(crate) fn exponential(
        starts: Vec<f64>,
        a0: Vec<f64>,
        target: Vec<f64>,
        inv_tau: Vec<f64>,
    ) -> Self {
        Self {
            kind: Kind::Exponential {
                starts,
                a0,
                target,
                inv_tau,
            },
            hint: Cell::new(0),
        }
    }

    /// `(1 − f)·a + f·b`, for two responses of first-order dynamics to the same excitation
    /// (they switch direction at the same times, so on each segment both move towards the
    /// same target and the mix is monotone there: [`Self::max_until`] stays exact).
    pub(crate) fn mix(a: ActivationSignal, b: ActivationSignal, f: f64) -> Self {
        Self {
            kind: Kind::Mix {
                a: Box::new(a),
                b: Box::new(b),
                f,
            },
            hint: Cell::new(0),
        }
    }

    /// The times at which the signal's segments start (none for a sampled trace).
    fn segment_starts(&self) -> Vec<f64> {
        match &self.kind {
            Kind::Sampled { .. } => vec![],
            Kind::Exponential { starts, .. } => starts.clone(),
            Kind::Mix { a, b, .. } => {
                let mut v = a.segment_starts();
                v.extend(b.segment_starts());
                v
            }
        }
    }

    /// A prescribed activation trace (e.g. obtained by inverting the model on isometric
    /// force, as in Perreault et al.); values must be finite and >= 0.
    pub fn prescribed(times_s: Vec<f64>, values: Vec<f64>) -> Result<Self, ParamError> {
        check_samples("activation", &times_s, &values)?;
        if let Some(&bad) = values.iter().find(|&&a| a < 0.0) {
            return Err(ParamError::new(
                "activation_samples",
                bad,
                "activation must be >= 0",
            ));
        }
        Ok(Self {
            kind: Kind::Sampled { times_s, values },
            hint: Cell::new(0),
        })
    }

    /// The largest activation the signal takes on `[0, t_end]`. Each exponential segment
    /// is monotone and continuous with the next, so the largest value is a segment's start
    /// value or the value at `t_end` (exact, not sampled); a sampled trace's largest
    /// sample (interpolation stays between samples).
    pub fn max_until(&self, t_end: f64) -> f64 {
        self.extreme_until(t_end, f64::NEG_INFINITY, f64::max)
    }

    /// The smallest activation the signal takes on `[0, t_end]` (exact, as [`Self::max_until`]).
    pub fn min_until(&self, t_end: f64) -> f64 {
        self.extreme_until(t_end, f64::INFINITY, f64::min)
    }

    fn extreme_until(&self, t_end: f64, init: f64, pick: fn(f64, f64) -> f64) -> f64 {
        match &self.kind {
            Kind::Sampled { values, .. } => values.iter().copied().fold(init, pick),
            Kind::Exponential { starts, a0, .. } => starts
                .iter()
                .zip(a0)
                .take_while(|(s, _)| **s <= t_end)
                .map(|(_, a)| *a)
                .chain(std::iter::once(self.value(t_end)))
                .chain(a0.first().copied())
                .fold(init, pick),
            Kind::Mix { .. } => self
                .segment_starts()
                .into_iter()
                .filter(|s| *s <= t_end)
                .chain([t_end, f64::NEG_INFINITY])
                .map(|t| self.value(t))
                .fold(init, pick),
        }
    }

    /// Activation at time `t` (s).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        match &self.kind {
            Kind::Sampled { times_s, values } => interpolate(times_s, values, t).0,
            Kind::Exponential {
                starts,
                a0,
                target,
                inv_tau,
            } => {
                if starts.is_empty() || t < starts[0] {
                    return a0.first().copied().unwrap_or(0.0);
                }
                let n = starts.len();
                let mut i = self.hint.get().min(n - 1);
                if !(starts[i] <= t && (i + 1 == n || t < starts[i + 1])) {
                    if i + 2 < n && starts[i + 1] <= t && t < starts[i + 2] {
                        i += 1;
                    } else {
                        i = starts.partition_point(|&s| s <= t) - 1;
                    }
                    self.hint.set(i);
                }
                target[i] + (a0[i] - target[i]) * (-(t - starts[i]) * inv_tau[i]).exp()
            }
            Kind::Mix { a, b, f } => (1.0 - f) * a.value(t) + f * b.value(t),
        }
    }
}
