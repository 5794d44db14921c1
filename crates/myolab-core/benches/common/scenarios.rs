//! The accurate-speed scenarios of issue 17, in one place: the benchmark
//! (`benches/simulate.rs`) times them, `tests/accurate_settings.rs` asserts their error
//! against a tight reference. One simulated second at 1 kHz output each.
#![allow(dead_code)] // each user takes a subset

use myolab_core::activation::{ActivationDynamics, ActivationSignal, FirstOrder, LowPass};
use myolab_core::boundary::{Boundary, ServoLever};
use myolab_core::integrate::{DormandPrince, Rodas3, Sdirk2};
use myolab_core::model::presets::{cat_soleus, stick_insect, STICK_INSECT_SET_LENGTH_MM};
use myolab_core::model::{FourElement, TwoElement, TwoElementParams};
use myolab_core::signal::length::BandLimitedNoise;
use myolab_core::signal::{Excitation, LengthProgram, SpikeTrain};
use myolab_core::simulate::Protocol;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, LogNormal};

pub const DURATION_S: f64 = 1.0;
pub const OUTPUT_RATE_HZ: f64 = 1000.0;

/// Cat soleus (preset), 20 Hz train of 1 ms pulses, first-order activation (0.113 / 0.142 s,
/// gain 9), the ±8 mm, 5 Hz band-limited perturbation about 57 mm (seed 1).
pub fn cat_activation() -> ActivationSignal {
    let s = SpikeTrain::constant_rate(20.0, 0.0, DURATION_S).unwrap();
    let u = Excitation::from_spikes(&s, 1e-3, 1e-3).unwrap();
    FirstOrder::new(0.113, 0.142, 9.0).unwrap().respond(&u, 0.0)
}

pub fn cat_perturbation() -> Boundary {
    Boundary::LengthControlled(LengthProgram::BandLimited(
        BandLimitedNoise::new(57.0, 8.0, 5.0, DURATION_S, 1, 0.0).unwrap(),
    ))
}

pub fn cat() -> TwoElement {
    TwoElement::new(cat_soleus()).unwrap()
}

/// The same muscle with tabulated curves (`TwoElement::with_tabulated_curves`).
pub fn cat_tabulated() -> TwoElement {
    cat().with_tabulated_curves()
}

/// Stick insect E (preset, physical D-line units), 100 Hz train, the paper's mean isometric
/// low-pass (filter 0.99, scaling 4.91), isotonic against 40 mN at 1.65 mm.
pub fn insect_activation() -> ActivationSignal {
    let s = SpikeTrain::constant_rate(100.0, 0.0, DURATION_S).unwrap();
    let u = Excitation::from_spikes(&s, 1e-3, 1e-3).unwrap();
    LowPass::from_filter(0.99, 1e-3, 4.91)
        .unwrap()
        .respond(&u, 0.0)
}

pub fn insect_isotonic() -> Boundary {
    Boundary::Isotonic(ServoLever::new(STICK_INSECT_SET_LENGTH_MM, 40.0).unwrap())
}

pub fn insect() -> FourElement {
    FourElement::new(stick_insect('E').unwrap()).unwrap()
}

pub fn protocol<'a>(activation: &'a ActivationSignal, boundary: &'a Boundary) -> Protocol<'a> {
    Protocol {
        activation,
        excitation: None,
        boundary,
        duration_s: DURATION_S,
        output_rate_hz: OUTPUT_RATE_HZ,
    }
}

/// The fastest settings found whose largest force error against the tight reference is at
/// most 0.01 N (cat) and 0.01 mN (stick insect); the test holds them to it. Measured on
/// the cat scenario: RK4 needs 50 µs (0.1 ms is 0.074 N off: the perturbation starts with
/// the stimulation here), SDIRK2 1/3 ms (0.0077 N, 17,510 right-hand sides and Jacobians),
/// Dormand-Prince rtol 5e-7 (0.0063 N, 16,534 right-hand sides, no Jacobian) is cheapest.
pub const CAT_ACCURATE_RTOL: f64 = 5e-7;
pub fn cat_accurate() -> DormandPrince {
    DormandPrince::new(CAT_ACCURATE_RTOL, 1e-8, 1e-3).unwrap()
}

/// Stick insect: the adaptive Rosenbrock method RODAS3 at rtol 1e-2 (0.0046 mN; 2e-2 is
/// 0.011 mN off), steps of at most the 1 ms output interval: about 1,250 steps and 5,400
/// right-hand sides per simulated second. Its error estimate is pessimistic here (rtol 1e-2
/// of the state gives 1e-4 of the force) and the test holds the force error itself.
pub const INSECT_ACCURATE_RTOL: f64 = 1e-2;
pub fn insect_accurate() -> Rodas3 {
    Rodas3::new(INSECT_ACCURATE_RTOL, 1e-8, 1e-3).unwrap()
}

/// The fastest SDIRK2 setting at the same accuracy: 0.25 ms (0.0046 mN; 0.5 ms: 0.040 mN),
/// 4,000 steps and about 24,700 right-hand sides and Jacobians (its Newton iterations).
pub const INSECT_SDIRK2_STEP_S: f64 = 2.5e-4;
pub fn insect_accurate_sdirk2() -> Sdirk2 {
    Sdirk2::new(INSECT_SDIRK2_STEP_S, 1e-10).unwrap()
}

/// The population's settings: its muscles differ, and an adaptive tolerance bounds the local
/// error, not the largest force error; the preset's 5e-7 leaves muscles at 0.013 N, 2.5e-7
/// some at 0.0125 N; 1e-7 holds all 1,024 within 0.0059 N (tests/accurate_settings.rs).
pub const POPULATION_RTOL: f64 = 1e-7;
pub fn population_accurate() -> DormandPrince {
    DormandPrince::new(POPULATION_RTOL, 1e-8, 1e-3).unwrap()
}

/// `n` cat muscles with different parameters (seeded), each with tabulated curves: F_max, l_opt, v_max, the force-length
/// width and the tendon strain each × a log-normal factor of 10 % SD around the preset, the
/// tendon slack re-derived so that each muscle-tendon unit is 65 mm at l_opt.
pub fn cat_population(n: usize) -> Vec<TwoElement> {
    let mut rng = ChaCha8Rng::seed_from_u64(1024);
    let f = LogNormal::new(0.0, 0.1).unwrap();
    (0..n)
        .map(|_| {
            let base = cat_soleus();
            let l_opt = base.l_opt_mm * f.sample(&mut rng);
            let p = TwoElementParams {
                f_max_n: base.f_max_n * f.sample(&mut rng),
                l_opt_mm: l_opt,
                tendon_slack_mm: 65.0 - l_opt * base.pennation_deg.to_radians().cos(),
                v_max_lopt_per_s: base.v_max_lopt_per_s * f.sample(&mut rng),
                fl_omega: base.fl_omega * f.sample(&mut rng),
                tendon_strain_at_fmax: base.tendon_strain_at_fmax * f.sample(&mut rng),
                ..base
            };
            TwoElement::new(p).unwrap().with_tabulated_curves()
        })
        .collect()
}
