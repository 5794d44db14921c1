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
    myolab_core::model::degroote::DeGroote::new(q).unwrap();
}
