//! What the recordings say before any fit: the part of each recording the fit compares, and
//! the isometric recordings' peak forces against their lengths (where the curve's vertex is,
//! how much the peaks change), from which characterize starts the length offset and decides
//! the force-length stage.

use super::median_length;
use crate::muscle::MuscleRecording;

/// The isometric recordings' peaks against their lengths (recorded mm), by length: the
/// peak force above rest of each recording, the largest at each length (recordings within
/// 1 % of the lengths' spread are one length: a shorter train at the same length peaks
/// lower). `None` where the recordings lie at one length.
pub(super) fn isometric_peaks(isometric: &[&MuscleRecording]) -> Option<Vec<(f64, f64)>> {
    let mut points: Vec<(f64, f64)> = isometric
        .iter()
        .map(|r| {
            let peak = r
                .developed_n()
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            (median_length(r), peak)
        })
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let spread = points.last()?.0 - points.first()?.0;
    if !(spread > 0.0) {
        return None;
    }
    let mut at: Vec<(f64, f64)> = Vec::new();
    for (l, f) in points {
        match at.last_mut() {
            Some(last) if l - last.0 <= 0.01 * spread => last.1 = last.1.max(f),
            _ => at.push((l, f)),
        }
    }
    Some(at)
}

/// How much the isometric peaks change across their lengths ([`isometric_peaks`]), as a
/// fraction of the largest: `(max − min) / max`, 0 at one length.
pub(super) fn peak_variation(isometric: &[&MuscleRecording]) -> f64 {
    let Some(at) = isometric_peaks(isometric) else {
        return 0.0;
    };
    let (lo, hi) = at
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    if hi > 0.0 {
        (hi - lo) / hi
    } else {
        0.0
    }
}

/// The change of the isometric peaks across their lengths ([`peak_variation`]) from which
/// three or more lengths determine the force-length width whatever their spread.
pub(super) const FL_PEAK_VARIATION: f64 = 0.2;

/// The force-length curve the isometric recordings trace (their lengths in recorded mm):
/// their peaks by length ([`isometric_peaks`]) and the parabola `F = c₀ + c₁L + c₂L²`
/// through those by least squares. `Some(vertex_mm)`, the length of its peak, where three
/// or more lengths give a parabola that opens downwards with a positive peak; `None`
/// otherwise. The parabola is a start, not the model's curve: a lab's isometric
/// trials often cover one limb only (rat 1's four lengths rise throughout), where its
/// vertex is an extrapolation.
pub(super) fn isometric_peak_curve(isometric: &[&MuscleRecording]) -> Option<f64> {
    let at = isometric_peaks(isometric)?;
    if at.len() < 3 {
        return None;
    }
    let spread = at.last()?.0 - at.first()?.0;
    // centred and scaled, so that the normal equations stay well conditioned at any length
    let mean = at.iter().map(|p| p.0).sum::<f64>() / at.len() as f64;
    let x: Vec<f64> = at.iter().map(|p| (p.0 - mean) / spread).collect();
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (xi, (_, f)) in x.iter().zip(&at) {
        let phi = [1.0, *xi, xi * xi];
        for i in 0..3 {
            b[i] += phi[i] * f;
            for j in 0..3 {
                a[i][j] += phi[i] * phi[j];
            }
        }
    }
    let c = myolab_core::integrate::linalg::solve(a, b)?;
    if !(c[2] < 0.0) {
        return None;
    }
    let xv = -c[1] / (2.0 * c[2]);
    let peak = c[0] + c[1] * xv + c[2] * xv * xv;
    if !(peak > 0.0) {
        return None;
    }
    let vertex = mean + xv * spread;
    vertex.is_finite().then_some(vertex)
}

/// How long before its first stimulus a recording's fitted part starts (s): its rest, over
/// which the force above rest is measured, in the recording and in the model alike.
pub(super) const FIT_REST_S: f64 = 0.2;
/// The fitted part ends this long (s) after the force above rest has fallen below
/// [`FIT_RELAXED`] of its peak, after the last stimulus.
pub(super) const FIT_TAIL_S: f64 = 0.2;
pub(super) const FIT_RELAXED: f64 = 0.01;

