//! Spike trains: the stimulus times delivered to the motor nerve, in seconds.

use crate::{non_negative, positive, ParamError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Gamma};

/// Sorted stimulus times in seconds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpikeTrain {
    times_s: Vec<f64>,
}

/// A spike list that could not be accepted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpikeError {
    #[error("spike {index}: time {value} s is not finite")]
    NotFinite { index: usize, value: f64 },
    #[error("spike {index}: time {value} s is before the start of the run (t = 0)")]
    Negative { index: usize, value: f64 },
    #[error("{count} stimuli: more than the limit of 1e6 (docs/reliability.md)")]
    TooMany { count: usize },
    #[error("spike {index}: time {value} s is earlier than the spike before it ({previous} s)")]
    NotSorted {
        index: usize,
        value: f64,
        previous: f64,
    },
}

impl SpikeTrain {
    /// Accept a list of spike times; they must be finite, at or after t = 0 (a spike
    /// before the run would act on a state that does not exist yet: the exact activation
    /// solution would start below zero) and non-decreasing, and at most
    /// [`crate::limits::MAX_SPIKES`] of them.
    pub fn from_times(times_s: Vec<f64>) -> Result<Self, SpikeError> {
        if times_s.len() as f64 > crate::limits::MAX_SPIKES {
            return Err(SpikeError::TooMany {
                count: times_s.len(),
            });
        }
        for (i, &t) in times_s.iter().enumerate() {
            if !t.is_finite() {
                return Err(SpikeError::NotFinite { index: i, value: t });
            }
            if t < 0.0 {
                return Err(SpikeError::Negative { index: i, value: t });
            }
            if i > 0 && t < times_s[i - 1] {
                return Err(SpikeError::NotSorted {
                    index: i,
                    value: t,
                    previous: times_s[i - 1],
                });
            }
        }
        Ok(Self { times_s })
    }

    /// Constant-rate train: spikes at `start + k/rate` for every `k >= 0` with time `< stop`.
    pub fn constant_rate(rate_hz: f64, start_s: f64, stop_s: f64) -> Result<Self, ParamError> {
        positive("rate_hz", rate_hz)?;
        non_negative("start_s", start_s)?;
        check_window(start_s, stop_s)?;
        crate::limits::spikes(rate_hz, stop_s - start_s)?;
        let n = ((stop_s - start_s) * rate_hz - 1e-9).ceil().max(0.0) as usize;
        Ok(Self {
            times_s: (0..n).map(|k| start_s + k as f64 / rate_hz).collect(),
        })
    }

    /// Random-interval train with mean rate `rate_hz`: the first spike at `start_s`, then
    /// intervals drawn from a gamma distribution with mean `1/rate_hz` and coefficient of
    /// variation `cv` (shape `1/cv²`, scale `cv²/rate_hz`; `cv = 1` is a Poisson train,
    /// `cv = 0` the constant-rate train; `cv` at most [`crate::limits::MAX_CV`]). The
    /// generator is ChaCha8 seeded with `seed`, so a seed always gives the same train on
    /// every machine. The expected count, `rate_hz·(stop_s − start_s)`, is checked against
    /// [`crate::limits::MAX_SPIKES`] first, and the draw stops at that limit.
    pub fn random_interval(
        rate_hz: f64,
        cv: f64,
        start_s: f64,
        stop_s: f64,
        seed: u64,
    ) -> Result<Self, ParamError> {
        positive("rate_hz", rate_hz)?;
        non_negative("cv", cv)?;
        if cv > crate::limits::MAX_CV {
            return Err(ParamError::new(
                "cv",
                cv,
                "must be at most 2 (the interval distribution is no longer a spike train)",
            ));
        }
        non_negative("start_s", start_s)?;
        check_window(start_s, stop_s)?;
        crate::limits::spikes(rate_hz, stop_s - start_s)?;
        if cv == 0.0 {
            return Self::constant_rate(rate_hz, start_s, stop_s);
        }
        let shape = 1.0 / (cv * cv);
        let gamma = Gamma::new(shape, 1.0 / (rate_hz * shape))
            .map_err(|_| ParamError::new("cv", cv, "gives an invalid gamma distribution"))?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut times = Vec::new();
        let mut t = start_s;
        while t < stop_s {
            if times.len() as f64 >= crate::limits::MAX_SPIKES {
                return Err(ParamError::new(
                    "rate_hz",
                    rate_hz,
                    "drew more than 1e6 stimuli over the train (docs/reliability.md)",
                ));
            }
            times.push(t);
            t += gamma.sample(&mut rng);
        }
        Ok(Self { times_s: times })
    }

    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }
    pub fn len(&self) -> usize {
        self.times_s.len()
    }
    pub fn is_empty(&self) -> bool {
        self.times_s.is_empty()
    }

    /// Mean rate over the train (spikes − 1 intervals over the first-to-last span), in Hz.
    pub fn mean_rate_hz(&self) -> Option<f64> {
        let n = self.times_s.len();
        if n < 2 {
            return None;
        }
        let span = self.times_s[n - 1] - self.times_s[0];
        (span > 0.0).then(|| (n - 1) as f64 / span)
    }
}

