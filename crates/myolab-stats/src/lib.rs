//! # myolab-stats
//!
//! The statistics of the population studies (Blümel et al. 2012 used repeated-measures
//! ANOVA and paired and unpaired Student's t-tests): t-tests and a one-way
//! repeated-measures ANOVA with sphericity diagnostics and corrections. Distribution
//! functions come from `statrs`; everything else is written here and tested against scipy
//! and pingouin (`tests/against_scipy.rs`, fixtures made by `scripts/make_fixtures.py`).
//!
//! All p-values are two-sided for t-tests and upper-tail for F and χ², computed from survival
//! functions (no `1 − cdf` cancellation).

// Matrix code indexes like the formulas it implements.
#![allow(clippy::needless_range_loop)]

use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor, StudentsT};
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum StatsError {
    #[error("{what}: {n} values, at least {need} needed")]
    TooFew {
        what: &'static str,
        n: usize,
        need: usize,
    },
    #[error("the samples differ in length ({a} vs {b})")]
    LengthMismatch { a: usize, b: usize },
    #[error("{what}: value {index} is not finite")]
    NonFinite { what: &'static str, index: usize },
    #[error("{what} has zero variance: the statistic is undefined")]
    ZeroVariance { what: &'static str },
    #[error("subject {row} has {len} conditions, the first has {expected}")]
    Ragged {
        row: usize,
        len: usize,
        expected: usize,
    },
}

fn check(what: &'static str, x: &[f64], need: usize) -> Result<(), StatsError> {
    if x.len() < need {
        return Err(StatsError::TooFew {
            what,
            n: x.len(),
            need,
        });
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(StatsError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Mean, sample standard deviation (n − 1), standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub sem: f64,
}

pub fn describe(x: &[f64]) -> Result<Summary, StatsError> {
    check("sample", x, 2)?;
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    Ok(Summary {
        n: x.len(),
        mean,
        sd: var.sqrt(),
        sem: (var / n).sqrt(),
    })
}

/// A t-test result; `p` is two-sided.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TTest {
    pub t: f64,
    pub df: f64,
    pub p: f64,
    /// Mean of `a − b` (paired), `mean(a) − mean(b)` (Welch), or `mean − μ` (one sample).
    pub mean_difference: f64,
}

fn two_sided(t: f64, df: f64) -> f64 {
    let dist = StudentsT::new(0.0, 1.0, df).expect("df > 0 checked by callers");
    (2.0 * dist.sf(t.abs())).min(1.0)
}

/// One-sample t-test of `mean(x) = mu`.
pub fn one_sample_t(x: &[f64], mu: f64) -> Result<TTest, StatsError> {
    let s = describe(x)?;
    if s.sd == 0.0 {
        return Err(StatsError::ZeroVariance { what: "the sample" });
    }
    let t = (s.mean - mu) / s.sem;
    let df = (s.n - 1) as f64;
    Ok(TTest {
        t,
        df,
        p: two_sided(t, df),
        mean_difference: s.mean - mu,
    })
}

/// Paired Student's t-test (`scipy.stats.ttest_rel`): the one-sample test of `a − b`.
pub fn paired_t(a: &[f64], b: &[f64]) -> Result<TTest, StatsError> {
    if a.len() != b.len() {
        return Err(StatsError::LengthMismatch {
            a: a.len(),
            b: b.len(),
        });
    }
    check("first sample", a, 2)?;
    check("second sample", b, 2)?;
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    one_sample_t(&d, 0.0).map_err(|e| match e {
        StatsError::ZeroVariance { .. } => StatsError::ZeroVariance {
            what: "the paired differences",
        },
        other => other,
    })
}

/// Welch's unequal-variance t-test (`scipy.stats.ttest_ind(equal_var=False)`), with the
/// Welch-Satterthwaite degrees of freedom.
pub fn welch_t(a: &[f64], b: &[f64]) -> Result<TTest, StatsError> {
    let (sa, sb) = (describe(a)?, describe(b)?);
    let (va, vb) = (sa.sem * sa.sem, sb.sem * sb.sem);
    if va + vb == 0.0 {
        return Err(StatsError::ZeroVariance {
            what: "both samples",
        });
    }
    let t = (sa.mean - sb.mean) / (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (sa.n - 1) as f64 + vb * vb / (sb.n - 1) as f64);
    Ok(TTest {
        t,
        df,
        p: two_sided(t, df),
        mean_difference: sa.mean - sb.mean,
    })
}

/// One-way repeated-measures ANOVA with sphericity diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RmAnova {
    pub subjects: usize,
    pub conditions: usize,
    pub ss_conditions: f64,
    pub ss_subjects: f64,
    pub ss_error: f64,
    pub df_conditions: f64,
    pub df_error: f64,
    pub f: f64,
    /// Uncorrected p-value.
    pub p: f64,
    /// Greenhouse-Geisser ε and the p-value with both dfs scaled by it.
    pub epsilon_gg: f64,
    pub p_gg: f64,
    /// Huynh-Feldt ε (capped at 1) and its p-value.
    pub epsilon_hf: f64,
    pub p_hf: f64,
    /// Mauchly's test of sphericity: W, χ², df, p (NaN for two conditions, where
    /// sphericity holds trivially and W = 1).
    pub mauchly_w: f64,
    pub mauchly_chi2: f64,
    pub mauchly_df: f64,
    pub mauchly_p: f64,
}

/// `data[i][j]`: subject `i` under condition `j` (complete design, ≥ 2 of each).
///
/// ```text
/// SS_cond = n·Σ_j (M_j − G)²,  SS_subj = k·Σ_i (S_i − G)²,  SS_err = SS_tot − SS_cond − SS_subj
/// F = (SS_cond/(k−1)) / (SS_err/((k−1)(n−1)))
/// S* = double-centred covariance of the conditions (n − 1 denominator)
/// ε_GG = tr(S*)² / ((k−1)·Σ S*²_ij)                                (Greenhouse & Geisser 1959)
/// ε_HF = min(1, (n(k−1)ε_GG − 2) / ((k−1)(n − 1 − (k−1)ε_GG)))   (Huynh & Feldt 1976)
/// W = det(CᵀSC) / (tr(CᵀSC)/(k−1))^(k−1),  C: orthonormal contrasts (Mauchly 1940)
/// χ² = −(n − 1)·f·ln W,  f = 1 − (2d² + d + 2)/(6d(n − 1)),  d = k − 1,  df = d(d + 1)/2 − 1
/// p = P₁ + w₂(P₂ − P₁),  P_m = P(χ²_{df+m'} > χ²) for m' = 0, 4,
/// w₂ = (d + 2)(d − 1)(d − 2)(2d³ + 6d² + 3k + 2) / (288((n − 1)·d·f)²)   (Anderson 2003; R)
/// ```
pub fn rm_anova(data: &[Vec<f64>]) -> Result<RmAnova, StatsError> {
    let n = data.len();
    if n < 2 {
        return Err(StatsError::TooFew {
            what: "subjects",
            n,
            need: 2,
        });
    }
    let k = data[0].len();
    if k < 2 {
        return Err(StatsError::TooFew {
            what: "conditions",
            n: k,
            need: 2,
        });
    }
    for (i, row) in data.iter().enumerate() {
        if row.len() != k {
            return Err(StatsError::Ragged {
                row: i,
                len: row.len(),
                expected: k,
            });
        }
        check("observations", row, k)?;
    }
    let (nf, kf) = (n as f64, k as f64);
    let grand = data.iter().flatten().sum::<f64>() / (nf * kf);
    let cond_means: Vec<f64> = (0..k)
        .map(|j| data.iter().map(|r| r[j]).sum::<f64>() / nf)
        .collect();
    let subj_means: Vec<f64> = data.iter().map(|r| r.iter().sum::<f64>() / kf).collect();
    let ss_total: f64 = data.iter().flatten().map(|v| (v - grand).powi(2)).sum();
    let ss_cond = nf * cond_means.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
    let ss_subj = kf * subj_means.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
    let ss_err = (ss_total - ss_cond - ss_subj).max(0.0);
    let (df1, df2) = (kf - 1.0, (kf - 1.0) * (nf - 1.0));
    if ss_err == 0.0 {
        return Err(StatsError::ZeroVariance {
            what: "the subject × condition residual",
        });
    }
    let f = (ss_cond / df1) / (ss_err / df2);
    let p_of = |eps: f64| {
        FisherSnedecor::new(df1 * eps, df2 * eps)
            .map(|d| d.sf(f))
            .unwrap_or(f64::NAN)
    };

    // covariance of the conditions across subjects
    let mut s = vec![vec![0.0; k]; k];
    for a in 0..k {
        for b in 0..k {
            s[a][b] = data
                .iter()
                .map(|r| (r[a] - cond_means[a]) * (r[b] - cond_means[b]))
                .sum::<f64>()
                / (nf - 1.0);
        }
    }
    let row_mean: Vec<f64> = s.iter().map(|r| r.iter().sum::<f64>() / kf).collect();
    let all_mean = row_mean.iter().sum::<f64>() / kf;
    let mut tr = 0.0;
    let mut sq = 0.0;
    for a in 0..k {
        for b in 0..k {
            let c = s[a][b] - row_mean[a] - row_mean[b] + all_mean;
            sq += c * c;
            if a == b {
                tr += c;
            }
        }
    }
    let d = kf - 1.0;
    let eps_gg = if sq > 0.0 { tr * tr / (d * sq) } else { 1.0 };
    let eps_hf = ((nf * d * eps_gg - 2.0) / (d * (nf - 1.0 - d * eps_gg))).min(1.0);

    // Mauchly: W from the contrast covariance CᵀSC (Helmert contrasts, orthonormal)
    let (w, chi2, mdf, mp) = if k == 2 {
        (1.0, f64::NAN, f64::NAN, f64::NAN)
    } else {
        let dk = k - 1;
        let contrast = |j: usize, i: usize| -> f64 {
            // column j (0-based) of the orthonormal Helmert basis
            let m = (j + 1) as f64;
            let norm = (m * (m + 1.0)).sqrt();
            if i <= j {
                1.0 / norm
            } else if i == j + 1 {
                -m / norm
            } else {
                0.0
            }
        };
        let mut m = vec![vec![0.0; dk]; dk];
        for p in 0..dk {
            for q in 0..dk {
                let mut acc = 0.0;
                for a in 0..k {
                    for b in 0..k {
                        acc += contrast(p, a) * s[a][b] * contrast(q, b);
                    }
                }
                m[p][q] = acc;
            }
        }
        let trace: f64 = (0..dk).map(|i| m[i][i]).sum();
        let det = determinant(m);
        let w = det / (trace / d).powf(d);
        // χ² with Anderson's (2003, §10.7) second-order term, in R's `mauchly.test` form
        // (R, and pingouin after it, write k where Anderson has d in one factor of w2)
        let r = nf - 1.0;
        let fcorr = 1.0 - (2.0 * d * d + d + 2.0) / (6.0 * d * r);
        let chi2 = -r * fcorr * w.ln();
        let df = d * (d + 1.0) / 2.0 - 1.0;
        let w2 =
            (d + 2.0) * (d - 1.0) * (d - 2.0) * (2.0 * d.powi(3) + 6.0 * d * d + 3.0 * kf + 2.0)
                / (288.0 * (r * d * fcorr).powi(2));
        let sf = |dof: f64| ChiSquared::new(dof).map(|c| c.sf(chi2)).unwrap_or(f64::NAN);
        let (p1, p2) = (sf(df), sf(df + 4.0));
        (w, chi2, df, p1 + w2 * (p2 - p1))
    };
    Ok(RmAnova {
        subjects: n,
        conditions: k,
        ss_conditions: ss_cond,
        ss_subjects: ss_subj,
        ss_error: ss_err,
        df_conditions: df1,
        df_error: df2,
        f,
        p: p_of(1.0),
        epsilon_gg: eps_gg,
        p_gg: p_of(eps_gg),
        epsilon_hf: eps_hf,
        p_hf: p_of(eps_hf),
        mauchly_w: w,
        mauchly_chi2: chi2,
        mauchly_df: mdf,
        mauchly_p: mp,
    })
}

/// Determinant by Gaussian elimination with partial pivoting.
fn determinant(mut a: Vec<Vec<f64>>) -> f64 {
    let n = a.len();
    let mut det = 1.0;
    for c in 0..n {
        let piv = (c..n)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .expect("non-empty");
        if a[piv][c] == 0.0 {
            return 0.0;
        }
        if piv != c {
            a.swap(piv, c);
            det = -det;
        }
        det *= a[c][c];
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for j in c..n {
                a[r][j] -= f * a[c][j];
            }
        }
    }
    det
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describe_and_degenerate_inputs() {
        let s = describe(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(s.mean, 2.5);
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(matches!(describe(&[1.0]), Err(StatsError::TooFew { .. })));
        assert!(matches!(
            paired_t(&[1.0, 2.0], &[0.0, 1.0]),
            Err(StatsError::ZeroVariance { .. })
        ));
        assert!(matches!(
            paired_t(&[1.0, 2.0], &[0.0]),
            Err(StatsError::LengthMismatch { .. })
        ));
        assert!(matches!(
            rm_anova(&[vec![1.0, 2.0], vec![1.0]]),
            Err(StatsError::Ragged { row: 1, .. })
        ));
        assert!(matches!(
            welch_t(&[1.0, f64::NAN], &[0.0, 1.0]),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn determinant_by_hand() {
        assert!((determinant(vec![vec![0.0, 2.0], vec![3.0, 1.0]]) + 6.0).abs() < 1e-15);
        assert!(
            (determinant(vec![
                vec![2.0, 0.0, 0.0],
                vec![0.0, 3.0, 0.0],
                vec![1.0, 0.0, 4.0]
            ]) - 24.0)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn two_conditions_rm_anova_equals_paired_t_squared() {
        let a = [5.1, 4.8, 6.0, 5.5, 4.9, 5.7];
        let b = [4.2, 4.9, 5.1, 4.4, 4.6, 5.0];
        let data: Vec<Vec<f64>> = a.iter().zip(&b).map(|(x, y)| vec![*x, *y]).collect();
        let r = rm_anova(&data).unwrap();
        let t = paired_t(&a, &b).unwrap();
        assert!((r.f - t.t * t.t).abs() < 1e-10 * r.f);
        assert!((r.p - t.p).abs() < 1e-12);
        assert_eq!(r.epsilon_gg, 1.0);
    }
}
