//! `myolab characterize` and `myolab predict`: the pipeline's characterization
//! ([`myolab_pipeline::characterize`]) and prediction ([`myolab_pipeline::muscle`]) with the
//! CLI's files, figures and printout.

use crate::recordings_cmd::Columns;
use anyhow::{bail, Result};
use myolab_io::atomic::write_string_atomic;
use myolab_io::output::{Outputs, StagedDir};
use myolab_pipeline::characterize::{characterize, Characterization, Dynamics, ModelKind, Options};
use myolab_pipeline::muscle::{self, MuscleRecording, Predicted};
use myolab_pipeline::validate::file_stem;
use myolab_report::Figure;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A unique figure or trace name per recording: its file stem, numbered where two agree.
fn stems(paths: &[PathBuf]) -> Vec<String> {
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    paths
        .iter()
        .map(|p| {
            let s = file_stem(&p.file_stem().unwrap_or_default().to_string_lossy());
            let n = seen.entry(s.clone()).or_default();
            *n += 1;
            if *n == 1 {
                s
            } else {
                format!("{s}-{n}")
            }
        })
        .collect()
}

/// `characterize --model van_soest_hatze`: the lab's model fitted to the recordings
/// ([`myolab_pipeline::characterize::van_soest_hatze`]), its muscle file written to `out`.
fn characterize_van_soest_hatze(
    recordings: &[PathBuf],
    out: &Path,
    length_offset_mm: Option<f64>,
    given: &[String],
    sel: &Columns,
    accept_poor_fit: bool,
    json: bool,
) -> Result<()> {
    use myolab_pipeline::characterize::van_soest_hatze as vsh;
    let given = parse_given(given)?;
    Outputs::new()
        .reads_all("recording", &muscle::input_files(recordings))
        .file("--out", out)
        .check()?;
    let map = sel.map()?;
    let recs = muscle::read_all(recordings, &map)?;
    print_kinds(&recs);
    let c = vsh::characterize(
        &recs,
        &given,
        length_offset_mm.unwrap_or(0.0),
        Some(|s| eprintln!("{s}")),
    )?;
    if json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        for (n, se) in &c.std_errors {
            let v = c.parameters.estimated(n).unwrap_or(f64::NAN);
            println!("{n:>8} = {v:.5e} ± {se:.2e}");
        }
        for (f, k, e) in &c.recordings {
            println!("{f} ({}): {e:.2} % of fmax", k.as_str());
        }
        for u in &c.undetermined {
            println!("not determined: {u}");
        }
    }
    if !c.problems.is_empty() && !accept_poor_fit {
        bail!(
            "the fit cannot be trusted: {}; nothing written (to accept it: --accept-poor-fit)",
            c.problems.join("; ")
        );
    }
    let header = format!(
        "myolab characterize --model van_soest_hatze: {} recording(s)",
        recs.len()
    );
    write_string_atomic(
        out,
        &muscle::with_reader(vsh::muscle_file_text(&c, &header), &map),
    )?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

fn parse_given(given: &[String]) -> Result<Vec<(String, f64)>> {
    given
        .iter()
        .map(|kv| {
            kv.split_once('=')
                .and_then(|(k, v)| Some((k.trim().to_string(), v.trim().parse::<f64>().ok()?)))
                .ok_or_else(|| anyhow::anyhow!("--given `{kv}`: expected NAME=VALUE with a number"))
        })
        .collect()
}

/// The recognised kind of every recording, on standard error, before any fit starts.
fn print_kinds(recs: &[MuscleRecording]) {
    eprintln!("{} recording(s):", recs.len());
    eprintln!("  {:<14} {:>8} {:>8}  file", "kind", "stimuli", "samples");
    for r in recs {
        eprintln!(
            "  {:<14} {:>8} {:>8}  {}",
            r.kind.as_str(),
            r.stimuli_s.len(),
            r.time_s.len(),
            r.path.display()
        );
    }
}

