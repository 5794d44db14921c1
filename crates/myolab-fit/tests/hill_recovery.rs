//! The standard experiments recover known two-element parameters from simulated recordings
//! with 1 % noise (Gaussian, SD = 1 % of the recording's peak force), for several seeds.
//! Parameters not fitted are set to their true values, as they would be known from the
//! other experiments (each estimate depends on them: a wrong tendon strain shifts the
//! fibre lengths, and with them the force-length optimum). Each test prints the estimates, their errors and standard errors (`--nocapture`).

use myolab_core::activation::ActivationSignal;
use myolab_core::boundary::Boundary;
use myolab_core::integrate::Rk4;
use myolab_core::model::{presets, TwoElement, TwoElementParams};
use myolab_core::signal::LengthProgram;
use myolab_core::simulate::{simulate, Protocol};
use myolab_fit::hill::{
    FreeParameter, HillFit, SteadyWindow, TraceActivation, TraceIntegrator, TraceWindow,
    LENGTH_OFFSET,
};
use myolab_fit::{Bound, Options};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const SEEDS: [u64; 4] = [1, 2, 3, 4];
/// The true muscle-tendon length at the recording's zero.
const OFFSET: f64 = 63.0;

fn truth() -> TwoElementParams {
    let mut p = presets::cat_soleus();
    p.f_max_n = 22.0;
    p.fl_omega = 1.0;
    p.pe_scale = 0.03;
    p.pe_shape = 7.0;
    p.tendon_strain_at_fmax = 0.05;
    p.v_max_lopt_per_s = 4.0;
    p
}

/// A simulated recording: times, recorded length (about the offset), force with noise.
struct Rec {
    t: Vec<f64>,
    l: Vec<f64>,
    f: Vec<f64>,
}

fn record(p: TwoElementParams, act: f64, prog: LengthProgram, dur: f64, seed: u64) -> Rec {
    let m = TwoElement::new(p).unwrap();
    let a = ActivationSignal::prescribed(vec![0.0, dur], vec![act, act]).unwrap();
    let b = Boundary::LengthControlled(prog);
    let sim = simulate(
        &m,
        &mut Rk4::new(1e-4).unwrap(),
        &Protocol {
            activation: &a,
            excitation: None,
            boundary: &b,
            duration_s: dur,
            output_rate_hz: 200.0,
        },
    )
    .unwrap();
    let f = sim.trace.column("force_N").unwrap();
    let peak = f.iter().cloned().fold(0.0, f64::max);
    let noise = Normal::new(0.0, 0.01 * peak).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Rec {
        t: sim.trace.column("time_s").unwrap().to_vec(),
        l: sim
            .trace
            .column("length_mm")
            .unwrap()
            .iter()
            .map(|l| l - OFFSET)
            .collect(),
        f: f.iter().map(|f| f + noise.sample(&mut rng)).collect(),
    }
}

fn steady(name: &str, r: &Rec, from_s: f64, act: f64, v: f64) -> SteadyWindow {
    let k: Vec<usize> = (0..r.t.len()).filter(|&i| r.t[i] >= from_s).collect();
    SteadyWindow {
        name: name.into(),
        activation: act,
        lengths_mm: k.iter().map(|&i| r.l[i]).collect(),
        velocities_mm_per_s: vec![v; k.len()],
        forces_n: k.iter().map(|&i| r.f[i]).collect(),
        weight: 1.0,
    }
}

/// A trace window of a tetanic recording from `from_s` on.
fn tetanic_trace(name: &str, r: &Rec, from_s: f64) -> TraceWindow {
    let k: Vec<usize> = (0..r.t.len()).filter(|&i| r.t[i] >= from_s).collect();
    TraceWindow {
        name: name.into(),
        activation: TraceActivation::Constant(1.0),
        times_s: k.iter().map(|&i| r.t[i]).collect(),
        lengths_mm: k.iter().map(|&i| r.l[i]).collect(),
        forces_n: k.iter().map(|&i| r.f[i]).collect(),
        weight: 1.0,
        integrator: TraceIntegrator::Rk4 { step_s: 1e-4 },
        rest_samples: 0,
        boundary: myolab_fit::hill::TraceBoundary::Length,
    }
}

fn free(name: &str, bound: Bound, initial: f64) -> FreeParameter {
    FreeParameter {
        name: name.into(),
        bound,
        initial,
    }
}

/// Fit, print, and check every estimate: within 4 standard errors of the truth, and within
/// `rel` relative error.
fn check(problem: &HillFit, truth: &[f64], rel: f64, label: &str) {
    let r = problem.run(Options::default()).unwrap();
    assert!(r.fit.converged, "{label}: {}", r.fit.reason);
    for (k, f) in problem.free.iter().enumerate() {
        let (est, se, tv) = (r.fit.params[k], r.fit.std_errors[k], truth[k]);
        eprintln!(
            "{label}: {:<24} true {tv:>9.4}  est {est:>9.4}  err {:>+8.3} %  SE {se:.4}",
            f.name,
            100.0 * (est - tv) / tv
        );
        assert!(
            (est - tv).abs() < 4.0 * se + 1e-9,
            "{label} {}: {est} vs {tv} (SE {se})",
            f.name
        );
        assert!(
            (est - tv).abs() < rel * tv.abs(),
            "{label} {}: {est} vs {tv}",
            f.name
        );
    }
}

