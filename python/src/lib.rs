//! `myolab._myolab`: the native half of the Python package. Every function here reads its
//! arguments, calls `myolab-pipeline` (the code the CLI runs), and hands back plain values:
//! numpy arrays, and JSON text of the very structs the CLI prints with `--json`, so the
//! two front ends agree to the last bit. The Python half (`myolab/__init__.py`) wraps them.
//!
//! Long calls release the GIL (`Python::allow_threads`).

use myolab_core::trace::Trace;
use myolab_io::csv_source::ColumnMap;
use myolab_pipeline::experiment::{experiment_from_table, experiment_from_text};
use myolab_pipeline::validate::{self, ModelSource};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

create_exception!(
    // `myolab.InputError`: the module that names it, so that it pickles (Ray sends it back)
    myolab,
    InputError,
    PyValueError,
    "Bad input or a run that cannot be carried out; the message names the file, line, table, key or trial."
);

fn input_error(e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(e.to_string())
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(input_error)
}

/// Overrides as `[(dotted key, value)]` from the JSON of a Python dict.
fn overrides(json: Option<&str>) -> PyResult<Vec<(String, toml::Value)>> {
    let Some(json) = json else { return Ok(vec![]) };
    let map: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(json).map_err(|e| input_error(format!("overrides: {e}")))?;
    map.into_iter()
        .map(|(k, v)| {
            let v = toml::Value::try_from(&v)
                .map_err(|e| input_error(format!("override `{k}`: {e}")))?;
            Ok((k, v))
        })
        .collect()
}

fn arrays<'py>(py: Python<'py>, cols: &[Vec<f64>]) -> Vec<Bound<'py, PyArray1<f64>>> {
    cols.iter().map(|c| PyArray1::from_slice(py, c)).collect()
}

/// Column names, their arrays, and a summary (JSON).
type Columns<'py> = (Vec<String>, Vec<Bound<'py, PyArray1<f64>>>, String);

type SimulateOut<'py> = (
    Vec<String>,
    Vec<Bound<'py, PyArray1<f64>>>,
    String,
    Vec<f64>,
);

/// Run an experiment. `source` is TOML text (`is_json = False`, named `label` in errors) or
/// the JSON of a dict of the same schema; `base_dir` resolves its relative paths; overrides
/// (JSON `{"model.parameters.f_max_n": 30}`) are applied before it is built. Returns the
/// trace's column names and arrays, the summary (JSON, as `simulate --json`) and the
/// stimulus times.
#[pyfunction]
#[pyo3(signature = (source, label, base_dir, is_json, overrides_json=None))]
fn simulate<'py>(
    py: Python<'py>,
    source: &str,
    label: &str,
    base_dir: PathBuf,
    is_json: bool,
    overrides_json: Option<&str>,
) -> PyResult<SimulateOut<'py>> {
    let over = overrides(overrides_json)?;
    let label = PathBuf::from(label);
    let out = py.allow_threads(|| -> myolab_pipeline::Result<_> {
        let exp = if is_json {
            let table: toml::Table = serde_json::from_str(source).map_err(|e| {
                myolab_pipeline::ConfigError::new("", "", format!("experiment: {e}"))
            })?;
            experiment_from_table(table, &over)?
        } else {
            experiment_from_text(&label, source, &over)?
        };
        myolab_pipeline::run_experiment(&exp, &base_dir)
    });
    // a dict has no lines: its errors name the table and key only
    let text = if is_json { "" } else { source };
    let out = out.map_err(|e| input_error(myolab_pipeline::locate(&label, text, e)))?;
    let names = out.sim.trace.names().to_vec();
    Ok((
        names,
        arrays(py, out.sim.trace.columns()),
        to_json(&out.summary)?,
        out.spikes,
    ))
}

/// A configuration file's text, read as the CLI reads it (size limit, UTF-8, BOM dropped).
#[pyfunction]
fn read_text(path: PathBuf) -> PyResult<String> {
    myolab_pipeline::read_text(&path).map_err(input_error)
}

