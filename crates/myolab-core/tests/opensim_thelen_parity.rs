//! myolab's Thelen2003Muscle against OpenSim 4.6 (tests/reference/opensim).
//!
//! Tolerances: curves 1e-9 relative (the same closed forms, evaluated at the reference's
//! states); trajectories 1e-6 of F_max (1e-3 N): the isostep reference agrees with a tight
//! adaptive run to 6e-6 N, the sine reference to 2.5e-4 N (shared/reference/README.md), and
//! myolab integrates with Dormand-Prince at rtol 1e-11. Both runs start from OpenSim's
//! initial state; for the still isostep case myolab's own static equilibrium is also
//! checked against it. The sine cases start moving; OpenSim's velocity-sharing initialisation,
//! reproduced step by step, gives its initial fibre length to 1e-12 m.

use myolab_core::model::opensim::thelen::*;

mod common;
use common::{col, isostep_excitation};

fn muscle(pennation: f64) -> Thelen {
    // the reference harness's properties (opensim_params.json, thelen_*)
    Thelen::new(ThelenParams {
        max_isometric_force: 1000.0,
        optimal_fiber_length: 0.1,
        tendon_slack_length: 0.2,
        pennation_angle_at_optimal: pennation,
        max_contraction_velocity: 10.0,
        activation_time_constant: 0.015,
        deactivation_time_constant: 0.06,
        ..ThelenParams::default()
    })
    .unwrap()
}

#[test]
fn properties_are_those_of_the_reference_osim_file() {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference/opensim/opensim_thelen_isostep.osim");
    let osim = std::fs::read_to_string(p).unwrap();
    for tag in [
        "<max_isometric_force>1000</max_isometric_force>",
        "<deactivation_time_constant>0.059999999999999998<",
    ] {
        assert!(osim.contains(tag), "{tag} not in the .osim file");
    }
    // the curve properties are absent: OpenSim's defaults apply, which myolab's defaults are
    for tag in ["<FmaxTendonStrain>", "<Flen>", "<Af>"] {
        assert!(!osim.contains(tag), "{tag} is in the .osim file");
    }
    let d = ThelenParams::default();
    assert_eq!(
        (d.FmaxTendonStrain, d.Flen, d.Af, d.KshapeActive),
        (0.04, 1.4, 0.25, 0.45)
    );
}

fn check(
    file: &str,
    pennation: f64,
    speed0: f64,
    excitation: impl Fn(f64) -> f64 + Copy,
    length: impl Fn(f64) -> f64 + Copy,
) {
    let (h, rows) = common::reference("opensim", file);
    let m = muscle(pennation);
    let c = |n: &str| col(&h, n);
    let (t, a, lm, ft) = (
        c("time"),
        c("activation"),
        c("fiber_length"),
        c("tendon_force"),
    );
    // curves at the reference's own states
    let mut worst_curve: f64 = 0.0;
    for r in &rows {
        let s = m.state(r[a], r[lm], r[c("mtu_length")]).unwrap();
        for (got, want) in [
            (
                s.active_force_length,
                r[c("active_force_length_multiplier")],
            ),
            (s.passive_force_length, r[c("passive_force_multiplier")]),
            (s.force_velocity, r[c("force_velocity_multiplier")]),
            (s.tendon_force, r[ft]),
        ] {
            let rel = (got - want).abs() / want.abs().max(1e-12);
            if want.abs() > 1e-12 {
                worst_curve = worst_curve.max(rel);
            }
            assert!(
                (got - want).abs() <= 1e-9 * want.abs() + 1e-12,
                "{file} at {}: {got:e} vs {want:e}",
                r[t]
            );
        }
    }
    // OpenSim's initialisation, reproduced: the same initial fibre length
    let lm0 = m
        .opensim_initial_fiber_length(rows[0][a], length(0.0), speed0)
        .unwrap();
    assert!(
        (lm0 - rows[0][lm]).abs() < 1e-12,
        "{file}: initial fibre length {lm0} vs OpenSim {}",
        rows[0][lm]
    );
    eprintln!(
        "{file}: initial fibre length differs from OpenSim's by {:e} m",
        lm0 - rows[0][lm]
    );
    // the trajectory from OpenSim's initial state
    let worst = common::check_fiber_length_trajectory(file, &h, &rows, &m, excitation, length);
    eprintln!("{file}: curves within {worst_curve:e} (relative); max |tendon force difference| {worst:e} N over {} samples", rows.len());
}

#[test]
fn isostep_matches_opensim_and_starts_from_the_same_equilibrium() {
    let (h, rows) = common::reference("opensim", "opensim_thelen_isostep.csv");
    let lm0 = muscle(0.0).static_equilibrium(0.05, 0.3).unwrap();
    let want = rows[0][col(&h, "fiber_length")];
    assert!(
        (lm0 - want).abs() < 1e-9,
        "equilibrium fibre length {lm0} vs OpenSim {want}"
    );
    check(
        "opensim_thelen_isostep.csv",
        0.0,
        0.0,
        isostep_excitation,
        |_| 0.3,
    );
}

#[test]
fn sine_matches_opensim() {
    use std::f64::consts::PI;
    check(
        "opensim_thelen_sine.csv",
        0.0,
        0.04 * PI,
        |_| 0.5,
        |t| 0.30 + 0.02 * (2.0 * PI * t).sin(),
    );
}

#[test]
fn pennated_sine_matches_opensim() {
    use std::f64::consts::PI;
    check(
        "opensim_thelen_sine_pennated.csv",
        0.2,
        0.04 * PI,
        |_| 0.5,
        |t| 0.30 + 0.02 * (2.0 * PI * t).sin(),
    );
}
