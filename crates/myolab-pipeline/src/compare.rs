//! `myolab compare PLAN...`: several plans (models, or ways of fitting one) run on the same
//! trials, side by side: per trial the percent RMS error and NRMSD of each plan's prediction
//! and its leave-one-trial-out error; per plan the number of fitted parameters and AIC and BIC
//! from its fit residuals. `myolab compare` and Python's `myolab.compare` call [`compare`].
//!
//! **Information criteria.** For a least-squares fit of `k` parameters to `n` residuals with
//! sum of squares `RSS`, under independent Gaussian errors of unknown variance:
//! `AIC = n·ln(RSS/n) + 2k`, `BIC = n·ln(RSS/n) + k·ln n` (Akaike 1974; Schwarz 1978; the
//! additive constants, equal for equal `n`, are dropped). They compare plans only when the
//! fits use the same residuals (the same windows of the same trials): [`Comparison::
//! criteria_comparable`] says whether they do. Residuals of neighbouring samples are not
//! independent in these recordings (drift, stress relaxation), so both penalise extra
//! parameters less than they should; the leave-one-trial-out error is the sterner test.
//!
//! **Leave one trial out.** For each predicted trial that the plan's [fit] uses, the fit is
//! redone without that trial's windows and the trial is predicted by the refitted model (its
//! own `[[predict]]` activation, inverted with the refitted model where it is inverted). A
//! trial the fit does not use is already predicted out of sample: its leave-one-out error is
//! its prediction error. A refit that the remaining windows cannot carry (no window left, or
//! the fit fails) gives no error, and says why.

use crate::error::{Error, Result};
use crate::plan::{plan_dir, Plan, TrialData};
use crate::validate::{load_plan, trial_title, validate, ModelSource, TrialScore, ValidationRun};
use myolab_report::{Figure, Panel, Series, PALETTE};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One trial's result under one plan.
#[derive(Debug, Clone, Serialize)]
pub struct TrialResult {
    pub trial: String,
    pub percent_rms: f64,
    pub nrmsd: f64,
    pub rmse_n: f64,
    /// The prediction's error when the trial was left out of the fit.
    pub loo_percent_rms: Option<f64>,
    pub loo_nrmsd: Option<f64>,
    /// How the leave-one-out error was obtained, or why there is none.
    pub loo: String,
}

/// One plan's results.
#[derive(Debug, Clone, Serialize)]
pub struct PlanResult {
    pub plan: String,
    /// The plan's `name`, or its file stem.
    pub name: String,
    /// Its model (`[model] kind`, and `preset` when given).
    pub model: String,
    /// Free parameters of its [fit] (0 without one).
    pub parameters: usize,
    /// Residuals of its fit, their sum of squares (N²), AIC and BIC; `None` without [fit].
    pub residuals: Option<usize>,
    pub rss_n2: Option<f64>,
    pub aic: Option<f64>,
    pub bic: Option<f64>,
    /// What makes its fit untrustworthy (as `validate` would refuse it without
    /// `--accept-poor-fit`): compared anyway, and said.
    pub fit_problems: Vec<String>,
    pub trials: Vec<TrialResult>,
    /// Mean percent RMS over the trials, and over their leave-one-out errors (when every
    /// trial has one).
    pub mean_percent_rms: f64,
    pub mean_loo_percent_rms: Option<f64>,
    /// The predicted force per trial, for the figures (not serialised).
    #[serde(skip)]
    pub predictions: Vec<Vec<f64>>,
}

/// Every plan on the same trials.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// The predicted trials, in the first plan's order.
    pub trials: Vec<String>,
    pub plans: Vec<PlanResult>,
    /// Whether every plan's fit has the same number of residuals (the criteria compare them
    /// only then; equal counts do not prove equal windows, which the caller can see in the
    /// plans).
    pub criteria_comparable: bool,
    /// Readers' and fits' warnings.
    pub warnings: Vec<String>,
    /// The trials' recordings, from the first plan, for the figures (not serialised).
    #[serde(skip)]
    pub data: Vec<TrialData>,
    #[serde(skip)]
    pub titles: Vec<String>,
}