/// Write a trace as the CLI's trace CSV.
#[pyfunction]
fn write_trace_csv(
    py: Python<'_>,
    path: PathBuf,
    names: Vec<String>,
    columns: Vec<PyReadonlyArray1<'_, f64>>,
) -> PyResult<()> {
    let cols: Vec<Vec<f64>> = columns.iter().map(|c| c.as_array().to_vec()).collect();
    if cols.len() != names.len() || cols.iter().any(|c| c.len() != cols[0].len()) {
        return Err(input_error(
            "a trace needs one column of equal length per name",
        ));
    }
    let trace = Trace::from_columns(names, cols);
    py.allow_threads(|| myolab_io::trace_csv::write_trace_csv(&path, &trace))
        .map_err(input_error)
}

fn column_map(json: &str) -> PyResult<ColumnMap> {
    serde_json::from_str(json).map_err(|e| input_error(format!("options: {e}")))
}

type RecordingOut<'py> = (Vec<String>, Vec<Bound<'py, PyArray1<f64>>>, String);

/// Read a recording as `import` would write it. Returns the column names, the arrays, and
/// the rest (format, stimulus times, rate, protocol, metadata, warnings) as JSON.
#[pyfunction]
fn read_recording<'py>(
    py: Python<'py>,
    path: PathBuf,
    options_json: &str,
    all_channels: bool,
) -> PyResult<RecordingOut<'py>> {
    let map = column_map(options_json)?;
    let rec = py
        .allow_threads(|| myolab_pipeline::recording::import(&path, &map, all_channels))
        .map_err(input_error)?;
    Ok((rec.columns.clone(), arrays(py, &rec.data), to_json(&rec)?))
}

/// `inspect --json`, as JSON text.
#[pyfunction]
fn inspect(py: Python<'_>, path: PathBuf, options_json: &str) -> PyResult<String> {
    let map = column_map(options_json)?;
    let report = py
        .allow_threads(|| myolab_io::open::inspect(myolab_io::open::open(&path, &map)?))
        .map_err(input_error)?;
    to_json(&report)
}

/// `models --json`, as JSON text.
#[pyfunction]
fn models() -> PyResult<String> {
    to_json(&myolab_pipeline::catalogue::models())
}

fn load_plan(path: &Path) -> PyResult<(myolab_pipeline::Plan, String)> {
    validate::load_plan(path).map_err(input_error)
}

/// `fit`: returns (report JSON as `fit --json`, the model and length offset as JSON, the
/// fitted file's TOML text, warnings).
#[pyfunction]
#[pyo3(signature = (plan_path, accept_poor_fit=false))]
fn fit(
    py: Python<'_>,
    plan_path: PathBuf,
    accept_poor_fit: bool,
) -> PyResult<(String, String, String, Vec<String>)> {
    let (plan, text) = load_plan(&plan_path)?;
    let dir = myolab_pipeline::plan::plan_dir(&plan_path);
    let (fitted, warnings) = py
        .allow_threads(|| -> myolab_pipeline::Result<_> {
            let (data, warnings) = plan.load_trials(&dir)?;
            let fitted = validate::fit_plan(&plan, &data)?;
            fitted.check(accept_poor_fit)?;
            Ok((fitted, warnings))
        })
        .map_err(|e| input_error(myolab_pipeline::locate(&plan_path, &text, e)))?;
    let model = serde_json::json!({
        "model": { "kind": fitted.kind(), "parameters": fitted.model.parameters_json() },
        "length_offset_mm": fitted.length_offset_mm,
    });
    Ok((
        to_json(&fitted.report)?,
        to_json(&model)?,
        validate::fitted_toml(&fitted, &plan_path),
        warnings,
    ))
}

type ValidateOut<'py> = (
    String,
    Vec<(
        String,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )>,
    Option<String>,
    Vec<String>,
);

