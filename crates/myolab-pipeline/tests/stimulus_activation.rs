//! Plans whose windows and predictions are driven by the recording's own stimuli through a
//! fitted activation model (`activation = { fit = "first_order" }`): the shipped example
//! recovers the simulated truth of examples/characterize/ and predicts the work loops to the
//! noise; the fitted file carries the activation to `validate --model`; bad uses are refused
//! at their table and key.

use myolab_pipeline::plan::plan_dir;
use myolab_pipeline::validate::{fitted_toml, load_plan, validate, ModelSource};
use std::path::{Path, PathBuf};

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/plans/activation-from-stimulus.toml")
}

/// The example plan with `edit` applied to its text, written beside the original (its
/// relative paths then resolve the same).
fn edited(edit: impl Fn(&str) -> String) -> (tempfile::TempPath, String) {
    let text = std::fs::read_to_string(example()).unwrap();
    let new = edit(&text);
    assert_ne!(new, text, "the edit applies");
    let f = tempfile::Builder::new()
        .suffix(".toml")
        .tempfile_in(example().parent().unwrap())
        .unwrap();
    std::fs::write(f.path(), &new).unwrap();
    (f.into_temp_path(), new)
}

/// The error of validating the plan at `path` (holding `text`), located as the CLI shows it.
fn error_of(path: &Path, text: &str) -> String {
    let run = || -> myolab_pipeline::Result<()> {
        let (plan, _) = load_plan(path)?;
        let (data, _) = plan.load_trials(&plan_dir(path))?;
        validate(&plan, path, &data, ModelSource::Plan, false)?;
        Ok(())
    };
    let e = run().expect_err("refused");
    myolab_pipeline::locate(path, text, e).to_string()
}

#[test]
fn the_example_recovers_the_truth_and_predicts_the_work_loops_to_the_noise() {
    let path = example();
    let (plan, _) = load_plan(&path).unwrap();
    let (data, _) = plan.load_trials(&plan_dir(&path)).unwrap();
    let run = validate(&plan, &path, &data, ModelSource::Plan, false).unwrap();
    let report = run.validation.fit.as_ref().unwrap();
    assert!(report.converged);
    // the simulated truth (examples/characterize/README.md)
    for (name, truth) in [
        ("f_max_n", 20.0),
        ("tau_act_s", 0.012),
        ("tau_deact_s", 0.04),
    ] {
        let e = report.estimates.iter().find(|e| e.name == name).unwrap();
        let z = (e.value - truth) / e.std_error;
        eprintln!(
            "{name}: {} ± {} (truth {truth}, z = {z:.2})",
            e.value, e.std_error
        );
        assert!(z.abs() < 4.0, "{name}: z = {z}");
        assert!(
            ((e.value - truth) / truth).abs() < 2e-3,
            "{name}: {}",
            e.value
        );
    }
    // the residual is the recordings' noise (SD 0.02 N), in the fit and in every prediction,
    // the work loops included, which the fit never saw
    assert!((report.rmse_n - 0.02).abs() < 0.002, "{}", report.rmse_n);
    for t in &run.validation.trials {
        assert!(
            t.activation.contains("first_order activation from its"),
            "{}",
            t.activation
        );
        assert!(t.rmse_n < 0.022, "{}: {} N", t.name, t.rmse_n);
    }
    // the fitted file carries the activation: `validate --model` on it scores the same
    let fitted = run.fitted.as_ref().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fitted.toml");
    std::fs::write(&file, fitted_toml(fitted, &path)).unwrap();
    assert!(std::fs::read_to_string(&file)
        .unwrap()
        .contains("[activation]\nkind = \"first_order\""));
    let again = validate(&plan, &path, &data, ModelSource::File(&file), false).unwrap();
    for (a, b) in run.validation.trials.iter().zip(&again.validation.trials) {
        assert_eq!(a.rmse_n, b.rmse_n, "{}", a.name);
    }
}

