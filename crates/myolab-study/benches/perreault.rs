//! Issue 6's speed figure: the whole default Perreault study on the Huxley virtual muscle
//! (67 virtual recordings, the four-stage Hill estimation, 32 inversions and predictions,
//! 14 natural trials with screening) on all cores from an empty store, with the same RK4
//! baseline as the other benches. About 20 s per iteration: 10 samples take minutes.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::integrate::{Decay, Integrator, Rk4};
use myolab_core::model::huxley::HuxleyParams;
use myolab_study::{perreault, Runner};

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("perreault_study");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(3));
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });
    g.measurement_time(std::time::Duration::from_secs(200));
    g.bench_function("default_study_from_empty_store", |b| {
        b.iter(|| {
            let dir = tempfile::tempdir().unwrap();
            let mut r = Runner::new(dir.path(), 1);
            r.progress = false;
            perreault::run(&HuxleyParams::default(), 1, &r, 20.0).unwrap()
        })
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
