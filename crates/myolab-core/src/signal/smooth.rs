//! Smoothing and differentiation of sampled recordings.
//!
//! The activation inversion needs `dF/dt` and the muscle velocity from recordings whose
//! samples carry noise (digitisation, transducer). A plain finite difference amplifies noise
//! by `√2/Δt`; a local polynomial least-squares fit (Savitzky & Golay 1964, Anal Chem
//! 36:1627) over a window of `w` seconds trades bandwidth for noise in a controlled way: for
//! a quadratic, white noise of standard deviation σ leaves a derivative error of about
//! `σ·√12 / (w·√n)` for `n` samples in the window.

use crate::{positive, ParamError};

/// Smoothed values and first derivatives (per second) of a sampled signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothed {
    pub values: Vec<f64>,
    pub derivatives: Vec<f64>,
}

/// Savitzky-Golay smoothing and differentiation on possibly uneven sample times.
///
/// At every sample `t_i`, a polynomial of degree `order` (1-3) is fitted by least squares to
/// the samples with `|t − t_i| ≤ window_s/2`; its value and slope at `t_i` are returned. Near
/// the ends the window is shifted inwards so that it keeps its width (its fit is then
/// evaluated off-centre), which avoids the bias of a shrinking window. A window holding
/// fewer than `order + 2` samples is widened to that many, so `window_s = 0` gives the
/// minimum smoothing the degree allows (for `order = 2`, the three- or four-point
/// polynomial). Times must be strictly increasing and finite.
pub fn savitzky_golay(
    times_s: &[f64],
    values: &[f64],
    window_s: f64,
    order: usize,
) -> Result<Smoothed, ParamError> {
    if !(1..=3).contains(&order) {
        return Err(ParamError::new("order", order as f64, "must be 1, 2 or 3"));
    }
    crate::signal::length::check_samples("signal", times_s, values)?;
    if window_s != 0.0 {
        positive("window_s", window_s)?;
    }
    let n = times_s.len();
    let min_pts = (order + 2).min(n);
    let mut out = Smoothed {
        values: Vec::with_capacity(n),
        derivatives: Vec::with_capacity(n),
    };
    // samples at exactly half a window (in decimal time steps) belong to it
    let half = 0.5 * window_s * (1.0 + 1e-9);
    let full = window_s * (1.0 + 1e-9);
    let (mut lo, mut hi) = (0usize, 0usize); // window [lo, hi)
    for i in 0..n {
        let t = times_s[i];
        // widest window of width `window_s` centred on t, clipped to the record
        while lo < i && t - times_s[lo] > half {
            lo += 1;
        }
        if hi < i + 1 {
            hi = i + 1;
        }
        while hi < n && times_s[hi] - t <= half {
            hi += 1;
        }
        let (mut a, mut b) = (lo, hi);
        // shift inwards at the ends to keep the width
        if a == 0 {
            while b < n && times_s[b] - times_s[0] <= full {
                b += 1;
            }
        }
        if b == n {
            while a > 0 && times_s[n - 1] - times_s[a - 1] <= full {
                a -= 1;
            }
        }
        while b - a < min_pts {
            if a > 0 && (b == n || t - times_s[a - 1] <= times_s[b] - t) {
                a -= 1;
            } else {
                b += 1;
            }
        }
        let (v, d) = local_fit(&times_s[a..b], &values[a..b], t, order);
        out.values.push(v);
        out.derivatives.push(d);
    }
    Ok(out)
}

