//! Scores a lab can compare: the root-mean-square difference between predicted and recorded
//! force as a percentage of a maximal force, over the window of each experiment kind that
//! Reuvers & Kistemaker's accuracy paper uses, and the net work of the recording.
//!
//! Force here is **absolute**, as recorded (converted to N): a model that predicts force
//! above rest (the two-element and four-element muscles of `characterize`) is given the
//! recording's resting baseline back; the van Soest-Hatze model predicts its own passive
//! force.
//!
//! Windows (Reuvers & Kistemaker 2025; a pulse train runs from its first pulse's start to
//! its last pulse's end, [`myolab_core::model::van_soest_hatze::pulse_trains`]):
//! - isometric (twitch, tetanus): the first train's onset to 0.1 s after the last train's
//!   offset;
//! - quick release, ramp, isotonic and work loop: the first train's onset to the last
//!   train's offset;
//! - passive (no stimulus): the whole recording.
//!
//! Each window is clipped to the recording. With these windows the authors' own traces give
//! their published table to its digits (the shared README; `tests/reuvers.rs`).

use crate::muscle::Kind;
use serde::Serialize;

/// The scores of one predicted recording on a lab's scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LabScore {
    /// RMS difference of predicted and recorded absolute force over `window_s`, in % of
    /// `fmax_n`.
    pub rmse_percent_fmax: f64,
    /// The window (s, on the recording's time base).
    pub window_s: [f64; 2],
    /// The force the percentage is of (N): `--fmax-n`, else the model's maximal isometric
    /// force.
    pub fmax_n: f64,
    /// Net work over the whole recording, `−∫F dL` (mJ: N × mm; positive when the muscle
    /// does work on the lever, shortening under force), recorded and predicted.
    pub net_work_recorded_mj: f64,
    pub net_work_predicted_mj: f64,
}

/// The accuracy paper's window for a recording of `kind` with pulse trains `trains`,
/// clipped to `[t0, t1]`.
pub fn window(kind: Kind, trains: &[(f64, f64)], t0: f64, t1: f64) -> [f64; 2] {
    let (Some(first), Some(last)) = (trains.first(), trains.last()) else {
        return [t0, t1];
    };
    let after = if kind.is_isometric() { 0.1 } else { 0.0 };
    [first.0.max(t0), (last.1 + after).min(t1)]
}

/// `−∫F dL` by the trapezoidal rule (mJ for N and mm).
pub fn net_work_mj(force_n: &[f64], length_mm: &[f64]) -> f64 {
    -force_n
        .windows(2)
        .zip(length_mm.windows(2))
        .map(|(f, l)| 0.5 * (f[0] + f[1]) * (l[1] - l[0]))
        .sum::<f64>()
}

/// The scores of a prediction: absolute forces recorded and predicted at `time_s`, the
/// recorded length, the recording's kind and pulse trains, and the scale `fmax_n`. `None`
/// when the window holds no sample.
pub fn lab_score(
    time_s: &[f64],
    length_mm: &[f64],
    recorded_n: &[f64],
    predicted_n: &[f64],
    kind: Kind,
    trains: &[(f64, f64)],
    fmax_n: f64,
) -> Option<LabScore> {
    let (t0, t1) = (*time_s.first()?, *time_s.last()?);
    let w = window(kind, trains, t0, t1);
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..time_s.len() {
        if time_s[k] >= w[0] && time_s[k] <= w[1] {
            sum += (predicted_n[k] - recorded_n[k]).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| LabScore {
        rmse_percent_fmax: (sum / n as f64).sqrt() / fmax_n * 100.0,
        window_s: w,
        fmax_n,
        net_work_recorded_mj: net_work_mj(recorded_n, length_mm),
        net_work_predicted_mj: net_work_mj(predicted_n, length_mm),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_follow_the_accuracy_paper() {
        let trains = [(0.5, 0.6), (1.0, 1.2)];
        let w = window(Kind::Tetanus, &trains, 0.0, 2.0);
        assert!(w[0] == 0.5 && (w[1] - 1.3).abs() < 1e-12, "{w:?}");
        assert_eq!(window(Kind::WorkLoop, &trains, 0.0, 2.0), [0.5, 1.2]);
        assert_eq!(window(Kind::QuickRelease, &trains, 0.0, 2.0), [0.5, 1.2]);
        assert_eq!(window(Kind::Twitch, &[(0.5, 0.51)], 0.0, 0.55), [0.5, 0.55]);
        assert_eq!(window(Kind::Passive, &[], 0.0, 2.0), [0.0, 2.0]);
    }

    #[test]
    fn score_is_rms_over_the_window_in_percent_of_fmax() {
        let t: Vec<f64> = (0..11).map(|k| k as f64 * 0.1).collect();
        let rec = vec![1.0; 11];
        // 0.5 N off inside [0.2, 0.5], 3 N off outside
        let pred: Vec<f64> = t
            .iter()
            .map(|&x| if (0.19..=0.51).contains(&x) { 1.5 } else { 4.0 })
            .collect();
        let l = vec![10.0; 11];
        let s = lab_score(&t, &l, &rec, &pred, Kind::Ramp, &[(0.2, 0.5)], 10.0).unwrap();
        assert!((s.rmse_percent_fmax - 5.0).abs() < 1e-12, "{s:?}");
        assert_eq!(s.net_work_recorded_mj, 0.0);
    }

    #[test]
    fn net_work_of_a_loop_is_its_area() {
        // shortening at 2 N, lengthening at 1 N over 3 mm: 3 mJ net
        let l = [0.0, -3.0, 0.0];
        let f = [2.0, 2.0, 2.0];
        assert_eq!(net_work_mj(&f, &l), 0.0);
        let l = [0.0, -1.5, -3.0, -3.0, -1.5, 0.0];
        let f = [2.0, 2.0, 2.0, 1.0, 1.0, 1.0];
        assert!((net_work_mj(&f, &l) - 3.0).abs() < 1e-12);
    }
}
