//! Work loops: cycles found on the position, and per cycle the work and net power
//! (workloopR's `select_cycles` and `analyze_workloop`; Josephson 1985, J Exp Biol 114:493).
//!
//! Units: position in mm, force in mN, time in s, as lever files record them; work comes
//! out in J, velocity in m/s, power in W.

use super::filter::butter2;
use super::peaks::findpeaks;
use super::AnalysisError;

/// Where a cycle starts and ends (workloopR's `cycle_def`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CycleDef {
    /// L0 to L0: midway (in samples) between each trough and the following peak.
    Lo,
    /// Peak to peak.
    PeakToPeak,
    /// Trough to trough.
    TroughToTrough,
}

impl CycleDef {
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "lo" => Self::Lo,
            "p2p" => Self::PeakToPeak,
            "t2t" => Self::TroughToTrough,
            _ => return None,
        })
    }
}

/// Cycle number (1, 2, …) of every sample, 0 for samples outside a complete cycle, as
/// `select_cycles` assigns them:
///
/// 1. the position is smoothed by `filtfilt(butter(2, 0.05), position)`;
/// 2. peaks are `findpeaks(smoothed, nups = ⌊0.25·fs/f_cycle⌋ − 1)`;
/// 3. split points (1-based sample numbers, as workloopR counts): `p2p` the peaks; `t2t` the
///    troughs before each peak and the end of the last fall; `lo` the rounded midpoints
///    (R's `round`: halves to even) of each trough and its peak, with the first trough and
///    the last peak as the first and last points;
/// 4. the samples up to the first split point are cycle 0, those after each split point up
///    to the next are the next cycle, and the last stretch (after the last split point) is
///    cycle 0 again.
pub fn cycles(
    position_mm: &[f64],
    sample_rate_hz: f64,
    cycle_frequency_hz: f64,
    def: CycleDef,
) -> Result<Vec<usize>, AnalysisError> {
    if !(cycle_frequency_hz > 0.0 && cycle_frequency_hz.is_finite()) {
        return Err(AnalysisError::input(
            "cycle frequency",
            format!("{cycle_frequency_hz} Hz must be finite and > 0"),
        ));
    }
    let n = position_mm.len();
    let smooth = butter2(0.05)
        .expect("0.05 is inside (0, 1)")
        .filtfilt(position_mm);
    // a length that does not move is no work loop, at any level: the filter's rounding
    // ripple on a constant 2 mm found "cycles" of zero work (issue 37 item 10). Moving means
    // a smoothed range above ten times the channel's sample noise and above 1e-9 of its level
    let (lo, hi) = smooth
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let noise = crate::metrics::sample_noise(position_mm);
    let level = lo.abs().max(hi.abs()).max(1.0);
    if !(hi - lo > 10.0 * noise && hi - lo > 1e-9 * level) {
        return Err(AnalysisError::input(
            "position",
            "no cyclic length change: this looks like an isometric recording",
        ));
    }
    let q = ((0.25 * sample_rate_hz / cycle_frequency_hz).floor() - 1.0).max(1.0) as usize;
    let peaks = findpeaks(&smooth, q, q);
    if peaks.is_empty() {
        return Err(AnalysisError::input(
            "position",
            "no cyclic length change: this looks like an isometric recording",
        ));
    }
    // split points as workloopR's 1-based row numbers
    let one = |i: usize| i + 1;
    let mut splits: Vec<usize> = vec![0];
    match def {
        CycleDef::PeakToPeak => splits.extend(peaks.iter().map(|p| one(p.peak))),
        CycleDef::TroughToTrough => {
            splits.extend(peaks.iter().map(|p| one(p.start)));
            splits.push(one(peaks[peaks.len() - 1].end));
        }
        CycleDef::Lo => {
            let mut s: Vec<usize> = peaks
                .iter()
                .map(|p| ((one(p.start) + one(p.peak)) as f64 / 2.0).round_ties_even() as usize)
                .collect();
            s[0] = one(peaks[0].start);
            let last = s.len() - 1;
            s[last] = one(peaks[last].peak);
            splits.extend(s);
        }
    }
    splits.push(n);
    let mut label = vec![0usize; n];
    let mut cycle = 0usize;
    for w in splits.windows(2) {
        for l in label.iter_mut().take(w[1].min(n)).skip(w[0].min(n)) {
            *l = cycle;
        }
        cycle += 1;
    }
    // the last stretch is not a complete cycle
    let last = cycle - 1;
    for l in label.iter_mut() {
        if *l == last {
            *l = 0;
        }
    }
    Ok(label)
}

