//! One simulated second at 1 kHz output for each seed model, plus a baseline measured in
//! the same run (RK4 on `y' = −y`, 1000 steps of 1 ms: the integrator's own overhead), so
//! that BENCHMARKS.md can report ratios that survive a noisy shared machine.
//!
//! Run: `cargo bench -p myolab-core --bench simulate`, then `bash bench/report.sh`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::boundary::Boundary;
use myolab_core::integrate::{Decay, Integrator, Rk4, Sdirk2};
use myolab_core::model::history::{EnhancementParams, HillEnhanced, HillTitin, TitinParams};
use myolab_core::model::presets::STICK_INSECT_SET_LENGTH_MM;
use myolab_core::simulate::simulate;

#[path = "common/scenarios.rs"]
mod scenarios;

/// The baseline every group measures in its own run: RK4 on `y' = −y`, 1000 steps of 1 ms.
fn baseline(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("one_simulated_second");
    baseline(&mut g);

    let cat = scenarios::cat();
    let a_cat = scenarios::cat_activation();
    let iso = Boundary::isometric(57.0).unwrap();
    let pert = scenarios::cat_perturbation();
    let proto = |b| scenarios::protocol(&a_cat, b);
    g.bench_function("cat_two_element_rk4_1ms_isometric", |b| {
        b.iter(|| simulate(&cat, &mut Rk4::new(1e-3).unwrap(), &proto(&iso)).unwrap())
    });
    g.bench_function("cat_two_element_rk4_0.1ms_perturbation", |b| {
        b.iter(|| simulate(&cat, &mut Rk4::new(1e-4).unwrap(), &proto(&pert)).unwrap())
    });
    g.bench_function("cat_two_element_sdirk2_1ms_perturbation", |b| {
        b.iter(|| simulate(&cat, &mut Sdirk2::new(1e-3, 1e-10).unwrap(), &proto(&pert)).unwrap())
    });
    // issue 14: the history models beside the Hill model, the same perturbation and solver
    // (goal: within 10× cat_two_element_rk4_0.1ms_perturbation)
    let titin = HillTitin::new(*cat.params(), TitinParams::default()).unwrap();
    g.bench_function("cat_two_element_titin_rk4_0.1ms_perturbation", |b| {
        b.iter(|| simulate(&titin, &mut Rk4::new(1e-4).unwrap(), &proto(&pert)).unwrap())
    });
    let enhanced = HillEnhanced::new(*cat.params(), EnhancementParams::default()).unwrap();
    g.bench_function("cat_two_element_enhanced_rk4_0.1ms_perturbation", |b| {
        b.iter(|| simulate(&enhanced, &mut Rk4::new(1e-4).unwrap(), &proto(&pert)).unwrap())
    });

    let insect = scenarios::insect();
    let a_ins = scenarios::insect_activation();
    let iso_i = Boundary::isometric(STICK_INSECT_SET_LENGTH_MM).unwrap();
    let tonic_i = scenarios::insect_isotonic();
    let proto_i = |b| scenarios::protocol(&a_ins, b);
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
    // Issue 17: the fastest settings at the accuracy (asserted in
    // tests/accurate_settings.rs; the scenarios are shared with it). The cat's fastest uses
    // tabulated curves; `_exact_curves` is the same run with the transcendental ones.
    {
        let (act, b) = (scenarios::cat_activation(), scenarios::cat_perturbation());
        accurate(
            &mut g,
            "cat_two_element_accurate_perturbation_exact_curves",
            &scenarios::cat(),
            scenarios::cat_accurate,
            &act,
            &b,
        );
        accurate(
            &mut g,
            "cat_two_element_accurate_perturbation",
            &scenarios::cat_tabulated(),
            scenarios::cat_accurate,
            &act,
            &b,
        );
        let (act, b) = (scenarios::insect_activation(), scenarios::insect_isotonic());
        accurate(
            &mut g,
            "stick_insect_accurate_isotonic",
            &scenarios::insect(),
            scenarios::insect_accurate,
            &act,
            &b,
        );
        // the fastest SDIRK2 setting at the same accuracy, for the Rosenbrock method's gain
        accurate(
            &mut g,
            "stick_insect_accurate_isotonic_sdirk2",
            &scenarios::insect(),
            scenarios::insect_accurate_sdirk2,
            &act,
            &b,
        );
    }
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
    use myolab_core::model::opensim::common::{OpenSimMuscle, OpenSimOde};
    use myolab_core::model::opensim::degroote::DeGroote;
    use myolab_core::model::opensim::millard::{Millard, MillardParams};
    use myolab_core::model::opensim::thelen::Thelen;
    let thelen = Thelen::new(myolab_core::model::opensim::thelen::ThelenParams {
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

/// One accurate-settings benchmark: `model` under the scenario's protocol with a fresh
/// integrator from `integrator` per run.
fn accurate<const N: usize, M: myolab_core::model::MuscleModel<N>, I: Integrator<N>>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    model: &M,
    integrator: fn() -> I,
    act: &myolab_core::activation::ActivationSignal,
    b: &Boundary,
) {
    g.bench_function(name, |bch| {
        bch.iter(|| simulate(model, &mut integrator(), &scenarios::protocol(act, b)).unwrap())
    });
}

/// Issue 17 item 3: 1,024 cat muscles with different parameters, one accurate simulated
/// second each, on one core (the plain loop over muscles: no batching yet).
fn population(c: &mut Criterion) {
    let mut g = c.benchmark_group("population");
    g.sample_size(10);
    baseline(&mut g);
    let pop = scenarios::cat_population(1024);
    let (act, b) = (scenarios::cat_activation(), scenarios::cat_perturbation());
    g.bench_function("population_cat_1024_perturbation", |bch| {
        bch.iter(|| {
            pop.iter()
                .map(|m| {
                    let s = simulate(
                        m,
                        &mut scenarios::cat_accurate(),
                        &scenarios::protocol(&act, &b),
                    )
                    .unwrap();
                    s.trace.column("force_N").unwrap()[500]
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group! {
    name = simulate_benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_group! {
    name = population_benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_secs(1));
    targets = population
}
criterion_main!(simulate_benches, population_benches);
