//! One simulated second at 1 kHz output for each seed model, plus a baseline measured in
//! the same run (RK4 on `y' = −y`, 1000 steps of 1 ms: the integrator's own overhead), so
//! that BENCHMARKS.md can report ratios that survive a noisy shared machine.
//!
//! Run: `cargo bench -p myolab-core --bench simulate`, then `bash bench/report.sh`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::activation::{ActivationDynamics, ActivationSignal, FirstOrder, LowPass};
use myolab_core::boundary::{Boundary, ServoLever};
use myolab_core::integrate::{Decay, Integrator, Rk4, Sdirk2};
use myolab_core::model::presets::{cat_soleus, stick_insect, STICK_INSECT_SET_LENGTH_MM};
use myolab_core::model::{FourElement, TwoElement};
use myolab_core::signal::length::BandLimitedNoise;
use myolab_core::signal::{Excitation, LengthProgram, SpikeTrain};
use myolab_core::simulate::{simulate, Protocol};

fn cat_activation() -> (Excitation, ActivationSignal) {
    let s = SpikeTrain::constant_rate(20.0, 0.0, 1.0).unwrap();
    let u = Excitation::from_spikes(&s, 1e-3, 1e-3).unwrap();
    let a = FirstOrder::new(0.113, 0.142, 9.0).unwrap().respond(&u, 0.0);
    (u, a)
}

fn insect_activation() -> (Excitation, ActivationSignal) {
    let s = SpikeTrain::constant_rate(100.0, 0.0, 1.0).unwrap();
    let u = Excitation::from_spikes(&s, 1e-3, 1e-3).unwrap();
    let a = LowPass::from_filter(0.99, 1e-3, 4.91)
        .unwrap()
        .respond(&u, 0.0);
    (u, a)
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("one_simulated_second");
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });

    let cat = TwoElement::new(cat_soleus()).unwrap();
    let (_, a_cat) = cat_activation();
    let iso = Boundary::isometric(57.0).unwrap();
    let pert = Boundary::LengthControlled(LengthProgram::BandLimited(
        BandLimitedNoise::new(57.0, 8.0, 5.0, 1.0, 1, 0.0).unwrap(),
    ));
    let proto = |b| Protocol {
        activation: &a_cat,
        excitation: None,
        boundary: b,
        duration_s: 1.0,
        output_rate_hz: 1000.0,
    };
    g.bench_function("cat_two_element_rk4_1ms_isometric", |b| {
        b.iter(|| simulate(&cat, &mut Rk4::new(1e-3).unwrap(), &proto(&iso)).unwrap())
    });
    g.bench_function("cat_two_element_rk4_0.1ms_perturbation", |b| {
        b.iter(|| simulate(&cat, &mut Rk4::new(1e-4).unwrap(), &proto(&pert)).unwrap())
    });
    g.bench_function("cat_two_element_sdirk2_1ms_perturbation", |b| {
        b.iter(|| simulate(&cat, &mut Sdirk2::new(1e-3, 1e-10).unwrap(), &proto(&pert)).unwrap())
    });

    let insect = FourElement::new(stick_insect('E').unwrap()).unwrap();
    let (_, a_ins) = insect_activation();
    let iso_i = Boundary::isometric(STICK_INSECT_SET_LENGTH_MM).unwrap();
    let tonic_i = Boundary::Isotonic(ServoLever::new(STICK_INSECT_SET_LENGTH_MM, 40.0).unwrap());
    let proto_i = |b| Protocol {
        activation: &a_ins,
        excitation: None,
        boundary: b,
        duration_s: 1.0,
        output_rate_hz: 1000.0,
    };
    g.bench_function("stick_insect_sdirk2_1ms_isometric", |b| {
        b.iter(|| {
            simulate(
                &insect,
                &mut Sdirk2::new(1e-3, 1e-10).unwrap(),
                &proto_i(&iso_i),
            )
            .unwrap()
        })
    });
    g.bench_function("stick_insect_sdirk2_1ms_isotonic", |b| {
        b.iter(|| {
            simulate(
                &insect,
                &mut Sdirk2::new(1e-3, 1e-10).unwrap(),
                &proto_i(&tonic_i),
            )
            .unwrap()
        })
    });
    let massless = insect.clone().massless();
    g.bench_function("stick_insect_massless_rk4_1ms_isometric", |b| {
        b.iter(|| simulate(&massless, &mut Rk4::new(1e-3).unwrap(), &proto_i(&iso_i)).unwrap())
    });
    // MuJoCo's muscle, rigid tendon, Euler at 1 ms: the same loop the reference harness ran
    let mj = myolab_core::model::mujoco::MujocoMuscle::new(
        [0.75, 1.05, 1000.0, 200.0, 0.5, 1.6, 10.0, 1.3, 1.2],
        [0.275, 0.305],
        1.0,
    )
    .unwrap();
    g.bench_function("mujoco_muscle_euler_1ms_sine", |b| {
        b.iter(|| {
            myolab_core::model::mujoco::euler_rollout(
                &mj,
                &[0.015, 0.06, 0.0],
                1e-3,
                1000,
                |t| {
                    let w = 2.0 * std::f64::consts::PI;
                    (0.30 + 0.02 * (w * t).sin(), 0.02 * w * (w * t).cos())
                },
                |_| 0.5,
            )
        })
    });
    // OpenSim's three muscles on the reference harness's sine (elastic tendon), Dormand-Prince
    // with dense output at rtol 1e-6, the tendon force at every 1 ms sample
    use myolab_core::integrate::DormandPrince;
    use myolab_core::model::degroote::DeGroote;
    use myolab_core::model::millard::{Millard, MillardParams};
    use myolab_core::model::opensim_common::{OpenSimMuscle, OpenSimOde};
    use myolab_core::model::thelen::Thelen;
    let thelen = Thelen::new(myolab_core::model::thelen::ThelenParams {
        deactivation_time_constant: 0.06,
        ..Default::default()
    })
    .unwrap();
    let millard = Millard::new(MillardParams {
        activation_time_constant: 0.015,
        deactivation_time_constant: 0.06,
        ..Default::default()
    })
    .unwrap();
    let degroote = DeGroote::new(Default::default()).unwrap();
    let muscles: [(&str, &dyn OpenSimMuscle); 3] = [
        ("thelen", &thelen),
        ("millard", &millard),
        ("degroote", &degroote),
    ];
    let times: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
    let kin = |t: f64| {
        let w = 2.0 * std::f64::consts::PI;
        (0.30 + 0.02 * (w * t).sin(), 0.02 * w * (w * t).cos())
    };
    for (name, m) in muscles {
        let y0 = m.initial_state(0.5, 0.3, kin(0.0).1).unwrap();
        g.bench_function(format!("opensim_{name}_dopri_dense_1e-6_sine"), |b| {
            b.iter(|| {
                let mut dp = DormandPrince::new(1e-6, 1e-8, 1.0).unwrap();
                let mut ode = OpenSimOde {
                    muscle: m,
                    excitation: |_| 0.5,
                    kinematics: kin,
                };
                let mut f = 0.0;
                dp.sample(&mut ode, 0.0, y0, &times, |_, t, y| {
                    f += m.tendon_force(y, kin(t).0)
                })
                .unwrap();
                black_box(f)
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = simulate_benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_main!(simulate_benches);
