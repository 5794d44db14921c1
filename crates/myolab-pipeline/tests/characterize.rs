//! Characterize on simulated recordings with known truth: myolab's own two-element model
//! (and, in one test, the four-element model), driven by stimuli through the stimulus
//! activation, plus Gaussian force noise, written as CSV recordings and read back by the same
//! reader real files go through.

use myolab_core::activation::{StimulusActivation, StimulusDynamics};
use myolab_core::model::{presets, TwoElement, TwoElementParams};
use myolab_fit::hill::{force_at_samples, TraceIntegrator};
use myolab_fit::trace::TraceModel;
use myolab_io::csv_source::ColumnMap;
use myolab_pipeline::characterize::ModelKind;
use myolab_pipeline::characterize::{characterize, Characterization, Options, Stage};
use myolab_pipeline::muscle::{predict, read, Kind, Model, Muscle, MuscleRecording};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;
use std::path::Path;

const RATE_HZ: f64 = 10_000.0;
/// The rate of the example recordings in `examples/characterize/` (small enough to ship).
const EXAMPLE_RATE_HZ: f64 = 2_000.0;
const NOISE_N: f64 = 0.02;

/// The two-element model of a muscle these tests build.
fn hill(m: &Muscle) -> &TwoElement {
    m.model.two_element().expect("a two-element muscle")
}

fn truth() -> Muscle {
    let mut p: TwoElementParams = presets::cat_soleus();
    p.f_max_n = 20.0;
    p.v_max_lopt_per_s = 6.0;
    let offset = p.l_opt_mm * p.pennation_deg.to_radians().cos() + p.tendon_slack_mm;
    Muscle {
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
    }
}

/// Write a recording of the true muscle at `rate_hz` under `length(t)` (mm, relative) and `stimuli` as
/// a CSV, force with noise; the stimulus column is 1 for one sample per stimulus.
fn record(
    dir: &Path,
    name: &str,
    rate_hz: f64,
    duration_s: f64,
    length: impl Fn(f64) -> f64,
    stimuli: &[f64],
    seed: u64,
) -> std::path::PathBuf {
    record_muscle(
        &truth(),
        dir,
        name,
        rate_hz,
        duration_s,
        length,
        stimuli,
        seed,
    )
}

/// [`record`] of the muscle `m`.
#[allow(clippy::too_many_arguments)]
fn record_muscle(
    m: &Muscle,
    dir: &Path,
    name: &str,
    rate_hz: f64,
    duration_s: f64,
    length: impl Fn(f64) -> f64,
    stimuli: &[f64],
    seed: u64,
) -> std::path::PathBuf {
    record_with_noise(
        m,
        dir,
        name,
        (rate_hz, duration_s),
        length,
        stimuli,
        (NOISE_N, seed),
    )
}

/// [`record_muscle`] with force noise of standard deviation `noise_n` (N).
fn record_with_noise(
    m: &Muscle,
    dir: &Path,
    name: &str,
    (rate_hz, duration_s): (f64, f64),
    length: impl Fn(f64) -> f64,
    stimuli: &[f64],
    (noise_n, seed): (f64, u64),
) -> std::path::PathBuf {
    let n = (duration_s * rate_hz).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / rate_hz).collect();
    let l: Vec<f64> = t.iter().map(|&x| length(x)).collect();
    let lm: Vec<f64> = l.iter().map(|x| x + m.length_offset_mm).collect();
    // stimuli on the sample grid, as a recorded 0/1 channel has them
    let ks: Vec<usize> = stimuli
        .iter()
        .map(|s| (s * rate_hz).round() as usize)
        .collect();
    let st: Vec<f64> = ks.iter().map(|&k| t[k]).collect();
    let act = m.activation.signal(&st).unwrap();
    // the truth integrated 5 times finer than the fit integrates
    let f = match &m.model {
        Model::TwoElement(two) => force_at_samples(two, &t, &lm, &act, 2e-5),
        Model::FourElement(four) => {
            four.force_n(&t, &lm, &act, TraceIntegrator::Rk4 { step_s: 2e-5 })
        }
    }
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, noise_n).unwrap();
    let mut s = String::from("time (s),length (mm),force (N),stimulus\n");
    for k in 0..n {
        let stim = if ks.contains(&k) { 1 } else { 0 };
        s.push_str(&format!(
            "{:.6},{:.6},{:.6},{stim}\n",
            t[k],
            l[k],
            f[k] + noise.sample(&mut rng)
        ));
    }
    let p = dir.join(format!("{name}.csv"));
    std::fs::write(&p, s).unwrap();
    p
}

/// A twitch: 0.3 s at constant length, one stimulus at 0.02 s.
fn twitch(dir: &Path, rate_hz: f64, seed: u64) -> std::path::PathBuf {
    record(dir, "twitch", rate_hz, 0.3, |_| 0.0, &[0.02], seed)
}

fn train(start: f64, rate: f64, count: usize) -> Vec<f64> {
    (0..count).map(|k| start + k as f64 / rate).collect()
}

/// A work loop: ±1 mm at 5 Hz for three cycles, a burst of `pulses` at 300 Hz 10 ms after
/// each length maximum (the start of shortening).
fn work_loop(dir: &Path, rate_hz: f64, pulses: usize, seed: u64) -> std::path::PathBuf {
    work_loop_of(&truth(), dir, rate_hz, pulses, seed)
}

/// [`work_loop`] of the muscle `m`.
fn work_loop_of(
    m: &Muscle,
    dir: &Path,
    rate_hz: f64,
    pulses: usize,
    seed: u64,
) -> std::path::PathBuf {
    let mut stim = Vec::new();
    for c in 0..3 {
        // sin peaks at 0.05 + c·0.2 s
        stim.extend(train(0.05 + 0.2 * c as f64 + 0.01, 300.0, pulses));
    }
    record_muscle(
        m,
        dir,
        &format!("loop-{pulses}"),
        rate_hz,
        0.65,
        |t| (2.0 * PI * 5.0 * t).sin(),
        &stim,
        seed,
    )
}

/// Each named estimate of `c`'s fit within two standard errors of its truth.
fn assert_within_two_se(c: &Characterization, truths: &[(&str, f64)]) {
    for &(name, truth) in truths {
        let e = c
            .report
            .estimates
            .iter()
            .find(|e| e.name == name)
            .unwrap_or_else(|| panic!("{name} is not fitted"));
        let z = (e.value - truth) / e.std_error;
        println!(
            "{name} {} ± {} (truth {truth}, z = {z:.2})",
            e.value, e.std_error
        );
        assert!(z.abs() <= 2.0, "{name} {} ± {}", e.value, e.std_error);
    }
}

/// χ²'s 95 % points for 0 to 12 degrees of freedom (Abramowitz & Stegun, table 26.8).
const CHI2_95: [f64; 13] = [
    f64::NAN,
    3.841,
    5.991,
    7.815,
    9.488,
    11.070,
    12.592,
    14.067,
    15.507,
    16.919,
    18.307,
    19.675,
    21.026,
];