/// `validate`: returns the validation (JSON as `validate --json`), per [[predict]] the trial
/// and its time (s), measured force (N), predicted force (N) and activation, the fitted
/// file's text when the plan's [fit] made one, and warnings.
#[pyfunction]
#[pyo3(signature = (plan_path, model_path=None, accept_poor_fit=false))]
fn validate_plan<'py>(
    py: Python<'py>,
    plan_path: PathBuf,
    model_path: Option<PathBuf>,
    accept_poor_fit: bool,
) -> PyResult<ValidateOut<'py>> {
    let (plan, text) = load_plan(&plan_path)?;
    let dir = myolab_pipeline::plan::plan_dir(&plan_path);
    let source = model_path
        .as_deref()
        .map_or(ModelSource::Plan, ModelSource::File);
    let (data, run, warnings) = py
        .allow_threads(|| -> myolab_pipeline::Result<_> {
            let (data, warnings) = plan.load_trials(&dir)?;
            let run = validate::validate(&plan, &plan_path, &data, source, accept_poor_fit)?;
            Ok((data, run, warnings))
        })
        .map_err(|e| input_error(myolab_pipeline::locate(&plan_path, &text, e)))?;
    let traces = run
        .predictions
        .iter()
        .map(|p| {
            let d = &data[&p.trial];
            (
                p.trial.clone(),
                PyArray1::from_slice(py, &d.time_s),
                PyArray1::from_slice(py, &d.force_n),
                PyArray1::from_slice(py, &p.force_n),
                PyArray1::from_slice(py, &p.activation),
            )
        })
        .collect();
    Ok((
        to_json(&run.validation)?,
        traces,
        run.fitted
            .as_ref()
            .map(|f| validate::fitted_toml(f, &plan_path)),
        warnings,
    ))
}

/// `screen --json`, as JSON text: each trial (and each recording of `trials_dir` that is
/// not a reference) against the references.
#[pyfunction]
#[pyo3(signature = (references, trials, trials_dir, threshold, options_json))]
fn screen(
    py: Python<'_>,
    references: Vec<PathBuf>,
    trials: Vec<PathBuf>,
    trials_dir: Option<PathBuf>,
    threshold: f64,
    options_json: &str,
) -> PyResult<String> {
    use myolab_pipeline::screen::{screen, trial_paths, Screening};
    let map = column_map(options_json)?;
    let report = py
        .allow_threads(|| -> myolab_pipeline::Result<_> {
            let mut paths = trials.clone();
            paths.extend(trial_paths(&references, None, trials_dir.as_deref())?);
            let results = screen(&references, &paths, threshold, &map)?;
            Ok(Screening::new(threshold, &references, results))
        })
        .map_err(input_error)?;
    to_json(&report)
}

/// A [`Remote`](myolab_study::Remote) that hands each batch of pending tasks to a Python
/// callable, `executor(study, context, pending)` with `pending` a list of `(key, seed, spec)`,
/// which returns an iterable of `(index, key, output_json)` as results arrive (the Ray
/// executor of `myolab/study.py`, whose workers call [`study_run_tasks`]). An exception it
/// raises (an interrupt, a worker's `InputError`) is kept and re-raised as itself once the
/// runner has stored what came back before it.
struct PyRemote {
    executor: Py<PyAny>,
    error: std::sync::Mutex<Option<PyErr>>,
}

impl myolab_study::Remote for PyRemote {
    fn execute(
        &self,
        batch: &myolab_study::Batch,
        done: &mut dyn FnMut(usize, &str, &str) -> Result<(), myolab_study::StudyError>,
    ) -> Result<(), myolab_study::StudyError> {
        Python::with_gil(|py| {
            let fail = |e: PyErr| {
                let message = e.to_string();
                *self.error.lock().expect("not poisoned") = Some(e);
                myolab_study::StudyError::Remote {
                    key: batch.study.to_string(),
                    message,
                }
            };
            let pending: Vec<(String, u64, String)> = batch
                .pending
                .iter()
                .map(|p| (p.key.clone(), p.seed, p.spec.clone()))
                .collect();
            let results = self
                .executor
                .call1(py, (batch.study, batch.context, pending))
                .map_err(fail)?;
            for item in results.bind(py).try_iter().map_err(fail)? {
                let (i, key, output): (usize, String, String) =
                    item.and_then(|x| x.extract()).map_err(fail)?;
                done(i, &key, &output)?;
            }
            Ok(())
        })
    }
}

