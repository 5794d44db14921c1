//! Muscle(-tendon) length programs, in mm, with their velocities in mm/s
//! (lengthening positive). For the analytic programs the velocity is the exact derivative.

use crate::{finite, non_negative, positive, ParamError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;
use std::f64::consts::PI;

/// A prescribed length as a function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum LengthProgram {
    /// Fixed length.
    Constant { length_mm: f64 },
    /// Hold `start_mm` until `start_s`, move at `speed_mm_s` towards `end_mm`, then hold.
    Ramp {
        start_mm: f64,
        end_mm: f64,
        speed_mm_s: f64,
        start_s: f64,
    },
    /// Work-loop sine: `L = op + A·sin(2πf(t − t0) + φ)` for `cycles` cycles from `t0`,
    /// holding `op + A·sin φ` before and after (so the length is continuous).
    Sine {
        operating_mm: f64,
        amplitude_mm: f64,
        frequency_hz: f64,
        cycles: f64,
        phase_rad: f64,
        start_s: f64,
    },
    /// Band-limited random perturbation (see [`BandLimitedNoise`]).
    BandLimited(BandLimitedNoise),
    /// A sampled trace, linearly interpolated (velocity = slope of the segment), held
    /// constant outside its time span.
    Sampled {
        times_s: Vec<f64>,
        lengths_mm: Vec<f64>,
    },
}

/// A muscle(-tendon) length must be positive: every model's curves are undefined at or
/// below zero length (and a negative length gives forces of 1e9 mN, not an error).
fn length(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(
            field,
            value,
            "a muscle length must be finite and > 0 mm",
        ))
    }
}

/// An excursion `field` = `value` (≥ 0) about a positive `operating_mm` that must keep
/// the length above zero.
fn excursion(operating_mm: f64, field: &'static str, value: f64) -> Result<(), ParamError> {
    length("operating_mm", operating_mm)?;
    non_negative(field, value)?;
    if operating_mm - value <= 0.0 {
        return Err(ParamError::new(
            field,
            value,
            "takes the length to zero or below (it must be less than operating_mm)",
        ));
    }
    Ok(())
}

impl LengthProgram {
    /// Every constructor refuses a program that reaches a length at or below zero; `field`
    /// names the parameter that takes it there.
    pub fn constant(length_mm: f64) -> Result<Self, ParamError> {
        Ok(Self::Constant {
            length_mm: length("length_mm", length_mm)?,
        })
    }

    pub fn ramp(
        start_mm: f64,
        end_mm: f64,
        speed_mm_s: f64,
        start_s: f64,
    ) -> Result<Self, ParamError> {
        Ok(Self::Ramp {
            start_mm: length("start_mm", start_mm)?,
            end_mm: length("end_mm", end_mm)?,
            speed_mm_s: positive("speed_mm_per_s", speed_mm_s)?,
            start_s: non_negative("start_s", start_s)?,
        })
    }

    pub fn sine(
        operating_mm: f64,
        amplitude_mm: f64,
        frequency_hz: f64,
        cycles: f64,
        phase_rad: f64,
        start_s: f64,
    ) -> Result<Self, ParamError> {
        excursion(operating_mm, "amplitude_mm", amplitude_mm)?;
        Ok(Self::Sine {
            operating_mm,
            amplitude_mm,
            frequency_hz: positive("frequency_hz", frequency_hz)?,
            cycles: positive("cycles", cycles)?,
            phase_rad: finite("phase_deg", phase_rad)?,
            start_s: non_negative("start_s", start_s)?,
        })
    }

    /// A sampled trace: times strictly increasing, at least two samples, all finite.
    pub fn sampled(times_s: Vec<f64>, lengths_mm: Vec<f64>) -> Result<Self, ParamError> {
        check_samples("length", &times_s, &lengths_mm)?;
        if let Some(&l) = lengths_mm.iter().find(|&&l| l <= 0.0) {
            return Err(ParamError::new(
                "length_samples",
                l,
                "a muscle length must be > 0 mm",
            ));
        }
        Ok(Self::Sampled {
            times_s,
            lengths_mm,
        })
    }

