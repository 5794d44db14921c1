//! A morning's batch: 100 work-loop files (0.3 s at 10 kHz each, real DMC layout) read and
//! analysed (cycles, work, power), on two threads as `myolab analyze workloop DIR` would
//! run on this 2-core machine. Baseline: the RK4 decay of every bench, in the same run.
//! Run: `cargo bench -p myolab-io --bench analyze`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::integrate::{Decay, Integrator, Rk4};
use myolab_io::lever::{self, Corrections, LeverTrace, WorkloopOptions};
use std::f64::consts::PI;
use std::path::PathBuf;

const PROTOCOL: &str = "0.000000\tStimulus-Train\tStimulator\t.012, 300, 0.2, 4, 28\t\n0.000000\tSine Wave\tLength Out\t28, 0.5, 6\t\n0.110000\tStop\t\t\t";

fn files(dir: &std::path::Path) -> Vec<PathBuf> {
    (0..100)
        .map(|i| {
            let p = dir.join(format!("{i:03}.ddf"));
            let mut w = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
            let amp = 0.4 + 0.002 * i as f64;
            myolab_io::ddf::write_lever_file(
                &mut w,
                10_000.0,
                PROTOCOL,
                (0..3000).map(|k| {
                    let t = k as f64 / 10_000.0;
                    let ph = 2.0 * PI * 28.0 * t.min(6.0 / 28.0);
                    (-6.0 + amp * ph.sin(), 200.0 + 50.0 * ph.cos(), k % 357 < 2)
                }),
            )
            .unwrap();
            p
        })
        .collect()
}

fn analyse(paths: &[PathBuf]) -> f64 {
    let opts = WorkloopOptions {
        cycles: myolab_core::analysis::workloop::CycleDef::PeakToPeak,
        keep: vec![2, 3, 4],
        ..Default::default()
    };
    let half = paths.len() / 2;
    std::thread::scope(|s| {
        let jobs: Vec<_> = [&paths[..half], &paths[half..]]
            .into_iter()
            .map(|part| {
                let opts = &opts;
                s.spawn(move || {
                    part.iter()
                        .map(|p| {
                            let t = LeverTrace::read(p, Corrections::default()).unwrap();
                            lever::workloop(&t, opts).unwrap().mean_power_w()
                        })
                        .sum::<f64>()
                })
            })
            .collect();
        jobs.into_iter().map(|j| j.join().unwrap()).sum()
    })
}

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let paths = files(dir.path());
    let mut g = c.benchmark_group("analyze");
    g.sample_size(10);
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });
    g.bench_function(
        "workloop_batch_100_files_read_and_analysed_2_threads",
        |b| b.iter(|| analyse(black_box(&paths))),
    );
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