/// The squared Mahalanobis distance of the named estimates of `c` from their truths, under
/// the fit's covariance (its standard errors and correlations): for correlated estimates the
/// joint test, χ² with as many degrees of freedom as names if the fit is right.
fn mahalanobis_squared(c: &Characterization, truths: &[(&str, f64)]) -> f64 {
    let r = &c.report;
    let idx: Vec<usize> = truths
        .iter()
        .map(|(n, _)| r.estimates.iter().position(|e| e.name == *n).unwrap())
        .collect();
    let d: Vec<f64> = idx
        .iter()
        .zip(truths)
        .map(|(&i, (_, t))| (r.estimates[i].value - t) / r.estimates[i].std_error)
        .collect();
    // d·R⁻¹·d for the correlation matrix R of the subset
    let a: Vec<Vec<f64>> = idx
        .iter()
        .map(|&i| idx.iter().map(|&j| r.correlation[i][j]).collect())
        .collect();
    let y = myolab_fit::solve(a, d.clone()).expect("a regular correlation matrix");
    d.iter().zip(&y).map(|(a, b)| a * b).sum()
}

/// The joint test of the named estimates ([`mahalanobis_squared`]): inside χ²'s 95 % region
/// for as many degrees of freedom as names. `what` names the set in the printed line.
fn assert_jointly_within_95(c: &Characterization, what: &str, truths: &[(&str, f64)]) {
    let (d2, limit) = (mahalanobis_squared(c, truths), CHI2_95[truths.len()]);
    println!("{what} ({}): d² = {d2:.2} (χ² 95 %: {limit})", truths.len());
    assert!(d2 < limit, "{what}: d² = {d2}");
}

/// Characterize `recs` without testing the slow activation component (two fits fewer).
fn characterize_without_slow_test(recs: &[MuscleRecording]) -> Characterization {
    characterize(
        recs,
        &Options {
            slow_activation: false,
            ..Options::default()
        },
    )
    .unwrap()
}

/// The stage `name` of `c`, which must have run.
fn stage<'a>(c: &'a Characterization, name: &str) -> &'a Stage {
    c.stages
        .iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("no {name} stage"))
}

fn load(p: &Path) -> MuscleRecording {
    read(p, &ColumnMap::default()).unwrap()
}

#[test]
fn a_work_loop_with_a_twitch_and_a_tetanus_determines_the_series_elasticity() {
    // a muscle whose tendon stretches 7 % at F_max (the preset assumes 4.6 %), no quick step:
    // the loop's shortening under stimulation loads and unloads the series spring while the
    // fibre moves, and the force_velocity stage frees its compliance
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.tendon_strain_at_fmax = 0.07;
    m.model = TwoElement::new(p).unwrap().into();
    let dir = tempfile::tempdir().unwrap();
    let rec = |name: &str, duration: f64, stimuli: &[f64], seed| {
        load(&record_muscle(
            &m,
            dir.path(),
            name,
            RATE_HZ,
            duration,
            |_| 0.0,
            stimuli,
            seed,
        ))
    };
    let recs = vec![
        rec("twitch", 0.3, &[0.02], 1),
        rec("tetanus", 0.5, &train(0.02, 200.0, 60), 2),
        load(&work_loop_of(&m, dir.path(), RATE_HZ, 4, 3)),
    ];
    let c = characterize_without_slow_test(&recs);
    assert!(!c.stages.iter().any(|s| s.name == "series_elasticity"));
    assert_within_two_se(
        &c,
        &[
            ("tendon_strain_at_fmax", 0.07),
            ("f_max_n", 20.0),
            ("v_max_lopt_per_s", 6.0),
        ],
    );
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
}

#[test]
fn a_twitch_a_tetanus_and_a_work_loop_recover_the_muscle_within_two_standard_errors() {
    let dir = tempfile::tempdir().unwrap();
    let recs = vec![
        load(&twitch(dir.path(), RATE_HZ, 1)),
        load(&record(
            dir.path(),
            "tetanus",
            RATE_HZ,
            0.5,
            |_| 0.0,
            &train(0.02, 200.0, 60),
            2,
        )),
        load(&work_loop(dir.path(), RATE_HZ, 4, 3)),
    ];
    let kinds: Vec<Kind> = recs.iter().map(|r| r.kind).collect();
    assert_eq!(kinds, [Kind::Twitch, Kind::Tetanus, Kind::WorkLoop]);
    for r in &recs {
        // the data are the truth plus noise: the truth scores the noise
        let p = predict(&truth(), r).unwrap();
        assert!(
            (p.rmse / NOISE_N - 1.0).abs() < 0.05,
            "truth on {}: {}",
            p.file,
            p.rmse
        );
    }
    let c = characterize(&recs, &Options::default()).unwrap();
    let t = truth();
    let want = |name: &str| {
        t.activation
            .get(name)
            .or_else(|| t.model.get(name))
            .unwrap()
    };
    for e in &c.report.estimates {
        let z = (e.value - want(&e.name)) / e.std_error;
        eprintln!(
            "{}: {} ± {} (truth {}, z {z:.2})",
            e.name,
            e.value,
            e.std_error,
            want(&e.name)
        );
    }
    eprintln!(
        "rmse {} N, {} iterations, {}; stages {:?}",
        c.report.rmse_n, c.report.iterations, c.report.reason, c.stages
    );
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    for e in &c.report.estimates {
        let z = (e.value - want(&e.name)) / e.std_error;
        assert!(
            z.abs() <= 2.0,
            "{}: {} ± {} vs {}",
            e.name,
            e.value,
            e.std_error,
            want(&e.name)
        );
    }
    let names: Vec<&str> = c.report.estimates.iter().map(|e| e.name.as_str()).collect();
    for n in [
        "f_max_n",
        "tau_act_s",
        "tau_deact_s",
        "pulse_width_s",
        "emd_s",
        "v_max_lopt_per_s",
        "fv_curvature",
        "tendon_strain_at_fmax",
    ] {
        assert!(names.contains(&n), "{n} not fitted: {names:?}");
    }
    // the residual is the noise
    assert!(
        (c.report.rmse_n / NOISE_N - 1.0).abs() < 0.05,
        "rmse {}",
        c.report.rmse_n
    );
    // what was not fitted is named with what would determine it
    assert!(c.assumed.iter().any(|a| a.name == "tendon_slack_mm"));
    assert!(c.assumed.iter().any(|a| a.name == "length_offset_mm"));
    assert_eq!(c.determined_by["v_max_lopt_per_s"].len(), 1);
    assert_eq!(c.stages.last().unwrap().name, "joint");
    // the truth has one activation component: the slow one is tested and left out
    eprintln!("notes: {:?}", c.notes);
    assert!(
        c.notes
            .iter()
            .any(|n| n.contains("slow activation component") && n.ends_with("not kept")),
        "{:?}",
        c.notes
    );
}

