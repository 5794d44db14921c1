//! The isotonic lever yielding at t = 0 under a large force imbalance (independent model
//! check, issue 18 item 1): the default SDIRK2 at 1 ms must carry it, and agree with the
//! same method at 10 µs.

use myolab_core::activation::ActivationSignal;
use myolab_core::boundary::{Boundary, ServoLever};
use myolab_core::integrate::Sdirk2;
use myolab_core::model::{presets, FourElement};
use myolab_core::simulate::{simulate, Protocol};

fn run(activation: f64, step_s: f64) -> Vec<f64> {
    let m = FourElement::new(presets::stick_insect('E').unwrap()).unwrap();
    let act = ActivationSignal::prescribed(vec![0.0, 1.0], vec![activation; 2]).unwrap();
    let b = Boundary::Isotonic(ServoLever::new(1.65, 40.0).unwrap());
    let p = Protocol {
        activation: &act,
        excitation: None,
        boundary: &b,
        duration_s: 0.5,
        output_rate_hz: 1000.0,
    };
    let s = simulate(&m, &mut Sdirk2::new(step_s, 1e-10).unwrap(), &p)
        .unwrap_or_else(|e| panic!("activation {activation}, step {step_s}: {e}"));
    assert_eq!(
        s.lever_switches_s.first(),
        Some(&0.0),
        "the lever yields at once"
    );
    s.trace.column("length_mm").unwrap().to_vec()
}

#[test]
fn the_lever_yields_at_t0_with_the_default_integrator_for_every_activation() {
    for a in [0.5, 0.6, 0.7, 0.8, 0.9, 1.0] {
        let coarse = run(a, 1e-3);
        let fine = run(a, 1e-5);
        let err = coarse
            .iter()
            .zip(&fine)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "activation {a}: {err} mm from the 10 µs run");
        assert!(
            coarse.last().unwrap() < &1.6,
            "activation {a}: the muscle shortened"
        );
    }
}
