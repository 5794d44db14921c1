//! Second-order Butterworth low-pass and zero-phase filtering, as R's `signal` package
//! (a port of Octave's) computes them: `butter(2, W)` and `filtfilt`.

/// Coefficients `(b, a)` of a digital filter `a[0] y[n] = Σ b[k] x[n−k] − Σ_{k≥1} a[k] y[n−k]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    pub b: [f64; 3],
    pub a: [f64; 3],
}

/// `butter(2, w)`: the second-order Butterworth low-pass with cut-off `w` as a fraction of
/// the Nyquist frequency (0 < w < 1), by the bilinear transform with pre-warping
/// (Octave's `butter`: analogue cut-off `Ω = tan(π w / 2)`, poles `Ω·e^{±i3π/4}`). In
/// closed form, with `K = tan(π w / 2)` and `D = 1 + √2 K + K²`:
///
/// ```text
/// b = K²/D · [1, 2, 1],   a = [1, 2(K² − 1)/D, (1 − √2 K + K²)/D]
/// ```
///
/// Returns `None` for `w` outside (0, 1).
pub fn butter2(w: f64) -> Option<Biquad> {
    if !(w > 0.0 && w < 1.0) {
        return None;
    }
    let k = (std::f64::consts::PI * w / 2.0).tan();
    let s2 = std::f64::consts::SQRT_2;
    let d = 1.0 + s2 * k + k * k;
    let g = k * k / d;
    Some(Biquad {
        b: [g, 2.0 * g, g],
        a: [1.0, 2.0 * (k * k - 1.0) / d, (1.0 - s2 * k + k * k) / d],
    })
}

impl Biquad {
    /// R's `filter(b, a, x)`: the direct form from a zero initial state.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let [b0, b1, b2] = self.b;
        let [a0, a1, a2] = self.a;
        let (b0, b1, b2, a1, a2) = (b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0);
        let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
        x.iter()
            .map(|&xn| {
                let yn = b0 * xn + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
                (x2, x1, y2, y1) = (x1, xn, y1, yn);
                yn
            })
            .collect()
    }

    /// R's `signal::filtfilt`: append `2·max(len a, len b)` = 6 zeros, filter forward from
    /// a zero state, reverse, filter again, reverse, and keep the first `len x` values.
    /// (This is not scipy's `filtfilt`, which pads by odd reflection: near the ends the two
    /// differ.)
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let mut padded = x.to_vec();
        padded.extend([0.0; 6]);
        let mut y = self.filter(&padded);
        y.reverse();
        let mut y = self.filter(&y);
        y.reverse();
        y.truncate(x.len());
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_coefficients_have_the_butterworth_response() {
        let f = butter2(0.05).unwrap();
        // scipy.signal.butter(2, 0.05) gives these (a different implementation: poles and
        // zeros through its own bilinear transform)
        let b = [
            0.005542717210280682,
            0.011085434420561363,
            0.005542717210280682,
        ];
        let a = [1.0, -1.7786317778245846, 0.8008026466657073];
        for i in 0..3 {
            assert!((f.b[i] - b[i]).abs() < 1e-15, "b{i} {}", f.b[i]);
            assert!((f.a[i] - a[i]).abs() < 1e-15, "a{i} {}", f.a[i]);
        }
        // and independently: |H(e^{iω})|² = 1 / (1 + (tan(ω/2) / tan(πw/2))⁴), unit DC gain
        for w in [0.05, 0.2, 0.7] {
            let f = butter2(w).unwrap();
            for om in [0.0, 0.01, 0.1, 0.5, 1.0, 2.5] {
                let h = |c: &[f64; 3]| {
                    let (re, im) = (0..3).fold((0.0, 0.0), |(r, i), k| {
                        let ph = -(k as f64) * om;
                        (r + c[k] * ph.cos(), i + c[k] * ph.sin())
                    });
                    re * re + im * im
                };
                let want = 1.0
                    / (1.0 + ((om / 2.0).tan() / (std::f64::consts::PI * w / 2.0).tan()).powi(4));
                let got = h(&f.b) / h(&f.a);
                assert!((got - want).abs() < 1e-12, "w {w} ω {om}: {got} vs {want}");
            }
        }
        assert!(butter2(0.0).is_none() && butter2(1.0).is_none());
    }

    #[test]
    fn filter_and_filtfilt_match_hand_computation() {
        // y[n] = x[n] + 0.5 y[n−1]: impulse response 1, 0.5, 0.25
        let f = Biquad {
            b: [1.0, 0.0, 0.0],
            a: [1.0, -0.5, 0.0],
        };
        assert_eq!(f.filter(&[1.0, 0.0, 0.0]), vec![1.0, 0.5, 0.25]);
        // filtfilt of [1]: forward over [1, 0×6] = 0.5^k, k = 0..6; backward at index 0 is
        // Σ 0.5^k · 0.5^k = Σ 0.25^k for k = 0..6
        let want: f64 = (0..7).map(|k| 0.25f64.powi(k)).sum();
        let got = f.filtfilt(&[1.0]);
        assert_eq!(got.len(), 1);
        assert!((got[0] - want).abs() < 1e-15, "{} vs {want}", got[0]);
        // zero phase: a slow sine passes with no lag in the middle of the record
        let bw = butter2(0.05).unwrap();
        let x: Vec<f64> = (0..2000).map(|i| (i as f64 * 0.002).sin()).collect();
        let y = bw.filtfilt(&x);
        for i in 500..1500 {
            assert!((y[i] - x[i]).abs() < 1e-4, "{i}: {} vs {}", y[i], x[i]);
        }
    }
}