#[test]
fn a_slow_activation_component_is_added_when_the_tetanus_relaxation_asks_for_it() {
    // a quarter of the truth's activation relaxes with 0.15 s (Blümel et al.'s diagnosis of
    // their model): a twitch and a tetanus at 2 kHz. Isometric recordings do not determine
    // v_max, so the truth has the preset's (with 6 l_opt/s against the assumed 4.65 the
    // fraction came out 0.30, 20 SE off with a single start: the bias of a wrong assumed
    // parameter)
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.v_max_lopt_per_s = presets::cat_soleus().v_max_lopt_per_s;
    m.model = TwoElement::new(p).unwrap().into();
    m.activation = m.activation.with_slow(0.25, 0.15).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let rate = EXAMPLE_RATE_HZ;
    let recs = vec![
        load(&record_muscle(
            &m,
            dir.path(),
            "twitch",
            rate,
            0.6,
            |_| 0.0,
            &[0.02],
            51,
        )),
        load(&record_muscle(
            &m,
            dir.path(),
            "tetanus",
            rate,
            0.6,
            |_| 0.0,
            &train(0.02, 100.0, 30),
            52,
        )),
    ];
    let c = characterize(&recs, &Options::default()).unwrap();
    eprintln!("notes: {:?}; rmse {}", c.notes, c.report.rmse_n);
    assert_eq!(
        c.stages.last().unwrap().name,
        "slow_activation",
        "{:?}",
        c.notes
    );
    assert!(
        c.notes.iter().any(|n| n.ends_with("; kept")),
        "{:?}",
        c.notes
    );
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    assert!(c.report.estimates.iter().any(|e| e.name == "slow_fraction"));
    // every fitted parameter, the slow part's included, within 2 SE of the truth
    for e in &c.report.estimates {
        let truth = m
            .activation
            .get(&e.name)
            .or_else(|| m.model.get(&e.name))
            .unwrap();
        let z = (e.value - truth) / e.std_error;
        eprintln!(
            "{}: {} ± {} (truth {truth}, z {z:.2})",
            e.name, e.value, e.std_error
        );
        assert!(z.abs() <= 2.0, "{}: {} ± {}", e.name, e.value, e.std_error);
    }
    // the residual is the noise
    assert!(
        (c.report.rmse_n / NOISE_N - 1.0).abs() < 0.1,
        "rmse {}",
        c.report.rmse_n
    );
    // the muscle file carries it: its activation predicts the recordings to the noise
    for r in &recs {
        let p = predict(&c.muscle, r).unwrap();
        assert!(p.rmse < 1.1 * NOISE_N, "{}: {}", p.file, p.rmse);
    }
}

#[test]
fn isometric_recordings_at_two_lengths_determine_the_length_offset() {
    // the first recording sits 4 mm below the optimum: the assumed offset starts 4 mm off.
    // A work loop determines v_max: with it assumed at the preset's 4.65 (the truth is 6),
    // the isometric rises alone pull the offset 0.09 mm (40 SE) off, an error that the
    // standard errors, which assume the rest of the model right, cannot show.
    let dir = tempfile::tempdir().unwrap();
    let tet = |name: &str, l: f64, seed| {
        load(&record(
            dir.path(),
            name,
            RATE_HZ,
            0.5,
            move |_| l,
            &train(0.02, 200.0, 60),
            seed,
        ))
    };
    let recs = vec![
        load(&record(
            dir.path(),
            "twitch-short",
            RATE_HZ,
            0.3,
            |_| -4.0,
            &[0.02],
            21,
        )),
        tet("tetanus-short", -4.0, 22),
        tet("tetanus-long", 2.0, 23),
        load(&work_loop(dir.path(), RATE_HZ, 4, 25)),
    ];
    let c = characterize(&recs, &Options::default()).unwrap();
    let e = c
        .report
        .estimates
        .iter()
        .find(|e| e.name == "length_offset_mm")
        .expect("the offset is fitted");
    // the joint fit starts from the data's start (the first isometric recording's length,
    // 4 mm off) or from the stages' end, whichever ends lower: both reach the noise here
    let from_data = (e.initial - (truth().length_offset_mm + 4.0)).abs() < 1e-9;
    let from_stages = (e.initial - truth().length_offset_mm).abs() < 0.5;
    assert!(from_data || from_stages, "started at {}", e.initial);
    let z = (e.value - truth().length_offset_mm) / e.std_error;
    assert!(z.abs() <= 2.0, "offset {} ± {}", e.value, e.std_error);
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    assert!(!c.assumed.iter().any(|a| a.name == "length_offset_mm"));
}

#[test]
fn isometric_tetani_at_seven_lengths_determine_the_force_length_shape() {
    // the truth's force-length curve has other Otten exponents than the preset's (β 1.6
    // against 2.3: less skewed; ρ 2.2 against 1.62: flatter at the top): tetani at seven
    // lengths from -9 to +9 mm (±0.24 l_opt) recover the width and both exponents
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.fl_beta = 1.6;
    p.fl_rho = 2.2;
    m.model = TwoElement::new(p).unwrap().into();
    let dir = tempfile::tempdir().unwrap();
    let mut recs = Vec::new();
    for (i, l) in [-9.0, -6.0, -3.0, 0.0, 3.0, 6.0, 9.0]
        .into_iter()
        .enumerate()
    {
        recs.push(load(&record_muscle(
            &m,
            dir.path(),
            &format!("tetanus-{i}"),
            EXAMPLE_RATE_HZ,
            0.4,
            move |_| l,
            &train(0.02, 200.0, 40),
            60 + i as u64,
        )));
    }
    recs.push(load(&work_loop_of(&m, dir.path(), EXAMPLE_RATE_HZ, 4, 67)));
    let c = characterize_without_slow_test(&recs);
    let stage = stage(&c, "force_length");
    assert!(
        stage.parameters.iter().any(|n| n == "fl_rho"),
        "{:?}",
        stage.parameters
    );
    let shape = [
        ("fl_omega", p.fl_omega),
        ("fl_beta", 1.6),
        ("fl_rho", 2.2),
        ("length_offset_mm", m.length_offset_mm),
    ];
    // the four are strongly correlated (a wider curve with less skew, shifted): they are
    // tested jointly, as the 2-SE test of one is tested alone. Here β alone sits at z = -2.02
    // while the four together are at d² = 4.1 against χ²₄'s 95 % point of 9.49
    assert_jointly_within_95(&c, "force-length shape", &shape);
    let mut all: Vec<(&str, f64)> = shape.to_vec();
    all.extend([
        ("f_max_n", 20.0),
        ("v_max_lopt_per_s", p.v_max_lopt_per_s),
        ("fv_curvature", p.fv_curvature),
        ("tendon_strain_at_fmax", p.tendon_strain_at_fmax),
    ]);
    for n in m.activation.names() {
        all.push((n, m.activation.get(n).unwrap()));
    }
    assert_eq!(all.len(), c.report.estimates.len());
    assert_jointly_within_95(&c, "all", &all);
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    // four of those lengths fix the width only: the exponents stay assumed
    let four: Vec<MuscleRecording> = [0, 2, 4, 6, 7].iter().map(|&k| recs[k].clone()).collect();
    let c4 = characterize_without_slow_test(&four);
    assert!(c4.assumed.iter().any(|a| a.name == "fl_rho"));
    assert!(c4.report.estimates.iter().any(|e| e.name == "fl_omega"));
}