    /// Length (mm) and velocity (mm/s) at time `t` (s).
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64) {
        match self {
            Self::Constant { length_mm } => (*length_mm, 0.0),
            Self::Ramp {
                start_mm,
                end_mm,
                speed_mm_s,
                start_s,
            } => {
                let dir = (end_mm - start_mm).signum();
                let dur = (end_mm - start_mm).abs() / speed_mm_s;
                let tau = t - start_s;
                if tau < 0.0 {
                    (*start_mm, 0.0)
                } else if tau < dur {
                    (start_mm + dir * speed_mm_s * tau, dir * speed_mm_s)
                } else {
                    (*end_mm, 0.0)
                }
            }
            Self::Sine {
                operating_mm,
                amplitude_mm,
                frequency_hz,
                cycles,
                phase_rad,
                start_s,
            } => {
                let tau = t - start_s;
                if tau < 0.0 || tau >= cycles / frequency_hz {
                    // before and after the loop the phase is φ (mod 2π) only for whole cycles
                    // after the loop only the fractional cycle matters; whole cycles end
                    // exactly where they began (sin(2πn) is not exactly 0 in floating point)
                    let ph = if tau < 0.0 {
                        *phase_rad
                    } else {
                        2.0 * PI * cycles.fract() + phase_rad
                    };
                    (operating_mm + amplitude_mm * ph.sin(), 0.0)
                } else {
                    let w = 2.0 * PI * frequency_hz;
                    let (s, c) = (w * tau + phase_rad).sin_cos();
                    (operating_mm + amplitude_mm * s, amplitude_mm * w * c)
                }
            }
            Self::BandLimited(n) => n.eval(t),
            Self::Sampled {
                times_s,
                lengths_mm,
            } => interpolate(times_s, lengths_mm, t),
        }
    }
}

/// Linear interpolation with the segment slope as derivative; constant outside.
pub(crate) fn interpolate(times: &[f64], values: &[f64], t: f64) -> (f64, f64) {
    let n = times.len();
    if t <= times[0] {
        return (values[0], 0.0);
    }
    if t >= times[n - 1] {
        return (values[n - 1], 0.0);
    }
    let i = segment(times, t);
    let (t0, t1) = (times[i - 1], times[i]);
    let slope = (values[i] - values[i - 1]) / (t1 - t0);
    (values[i - 1] + slope * (t - t0), slope)
}

/// The index `i` with `times[i − 1] ≤ t < times[i]`, for `times[0] < t < times[n − 1]`
/// (what `partition_point(|x| x <= t)` gives): guessed from the mean sampling interval and
/// walked a few samples, which on a recording's even sampling lands in 0-1 steps, with the
/// binary search where the walk is longer. The binary search took a quarter of the time of
/// characterizing rat 1's recordings (perf, 2026-12-22): RK4 asks for the length four times
/// a step, each a search through the whole recording.
fn segment(times: &[f64], t: f64) -> usize {
    const WALK: usize = 8;
    let n = times.len();
    let span = times[n - 1] - times[0];
    let guess = ((t - times[0]) / span * (n - 1) as f64) as usize;
    let mut i = guess.clamp(1, n - 1);
    for _ in 0..WALK {
        if times[i] <= t {
            i += 1;
        } else if times[i - 1] > t {
            i -= 1;
        } else {
            return i;
        }
        if i == 0 || i >= n {
            break;
        }
    }
    times.partition_point(|&x| x <= t).min(n - 1)
}

pub(crate) fn check_samples(
    what: &'static str,
    times: &[f64],
    values: &[f64],
) -> Result<(), ParamError> {
    let field = match what {
        "length" => "length_samples",
        "signal" => "signal_samples",
        _ => "activation_samples",
    };
    if times.len() != values.len() {
        return Err(ParamError::new(
            field,
            values.len() as f64,
            "needs as many values as times",
        ));
    }
    if times.len() < 2 {
        return Err(ParamError::new(
            field,
            times.len() as f64,
            "needs at least two samples",
        ));
    }
    for (i, (&t, &v)) in times.iter().zip(values).enumerate() {
        if !t.is_finite() || !v.is_finite() {
            return Err(ParamError::new(
                field,
                if t.is_finite() { v } else { t },
                "must be finite",
            ));
        }
        if i > 0 && t <= times[i - 1] {
            return Err(ParamError::new(field, t, "times must increase strictly"));
        }
    }
    Ok(())
}