/// The part of a recording under length control that the fit compares: from
/// [`FIT_REST_S`] before its first stimulus to [`FIT_TAIL_S`] after it has relaxed (its
/// force above rest below [`FIT_RELAXED`] of its peak after the last stimulus's end), with
/// its rest (baseline, rest samples) measured again over the part's samples before the
/// first stimulus. What lies outside is a muscle at rest at a held length, which adds one
/// number (its passive force, part of the baseline) at the cost of simulating it: rat 1's
/// isometric trials are 2 s long for a 0.1 s train. A recording without stimuli, on an
/// isotonic lever (whose set length is measured over all of its rest), or whose part would
/// be more than half of it, is kept whole.
pub(super) fn fitted_part(r: &MuscleRecording) -> MuscleRecording {
    let (Some(&first), None) = (r.stimuli_s.first(), r.lever) else {
        return r.clone();
    };
    let last_end = r.pulses().last().map_or(first, |p| p.1);
    let dev = r.developed_n();
    let peak = r
        .time_s
        .iter()
        .zip(&dev)
        .filter(|(t, _)| **t >= first)
        .map(|(_, f)| *f)
        .fold(0.0_f64, f64::max);
    let i0 = r
        .time_s
        .iter()
        .position(|t| *t >= first - FIT_REST_S)
        .unwrap_or(0);
    let relaxed = r
        .time_s
        .iter()
        .zip(&dev)
        .position(|(t, f)| *t > last_end && *f < FIT_RELAXED * peak)
        .map(|i| r.time_s[i] + FIT_TAIL_S);
    let i1 = relaxed
        .and_then(|t_end| r.time_s.iter().position(|t| *t > t_end))
        .unwrap_or(r.time_s.len());
    let rest = r.time_s[i0..i1].iter().filter(|t| **t < first).count();
    // the part is for speed: where it would keep more than half of the recording, the
    // whole is fitted (with 5 % and 0.1 s, a short simulated twitch lost half of its
    // samples, all at rest, and its fit took another of its valleys)
    if rest == 0 || i1 <= i0 + rest || 2 * (i1 - i0) > r.time_s.len() {
        return r.clone();
    }
    let mut p = r.clone();
    p.time_s = r.time_s[i0..i1].to_vec();
    p.length_mm = r.length_mm[i0..i1].to_vec();
    p.force_n = r.force_n[i0..i1].to_vec();
    p.rest_samples = rest;
    p.baseline_n = p.force_n[..rest].iter().sum::<f64>() / rest as f64;
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::Kind;

    /// An isometric recording at `length_mm` whose force above rest rises to `peak_n`
    /// during a 0.1 s train at 0.5 s and relaxes with 30 ms, at 1 kHz over 1.5 s.
    fn isometric(length_mm: f64, peak_n: f64) -> MuscleRecording {
        let time_s: Vec<f64> = (0..1500).map(|k| k as f64 * 1e-3).collect();
        let force_n = time_s
            .iter()
            .map(|&t| {
                0.2 + if t < 0.5 {
                    0.0
                } else if t < 0.6 {
                    peak_n * (1.0 - (-(t - 0.5) / 0.02).exp())
                } else {
                    peak_n * (1.0 - (-0.1 / 0.02_f64).exp()) * (-(t - 0.6) / 0.03).exp()
                }
            })
            .collect();
        MuscleRecording {
            path: format!("isom-{length_mm}.csv").into(),
            length_mm: vec![length_mm; time_s.len()],
            force_n,
            stimuli_s: (0..10).map(|k| 0.5 + 0.01 * k as f64).collect(),
            stimulus_ends_s: vec![],
            baseline_n: 0.2,
            rest_samples: 500,
            kind: Kind::Tetanus,
            lever: None,
            warnings: vec![],
            time_s,
        }
    }

    #[test]
    fn the_isometric_peaks_give_the_curves_vertex_and_their_variation() {
        // peaks on F = 10·(1 − ((L − 47)/8)²)
        let f = |l: f64| 10.0 * (1.0 - ((l - 47.0) / 8.0_f64).powi(2));
        let mut rs: Vec<MuscleRecording> = [40.5, 42.5, 44.5, 46.5]
            .map(|l| isometric(l, f(l)))
            .to_vec();
        // a shorter train at one length peaks lower and is not the curve
        rs.push(isometric(42.5, 0.5 * f(42.5)));
        let refs: Vec<&MuscleRecording> = rs.iter().collect();
        let vertex = isometric_peak_curve(&refs).unwrap();
        // the peaks are the curve's to 0.7 % (the rise stops at 99.3 % of them)
        assert!((vertex - 47.0).abs() < 0.05, "{vertex}");
        // they double across the lengths (3.87 to 9.86 N at the longest)
        assert!((peak_variation(&refs) - (1.0 - f(40.5) / f(46.5))).abs() < 0.01);
        // two lengths, or a curve that opens upwards, give none
        assert!(isometric_peak_curve(&refs[..2]).is_none());
        let up: Vec<MuscleRecording> = [40.0, 42.0, 44.0]
            .map(|l| isometric(l, 1.0 + (l - 42.0).powi(2)))
            .to_vec();
        assert!(isometric_peak_curve(&up.iter().collect::<Vec<_>>()).is_none());
    }

    #[test]
    fn the_fitted_part_runs_from_rest_before_the_train_to_its_relaxation() {
        let r = isometric(44.0, 10.0);
        let p = fitted_part(&r);
        // 0.2 s of rest before the train at 0.5 s
        assert_eq!(p.time_s[0], 0.3);
        assert_eq!(p.rest_samples, 200);
        assert!((p.baseline_n - 0.2).abs() < 1e-12);
        // relaxed below 1 % of the peak (9.93 N) at 0.6 + 0.03·ln(100) = 0.738 s, then 0.2 s
        let end = *p.time_s.last().unwrap();
        assert!((end - 0.938).abs() < 2e-3, "{end}");
        assert_eq!(p.time_s.len(), p.force_n.len());
        assert_eq!(p.time_s.len(), p.length_mm.len());
        // without stimuli, whole
        let mut passive = r.clone();
        passive.stimuli_s.clear();
        assert_eq!(fitted_part(&passive).time_s.len(), r.time_s.len());
    }
}