#[allow(clippy::too_many_arguments)]
pub fn characterize_cmd(
    recordings: &[PathBuf],
    out: &Path,
    preset: Option<&str>,
    model: &str,
    activation: &str,
    length_offset_mm: Option<f64>,
    given: &[String],
    sel: &Columns,
    plot: Option<&Path>,
    accept_poor_fit: bool,
    slow_activation: bool,
    integrator: &str,
    json: bool,
) -> Result<()> {
    if recordings.is_empty() {
        bail!("give at least one recording");
    }
    if model == myolab_pipeline::van_soest_hatze::KIND {
        if preset.is_some() || activation != "first_order" || integrator != "rk4" {
            bail!("--model van_soest_hatze has its own activation (Hatze's calcium dynamics), integration (adaptive RODAS3) and no preset: leave out --preset, --activation and --integrator");
        }
        return characterize_van_soest_hatze(
            recordings,
            out,
            length_offset_mm,
            given,
            sel,
            accept_poor_fit,
            json,
        );
    }
    let Some(model) = ModelKind::parse(model) else {
        bail!("--model {model}: expected two_element, four_element or van_soest_hatze");
    };
    let Some(dynamics) = Dynamics::parse(activation) else {
        bail!("--activation {activation}: expected first_order or low_pass");
    };
    let Some(integrator) = muscle::integrator_named(integrator) else {
        bail!("--integrator {integrator}: expected rk4 or sdirk2");
    };
    let given = parse_given(given)?;
    Outputs::new()
        .reads_all("recording", &muscle::input_files(recordings))
        .file("--out", out)
        .maybe_dir("--plot", plot)
        .check()?;
    // the readers' warnings are the characterization's (printed with it)
    let recs = muscle::read_all(recordings, &sel.map()?)?;
    print_kinds(&recs);
    let c = characterize(
        &recs,
        &Options {
            model,
            preset: preset.map(Into::into),
            dynamics,
            length_offset_mm,
            given,
            max_iterations: None,
            slow_activation,
            integrator,
            progress: Some(|s| eprintln!("{s}")),
        },
    )?;
    if let Err(refused) = c.check(accept_poor_fit) {
        print_characterization(&c, json);
        return Err(refused.into());
    }
    let staged = match plot {
        Some(dir) => {
            let staged = StagedDir::begin(dir, "characterize --plot")?;
            for (r, stem) in recs.iter().zip(stems(recordings)) {
                let p = muscle::predict(&c.muscle, r)?;
                write_string_atomic(
                    &staged.path().join(format!("{stem}.svg")),
                    &figure(
                        &format!(
                            "{} ({}): characterized model",
                            r.path.display(),
                            r.kind.as_str()
                        ),
                        &p,
                        r,
                        c.muscle.model.label(),
                    )
                    .to_svg(),
                )?;
            }
            Some(staged)
        }
        None => None,
    };
    let text = muscle::with_reader(c.muscle_file_text(recordings), &sel.map()?);
    write_string_atomic(out, &text)?;
    if let Some(s) = staged {
        s.commit()?;
    }
    print_characterization(&c, json);
    if !json {
        println!("-> {}", out.display());
    }
    Ok(())
}

fn print_characterization(c: &Characterization, json: bool) {
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&c.to_json()).expect("serialises")
        );
        return;
    }
    for s in &c.stages {
        println!(
            "stage {:<15} {} recording(s), {} parameter(s): RMSE {:.4} N after {} iterations{}",
            s.name,
            s.recordings.len(),
            s.parameters.len(),
            s.rmse_n,
            s.iterations,
            if s.converged { "" } else { " (not converged)" }
        );
    }
    for n in &c.notes {
        println!("note: {n}");
    }
    println!("estimates (the last stage's fit):");
    for e in &c.report.estimates {
        println!(
            "  {:<22} {:>24}",
            e.name,
            crate::validate_cmd::value_with_se(e.value, e.std_error)
        );
    }
    println!("assumed (not determined by these recordings):");
    for a in &c.assumed {
        println!(
            "  {:<22} {:>12}  ({})",
            a.name,
            crate::validate_cmd::plain_value(a.value),
            a.determined_by
        );
    }
    println!("per recording (force above rest; on an isotonic lever, the shortening):");
    for r in &c.recordings {
        match r.rmse_mm {
            Some(mm) => println!(
                "  {} ({}): shortening RMSE {mm:.4} mm, {:.2} % RMS (force RMSE {:.4} N)",
                r.file,
                r.kind.as_str(),
                r.percent_rms,
                r.rmse_n
            ),
            None => println!(
                "  {} ({}): RMSE {:.4} N, {:.2} % RMS",
                r.file,
                r.kind.as_str(),
                r.rmse_n,
                r.percent_rms
            ),
        }
    }
    for w in &c.warnings {
        println!("warning: {w}");
    }
    for p in &c.report.problems {
        println!("problem: {p}");
    }
}

fn figure(title: &str, p: &Predicted, r: &MuscleRecording, model: &str) -> Figure {
    crate::plot::Prediction {
        title,
        time_s: &p.time_s,
        force_axis: "force above rest (N)",
        measured: &p.measured_n,
        model,
        predicted: &p.predicted_n,
        length_axis: "length (mm)",
        length_mm: &p.length_mm,
        predicted_length_mm: p.predicted_length_mm.as_deref(),
        activation: Some(&p.activation),
        stimuli: &r.stimuli_s,
        shaded: &[],
    }
    .figure()
}

