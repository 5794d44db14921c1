//! Non-negative least squares: `min ‖A·x − b‖₂` subject to `x ≥ 0`, by the active-set
//! algorithm of Lawson & Hanson (1974, *Solving Least Squares Problems*, ch. 23), the
//! algorithm behind `scipy.optimize.nnls`. The unconstrained subproblems are solved by
//! Householder QR, not the normal equations, because the screening references of Perreault
//! et al. (responses to 10, 20, 30 Hz) are nearly collinear and the normal equations would
//! square their condition number.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum NnlsError {
    #[error("matrix has {rows} rows but the right-hand side has {rhs}")]
    Shape { rows: usize, rhs: usize },
    #[error("no columns")]
    Empty,
    #[error("non-finite value in {what} at index {index}")]
    NonFinite { what: &'static str, index: usize },
}

/// The solution of an NNLS problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Nnls {
    pub x: Vec<f64>,
    /// `‖A·x − b‖₂`
    pub residual_norm: f64,
    /// Outer iterations (columns moved into the passive set).
    pub iterations: usize,
}

/// Solve NNLS for `A` given as columns (`columns[j]` is column `j`, each of length `b.len()`).
pub fn nnls(columns: &[Vec<f64>], b: &[f64]) -> Result<Nnls, NnlsError> {
    let n = columns.len();
    if n == 0 {
        return Err(NnlsError::Empty);
    }
    let m = b.len();
    for c in columns {
        if c.len() != m {
            return Err(NnlsError::Shape {
                rows: c.len(),
                rhs: m,
            });
        }
    }
    for (what, v) in std::iter::once(("b", b)).chain(columns.iter().map(|c| ("A", c.as_slice()))) {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(NnlsError::NonFinite { what, index: i });
        }
    }
    let norm1 = columns
        .iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let tol = 10.0 * f64::EPSILON * norm1 * (m.max(n) as f64);

    let mut x = vec![0.0; n];
    let mut passive = vec![false; n];
    let residual = |x: &[f64]| -> Vec<f64> {
        let mut r = b.to_vec();
        for (j, c) in columns.iter().enumerate() {
            if x[j] != 0.0 {
                for i in 0..m {
                    r[i] -= c[i] * x[j];
                }
            }
        }
        r
    };
    let gradient = |r: &[f64]| -> Vec<f64> {
        columns
            .iter()
            .map(|c| c.iter().zip(r).map(|(a, r)| a * r).sum())
            .collect()
    };
    let mut iterations = 0;
    let max_outer = 3 * n + 10;
    loop {
        let w = gradient(&residual(&x));
        let candidate = (0..n)
            .filter(|&j| !passive[j])
            .max_by(|&i, &j| w[i].total_cmp(&w[j]));
        let Some(t) = candidate else { break };
        if w[t] <= tol || iterations >= max_outer {
            break;
        }
        iterations += 1;
        passive[t] = true;
        loop {
            let idx: Vec<usize> = (0..n).filter(|&j| passive[j]).collect();
            let z_p = least_squares(&idx.iter().map(|&j| &columns[j][..]).collect::<Vec<_>>(), b);
            if idx.iter().zip(&z_p).all(|(_, &z)| z > 0.0) {
                for (k, &j) in idx.iter().enumerate() {
                    x[j] = z_p[k];
                }
                break;
            }
            // step from x towards z until the first passive variable reaches zero
            let mut alpha = f64::INFINITY;
            for (k, &j) in idx.iter().enumerate() {
                if z_p[k] <= 0.0 {
                    let a = x[j] / (x[j] - z_p[k]);
                    alpha = alpha.min(a);
                }
            }
            for (k, &j) in idx.iter().enumerate() {
                x[j] += alpha * (z_p[k] - x[j]);
                if x[j] <= tol {
                    x[j] = 0.0;
                    passive[j] = false;
                }
            }
            if idx.iter().all(|&j| !passive[j]) {
                break;
            }
        }
    }
    let r = residual(&x);
    Ok(Nnls {
        residual_norm: r.iter().map(|v| v * v).sum::<f64>().sqrt(),
        x,
        iterations,
    })
}