/// The execution of a study from Python: local threads, or the Python `executor`; progress
/// through the Python callable `progress(finished, total)` (which writes to Python's
/// `sys.stderr`, so that a notebook shows it), instead of the terminal's bar.
fn execution(
    threads: Option<usize>,
    executor: Option<Py<PyAny>>,
    progress: Option<Py<PyAny>>,
) -> (
    myolab_pipeline::study::Execution,
    Option<std::sync::Arc<PyRemote>>,
) {
    let remote = executor.map(|executor| {
        std::sync::Arc::new(PyRemote {
            executor,
            error: std::sync::Mutex::new(None),
        })
    });
    let observer = progress.map(|f| {
        std::sync::Arc::new(move |done: usize, total: usize| {
            // progress is a courtesy: an error in showing it must not stop the study
            Python::with_gil(|py| {
                let _ = f.call1(py, (done, total));
            })
        }) as std::sync::Arc<dyn Fn(usize, usize) + Send + Sync>
    });
    let execution = myolab_pipeline::study::Execution {
        threads,
        progress: false,
        observer,
        remote: remote
            .clone()
            .map(|r| r as std::sync::Arc<dyn myolab_study::Remote>),
    };
    (execution, remote)
}

/// A study's error: the executor's own exception when it raised one, else an `InputError`.
fn study_error(e: myolab_pipeline::Error, remote: Option<std::sync::Arc<PyRemote>>) -> PyErr {
    remote
        .and_then(|r| r.error.lock().expect("not poisoned").take())
        .unwrap_or_else(|| input_error(e))
}

/// `study bluemel`: runs the study into `out` (resuming its store) and returns (summary JSON
/// as `study bluemel --json`, results and statistics JSON as results.json holds them,
/// warnings). With `executor`, pending tasks go to it ([`PyRemote`]) instead of local
/// threads.
#[pyfunction]
#[pyo3(signature = (out, config=None, threads=None, executor=None, progress=None))]
fn study_bluemel(
    py: Python<'_>,
    out: PathBuf,
    config: Option<PathBuf>,
    threads: Option<usize>,
    executor: Option<Py<PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, String, Vec<String>)> {
    let (execution, remote) = execution(threads, executor, progress);
    let o = py
        .allow_threads(|| myolab_pipeline::study::bluemel::run(config.as_deref(), &out, &execution))
        .map_err(|e| study_error(e, remote))?;
    let full = serde_json::json!({ "results": o.results, "statistics": o.stats });
    Ok((to_json(&o.summary)?, to_json(&full)?, o.warnings))
}

/// `study perreault`: as [`study_bluemel`], for the Perreault study.
#[pyfunction]
#[pyo3(signature = (out, config=None, threads=None, executor=None, progress=None))]
fn study_perreault(
    py: Python<'_>,
    out: PathBuf,
    config: Option<PathBuf>,
    threads: Option<usize>,
    executor: Option<Py<PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, String, Vec<String>)> {
    let (execution, remote) = execution(threads, executor, progress);
    let o = py
        .allow_threads(|| {
            myolab_pipeline::study::perreault::run(config.as_deref(), &out, &execution)
        })
        .map_err(|e| study_error(e, remote))?;
    Ok((to_json(&o.summary)?, to_json(&o.results)?, o.warnings))
}

/// `osim`: an OpenSim muscle under a prescribed length and excitation. Returns the trace's
/// column names and arrays and the summary (JSON, as `osim --json` without `out`).
#[pyfunction]
#[pyo3(signature = (model, excitation, muscle=None, length_m=None, amplitude_m=0.0, frequency_hz=1.0, duration_s=1.0, rate_hz=1000.0))]
#[allow(clippy::too_many_arguments)] // the CLI's options, one argument each
fn osim<'py>(
    py: Python<'py>,
    model: PathBuf,
    excitation: String,
    muscle: Option<String>,
    length_m: Option<f64>,
    amplitude_m: f64,
    frequency_hz: f64,
    duration_s: f64,
    rate_hz: f64,
) -> PyResult<Columns<'py>> {
    use myolab_pipeline::osim::{run, OsimRun, COLUMNS};
    let run_of = OsimRun {
        model,
        muscle,
        length_m,
        amplitude_m,
        frequency_hz,
        excitation,
        duration_s,
        rate_hz,
    };
    let trace = py.allow_threads(|| run(&run_of)).map_err(input_error)?;
    let cols: Vec<Vec<f64>> = (0..COLUMNS.len()).map(|j| trace.column(j)).collect();
    Ok((
        COLUMNS.iter().map(|c| c.to_string()).collect(),
        arrays(py, &cols),
        to_json(&trace.summary)?,
    ))
}

