//! `myolab fit` and `myolab validate`: the files and figures of the pipeline's fit and
//! validation (`myolab_pipeline::validate`), which computes every value shown here.

use anyhow::Result;
use myolab_io::atomic::write_string_atomic;
use myolab_io::output::{Outputs, StagedDir};
use myolab_pipeline::plan::{self, Inverted, Plan, TrialData};
use myolab_pipeline::validate::{
    self as pipeline, file_stem, fitted_curve, fitted_toml, load_plan, trial_title, FitReport,
    ModelSource, Validation,
};
use myolab_report::Figure;
use std::fmt::Write as _;
use std::path::Path;

/// A fit's status in words: never "converged" alone when the fit has problems.
fn fit_status(r: &FitReport) -> String {
    match (r.converged, r.problems.len()) {
        (false, _) => "NOT converged".into(),
        (true, 0) => "converged".into(),
        (true, n) => format!("POOR: the optimiser stopped, but {n} problem(s) below"),
    }
}

/// The inversions that clipped (Perreault et al. II.E cannot reach the force: the fibre at
/// its speed limit, or a force beyond the model's at `max_activation`), with the fraction of
/// samples. Samples below the floor (a force under the passive force, as at rest) are
/// ordinary and only counted in validation.json.
fn inversion_notes(inverted: &std::collections::BTreeMap<String, Inverted>) -> Vec<String> {
    inverted
        .iter()
        .filter(|(_, inv)| inv.clipped > 0)
        .map(|(src, inv)| {
            format!(
                "activation inverted from {src}: {} of {} samples ({:.1} %) clipped at the ceiling (the fibre at its speed limit, or a force beyond the model's); the prediction there is not the model's",
                inv.clipped,
                inv.time_s.len(),
                100.0 * inv.clipped as f64 / inv.time_s.len().max(1) as f64,
            )
        })
        .collect()
}

fn print_report(r: &FitReport) {
    println!(
        "fit: {} after {} iterations ({}), RMS residual {:.4} N over {} residuals, {:.3} s",
        fit_status(r),
        r.iterations,
        r.reason,
        r.rmse_n,
        r.residuals,
        r.seconds
    );
    for e in &r.estimates {
        println!(
            "  {:<24} {:>24} (from {})",
            e.name,
            value_with_se(e.value, e.std_error),
            e.initial
        );
    }
    if r.estimates.len() > 1 {
        println!("  correlation:");
        for (e, row) in r.estimates.iter().zip(&r.correlation) {
            let cells: Vec<String> = row.iter().map(|c| format!("{c:>6.3}")).collect();
            println!("    {:<24} {}", e.name, cells.join(" "));
        }
    }
    for w in &r.windows {
        let unit = if w.window.ends_with(plan::ISOTONIC_WINDOW) {
            "mm"
        } else {
            "N"
        };
        println!("  window {:<28} RMS {:.4} {unit}", w.window, w.rmse_n);
    }
    for p in &r.problems {
        println!("  PROBLEM {p}");
    }
}