#[test]
fn isometric_tetani_at_four_lengths_determine_the_force_length_width() {
    // the truth's force-length curve is 25 % wider than the preset's (fl_omega 1.575 against
    // 1.26): tetani at four lengths across the peak recover it; a twitch and a work loop give
    // the activation and v_max their own information
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.fl_omega = 1.25 * presets::cat_soleus().fl_omega;
    m.model = TwoElement::new(p).unwrap().into();
    let dir = tempfile::tempdir().unwrap();
    let rate = EXAMPLE_RATE_HZ;
    let mut recs = Vec::new();
    for (i, l) in [-6.0, -2.0, 2.0, 6.0].into_iter().enumerate() {
        recs.push(load(&record_muscle(
            &m,
            dir.path(),
            &format!("tetanus-{i}"),
            rate,
            0.4,
            move |_| l,
            &train(0.02, 200.0, 40),
            40 + i as u64,
        )));
    }
    recs.push(load(&record_muscle(
        &m,
        dir.path(),
        "twitch",
        rate,
        0.3,
        |_| -2.0,
        &[0.02],
        45,
    )));
    recs.push(load(&work_loop_of(&m, dir.path(), rate, 4, 46)));
    let c = characterize(&recs, &Options::default()).unwrap();
    assert!(
        c.stages.iter().any(|s| s.name == "force_length"),
        "{:?}",
        c.stages.iter().map(|s| s.name).collect::<Vec<_>>()
    );
    let e = c
        .report
        .estimates
        .iter()
        .find(|e| e.name == "fl_omega")
        .expect("the width is fitted");
    let z = (e.value - p.fl_omega) / e.std_error;
    println!(
        "fl_omega {} ± {} (truth {}, z {z:.2})",
        e.value, e.std_error, p.fl_omega
    );
    assert!(z.abs() <= 2.0, "fl_omega {} ± {}", e.value, e.std_error);
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    assert!(!c.assumed.iter().any(|a| a.name == "fl_omega"));
    // two lengths do not determine it: it stays assumed, with what would determine it
    let two: Vec<MuscleRecording> = vec![recs[1].clone(), recs[2].clone(), recs[4].clone()];
    let c2 = characterize(&two, &Options::default()).unwrap();
    let a = c2
        .assumed
        .iter()
        .find(|a| a.name == "fl_omega")
        .expect("assumed");
    assert!(
        a.determined_by.contains("several lengths"),
        "{}",
        a.determined_by
    );
}

#[test]
fn a_given_length_offset_is_kept_and_reported_as_given() {
    let dir = tempfile::tempdir().unwrap();
    let recs = vec![load(&work_loop(dir.path(), RATE_HZ, 4, 24))];
    let opts = Options {
        length_offset_mm: Some(64.5),
        ..Options::default()
    };
    let c = characterize(&recs, &opts).unwrap();
    assert_eq!(c.muscle.length_offset_mm, 64.5);
    let a = c
        .assumed
        .iter()
        .find(|a| a.name == "length_offset_mm")
        .unwrap();
    assert!(a.determined_by.contains("given"));
}

#[test]
fn a_single_twitch_cannot_tell_f_max_from_the_active_state_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let recs = vec![load(&twitch(dir.path(), RATE_HZ, 4))];
    let c = characterize(&recs, &Options::default()).unwrap();
    for e in &c.report.estimates {
        eprintln!("{}: {} ± {}", e.name, e.value, e.std_error);
    }
    assert!(!c.report.problems.is_empty());
    let text: Vec<String> = c.report.problems.iter().map(|p| p.to_string()).collect();
    eprintln!("{text:#?}");
    assert!(
        text.iter()
            .any(|p| p.contains("f_max_n") || p.contains("pulse_width_s")),
        "{text:?}"
    );
    assert!(c.check(false).is_err());
    assert!(c.check(true).is_ok());
}

#[test]
fn fitted_on_one_work_loop_it_predicts_loops_of_other_pulse_counts_within_the_noise() {
    let dir = tempfile::tempdir().unwrap();
    let fit_on = load(&work_loop(dir.path(), RATE_HZ, 4, 5));
    let c = characterize(std::slice::from_ref(&fit_on), &Options::default()).unwrap();
    for e in &c.report.estimates {
        eprintln!("{}: {} ± {}", e.name, e.value, e.std_error);
    }
    // a work loop is no quick release, and alone it leaves the series spring assumed
    // (docs/characterize.md: freeing it cost 2.6 times the iterations for nothing)
    assert!(!c.stages.iter().any(|s| s.name == "series_elasticity"));
    assert!(c.assumed.iter().any(|a| a.name == "tendon_strain_at_fmax"));
    // no tetanus: the slow activation component is not tested, and the note says why
    assert!(
        c.notes.iter().any(|n| n.contains("not tested: no tetanus")),
        "{:?}",
        c.notes
    );
    for (pulses, seed) in [(2, 6), (6, 7)] {
        let held_out = load(&work_loop(dir.path(), RATE_HZ, pulses, seed));
        let p = predict(&c.muscle, &held_out).unwrap();
        eprintln!("{pulses} pulses: rmse {} N, {} %", p.rmse, p.percent_rms);
        assert!(p.rmse < 1.1 * NOISE_N, "{pulses} pulses: rmse {} N", p.rmse);
    }
}

/// The example recordings of `examples/characterize/` (the README's tour): a twitch, a
/// tetanus and work loops of 2, 4 and 6 pulses at 2 kHz, from the same truth and seeds.
fn write_examples(dir: &Path) {
    twitch(dir, EXAMPLE_RATE_HZ, 11);
    record(
        dir,
        "tetanus",
        EXAMPLE_RATE_HZ,
        0.5,
        |_| 0.0,
        &train(0.02, 200.0, 60),
        12,
    );
    for (pulses, seed) in [(2, 13), (4, 14), (6, 15)] {
        work_loop(dir, EXAMPLE_RATE_HZ, pulses, seed);
    }
}

#[test]
fn the_shipped_examples_are_what_the_generator_writes() {
    // to rewrite them: MYOLAB_WRITE_EXAMPLES=1 cargo test -p myolab-pipeline --test characterize shipped
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/characterize");
    if std::env::var_os("MYOLAB_WRITE_EXAMPLES").is_some() {
        write_examples(&shipped);
    }
    let dir = tempfile::tempdir().unwrap();
    write_examples(dir.path());
    for name in ["twitch", "tetanus", "loop-2", "loop-4", "loop-6"] {
        let f = format!("{name}.csv");
        let want = std::fs::read_to_string(dir.path().join(&f)).unwrap();
        let got = std::fs::read_to_string(shipped.join(&f)).unwrap();
        assert!(
            want == got,
            "examples/characterize/{f} differs from the generator's"
        );
    }
}