/// `compare`: (the object `compare --json` prints, per plan and trial the predicted force, per
/// trial the recording's time, force and length, warnings).
#[pyfunction]
#[allow(clippy::type_complexity)] // the three groups of arrays the wrapper names
fn compare<'py>(
    py: Python<'py>,
    plans: Vec<PathBuf>,
) -> PyResult<(
    String,
    Vec<Vec<Bound<'py, PyArray1<f64>>>>,
    Vec<Vec<Bound<'py, PyArray1<f64>>>>,
    Vec<String>,
)> {
    let c = py
        .allow_threads(|| myolab_pipeline::compare::compare(&plans, None))
        .map_err(input_error)?;
    let predictions = c.plans.iter().map(|p| arrays(py, &p.predictions)).collect();
    let recordings = c
        .data
        .iter()
        .map(|d| {
            arrays(
                py,
                &[d.time_s.clone(), d.force_n.clone(), d.length_mm.clone()],
            )
        })
        .collect();
    Ok((to_json(&c)?, predictions, recordings, c.warnings.clone()))
}

/// A remote worker's part of a study: rebuild the tasks of `study` from their specs and the
/// study's `context`, run each with its seed, and return `(key, output_json)` per spec.
#[pyfunction]
fn study_run_tasks(
    py: Python<'_>,
    study: &str,
    context: &str,
    specs: Vec<(String, u64)>,
) -> PyResult<Vec<(String, String)>> {
    py.allow_threads(|| myolab_study::run_specs(study, context, &specs))
        .map_err(input_error)
}

/// `characterize`: returns (the object `characterize --json` prints, the muscle file's text,
/// warnings). A poor fit raises unless `accept_poor_fit`.
#[pyfunction]
#[pyo3(signature = (recordings, options_json, preset, activation, length_offset_mm=None, accept_poor_fit=false, slow_activation=true, integrator="rk4", given=vec![], model="two_element"))]
fn characterize(
    py: Python<'_>,
    recordings: Vec<PathBuf>,
    options_json: &str,
    preset: Option<String>,
    activation: &str,
    length_offset_mm: Option<f64>,
    accept_poor_fit: bool,
    slow_activation: bool,
    integrator: &str,
    given: Vec<(String, f64)>,
    model: &str,
) -> PyResult<(String, String, Vec<String>)> {
    use myolab_pipeline::characterize::{characterize, Dynamics, ModelKind, Options};
    let map = column_map(options_json)?;
    if model == myolab_pipeline::van_soest_hatze::KIND {
        // the lab's model: its own activation and integration, no preset
        if preset.is_some() || activation != "first_order" || integrator != "rk4" {
            return Err(input_error(
                "model `van_soest_hatze` has its own activation, integration and no preset: leave out preset, activation and integrator",
            ));
        }
        use myolab_pipeline::characterize::van_soest_hatze as vsh;
        let c = py
            .allow_threads(|| -> myolab_pipeline::Result<_> {
                let recs = myolab_pipeline::muscle::read_all(&recordings, &map)?;
                vsh::characterize(&recs, &given, length_offset_mm.unwrap_or(0.0), Some(|s| eprintln!("{s}")))
            })
            .map_err(input_error)?;
        if !c.problems.is_empty() && !accept_poor_fit {
            return Err(input_error(format!(
                "the fit cannot be trusted: {}; nothing written (to accept it: accept_poor_fit=True)",
                c.problems.join("; ")
            )));
        }
        let header = format!("myolab characterize --model van_soest_hatze: {} recording(s)", recordings.len());
        let text = myolab_pipeline::muscle::with_reader(vsh::muscle_file_text(&c, &header), &map);
        return Ok((to_json(&c)?, text, Vec::new()));
    }
    let model = ModelKind::parse(model).ok_or_else(|| {
        input_error(format!(
            "model `{model}`: expected two_element, four_element or van_soest_hatze"
        ))
    })?;
    let dynamics = Dynamics::parse(activation).ok_or_else(|| {
        input_error(format!(
            "activation `{activation}`: expected first_order or low_pass"
        ))
    })?;
    let integrator = myolab_pipeline::muscle::integrator_named(integrator)
        .ok_or_else(|| input_error(format!("integrator `{integrator}`: expected rk4 or sdirk2")))?;
    let c = py
        .allow_threads(|| -> myolab_pipeline::Result<_> {
            let recs = myolab_pipeline::muscle::read_all(&recordings, &map)?;
            let c = characterize(
                &recs,
                &Options {
                    model,
                    preset,
                    dynamics,
                    length_offset_mm,
                    given,
                    max_iterations: None,
                    slow_activation,
                    integrator,
                    // standard error, as the studies' progress (a notebook shows it)
                    progress: Some(|s| eprintln!("{s}")),
                },
            )?;
            c.check(accept_poor_fit)?;
            Ok(c)
        })
        .map_err(input_error)?;
    Ok((
        to_json(&c.to_json())?,
        myolab_pipeline::muscle::with_reader(c.muscle_file_text(&recordings), &map),
        c.warnings.clone(),
    ))
}