/// Band-limited random length perturbation about an operating point, as used by Perreault,
/// Heckman & Sandercock (random length changes of 2.5-10 Hz bandwidth, ±1 to ±8 mm).
///
/// Construction (myolab's choice; the paper does not give its generator): Gaussian white
/// noise band-limited by construction in the frequency domain. For a duration `T`, Fourier
/// bins `k = 1 … ⌊B·T⌋` (`B` the bandwidth in Hz) get independent standard-normal real and
/// imaginary parts from ChaCha8 seeded with `seed`; the mean and every bin above `B` are zero.
/// An inverse real FFT gives the signal and, from `i·2πk/T` times the same bins, its exact
/// derivative on a grid of `n = 2^m ≥ 16·B·T, ≥ 1000·T` points. The signal is scaled so that
/// its largest grid value in magnitude equals `peak_mm`. To start and end at the operating
/// point it is multiplied by a half-cosine fade of length `1/B` at both ends (derivative
/// by the product rule). Between grid points, value and velocity come from the cubic Hermite
/// interpolant of the grid values and exact grid derivatives (relative error below 1e-8 for
/// grid steps ≤ 1/(16B)). Outside `[start_s, start_s + T]` the length is the operating point.
///
/// **Replay** ([`BandLimitedNoise::replayed_at`]): Perreault et al. varied bandwidth "by
/// changing the output rate of the displacement sequence", so that "muscle velocity was
/// proportional to the product of the bandwidth and amplitude". A sequence generated at
/// bandwidth `B` and replayed at `B'` is the same sequence on a clock `B'/B` times faster:
/// `x'(t) = x((t − start)·B'/B)`, lasting `T·B/B'`, with the same peak and every velocity
/// (and so the RMS velocity) exactly `B'/B` times the original's.
#[derive(Debug, Clone, PartialEq)]
pub struct BandLimitedNoise {
    operating_mm: f64,
    start_s: f64,
    /// Bandwidth the sequence was generated at (Hz).
    bandwidth_hz: f64,
    /// Playback speed: 1 as generated, `B'/B` when replayed at `B'`.
    speed: f64,
    dt: f64,
    x: Vec<f64>,
    v: Vec<f64>,
}