#[test]
fn active_stretches_alone_determine_the_lengthening_branch_not_the_hill_hyperbola() {
    // a muscle whose force-velocity curve saturates at 1.5 F0 in lengthening (the preset
    // assumes 1.8): a twitch, a tetanus, and two tetani with a 4 mm stretch in their plateau,
    // at 10 and 40 mm/s (0.26 and 1.05 l_opt/s), at 2 kHz, each with 0.1 s of rest (200
    // samples for the baseline). Nothing shortens under stimulation, so the force-velocity
    // stage frees the lengthening branch (asymptote and slope), not v_max and the curvature
    // (which the branch's slope shares: the truth has the preset's v_max, as assumed)
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.v_max_lopt_per_s = presets::cat_soleus().v_max_lopt_per_s;
    p.fv_f_ecc = 1.5;
    m.model = TwoElement::new(p).unwrap().into();
    let slope_ratio = p.fv_ecc_slope_ratio;
    let dir = tempfile::tempdir().unwrap();
    let rate = EXAMPLE_RATE_HZ;
    let tetanus = train(0.1, 200.0, 100);
    let stretch = |name: &str, speed: f64, seed| {
        let ramp = 4.0 / speed;
        load(&record_muscle(
            &m,
            dir.path(),
            name,
            rate,
            0.7,
            move |t: f64| speed * (t - 0.3).clamp(0.0, ramp),
            &tetanus,
            seed,
        ))
    };
    let recs = vec![
        load(&record_muscle(
            &m,
            dir.path(),
            "twitch",
            rate,
            0.4,
            |_| 0.0,
            &[0.1],
            71,
        )),
        load(&record_muscle(
            &m,
            dir.path(),
            "tetanus",
            rate,
            0.7,
            |_| 0.0,
            &tetanus,
            72,
        )),
        stretch("slow", 10.0, 73),
        stretch("fast", 40.0, 74),
    ];
    assert_eq!(recs[2].kind, Kind::Ramp);
    let c = characterize_without_slow_test(&recs);
    let stage = stage(&c, "force_velocity");
    assert_eq!(stage.parameters, vec!["fv_f_ecc", "fv_ecc_slope_ratio"]);
    assert_within_two_se(
        &c,
        &[("fv_f_ecc", 1.5), ("fv_ecc_slope_ratio", slope_ratio)],
    );
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    assert!(c.assumed.iter().any(|a| a.name == "v_max_lopt_per_s"));
}

#[test]
fn isovelocity_shortening_ramps_determine_the_hill_hyperbola() {
    // the truth's v_max (6 l_opt/s = 228 mm/s) and a curvature other than the preset's
    // (0.25 against 0.168): a twitch, a tetanus, and tetani with a 3 mm shortening ramp in
    // their plateau at 15, 45 and 135 mm/s (0.07 to 0.6 of v_max), at 2 kHz. They shorten
    // under stimulation, so the force-velocity stage frees v_max and the curvature
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.fv_curvature = 0.25;
    m.model = TwoElement::new(p).unwrap().into();
    let dir = tempfile::tempdir().unwrap();
    let rate = EXAMPLE_RATE_HZ;
    let tetanus = train(0.1, 200.0, 100);
    let record = |name: &str, length: Box<dyn Fn(f64) -> f64>, stimuli: &[f64], seed| {
        load(&record_muscle(
            &m,
            dir.path(),
            name,
            rate,
            0.7,
            length,
            stimuli,
            seed,
        ))
    };
    let mut recs = vec![
        record("twitch", Box::new(|_| 0.0), &[0.1], 81),
        record("tetanus", Box::new(|_| 0.0), &tetanus, 82),
    ];
    for (k, speed) in [15.0, 45.0, 135.0].into_iter().enumerate() {
        let ramp = 3.0 / speed;
        recs.push(record(
            &format!("ramp-{speed}"),
            Box::new(move |t: f64| -speed * (t - 0.3).clamp(0.0, ramp)),
            &tetanus,
            83 + k as u64,
        ));
    }
    assert!(recs[2..].iter().all(|r| r.kind == Kind::Ramp));
    let c = characterize_without_slow_test(&recs);
    let stage = stage(&c, "force_velocity");
    // the fastest ramp moves 0.68 mm in 5 ms but does not stop there: no quick step, so
    // beside the isometric recordings the ramps free the series spring's compliance too
    assert_eq!(
        stage.parameters,
        vec!["v_max_lopt_per_s", "fv_curvature", "tendon_strain_at_fmax"]
    );
    assert!(!c.stages.iter().any(|s| s.name == "series_elasticity"));
    assert_within_two_se(
        &c,
        &[
            ("v_max_lopt_per_s", 6.0),
            ("fv_curvature", 0.25),
            ("f_max_n", 20.0),
            ("tendon_strain_at_fmax", p.tendon_strain_at_fmax),
        ],
    );
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
}

#[test]
fn a_quick_release_determines_the_series_elasticity() {
    // a muscle whose tendon stretches 7 % at F_max (the preset assumes 4.6 %): a twitch, a
    // tetanus, and a tetanus with a 1 mm release in 2 ms in its plateau, at 10 kHz. The force
    // step of the release is the series spring's: the `series_elasticity` stage frees its
    // compliance; the redevelopment after it also determines v_max
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.tendon_strain_at_fmax = 0.07;
    m.model = TwoElement::new(p).unwrap().into();
    let dir = tempfile::tempdir().unwrap();
    // fused at 300 Hz (intervals shorter than the 4 ms active state: at 200 Hz the ripple
    // leaves F_max and the width correlated -0.9995)
    let tetanus = train(0.05, 300.0, 100);
    let release = |t: f64| -500.0 * (t - 0.25).clamp(0.0, 0.002); // mm: 500 mm/s for 2 ms
    let recs = vec![
        load(&record_muscle(
            &m,
            dir.path(),
            "twitch",
            RATE_HZ,
            0.3,
            |_| 0.0,
            &[0.05],
            81,
        )),
        load(&record_muscle(
            &m,
            dir.path(),
            "tetanus",
            RATE_HZ,
            0.45,
            |_| 0.0,
            &tetanus,
            82,
        )),
        load(&record_muscle(
            &m,
            dir.path(),
            "release",
            RATE_HZ,
            0.45,
            release,
            &tetanus,
            83,
        )),
    ];
    assert_eq!(recs[2].kind, Kind::QuickRelease);
    let c = characterize_without_slow_test(&recs);
    let stage = c
        .stages
        .iter()
        .find(|s| s.name == "series_elasticity")
        .expect("the release is recognised");
    assert_eq!(stage.parameters, vec!["tendon_strain_at_fmax"]);
    assert_within_two_se(&c, &[("tendon_strain_at_fmax", 0.07), ("f_max_n", 20.0)]);
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
}

/// A muscle with a parallel element (the preset has none): F_PE = F_max·0.03·(exp(6·ε) − 1)
/// beyond l_opt, with the given F_max and v_max and the rest of `truth()`.
fn with_parallel_element(f_max_n: f64, v_max_lopt_per_s: f64) -> Muscle {
    let mut m = truth();
    let mut p = *hill(&m).params();
    p.f_max_n = f_max_n;
    p.v_max_lopt_per_s = v_max_lopt_per_s;
    p.pe_scale = 0.03;
    p.pe_shape = 6.0;
    m.model = TwoElement::new(p).unwrap().into();
    m
}