type PredictOut<'py> = (String, Vec<Vec<Bound<'py, PyArray1<f64>>>>, Vec<String>);

/// `predict`: returns (the object `predict --json` prints, per recording the arrays time (s),
/// length (mm), measured and predicted force above rest (N), activation, measured and
/// predicted absolute force (N); warnings). `fmax_n`: the scale of `rmse_percent_fmax`.
#[pyfunction]
#[pyo3(signature = (muscle, recordings, options_json, fmax_n=None))]
fn predict<'py>(
    py: Python<'py>,
    muscle: PathBuf,
    recordings: Vec<PathBuf>,
    options_json: &str,
    fmax_n: Option<f64>,
) -> PyResult<PredictOut<'py>> {
    use myolab_pipeline::muscle;
    let map = column_map(options_json)?;
    if let Some(f) = fmax_n {
        if !(f.is_finite() && f > 0.0) {
            return Err(input_error(format!("fmax_n = {f}: must be a finite force > 0 (N)")));
        }
    }
    let (results, warnings) = py
        .allow_threads(|| -> myolab_pipeline::Result<_> {
            let m = muscle::AnyMuscle::load(&muscle)?;
            let (map, note) = muscle::reader_for(&muscle, map)?;
            let recs = muscle::read_all(&recordings, &map)?;
            let mut warnings: Vec<String> = note.into_iter().collect();
            let mut results = Vec::new();
            for r in &recs {
                for w in &r.warnings {
                    warnings.push(format!("{}: {w}", r.path.display()));
                }
                results.push(muscle::predict_any(&m, r, fmax_n)?);
            }
            Ok((results, warnings))
        })
        .map_err(input_error)?;
    let traces = results
        .iter()
        .map(|p| {
            let mut columns = vec![
                p.time_s.clone(),
                p.length_mm.clone(),
                p.measured_n.clone(),
                p.predicted_n.clone(),
                p.activation.clone(),
                p.measured_force_n.clone(),
                p.predicted_force_n.clone(),
            ];
            // an isotonic recording's predicted length, as predict --out's CSV has it
            columns.extend(p.predicted_length_mm.clone());
            arrays(py, &columns)
        })
        .collect();
    Ok((
        to_json(&muscle::predictions_json(&muscle, &results))?,
        traces,
        warnings,
    ))
}

