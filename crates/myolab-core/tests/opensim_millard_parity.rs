//! myolab's Millard2012EquilibriumMuscle against OpenSim 4.6 (tests/reference/opensim).
//!
//! Tolerances: curves 1e-9 relative — the same Bézier control points, and both sides solve
//! x(u) = x to 100 ε, so they differ by rounding. Trajectories 1e-6 of F_max (1e-3 N): the
//! references agree with adaptive runs at accuracy 1e-10 to 1.4e-6 N (isostep), 4.8e-6 N
//! (sine) and 6.9e-6 N (sine, pennated), and OpenSim stops its fibre-velocity Newton
//! iteration at a force residual of 1e-7 N, which moves its trajectory by less than that.
//! The multipliers at the reference's own states are held to 1e-9 relative, except the
//! force-velocity multiplier, whose value rests on OpenSim's Newton solution for the velocity
//! (residual up to 1e-10 of F_max, so 1e-8 relative). Each run starts from OpenSim's initial
//! state; myolab's own static equilibrium is checked against that state separately.

use myolab_core::model::opensim::millard::*;
use std::f64::consts::PI;

mod common;
use common::{col, isostep_excitation};

/// The reference harness's properties (opensim_params.json, millard_*).
fn muscle(pennation: f64) -> Millard {
    Millard::new(MillardParams {
        activation_time_constant: 0.015,
        deactivation_time_constant: 0.06,
        pennation_angle_at_optimal: pennation,
        ..MillardParams::default()
    })
    .unwrap()
}

fn sine(t: f64) -> f64 {
    0.30 + 0.02 * (2.0 * PI * t).sin()
}

#[test]
fn defaults_are_those_the_reference_used() {
    let m = muscle(0.0);
    // the damped model sets the active curve's minimum value to 0 (OpenSim's log says so)
    assert!(m.is_damped());
    assert_eq!(m.params().ActiveForceLengthCurve.minimum_value, 0.0);
    // the curve properties OpenSim reported in use (opensim_params.json, _curve_values_in_use)
    let (kl, ki, c) = fiber_force_length_in_use(&m.params().FiberForceLengthCurve).unwrap();
    assert_eq!((kl, c), (0.2, 0.75));
    assert!((ki - 2.857142857142857).abs() < 1e-15);
    let (k, f, c) = tendon_force_length_in_use(&m.params().TendonForceLengthCurve).unwrap();
    assert!((k - 28.06122448979592).abs() < 1e-12 && (f - 2.0 / 3.0).abs() < 1e-16 && c == 0.5);
    assert!((m.params().maximum_pennation_angle - 1.4706289056333368).abs() < 1e-15);
}

#[test]
fn curves_match_opensim_to_1e9() {
    let (h, rows) = common::reference("opensim", "opensim_curves_millard.csv");
    let m = muscle(0.0);
    let c = |n: &str| col(&h, n);
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for r in &rows {
        let checks: [(f64, f64, f64); 4] = [
            (
                r[c("norm_fiber_length")],
                m.active_force_length(r[c("norm_fiber_length")]).value,
                r[c("active_force_length")],
            ),
            (
                r[c("norm_fiber_length")],
                m.passive_force_length(r[c("norm_fiber_length")]).value,
                r[c("passive_force_length")],
            ),
            (
                r[c("norm_fiber_velocity")],
                m.force_velocity(r[c("norm_fiber_velocity")]).value,
                r[c("force_velocity")],
            ),
            (
                r[c("norm_tendon_length")],
                m.tendon_force_length(r[c("norm_tendon_length")]).value,
                r[c("tendon_force_length")],
            ),
        ];
        for (k, (x, got, want)) in checks.into_iter().enumerate() {
            if x.is_nan() {
                continue;
            }
            assert!(
                (got - want).abs() <= 1e-9 * want.abs() + 1e-15,
                "curve {k} at {x}: {got:e} vs {want:e}"
            );
            if want.abs() > 1e-12 {
                worst = worst.max((got - want).abs() / want.abs());
            }
            n += 1;
        }
    }
    assert!(n > 600, "only {n} curve samples compared");
    eprintln!("Millard curves: {n} samples within {worst:e} relative");
}

fn check(
    file: &str,
    pennation: f64,
    excitation: impl Fn(f64) -> f64 + Copy,
    length: impl Fn(f64) -> f64 + Copy,
) {
    let (h, rows) = common::reference("opensim", file);
    let m = muscle(pennation);
    let c = |n: &str| col(&h, n);
    let (a, lm) = (c("activation"), c("fiber_length"));
    let mut worst_fv: f64 = 0.0;
    for r in &rows {
        let s = m.state(r[a], r[lm], r[c("mtu_length")]).unwrap();
        for (what, got, want, rel) in [
            (
                "active f-l",
                s.active_force_length,
                r[c("active_force_length_multiplier")],
                1e-9,
            ),
            (
                "passive f-l",
                s.passive_force_length,
                r[c("passive_force_multiplier")],
                1e-9,
            ),
            ("tendon force", s.tendon_force, r[c("tendon_force")], 1e-9),
            (
                "pennation",
                s.pennation_angle,
                r[c("pennation_angle")],
                1e-9,
            ),
            (
                "force-velocity",
                s.force_velocity,
                r[c("force_velocity_multiplier")],
                1e-8,
            ),
        ] {
            assert!(
                (got - want).abs() <= rel * want.abs() + 1e-12,
                "{file} {what} at t = {}: {got:e} vs {want:e}",
                r[c("time")]
            );
        }
        worst_fv = worst_fv.max((s.force_velocity - r[c("force_velocity_multiplier")]).abs());
    }
    // OpenSim starts from its static equilibrium; myolab's agrees with it
    let l0 = length(0.0);
    let lm0 = m.static_equilibrium(rows[0][a], l0).unwrap();
    let f0 = m.state(rows[0][a], lm0, l0).unwrap().tendon_force;
    assert!(
        (f0 - rows[0][c("tendon_force")]).abs() < 1e-4,
        "{file}: equilibrium {f0} N vs {}",
        rows[0][c("tendon_force")]
    );
    let worst = common::check_fiber_length_trajectory(file, &h, &rows, &m, excitation, length);
    eprintln!(
        "{file}: max |tendon force difference| {worst:e} N over {} samples; f_V within {worst_fv:e}",
        rows.len()
    );
}

#[test]
fn isostep_matches_opensim() {
    check(
        "opensim_millard_isostep.csv",
        0.0,
        isostep_excitation,
        |_| 0.3,
    );
}

#[test]
fn sine_matches_opensim() {
    check("opensim_millard_sine.csv", 0.0, |_| 0.5, sine);
}

#[test]
fn pennated_sine_matches_opensim() {
    check("opensim_millard_sine_pennated.csv", 0.2, |_| 0.5, sine);
}
