//! The reference model's `.osim` file reads to exactly the properties with which
//! myolab-core's DeGroote reproduces OpenSim 4.6 (tests/opensim_degroote_parity.rs there).

use myolab_io::osim::read_degroote;
use std::path::Path;

#[test]
fn the_reference_osim_file_gives_the_parity_parameters() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../myolab-core/tests/reference/opensim/opensim_degroote_isostep.osim");
    let m = read_degroote(&p, Some("muscle")).unwrap();
    let q = m.params;
    assert_eq!(
        (
            q.max_isometric_force,
            q.optimal_fiber_length,
            q.tendon_slack_length,
            q.max_contraction_velocity
        ),
        (1000.0, 0.1, 0.2, 10.0)
    );
    assert_eq!(
        (q.activation_time_constant, q.deactivation_time_constant),
        (0.015, 0.06)
    );
    // not written in the file: OpenSim's defaults, as OpenSim itself uses them
    assert_eq!(
        (
            q.activation_dynamics_smoothing,
            q.passive_fiber_strain_at_one_norm_force,
            q.tendon_strain_at_one_norm_force
        ),
        (0.1, 0.6, 0.049)
    );
    assert!(m.defaulted.contains(&"activation_dynamics_smoothing"));
    myolab_core::model::opensim::degroote::DeGroote::new(q).unwrap();
}

fn reference(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../myolab-core/tests/reference/opensim")
        .join(name)
}

#[test]
fn every_reference_osim_file_gives_the_parameters_its_parity_test_uses() {
    use myolab_core::model::opensim::{degroote::*, millard::*, thelen::*};
    use myolab_io::osim::{read_any, AnyOsimMuscle};
    for (file, pennation) in [
        ("opensim_thelen_isostep.osim", 0.0),
        ("opensim_thelen_sine_pennated.osim", 0.2),
    ] {
        let AnyOsimMuscle::Thelen(m) = read_any(&reference(file), None).unwrap() else {
            panic!("{file}: not a Thelen muscle")
        };
        let want = ThelenParams {
            pennation_angle_at_optimal: pennation,
            deactivation_time_constant: 0.06,
            ..ThelenParams::default()
        };
        assert_eq!(m.params, want, "{file}");
        assert!(m.defaulted.contains(&"FmaxTendonStrain"));
    }
    for (file, pennation) in [
        ("opensim_millard_isostep.osim", 0.0),
        ("opensim_millard_sine_pennated.osim", 0.2),
    ] {
        let AnyOsimMuscle::Millard(m) = read_any(&reference(file), Some("muscle")).unwrap() else {
            panic!("{file}: not a Millard muscle")
        };
        let want = Millard::new(MillardParams {
            activation_time_constant: 0.015,
            deactivation_time_constant: 0.06,
            pennation_angle_at_optimal: pennation,
            ..MillardParams::default()
        })
        .unwrap();
        // the file holds the curve values after OpenSim's damped-model adjustment
        // (minimum_value 0); the muscles built from both agree in every property
        assert_eq!(
            Millard::new(m.params).unwrap().params(),
            want.params(),
            "{file}"
        );
        assert!(m.defaulted.contains(&"fiber_damping"));
    }
    let AnyOsimMuscle::DeGroote(m) =
        read_any(&reference("opensim_degroote_sine_pennated.osim"), None).unwrap()
    else {
        panic!("not a DeGroote muscle")
    };
    assert_eq!(
        m.params,
        DeGrooteParams {
            pennation_angle_at_optimal: 0.2,
            ..DeGrooteParams::default()
        }
    );
}
