//! The history models in plans: the titin stiffness (`two_element_titin`) and the enhancement
//! gain (`two_element_enhanced`) are recovered from simulated active stretches with noise,
//! and on the shipped Herzog & Leonard (2002) recordings the titin model meets issue 14's
//! target against the Hill plan, the phenomenological one improves on it by less.

use myolab_core::activation::ActivationSignal;
use myolab_core::model::history::{EnhancementParams, HillEnhanced, HillTitin, TitinParams};
use myolab_core::model::presets;
use myolab_fit::hill::HillBased;
use myolab_pipeline::plan::plan_dir;
use myolab_pipeline::validate::{load_plan, validate, ModelSource, ValidationRun};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::path::{Path, PathBuf};

fn run(path: &Path) -> ValidationRun {
    let (plan, _) = load_plan(path).unwrap();
    let (data, _) = plan.load_trials(&plan_dir(path)).unwrap();
    validate(&plan, path, &data, ModelSource::Plan, false).unwrap()
}

/// Active stretches of `amp` mm at 3 mm/s from 1 s, held to 4 s, under full activation, of
/// the model `truth`; 1 kHz, 0.05 N of noise.
fn stretch<const N: usize, M: HillBased<N>>(dir: &Path, truth: &M, amp: f64, seed: u64) -> PathBuf {
    let t: Vec<f64> = (0..=4000).map(|k| k as f64 * 1e-3).collect();
    let rel: Vec<f64> = t
        .iter()
        .map(|&x| (3.0 * (x - 1.0)).clamp(0.0, amp))
        .collect();
    let mtu: Vec<f64> = rel.iter().map(|l| 65.0 + l).collect();
    let act = ActivationSignal::prescribed(vec![0.0, 4.0], vec![1.0, 1.0]).unwrap();
    let f = myolab_fit::hill::force_at_samples(truth, &t, &mtu, &act, 2e-5).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let mut s = String::from("time (s),length (mm),force (N)\n");
    for k in 0..t.len() {
        s.push_str(&format!(
            "{:.4},{:.6},{:.6}\n",
            t[k],
            rel[k],
            f[k] + noise.sample(&mut rng)
        ));
    }
    let p = dir.join(format!("stretch-{amp}.csv"));
    std::fs::write(&p, s).unwrap();
    p
}

/// The cat soleus with F_max 20 N.
fn cat20() -> myolab_core::model::TwoElementParams {
    myolab_core::model::TwoElementParams {
        f_max_n: 20.0,
        ..presets::cat_soleus()
    }
}

/// Fit F_max and `parameter` of the `kind` model (other values from `fixed`) to the two
/// stretch recordings; returns the run.
fn fit_stretches(
    dir: &Path,
    files: &[PathBuf],
    kind: &str,
    fixed: &str,
    parameter: &str,
) -> ValidationRun {
    let mut plan = format!(
        "[model]\nkind = \"{kind}\"\npreset = \"cat_soleus\"\n[model.parameters]\n{fixed}\n\
         [recordings]\nlength_offset_mm = 65.0\nsmoothing_s = 0.02\n"
    );
    for (i, f) in files.iter().enumerate() {
        plan.push_str(&format!(
            "[[trial]]\nname = \"S{i}\"\nfile = {:?}\n",
            f.display().to_string()
        ));
    }
    plan.push_str(&format!("[fit]\nparameter = [\n  {{ name = \"f_max_n\", positive = true }},\n  {{ name = \"{parameter}\", positive = true }},\n]\n"));
    for i in 0..files.len() {
        plan.push_str(&format!(
            "[[fit.window]]\ntrial = \"S{i}\"\nstart_s = 0.5\nend_s = 4.0\nkind = \"trace\"\nactivation = 1.0\nevery = 4\n\
             [[predict]]\ntrial = \"S{i}\"\nactivation = {{ constant = 1.0 }}\n"
        ));
    }
    let path = dir.join("plan.toml");
    std::fs::write(&path, plan).unwrap();
    run(&path)
}

