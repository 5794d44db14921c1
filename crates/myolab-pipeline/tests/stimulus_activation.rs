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