/// Run every plan and compare them. Refused, before any fit, when the plans do not predict
/// the same trials from the same recordings. A fit with problems (which `validate` refuses
/// unless accepted) is compared anyway, its problems listed. `progress` is told each step.
pub fn compare(paths: &[PathBuf], progress: Option<&dyn Fn(&str)>) -> Result<Comparison> {
    let say = |s: &str| {
        if let Some(f) = progress {
            f(s)
        }
    };
    if paths.len() < 2 {
        return Err(Error::Plan("compare needs at least two plans"));
    }
    let mut loaded = Vec::new();
    let mut warnings = Vec::new();
    for p in paths {
        let (plan, text) = load_plan(p)?;
        let (data, w) = plan
            .load_trials(&plan_dir(p))
            .map_err(|e| crate::locate(p, &text, e))?;
        warnings.extend(w);
        loaded.push((p.clone(), plan, text, data));
    }
    let trials: Vec<String> = loaded[0]
        .1
        .predictions
        .iter()
        .map(|p| p.trial.clone())
        .collect();
    if trials.is_empty() {
        return Err(Error::input(
            &loaded[0].0,
            "the plan has no [[predict]] tables",
        ));
    }
    for (p, plan, _, data) in &loaded[1..] {
        let mine: Vec<String> = plan.predictions.iter().map(|x| x.trial.clone()).collect();
        let (mut a, mut b) = (trials.clone(), mine.clone());
        a.sort();
        b.sort();
        if a != b {
            return Err(Error::input(
                p,
                format!(
                    "predicts the trials {}, but {} predicts {}: compared plans predict the same trials",
                    mine.join(", "),
                    loaded[0].0.display(),
                    trials.join(", ")
                ),
            ));
        }
        for t in &trials {
            let (x, y) = (&loaded[0].3[t], &data[t]);
            if x.time_s != y.time_s || x.force_n != y.force_n || x.length_mm != y.length_mm {
                return Err(Error::input(
                    p,
                    format!(
                        "trial `{t}` is not the same recording as in {} (compared plans read the same trials)",
                        loaded[0].0.display()
                    ),
                ));
            }
        }
    }
    let mut names: Vec<String> = Vec::new();
    let mut plans = Vec::new();
    for (path, plan, text, data) in &loaded {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let mut name = plan.name.clone().unwrap_or_else(|| stem.clone());
        if names.contains(&name) {
            name = stem;
        }
        if names.contains(&name) {
            return Err(Error::input(
                path,
                format!("two plans are called `{name}`: give one a different `name`"),
            ));
        }
        names.push(name.clone());
        say(&format!("compare: {name}: fit and predict"));
        let locate = |e| crate::locate(path, text, e);
        let run = validate(plan, path, data, ModelSource::Plan, true).map_err(locate)?;
        let mut results = Vec::new();
        for t in &trials {
            say(&format!("compare: {name}: {t} left out"));
            let k = plan
                .predictions
                .iter()
                .position(|p| &p.trial == t)
                .expect("checked");
            let score = &run.validation.trials[k];
            let (loo_p, loo_n, loo) = leave_out(plan, path, data, t, score).map_err(locate)?;
            results.push(TrialResult {
                trial: t.clone(),
                percent_rms: score.percent_rms,
                nrmsd: score.nrmsd,
                rmse_n: score.rmse_n,
                loo_percent_rms: loo_p,
                loo_nrmsd: loo_n,
                loo,
            });
        }
        plans.push(plan_result(path, plan, name, &run, &trials, results));
    }
    let counts: Vec<Option<usize>> = plans.iter().map(|p| p.residuals).collect();
    let criteria_comparable = counts.iter().all(|c| c.is_some() && *c == counts[0]);
    let first = &loaded[0];
    Ok(Comparison {
        data: trials.iter().map(|t| first.3[t].clone()).collect(),
        titles: trials.iter().map(|t| trial_title(&first.1, t)).collect(),
        trials,
        plans,
        criteria_comparable,
        warnings,
    })
}