pub fn fit_cmd(
    path: &Path,
    out: &Path,
    json: bool,
    plot_dir: Option<&Path>,
    accept_poor_fit: bool,
) -> Result<()> {
    let (plan, text) = load_plan(path)?;
    let dir = plan::plan_dir(path);
    let mut outputs = Outputs::new()
        .reads("plan", path)
        .reads_all("plan's recording", &plan.input_paths(&dir))
        .file("--out", out);
    if let Some(pd) = plot_dir {
        outputs = outputs.dir("--plot", pd);
    }
    outputs.check()?;
    let run = || -> myolab_pipeline::Result<_> {
        let (data, warnings) = plan.load_trials(&dir)?;
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        let fitted = pipeline::fit_plan(&plan, &data)?;
        if let Err(refused) = fitted.check(accept_poor_fit) {
            // the user sees what was fitted before the refusal
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&fitted.report).expect("serialises")
                );
            } else {
                print_report(&fitted.report);
            }
            return Err(refused);
        }
        let mut figures = Vec::new();
        if plot_dir.is_some() {
            let mut drawn = std::collections::BTreeSet::new();
            let windows = &plan.fit.as_ref().expect("fitted").windows;
            for w in windows.iter() {
                if !drawn.insert(w.trial.clone()) {
                    continue; // one figure per trial
                }
                let d = &data[&w.trial];
                let (pred, act) = fitted_curve(
                    &plan,
                    &fitted.model,
                    fitted.history.as_ref(),
                    fitted.length_offset_mm,
                    fitted.activation.as_ref(),
                    d,
                )?;
                let shaded: Vec<(String, f64, f64)> = windows
                    .iter()
                    .filter(|x| x.trial == w.trial)
                    .map(|x| ("fit window".to_string(), x.start_s, x.end_s))
                    .collect();
                let fig = trial_figure(
                    &format!(
                        "{}: the fitted model, with each fit window's activation",
                        trial_title(&plan, &w.trial)
                    ),
                    fitted.model.label(),
                    d,
                    (&pred, None),
                    Some(&act),
                    &shaded,
                );
                figures.push((format!("fit-{}.svg", file_stem(&w.trial)), fig.to_svg()));
            }
        }
        Ok((fitted, figures))
    };
    let (fitted, figures) = run().map_err(|e| myolab_pipeline::locate(path, &text, e))?;
    // every output is made before any is put in place
    let staged = match plot_dir {
        Some(pd) => {
            let staged = StagedDir::begin(pd, "fit --plot")?;
            for (name, svg) in &figures {
                write_string_atomic(&staged.path().join(name), svg)?;
            }
            Some(staged)
        }
        None => None,
    };
    write_string_atomic(out, &fitted_toml(&fitted, path))?;
    if let Some(s) = staged {
        s.commit()?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&fitted.report)?);
    } else {
        print_report(&fitted.report);
        println!("-> {}", out.display());
    }
    Ok(())
}

/// Measured and predicted force with the error trace and the length (with the predicted
/// length of an isotonic trial: `pred.1`); the activation when there is one (a passive
/// trial's is 0 throughout and gets no panel); `shaded` spans (label, start, end) in
/// seconds, drawn across every panel.
fn trial_figure(
    title: &str,
    model: &str,
    d: &TrialData,
    pred: (&[f64], Option<&[f64]>),
    act: Option<&[f64]>,
    shaded: &[(String, f64, f64)],
) -> Figure {
    crate::plot::Prediction {
        title,
        time_s: &d.time_s,
        force_axis: "force (N)",
        measured: &d.force_n,
        model,
        predicted: pred.0,
        length_axis: "length change (mm)",
        length_mm: &d.length_mm,
        predicted_length_mm: pred.1,
        activation: act,
        stimuli: &[],
        shaded,
    }
    .figure()
}