/// One analysed cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// Cycle number as [`cycles`] numbers it.
    pub number: usize,
    /// Sample indices (0-based) of the cycle, `first..first + len`.
    pub first: usize,
    /// Net work over the cycle, J: `−∮ F dL` (the trapezoid rule over the cycle's samples,
    /// with L in m and F in N): positive when the muscle does work on the lever.
    pub work_j: f64,
    /// Net power, W: the mean of the instantaneous power over the cycle's samples but its
    /// first.
    pub net_power_w: f64,
    /// Per sample: velocity (m/s), `(L[i] − L[i−1])·fs/1000·sign`, NaN at the cycle's first
    /// sample; the same filtered by `filtfilt(butter(2, 0.05))` over the cycle's samples but
    /// the first; instantaneous power `F·v_filtered/1000` (W); percent of the cycle.
    pub velocity_m_per_s: Vec<f64>,
    pub filtered_velocity_m_per_s: Vec<f64>,
    pub power_w: Vec<f64>,
    pub percent_of_cycle: Vec<f64>,
}

/// `analyze_workloop` on the cycles `keep` (cycle numbers of [`cycles`]): per cycle the work,
/// net power and per-sample velocity and power. `velocity_sign` is workloopR's `M`
/// (−1 by default: shortening positive when position grows with lengthening).
pub fn analyze(
    position_mm: &[f64],
    force_mn: &[f64],
    labels: &[usize],
    keep: &[usize],
    sample_rate_hz: f64,
    velocity_sign: f64,
) -> Result<Vec<Cycle>, AnalysisError> {
    if position_mm.len() != force_mn.len() || labels.len() != force_mn.len() {
        return Err(AnalysisError::input(
            "recording",
            "position, force and cycle labels differ in length",
        ));
    }
    // the direction of the position axis, no more: 2 would double every velocity and power,
    // NaN made them null (issue 37 item 11)
    if velocity_sign != 1.0 && velocity_sign != -1.0 {
        return Err(AnalysisError::input(
            "velocity sign",
            format!("{velocity_sign}: must be -1 (shortening positive as position falls, workloopR's default) or 1"),
        ));
    }
    let total = labels.iter().copied().max().unwrap_or(0);
    if let Some(&bad) = keep.iter().find(|&&c| c == 0 || c > total) {
        return Err(AnalysisError::input(
            "cycles",
            format!("cycle {bad} does not exist: the recording has complete cycles 1 to {total}"),
        ));
    }
    let bw = butter2(0.05).expect("0.05 is inside (0, 1)");
    let mut out = Vec::new();
    let mut kept: Vec<usize> = keep.to_vec();
    kept.sort_unstable();
    kept.dedup();
    for &c in &kept {
        let idx: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        let (first, m) = (idx[0], idx.len());
        let l = &position_mm[first..first + m];
        let f = &force_mn[first..first + m];
        let work_j = -0.5
            * (1..m)
                .map(|i| (l[i] - l[i - 1]) / 1000.0 * (f[i] + f[i - 1]) / 1000.0)
                .sum::<f64>();
        let mut v = vec![f64::NAN; m];
        for i in 1..m {
            v[i] = (l[i] - l[i - 1]) * sample_rate_hz / 1000.0 * velocity_sign;
        }
        let mut fv = vec![f64::NAN; m];
        if m > 1 {
            fv[1..].copy_from_slice(&bw.filtfilt(&v[1..]));
        }
        let p: Vec<f64> = (0..m).map(|i| f[i] * fv[i] / 1000.0).collect();
        let net_power_w = if m > 1 {
            p[1..].iter().sum::<f64>() / (m - 1) as f64
        } else {
            f64::NAN
        };
        let percent_of_cycle = (0..m)
            .map(|i| {
                if m > 1 {
                    100.0 * i as f64 / (m - 1) as f64
                } else {
                    0.0
                }
            })
            .collect();
        out.push(Cycle {
            number: c,
            first,
            work_j,
            net_power_w,
            velocity_m_per_s: v,
            filtered_velocity_m_per_s: fv,
            power_w: p,
            percent_of_cycle,
        });
    }
    Ok(out)
}