#[test]
fn force_length_from_isometric_plateaus() {
    let p = truth();
    for seed in SEEDS {
        let lengths = [-8.0, -4.0, 0.0, 4.0, 8.0, 12.0];
        let steady: Vec<_> = lengths
            .iter()
            .enumerate()
            .map(|(i, &dl)| {
                let rec = record(
                    p,
                    1.0,
                    LengthProgram::constant(OFFSET + dl).unwrap(),
                    1.0,
                    seed * 100 + i as u64,
                );
                steady(&format!("iso{dl}"), &rec, 0.5, 1.0, 0.0)
            })
            .collect();
        // every parameter not fitted is known (from the other experiments); the fitted ones
        // start from the preset
        let base = p;
        let problem = HillFit {
            base,
            length_offset_mm: 65.0,
            stimulus_activation: None,
            history: None,
            free: vec![
                free("f_max_n", Bound::Positive, 25.0),
                free("fl_omega", Bound::Interval(0.3, 3.0), 1.26),
                free(LENGTH_OFFSET, Bound::Interval(50.0, 80.0), 65.0),
            ],
            steady,
            trace: vec![],
        };
        check(
            &problem,
            &[22.0, 1.0, OFFSET],
            0.02,
            &format!("FL seed {seed}"),
        );
    }
}

#[test]
fn passive_force_length_from_a_slow_stretch() {
    let p = truth();
    for seed in SEEDS {
        let ramp = LengthProgram::ramp(OFFSET - 4.0, OFFSET + 14.0, 2.0, 0.5).unwrap();
        let rec = record(p, 0.0, ramp, 9.5, seed);
        let problem = HillFit {
            base: p,
            length_offset_mm: OFFSET,
            stimulus_activation: None,
            history: None,
            free: vec![
                free("pe_scale", Bound::Positive, 0.1),
                free("pe_shape", Bound::Positive, 4.0),
            ],
            steady: vec![steady("stretch", &rec, 0.6, 0.0, 2.0)],
            trace: vec![],
        };
        check(&problem, &[0.03, 7.0], 0.05, &format!("PE seed {seed}"));
    }
}

#[test]
fn series_elasticity_from_quick_releases() {
    let p = truth();
    for seed in SEEDS {
        let trace: Vec<_> = [0.6, 1.2]
            .iter()
            .enumerate()
            .map(|(i, &step)| {
                // a tetanus held at OFFSET, released by `step` mm in 2 ms at 0.5 s
                let prog = LengthProgram::ramp(OFFSET, OFFSET - step, step / 0.002, 0.5).unwrap();
                let rec = record(p, 1.0, prog, 0.6, seed * 10 + i as u64);
                tetanic_trace(&format!("release{step}"), &rec, 0.45)
            })
            .collect();
        let mut base = p;
        base.tendon_strain_at_fmax = 0.03;
        let problem = HillFit {
            base,
            length_offset_mm: OFFSET,
            stimulus_activation: None,
            history: None,
            free: vec![free(
                "tendon_strain_at_fmax",
                Bound::Interval(0.005, 0.2),
                0.03,
            )],
            steady: vec![],
            trace,
        };
        check(&problem, &[0.05], 0.03, &format!("SE seed {seed}"));
    }
}

/// Ramps are dynamic: the force changes along the ramp with the force-length curve, so the
/// tendon is not stationary and a steady-state reading of the ramp is biased (by 5 % in the
/// curvature here, measured). The ramps are therefore fitted as traces: the model is
/// integrated through each ramp and compared sample by sample.
#[test]
fn force_velocity_from_ramp_contractions() {
    let p = truth();
    for seed in SEEDS {
        let trace: Vec<_> = [10.0, 30.0, 60.0, 100.0, 140.0]
            .iter()
            .enumerate()
            .map(|(i, &speed)| {
                let dur = 12.0 / speed;
                let prog = LengthProgram::ramp(OFFSET + 6.0, OFFSET - 6.0, speed, 0.5).unwrap();
                let rec = record(p, 1.0, prog, 0.5 + dur, seed * 10 + i as u64);
                tetanic_trace(&format!("ramp{speed}"), &rec, 0.45)
            })
            .collect();
        let mut base = p;
        base.v_max_lopt_per_s = 5.0;
        base.fv_curvature = 0.3;
        let problem = HillFit {
            base,
            length_offset_mm: OFFSET,
            stimulus_activation: None,
            history: None,
            free: vec![
                free("v_max_lopt_per_s", Bound::Positive, 5.0),
                free("fv_curvature", Bound::Positive, 0.3),
            ],
            steady: vec![],
            trace,
        };
        check(
            &problem,
            &[4.0, p.fv_curvature],
            0.05,
            &format!("FV seed {seed}"),
        );
    }
}
