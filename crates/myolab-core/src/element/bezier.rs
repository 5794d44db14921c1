//! Segmented quintic Bézier curves: the curve family of Millard et al. (2013, J Biomech Eng
//! 135:021005, Appendix), as OpenSim builds and evaluates it (`SegmentedQuinticBezierToolkit`,
//! `SmoothSegmentedFunction`, `SmoothSegmentedFunctionFactory`, OpenSim 4.6).
//!
//! ```text
//! segment k:  x(u) = Σ_{i=0..5} C(5,i) uⁱ(1−u)⁵⁻ⁱ X_k,i,   y(u) likewise with Y_k,i,  u ∈ [0, 1]
//! value:      y(x) = y(u*) with x(u*) = x  (x(u) is monotone on every segment)
//! slope:      dy/dx = y'(u*)/x'(u*)
//! outside:    linear extrapolation, y0 + dydx0·(x − x0) left of the first point,
//!             y1 + dydx1·(x − x1) right of the last
//! corner:     two end points with slopes; the two tangent lines meet at (xC, yC); the
//!             control points are P0, P0 + c(C − P0) (twice), P1 + c(C − P1) (twice), P1
//!             with c = 0.1 + 0.8·curviness (`scaleCurviness`)
//! ```
//!
//! OpenSim finds `u*` by Newton iteration from a cubic-spline guess to |x(u) − x| ≤ 100 ε;
//! myolab uses a safeguarded Newton iteration from the linear guess to the same tolerance,
//! so the two agree to rounding.

use crate::ParamError;

/// Control points of one segment: x and y coordinates.
pub type Segment = ([f64; 6], [f64; 6]);

/// `calcQuinticBezierCornerControlPoints`: an elbow from `(x0, y0)` with slope `dydx0` to
/// `(x1, y1)` with slope `dydx1`; `c` is the scaled curviness (0.1..0.9 from
/// [`scale_curviness`]). Errors when the two tangents do not form a C-shaped corner.
pub fn corner(
    (x0, y0, dydx0): (f64, f64, f64),
    (x1, y1, dydx1): (f64, f64, f64),
    c: f64,
) -> Result<Segment, ParamError> {
    if !(0.0..=1.0).contains(&c) {
        return Err(ParamError::new("curviness", c, "must be in [0, 1]"));
    }
    let xc = if (dydx0 - dydx1).abs() > f64::EPSILON.sqrt() {
        (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
    } else {
        (x1 + x0) / 2.0
    };
    let yc = (xc - x1) * dydx1 + y1;
    let d2 = |ax: f64, ay: f64, bx: f64, by: f64| (ax - bx).powi(2) + (ay - by).powi(2);
    let chord = d2(x1, y1, x0, y0);
    if !(chord > d2(xc, yc, x0, y0) && chord > d2(xc, yc, x1, y1)) {
        return Err(ParamError::new(
            "corner",
            xc,
            "the end tangents do not meet between the end points (not a C-shaped corner)",
        ));
    }
    let (x0m, y0m) = (x0 + c * (xc - x0), y0 + c * (yc - y0));
    let (x1m, y1m) = (x1 + c * (xc - x1), y1 + c * (yc - y1));
    Ok(([x0, x0m, x0m, x1m, x1m, x1], [y0, y0m, y0m, y1m, y1m, y1]))
}

/// OpenSim's `scaleCurviness`: a user curviness in [0, 1] to the corner parameter.
pub fn scale_curviness(curviness: f64) -> f64 {
    0.1 + 0.8 * curviness
}

/// Quintic Bernstein polynomial with control values `p` at `u`.
fn bernstein(p: &[f64; 6], u: f64) -> f64 {
    let v = 1.0 - u;
    let (u2, v2) = (u * u, v * v);
    let (u3, v3) = (u2 * u, v2 * v);
    v3 * v2 * p[0]
        + 5.0 * u * v2 * v2 * p[1]
        + 10.0 * u2 * v3 * p[2]
        + 10.0 * u3 * v2 * p[3]
        + 5.0 * u2 * u2 * v * p[4]
        + u3 * u2 * p[5]
}

/// d/du of [`bernstein`]: 5 Σ (p_{i+1} − p_i) B⁴_i(u).
fn bernstein_du(p: &[f64; 6], u: f64) -> f64 {
    let v = 1.0 - u;
    let d: [f64; 5] = std::array::from_fn(|i| p[i + 1] - p[i]);
    5.0 * (v.powi(4) * d[0]
        + 4.0 * u * v.powi(3) * d[1]
        + 6.0 * u * u * v * v * d[2]
        + 4.0 * u.powi(3) * v * d[3]
        + u.powi(4) * d[4])
}

/// A curve of joined quintic Bézier segments with linear extensions at both ends.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentedBezier {
    segments: Vec<Segment>,
    dydx0: f64,
    dydx1: f64,
    /// x(u) and dx/du of each segment at u = i/(TABLE − 1): a bracketed first guess for the
    /// solve (inverse cubic Hermite interpolation, within about 1e-9 of the root, so that
    /// Newton's method needs one step).
    /// Entries: x, 1/x'(u), and 1/(x_{i+1} − x_i) (reciprocals kept, so the guess divides
    /// nothing).
    tables: Vec<[(f64, f64, f64); TABLE]>,
    /// The same polynomials in the power basis (Horner evaluation; OpenSim also evaluates
    /// the expanded form): x(u) = Σ cx_j u^j, y(u) = Σ cy_j u^j.
    power: Vec<([f64; 6], [f64; 6])>,
}

