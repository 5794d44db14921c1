//! `compare`: each plan's numbers are its own validation's, leave-one-out errors refit
//! without the trial (and equal the prediction for a trial the fit does not use), and plans
//! that do not predict the same trials from the same recordings are refused.

use myolab_pipeline::compare::compare;
use myolab_pipeline::plan::plan_dir;
use myolab_pipeline::validate::{load_plan, validate, ModelSource};
use std::path::{Path, PathBuf};

fn herzog() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/herzog-leonard-2002.toml")
}

/// The Herzog plan edited by `edit`, written beside it (so its relative paths resolve).
fn variant(edit: impl Fn(&str) -> String) -> tempfile::TempPath {
    let text = std::fs::read_to_string(herzog()).unwrap();
    let new = edit(&text);
    assert_ne!(new, text, "the edit applies");
    let f = tempfile::Builder::new()
        .suffix(".toml")
        .tempfile_in(herzog().parent().unwrap())
        .unwrap();
    std::fs::write(f.path(), new).unwrap();
    f.into_temp_path()
}

#[test]
fn each_plan_scores_as_its_own_validation_and_leaves_each_fitted_trial_out() {
    // the shipped plan, and the same with the passive shape fixed at its start value
    let fixed = variant(|t| {
        t.replace(
            "name = \"herzog-leonard-2002\"",
            "name = \"pe-shape-fixed\"",
        )
        .replace("  { name = \"pe_shape\", positive = true },\n", "")
    });
    let plans = [herzog(), fixed.to_path_buf()];
    let c = compare(&plans, None).unwrap();
    assert_eq!(c.trials, ["F43", "F44", "F45", "F47", "F49", "F50"]);
    assert_eq!(c.plans[0].name, "herzog-leonard-2002");
    assert_eq!(c.plans[1].name, "pe-shape-fixed");
    assert_eq!((c.plans[0].parameters, c.plans[1].parameters), (5, 4));
    assert!(c.criteria_comparable);
    for (p, path) in c.plans.iter().zip(&plans) {
        assert!(p.fit_problems.is_empty(), "{:?}", p.fit_problems);
        let (plan, _) = load_plan(path).unwrap();
        let (data, _) = plan.load_trials(&plan_dir(path)).unwrap();
        let run = validate(&plan, path, &data, ModelSource::Plan, true).unwrap();
        for (r, s) in p.trials.iter().zip(&run.validation.trials) {
            assert_eq!(
                (r.percent_rms, r.nrmsd),
                (s.percent_rms, s.nrmsd),
                "{}",
                r.trial
            );
        }
        // AIC and BIC from the fit's residuals: n ln(RSS/n) + 2k, + k ln n
        let fit = run.validation.fit.unwrap();
        let n = fit.residuals as f64;
        let rss = fit.rmse_n * fit.rmse_n * n;
        let k = fit.estimates.len() as f64;
        assert!((p.aic.unwrap() - (n * (rss / n).ln() + 2.0 * k)).abs() < 1e-9);
        assert!((p.bic.unwrap() - (n * (rss / n).ln() + k * n.ln())).abs() < 1e-9);
        // F50 is in no fit window: out of sample already
        let f50 = &p.trials[5];
        assert_eq!(f50.loo_percent_rms, Some(f50.percent_rms), "{}", f50.loo);
        assert!(f50.loo.contains("not in the fit"), "{}", f50.loo);
        // F49 carries the passive fit: without it the passive curve is extrapolated from the
        // rest before F43 alone, and its own prediction is worse
        let f49 = &p.trials[4];
        assert!(
            f49.loo.contains("refitted without its 1 window"),
            "{}",
            f49.loo
        );
        assert!(
            f49.loo_percent_rms.unwrap() > 2.0 * f49.percent_rms,
            "{f49:?}"
        );
    }
    // one parameter fewer and a worse fit of the same residuals: a higher AIC
    assert!(c.plans[1].aic.unwrap() > c.plans[0].aic.unwrap());
    let md = c.markdown();
    assert!(md.contains("| F45 (active stretch 6 → 9 mm) |"), "{md}");
    assert!(md.contains("| fitted parameters | 5 | 4 |"), "{md}");
    assert_eq!(c.csv().lines().count(), 1 + 2 * 6);
}

#[test]
fn plans_of_other_trials_or_recordings_are_refused() {
    let fewer = variant(|t| {
        t.replace(
            "[[predict]]\ntrial = \"F50\"\nactivation = { invert = \"F43\" }\n",
            "",
        )
    });
    let e = compare(&[herzog(), fewer.to_path_buf()], None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("predicts the trials F43, F44, F45, F47, F49, but")
            && e.contains("compared plans predict the same trials"),
        "{e}"
    );
    let other = variant(|t| t.replace("trial = \"50\"", "trial = \"45\""));
    let e = compare(&[herzog(), other.to_path_buf()], None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("trial `F50` is not the same recording"), "{e}");
    let e = compare(&[herzog()], None).unwrap_err().to_string();
    assert!(e.contains("at least two plans"), "{e}");
}