/// The trial's error when the fit does not see it.
fn leave_out(
    plan: &Plan,
    path: &Path,
    data: &BTreeMap<String, TrialData>,
    trial: &str,
    score: &TrialScore,
) -> Result<(Option<f64>, Option<f64>, String)> {
    let Some(fit) = &plan.fit else {
        return Ok((
            Some(score.percent_rms),
            Some(score.nrmsd),
            "no [fit]: every prediction is out of sample".into(),
        ));
    };
    let used = fit.windows.iter().filter(|w| w.trial == trial).count();
    if used == 0 {
        return Ok((
            Some(score.percent_rms),
            Some(score.nrmsd),
            "not in the fit: the prediction is out of sample".into(),
        ));
    }
    let mut reduced = plan.clone();
    let f = reduced.fit.as_mut().expect("has a fit");
    f.windows.retain(|w| w.trial != trial);
    if f.windows.is_empty() {
        return Ok((None, None, format!("no fit window left without {trial}")));
    }
    reduced.predictions.retain(|p| p.trial == trial);
    match validate(&reduced, path, data, ModelSource::Plan, true) {
        Ok(run) => {
            let s = &run.validation.trials[0];
            let problems = run.fitted.as_ref().map_or(0, |f| f.report.problems.len());
            let note = format!(
                "refitted without its {used} window{}{}",
                if used == 1 { "" } else { "s" },
                if problems > 0 {
                    format!(" ({problems} fit problem(s): see the plan's own fit without it)")
                } else {
                    String::new()
                }
            );
            Ok((Some(s.percent_rms), Some(s.nrmsd), note))
        }
        // a refit the remaining data cannot carry is a result, not a failure of the comparison
        Err(Error::Fit(e)) => Ok((None, None, format!("refit without {trial} failed: {e}"))),
        Err(e @ (Error::Config(_) | Error::Located { .. } | Error::Input { .. })) => Err(e),
        Err(e) => Ok((None, None, format!("refit without {trial} failed: {e}"))),
    }
}