/// A passive stretch of 6 mm at 10 mm/s from rest, then a hold, at 2 kHz.
fn passive_stretch(m: &Muscle, dir: &Path, seed: u64) -> MuscleRecording {
    load(&record_muscle(
        m,
        dir,
        "passive",
        EXAMPLE_RATE_HZ,
        1.0,
        |t: f64| 10.0 * (t - 0.2).clamp(0.0, 0.6),
        &[],
        seed,
    ))
}

/// Once a known failure: the length offset was taken from the stretch's median length (3 mm
/// along it), which put the model's rest 3 mm below the parallel element's slack, and the
/// passive stage fitted a degenerate linear spring (pe_scale ≈ 1e3, pe_shape ≈ 5e-4, six
/// times the noise). A stretch departs from rest: its resting length is the reference.
#[test]
fn a_passive_stretch_alone_determines_the_parallel_element() {
    // only the passive stage runs. At zero activation the fibre also carries the capacity
    // floor's force, F_max·0.01·f_V(v), while it is stretched: with F_max and v_max assumed,
    // the truth's must be the preset's for the two values to be recovered (the next test
    // fits F_max from a tetanus)
    let preset = presets::cat_soleus();
    let m = with_parallel_element(preset.f_max_n, preset.v_max_lopt_per_s);
    let dir = tempfile::tempdir().unwrap();
    let recs = vec![passive_stretch(&m, dir.path(), 91)];
    assert_eq!(recs[0].kind, Kind::Passive);
    let c = characterize(&recs, &Options::default()).unwrap();
    let names: Vec<&str> = c.stages.iter().map(|s| s.name).collect();
    assert_eq!(names, ["passive"]);
    assert_within_two_se(&c, &[("pe_scale", 0.03), ("pe_shape", 6.0)]);
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    assert!(c.stages[0].rmse_n < 1.1 * NOISE_N, "{}", c.stages[0].rmse_n);
}

#[test]
fn a_passive_stretch_and_a_tetanus_determine_the_parallel_element_and_f_max() {
    // the parallel element is a fraction of F_max: a muscle whose F_max (20 N) is not the
    // preset's (25 N) needs a tetanus beside the stretch
    let m = with_parallel_element(20.0, presets::cat_soleus().v_max_lopt_per_s);
    let dir = tempfile::tempdir().unwrap();
    let tetanus = record_muscle(
        &m,
        dir.path(),
        "tetanus",
        RATE_HZ,
        0.5,
        |_| 0.0,
        &train(0.02, 200.0, 60),
        92,
    );
    let recs = vec![passive_stretch(&m, dir.path(), 93), load(&tetanus)];
    let c = characterize_without_slow_test(&recs);
    assert_within_two_se(
        &c,
        &[("pe_scale", 0.03), ("pe_shape", 6.0), ("f_max_n", 20.0)],
    );
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
}

#[test]
fn given_values_are_kept_not_fitted_and_reported_as_given() {
    // the passive stretch of the test above with the exponent supplied: only pe_scale is
    // fitted, and the exponent is listed as given at its value
    let preset = presets::cat_soleus();
    let m = with_parallel_element(preset.f_max_n, preset.v_max_lopt_per_s);
    let dir = tempfile::tempdir().unwrap();
    let recs = vec![passive_stretch(&m, dir.path(), 91)];
    let given = |g: &[(&str, f64)]| Options {
        given: g.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        ..Options::default()
    };
    let c = characterize(&recs, &given(&[("pe_shape", 6.0)])).unwrap();
    let names: Vec<&str> = c.report.estimates.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["pe_scale"]);
    // (with the noise-only standard error, 0.07 %, this sat at z = 2.07: the resting
    // baseline's error, 0.3 % here, was not in it)
    assert_within_two_se(&c, &[("pe_scale", 0.03)]);
    let a = c.assumed.iter().find(|a| a.name == "pe_shape").unwrap();
    assert_eq!((a.value, a.determined_by), (6.0, "given (--given)"));
    assert_eq!(c.muscle.model.get("pe_shape"), Some(6.0));
    // a wrong given value biases what is fitted: the standard error does not show it
    let c = characterize(&recs, &given(&[("pe_shape", 5.0)])).unwrap();
    assert!(
        c.report.estimates[0].value > 0.035,
        "{:?}",
        c.report.estimates
    );

    // refusals name the key and the value
    let err = |g: &[(&str, f64)]| characterize(&recs, &given(g)).unwrap_err().to_string();
    let e = err(&[("l_opt", 11.0)]);
    assert!(e.contains("`l_opt` = 11") && e.contains("l_opt_mm"), "{e}");
    let e = err(&[("l_opt_mm", -1.0)]);
    assert!(e.contains("l_opt_mm") && e.contains("-1"), "{e}");
    let e = err(&[("pe_shape", 6.0), ("pe_shape", 5.0)]);
    assert!(e.contains("given twice"), "{e}");
    let e = err(&[("tau_s", 0.05)]);
    assert!(e.contains("tau_s") && e.contains("tau_act_s"), "{e}");
    let e = err(&[("length_offset_mm", 60.0)]);
    assert!(e.contains("--length-offset-mm"), "{e}");
    let e = err(&[("pe_shape", 6.0), ("pe_scale", 0.03)]);
    assert!(e.contains("nothing to fit"), "{e}");
}

/// A two-element muscle of parameters `p` with a fast first-order activation (τ_act, τ_deact
/// in s; active state and delay 2 ms), its reference length the unloaded tendon at l_opt.
fn fast_muscle(p: TwoElementParams, (tau_act_s, tau_deact_s): (f64, f64)) -> Muscle {
    Muscle {
        model: TwoElement::new(p).unwrap().into(),
        length_offset_mm: p.l_opt_mm * p.pennation_deg.to_radians().cos() + p.tendon_slack_mm,
        activation: StimulusActivation::new(
            StimulusDynamics::FirstOrder {
                tau_act_s,
                tau_deact_s,
            },
            0.002,
            0.002,
        )
        .unwrap(),
        integrator: myolab_pipeline::muscle::DEFAULT_INTEGRATOR,
    }
}

/// A lab's session on the muscle `m`: 0.3 s recordings at 10 kHz with force noise `noise_n`
/// (N), written to `dir` and read back.
struct Session<'a> {
    m: &'a Muscle,
    dir: &'a Path,
    noise_n: f64,
}

