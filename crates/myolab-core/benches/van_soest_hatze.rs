//! The van Soest-Hatze model (Reuvers & Kistemaker's rat gastrocnemius) on a recording of
//! theirs, the way `myolab predict` runs it: a 5-cycle stretch-shortening cycle at 1 Hz
//! (`SSC/GMe1_SSC_PA01_1_OR.csv`, 5 s at 2 kHz, 10,075 samples, three stimulated cycles),
//! with the improved-method parameters, RODAS3 at rtol 1e-7, atol 1e-9, 1 ms steps at most.
//! The same run measures the baseline of every bench (RK4 on `y' = −y`, 1000 steps of 1 ms).
//! `bench/van_soest_hatze/run.sh` times the authors' own scipy Radau on the same file beside
//! it and prints the ratio (BENCHMARKS.md).
//!
//! Needs `../shared/data/reuvers-2025-rat-gm/` beside the repository; without it only the
//! baseline runs, and a line says why.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::integrate::{Decay, Integrator, Rk4};
use myolab_core::model::van_soest_hatze::{
    pulse_trains, Tolerance, VanSoestHatze, VanSoestHatzeParams,
};
use std::path::Path;

fn load() -> Option<(VanSoestHatze, Vec<f64>, Vec<f64>, Vec<(f64, f64)>)> {
    let dir =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/reuvers-2025-rat-gm");
    let p: VanSoestHatzeParams = serde_json::from_str(
        &std::fs::read_to_string(dir.join("authors-model/parameters_IM.json")).ok()?,
    )
    .ok()?;
    let text = std::fs::read_to_string(dir.join("recordings/SSC/GMe1_SSC_PA01_1_OR.csv")).ok()?;
    let (mut t, mut l, mut s) = (Vec::new(), Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        t.push(v[0]);
        l.push(v[1]);
        s.push(v[2]);
    }
    // pulses at half the stimulator's range, as the readers take them
    let th = 0.5 * s.iter().cloned().fold(f64::MIN, f64::max);
    let mut pulses = Vec::new();
    let mut on: Option<f64> = None;
    for k in 1..t.len() {
        match (s[k] > th, on) {
            (true, None) => on = Some(t[k]),
            (false, Some(a)) => {
                pulses.push((a, t[k]));
                on = None;
            }
            _ => {}
        }
    }
    Some((VanSoestHatze::new(p).ok()?, t, l, pulse_trains(&pulses)))
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("van_soest_hatze");
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });
    match load() {
        None => eprintln!("van_soest_hatze_rodas3_ssc_5_cycles skipped: ../shared/data/reuvers-2025-rat-gm is absent"),
        Some((m, t, l, trains)) => {
            let run = m.simulate(&t, &l, &trains, Tolerance::default()).unwrap();
            eprintln!(
                "van_soest_hatze_rodas3_ssc_5_cycles: {} samples, {} steps ({} rejected), {} RHS, {} Jacobians",
                t.len(),
                run.stats.steps,
                run.stats.rejected_steps,
                run.stats.rhs_evaluations,
                run.stats.jacobian_evaluations
            );
            g.bench_function("van_soest_hatze_rodas3_ssc_5_cycles", |b| {
                b.iter(|| m.simulate(black_box(&t), &l, &trains, Tolerance::default()).unwrap().fsee_n[100])
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