/// Points of each segment's x(u) table.
const TABLE: usize = 65;

/// Bernstein control values of a quintic to power-basis coefficients:
/// `c_j = C(5, j)·Σ_{i≤j} (−1)^{j−i} C(j, i) p_i`.
fn to_power(p: &[f64; 6]) -> [f64; 6] {
    const BINOM: [[f64; 6]; 6] = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 3.0, 3.0, 1.0, 0.0, 0.0],
        [1.0, 4.0, 6.0, 4.0, 1.0, 0.0],
        [1.0, 5.0, 10.0, 10.0, 5.0, 1.0],
    ];
    std::array::from_fn(|j| {
        let s: f64 = (0..=j)
            .map(|i| if (j - i) % 2 == 0 { 1.0 } else { -1.0 } * BINOM[j][i] * p[i])
            .sum();
        BINOM[5][j] * s
    })
}

/// Value and derivative of a power-basis quintic at `u` (Horner).
#[inline]
fn horner(c: &[f64; 6], u: f64) -> (f64, f64) {
    let v = ((((c[5] * u + c[4]) * u + c[3]) * u + c[2]) * u + c[1]) * u + c[0];
    let d = (((5.0 * c[5] * u + 4.0 * c[4]) * u + 3.0 * c[3]) * u + 2.0 * c[2]) * u + c[1];
    (v, d)
}

impl SegmentedBezier {
    /// Segments in increasing x, each joined to the next; `dydx0` and `dydx1` are the slopes
    /// of the linear extensions (OpenSim passes them explicitly).
    pub fn new(segments: Vec<Segment>, dydx0: f64, dydx1: f64) -> Result<Self, ParamError> {
        if segments.is_empty() {
            return Err(ParamError::new("segments", 0.0, "a curve needs a segment"));
        }
        for (k, (x, _)) in segments.iter().enumerate() {
            if x.windows(2).any(|w| w[1] < w[0]) || x[5] <= x[0] {
                return Err(ParamError::new(
                    "segment",
                    k as f64,
                    "control-point x must increase along the segment",
                ));
            }
            if k > 0 && segments[k - 1].0[5] != x[0] {
                return Err(ParamError::new(
                    "segment",
                    k as f64,
                    "must start where the previous one ends",
                ));
            }
        }
        let tables = segments
            .iter()
            .map(|(x, _)| {
                let at = |i: usize| {
                    let u = i as f64 / (TABLE - 1) as f64;
                    (bernstein(x, u), bernstein_du(x, u))
                };
                std::array::from_fn(|i| {
                    let (xi, di) = at(i);
                    let next = if i + 1 < TABLE { at(i + 1).0 } else { xi };
                    let inv = |v: f64| if v > 0.0 { 1.0 / v } else { 0.0 };
                    (xi, inv(di), inv(next - xi))
                })
            })
            .collect();
        let power = segments
            .iter()
            .map(|(x, y)| (to_power(x), to_power(y)))
            .collect();
        Ok(Self {
            segments,
            dydx0,
            dydx1,
            tables,
            power,
        })
    }

    /// The same curve with x and y exchanged (OpenSim builds the inverse force-velocity
    /// curve this way); end slopes become their reciprocals.
    pub fn inverse(&self) -> Result<Self, ParamError> {
        Self::new(
            self.segments.iter().map(|(x, y)| (*y, *x)).collect(),
            1.0 / self.dydx0,
            1.0 / self.dydx1,
        )
    }