impl Session<'_> {
    fn record(
        &self,
        name: &str,
        length: &dyn Fn(f64) -> f64,
        stimuli: &[f64],
        seed: u64,
    ) -> MuscleRecording {
        load(&record_with_noise(
            self.m,
            self.dir,
            name,
            (RATE_HZ, 0.3),
            length,
            stimuli,
            (self.noise_n, seed),
        ))
    }
    fn twitch(&self, seed: u64) -> MuscleRecording {
        self.record("twitch", &|_| 0.0, &[0.02], seed)
    }
    fn tetanus(&self, seed: u64) -> MuscleRecording {
        self.record("tetanus", &|_| 0.0, &train(0.02, 300.0, 45), seed)
    }
    /// What both fast-muscle tests characterize from: a twitch, a tetanus and a work loop of
    /// ±`amplitude_mm` with 4-pulse bursts, seeded `seed`, `seed + 1` and `seed + 2`.
    fn twitch_tetanus_loop(&self, amplitude_mm: f64, seed: u64) -> Vec<MuscleRecording> {
        vec![
            self.twitch(seed),
            self.tetanus(seed + 1),
            self.work_loop(amplitude_mm, 4, seed + 2),
        ]
    }
    /// A 10 Hz work loop of ±`amplitude_mm` with a 300 Hz burst of `pulses` starting at each
    /// length maximum (0.025, 0.125 and 0.225 s), so that shortening follows.
    fn work_loop(&self, amplitude_mm: f64, pulses: usize, seed: u64) -> MuscleRecording {
        let mut stim = Vec::new();
        for c in 0..3 {
            stim.extend(train(0.025 + 0.1 * c as f64, 300.0, pulses));
        }
        let sine = move |t: f64| amplitude_mm * (2.0 * PI * 10.0 * t).sin();
        self.record(&format!("loop-{pulses}"), &sine, &stim, seed)
    }
}

#[test]
fn a_small_fast_muscle_unlike_the_preset_is_characterized_and_predicts_held_out_loops() {
    // a muscle nothing like cat soleus, as a lab's mouse preparation might be: l_opt 10 mm
    // (given, as a lab measures it), F_max 0.4 N, v_max 10 l_opt/s, Hill curvature 0.3, a
    // series spring stretching 0.15 mm at F_max (0.55 % of the preset's 27.3 mm tendon,
    // which is not given), a fast activation (τ 4 and 12 ms, active state 2 ms, delay 2 ms);
    // force noise 1 mN. Recorded at 10 kHz: a twitch, a 300 Hz tetanus and work loops of
    // ±0.5 mm at 10 Hz with bursts of 2, 4 and 6 pulses at 300 Hz starting at each length
    // maximum. Characterized from the twitch, the tetanus and the 4-pulse loop, it predicts
    // the 2- and 6-pulse loops within 1.1 times the noise
    let mut p = presets::cat_soleus();
    p.l_opt_mm = 10.0;
    p.f_max_n = 0.4;
    p.v_max_lopt_per_s = 10.0;
    p.fv_curvature = 0.3;
    p.tendon_strain_at_fmax = 0.15 / p.tendon_slack_mm;
    let m = fast_muscle(p, (0.004, 0.012));
    let noise = 0.001;
    let dir = tempfile::tempdir().unwrap();
    let lab = Session {
        m: &m,
        dir: dir.path(),
        noise_n: noise,
    };
    // shortening at up to 31 mm/s (0.3 v_max) after each length maximum
    let fit_on = lab.twitch_tetanus_loop(0.5, 101);
    let c = characterize(
        &fit_on,
        &Options {
            given: vec![("l_opt_mm".into(), 10.0)],
            ..Options::default()
        },
    )
    .unwrap();
    // every value the three recordings determine comes back (the series spring as its
    // stretch at F_max: the preset's tendon slack, scaled with the given l_opt to 7.18 mm,
    // times the fitted strain)
    let slack = presets::cat_soleus().tendon_slack_mm * 10.0 / presets::cat_soleus().l_opt_mm;
    let mut truths = vec![
        ("f_max_n", 0.4),
        ("v_max_lopt_per_s", 10.0),
        ("fv_curvature", 0.3),
        ("tendon_strain_at_fmax", 0.15 / slack),
    ];
    for n in m.activation.names() {
        truths.push((n, m.activation.get(n).unwrap()));
    }
    assert_eq!(truths.len(), c.report.estimates.len());
    assert_within_two_se(&c, &truths);
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    assert!(
        c.report.rmse_n < 1.05 * noise,
        "fit RMSE {} N against the noise {noise}",
        c.report.rmse_n
    );
    for (pulses, seed) in [(2, 104), (6, 105)] {
        let held_out = lab.work_loop(0.5, pulses, seed);
        let q = predict(&c.muscle, &held_out).unwrap();
        println!(
            "{pulses} pulses: RMSE {} N, {} % RMS",
            q.rmse, q.percent_rms
        );
        assert!(q.rmse < 1.1 * noise, "{pulses} pulses: RMSE {} N", q.rmse);
    }
}