/// `analyze isometric --json` as JSON text, and warnings.
#[pyfunction]
fn analyze_isometric(
    py: Python<'_>,
    inputs: Vec<PathBuf>,
    rising: Vec<f64>,
    relaxing: Option<Vec<f64>>,
    gear_ratio: f64,
    invert_position: bool,
) -> PyResult<(String, Vec<String>)> {
    use myolab_pipeline::analyze;
    let corrections = myolab_io::lever::Corrections {
        gear_ratio,
        invert_position,
    };
    let b = py
        .allow_threads(|| -> myolab_pipeline::Result<_> {
            let files = analyze::expand(&inputs)?;
            analyze::isometric(&files, corrections, &rising, relaxing.as_deref())
        })
        .map_err(input_error)?;
    Ok((to_json(&analyze::isometric_json(&b))?, b.warnings))
}

/// `analyze workloop --json` as JSON text, and warnings. `cycles` is lo, p2p or t2t.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn analyze_workloop(
    py: Python<'_>,
    inputs: Vec<PathBuf>,
    cycles: &str,
    keep: Vec<usize>,
    velocity_sign: f64,
    cycle_frequency_hz: Option<f64>,
    time_correct: bool,
    gear_ratio: f64,
    invert_position: bool,
) -> PyResult<(String, Vec<String>)> {
    use myolab_pipeline::analyze;
    let def = myolab_core::analysis::workloop::CycleDef::parse(cycles)
        .ok_or_else(|| input_error(format!("cycles `{cycles}`: one of lo, p2p, t2t")))?;
    let opts = myolab_io::lever::WorkloopOptions {
        cycles: def,
        keep,
        velocity_sign,
        cycle_frequency_hz,
    };
    let corrections = myolab_io::lever::Corrections {
        gear_ratio,
        invert_position,
    };
    let w = py
        .allow_threads(|| -> myolab_pipeline::Result<_> {
            let files = analyze::expand(&inputs)?;
            analyze::workloop(&files, corrections, &opts, time_correct)
        })
        .map_err(input_error)?;
    Ok((to_json(&analyze::workloop_json(&w))?, w.batch.warnings))
}

/// Benchmark support (`python/bench/bench_python.py`): the mean seconds of parsing and
/// running the experiment in Rust alone, `repeats` times, with no Python objects made: the
/// baseline of the Python call's overhead.
#[pyfunction]
fn rust_simulate_seconds(
    py: Python<'_>,
    source: &str,
    label: &str,
    base_dir: PathBuf,
    is_json: bool,
    repeats: usize,
) -> PyResult<f64> {
    let label = PathBuf::from(label);
    py.allow_threads(|| -> myolab_pipeline::Result<f64> {
        let started = std::time::Instant::now();
        for _ in 0..repeats.max(1) {
            let exp = if is_json {
                let table: toml::Table = serde_json::from_str(source).map_err(|e| {
                    myolab_pipeline::ConfigError::new("", "", format!("experiment: {e}"))
                })?;
                experiment_from_table(table, &[])?
            } else {
                experiment_from_text(&label, source, &[])?
            };
            std::hint::black_box(myolab_pipeline::run_experiment(&exp, &base_dir)?);
        }
        Ok(started.elapsed().as_secs_f64() / repeats.max(1) as f64)
    })
    .map_err(input_error)
}

#[pymodule]
fn _myolab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(read_text, m)?)?;
    m.add_function(wrap_pyfunction!(write_trace_csv, m)?)?;
    m.add_function(wrap_pyfunction!(read_recording, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(validate_plan, m)?)?;
    m.add_function(wrap_pyfunction!(rust_simulate_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(screen, m)?)?;
    m.add_function(wrap_pyfunction!(characterize, m)?)?;
    m.add_function(wrap_pyfunction!(predict, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_isometric, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_workloop, m)?)?;
    m.add_function(wrap_pyfunction!(study_bluemel, m)?)?;
    m.add_function(wrap_pyfunction!(study_perreault, m)?)?;
    m.add_function(wrap_pyfunction!(study_run_tasks, m)?)?;
    m.add_function(wrap_pyfunction!(osim, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    Ok(())
}