pub fn validate_cmd(
    path: &Path,
    target: &Path,
    model_file: Option<&Path>,
    json: bool,
    accept_poor_fit: bool,
) -> Result<()> {
    let (plan, text) = load_plan(path)?;
    let dir = plan::plan_dir(path);
    Outputs::new()
        .reads("plan", path)
        .reads_all("plan's recording", &plan.input_paths(&dir))
        .maybe_reads("--model", model_file)
        .dir("--out", target)
        .check()?;
    let source = model_file.map_or(ModelSource::Plan, ModelSource::File);
    let (data, run) = (|| -> myolab_pipeline::Result<_> {
        let (data, warnings) = plan.load_trials(&dir)?;
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        let run = pipeline::validate(&plan, path, &data, source, accept_poor_fit)?;
        Ok((data, run))
    })()
    .map_err(|e| myolab_pipeline::locate(path, &text, e))?;
    let mut v = run.validation;
    if run.fitted.is_some() {
        v.model = format!("{} ({})", v.model, target.join("fitted.toml").display());
    }
    // built beside the target, put in place only when everything is written
    let staged = StagedDir::begin(target, "validate")?;
    let out = staged.path();
    if let Some(f) = &run.fitted {
        write_string_atomic(&out.join("fitted.toml"), &fitted_toml(f, path))?;
    }
    for (src, inv) in &run.inverted {
        write_activation(&out.join(format!("activation-{}.csv", file_stem(src))), inv)?;
    }
    for ((p, score), pred) in plan.predictions.iter().zip(&v.trials).zip(&run.predictions) {
        let d = &data[&p.trial];
        // the scoring window, shaded when it is not the whole recording
        let (t_first, t_last) = (d.time_s[0], d.time_s[d.time_s.len() - 1]);
        let scored = (score.window_s[0], score.window_s[1]);
        let shade = if scored.0 > t_first || scored.1 < t_last {
            vec![("scoring window".to_string(), scored.0, scored.1)]
        } else {
            vec![]
        };
        let of = if score.rmse_mm.is_some() {
            " of shortening"
        } else {
            ""
        };
        let fig = trial_figure(
            &format!(
                "{}: percent RMS{of} {:.1} %, NRMSD {:.1} % (activation {})",
                trial_title(&plan, &p.trial),
                score.percent_rms,
                score.nrmsd,
                score.activation
            ),
            run.model.label(),
            d,
            (&pred.force_n, pred.length_mm.as_deref()),
            Some(&pred.activation),
            &shade,
        );
        write_string_atomic(&out.join(&score.plot), &fig.to_svg())?;
        write_prediction(
            &out.join(format!("{}.csv", file_stem(&p.trial))),
            d,
            (&pred.force_n, pred.length_mm.as_deref()),
            &pred.activation,
        )?;
    }
    write_string_atomic(&out.join("summary.csv"), &summary_csv(&v))?;
    let notes = inversion_notes(&run.inverted);
    for n in &notes {
        eprintln!("warning: {n}");
    }
    write_string_atomic(&out.join("summary.md"), &summary_md(&v, &plan, &notes))?;
    write_string_atomic(
        &out.join("validation.json"),
        &serde_json::to_string_pretty(&v)?,
    )?;
    staged.commit()?;
    if json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        if let Some(r) = &v.fit {
            print_report(r);
        }
        for s in &v.trials {
            match s.rmse_mm {
                None => println!(
                    "  {:<10} percent RMS {:>6.2} %  NRMSD {:>6.2} %  RMSE {:.3} N  ({})",
                    s.name, s.percent_rms, s.nrmsd, s.rmse_n, s.activation
                ),
                Some(mm) => println!(
                    "  {:<10} shortening: percent RMS {:>6.2} %  NRMSD {:>6.2} %  RMSE {:.4} mm; force RMSE {:.3} N  ({})",
                    s.name, s.percent_rms, s.nrmsd, mm, s.rmse_n, s.activation
                ),
            }
        }
        println!("-> {}", target.display());
    }
    Ok(())
}

fn write_activation(path: &Path, inv: &Inverted) -> Result<()> {
    let mut s = String::from("time_s,activation\n");
    for (t, a) in inv.time_s.iter().zip(&inv.activation) {
        writeln!(s, "{t},{a}").expect("string write");
    }
    Ok(write_string_atomic(path, &s)?)
}

/// A prediction's trace: the recording, the predicted force and activation, and for an
/// isotonic trial the predicted length (a last column).
fn write_prediction(
    path: &Path,
    d: &TrialData,
    (pred, pred_length): (&[f64], Option<&[f64]>),
    act: &[f64],
) -> Result<()> {
    let mut s =
        String::from("time_s,length_mm,measured_force_N,predicted_force_N,error_N,activation");
    s.push_str(if pred_length.is_some() {
        ",predicted_length_mm\n"
    } else {
        "\n"
    });
    for k in 0..d.time_s.len() {
        write!(
            s,
            "{},{},{},{},{},{}",
            d.time_s[k],
            d.length_mm[k],
            d.force_n[k],
            pred[k],
            pred[k] - d.force_n[k],
            act[k]
        )
        .expect("string write");
        match pred_length {
            Some(l) => writeln!(s, ",{}", l[k]),
            None => writeln!(s),
        }
        .expect("string write");
    }
    Ok(write_string_atomic(path, &s)?)
}

fn summary_csv(v: &Validation) -> String {
    let mut s = String::from(
        "trial,activation,percent_rms,nrmsd,rmse_N,samples,start_s,end_s,compared,rmse_mm\n",
    );
    for t in &v.trials {
        writeln!(
            s,
            "{},{},{:.4},{:.4},{:.5},{},{},{},{},{}",
            t.name,
            t.activation,
            t.percent_rms,
            t.nrmsd,
            t.rmse_n,
            t.samples,
            t.window_s[0],
            t.window_s[1],
            t.compared,
            t.rmse_mm.map_or(String::new(), |x| format!("{x:.5}"))
        )
        .expect("string write");
    }
    s
}