fn plan_result(
    path: &Path,
    plan: &Plan,
    name: String,
    run: &ValidationRun,
    trials: &[String],
    results: Vec<TrialResult>,
) -> PlanResult {
    let report = run.validation.fit.as_ref();
    let k = report.map_or(0, |r| r.estimates.len());
    let (n, rss) = match report {
        Some(r) => (
            Some(r.residuals),
            Some(r.rmse_n * r.rmse_n * r.residuals as f64),
        ),
        None => (None, None),
    };
    let (aic, bic) = match (n, rss) {
        (Some(n), Some(rss)) if n > 0 && rss > 0.0 => {
            let (nf, kf) = (n as f64, k as f64);
            let base = nf * (rss / nf).ln();
            (Some(base + 2.0 * kf), Some(base + kf * nf.ln()))
        }
        _ => (None, None),
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let errs: Vec<f64> = results.iter().map(|r| r.percent_rms).collect();
    let loo: Option<Vec<f64>> = results.iter().map(|r| r.loo_percent_rms).collect();
    let predictions = trials
        .iter()
        .map(|t| {
            run.predictions
                .iter()
                .find(|p| &p.trial == t)
                .expect("every trial predicted")
                .force_n
                .clone()
        })
        .collect();
    PlanResult {
        plan: path.display().to_string(),
        name,
        model: match &plan.model.preset {
            Some(p) => format!("{} ({p})", plan.model.kind.name()),
            None => plan.model.kind.name().to_string(),
        },
        parameters: k,
        residuals: n,
        rss_n2: rss,
        aic,
        bic,
        fit_problems: report.map_or(vec![], |r| {
            r.problems.iter().map(|p| p.to_string()).collect()
        }),
        mean_percent_rms: mean(&errs),
        mean_loo_percent_rms: loo.map(|v| mean(&v)),
        trials: results,
        predictions,
    }
}

impl Comparison {
    /// The table as markdown: a row per trial (each plan's percent RMS, and its
    /// leave-one-out error in brackets), then the mean, parameters, AIC and BIC.
    pub fn markdown(&self) -> String {
        let cell = |x: Option<f64>, digits: usize| {
            x.map_or("–".to_string(), |v| format!("{v:.digits$}"))
        };
        let mut s = String::from("| trial |");
        for p in &self.plans {
            s.push_str(&format!(" {} |", p.name));
        }
        s.push_str("\n|---|");
        s.push_str(&"---|".repeat(self.plans.len()));
        s.push('\n');
        let percent = |x: Option<f64>| x.map_or("–".to_string(), |v| format!("{v:.1} %"));
        for i in 0..self.trials.len() {
            s.push_str(&format!("| {} |", self.titles[i].replace('|', "/")));
            for p in &self.plans {
                let r = &p.trials[i];
                s.push_str(&format!(
                    " {:.1} % ({}) |",
                    r.percent_rms,
                    percent(r.loo_percent_rms)
                ));
            }
            s.push('\n');
        }
        let row = |label: &str, f: &dyn Fn(&PlanResult) -> String| {
            let mut r = format!("| {label} |");
            for p in &self.plans {
                r.push_str(&format!(" {} |", f(p)));
            }
            r.push('\n');
            r
        };
        s.push_str(&row("mean percent RMS (leave-one-out)", &|p| {
            format!(
                "{:.1} % ({})",
                p.mean_percent_rms,
                percent(p.mean_loo_percent_rms)
            )
        }));
        s.push_str(&row("fitted parameters", &|p| p.parameters.to_string()));
        s.push_str(&row("fit residuals", &|p| {
            p.residuals.map_or("–".into(), |n| n.to_string())
        }));
        s.push_str(&row("AIC", &|p| cell(p.aic, 1)));
        s.push_str(&row("BIC", &|p| cell(p.bic, 1)));
        if !self.criteria_comparable {
            s.push_str(
                "\nAIC and BIC are not comparable here: the plans' fits use different residuals.\n",
            );
        }
        s
    }

    /// The table as CSV: one row per plan and trial.
    pub fn csv(&self) -> String {
        let num = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        let mut s = String::from(
            "plan,trial,percent_rms,nrmsd,rmse_N,loo_percent_rms,loo_nrmsd,parameters,residuals,aic,bic\n",
        );
        for p in &self.plans {
            for r in &p.trials {
                s.push_str(&format!(
                    "{},{},{},{},{},{},{},{},{},{},{}\n",
                    csv_cell(&p.name),
                    csv_cell(&r.trial),
                    r.percent_rms,
                    r.nrmsd,
                    r.rmse_n,
                    num(r.loo_percent_rms),
                    num(r.loo_nrmsd),
                    p.parameters,
                    p.residuals.map_or(String::new(), |n| n.to_string()),
                    num(p.aic),
                    num(p.bic)
                ));
            }
        }
        s
    }

    /// Trial `i`'s figure: the recording and every plan's prediction, their errors, the
    /// length.
    pub fn figure(&self, i: usize) -> Figure {
        let d = &self.data[i];
        let t = d.time_s.clone();
        let mut force = Panel::new("force (N)")
            .with(Series::new("measured", t.clone(), d.force_n.clone()).color("#444444"));
        let mut err = Panel::new("model − measured (N)");
        let mut title = self.titles[i].clone();
        for (k, p) in self.plans.iter().enumerate() {
            let c = PALETTE[(k + 1) % PALETTE.len()];
            let pred = &p.predictions[i];
            force = force.with(
                Series::new(p.name.clone(), t.clone(), pred.clone())
                    .color(c)
                    .width(1.6),
            );
            let e: Vec<f64> = pred.iter().zip(&d.force_n).map(|(a, b)| a - b).collect();
            err = err.with(Series::new(p.name.clone(), t.clone(), e).color(c));
            title.push_str(&format!(
                "{} {}: {:.1} %",
                if k == 0 { " —" } else { "," },
                p.name,
                p.trials[i].percent_rms
            ));
        }
        Figure::new(title, "time (s)").with(force).with(err).with(
            Panel::new("length change (mm)")
                .with(Series::new("length", t, d.length_mm.clone()).color("#0072B2")),
        )
    }
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
