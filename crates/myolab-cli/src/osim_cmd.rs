//! `myolab osim`: a shell over [`myolab_pipeline::osim`] (an OpenSim `.osim` muscle under a
//! prescribed length and excitation): checks the outputs, runs, writes the trace and figure,
//! prints the summary.

use anyhow::Result;
use myolab_io::atomic::write_string_atomic;
use myolab_pipeline::osim::{run, OsimRun};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct OsimArgs {
    /// OpenSim model file (.osim).
    pub model: PathBuf,
    /// Muscle to simulate (needed when the file holds more than one that myolab implements).
    #[arg(long)]
    pub muscle: Option<String>,
    /// Muscle-tendon length (m), or the mean of a sine with --amplitude. Default: the length
    /// at which the fibre is at its optimal length with a slack tendon.
    #[arg(long)]
    pub length: Option<f64>,
    /// Amplitude of a sinusoidal muscle-tendon length (m): L = length + amplitude·sin(2πft).
    #[arg(long, default_value_t = 0.0)]
    pub amplitude: f64,
    /// Frequency of the sinusoidal length (Hz).
    #[arg(long, default_value_t = 1.0)]
    pub frequency: f64,
    /// Excitation: a constant (`0.5`) or time:value points joined linearly and held after the
    /// last (`0:0.05,0.1:0.05,0.11:1,0.6:1,0.61:0.05`); values in [0, 1].
    #[arg(long)]
    pub excitation: String,
    /// Simulated time (s).
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Output rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Output trace (CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write an SVG figure of tendon force, fibre length and activation.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

pub fn osim_cmd(a: &OsimArgs) -> Result<()> {
    myolab_io::output::Outputs::new()
        .reads("model", &a.model)
        .file("--out", &a.out)
        .maybe_file("--plot", a.plot.as_deref())
        .check()?;
    let trace = run(&OsimRun {
        model: a.model.clone(),
        muscle: a.muscle.clone(),
        length_m: a.length,
        amplitude_m: a.amplitude,
        frequency_hz: a.frequency,
        excitation: a.excitation.clone(),
        duration_s: a.duration,
        rate_hz: a.rate,
    })
    .map_err(|e| match e {
        // a refused value's message starts with its key: the option, as the user typed it
        myolab_pipeline::Error::Config(c) => anyhow::anyhow!("--{}", c.message),
        e => e.into(),
    })?;
    trace.write_csv(&a.out)?;
    if let Some(p) = &a.plot {
        write_string_atomic(p, &trace.figure().to_svg())?;
    }
    let mut summary = trace.summary.clone();
    summary["out"] = a.out.display().to_string().into();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let (peak, at) = (
            summary["peak_tendon_force_N"].as_f64().unwrap_or(f64::NAN),
            summary["peak_time_s"].as_f64().unwrap_or(f64::NAN),
        );
        eprintln!(
            "{} `{}`: {} samples, peak tendon force {peak:.3} N at {at} s; wrote {}",
            trace.class,
            trace.name,
            trace.rows.len(),
            a.out.display()
        );
        if !trace.defaulted.is_empty() {
            eprintln!("OpenSim defaults used for: {}", trace.defaulted.join(", "));
        }
        for adj in &trace.adjustments {
            eprintln!("adjusted as OpenSim does: {adj}");
        }
    }
    Ok(())
}