    /// Domain of the Bézier part.
    pub fn domain(&self) -> (f64, f64) {
        (
            self.segments[0].0[0],
            self.segments[self.segments.len() - 1].0[5],
        )
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Segment index and parameter `u` at which the curve passes `x` (inside the domain).
    fn locate(&self, x: f64) -> (usize, f64) {
        let k = self
            .segments
            .iter()
            .position(|(sx, _)| x >= sx[0] && x < sx[5])
            .unwrap_or(self.segments.len() - 1);
        let cx = &self.power[k].0;
        let tol = 100.0 * f64::EPSILON;
        // first guess: inverse cubic Hermite interpolation of u(x) in the segment's table
        // (du/dx = 1/x'(u) at the nodes), which also brackets u
        let tab = &self.tables[k];
        let i = tab[1..TABLE - 1].partition_point(|&(xi, _, _)| xi <= x);
        let step = 1.0 / (TABLE - 1) as f64;
        let (mut lo, mut hi) = (i as f64 * step, (i + 1) as f64 * step);
        let ((x0, r0, rspan), (x1, r1, _)) = (tab[i], tab[i + 1]);
        let mut u = if rspan > 0.0 && r0 > 0.0 && r1 > 0.0 {
            let t = (x - x0) * rspan;
            let (t2, t3) = (t * t, t * t * t);
            let h10 = t3 - 2.0 * t2 + t;
            let h01 = -2.0 * t3 + 3.0 * t2;
            let h11 = t3 - t2;
            (lo + h01 * step + (x1 - x0) * (h10 * r0 + h11 * r1)).clamp(lo, hi)
        } else {
            lo
        };
        for _ in 0..100 {
            let (xu, df) = horner(cx, u);
            let f = xu - x;
            if f.abs() <= tol {
                break;
            }
            // x(u) increases: keep the bracket so a flat spot cannot throw Newton out
            if f > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let newton = u - f / df;
            let inside = df > 0.0 && newton > lo && newton < hi;
            u = if inside { newton } else { 0.5 * (lo + hi) };
            // from within 1e-9 a Newton step lands within ~1e-16 (quadratic convergence), so
            // its residual need not be checked (against bisection on every Millard curve at
            // curviness 0, default and 1: millard.rs tests)
            if (inside && f.abs() < 1e-9) || hi - lo <= f64::EPSILON {
                break;
            }
        }
        (k, u)
    }

    /// Value and slope at `x`.
    pub fn eval(&self, x: f64) -> super::Eval {
        let (x0, x1) = self.domain();
        if x < x0 {
            let y0 = self.segments[0].1[0];
            return super::Eval::new(y0 + self.dydx0 * (x - x0), self.dydx0);
        }
        if x > x1 {
            let y1 = self.segments[self.segments.len() - 1].1[5];
            return super::Eval::new(y1 + self.dydx1 * (x - x1), self.dydx1);
        }
        let (k, u) = self.locate(x);
        let (cx, cy) = &self.power[k];
        let (y, dy) = horner(cy, u);
        super::Eval::new(y, dy / horner(cx, u).1)
    }

    /// The `x` at which `α·y(x) + β·x = c`, for `α >= 0`, `β > 0` (the left side then
    /// increases strictly wherever `y` does not decrease, so the root is unique). Solved in
    /// the Bézier parameter of the segment that holds the root, where both terms are
    /// polynomials, so no inner solve for `u(x)` is needed; on the linear extensions in
    /// closed form.
    pub fn solve_affine(&self, alpha: f64, beta: f64, c: f64) -> f64 {
        let n = self.segments.len();
        let g_at = |k: usize, end: usize| {
            let (x, y) = &self.segments[k];
            alpha * y[end] + beta * x[end] - c
        };
        let (x0, y0) = (self.segments[0].0[0], self.segments[0].1[0]);
        if g_at(0, 0) >= 0.0 {
            // α(y0 + d0(x − x0)) + βx = c
            return (c - alpha * (y0 - self.dydx0 * x0)) / (alpha * self.dydx0 + beta);
        }
        let (x1, y1) = (self.segments[n - 1].0[5], self.segments[n - 1].1[5]);
        if g_at(n - 1, 5) <= 0.0 {
            return (c - alpha * (y1 - self.dydx1 * x1)) / (alpha * self.dydx1 + beta);
        }
        let k = (0..n).find(|&k| g_at(k, 5) >= 0.0).unwrap_or(n - 1);
        let (cx, cy) = &self.power[k];
        let (g0, g1) = (g_at(k, 0), g_at(k, 5));
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        let mut u = if g1 > g0 {
            (-g0 / (g1 - g0)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        for _ in 0..100 {
            let (xu, dx) = horner(cx, u);
            let (yu, dy) = horner(cy, u);
            let g = alpha * yu + beta * xu - c;
            if g > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let dg = alpha * dy + beta * dx;
            let newton = u - g / dg;
            let next = if dg > 0.0 && newton >= lo && newton <= hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let done = (next - u).abs() <= 4.0 * f64::EPSILON || hi - lo <= f64::EPSILON;
            u = next;
            if done {
                break;
            }
        }
        horner(cx, u).0
    }

    /// Value at `x` (without the slope's division).
    pub fn value(&self, x: f64) -> f64 {
        let (x0, x1) = self.domain();
        if x < x0 {
            return self.segments[0].1[0] + self.dydx0 * (x - x0);
        }
        if x > x1 {
            return self.segments[self.segments.len() - 1].1[5] + self.dydx1 * (x - x1);
        }
        let (k, u) = self.locate(x);
        horner(&self.power[k].1, u).0
    }
}

impl SegmentedBezier {
    /// Reference value by bisection on the Bernstein form (200 halvings), for tests of the
    /// fast path.
    #[cfg(test)]
    pub(crate) fn value_by_bisection(&self, x: f64) -> f64 {
        let (x0, x1) = self.domain();
        if x < x0 || x > x1 {
            return self.value(x);
        }
        let k = self
            .segments
            .iter()
            .position(|(sx, _)| x >= sx[0] && x < sx[5])
            .unwrap_or(self.segments.len() - 1);
        let (px, py) = &self.segments[k];
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if bernstein(px, mid) < x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        bernstein(py, 0.5 * (lo + hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::testing::check_slope;

    fn elbow() -> SegmentedBezier {
        let a = corner((0.0, 0.0, 0.0), (1.0, 0.5, 1.0), 0.5).unwrap();
        let b = corner((1.0, 0.5, 1.0), (2.0, 2.0, 2.0), 0.5).unwrap();
        SegmentedBezier::new(vec![a, b], 0.0, 2.0).unwrap()
    }

    #[test]
    fn passes_its_end_points_with_their_slopes_and_is_continuous_at_joins() {
        let c = elbow();
        for (x, y, s) in [(0.0, 0.0, 0.0), (1.0, 0.5, 1.0), (2.0, 2.0, 2.0)] {
            let e = c.eval(x);
            assert!(
                (e.value - y).abs() < 1e-13 && (e.slope - s).abs() < 1e-6,
                "{x}: {e:?}"
            );
        }
        let (l, r) = (c.eval(1.0 - 1e-12), c.eval(1.0 + 1e-12));
        assert!((l.value - r.value).abs() < 1e-11 && (l.slope - r.slope).abs() < 1e-5);
        // linear outside
        assert_eq!(c.eval(-1.0).value, 0.0);
        assert!((c.eval(3.0).value - 4.0).abs() < 1e-13);
    }

    #[test]
    fn slope_matches_finite_differences_and_inverse_inverts() {
        let c = elbow();
        let inv = c.inverse().unwrap();
        for k in 1..40 {
            let x = k as f64 * 0.05;
            check_slope(|x| c.eval(x), x, 1e-6, 1e-6);
            let y = c.value(x);
            assert!((inv.value(y) - x).abs() < 1e-12, "{x}");
        }
    }

    #[test]
    fn affine_solve_inverts_the_curve_everywhere() {
        let c = elbow();
        for (alpha, beta) in [(1.0, 0.1), (0.3, 1.0), (0.0, 2.0), (5.0, 1e-3)] {
            for k in -10..=40 {
                let x = k as f64 * 0.07 - 0.5; // across both extensions and both segments
                let target = alpha * c.value(x) + beta * x;
                let got = c.solve_affine(alpha, beta, target);
                assert!(
                    (got - x).abs() <= 1e-11 * (1.0 + x.abs()) / beta.min(1.0),
                    "α {alpha} β {beta}: {got} vs {x}"
                );
            }
        }
    }

    #[test]
    fn refuses_an_s_shaped_corner() {
        // tangents that meet outside the chord
        assert!(corner((0.0, 0.0, 2.0), (1.0, 1.0, 2.5), 0.5).is_err());
    }
}