fn assert_recovered(r: &ValidationRun, truths: &[(&str, f64)]) {
    let fit = r.validation.fit.as_ref().unwrap();
    for (name, truth) in truths {
        let e = fit.estimates.iter().find(|e| e.name == *name).unwrap();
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
    assert!((fit.rmse_n - 0.05).abs() < 0.005, "{}", fit.rmse_n);
}

#[test]
fn the_bound_titin_stiffness_is_recovered_from_active_stretches() {
    let dir = tempfile::tempdir().unwrap();
    let truth = HillTitin::new(
        cat20(),
        TitinParams {
            titin_k_n_per_mm: 0.6,
            titin_release_s: 3.0,
        },
    )
    .unwrap();
    let files = [
        stretch(dir.path(), &truth, 3.0, 1),
        stretch(dir.path(), &truth, 6.0, 2),
    ];
    let r = fit_stretches(
        dir.path(),
        &files,
        "two_element_titin",
        "titin_k_n_per_mm = 0.3\ntitin_release_s = 3.0",
        "titin_k_n_per_mm",
    );
    assert_recovered(&r, &[("f_max_n", 20.0), ("titin_k_n_per_mm", 0.6)]);
    // the fitted file names the model and carries the element
    let text = myolab_pipeline::validate::fitted_toml(r.fitted.as_ref().unwrap(), Path::new("p"));
    assert!(
        text.contains("kind = \"two_element_titin\"") && text.contains("[model.titin]"),
        "{text}"
    );
}

#[test]
fn the_enhancement_gain_is_recovered_from_active_stretches() {
    let dir = tempfile::tempdir().unwrap();
    let truth = HillEnhanced::new(
        cat20(),
        EnhancementParams {
            fe_per_lopt: 1.2,
            fd_per_work: 0.0,
            history_decay_s: 3.0,
        },
    )
    .unwrap();
    let files = [
        stretch(dir.path(), &truth, 3.0, 3),
        stretch(dir.path(), &truth, 6.0, 4),
    ];
    let r = fit_stretches(
        dir.path(),
        &files,
        "two_element_enhanced",
        "fe_per_lopt = 0.5\nfd_per_work = 0.0\nhistory_decay_s = 3.0",
        "fe_per_lopt",
    );
    assert_recovered(&r, &[("f_max_n", 20.0), ("fe_per_lopt", 1.2)]);
    let fitted = r.fitted.as_ref().unwrap();
    let text = myolab_pipeline::validate::fitted_toml(fitted, Path::new("p"));
    assert!(
        text.contains("kind = \"two_element_enhanced\"") && text.contains("[model.enhancement]"),
        "{text}"
    );
    // the file loads back to the same model, element included
    let file = dir.path().join("fitted.toml");
    std::fs::write(&file, &text).unwrap();
    let back = myolab_pipeline::validate::load_fitted(&file).unwrap();
    assert_eq!(back.history, fitted.history);
    assert_eq!(back.model.parameters_json(), fitted.model.parameters_json());
    // a kind that does not match its tables is refused, naming both
    std::fs::write(
        &file,
        text.replace("two_element_enhanced", "two_element_titin"),
    )
    .unwrap();
    let e = myolab_pipeline::validate::load_fitted(&file)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("model kind `two_element_titin` with [model.titin] absent"),
        "{e}"
    );
}

/// Issue 14's target, on the shipped recordings: the titin plan's mean percent RMS over the
/// three active stretches is at most half the Hill plan's, and the isometric and passive
/// trials stay within 4 %. The phenomenological plan improves on the Hill plan too, by less
/// (its enhancement ends with the activation; the recordings' outlasts it).
#[test]
fn on_herzog_and_leonard_the_titin_model_halves_the_hill_error_on_active_stretches() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let hill = run(&examples.join("herzog-leonard-2002.toml"));
    let titin = run(&examples.join("herzog-leonard-2002-titin.toml"));
    let enhanced = run(&examples.join("herzog-leonard-2002-enhanced.toml"));
    let err = |r: &ValidationRun, t: &str| {
        r.validation
            .trials
            .iter()
            .find(|s| s.name == t)
            .unwrap()
            .percent_rms
    };
    let stretches = |r: &ValidationRun| (err(r, "F45") + err(r, "F47") + err(r, "F50")) / 3.0;
    let (h, t, e) = (stretches(&hill), stretches(&titin), stretches(&enhanced));
    eprintln!(
        "mean percent RMS over the active stretches: Hill {h:.2} %, titin {t:.2} %, enhanced {e:.2} %"
    );
    assert!(t <= 0.5 * h, "Hill {h} %, titin {t} %");
    assert!(e < h && e > t, "Hill {h} %, titin {t} %, enhanced {e} %");
    for trial in ["F43", "F44", "F49"] {
        for (name, r) in [("titin", &titin), ("enhanced", &enhanced)] {
            assert!(err(r, trial) <= 4.0, "{name} {trial}: {} %", err(r, trial));
        }
    }
}
