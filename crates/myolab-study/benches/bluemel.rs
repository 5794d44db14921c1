//! Issue 5's speed figure: the whole default Blümel study (population with its liftability
//! check, 90 activation fits, 360 scored simulations; statistics excluded, figures excluded)
//! on all cores, from an empty store, with the same RK4 baseline as the other benches.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::integrate::{Decay, Integrator, Rk4};
use myolab_study::bluemel::{self, Design, Patterns, Source};
use myolab_study::Runner;

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("bluemel_study");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(20));
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });
    g.bench_function("default_study_from_empty_store", |b| {
        b.iter(|| {
            let dir = tempfile::tempdir().unwrap();
            let patterns = Patterns::synthetic(1);
            let muscles = bluemel::virtual_population(1, &patterns);
            let design = Design {
                base_seed: 1,
                patterns,
                source: Source::Virtual { muscles },
            };
            let mut r = Runner::new(dir.path(), 1);
            r.progress = false;
            bluemel::run(&design, &r).unwrap()
        })
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