#[test]
fn bad_uses_are_refused_where_they_are_written() {
    for (from, to, says) in [
        (
            "[[fit.window]]\ntrial = \"twitch\"\nstart_s = 0.0\nend_s = 0.3\nkind = \"trace\"",
            "[[fit.window]]\ntrial = \"twitch\"\nstart_s = 0.0\nend_s = 0.3\nkind = \"steady\"",
            "[fit.window.0] `activation`: a steady window compares with the steady state at one activation",
        ),
        (
            "trial = \"loop-6\"\nactivation = { fit = \"first_order\" }",
            "trial = \"loop-6\"\nactivation = { fit = \"low_pass\" }",
            "[predict.4] `activation`: `fit = \"low_pass\"`, but the [activation] table is first_order",
        ),
        (
            "trial = \"loop-6\"\nactivation = { fit = \"first_order\" }",
            "trial = \"loop-6\"\nactivation = { fit = \"second_order\" }",
            "known stimulus-driven activations are first_order and low_pass",
        ),
        (
            "start_s = 0.0\nend_s = 0.5",
            "start_s = 0.1\nend_s = 0.5",
            "[fit.window.1] `start_s`: window 2 (trial `tetanus`) starts at 0.1 s, after the stimulus at 0.02 s",
        ),
        (
            "{ name = \"tau_deact_s\", positive = true },",
            "{ name = \"tau_deact_s\", positive = true },\n  { name = \"tau_s\", positive = true },",
            "unknown parameter `tau_s`; fittable: length_offset_mm",
        ),
    ] {
        let (path, text) = edited(|t| t.replacen(from, to, 1));
        let e = error_of(&path, &text);
        assert!(e.contains(says), "{says}\n  got: {e}");
        assert!(e.contains(".toml:"), "located: {e}");
    }
}

#[test]
fn a_stimulus_driven_prediction_needs_a_model_with_an_activation() {
    // a model file without [activation] (as `myolab fit` writes for a plan without
    // stimulus-driven windows) cannot drive a prediction by the stimuli
    let path = example();
    let (plan, text) = load_plan(&path).unwrap();
    let (data, _) = plan.load_trials(&plan_dir(&path)).unwrap();
    let run = validate(&plan, &path, &data, ModelSource::Plan, false).unwrap();
    let mut fitted = run.fitted.unwrap();
    fitted.activation = None;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fitted.toml");
    std::fs::write(&file, fitted_toml(&fitted, &path)).unwrap();
    let e = validate(&plan, &path, &data, ModelSource::File(&file), false).unwrap_err();
    let e = myolab_pipeline::locate(&path, &text, e).to_string();
    assert!(
        e.contains("the model file has no [activation] table"),
        "{e}"
    );
}

/// A twitch and a tetanus of a muscle whose activation has a slow component (a quarter of it
/// relaxes with 0.15 s), simulated at 2 kHz with 0.02 N of noise and written as CSVs in `dir`.
fn slow_recordings(dir: &Path) -> [PathBuf; 2] {
    use myolab_core::activation::{StimulusActivation, StimulusDynamics};
    use myolab_core::model::{presets, TwoElement};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let model = TwoElement::new(myolab_core::model::TwoElementParams {
        f_max_n: 20.0,
        v_max_lopt_per_s: 6.0,
        ..presets::cat_soleus()
    })
    .unwrap();
    let act = StimulusActivation::new(
        StimulusDynamics::FirstOrder {
            tau_act_s: 0.012,
            tau_deact_s: 0.04,
        },
        0.003,
        0.004,
    )
    .unwrap()
    .with_slow(0.25, 0.15)
    .unwrap();
    let rate = 2000.0;
    let t: Vec<f64> = (0..=1200).map(|k| k as f64 / rate).collect();
    let lengths = vec![65.0; t.len()];
    let mut out = Vec::new();
    for (name, stimuli, seed) in [
        ("twitch", vec![0.02], 1u64),
        (
            "tetanus",
            (0..30)
                .map(|k| 0.02 + k as f64 * 0.01)
                .collect::<Vec<f64>>(),
            2,
        ),
    ] {
        let a = act.signal(&stimuli).unwrap();
        let f = myolab_fit::hill::force_at_samples(&model, &t, &lengths, &a, 2e-5).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.02).unwrap();
        let ks: Vec<usize> = stimuli
            .iter()
            .map(|s| (s * rate).round() as usize)
            .collect();
        let mut s = String::from("time (s),length (mm),force (N),stimulus\n");
        for k in 0..t.len() {
            let stim = u8::from(ks.contains(&k));
            s.push_str(&format!(
                "{:.6},0,{:.6},{stim}\n",
                t[k],
                f[k] + noise.sample(&mut rng)
            ));
        }
        let p = dir.join(format!("{name}.csv"));
        std::fs::write(&p, s).unwrap();
        out.push(p);
    }
    [out[0].clone(), out[1].clone()]
}