impl BandLimitedNoise {
    pub fn new(
        operating_mm: f64,
        peak_mm: f64,
        bandwidth_hz: f64,
        duration_s: f64,
        seed: u64,
        start_s: f64,
    ) -> Result<Self, ParamError> {
        excursion(operating_mm, "peak_mm", peak_mm)?;
        positive("bandwidth_hz", bandwidth_hz)?;
        positive("duration_s", duration_s)?;
        non_negative("start_s", start_s)?;
        let bins = (bandwidth_hz * duration_s).floor() as usize;
        if bins == 0 {
            return Err(ParamError::new(
                "bandwidth_hz",
                bandwidth_hz,
                "bandwidth × duration must be at least 1 (one Fourier bin)",
            ));
        }
        let min_points = (16.0 * bandwidth_hz * duration_s).max(1000.0 * duration_s);
        let field = if bandwidth_hz > 62.5 {
            "bandwidth_hz"
        } else {
            "duration_s"
        };
        let value = if field == "bandwidth_hz" {
            bandwidth_hz
        } else {
            duration_s
        };
        let n = crate::limits::signal_points(field, value, min_points)?.next_power_of_two();
        let mut planner = RealFftPlanner::<f64>::new();
        let c2r = planner.plan_fft_inverse(n);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut spec = c2r.make_input_vec();
        for c in spec.iter_mut().take(bins + 1).skip(1) {
            let re: f64 = StandardNormal.sample(&mut rng);
            let im: f64 = StandardNormal.sample(&mut rng);
            *c = Complex::new(re, im);
        }
        let mut dspec = spec.clone();
        for (k, c) in dspec.iter_mut().enumerate() {
            *c *= Complex::new(0.0, 2.0 * PI * k as f64 / duration_s);
        }
        // The Nyquist bin is never populated (n ≥ 16·bins) so the inverse is well defined.
        let mut x = c2r.make_output_vec();
        let mut v = c2r.make_output_vec();
        c2r.process(&mut spec, &mut x).expect("sizes from the plan");
        c2r.process(&mut dspec, &mut v)
            .expect("sizes from the plan");
        let dt = duration_s / n as f64;
        // fade in and out over 1/B with a half cosine
        let fade = (1.0 / bandwidth_hz).min(duration_s / 2.0);
        let mut xs = Vec::with_capacity(n + 1);
        let mut vs = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let t = i as f64 * dt;
            let (xi, vi) = (x[i % n], v[i % n]);
            let (w, dw) = fade_weight(t, duration_s, fade);
            xs.push(w * xi);
            vs.push(w * vi + dw * xi);
        }
        let peak = xs.iter().fold(0.0f64, |m, &a| m.max(a.abs()));
        let scale = if peak > 0.0 { peak_mm / peak } else { 0.0 };
        for (a, b) in xs.iter_mut().zip(vs.iter_mut()) {
            *a *= scale;
            *b *= scale;
        }
        Ok(Self {
            operating_mm,
            start_s,
            bandwidth_hz,
            speed: 1.0,
            dt,
            x: xs,
            v: vs,
        })
    }

    /// The same sequence replayed at `bandwidth_hz` (see the type's documentation): it
    /// lasts `T·B/B'` and moves `B'/B` times faster.
    pub fn replayed_at(self, bandwidth_hz: f64) -> Result<Self, ParamError> {
        positive("replay_bandwidth_hz", bandwidth_hz)?;
        let speed = bandwidth_hz / self.bandwidth_hz;
        // the played sequence must stay resolvable on the output grids the limits allow
        if !(1e-3..=1e3).contains(&speed) {
            return Err(ParamError::new(
                "replay_bandwidth_hz",
                bandwidth_hz,
                "must lie within a factor 1000 of bandwidth_hz",
            ));
        }
        Ok(Self { speed, ..self })
    }

    /// How long the perturbation lasts (s), as played.
    pub fn duration_s(&self) -> f64 {
        (self.x.len() - 1) as f64 * self.dt / self.speed
    }

    /// The bandwidth as played (Hz).
    pub fn bandwidth_hz(&self) -> f64 {
        self.bandwidth_hz * self.speed
    }

    /// Root-mean-square velocity over the perturbation, mm/s (from the grid).
    pub fn rms_velocity_mm_s(&self) -> f64 {
        self.speed * (self.v.iter().map(|v| v * v).sum::<f64>() / self.v.len() as f64).sqrt()
    }

    /// Length (mm) and velocity (mm/s) at time `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let tau = (t - self.start_s) * self.speed;
        let last = self.x.len() - 1;
        if tau <= 0.0 || tau >= last as f64 * self.dt {
            return (self.operating_mm, 0.0);
        }
        let s = tau / self.dt;
        let i = (s as usize).min(last - 1);
        let u = s - i as f64;
        let h = self.dt;
        let (x0, x1, v0, v1) = (self.x[i], self.x[i + 1], self.v[i] * h, self.v[i + 1] * h);
        // cubic Hermite basis on [0, 1]
        let u2 = u * u;
        let u3 = u2 * u;
        let x = (2.0 * u3 - 3.0 * u2 + 1.0) * x0
            + (u3 - 2.0 * u2 + u) * v0
            + (-2.0 * u3 + 3.0 * u2) * x1
            + (u3 - u2) * v1;
        let dx = (6.0 * u2 - 6.0 * u) * x0
            + (3.0 * u2 - 4.0 * u + 1.0) * v0
            + (-6.0 * u2 + 6.0 * u) * x1
            + (3.0 * u2 - 2.0 * u) * v1;
        (self.operating_mm + x, dx / h * self.speed)
    }
}

