//! Convergence orders measured on problems with closed-form solutions.

use super::*;

/// `y' = −2t·y`, `y(0) = 1`: `y = exp(−t²)`. Non-autonomous, smooth.
struct Gaussian;
impl OdeSystem<1> for Gaussian {
    fn rhs(&mut self, t: f64, y: &[f64; 1]) -> [f64; 1] {
        [-2.0 * t * y[0]]
    }
}

/// Harmonic oscillator `x'' = −x`: `x = cos t`, `v = −sin t`.
struct Harmonic;
impl OdeSystem<2> for Harmonic {
    fn rhs(&mut self, _t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -y[0]]
    }
}

/// Prothero-Robinson: `y' = λ(y − g(t)) + g'(t)`, `g = sin t`, `λ = −1e6`: solution `sin t`.
/// Stiffness ratio 1e6: explicit methods explode at h = 1 ms.
struct ProtheroRobinson;
impl OdeSystem<1> for ProtheroRobinson {
    fn rhs(&mut self, t: f64, y: &[f64; 1]) -> [f64; 1] {
        [-1e6 * (y[0] - t.sin()) + t.cos()]
    }
}

fn error_at_1<I: Integrator<1>>(mut make: impl FnMut(f64) -> I, h: f64) -> f64 {
    let mut y = [1.0];
    let mut integ = make(h);
    integ.advance(&mut Gaussian, 0.0, 1.0, &mut y).unwrap();
    (y[0] - (-1.0f64).exp()).abs()
}

fn order<I: Integrator<1>>(mut make: impl FnMut(f64) -> I) -> f64 {
    let e1 = error_at_1(&mut make, 0.05);
    let e2 = error_at_1(&mut make, 0.025);
    (e1 / e2).log2()
}

#[test]
fn rk4_converges_with_order_four() {
    let p = order(|h| Rk4::new(h).unwrap());
    assert!((p - 4.0).abs() < 0.15, "measured order {p}");
}

#[test]
fn heun_converges_with_order_two() {
    let p = order(|h| Heun::new(h).unwrap());
    assert!((p - 2.0).abs() < 0.15, "measured order {p}");
}

#[test]
fn sdirk2_converges_with_order_two() {
    let p = order(|h| Sdirk2::new(h, 1e-12).unwrap());
    assert!((p - 2.0).abs() < 0.15, "measured order {p}");
}

#[test]
fn dormand_prince_meets_its_tolerance_and_converges() {
    let mut y = [1.0, 0.0];
    let mut dp = DormandPrince::new(1e-9, 1e-12, 1.0).unwrap();
    for k in 0..10 {
        dp.advance(&mut Harmonic, k as f64, (k + 1) as f64, &mut y)
            .unwrap();
    }
    let err = ((y[0] - 10f64.cos()).powi(2) + (y[1] + 10f64.sin()).powi(2)).sqrt();
    assert!(err < 1e-7, "error {err}");
    let loose = {
        let mut y = [1.0, 0.0];
        let mut dp = DormandPrince::new(1e-5, 1e-8, 1.0).unwrap();
        for k in 0..10 {
            dp.advance(&mut Harmonic, k as f64, (k + 1) as f64, &mut y)
                .unwrap();
        }
        ((y[0] - 10f64.cos()).powi(2) + (y[1] + 10f64.sin()).powi(2)).sqrt()
    };
    assert!(
        loose > err * 10.0,
        "tighter tolerance must reduce the error"
    );
}

#[test]
fn sdirk2_is_stable_where_rk4_explodes() {
    let mut y = [0.0];
    let mut s = Sdirk2::new(1e-3, 1e-12).unwrap();
    s.advance(&mut ProtheroRobinson, 0.0, 1.0, &mut y).unwrap();
    assert!((y[0] - 1f64.sin()).abs() < 1e-6, "SDIRK2 {y:?}");
    let mut y = [0.0];
    let mut r = Rk4::new(1e-3).unwrap();
    assert!(r.advance(&mut ProtheroRobinson, 0.0, 1.0, &mut y).is_err());
}

#[test]
fn output_interval_is_covered_by_whole_steps() {
    assert_eq!(substeps(0.0, 1e-3, 1e-3), (1, 1e-3));
    assert_eq!(substeps(0.0, 1e-3, 2.5e-4).0, 4);
    assert_eq!(substeps(0.0, 1e-3, 3e-4).0, 4);
}

#[test]
fn dense_output_samples_meet_the_tolerance_between_steps() {
    let times: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
    let mut dp = DormandPrince::new(1e-9, 1e-12, 1.0).unwrap();
    let mut worst: f64 = 0.0;
    let mut seen = 0;
    let y = dp
        .sample(&mut Harmonic, 0.0, [1.0, 0.0], &times, |k, t, y| {
            assert_eq!(t, times[k]);
            assert_eq!(k, seen);
            seen += 1;
            worst = worst
                .max((y[0] - t.cos()).abs())
                .max((y[1] + t.sin()).abs());
        })
        .unwrap();
    assert_eq!(seen, times.len());
    assert!(worst < 1e-7, "dense output error {worst}");
    assert!((y[0] - 10f64.cos()).abs() < 1e-7);
    // far fewer steps than samples: the samples come from the continuous extension
    let st = <DormandPrince as Integrator<2>>::stats(&dp);
    assert!(3 * st.steps < times.len() as u64, "{st:?}");
    assert_eq!(st.rhs_evaluations, 1 + 6 * (st.steps + st.rejected_steps));
}

