//! Issue 17: the settings the `*_accurate_*` benchmarks time meet their accuracy, and the next
//! cheaper setting does not (so they are the fastest of their method). The scenarios are the
//! benchmarks' own (`benches/common/scenarios.rs`).

#[path = "../benches/common/scenarios.rs"]
mod scenarios;

use myolab_core::integrate::{DormandPrince, Integrator, Rodas3, Sdirk2};
use myolab_core::model::MuscleModel;
use myolab_core::simulate::simulate;
use scenarios::*;

fn force<const N: usize, M: MuscleModel<N>, I: Integrator<N>>(
    m: &M,
    integ: &mut I,
    act: &myolab_core::activation::ActivationSignal,
    b: &myolab_core::boundary::Boundary,
) -> Vec<f64> {
    let s = simulate(m, integ, &protocol(act, b)).unwrap();
    s.trace.column_starting("force_").unwrap().1.to_vec()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn tight() -> DormandPrince {
    DormandPrince::new(1e-10, 1e-12, 1e-3).unwrap()
}

#[test]
fn cat_accurate_perturbation_is_within_0_01_n_of_the_tight_reference() {
    let (m, act, b) = (cat(), cat_activation(), cat_perturbation());
    let reference = force(&m, &mut tight(), &act, &b);
    let err = max_diff(&force(&m, &mut cat_accurate(), &act, &b), &reference);
    println!("cat, accurate settings: {err:.3e} N");
    assert!(err <= 0.01, "{err} N");
    // twice the tolerance is not accurate
    let coarser = max_diff(
        &force(
            &m,
            &mut DormandPrince::new(2.0 * CAT_ACCURATE_RTOL, 1e-8, 1e-3).unwrap(),
            &act,
            &b,
        ),
        &reference,
    );
    println!("cat, twice the tolerance: {coarser:.3e} N");
    assert!(coarser > 0.01, "{coarser} N");
    // with tabulated curves: the same settings, the same accuracy
    let tab = max_diff(
        &force(&cat_tabulated(), &mut cat_accurate(), &act, &b),
        &reference,
    );
    println!("cat, tabulated curves: {tab:.3e} N");
    assert!(tab <= 0.01, "{tab} N");
}

#[test]
fn stick_insect_accurate_isotonic_is_within_0_01_mn_of_the_tight_reference() {
    let (m, act, b) = (insect(), insect_activation(), insect_isotonic());
    // Dormand-Prince cannot take this model (its D line relaxes in about 1 µs: more than
    // 1e7 steps at rtol 1e-10), so the reference is the L-stable method at 1 µs, shown
    // converged by its 2 µs run
    let reference = force(&m, &mut Sdirk2::new(1e-6, 1e-12).unwrap(), &act, &b);
    let half = force(&m, &mut Sdirk2::new(2e-6, 1e-12).unwrap(), &act, &b);
    assert!(
        max_diff(&reference, &half) < 1e-5,
        "reference not converged"
    );
    let err = max_diff(&force(&m, &mut insect_accurate(), &act, &b), &reference);
    println!("stick insect, accurate settings (RODAS3): {err:.3e} mN");
    assert!(err <= 0.01, "{err} mN");
    let coarser = max_diff(
        &force(
            &m,
            &mut Rodas3::new(2.0 * INSECT_ACCURATE_RTOL, 1e-8, 1e-3).unwrap(),
            &act,
            &b,
        ),
        &reference,
    );
    println!("stick insect, RODAS3 at twice the tolerance: {coarser:.3e} mN");
    assert!(coarser > 0.01, "{coarser} mN");
    // the fastest SDIRK2 setting (its benchmark is the comparison)
    let sdirk = max_diff(
        &force(&m, &mut insect_accurate_sdirk2(), &act, &b),
        &reference,
    );
    println!("stick insect, SDIRK2: {sdirk:.3e} mN");
    assert!(sdirk <= 0.01, "{sdirk} mN");
    let coarser = max_diff(
        &force(
            &m,
            &mut Sdirk2::new(2.0 * INSECT_SDIRK2_STEP_S, 1e-10).unwrap(),
            &act,
            &b,
        ),
        &reference,
    );
    println!("stick insect, SDIRK2 at twice the step: {coarser:.3e} mN");
    assert!(coarser > 0.01, "{coarser} mN");
}

/// RODAS3 on the cat perturbation: its embedded error estimate misses the error where a
/// stimulus pulse starts while the fibre lengthens. There the fibre velocity falls from 104
/// to 60 mm/s within 50 µs (a stiff and strongly nonlinear layer: the Jacobian changes along
/// it, so the step-start linearisation that both the solution and its embedded estimate
/// share is wrong in the same way). At rtol 1e-4 it accepts 1 ms steps that are 0.57 N off
/// (at 151 ms), rtol 1e-6 is still 0.048 N off, and only rtol 1e-8 (about 11,000 steps, 2.7×
/// Dormand-Prince's right-hand sides) meets 0.01 N. So the cat benchmark keeps
/// Dormand-Prince; this pins the finding.
#[test]
fn rodas3_misses_the_cat_accuracy_at_tolerances_that_would_pay() {
    let (m, act, b) = (cat(), cat_activation(), cat_perturbation());
    let reference = force(&m, &mut tight(), &act, &b);
    let loose = max_diff(
        &force(&m, &mut Rodas3::new(1e-4, 1e-8, 1e-3).unwrap(), &act, &b),
        &reference,
    );
    println!("cat, RODAS3 rtol 1e-4: {loose:.3e} N");
    assert!(loose > 0.1, "{loose} N");
    // the method converges: fixed steps of 0.1 ms are within the accuracy
    let fixed = max_diff(
        &force(&m, &mut Rodas3::fixed(1e-4).unwrap(), &act, &b),
        &reference,
    );
    println!("cat, RODAS3 fixed 0.1 ms: {fixed:.3e} N");
    assert!(fixed <= 0.01, "{fixed} N");
}

#[test]
fn the_population_meets_the_cat_accuracy_with_the_same_settings() {
    let (act, b) = (cat_activation(), cat_perturbation());
    let pop = cat_population(1024);
    // every muscle of the benchmark's population
    let mut worst: f64 = 0.0;
    for (i, m) in pop.iter().enumerate() {
        let reference = force(m, &mut tight(), &act, &b);
        let err = max_diff(&force(m, &mut population_accurate(), &act, &b), &reference);
        assert!(err <= 0.01, "muscle {i}: {err} N");
        worst = worst.max(err);
    }
    println!("population, all 1,024 muscles: worst {worst:.3e} N");
    // the muscles differ
    let f0 = force(&pop[0], &mut population_accurate(), &act, &b);
    let f1 = force(&pop[1], &mut population_accurate(), &act, &b);
    assert!(max_diff(&f0, &f1) > 0.1);
}
