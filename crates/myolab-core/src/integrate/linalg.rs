//! Dense solves for the tiny systems of the implicit integrator.

/// Solve `A x = b` by Gaussian elimination with partial pivoting. Returns `None` when `A`
/// is singular to working precision.
#[allow(clippy::needless_range_loop)] // index form mirrors the textbook elimination
pub fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for col in 0..N {
        let (piv, max) = (col..N)
            .map(|r| (r, a[r][col].abs()))
            .fold((col, -1.0), |m, x| if x.1 > m.1 { x } else { m });
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // also rejects NaN
        if !(max > 0.0) || !max.is_finite() {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..N {
            let f = a[r][col] / a[col][col];
            for c in col..N {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; N];
    for r in (0..N).rev() {
        let mut s = b[r];
        for c in r + 1..N {
            s -= a[r][c] * x[c];
        }
        x[r] = s / a[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    #[test]
    fn solves_with_pivoting() {
        let x = super::solve([[0.0, 2.0], [3.0, 1.0]], [4.0, 5.0]).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15);
        assert!(super::solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
    }
}