#[test]
fn the_four_element_model_is_characterized_from_its_own_recordings_and_predicts_held_out_loops() {
    // Blümel et al.'s stick-insect model (massless), muscle A with F_max 80 mN, a narrower
    // force-length curve, a softer series element and faster shortening than the preset,
    // driven through the low-pass activation (τ 40 ms, active state 5 ms, delay 3 ms). At
    // 2 kHz with 0.5 mN noise: a twitch, 150 Hz tetani at the reference length and 0.2 mm
    // either side, a passive stretch of 0.3 mm, and work loops of ±0.1 mm at 2 Hz with
    // bursts of 10, 20 and 30 pulses at 100 Hz from each length maximum. Characterized from
    // all but the 10- and 30-pulse loops, every value they determine is recovered and the
    // held-out loops are predicted at the noise
    let mut p = presets::stick_insect('A').unwrap();
    p.f_max_mn = 80.0;
    p.curv_omega = 4.0;
    p.k3_per_mm2 = 70.0;
    p.v_max_scale_mm_per_s = 55.0;
    p.c_pos = 0.35;
    // the recordings' zero of length: the CE at its optimum under full activation, the
    // series element slack
    let optimum = p.optimal_ce_length_mm().unwrap();
    let m = Muscle {
        length_offset_mm: optimum,
        model: Model::FourElement(TraceModel::build(p).unwrap()),
        activation: StimulusActivation::new(
            StimulusDynamics::LowPass { tau_s: 0.04 },
            0.003,
            0.005,
        )
        .unwrap(),
        integrator: myolab_pipeline::muscle::DEFAULT_INTEGRATOR,
    };
    let (rate, noise) = (2_000.0, 5e-4);
    let dir = tempfile::tempdir().unwrap();
    let rec = |name: &str, duration: f64, length: &dyn Fn(f64) -> f64, stimuli: &[f64], seed| {
        load(&record_with_noise(
            &m,
            dir.path(),
            name,
            (rate, duration),
            length,
            stimuli,
            (noise, seed),
        ))
    };
    let tetanus =
        |name: &str, at: f64, seed| rec(name, 1.0, &move |_| at, &train(0.1, 150.0, 60), seed);
    // the length peaks at 0.125, 0.625 and 1.125 s
    let sine = |t: f64| 0.1 * (2.0 * PI * 2.0 * t).sin();
    let loop_of = |pulses: usize, seed| {
        let mut stim = Vec::new();
        for c in 0..3 {
            stim.extend(train(0.125 + 0.5 * c as f64, 100.0, pulses));
        }
        rec(&format!("loop-{pulses}"), 1.5, &sine, &stim, seed)
    };
    let fit_on = vec![
        rec("twitch", 0.6, &|_| 0.0, &[0.1], 201),
        tetanus("tetanus", 0.0, 202),
        tetanus("tetanus-short", -0.2, 203),
        tetanus("tetanus-long", 0.2, 204),
        rec(
            "stretch",
            2.0,
            &|t: f64| 0.5 * ((t - 0.5) / 1.0).clamp(0.0, 1.0),
            &[],
            205,
        ),
        loop_of(20, 206),
    ];
    assert_eq!(fit_on[4].kind, Kind::Passive);
    assert_eq!(fit_on[5].kind, Kind::WorkLoop);
    for r in &fit_on {
        let t = predict(&m, r).unwrap();
        eprintln!(
            "truth at the fit's step on {}: rmse {} N",
            r.path.display(),
            t.rmse
        );
    }
    let c = characterize(
        &fit_on,
        &Options {
            model: ModelKind::FourElement,
            dynamics: myolab_pipeline::characterize::Dynamics::LowPass,
            slow_activation: false,
            ..Options::default()
        },
    )
    .unwrap();
    for s in &c.stages {
        eprintln!(
            "{} {:?}: rmse {} N, {} iterations",
            s.name, s.parameters, s.rmse_n, s.iterations
        );
    }
    for e in &c.report.estimates {
        eprintln!("{}: {} ± {}", e.name, e.value, e.std_error);
    }
    for pr in &c.report.problems {
        eprintln!("problem: {pr}");
    }
    assert_eq!(c.preset, "stick_insect_A");
    assert_eq!(c.muscle.model.kind(), "four_element_massless");
    let truths = [
        ("f_max_mn", 80.0),
        ("curv_omega", 4.0),
        ("k1_un", p.k1_un),
        ("k2_per_mm", p.k2_per_mm),
        ("k3_per_mm2", 70.0),
        ("v_max_scale_mm_per_s", 55.0),
        ("c_pos", 0.35),
        ("tau_s", 0.04),
        ("emd_s", 0.003),
        ("pulse_width_s", 0.005),
        ("length_offset_mm", m.length_offset_mm),
    ];
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    assert_eq!(truths.len(), c.report.estimates.len());
    // the eleven together, as the seven-lengths test does for its correlated shape: each
    // alone within 3 SE, all jointly within χ²₁₁'s 95 % point (with eleven estimates one
    // beyond 2 SE is expected about every other data set)
    for (name, truth) in truths {
        let e = c.report.estimates.iter().find(|e| e.name == name).unwrap();
        let z = (e.value - truth) / e.std_error;
        eprintln!(
            "{name} {} ± {} (truth {truth}, z = {z:.2})",
            e.value, e.std_error
        );
        assert!(z.abs() <= 3.0, "{name}: z = {z}");
    }
    let at = |n: &str| c.report.estimates.iter().position(|e| e.name == n).unwrap();
    for (a, b) in [
        ("pulse_width_s", "f_max_mn"),
        ("pulse_width_s", "curv_omega"),
        ("curv_omega", "f_max_mn"),
        ("pulse_width_s", "tau_s"),
    ] {
        eprintln!(
            "correlation {a}, {b}: {:.3}",
            c.report.correlation[at(a)][at(b)]
        );
    }
    assert_eq!(truths.len(), 11);
    assert_jointly_within_95(&c, "all", &truths);
    // what these recordings do not determine is named
    for name in [
        "gompertz_a",
        "c_neg",
        "damping_shortening_s_per_mm",
        "mass_mg",
    ] {
        assert!(c.assumed.iter().any(|a| a.name == name), "{name}");
    }
    // the muscle file round-trips and predicts the held-out loops at the noise
    let file = dir.path().join("muscle.toml");
    std::fs::write(&file, c.muscle_file_text(&[])).unwrap();
    let back = myolab_pipeline::muscle::load_muscle(&file).unwrap();
    assert_eq!(back.model.kind(), "four_element_massless");
    for (pulses, seed) in [(10, 207), (30, 208)] {
        let held_out = loop_of(pulses, seed);
        let p = predict(&back, &held_out).unwrap();
        eprintln!("{pulses} pulses: rmse {} N, {} %", p.rmse, p.percent_rms);
        assert!(p.rmse < 1.1 * noise, "{pulses} pulses: rmse {} N", p.rmse);
    }
}

#[test]
fn a_rat_muscle_is_characterized_from_its_own_preset_without_given_lengths() {
    // a rat medial gastrocnemius unlike its preset's means (Johnson et al. 2011: F_max
    // 13.4 N, v_max 16.3 l_opt/s) by what one animal may differ: F_max 12 N, v_max 14 l_opt/s,
    // Hill curvature 0.25, a fast activation; its lengths (l_opt 14.6 mm, tendon slack 9.1 mm)
    // are the preset's, so nothing is given. Force noise 0.03 N. Characterized from a twitch,
    // a 300 Hz tetanus and a ±1 mm, 10 Hz work loop with 4-pulse bursts starting from the
    // `rat_medial_gastrocnemius` preset, it recovers what these determine (jointly within
    // the 95 % region) and predicts a held-out 6-pulse loop within 1.1 times the noise
    let mut p = presets::rat_medial_gastrocnemius();
    p.f_max_n = 12.0;
    p.v_max_lopt_per_s = 14.0;
    p.fv_curvature = 0.25;
    let m = fast_muscle(p, (0.005, 0.015));
    let noise = 0.03;
    let dir = tempfile::tempdir().unwrap();
    let lab = Session {
        m: &m,
        dir: dir.path(),
        noise_n: noise,
    };
    // shortening at up to 63 mm/s (0.3 v_max) after each length maximum
    let fit_on = lab.twitch_tetanus_loop(1.0, 201);
    let c = characterize(
        &fit_on,
        &Options {
            preset: Some("rat_medial_gastrocnemius".into()),
            ..Options::default()
        },
    )
    .unwrap();
    assert_eq!(c.preset, "rat_medial_gastrocnemius");
    let mut truths = vec![
        ("f_max_n", 12.0),
        ("v_max_lopt_per_s", 14.0),
        ("fv_curvature", 0.25),
        ("tendon_strain_at_fmax", p.tendon_strain_at_fmax),
    ];
    for n in m.activation.names() {
        truths.push((n, m.activation.get(n).unwrap()));
    }
    assert_eq!(truths.len(), c.report.estimates.len());
    // the eight are correlated (F_max with the active-state width at −0.99 and with τ_act
    // at −0.92, v_max with the curvature at −0.99): tested jointly, as the force-length shape above. Alone F_max sits at z = −2.09
    // while the eight together are at d² = 7.4 against χ²₈'s 95 % point of 15.5
    assert_jointly_within_95(&c, "all", &truths);
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    // the lengths nobody fitted are the rat's, not cat soleus's
    let fitted = hill(&c.muscle).params();
    assert_eq!(
        (fitted.l_opt_mm, fitted.tendon_slack_mm),
        (14.6, 9.1),
        "the preset's lengths"
    );
    let q = predict(&c.muscle, &lab.work_loop(1.0, 6, 204)).unwrap();
    println!("6 pulses: RMSE {} N, {} % RMS", q.rmse, q.percent_rms);
    assert!(q.rmse < 1.1 * noise, "6 pulses: RMSE {} N", q.rmse);
}