pub fn predict_cmd(
    muscle_file: &Path,
    recordings: &[PathBuf],
    out: Option<&Path>,
    sel: &Columns,
    fmax_n: Option<f64>,
    plot: bool,
    json: bool,
) -> Result<()> {
    if recordings.is_empty() {
        bail!("give at least one recording");
    }
    if let Some(f) = fmax_n {
        if !(f.is_finite() && f > 0.0) {
            bail!("--fmax-n {f}: must be a finite force > 0 (N)");
        }
    }
    if plot && out.is_none() {
        bail!("--plot writes its figures into --out DIR: give --out");
    }
    Outputs::new()
        .reads("muscle file", muscle_file)
        .reads_all("recording", &muscle::input_files(recordings))
        .maybe_dir("--out", out)
        .check()?;
    let m = muscle::AnyMuscle::load(muscle_file)?;
    let (map, note) = muscle::reader_for(muscle_file, sel.map()?)?;
    if let Some(n) = note {
        eprintln!("note: {n}");
    }
    let recs = muscle::read_all(recordings, &map)?;
    for r in &recs {
        for w in &r.warnings {
            eprintln!("warning: {}: {w}", r.path.display());
        }
    }
    let mut results = Vec::new();
    for r in &recs {
        results.push(muscle::predict_any(&m, r, fmax_n)?);
    }
    if let Some(dir) = out {
        let staged = StagedDir::begin(dir, "predict")?;
        for ((p, r), stem) in results.iter().zip(&recs).zip(stems(recordings)) {
            // an isotonic recording's predicted length beside its recorded one
            let mut s = String::from(
                "time_s,length_mm,measured_above_rest_N,predicted_above_rest_N,activation,measured_force_N,predicted_force_N",
            );
            s.push_str(match p.predicted_length_mm {
                Some(_) => ",predicted_length_mm\n",
                None => "\n",
            });
            for k in 0..p.time_s.len() {
                write!(
                    s,
                    "{},{},{},{},{},{},{}",
                    p.time_s[k],
                    p.length_mm[k],
                    p.measured_n[k],
                    p.predicted_n[k],
                    p.activation[k],
                    p.measured_force_n[k],
                    p.predicted_force_n[k]
                )
                .expect("string write");
                match &p.predicted_length_mm {
                    Some(l) => writeln!(s, ",{}", l[k]),
                    None => writeln!(s),
                }
                .expect("string write");
            }
            write_string_atomic(&staged.path().join(format!("{stem}.csv")), &s)?;
            if plot {
                let title = match p.predicted_length_mm {
                    Some(_) => format!(
                        "{} ({}): predicted from its own stimulus against its lever, {:.1} % RMS of the shortening",
                        r.path.display(),
                        r.kind.as_str(),
                        p.percent_rms
                    ),
                    None => format!(
                        "{} ({}): predicted from its own length and stimulus, {:.1} % RMS",
                        r.path.display(),
                        r.kind.as_str(),
                        p.percent_rms
                    ),
                };
                write_string_atomic(
                    &staged.path().join(format!("{stem}.svg")),
                    &figure(&title, p, r, m.label()).to_svg(),
                )?;
            }
        }
        write_string_atomic(
            &staged.path().join("predictions.json"),
            &serde_json::to_string_pretty(&muscle::predictions_json(muscle_file, &results))?,
        )?;
        staged.commit()?;
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&muscle::predictions_json(muscle_file, &results))?
        );
    } else {
        for p in &results {
            let (what, unit) = match p.compared {
                "shortening_mm" => ("shortening: ", "mm"),
                _ => ("", "N"),
            };
            let lab = p.lab.map_or(String::new(), |l| {
                format!(
                    "; force {:.2} % of F_max ({:.2} N) over {:.3}-{:.3} s",
                    l.rmse_percent_fmax, l.fmax_n, l.window_s[0], l.window_s[1]
                )
            });
            println!(
                "{} ({}, {} stimuli): {what}{:.2} % RMS, NRMSD {:.2} %, RMSE {:.4} {unit}{lab}",
                p.file,
                p.kind.as_str(),
                p.stimuli,
                p.percent_rms,
                p.nrmsd,
                p.rmse
            );
        }
        if let Some(d) = out {
            println!("-> {}", d.display());
        }
    }
    Ok(())
}
