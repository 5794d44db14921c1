//! Issue 4's speed figures: fitting the two-element model's force-length and passive
//! parameters to the Herzog-Leonard trials (the windows of examples/herzog-leonard-2002.toml),
//! and screening one trial against three references (examples/screening), with the same
//! RK4 baseline as the simulate bench, measured in the same run.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::integrate::{Decay, Integrator, Rk4};
use myolab_core::model::presets;
use myolab_core::signal::smooth::savitzky_golay;
use myolab_fit::hill::{FreeParameter, HillFit, SteadyWindow};
use myolab_fit::nnls::nnls;
use myolab_fit::{Bound, Options};
use myolab_io::csv_source::ColumnMap;
use myolab_io::open::read_recording;
use myolab_io::recording::Role;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// (time, smoothed length, force) of Herzog-Leonard trial `n`.
fn herzog(n: &str) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let map = ColumnMap {
        trial: Some(n.into()),
        ..Default::default()
    };
    let r = read_recording(
        &repo().join("data/herzog-leonard-2002/figure6-7a.csv"),
        &map,
    )
    .unwrap();
    let l = savitzky_golay(&r.time_s, r.channel(Role::Length).unwrap().1, 0.1, 2).unwrap();
    (
        r.time_s.clone(),
        l.values,
        r.channel(Role::Force).unwrap().1.to_vec(),
    )
}

fn window(n: &str, from: f64, to: f64, act: f64) -> SteadyWindow {
    let (t, l, f) = herzog(n);
    let k: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= from && t[i] <= to)
        .step_by(5)
        .collect();
    SteadyWindow {
        name: n.into(),
        activation: act,
        lengths_mm: k.iter().map(|&i| l[i]).collect(),
        velocities_mm_per_s: vec![0.0; k.len()],
        forces_n: k.iter().map(|&i| f[i]).collect(),
        weight: 1.0,
    }
}

fn herzog_problem() -> HillFit {
    let mut base = presets::cat_soleus();
    base.pe_scale = 0.02;
    let free = |name: &str, bound, initial| FreeParameter {
        name: name.into(),
        bound,
        initial,
    };
    HillFit {
        base,
        length_offset_mm: 65.0,
        stimulus_activation: None,
        history: None,
        free: vec![
            free("f_max_n", Bound::Positive, 25.0),
            free("fl_omega", Bound::Interval(0.3, 3.0), 1.26),
            free("length_offset_mm", Bound::Interval(40.0, 90.0), 65.0),
            free("pe_scale", Bound::Positive, 0.02),
            free("pe_shape", Bound::Positive, 5.0),
        ],
        steady: vec![
            window("43", 2.5, 10.0, 1.0),
            window("44", 2.5, 10.0, 1.0),
            window("45", 2.5, 4.1, 1.0),
            window("47", 2.0, 3.2, 1.0),
            window("49", 0.0, 14.99, 0.0),
            window("43", 0.0, 0.9, 0.0),
        ],
        trace: vec![],
    }
}

fn force(p: &str) -> Vec<f64> {
    let r = read_recording(&repo().join(p), &ColumnMap::default()).unwrap();
    r.channel(Role::Force).unwrap().1.to_vec()
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("cat_method");
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });
    let problem = herzog_problem();
    let fitted = problem.run(Options::default()).unwrap();
    assert!(fitted.fit.converged);
    g.bench_function("fit_herzog_fl_and_passive_5_params", |b| {
        b.iter(|| problem.run(black_box(Options::default())).unwrap())
    });
    // as `myolab fit` runs it: the Jacobian's columns on every thread
    g.bench_function("fit_herzog_fl_and_passive_5_params_all_threads", |b| {
        b.iter(|| {
            problem
                .run(black_box(Options::default().on_all_threads()))
                .unwrap()
        })
    });
    let refs: Vec<Vec<f64>> = ["10", "20", "30"]
        .iter()
        .map(|r| force(&format!("examples/screening/references/ref-{r}hz.csv")))
        .collect();
    let trial = force("examples/screening/trials/steady-25hz.csv");
    g.bench_function("screen_nnls_3_references_601_samples", |b| {
        b.iter(|| nnls(black_box(&refs), black_box(&trial)).unwrap())
    });
    g.finish();
}

criterion_group! {
    name = group;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_main!(group);
