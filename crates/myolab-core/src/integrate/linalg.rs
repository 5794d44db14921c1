//! Dense solves for the tiny systems of the implicit integrator.

/// Solve `A x = b` by Gaussian elimination with partial pivoting ([`Lu`]). Returns `None`
/// when `A` is singular to working precision.
pub fn solve<const N: usize>(a: [[f64; N]; N], b: [f64; N]) -> Option<[f64; N]> {
    Lu::factor(a).map(|lu| lu.solve(&b))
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

/// An LU factorisation with partial pivoting of a small dense matrix, for methods that
/// solve several systems with one matrix per step (the Rosenbrock stages).
#[derive(Debug, Clone, Copy)]
pub struct Lu<const N: usize> {
    lu: [[f64; N]; N],
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factor `A = P·L·U`; `None` when `A` is singular to working precision or not finite.
    #[allow(clippy::needless_range_loop)]
    pub fn factor(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut perm: [usize; N] = std::array::from_fn(|i| i);
        for col in 0..N {
            let (piv, max) = (col..N)
                .map(|r| (r, a[r][col].abs()))
                .fold((col, -1.0), |m, x| if x.1 > m.1 { x } else { m });
            #[allow(clippy::neg_cmp_op_on_partial_ord)] // also rejects NaN
            if !(max > 0.0) || !max.is_finite() {
                return None;
            }
            a.swap(col, piv);
            perm.swap(col, piv);
            for r in col + 1..N {
                let f = a[r][col] / a[col][col];
                a[r][col] = f;
                for c in col + 1..N {
                    a[r][c] -= f * a[col][c];
                }
            }
        }
        Some(Self { lu: a, perm })
    }

    /// Solve `A x = b`.
    #[allow(clippy::needless_range_loop)]
    pub fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let mut x: [f64; N] = std::array::from_fn(|i| b[self.perm[i]]);
        for r in 1..N {
            for c in 0..r {
                x[r] -= self.lu[r][c] * x[c];
            }
        }
        for r in (0..N).rev() {
            for c in r + 1..N {
                x[r] -= self.lu[r][c] * x[c];
            }
            x[r] /= self.lu[r][r];
        }
        x
    }
}

#[cfg(test)]
mod lu_tests {
    use super::Lu;

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        // a zero first pivot; the exact solution (Cramer's rule, det = −27) is (5, 4, 4)/3
        let a = [[0.0, 2.0, 1.0], [3.0, 1.0, -1.0], [1.0, -4.0, 2.0]];
        let b = [4.0, 5.0, -1.0];
        let x = Lu::factor(a).unwrap().solve(&b);
        let exact = [5.0 / 3.0, 4.0 / 3.0, 4.0 / 3.0];
        for i in 0..3 {
            assert!((x[i] - exact[i]).abs() < 1e-14, "{x:?}");
            let r: f64 = (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-14);
        }
        assert!(Lu::factor([[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert!(Lu::factor([[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
    }
}