/// workloopR's `time_correct`: the linear drift between the first and the last trial
/// (`values[last] − values[0]` over `times[last] − times[0]`) removed from every trial, at
/// its time. `times` are the trials' times (workloopR uses the files' modification times).
pub fn time_correct(values: &[f64], times: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n < 2 || times.len() != n || times[n - 1] == times[0] {
        return values.to_vec();
    }
    let rate = (values[n - 1] - values[0]) / (times[n - 1] - times[0]);
    values
        .iter()
        .zip(times)
        .map(|(v, t)| v - rate * (t - times[0]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// x = A sin(2πft), F = F0 + B cos(2πft): −∮F dx = −πAB (mm·mN = 1e-6 J), and the mean
    /// of F·v with v = −dx/dt is −πABf (the work per cycle times the cycle frequency).
    #[test]
    fn a_sine_and_a_known_force_give_the_known_work_and_power() {
        let (fs, f, a, b, f0) = (10_000.0, 10.0, 1.5, 40.0, 200.0);
        let n = 8000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let x: Vec<f64> = t.iter().map(|t| a * (2.0 * PI * f * t).sin()).collect();
        let force: Vec<f64> = t
            .iter()
            .map(|t| f0 + b * (2.0 * PI * f * t).cos())
            .collect();
        let labels = cycles(&x, fs, f, CycleDef::PeakToPeak).unwrap();
        let total = *labels.iter().max().unwrap();
        assert_eq!(total, 7, "eight crests, seven complete peak-to-peak cycles");
        let res = analyze(&x, &force, &labels, &[2, 3, 4], fs, -1.0).unwrap();
        let work = -PI * a * b * 1e-6;
        for c in &res {
            assert_eq!(c.velocity_m_per_s.len(), 1000, "a cycle is fs/f samples");
            assert!(
                (c.work_j - work).abs() < 1e-4 * work.abs(),
                "{} vs {work}",
                c.work_j
            );
            let power = work * f;
            // the mean over all samples but the first, and the filter's small attenuation
            assert!(
                (c.net_power_w - power).abs() < 2e-3 * power.abs(),
                "{} vs {power}",
                c.net_power_w
            );
            assert_eq!(c.percent_of_cycle[0], 0.0);
            assert_eq!(*c.percent_of_cycle.last().unwrap(), 100.0);
            assert!(c.velocity_m_per_s[0].is_nan() && c.power_w[0].is_nan());
        }
        // in phase with length, force does no net work; what remains is the one-sample gap
        // of workloopR's cycles (a cycle starts one sample after the previous one ends):
        // the work from x_a = x[peak + 1] = A cos(2πf/fs) up to x_b = x[peak] = A:
        // −(F0 (x_b − x_a) + 5 (x_b² − x_a²)) mN·mm ≈ −6.4e-9 J
        let in_phase: Vec<f64> = x.iter().map(|x| f0 + 10.0 * x).collect();
        let res = analyze(&x, &in_phase, &labels, &[3], fs, -1.0).unwrap();
        let (xa, xb) = (a * (2.0 * PI * f / fs).cos(), a);
        let gap = -(f0 * (xb - xa) + 5.0 * (xb * xb - xa * xa)) * 1e-6;
        assert!(
            (res[0].work_j - gap).abs() < 1e-3 * gap.abs(),
            "{} vs {gap}",
            res[0].work_j
        );
        assert!(analyze(&x, &force, &labels, &[8], fs, -1.0).is_err());
        // the position axis's direction, nothing else
        assert!(analyze(&x, &force, &labels, &[3], fs, 1.0).is_ok());
        for bad in [0.0, 2.0, f64::NAN, -0.5] {
            let e = analyze(&x, &force, &labels, &[3], fs, bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains("must be -1"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_length_that_does_not_move_has_no_cycles_at_any_level() {
        for level in [0.0, 2.0, -7.5, 1e4] {
            let x = vec![level; 5000];
            let e = cycles(&x, 10_000.0, 10.0, CycleDef::PeakToPeak).unwrap_err();
            assert!(e.to_string().contains("isometric"), "{level}: {e}");
        }
        // jitter of a held length is not movement either
        let jitter: Vec<f64> = (0..5000)
            .map(|i| 2.0 + if i % 2 == 0 { 1e-3 } else { -1e-3 })
            .collect();
        assert!(cycles(&jitter, 10_000.0, 10.0, CycleDef::PeakToPeak).is_err());
    }

    #[test]
    fn the_three_cycle_definitions_split_where_they_say() {
        let (fs, f) = (1000.0, 5.0);
        let x: Vec<f64> = (0..1000)
            .map(|i| (2.0 * PI * f * i as f64 / fs).sin())
            .collect();
        let count = |l: &[usize], c| l.iter().filter(|&&v| v == c).count();
        let p2p = cycles(&x, fs, f, CycleDef::PeakToPeak).unwrap();
        let t2t = cycles(&x, fs, f, CycleDef::TroughToTrough).unwrap();
        let lo = cycles(&x, fs, f, CycleDef::Lo).unwrap();
        // p2p: the first cycle starts after the first crest (sample 50, row 51)
        let first = p2p.iter().position(|&c| c == 1).unwrap();
        assert!((first as i64 - 51).abs() <= 1, "{first}");
        assert!((count(&p2p, 2) as i64 - 200).abs() <= 1);
        // t2t: cycles start after the troughs; L0: between trough and crest
        let t_first = t2t.iter().position(|&c| c == 1).unwrap();
        let l_first = lo.iter().position(|&c| c == 1).unwrap();
        assert!(t_first < first && first > 0);
        assert!((count(&t2t, 2) as i64 - 200).abs() <= 2);
        assert!((count(&lo, 2) as i64 - 200).abs() <= 2, "{}", count(&lo, 2));
        assert!(l_first < first, "{l_first} {first}");
        // a flat line has no cycles
        let flat = vec![1.0; 1000];
        let e = cycles(&flat, fs, f, CycleDef::Lo).unwrap_err().to_string();
        assert!(e.contains("isometric"), "{e}");
    }

    #[test]
    fn time_correction_removes_the_linear_drift() {
        let v = [10.0, 9.0, 8.5, 7.0];
        let t = [0.0, 100.0, 200.0, 300.0];
        let c = time_correct(&v, &t);
        assert_eq!(c[0], 10.0);
        assert_eq!(c[3], 10.0);
        assert!((c[1] - 10.0).abs() < 1e-12 && (c[2] - 10.5).abs() < 1e-12);
    }
}
