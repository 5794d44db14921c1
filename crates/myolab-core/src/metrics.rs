//! Errors between a measured and a predicted trace, over a chosen window.
//!
//! All errors are returned in percent where the name says so.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum MetricError {
    #[error("measured and predicted traces differ in length ({measured} vs {predicted} samples)")]
    LengthMismatch { measured: usize, predicted: usize },
    #[error("the window holds no samples")]
    Empty,
    #[error("the {what} of the measured trace is zero, so the {metric} is undefined")]
    ZeroScale {
        metric: &'static str,
        what: &'static str,
    },
    #[error("sample {index} is not finite")]
    NonFinite { index: usize },
}

fn check(measured: &[f64], predicted: &[f64]) -> Result<(), MetricError> {
    if measured.len() != predicted.len() {
        return Err(MetricError::LengthMismatch {
            measured: measured.len(),
            predicted: predicted.len(),
        });
    }
    if measured.is_empty() {
        return Err(MetricError::Empty);
    }
    if let Some(i) = measured
        .iter()
        .zip(predicted)
        .position(|(a, b)| !a.is_finite() || !b.is_finite())
    {
        return Err(MetricError::NonFinite { index: i });
    }
    Ok(())
}

/// `Σ (measured − predicted)²`, after the common checks.
fn sum_sq_error(measured: &[f64], predicted: &[f64]) -> Result<f64, MetricError> {
    check(measured, predicted)?;
    Ok(measured
        .iter()
        .zip(predicted)
        .map(|(a, b)| (a - b) * (a - b))
        .sum())
}

/// A channel's sample noise from its successive differences: the median of
/// `|x[k+1] − x[k]|` × 1.4826 / √2, the standard deviation of white noise (1.4826 turns a
/// median absolute deviation into an SD, √2 undoes the difference of two samples), robust to
/// the slow movement and the few jumps a recording holds. 0 for fewer than two samples.
pub fn sample_noise(x: &[f64]) -> f64 {
    let mut d: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    d.sort_by(f64::total_cmp);
    let n = d.len();
    let median = match n {
        0 => 0.0,
        _ if n % 2 == 1 => d[n / 2],
        _ => 0.5 * (d[n / 2 - 1] + d[n / 2]),
    };
    median * 1.4826 / std::f64::consts::SQRT_2
}

/// Percent RMS error, eq. 2 of Perreault, Heckman & Sandercock:
/// `100 · sqrt( Σ (F_exp − F_Hill)² / Σ F_exp² )`.
/// Note the normalisation by the mean square of the *measured* force (not its variance):
/// a prediction of zero scores exactly 100 %.
pub fn percent_rms(measured: &[f64], predicted: &[f64]) -> Result<f64, MetricError> {
    let num = sum_sq_error(measured, predicted)?;
    let den: f64 = measured.iter().map(|a| a * a).sum();
    if den == 0.0 {
        return Err(MetricError::ZeroScale {
            metric: "percent RMS error",
            what: "sum of squares",
        });
    }
    Ok(100.0 * (num / den).sqrt())
}

/// Root-mean-square error, in the unit of the traces.
pub fn rmse(measured: &[f64], predicted: &[f64]) -> Result<f64, MetricError> {
    let num = sum_sq_error(measured, predicted)?;
    Ok((num / measured.len() as f64).sqrt())
}

/// Normalised RMS deviation in percent, normalised by the **range of the measured trace**
/// (`max − min`), the normalisation myolab uses for the NRMSD of Blümel et al. (2012):
/// `100 · RMSE / (max(F_exp) − min(F_exp))`.
pub fn nrmsd(measured: &[f64], predicted: &[f64]) -> Result<f64, MetricError> {
    let e = rmse(measured, predicted)?;
    let (lo, hi) = measured
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    if hi - lo == 0.0 {
        return Err(MetricError::ZeroScale {
            metric: "NRMSD",
            what: "range",
        });
    }
    Ok(100.0 * e / (hi - lo))
}

/// Coefficient of determination `1 − SS_res / SS_tot` (dimensionless; may be negative).
pub fn r_squared(measured: &[f64], predicted: &[f64]) -> Result<f64, MetricError> {
    let ss_res = sum_sq_error(measured, predicted)?;
    let mean = measured.iter().sum::<f64>() / measured.len() as f64;
    let ss_tot: f64 = measured.iter().map(|a| (a - mean) * (a - mean)).sum();
    if ss_tot == 0.0 {
        return Err(MetricError::ZeroScale {
            metric: "R²",
            what: "variance",
        });
    }
    Ok(1.0 - ss_res / ss_tot)
}

/// Indices `i` with `start_s <= times[i] <= end_s`.
pub fn window(times: &[f64], start_s: f64, end_s: f64) -> std::ops::Range<usize> {
    let a = times.partition_point(|&t| t < start_s);
    let b = times.partition_point(|&t| t <= end_s);
    a..b.max(a)
}

/// All four metrics over one window.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Scores {
    pub percent_rms: f64,
    pub nrmsd_percent: f64,
    pub rmse: f64,
    pub r_squared: f64,
}

pub fn score(measured: &[f64], predicted: &[f64]) -> Result<Scores, MetricError> {
    Ok(Scores {
        percent_rms: percent_rms(measured, predicted)?,
        nrmsd_percent: nrmsd(measured, predicted)?,
        rmse: rmse(measured, predicted)?,
        r_squared: r_squared(measured, predicted)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_rms_is_eq2() {
        let m = [3.0, 4.0];
        assert_eq!(percent_rms(&m, &[0.0, 0.0]).unwrap(), 100.0);
        assert_eq!(percent_rms(&m, &m).unwrap(), 0.0);
        // sqrt((1 + 4)/(9 + 16)) = sqrt(1/5)
        let e = percent_rms(&m, &[2.0, 6.0]).unwrap();
        assert!((e - 100.0 / 5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn nrmsd_rmse_r2_by_hand() {
        let m = [0.0, 1.0, 2.0, 3.0];
        let p = [0.0, 1.0, 2.0, 5.0];
        assert!((rmse(&m, &p).unwrap() - 1.0).abs() < 1e-15);
        assert!((nrmsd(&m, &p).unwrap() - 100.0 / 3.0).abs() < 1e-12);
        // SS_res = 4, SS_tot = 5
        assert!((r_squared(&m, &p).unwrap() - 0.2).abs() < 1e-15);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert!(matches!(
            nrmsd(&[1.0, 1.0], &[1.0, 2.0]),
            Err(MetricError::ZeroScale { .. })
        ));
        assert!(matches!(
            rmse(&[1.0], &[1.0, 2.0]),
            Err(MetricError::LengthMismatch { .. })
        ));
        assert!(matches!(rmse(&[], &[]), Err(MetricError::Empty)));
        assert!(matches!(
            rmse(&[f64::NAN], &[1.0]),
            Err(MetricError::NonFinite { index: 0 })
        ));
    }

    #[test]
    fn window_is_inclusive() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        assert_eq!(window(&t, 0.1, 0.3), 1..4);
        assert_eq!(window(&t, 0.5, 0.9), 5..5);
    }
}
