//! `myolab`: build, simulate, fit and validate Hill-type muscle models.

mod analyze_cmd;
mod bluemel_cmd;
mod characterize_cmd;
mod compare_cmd;
mod demo;
mod models_cmd;
mod osim_cmd;
mod perreault_cmd;
mod plot;
mod plot_cmd;
mod recordings_cmd;
mod screen_cmd;
mod validate_cmd;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "myolab",
    version,
    about = "Hill-type muscle models: simulate, fit, validate"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one experiment file and write its trace.
    Simulate {
        /// Experiment file (TOML); see examples/.
        experiment: PathBuf,
        /// Output trace (CSV, columns with units in their names).
        #[arg(long)]
        out: PathBuf,
        /// Also write an SVG figure of force, length and activation.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Print a machine-readable summary on standard output.
        #[arg(long)]
        json: bool,
        /// Refuse (no output, non-zero exit) a run whose explicit integrator went beyond its
        /// stability limit, instead of warning.
        #[arg(long)]
        strict: bool,
    },
    /// List every model, its parameters, units, defaults and sources.
    Models {
        #[arg(long)]
        json: bool,
    },
    /// Describe a recording: format, channels with roles and units, rate, stimuli, protocol.
    Inspect {
        /// A recording: CSV with units in the header, Aurora .ddf, OpenSim .sto/.mot.
        file: PathBuf,
        #[command(flatten)]
        select: recordings_cmd::Selection,
        #[arg(long)]
        json: bool,
    },
    /// Convert a recording to the toolkit's recording CSV (or .sto), in physical units.
    Import {
        file: PathBuf,
        /// Output: `.csv` (columns time_s, length_mm, force_N|mN, stimulus, …) or `.sto`.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        select: recordings_cmd::Selection,
        /// Keep unused channels (no unit, all zero), which are left out by default.
        #[arg(long)]
        all_channels: bool,
        #[arg(long)]
        json: bool,
    },
    /// Fit the two-element model to recordings as a plan says (Levenberg-Marquardt).
    Fit {
        /// Plan file (TOML); see examples/herzog-leonard-2002.toml and examples/plans/.
        plan: PathBuf,
        /// Fitted model (TOML: [model], length_offset_mm and the [fit] report).
        #[arg(long)]
        out: PathBuf,
        /// Write a figure per fitted trial (measured and fitted force) into this folder.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Write the fit even when it has problems (parameters the data do not determine,
        /// values on their bounds, no convergence), which otherwise refuse it.
        #[arg(long)]
        accept_poor_fit: bool,
        #[arg(long)]
        json: bool,
    },
    /// Fit or load a model, obtain activation, predict each trial and score it.
    Validate {
        plan: PathBuf,
        /// Output folder: per-trial CSV and SVG, summary.csv, summary.md, validation.json.
        #[arg(long)]
        out: PathBuf,
        /// Use a model written by `myolab fit` instead of the plan's [fit].
        #[arg(long)]
        model: Option<PathBuf>,
        /// Validate with the plan's fit even when it has problems (see `fit`).
        #[arg(long)]
        accept_poor_fit: bool,
        #[arg(long)]
        json: bool,
    },
    /// Characterize a muscle from its own recordings: recognise each (twitch, tetanus, work
    /// loop, ramp, passive stretch), fit the two-element model and its activation from the
    /// stimulus in stages, then jointly; write the muscle file.
    Characterize {
        /// Recordings with length, force and a stimulus channel or protocol.
        #[arg(required = true)]
        recordings: Vec<PathBuf>,
        /// Muscle file (TOML: [model], length_offset_mm, [activation], [fit], [characterize]).
        #[arg(long)]
        out: PathBuf,
        /// Preset the fit starts from and keeps where the recordings say nothing (default:
        /// cat_soleus for two_element, stick_insect_A for four_element; `myolab models`).
        #[arg(long)]
        preset: Option<String>,
        /// Model kind: two_element, four_element (Blümel et al.'s, massless; lengths in
        /// absolute mm, forces in mN), or van_soest_hatze (van Soest & Bobbert with Hatze's
        /// calcium dynamics, SI units; its ten estimated parameters fitted, absolute force
        /// compared; no --preset, --activation or --integrator).
        #[arg(long, default_value = "two_element")]
        model: String,
        /// Activation dynamics from the stimulus: first_order or low_pass.
        #[arg(long, default_value = "first_order")]
        activation: String,
        /// Muscle-tendon length (mm) at the recordings' zero of length (default: the first
        /// isometric recording's length, else a work loop's centre or a stretch's resting
        /// length, puts the fibre at l_opt).
        #[arg(long)]
        length_offset_mm: Option<f64>,
        /// A value the lab supplies, NAME=VALUE (repeatable): a parameter of the model
        /// (two_element: l_opt_mm, f_max_n, tendon_slack_mm, …) or the activation's
        /// (tau_act_s, emd_s, …).
        /// Kept, never fitted, reported as given; a given l_opt_mm scales the preset's
        /// tendon_slack_mm with it unless that is given too.
        #[arg(long, value_name = "NAME=VALUE")]
        given: Vec<String>,
        #[command(flatten)]
        select: recordings_cmd::Columns,
        /// Write a figure per recording (recorded and fitted force) into this folder.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Write the muscle file even when the fit has problems (see `fit`).
        #[arg(long)]
        accept_poor_fit: bool,
        /// Do not test the slow activation component (two more fits where a tetanus is
        /// among the recordings; docs/characterize.md).
        #[arg(long)]
        no_slow_activation: bool,
        /// How the recordings are simulated: rk4 (0.1 ms steps) or sdirk2 (1 ms steps, about
        /// six times faster, for slow movements only; docs/characterize.md). The muscle file
        /// keeps it, and `predict` follows it.
        #[arg(long, default_value = "rk4")]
        integrator: String,
        #[arg(long)]
        json: bool,
    },
    /// Predict recordings with a characterized muscle, driven by each recording's own length
    /// and stimulus, and score the force (percent RMS, NRMSD, RMSE).
    Predict {
        /// Muscle file: written by `myolab characterize`, or a lab's model (`[model] kind =
        /// "van_soest_hatze"` with its `[model.parameters]`).
        muscle: PathBuf,
        #[arg(required = true)]
        recordings: Vec<PathBuf>,
        /// Output folder: a trace CSV per recording and predictions.json (and figures with --plot).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        select: recordings_cmd::Columns,
        /// The force (N) that `rmse_percent_fmax` is a percentage of, so that models are
        /// compared on one scale (default: the muscle's own maximal isometric force).
        #[arg(long, value_name = "F", allow_negative_numbers = true)]
        fmax_n: Option<f64>,
        /// Write a figure per recording into --out.
        #[arg(long)]
        plot: bool,
        #[arg(long)]
        json: bool,
    },
    /// Run several plans (models, or ways of fitting one) on the same trials and compare
    /// them: per-trial percent RMS and NRMSD, leave-one-trial-out errors, fitted parameters,
    /// AIC and BIC.
    Compare {
        /// Plans predicting the same trials from the same recordings; or, with
        /// --recordings, muscle files (as `predict` takes) predicting those recordings.
        #[arg(required = true, num_args = 2..)]
        plans: Vec<PathBuf>,
        /// Recordings the muscle files predict, side by side on one scale
        /// (`rmse_percent_fmax` per recording and muscle, mean ± SD per kind).
        #[arg(long, num_args = 1..)]
        recordings: Vec<PathBuf>,
        #[command(flatten)]
        select: recordings_cmd::Columns,
        /// With --recordings: the force (N) every percentage is of (default: the first
        /// muscle's F_max).
        #[arg(long, value_name = "F", allow_negative_numbers = true)]
        fmax_n: Option<f64>,
        /// Output folder: compare.json, compare.csv, compare.md and a figure per trial.
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Screen trials: fit each as a non-negative combination of reference responses.
    Screen {
        /// Reference recordings (e.g. responses to constant 10, 20, 30 Hz stimulation).
        #[arg(long = "reference", num_args = 1.., required = true)]
        references: Vec<PathBuf>,
        /// One trial to screen.
        #[arg(long)]
        trial: Option<PathBuf>,
        /// Screen every recording in a folder (the references excepted).
        #[arg(long)]
        trials: Option<PathBuf>,
        /// Acceptance threshold on the percent-RMS error (the paper's 20 %).
        #[arg(long, default_value_t = 20.0)]
        threshold: f64,
        /// Write the table of accepted and rejected trials (CSV).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        select: recordings_cmd::Columns,
        #[arg(long)]
        json: bool,
    },
    /// Run a study of the papers: `bluemel` (muscle-specific vs mean parameters).
    Study {
        #[command(subcommand)]
        study: StudyKind,
    },
    /// Simulate a muscle of an OpenSim .osim model (Thelen2003, Millard2012, DeGroote2016)
    /// under a prescribed muscle-tendon length and excitation.
    Osim(osim_cmd::OsimArgs),
    /// Draw recordings: length and force on one time axis, stimuli marked.
    Plot {
        /// Recordings (any format the readers take).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Figure (SVG; default: the first file's name with .svg, in this folder).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// A lab's analyses of lever recordings: twitch kinetics, work loops (as workloopR).
    Analyze {
        #[command(subcommand)]
        kind: analyze_cmd::AnalyzeKind,
    },
    /// Run both seed models under the papers' protocols and write traces and figures.
    Demo {
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum StudyKind {
    /// Blümel et al. (2012): activation fits, 4 configurations × muscles × 10 conditions,
    /// NRMSD, statistics, Table 2 and Figs. 6-8 (default: the virtual population).
    Bluemel {
        /// Study configuration (TOML): seed, pattern spike files, or the user's muscles and
        /// recordings. Default: the paper's design on the virtual population, seed 1.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output folder (results.json, report.md, figures; store/ keeps finished work).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
    },
    /// Perreault et al.: the Hill model's error on a Huxley virtual muscle, by stimulation
    /// rate, perturbation amplitude and bandwidth; natural activation and screening.
    Perreault {
        /// Study configuration (TOML): seed, perturbation_seed, threshold_percent, [muscle].
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
    },
}

fn main() {
    quiet_on_closed_stdout();
    let cli = Cli::parse();
    if let Err(e) = dispatch(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// `myolab models | head -1`: when the reader of standard output goes away, the next print
/// fails; that ends the program quietly (status 0) instead of with a panic message. Every
/// other panic keeps the default report.
fn quiet_on_closed_stdout() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if payload.starts_with("failed printing to stdout") && payload.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate {
            experiment,
            out,
            plot,
            json,
            strict,
        } => simulate_cmd(&experiment, &out, plot.as_deref(), json, strict),
        Command::Models { json } => models_cmd::print(json),
        Command::Demo { out, json } => demo::run(&out, json),
        Command::Analyze { kind } => analyze_cmd::analyze_cmd(&kind),
        Command::Plot { files, out } => plot_cmd::plot_cmd(&files, out.as_deref()),
        Command::Osim(args) => osim_cmd::osim_cmd(&args),
        Command::Study {
            study:
                StudyKind::Bluemel {
                    config,
                    out,
                    threads,
                    json,
                },
        } => bluemel_cmd::bluemel_cmd(config.as_deref(), &out, threads, json),
        Command::Study {
            study:
                StudyKind::Perreault {
                    config,
                    out,
                    threads,
                    json,
                },
        } => perreault_cmd::perreault_cmd(config.as_deref(), &out, threads, json),
        Command::Fit {
            plan,
            out,
            plot,
            accept_poor_fit,
            json,
        } => validate_cmd::fit_cmd(&plan, &out, json, plot.as_deref(), accept_poor_fit),
        Command::Validate {
            plan,
            out,
            model,
            accept_poor_fit,
            json,
        } => validate_cmd::validate_cmd(&plan, &out, model.as_deref(), json, accept_poor_fit),
        Command::Characterize {
            recordings,
            out,
            preset,
            model,
            activation,
            length_offset_mm,
            given,
            select,
            plot,
            accept_poor_fit,
            no_slow_activation,
            integrator,
            json,
        } => characterize_cmd::characterize_cmd(
            &recordings,
            &out,
            preset.as_deref(),
            &model,
            &activation,
            length_offset_mm,
            &given,
            &select,
            plot.as_deref(),
            accept_poor_fit,
            !no_slow_activation,
            &integrator,
            json,
        ),
        Command::Predict {
            muscle,
            recordings,
            out,
            select,
            fmax_n,
            plot,
            json,
        } => characterize_cmd::predict_cmd(
            &muscle,
            &recordings,
            out.as_deref(),
            &select,
            fmax_n,
            plot,
            json,
        ),
        Command::Compare {
            plans,
            recordings,
            select,
            fmax_n,
            out,
            json,
        } => {
            if recordings.is_empty() {
                compare_cmd::compare_cmd(&plans, out.as_deref(), json)
            } else {
                compare_cmd::compare_muscles_cmd(
                    &plans,
                    &recordings,
                    &select,
                    fmax_n,
                    out.as_deref(),
                    json,
                )
            }
        }
        Command::Screen {
            references,
            trial,
            trials,
            threshold,
            out,
            select,
            json,
        } => screen_cmd::screen_cmd(
            &references,
            trial.as_deref(),
            trials.as_deref(),
            threshold,
            &select,
            out.as_deref(),
            json,
        ),
        Command::Inspect { file, select, json } => {
            recordings_cmd::inspect_cmd(&file, &select, json)
        }
        Command::Import {
            file,
            out,
            select,
            all_channels,
            json,
        } => recordings_cmd::import_cmd(&file, &out, &select, all_channels, json),
    }
}

pub use myolab_pipeline::text::{parse_toml, read_text};
use myolab_pipeline::{experiment, run};

/// Read and parse an experiment file; errors name the file and line.
pub fn load_experiment(path: &Path) -> Result<(experiment::Experiment, String)> {
    Ok(myolab_pipeline::load_toml(path)?)
}

/// Point an error of the run that `path` (holding `text`) set up at its file and line
/// ([`myolab_pipeline::locate`]); an error from outside the pipeline gets the file's name in
/// front, unless it names it already.
pub fn locate_error(path: &Path, text: &str, e: anyhow::Error) -> anyhow::Error {
    let e = match e.downcast::<myolab_pipeline::ConfigError>() {
        Ok(c) => return myolab_pipeline::locate(path, text, c.into()).into(),
        Err(e) => e,
    };
    match e.downcast::<myolab_pipeline::Error>() {
        Ok(p) => myolab_pipeline::locate(path, text, p).into(),
        Err(e) => {
            let shown = path.display().to_string();
            if format!("{e:#}").contains(&shown) {
                e
            } else {
                e.context(shown)
            }
        }
    }
}

fn simulate_cmd(
    path: &Path,
    out: &Path,
    plot_path: Option<&Path>,
    json: bool,
    strict: bool,
) -> Result<()> {
    let (exp, text) = load_experiment(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    myolab_io::output::Outputs::new()
        .reads("experiment", path)
        .reads_all("experiment's input", &exp.input_paths(dir))
        .file("--out", out)
        .maybe_file("--plot", plot_path)
        .check()?;
    let result =
        run::run_experiment(&exp, dir).map_err(|e| myolab_pipeline::locate(path, &text, e))?;
    if strict {
        if let Some(st) = &result.sim.stability {
            anyhow::bail!("{}: {st} (refused: --strict)", path.display());
        }
    }
    for w in &result.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    myolab_io::trace_csv::write_trace_csv(out, &result.sim.trace)?;
    if let Some(p) = plot_path {
        let fig = plot::trace_figure(&result.summary.name, &result.sim.trace, &result.spikes);
        myolab_io::atomic::write_string_atomic(p, &fig.to_svg())?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&result.summary)?);
    } else {
        let s = &result.summary;
        println!(
            "{}: {} samples, peak {} = {:.4} at {:.3} s, {} integrator steps -> {}",
            s.name,
            s.samples,
            s.force_column,
            s.peak_force,
            s.peak_force_time_s,
            s.stats.steps,
            out.display()
        );
    }
    Ok(())
}
