//! Issue 13's speed figures: characterizing one 0.3 s, 10 kHz work loop (seven parameters:
//! F_max, the first-order activation's four, v_max and curvature) and predicting it, with the
//! RK4 baseline of the simulate bench measured in the same run; and the same for Blümel et
//! al.'s four-element model (massless) on a stick-insect-sized loop.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use myolab_core::activation::{StimulusActivation, StimulusDynamics};
use myolab_core::integrate::{Decay, Integrator, Rk4};
use myolab_core::model::{presets, TwoElement};
use myolab_fit::hill::TraceIntegrator;
use myolab_fit::trace::TraceModel;
use myolab_pipeline::characterize::{characterize, Dynamics, ModelKind, Options};
use myolab_pipeline::muscle::{classify, predict, Muscle, MuscleRecording};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

/// The truth of the pipeline's characterize tests, on a work loop of ±1 mm at 10 Hz (three
/// cycles in 0.3 s), four pulses at 300 Hz 10 ms after each length maximum, 10 kHz, force
/// noise 0.02 N.
fn work_loop() -> (Muscle, MuscleRecording) {
    let mut p = presets::cat_soleus();
    p.f_max_n = 20.0;
    p.v_max_lopt_per_s = 6.0;
    let offset = p.l_opt_mm * p.pennation_deg.to_radians().cos() + p.tendon_slack_mm;
    let truth = Muscle {
        model: TwoElement::new(p).unwrap().into(),
        length_offset_mm: offset,
        activation: StimulusActivation::new(
            StimulusDynamics::FirstOrder {
                tau_act_s: 0.012,
                tau_deact_s: 0.04,
            },
            0.003,
            0.004,
        )
        .unwrap(),
        integrator: myolab_pipeline::muscle::DEFAULT_INTEGRATOR,
    };
    record(truth, 1.0, 300.0, 0.02)
}

/// Blümel et al.'s four-element model (stick-insect muscle A, massless) with F_max 80 mN,
/// a v_max scale of 55 mm/s and c_pos 0.35 (preset 100, 40 and 0.25: what a lone loop
/// determines; the rest is the preset's), low-pass activation, on a work loop of ±0.1 mm at 10 Hz, four
/// pulses at 100 Hz 10 ms after each length maximum, 10 kHz, force noise 0.5 mN.
fn four_element_work_loop() -> (Muscle, MuscleRecording) {
    let mut p = presets::stick_insect('A').unwrap();
    p.f_max_mn = 80.0;
    p.v_max_scale_mm_per_s = 55.0;
    p.c_pos = 0.35;
    let optimum = p.optimal_ce_length_mm().unwrap();
    let truth = Muscle {
        model: myolab_pipeline::muscle::Model::FourElement(TraceModel::build(p).unwrap()),
        length_offset_mm: optimum,
        activation: StimulusActivation::new(
            StimulusDynamics::LowPass { tau_s: 0.04 },
            0.003,
            0.005,
        )
        .unwrap(),
        integrator: myolab_pipeline::muscle::DEFAULT_INTEGRATOR,
    };
    record(truth, 0.1, 100.0, 5e-4)
}

/// 0.3 s of `truth` at 10 kHz under ±`amplitude_mm` at 10 Hz, four pulses at `rate_hz` from
/// 10 ms after each length maximum, force noise of SD `noise_n`; the truth integrated at a
/// fifth of the fit's step.
fn record(
    truth: Muscle,
    amplitude_mm: f64,
    rate_hz: f64,
    noise_n: f64,
) -> (Muscle, MuscleRecording) {
    let t: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-4).collect();
    let l: Vec<f64> = t
        .iter()
        .map(|x| amplitude_mm * (2.0 * PI * 10.0 * x).sin())
        .collect();
    // on the sample grid, as a recorded stimulus channel has them
    let stimuli: Vec<f64> = (0..3)
        .flat_map(|c| (0..4).map(move |k| 0.035 + 0.1 * c as f64 + k as f64 / rate_hz))
        .map(|s: f64| (s * 1e4).round() * 1e-4)
        .collect();
    let lm: Vec<f64> = l.iter().map(|x| x + truth.length_offset_mm).collect();
    let act = truth.activation.signal(&stimuli).unwrap();
    let f = match &truth.model {
        myolab_pipeline::muscle::Model::TwoElement(m) => m.force_n(&t, &lm, &act, FINE),
        myolab_pipeline::muscle::Model::FourElement(m) => m.force_n(&t, &lm, &act, FINE),
    }
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let noise = Normal::new(0.0, noise_n).unwrap();
    let force_n: Vec<f64> = f.iter().map(|v| v + noise.sample(&mut rng)).collect();
    let rest: Vec<f64> = t
        .iter()
        .zip(&force_n)
        .filter(|(x, _)| **x < stimuli[0])
        .map(|(_, f)| *f)
        .collect();
    let rec = MuscleRecording {
        path: "work-loop-0.3s-10kHz".into(),
        kind: classify(&l, stimuli.len()),
        baseline_n: rest.iter().sum::<f64>() / rest.len() as f64,
        rest_samples: rest.len(),
        warnings: vec![],
        time_s: t,
        length_mm: l,
        force_n,
        stimuli_s: stimuli,
    };
    (truth, rec)
}

const FINE: TraceIntegrator = TraceIntegrator::Rk4 { step_s: 2e-5 };

fn bench(c: &mut Criterion) {
    let (truth, rec) = work_loop();
    let mut g = c.benchmark_group("characterize");
    g.sample_size(10);
    g.bench_function("baseline_rk4_decay_1000_steps", |b| {
        b.iter(|| {
            let mut y = [1.0];
            let mut r = Rk4::new(1e-3).unwrap();
            r.advance(&mut Decay, 0.0, black_box(1.0), &mut y).unwrap();
            y
        })
    });
    g.bench_function("characterize_work_loop_0p3s_10khz", |b| {
        b.iter(|| {
            let c = characterize(black_box(std::slice::from_ref(&rec)), &Options::default());
            c.unwrap()
        })
    });
    g.bench_function("predict_work_loop_0p3s_10khz", |b| {
        b.iter(|| predict(black_box(&truth), black_box(&rec)).unwrap())
    });
    let (truth4, rec4) = four_element_work_loop();
    let four = Options {
        model: ModelKind::FourElement,
        dynamics: Dynamics::LowPass,
        ..Options::default()
    };
    g.bench_function("characterize_four_element_work_loop_0p3s_10khz", |b| {
        b.iter(|| {
            let c = characterize(black_box(std::slice::from_ref(&rec4)), &four);
            c.unwrap()
        })
    });
    g.bench_function("predict_four_element_work_loop_0p3s_10khz", |b| {
        b.iter(|| predict(black_box(&truth4), black_box(&rec4)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