/// A plan fitting F_max and the activation to the two recordings, with or without a slow
/// component in its [activation] table (start values off the truth).
fn slow_plan(dir: &Path, files: &[PathBuf; 2], slow: bool) -> PathBuf {
    let (slow_values, slow_params) = if slow {
        (
            "slow_fraction = 0.1\ntau_slow_s = 0.3\n",
            "  { name = \"slow_fraction\", min = 0.0, max = 0.9 },\n  { name = \"tau_slow_s\", positive = true },\n",
        )
    } else {
        ("", "")
    };
    let mut text = format!(
        "name = \"slow-{slow}\"\n[model]\nkind = \"two_element\"\npreset = \"cat_soleus\"\n[model.parameters]\nv_max_lopt_per_s = 6.0\n\
         [recordings]\nlength_offset_mm = 65.0\nsmoothing_s = 0.01\n\
         [activation]\nkind = \"first_order\"\ntau_act_s = 0.02\ntau_deact_s = 0.06\npulse_width_s = 0.004\nemd_s = 0.003\n{slow_values}"
    );
    for (name, f) in ["twitch", "tetanus"].iter().zip(files) {
        text.push_str(&format!(
            "[[trial]]\nname = \"{name}\"\nfile = {:?}\n",
            f.display().to_string()
        ));
    }
    text.push_str(&format!(
        "[fit]\nparameter = [\n  {{ name = \"f_max_n\", positive = true }},\n  {{ name = \"tau_act_s\", positive = true }},\n  {{ name = \"tau_deact_s\", positive = true }},\n{slow_params}]\n"
    ));
    for name in ["twitch", "tetanus"] {
        text.push_str(&format!(
            "[[fit.window]]\ntrial = \"{name}\"\nstart_s = 0.0\nend_s = 0.6\nkind = \"trace\"\nactivation = {{ fit = \"first_order\" }}\n[[predict]]\ntrial = \"{name}\"\nactivation = {{ fit = \"first_order\" }}\n"
        ));
    }
    let p = dir.join(format!("slow-{slow}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_slow_activation_component_is_recovered_and_missed_without_it() {
    let dir = tempfile::tempdir().unwrap();
    let files = slow_recordings(dir.path());
    let fit = |slow: bool| {
        let path = slow_plan(dir.path(), &files, slow);
        let (plan, _) = load_plan(&path).unwrap();
        let (data, _) = plan.load_trials(&plan_dir(&path)).unwrap();
        validate(&plan, &path, &data, ModelSource::Plan, true).unwrap()
    };
    let with = fit(true);
    let report = with.validation.fit.as_ref().unwrap();
    for (name, truth) in [
        ("f_max_n", 20.0),
        ("tau_act_s", 0.012),
        ("tau_deact_s", 0.04),
        ("slow_fraction", 0.25),
        ("tau_slow_s", 0.15),
    ] {
        let e = report.estimates.iter().find(|e| e.name == name).unwrap();
        let z = (e.value - truth) / e.std_error;
        eprintln!(
            "{name}: {} ± {} (truth {truth}, z = {z:.2})",
            e.value, e.std_error
        );
        assert!(
            z.abs() < 4.0 && ((e.value - truth) / truth).abs() < 0.02,
            "{name}: z = {z}"
        );
    }
    assert!((report.rmse_n - 0.02).abs() < 0.002, "{}", report.rmse_n);
    // one component cannot hold both the fast rise and the slow tail: its residual is
    // several times the noise
    let without = fit(false);
    let r = without.validation.fit.as_ref().unwrap().rmse_n;
    eprintln!("without the slow component: RMS residual {r} N");
    assert!(r > 3.0 * 0.02, "{r}");
}

/// The truth of the four-element plan test: Blümel et al.'s model (massless) of stick-insect
/// muscle A with F_max 80 mN (preset 100) and faster shortening (v_max scale 55 mm/s, preset
/// 40), driven through the low-pass activation
/// (τ 40 ms, active state 5 ms, delay 3 ms); the recordings' zero of length at the CE's
/// optimum under full activation.
fn four_element_truth() -> (
    myolab_core::model::FourElementMassless,
    myolab_core::activation::StimulusActivation,
    f64,
) {
    use myolab_core::activation::{StimulusActivation, StimulusDynamics};
    use myolab_fit::trace::TraceModel;
    let mut p = myolab_core::model::presets::stick_insect('A').unwrap();
    p.f_max_mn = 80.0;
    p.v_max_scale_mm_per_s = 55.0;
    let optimum = p.optimal_ce_length_mm().unwrap();
    let act =
        StimulusActivation::new(StimulusDynamics::LowPass { tau_s: 0.04 }, 0.003, 0.005).unwrap();
    (TraceModel::build(p).unwrap(), act, optimum)
}

/// Recordings of [`four_element_truth`] at 2 kHz with 0.5 mN of noise, force written in mN:
/// a 100 Hz tetanus at the zero of length, and work loops of ±0.1 mm at 2 Hz (two cycles)
/// with a burst of 10, 20 or 30 pulses at 100 Hz from each length maximum.
fn four_element_recordings(dir: &Path) -> Vec<(String, PathBuf)> {
    use myolab_fit::hill::TraceIntegrator;
    use myolab_fit::trace::TraceModel;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let (model, act, optimum) = four_element_truth();
    let rate = 2000.0;
    let train = |start: f64, count: usize| -> Vec<f64> {
        (0..count).map(|k| start + k as f64 / 100.0).collect()
    };
    let mut out = Vec::new();
    let mut runs: Vec<(String, f64, bool, Vec<f64>)> =
        vec![("tetanus".into(), 0.8, false, train(0.1, 40))];
    for pulses in [10, 20, 30] {
        // the length peaks at 0.125 and 0.625 s
        let stim = [0.125, 0.625]
            .iter()
            .flat_map(|&s| train(s, pulses))
            .collect();
        runs.push((format!("loop-{pulses}"), 1.0, true, stim));
    }
    for (seed, (name, duration, moving, stimuli)) in runs.into_iter().enumerate() {
        let n = (duration * rate) as usize + 1;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let l: Vec<f64> = t
            .iter()
            .map(|&x| {
                if moving {
                    0.1 * (2.0 * std::f64::consts::PI * 2.0 * x).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let lm: Vec<f64> = l.iter().map(|x| x + optimum).collect();
        let ks: Vec<usize> = stimuli
            .iter()
            .map(|s| (s * rate).round() as usize)
            .collect();
        let st: Vec<f64> = ks.iter().map(|&k| t[k]).collect();
        let a = act.signal(&st).unwrap();
        // the truth integrated 5 times finer than the plan integrates
        let f = model
            .force_n(&t, &lm, &a, TraceIntegrator::Rk4 { step_s: 2e-5 })
            .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(300 + seed as u64);
        let noise = Normal::new(0.0, 0.5).unwrap();
        let mut s = String::from("time (s),length (mm),force (mN),stimulus\n");
        for k in 0..n {
            let stim = u8::from(ks.contains(&k));
            s.push_str(&format!(
                "{:.6},{:.6},{:.6},{stim}\n",
                t[k],
                l[k],
                1e3 * f[k] + noise.sample(&mut rng)
            ));
        }
        let p = dir.join(format!("{name}.csv"));
        std::fs::write(&p, s).unwrap();
        out.push((name, p));
    }
    out
}

/// A four-element plan over the recordings: F_max, the maximum shortening velocity and the
/// activation's time constant and active-state width fitted to the tetanus and the 20-pulse
/// loop from the preset's values and the default activation; every recording predicted.
fn four_element_plan(dir: &Path, files: &[(String, PathBuf)], optimum: f64) -> PathBuf {
    let mut text = format!(
        "name = \"four-element\"\n[model]\nkind = \"four_element_massless\"\npreset = \"stick_insect_A\"\n\
         [recordings]\nlength_offset_mm = {optimum}\nsmoothing_s = 0.01\n\
         [activation]\nkind = \"low_pass\"\ntau_s = 0.02\npulse_width_s = 0.004\nemd_s = 0.003\n"
    );
    for (name, f) in files {
        text.push_str(&format!(
            "[[trial]]\nname = \"{name}\"\nfile = {:?}\n",
            f.display().to_string()
        ));
    }
    text.push_str(
        "[fit]\nparameter = [\n  { name = \"f_max_mn\", positive = true },\n  { name = \"v_max_scale_mm_per_s\", positive = true },\n  { name = \"tau_s\", positive = true },\n  { name = \"pulse_width_s\", positive = true },\n]\n",
    );
    for (name, end) in [("tetanus", 0.8), ("loop-20", 1.0)] {
        text.push_str(&format!(
            "[[fit.window]]\ntrial = \"{name}\"\nstart_s = 0.0\nend_s = {end}\nkind = \"trace\"\nactivation = {{ fit = \"low_pass\" }}\n"
        ));
    }
    for (name, _) in files {
        text.push_str(&format!(
            "[[predict]]\ntrial = \"{name}\"\nactivation = {{ fit = \"low_pass\" }}\n"
        ));
    }
    let p = dir.join("four-element.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_four_element_plan_recovers_its_muscle_and_predicts_held_out_loops_at_the_noise() {
    let dir = tempfile::tempdir().unwrap();
    let files = four_element_recordings(dir.path());
    let (_, _, optimum) = four_element_truth();
    let path = four_element_plan(dir.path(), &files, optimum);
    let (plan, _) = load_plan(&path).unwrap();
    let (data, _) = plan.load_trials(&plan_dir(&path)).unwrap();
    let run = validate(&plan, &path, &data, ModelSource::Plan, false).unwrap();
    assert_eq!(run.model.kind(), "four_element_massless");
    let report = run.validation.fit.as_ref().unwrap();
    assert!(report.converged && report.problems.is_empty(), "{report:?}");
    for (name, truth) in [
        ("f_max_mn", 80.0),
        ("v_max_scale_mm_per_s", 55.0),
        ("tau_s", 0.04),
        ("pulse_width_s", 0.005),
    ] {
        let e = report.estimates.iter().find(|e| e.name == name).unwrap();
        let z = (e.value - truth) / e.std_error;
        eprintln!(
            "{name}: {} ± {} (truth {truth}, start {}, z = {z:.2})",
            e.value, e.std_error, e.initial
        );
        assert!(z.abs() < 3.0, "{name}: z = {z}");
    }
    // the plan reads mN and works in N: the residual is the 0.5 mN of noise, in the fit
    // and in the loops of 10 and 30 pulses that the fit never saw
    eprintln!("fit RMS residual {} N", report.rmse_n);
    assert!((report.rmse_n - 5e-4).abs() < 5e-5, "{}", report.rmse_n);
    for t in &run.validation.trials {
        eprintln!(
            "{}: RMSE {} N, {:.2} % RMS",
            t.name, t.rmse_n, t.percent_rms
        );
        assert!(t.rmse_n < 5.5e-4, "{}: {} N", t.name, t.rmse_n);
    }
    // the fitted file is a four-element model file that `validate --model` predicts the same
    // from, and `predict` reads as a muscle
    let fitted = run.fitted.as_ref().unwrap();
    let file = dir.path().join("fitted.toml");
    let text = fitted_toml(fitted, &path);
    assert!(text.contains("kind = \"four_element_massless\""), "{text}");
    std::fs::write(&file, text).unwrap();
    let again = validate(&plan, &path, &data, ModelSource::File(&file), false).unwrap();
    for (a, b) in run.validation.trials.iter().zip(&again.validation.trials) {
        assert_eq!(a.rmse_n, b.rmse_n, "{}", a.name);
    }
    let muscle = myolab_pipeline::muscle::load_muscle(&file).unwrap();
    assert_eq!(muscle.model.kind(), "four_element_massless");
}

#[test]
fn a_four_element_plan_refuses_what_does_not_apply_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let files = four_element_recordings(dir.path());
    let (_, _, optimum) = four_element_truth();
    let path = four_element_plan(dir.path(), &files, optimum);
    let text = std::fs::read_to_string(&path).unwrap();
    for (from, to, says) in [
        (
            "kind = \"four_element_massless\"".to_string(),
            "kind = \"four_element\"".to_string(),
            "[model] `kind`: plans fit and validate the four-element model in its massless limit",
        ),
        (
            format!("length_offset_mm = {optimum}\n"),
            String::new(),
            "[recordings] `length_offset_mm`: absent: the four-element model's lengths are absolute",
        ),
        (
            "end_s = 0.8\nkind = \"trace\"\nactivation = { fit = \"low_pass\" }".into(),
            "end_s = 0.8\nkind = \"steady\"\nactivation = 1.0".into(),
            "[fit.window.0] `kind`: a steady window compares with the two-element model's steady state",
        ),
        (
            "trial = \"loop-30\"\nactivation = { fit = \"low_pass\" }".into(),
            "trial = \"loop-30\"\nactivation = { invert = \"tetanus\" }".into(),
            "[predict.3] `activation`: `invert = \"tetanus\"` inverts the two-element model",
        ),
        (
            "{ name = \"tau_s\", positive = true },".into(),
            "{ name = \"tau_s\", positive = true },\n  { name = \"f_max_n\", positive = true },".into(),
            "unknown parameter `f_max_n`; fittable: length_offset_mm, f_max_mn, k1_un",
        ),
    ] {
        let new = text.replacen(&from, &to, 1);
        assert_ne!(new, text, "the edit {from:?} applies");
        std::fs::write(&path, &new).unwrap();
        let e = error_of(&path, &new);
        assert!(e.contains(says), "{says}\n  got: {e}");
        assert!(e.contains(".toml:"), "located: {e}");
    }
}