fn summary_md(v: &Validation, plan: &Plan, notes: &[String]) -> String {
    let mut s = format!(
        "# Validation: {}\n\nPlan `{}`; model: {}; length offset {:.3} mm.\n\n",
        plan.name.as_deref().unwrap_or("unnamed"),
        v.plan,
        v.model,
        v.length_offset_mm
    );
    if let Some(r) = &v.fit {
        writeln!(
            s,
            "## Fit\n\n{} after {} iterations, RMS residual {:.4} N ({} residuals).\n\n| parameter | value | SE | start |\n|---|---|---|---|",
            fit_status(r),
            r.iterations,
            r.rmse_n,
            r.residuals
        )
        .expect("string write");
        for e in &r.estimates {
            writeln!(
                s,
                "| {} | {:.5} | {:.5} | {} |",
                e.name, e.value, e.std_error, e.initial
            )
            .expect("string write");
        }
        s.push('\n');
    }
    if let Some(r) = &v.fit {
        for p in &r.problems {
            writeln!(s, "- **Problem**: {p}").expect("string write");
        }
        if !r.problems.is_empty() {
            s.push('\n');
        }
    }
    if !notes.is_empty() {
        s.push_str("## Inversion\n\n");
        for n in notes {
            writeln!(s, "- {n}").expect("string write");
        }
        s.push('\n');
    }
    s.push_str("## Predictions\n\n| trial | activation | percent RMS (eq. 2) | NRMSD | RMSE (N) | plot |\n|---|---|---|---|---|---|\n");
    for t in &v.trials {
        // an isotonic trial is scored on its shortening: said in its cells
        let (of, mm) = match t.rmse_mm {
            Some(x) => (" of shortening", format!(" ({x:.4} mm of shortening)")),
            None => ("", String::new()),
        };
        writeln!(
            s,
            "| {} | {} | {:.2} %{of} | {:.2} %{of} | {:.3}{mm} | [{}]({}) |",
            trial_title(plan, &t.name),
            t.activation,
            t.percent_rms,
            t.nrmsd,
            t.rmse_n,
            t.plot,
            t.plot
        )
        .expect("string write");
    }
    s
}

/// `value ± SE` with the standard error to two significant digits and the value to the same
/// decimal place (`0.0119985 ± 0.0000062`, `19.9974 ± 0.0015`); six decimals when the error
/// is not a positive number.
pub(crate) fn value_with_se(value: f64, se: f64) -> String {
    // a value a fit ran away with (1e24, 1e-272) in exponent form, never as 300 digits
    let extreme = is_extreme(value);
    if !(se > 0.0 && se.is_finite()) {
        return if extreme {
            format!("{value:.6e} ± {se}")
        } else {
            format!("{value:.6} ± {se}")
        };
    }
    if extreme {
        return format!("{value:.6e} ± {se:.2e}");
    }
    let decimals = (1 - se.log10().floor() as i32).clamp(0, 15) as usize;
    format!("{value:.decimals$} ± {se:.decimals$}")
}

/// Whether `value` is too large or too small to print positionally (|v| ≥ 1e6 or < 1e-4).
fn is_extreme(value: f64) -> bool {
    value.is_finite() && value != 0.0 && (value.abs() >= 1e6 || value.abs() < 1e-4)
}

/// A value alone, with six decimals, or in exponent form where [`is_extreme`].
pub(crate) fn plain_value(value: f64) -> String {
    if is_extreme(value) {
        format!("{value:.6e}")
    } else {
        format!("{value:.6}")
    }
}

#[cfg(test)]
mod tests {
    use super::{plain_value, value_with_se};

    #[test]
    fn standard_errors_keep_two_significant_digits() {
        assert_eq!(value_with_se(19.997449, 0.0014747), "19.9974 ± 0.0015");
        assert_eq!(
            value_with_se(0.011998469, 6.227e-6),
            "0.0119985 ± 0.0000062"
        );
        assert_eq!(value_with_se(66.17, 0.11), "66.17 ± 0.11");
        assert_eq!(value_with_se(1234.6, 56.0), "1235 ± 56");
        assert_eq!(value_with_se(5.0, f64::NAN), "5.000000 ± NaN");
        assert_eq!(
            value_with_se(2.4076990561599e24, f64::NAN),
            "2.407699e24 ± NaN"
        );
        assert_eq!(
            value_with_se(4.65e-272, 1e-273),
            "4.650000e-272 ± 1.00e-273"
        );
        assert_eq!(plain_value(27.283246), "27.283246");
        assert_eq!(plain_value(1e149), "1.000000e149");
    }
}