fn check_window(start_s: f64, stop_s: f64) -> Result<(), ParamError> {
    if !(stop_s.is_finite() && stop_s > start_s) {
        return Err(ParamError::new(
            "stop_s",
            stop_s,
            "must be finite and > start_s",
        ));
    }
    Ok(())
}

// Spike lists from files are parsed by myolab-io; this is only a convenience for callers
// that already hold a validated list.
impl TryFrom<Vec<f64>> for SpikeTrain {
    type Error = SpikeError;
    fn try_from(v: Vec<f64>) -> Result<Self, SpikeError> {
        Self::from_times(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_rate_counts_and_spacing() {
        let s = SpikeTrain::constant_rate(20.0, 0.1, 1.1).unwrap();
        assert_eq!(s.len(), 20);
        assert!((s.times_s()[1] - s.times_s()[0] - 0.05).abs() < 1e-15);
        assert!((s.mean_rate_hz().unwrap() - 20.0).abs() < 1e-9);
    }

    #[test]
    fn random_interval_is_reproducible_and_has_requested_statistics() {
        let a = SpikeTrain::random_interval(30.0, 0.3, 0.0, 200.0, 7).unwrap();
        let b = SpikeTrain::random_interval(30.0, 0.3, 0.0, 200.0, 7).unwrap();
        let c = SpikeTrain::random_interval(30.0, 0.3, 0.0, 200.0, 8).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let isi: Vec<f64> = a.times_s().windows(2).map(|w| w[1] - w[0]).collect();
        let mean = isi.iter().sum::<f64>() / isi.len() as f64;
        let sd =
            (isi.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (isi.len() - 1) as f64).sqrt();
        // 6000 intervals: standard errors ~0.4 % on the mean and ~1 % on the CV
        assert!((1.0 / mean - 30.0).abs() < 0.5, "rate {}", 1.0 / mean);
        assert!((sd / mean - 0.3).abs() < 0.015, "cv {}", sd / mean);
    }

    #[test]
    fn sizes_and_times_outside_the_domain_are_refused() {
        assert_eq!(
            SpikeTrain::constant_rate(1e9, 0.0, 1.0).unwrap_err().field,
            "rate_hz"
        );
        assert_eq!(
            SpikeTrain::random_interval(10.0, 1e6, 0.0, 1.0, 1)
                .unwrap_err()
                .field,
            "cv"
        );
        assert_eq!(
            SpikeTrain::random_interval(10.0, 1000.0, 0.0, 0.8, 1)
                .unwrap_err()
                .field,
            "cv"
        );
        assert!(SpikeTrain::random_interval(10.0, 2.0, 0.0, 0.8, 1).is_ok());
        assert_eq!(
            SpikeTrain::from_times(vec![-0.01, 0.1]).unwrap_err(),
            SpikeError::Negative {
                index: 0,
                value: -0.01
            }
        );
    }

    #[test]
    fn bad_lists_are_rejected_with_their_index() {
        assert_eq!(
            SpikeTrain::from_times(vec![0.1, 0.05]).unwrap_err(),
            SpikeError::NotSorted {
                index: 1,
                value: 0.05,
                previous: 0.1
            }
        );
        assert!(SpikeTrain::from_times(vec![f64::NAN]).is_err());
        assert_eq!(
            SpikeTrain::constant_rate(-1.0, 0.0, 1.0).unwrap_err().field,
            "rate_hz"
        );
    }
}