/// Unconstrained least squares on the given columns by Householder QR (columns that are
/// numerically dependent get coefficient 0).
fn least_squares(cols: &[&[f64]], b: &[f64]) -> Vec<f64> {
    let (m, k) = (b.len(), cols.len());
    let mut a: Vec<Vec<f64>> = cols.iter().map(|c| c.to_vec()).collect(); // column-major
    let mut y = b.to_vec();
    let mut diag = vec![0.0; k];
    for j in 0..k.min(m) {
        let norm = a[j][j..].iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if a[j][j] > 0.0 { -norm } else { norm };
        let mut v: Vec<f64> = a[j][j..].to_vec();
        v[0] -= alpha;
        let vv: f64 = v.iter().map(|x| x * x).sum();
        if vv == 0.0 {
            diag[j] = alpha;
            continue;
        }
        for col in a.iter_mut().skip(j) {
            let s: f64 = v.iter().zip(&col[j..]).map(|(v, c)| v * c).sum::<f64>() * 2.0 / vv;
            for (c, v) in col[j..].iter_mut().zip(&v) {
                *c -= s * v;
            }
        }
        let s: f64 = v.iter().zip(&y[j..]).map(|(v, c)| v * c).sum::<f64>() * 2.0 / vv;
        for (c, v) in y[j..].iter_mut().zip(&v) {
            *c -= s * v;
        }
        diag[j] = a[j][j];
    }
    let scale = diag.iter().map(|d| d.abs()).fold(0.0, f64::max);
    let mut x = vec![0.0; k];
    for j in (0..k.min(m)).rev() {
        if diag[j].abs() <= 1e-13 * scale {
            continue; // dependent column
        }
        let s: f64 = (j + 1..k).map(|c| a[c][j] * x[c]).sum();
        x[j] = (y[j] - s) / a[j][j];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn cols(rows: &[&[f64]]) -> Vec<Vec<f64>> {
        let n = rows[0].len();
        (0..n)
            .map(|j| rows.iter().map(|r| r[j]).collect())
            .collect()
    }

    /// Exact reference for small n: the best feasible unconstrained solution over all
    /// subsets of columns (the NNLS solution is one of them).
    fn brute_force(c: &[Vec<f64>], b: &[f64]) -> (Vec<f64>, f64) {
        let n = c.len();
        let mut best = (vec![0.0; n], b.iter().map(|v| v * v).sum::<f64>().sqrt());
        for mask in 1u32..(1 << n) {
            let idx: Vec<usize> = (0..n).filter(|j| mask & (1 << j) != 0).collect();
            let z = least_squares(&idx.iter().map(|&j| &c[j][..]).collect::<Vec<_>>(), b);
            if z.iter().any(|&v| v < 0.0) {
                continue;
            }
            let mut x = vec![0.0; n];
            for (k, &j) in idx.iter().enumerate() {
                x[j] = z[k];
            }
            let mut r = b.to_vec();
            for j in 0..n {
                for i in 0..b.len() {
                    r[i] -= c[j][i] * x[j];
                }
            }
            let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm < best.1 - 1e-12 {
                best = (x, norm);
            }
        }
        best
    }

    #[test]
    fn positive_unconstrained_solution_is_returned_unchanged() {
        let c = cols(&[&[1.0, 0.0], &[0.0, 1.0], &[1.0, 1.0]]);
        let s = nnls(&c, &[1.0, 2.0, 3.0]).unwrap();
        assert!((s.x[0] - 1.0).abs() < 1e-12 && (s.x[1] - 2.0).abs() < 1e-12);
        assert!(s.residual_norm < 1e-12);
    }

    #[test]
    fn a_negative_unconstrained_coefficient_is_held_at_zero() {
        // unconstrained LS gives x = (2, −1); NNLS gives x = (b·a1/‖a1‖², 0)
        let c = cols(&[&[1.0, 1.0], &[1.0, 2.0], &[1.0, 3.0]]);
        let b = [1.0, 0.0, -1.0];
        let s = nnls(&c, &b).unwrap();
        // with x2 = 0: x1 = (1+0−1)/3 = 0; with x1 = 0: x2 = (1+0−3)/14 < 0 → x = 0
        assert_eq!(s.x, vec![0.0, 0.0]);
        let b = [3.0, 2.0, 2.0];
        let s = nnls(&c, &b).unwrap();
        let (x, r) = brute_force(&c, &b);
        assert!(
            (s.x[0] - x[0]).abs() < 1e-12 && (s.x[1] - x[1]).abs() < 1e-12,
            "{:?} {x:?}",
            s.x
        );
        assert!((s.residual_norm - r).abs() < 1e-12);
    }

    #[test]
    fn agrees_with_exhaustive_search_and_satisfies_kkt_on_random_problems() {
        for seed in 0..200u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let (m, n) = (rng.gen_range(4..30), rng.gen_range(1..6));
            let c: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..m).map(|_| rng.gen_range(-1.0..1.0)).collect())
                .collect();
            let b: Vec<f64> = (0..m).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let s = nnls(&c, &b).unwrap();
            let (x, r) = brute_force(&c, &b);
            assert!(
                (s.residual_norm - r).abs() < 1e-9,
                "seed {seed}: {} vs {r}",
                s.residual_norm
            );
            for j in 0..n {
                assert!((s.x[j] - x[j]).abs() < 1e-8, "seed {seed} x{j}");
                assert!(s.x[j] >= 0.0);
            }
            // KKT: gradient Aᵀ(b − Ax) ≤ 0 where x = 0, ≈ 0 where x > 0
            let mut res = b.clone();
            for j in 0..n {
                for i in 0..m {
                    res[i] -= c[j][i] * s.x[j];
                }
            }
            for j in 0..n {
                let w: f64 = c[j].iter().zip(&res).map(|(a, r)| a * r).sum();
                if s.x[j] > 0.0 {
                    assert!(w.abs() < 1e-9, "seed {seed}: w{j} = {w}");
                } else {
                    assert!(w < 1e-9, "seed {seed}: w{j} = {w}");
                }
            }
        }
    }

    #[test]
    fn nearly_collinear_references_are_resolved() {
        // three saturating responses that differ by a few per cent, like 10/20/30 Hz forces
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.002).collect();
        let r = |tau: f64, lvl: f64| -> Vec<f64> {
            t.iter().map(|&t| lvl * (1.0 - (-t / tau).exp())).collect()
        };
        let c = vec![r(0.10, 5.0), r(0.09, 9.0), r(0.085, 12.0)];
        let truth = [0.3, 0.0, 0.5];
        let b: Vec<f64> = (0..t.len())
            .map(|i| (0..3).map(|j| truth[j] * c[j][i]).sum())
            .collect();
        let s = nnls(&c, &b).unwrap();
        for j in 0..3 {
            assert!((s.x[j] - truth[j]).abs() < 1e-7, "{:?}", s.x);
        }
    }

    #[test]
    fn bad_shapes_and_values_are_refused() {
        assert_eq!(nnls(&[], &[1.0]), Err(NnlsError::Empty));
        assert!(matches!(
            nnls(&[vec![1.0]], &[1.0, 2.0]),
            Err(NnlsError::Shape { .. })
        ));
        assert!(matches!(
            nnls(&[vec![1.0, f64::NAN]], &[1.0, 2.0]),
            Err(NnlsError::NonFinite {
                what: "A",
                index: 1
            })
        ));
    }
}
