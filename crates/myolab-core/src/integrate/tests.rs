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