fn fade_weight(t: f64, duration: f64, fade: f64) -> (f64, f64) {
    let half = |s: f64| -> (f64, f64) {
        // w(s) = (1 − cos(π s/fade))/2 on [0, fade]
        let a = PI * s / fade;
        ((1.0 - a.cos()) * 0.5, 0.5 * a.sin() * PI / fade)
    };
    if t < fade {
        half(t)
    } else if t > duration - fade {
        let (w, dw) = half(duration - t);
        (w, -dw)
    } else {
        (1.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The guessed-and-walked segment is the binary search's, on even sampling with
        /// jitter, on sampling that crowds one end, and at the samples themselves.
        #[test]
        fn the_segment_is_the_binary_searchs(
            n in 2usize..400,
            jitter in 0.0f64..0.49,
            crowd in 1.0f64..4.0,
            u in 0.0f64..1.0,
            seed in 0u64..1000,
        ) {
            let mut x = seed;
            let mut next = || {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 53) as f64
            };
            let times: Vec<f64> = (0..n)
                .map(|k| ((k as f64 + 0.5 + jitter * (next() - 0.5)) / n as f64).powf(crowd))
                .collect();
            let (lo, hi) = (times[0], times[n - 1]);
            for t in [lo + u * (hi - lo), times[n / 2]] {
                if t > lo && t < hi {
                    prop_assert_eq!(segment(&times, t), times.partition_point(|&v| v <= t).min(n - 1));
                }
            }
        }
    }

    fn fd(p: &LengthProgram, t: f64) -> f64 {
        let h = 1e-6;
        (p.eval(t + h).0 - p.eval(t - h).0) / (2.0 * h)
    }

    #[test]
    fn analytic_velocities_are_exact_derivatives() {
        let sine = LengthProgram::sine(65.0, 3.0, 2.0, 3.0, 0.3, 0.2).unwrap();
        let ramp = LengthProgram::ramp(6.0, 9.0, 3.0, 1.0).unwrap();
        for &t in &[0.3, 0.71, 1.2, 1.5] {
            assert!((sine.eval(t).1 - fd(&sine, t)).abs() < 1e-5);
            assert!((ramp.eval(t).1 - fd(&ramp, t)).abs() < 1e-5);
        }
        assert_eq!(ramp.eval(0.5), (6.0, 0.0));
        assert_eq!(ramp.eval(3.0), (9.0, 0.0));
        // continuity of the sine at its ends
        assert!((sine.eval(0.2 - 1e-12).0 - sine.eval(0.2).0).abs() < 1e-9);
        assert!((sine.eval(1.7 - 1e-12).0 - sine.eval(1.7).0).abs() < 1e-9);
    }

    #[test]
    fn band_limited_noise_has_its_peak_band_and_exact_velocity() {
        let n = BandLimitedNoise::new(57.0, 8.0, 5.0, 4.0, 11, 0.5).unwrap();
        let p = LengthProgram::BandLimited(n.clone());
        let mut peak: f64 = 0.0;
        for i in 0..40_000 {
            let t = 0.5 + i as f64 * 1e-4;
            peak = peak.max((p.eval(t).0 - 57.0).abs());
        }
        assert!((peak - 8.0).abs() < 0.01, "peak {peak}");
        for &t in &[0.9, 1.33, 2.71, 4.0] {
            let (v, f) = (p.eval(t).1, fd(&p, t));
            assert!((v - f).abs() < 1e-6 * (1.0 + f.abs()), "t {t}: {v} vs {f}");
        }
        assert_eq!(p.eval(0.2), (57.0, 0.0));
        assert_eq!(p.eval(5.0), (57.0, 0.0));
        // same seed, same signal; another seed, another
        let m = BandLimitedNoise::new(57.0, 8.0, 5.0, 4.0, 11, 0.5).unwrap();
        assert_eq!(n, m);
        let o = BandLimitedNoise::new(57.0, 8.0, 5.0, 4.0, 12, 0.5).unwrap();
        assert_ne!(n.eval(1.5), o.eval(1.5));
    }

    #[test]
    fn a_replayed_sequence_is_the_same_sequence_on_a_faster_clock() {
        let base = BandLimitedNoise::new(57.0, 4.0, 5.0, 2.0, 3, 1.5).unwrap();
        for replay in [2.5, 10.0] {
            let r = base.clone().replayed_at(replay).unwrap();
            let k = replay / 5.0;
            assert!((r.duration_s() - 2.0 / k).abs() < 1e-12);
            assert!((r.bandwidth_hz() - replay).abs() < 1e-12);
            // velocity ∝ bandwidth × amplitude, exactly (Perreault et al., Fig. 2A)
            let ratio = r.rms_velocity_mm_s() / base.rms_velocity_mm_s();
            assert!((ratio - k).abs() < 1e-12, "{ratio}");
            let p = LengthProgram::BandLimited(r);
            for i in 0..200 {
                let tau = i as f64 * 0.01 + 0.003;
                let (x0, v0) = base.eval(1.5 + tau);
                let (x1, v1) = p.eval(1.5 + tau / k);
                assert!((x1 - x0).abs() < 1e-12, "length at {tau}");
                assert!(
                    (v1 - k * v0).abs() < 1e-9 * (1.0 + v0.abs()),
                    "velocity at {tau}"
                );
            }
            // the velocity is still the exact derivative of the played length
            for &t in &[1.6, 1.9, 2.3] {
                let (v, f) = (p.eval(t).1, fd(&p, t));
                assert!((v - f).abs() < 1e-5 * (1.0 + f.abs()), "t {t}: {v} vs {f}");
            }
            assert_eq!(p.eval(1.5 + 2.0 / k + 1e-3), (57.0, 0.0));
        }
        assert!(base.clone().replayed_at(0.0).is_err());
        assert!(base.replayed_at(1e5).is_err());
    }

    #[test]
    fn programs_that_reach_zero_length_are_refused_with_their_key() {
        assert_eq!(
            LengthProgram::constant(-1.0).unwrap_err().field,
            "length_mm"
        );
        assert_eq!(
            LengthProgram::ramp(1.65, -5.0, 1.0, 0.0).unwrap_err().field,
            "end_mm"
        );
        assert_eq!(
            LengthProgram::sine(1.65, 500.0, 1.0, 1.0, 0.0, 0.0)
                .unwrap_err()
                .field,
            "amplitude_mm"
        );
        assert_eq!(
            BandLimitedNoise::new(5.0, 8.0, 5.0, 1.0, 1, 0.0)
                .unwrap_err()
                .field,
            "peak_mm"
        );
        assert_eq!(
            LengthProgram::sampled(vec![0.0, 1.0], vec![1.0, 0.0])
                .unwrap_err()
                .field,
            "length_samples"
        );
        assert_eq!(
            BandLimitedNoise::new(57.0, 8.0, 1e9, 2.0, 1, 0.0)
                .unwrap_err()
                .field,
            "bandwidth_hz"
        );
        assert_eq!(
            BandLimitedNoise::new(57.0, 8.0, 5.0, 1e9, 1, 0.0)
                .unwrap_err()
                .field,
            "duration_s"
        );
    }

    #[test]
    fn band_limited_velocity_scales_with_bandwidth() {
        let slow = BandLimitedNoise::new(57.0, 4.0, 2.5, 8.0, 3, 0.0).unwrap();
        let fast = BandLimitedNoise::new(57.0, 4.0, 10.0, 8.0, 3, 0.0).unwrap();
        let ratio = fast.rms_velocity_mm_s() / slow.rms_velocity_mm_s();
        assert!(ratio > 2.5 && ratio < 6.0, "ratio {ratio}");
    }

    #[test]
    fn sampled_interpolates_and_validates() {
        let p = LengthProgram::sampled(vec![0.0, 1.0, 2.0], vec![1.0, 3.0, 2.0]).unwrap();
        assert_eq!(p.eval(0.5), (2.0, 2.0));
        assert_eq!(p.eval(1.5), (2.5, -1.0));
        assert_eq!(p.eval(9.0), (2.0, 0.0));
        assert!(LengthProgram::sampled(vec![0.0, 0.0], vec![1.0, 2.0]).is_err());
        assert!(LengthProgram::sampled(vec![0.0], vec![1.0]).is_err());
    }
}