/// Least-squares polynomial of degree `order` through the points, in the scaled variable
/// `x = (t − t0)/h`; returns its value and derivative at `t0`.
fn local_fit(ts: &[f64], ys: &[f64], t0: f64, order: usize) -> (f64, f64) {
    let h = ts
        .iter()
        .map(|t| (t - t0).abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    let m = order + 1;
    let mut ata = [[0.0; 4]; 4];
    let mut aty = [0.0; 4];
    for (&t, &y) in ts.iter().zip(ys) {
        let x = (t - t0) / h;
        let mut pw = [1.0; 4];
        for k in 1..m {
            pw[k] = pw[k - 1] * x;
        }
        for r in 0..m {
            aty[r] += pw[r] * y;
            for c in 0..m {
                ata[r][c] += pw[r] * pw[c];
            }
        }
    }
    let coef = solve_small(ata, aty, m);
    (coef[0], coef[1] / h)
}

/// Gaussian elimination with partial pivoting on an `m × m` (m ≤ 4) system.
#[allow(clippy::needless_range_loop)]
fn solve_small(mut a: [[f64; 4]; 4], mut b: [f64; 4], m: usize) -> [f64; 4] {
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        b.swap(col, piv);
        let d = a[col][col];
        if d == 0.0 {
            continue;
        }
        for r in col + 1..m {
            let f = a[r][col] / d;
            for c in col..m {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..m).rev() {
        let s: f64 = (r + 1..m).map(|c| a[r][c] * x[c]).sum();
        x[r] = if a[r][r] == 0.0 {
            0.0
        } else {
            (b[r] - s) / a[r][r]
        };
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn polynomials_up_to_the_order_are_reproduced_exactly() {
        let t: Vec<f64> = (0..200)
            .map(|i| i as f64 * 0.01 + 0.003 * (i % 3) as f64)
            .collect();
        let y: Vec<f64> = t.iter().map(|&t| 2.0 - 3.0 * t + 0.5 * t * t).collect();
        let s = savitzky_golay(&t, &y, 0.1, 2).unwrap();
        for i in 0..t.len() {
            assert!((s.values[i] - y[i]).abs() < 1e-9, "value at {i}");
            assert!(
                (s.derivatives[i] - (-3.0 + t[i])).abs() < 1e-8,
                "slope at {i}"
            );
        }
    }

    #[test]
    fn derivative_of_a_sine_converges_at_second_order_in_the_window() {
        // quadratic SG: the bias of the derivative is O(w²)
        let t: Vec<f64> = (0..=2000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&t| (5.0 * t).sin()).collect();
        let err = |w: f64| {
            let s = savitzky_golay(&t, &y, w, 2).unwrap();
            (200..1800)
                .map(|i| (s.derivatives[i] - 5.0 * (5.0 * t[i]).cos()).abs())
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (err(0.08), err(0.04));
        let order = (e1 / e2).log2();
        assert!((order - 2.0).abs() < 0.15, "order {order} ({e1}, {e2})");
    }

    #[test]
    fn noise_on_the_derivative_falls_as_predicted() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let noise = Normal::new(0.0, 0.1).unwrap();
        let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|_| noise.sample(&mut rng)).collect();
        let w = 0.2; // 21 samples
        let s = savitzky_golay(&t, &y, w, 2).unwrap();
        let sd = (s.derivatives.iter().map(|d| d * d).sum::<f64>() / t.len() as f64).sqrt();
        // exact for the quadratic's centred slope: σ / sqrt(Σ t_k²) with t_k = k·Δt
        let sum_t2: f64 = (-10..=10).map(|k| (k as f64 * 0.01).powi(2)).sum();
        let expect = 0.1 / sum_t2.sqrt();
        assert!((sd / expect - 1.0).abs() < 0.05, "{sd} vs {expect}");
    }

    #[test]
    fn bad_inputs_are_refused() {
        assert!(savitzky_golay(&[0.0, 1.0], &[0.0, 1.0], 0.1, 4).is_err());
        assert!(savitzky_golay(&[0.0, 0.0, 1.0], &[0.0, 1.0, 2.0], 0.1, 1).is_err());
        assert!(savitzky_golay(&[0.0, 1.0, 2.0], &[0.0, 1.0], 0.1, 1).is_err());
        assert!(savitzky_golay(&[0.0, 1.0, 2.0], &[0.0, 1.0, 2.0], -1.0, 1).is_err());
    }
}