#[test]
fn dense_output_is_fourth_order_inside_a_step() {
    // one step of size h, sampled at its middle: the interpolant's error falls as h^5
    let mid_error = |h: f64| {
        let mut dp = DormandPrince::new(1e3, 1e3, h).unwrap(); // tolerances loose: one step
        let mut e = 0.0;
        dp.sample(&mut Harmonic, 0.0, [1.0, 0.0], &[0.5 * h, h], |k, t, y| {
            if k == 0 {
                e = (y[0] - t.cos()).abs() + (y[1] + t.sin()).abs();
            }
        })
        .unwrap();
        e
    };
    let p = (mid_error(0.4) / mid_error(0.2)).log2();
    assert!((p - 5.0).abs() < 0.3, "local order of the dense output {p}");
}

#[test]
fn rodas3_converges_with_order_three() {
    // its error constants make the order approach 3 from below (2.3 between h = 0.05 and
    // 0.025, 2.73, 2.88, 2.94 on halving): measured where it is asymptotic
    let e1 = error_at_1(|h| Rodas3::fixed(h).unwrap(), 1.0 / 160.0);
    let e2 = error_at_1(|h| Rodas3::fixed(h).unwrap(), 1.0 / 320.0);
    let p = (e1 / e2).log2();
    assert!((p - 3.0).abs() < 0.1, "measured order {p}");
}

/// The error of RODAS3 at fixed step `h` on Prothero-Robinson at t = 1.
fn rodas3_stiff_error(h: f64) -> f64 {
    let mut y = [0.0];
    let mut r = Rodas3::fixed(h).unwrap();
    r.advance(&mut ProtheroRobinson, 0.0, 1.0, &mut y).unwrap();
    (y[0] - 1f64.sin()).abs()
}

#[test]
fn rodas3_is_stable_and_accurate_where_rk4_explodes() {
    // h·|λ| = 1e3 .. 1e5: L-stability damps the fast mode and stiff accuracy keeps the
    // slow solution: the error is O(h/|λ|) in this regime (2.6e-8 at h = 0.1, halving
    // with h), far below the non-stiff error at the same step
    for h in [1e-1, 5e-2, 1e-2, 1e-3] {
        let e = rodas3_stiff_error(h);
        assert!(e < 3e-7 * h / 0.1 + 1e-9, "h = {h}: error {e}");
    }
    let mut y = [0.0];
    assert!(Rk4::new(1e-3)
        .unwrap()
        .advance(&mut ProtheroRobinson, 0.0, 1.0, &mut y)
        .is_err());
}

#[test]
fn rodas3_meets_its_tolerance_adaptively() {
    let run = |rtol: f64| {
        let mut y = [1.0, 0.0];
        let mut r = Rodas3::new(rtol, rtol * 1e-3, 1.0).unwrap();
        for k in 0..10 {
            r.advance(&mut Harmonic, k as f64, (k + 1) as f64, &mut y)
                .unwrap();
        }
        let err = ((y[0] - 10f64.cos()).powi(2) + (y[1] + 10f64.sin()).powi(2)).sqrt();
        (err, <Rodas3 as Integrator<2>>::stats(&r))
    };
    let (tight, st_tight) = run(1e-8);
    let (loose, st_loose) = run(1e-5);
    assert!(tight < 1e-6, "error {tight}");
    assert!(loose > 10.0 * tight, "{loose} vs {tight}");
    assert!(
        st_tight.steps > 3 * st_loose.steps,
        "{st_tight:?} {st_loose:?}"
    );
    // per attempt: f and J together, ∂f/∂t, two more stages (stage 2 reuses f); a
    // rejected attempt reuses the linearisation
    assert_eq!(st_tight.jacobian_evaluations, st_tight.steps);
    assert_eq!(
        st_tight.rhs_evaluations,
        2 * st_tight.steps + 2 * (st_tight.steps + st_tight.rejected_steps)
    );
}

#[test]
fn rodas3_adaptive_steps_are_set_by_accuracy_not_stiffness() {
    // the stiff mode (λ = −1e6) relaxes at once; the slow solution sin t sets the step
    let mut y = [0.0];
    let mut r = Rodas3::new(1e-6, 1e-9, 1.0).unwrap();
    r.advance(&mut ProtheroRobinson, 0.0, 1.0, &mut y).unwrap();
    assert!((y[0] - 1f64.sin()).abs() < 1e-5, "{y:?}");
    let st = <Rodas3 as Integrator<1>>::stats(&r);
    assert!(st.steps < 200, "{st:?}");
}
