//! Perreault et al. section II.E: activation from isometric force. Round trip: simulate an
//! isometric trial from a known activation, invert the model on its force, recover the
//! activation, and re-simulate the force from the recovered activation.

use myolab_core::activation::{ActivationDynamics, ActivationSignal, FirstOrder};
use myolab_core::boundary::Boundary;
use myolab_core::integrate::Rk4;
use myolab_core::model::two_element::Inversion;
use myolab_core::model::{presets, TwoElement};
use myolab_core::signal::smooth::savitzky_golay;
use myolab_core::signal::{Excitation, LengthProgram};
use myolab_core::simulate::{simulate, Protocol};

fn model() -> TwoElement {
    let mut p = presets::cat_soleus();
    p.pe_scale = 0.02;
    p.pe_shape = 6.0;
    TwoElement::new(p).unwrap()
}

fn isometric(m: &TwoElement, act: &ActivationSignal, l_mt: f64) -> (Vec<f64>, Vec<f64>) {
    let b = Boundary::isometric(l_mt).unwrap();
    let sim = simulate(
        m,
        &mut Rk4::new(2e-5).unwrap(),
        &Protocol {
            activation: act,
            excitation: None,
            boundary: &b,
            duration_s: 1.5,
            output_rate_hz: 2000.0,
        },
    )
    .unwrap();
    let t = sim.trace.column("time_s").unwrap().to_vec();
    let f = sim.trace.column("force_N").unwrap().to_vec();
    (t, f)
}

#[test]
fn inverted_activation_recovers_the_true_one_and_recreates_the_force() {
    let m = model();
    // a smooth rise and fall: first-order dynamics of a step in excitation
    let u = Excitation::steps(&[(0.0, 0.0), (0.2, 0.8), (0.9, 0.1)]).unwrap();
    let truth = FirstOrder::new(0.05, 0.08, 1.0).unwrap().respond(&u, 0.0);
    let l_mt = 68.0;
    let (t, f) = isometric(&m, &truth, l_mt);
    // noise-free data: the smallest quadratic window (derivative error O(Δt²))
    let d = savitzky_golay(&t, &f, 0.0, 2).unwrap();
    let mut worst: f64 = 0.0;
    let mut recovered = Vec::new();
    for i in 0..t.len() {
        let s = m.invert_activation(l_mt, 0.0, f[i], d.derivatives[i], 2.0);
        let a_true = truth.value(t[i]);
        // the excitation steps put kinks into A(t) at 0.2 s and 0.9 s, which no smooth
        // derivative resolves: skip 5 ms after them
        let near_kink = (0.2..0.205).contains(&t[i]) || (0.9..0.905).contains(&t[i]);
        // below the floor δ/(F_LT·cos α) ≈ 0.0105 every activation is the same model
        if s.status == Inversion::Exact && !near_kink && a_true > 0.011 {
            worst = worst.max((s.activation - a_true).abs());
        }
        recovered.push(s.activation);
    }
    // the 4-point quadratic derivative at 0.5 ms spacing limits this, not the inversion
    assert!(worst < 5e-4, "worst activation error {worst}");
    // before excitation the force is the floor's: below floor, reported as 0
    let s0 = m.invert_activation(l_mt, 0.0, f[10], d.derivatives[10], 2.0);
    assert_eq!(s0.status, Inversion::BelowFloor);
    assert_eq!(s0.activation, 0.0);

    // re-simulate from the recovered activation: the force is recreated
    let act = ActivationSignal::prescribed(t.clone(), recovered).unwrap();
    let (_, f2) = isometric(&m, &act, l_mt);
    let peak = f.iter().cloned().fold(0.0, f64::max);
    let err = f
        .iter()
        .zip(&f2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-3 * peak, "force error {err} N of {peak} N");
}

#[test]
fn inversion_under_movement_uses_the_muscle_velocity() {
    // a steady ramp: the inverted activation is the one that made the steady force
    let m = model();
    for &(act, v) in &[(1.0, -20.0), (0.5, 15.0), (0.3, 0.0)] {
        let (_, force) = m.steady_state(act, 66.0, v).unwrap();
        let s = m.invert_activation(66.0, v, force, 0.0, 2.0);
        assert_eq!(s.status, Inversion::Exact);
        assert!(
            (s.activation - act).abs() < 1e-9,
            "{act} at {v}: {}",
            s.activation
        );
    }
    // shortening beyond v_max: no activation can carry force; clipped at the maximum
    let s = m.invert_activation(66.0, -400.0, 5.0, 0.0, 1.5);
    assert_eq!(s.status, Inversion::Clipped);
    assert_eq!(s.activation, 1.5);
    // a slack tendon carries nothing
    assert_eq!(
        m.invert_activation(66.0, 0.0, 0.0, 0.0, 1.0).status,
        Inversion::BelowFloor
    );
}

#[test]
fn steady_state_matches_the_long_run_of_a_simulation() {
    let m = model();
    for &(act, speed) in &[(1.0, 10.0), (1.0, -10.0), (0.0, 3.0), (0.6, 0.0)] {
        let (start, end) = (62.0, 62.0 + speed * 0.8);
        let prog = LengthProgram::ramp(start, end, speed.abs().max(1e-9), 0.1).unwrap();
        let b = Boundary::LengthControlled(if speed == 0.0 {
            LengthProgram::constant(start).unwrap()
        } else {
            prog.clone()
        });
        let a = ActivationSignal::prescribed(vec![0.0, 1.0], vec![act, act]).unwrap();
        let sim = simulate(
            &m,
            &mut Rk4::new(1e-5).unwrap(),
            &Protocol {
                activation: &a,
                excitation: None,
                boundary: &b,
                duration_s: 0.85,
                output_rate_hz: 1000.0,
            },
        )
        .unwrap();
        let f = sim.trace.column("force_N").unwrap();
        let l = sim.trace.column("length_mm").unwrap();
        let k = f.len() - 60; // late in the ramp, transients gone
        let (_, steady) = m.steady_state(act, l[k], speed).unwrap();
        assert!(
            // quasi-steady: the force still changes with length during the ramp, so the
            // tendon is not quite stationary (the assumption of `steady_state`)
            (f[k] - steady).abs() < 1e-2 * steady.max(1.0),
            "act {act} v {speed}: simulated {} vs steady {steady}",
            f[k]
        );
    }
}

#[test]
fn steady_state_at_zero_velocity_is_the_isometric_equilibrium() {
    use myolab_core::model::MuscleModel;
    let m = model();
    for &act in &[0.0, 0.4, 1.0] {
        for &l in &[58.0, 65.0, 72.0] {
            let p = m.at_activation(act);
            let y = m.equilibrium(&p, l).unwrap();
            let f = m.output_force(&p, myolab_core::model::Drive::Length { length_mm: l }, &y);
            let (l_ce, fs) = m.steady_state(act, l, 0.0).unwrap();
            assert!((l_ce - y[0]).abs() < 1e-7, "L_CE {l_ce} vs {}", y[0]);
            assert!((f - fs).abs() < 1e-7 * f.max(1.0));
        }
    }
}
