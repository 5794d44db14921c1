//! `myolab analyze isometric` and `myolab analyze workloop`: a shell over
//! `myolab_io::lever` (definitions in docs/analysis.md).

use anyhow::{anyhow, bail, Result};
use myolab_core::analysis::workloop::CycleDef;
use myolab_io::atomic::write_string_atomic;
use myolab_io::lever::{self, Corrections, LeverTrace, WorkloopOptions};
use myolab_io::output::{Outputs, StagedDir};
use myolab_pipeline::analyze;
use myolab_report::{Figure, Panel, Series};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Subcommand)]
pub enum AnalyzeKind {
    /// Twitch or tetanus kinetics (workloopR `isometric_timing`): stimulus, peak, set points.
    Isometric {
        /// Recordings (Aurora .ddf, CSV, .sto), or folders of them.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Rising set points, percent of the force rise (default 10,90).
        #[arg(long, default_value = "10,90")]
        rising: String,
        /// Relaxing set points (default 90,50 for a twitch, none for a tetanus).
        #[arg(long)]
        relaxing: Option<String>,
        #[command(flatten)]
        corrections: CorrectionArgs,
        /// Write a figure per recording (force with the set points marked) into this folder.
        #[arg(long)]
        plot: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Work and net power per cycle of work-loop recordings (workloopR `select_cycles`,
    /// `analyze_workloop`); a folder or several files are analysed as a batch.
    Workloop {
        /// Recordings or folders of them (sorted by file name).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Cycle definition: lo (L0 to L0), p2p (peak to peak), t2t (trough to trough).
        #[arg(long, default_value = "lo")]
        cycles: String,
        /// Cycles to keep: a range `2:4` or a list `2,3,4` (default 4:6, workloopR's).
        #[arg(long, default_value = "4:6")]
        keep: String,
        /// Velocity sign (workloopR's M): -1 makes shortening positive when position grows
        /// with lengthening.
        #[arg(long, default_value_t = -1.0, allow_hyphen_values = true)]
        velocity_sign: f64,
        /// Cycle frequency (Hz) when the protocol has no `Sine Wave` step.
        #[arg(long)]
        cycle_frequency: Option<f64>,
        /// Remove the linear drift between the first and last trial (workloopR
        /// `time_correct`; by file modification time).
        #[arg(long)]
        time_correct: bool,
        #[command(flatten)]
        corrections: CorrectionArgs,
        /// Output folder: a trace CSV per recording, summary.csv and summary.md.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write figures (force-length loops per cycle, instantaneous power) into this folder.
        #[arg(long)]
        plot: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

/// workloopR's `fix_GR` and `invert_position`.
#[derive(clap::Args, Debug, Clone)]
pub struct CorrectionArgs {
    /// Gear ratio G: force × G, position ÷ G.
    // a negative value reaches the domain check (`--gear-ratio -2` was the argument
    // parser's "unexpected argument", issue 35)
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub gear_ratio: f64,
    /// Multiply position by −1.
    #[arg(long)]
    pub invert_position: bool,
}

impl CorrectionArgs {
    /// The corrections; the readers check the gear ratio (one rule, for every command).
    fn get(&self) -> Corrections {
        Corrections {
            gear_ratio: self.gear_ratio,
            invert_position: self.invert_position,
        }
    }
}

fn percents(flag: &str, text: &str) -> Result<Vec<f64>> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    text.split(',')
        .map(|s| {
            // the range (0, 100) is checked by the analysis itself
            s.trim()
                .parse()
                .map_err(|_| anyhow!("{flag} `{text}`: `{s}` is not a number"))
        })
        .collect()
}

/// The largest cycle number `--keep` takes (a recording of 1e7 samples, the simulation
/// limit, holds fewer cycles at any rate a lever runs): checked before a range is expanded,
/// which `1:18446744073709551615` once did, into a panic, and `1:1000000000` into an 8 GB
/// allocation.
const MAX_CYCLE: usize = 100_000;

/// `2:4` or `2,3,4`.
fn cycle_list(text: &str) -> Result<Vec<usize>> {
    let bad = || {
        anyhow!("--keep `{text}`: give a range `2:4` or a list `2,3,4` of cycle numbers (from 1)")
    };
    let v: Vec<usize> = if let Some((a, b)) = text.split_once(':') {
        let (a, b): (usize, usize) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b {
            return Err(bad());
        }
        if b > MAX_CYCLE {
            return Err(anyhow!(
                "--keep `{text}`: cycle {b} is beyond the largest a recording holds ({MAX_CYCLE})"
            ));
        }
        (a..=b).collect()
    } else {
        text.split(',')
            .map(|s| s.trim().parse().map_err(|_| bad()))
            .collect::<Result<_>>()?
    };
    if v.is_empty() || v.contains(&0) {
        return Err(bad());
    }
    if let Some(b) = v.iter().find(|&&c| c > MAX_CYCLE) {
        return Err(anyhow!(
            "--keep `{text}`: cycle {b} is beyond the largest a recording holds ({MAX_CYCLE})"
        ));
    }
    Ok(v)
}

pub fn analyze_cmd(kind: &AnalyzeKind) -> Result<()> {
    match kind {
        AnalyzeKind::Isometric {
            files,
            rising,
            relaxing,
            corrections,
            plot,
            json,
        } => isometric(
            files,
            rising,
            relaxing.as_deref(),
            corrections,
            plot.as_deref(),
            *json,
        ),
        AnalyzeKind::Workloop {
            inputs,
            cycles,
            keep,
            velocity_sign,
            cycle_frequency,
            time_correct,
            corrections,
            out,
            plot,
            json,
        } => {
            let def = CycleDef::parse(cycles)
                .ok_or_else(|| anyhow!("--cycles `{cycles}`: one of lo, p2p, t2t"))?;
            let opts = WorkloopOptions {
                cycles: def,
                keep: cycle_list(keep)?,
                velocity_sign: *velocity_sign,
                cycle_frequency_hz: *cycle_frequency,
            };
            if let Some(f) = cycle_frequency {
                if !(f.is_finite() && *f > 0.0) {
                    bail!("--cycle-frequency {f}: must be finite and > 0");
                }
            }
            workloop(
                inputs,
                &opts,
                *time_correct,
                corrections,
                out.as_deref(),
                plot.as_deref(),
                *json,
            )
        }
    }
}

/// The recordings named by `inputs` (folders expanded), checked against the outputs before
/// any is read.
fn files_checked(
    inputs: &[PathBuf],
    out: Option<&Path>,
    plot: Option<&Path>,
) -> Result<Vec<PathBuf>> {
    let files = analyze::expand(inputs)?;
    Outputs::new()
        .reads_all("recording", &files)
        .maybe_dir("--out", out)
        .maybe_dir("--plot", plot)
        .check()?;
    Ok(files)
}

fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

fn isometric(
    inputs: &[PathBuf],
    rising: &str,
    relaxing: Option<&str>,
    corr: &CorrectionArgs,
    plot: Option<&Path>,
    json: bool,
) -> Result<()> {
    let rising = percents("--rising", rising)?;
    let relaxing = relaxing.map(|r| percents("--relaxing", r)).transpose()?;
    let files = files_checked(inputs, None, plot)?;
    let batch = analyze::isometric(&files, corr.get(), &rising, relaxing.as_deref())?;
    warn(&batch.warnings);
    let (traces, results) = (&batch.traces, &batch.results);
    if let Some(dir) = plot {
        let staged = StagedDir::begin(dir, "analyze isometric --plot")?;
        for (t, r) in traces.iter().zip(results) {
            let marks: Vec<f64> = std::iter::once(r.stimulus_time_s)
                .chain(std::iter::once(r.peak_time_s))
                .chain(r.rising.iter().chain(&r.relaxing).map(|p| p.time_s))
                .collect();
            // the set points themselves, at their time and force
            let (px, py): (Vec<f64>, Vec<f64>) =
                std::iter::once((r.stimulus_time_s, r.stimulus_force_mn))
                    .chain(std::iter::once((r.peak_time_s, r.peak_force_mn)))
                    .chain(
                        r.rising
                            .iter()
                            .chain(&r.relaxing)
                            .map(|p| (p.time_s, p.force_mn)),
                    )
                    .unzip();
            let label = format!(
                "stimulus, peak, rising {}, relaxing {}",
                percent_list(&r.rising),
                percent_list(&r.relaxing)
            );
            let fig = Figure::new(
                format!(
                    "{}: peak {:.2} mN at {:.4} s, time to peak {:.4} s",
                    r.file, r.peak_force_mn, r.peak_time_s, r.time_to_peak_s
                ),
                "time (s)",
            )
            .with(
                Panel::new("force (mN)")
                    .with(Series::new("force", t.time_s.clone(), t.force_mn.clone()))
                    .with(Series::new(label, px, py).color("#D55E00").markers())
                    .events("stimulus, peak and set points", marks),
            );
            write_string_atomic(
                &staged.path().join(format!("{}.svg", r.file)),
                &fig.to_svg(),
            )?;
        }
        staged.commit()?;
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&analyze::isometric_json(&batch))?
        );
    } else {
        for r in results {
            println!(
                "{}: stimulus at {:.4} s ({:.3} mN), peak {:.3} mN at {:.4} s, time to peak {:.4} s{}",
                r.file,
                r.stimulus_time_s,
                r.stimulus_force_mn,
                r.peak_force_mn,
                r.peak_time_s,
                r.time_to_peak_s,
                r.half_relaxation_s
                    .map(|h| format!(", half relaxation {h:.4} s"))
                    .unwrap_or_default()
            );
            for (phase, pts) in [("rising", &r.rising), ("relaxing", &r.relaxing)] {
                for p in pts {
                    println!(
                        "  {phase:<8} {:>5.1} %  {:.4} s  {:.3} mN",
                        p.percent, p.time_s, p.force_mn
                    );
                }
            }
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn workloop(
    inputs: &[PathBuf],
    opts: &WorkloopOptions,
    correct: bool,
    corr: &CorrectionArgs,
    out: Option<&Path>,
    plot: Option<&Path>,
    json: bool,
) -> Result<()> {
    let files = files_checked(inputs, out, plot)?;
    let w = analyze::workloop(&files, corr.get(), opts, correct)?;
    warn(&w.batch.warnings);
    let (traces, results) = (&w.batch.traces, &w.batch.results);
    let mut csv = String::from("file,stimulus,mean_work_J,mean_power_W,mtime_s");
    let mut md = String::from("| file | stimulus | mean work (J) | mean power (W) | mtime (s) |");
    if correct {
        csv.push_str(",time_corrected_work_J,time_corrected_power_W");
        md.push_str(" time-corrected work (J) | time-corrected power (W) |");
    }
    csv.push('\n');
    md.push_str(if correct {
        "\n|---|---|---|---|---|---|---|\n"
    } else {
        "\n|---|---|---|---|---|\n"
    });
    for row in &w.summary {
        write!(
            csv,
            "{},{},{},{},{}",
            row.file, row.stimulus, row.mean_work_j, row.mean_power_w, row.mtime_s
        )
        .expect("string");
        write!(
            md,
            "| {} | {} | {:.6e} | {:.6e} | {:.0} |",
            row.file, row.stimulus, row.mean_work_j, row.mean_power_w, row.mtime_s
        )
        .expect("string");
        if let (Some(cw), Some(cp)) = (row.time_corrected_work_j, row.time_corrected_power_w) {
            write!(csv, ",{cw},{cp}").expect("string");
            write!(md, " {cw:.6e} | {cp:.6e} |").expect("string");
        }
        csv.push('\n');
        md.push('\n');
    }
    if let Some(dir) = out {
        let staged = StagedDir::begin(dir, "analyze workloop --out")?;
        for (t, r) in traces.iter().zip(results) {
            write_string_atomic(
                &staged.path().join(format!("{}.csv", r.file)),
                &r.trace_csv(t),
            )?;
        }
        write_string_atomic(&staged.path().join("summary.csv"), &csv)?;
        write_string_atomic(&staged.path().join("summary.md"), &md)?;
        staged.commit()?;
    }
    if let Some(dir) = plot {
        let staged = StagedDir::begin(dir, "analyze workloop --plot")?;
        for (t, r) in traces.iter().zip(results) {
            let (loops, power) = loop_figures(t, r);
            write_string_atomic(
                &staged.path().join(format!("{}.svg", r.file)),
                &loops.to_svg(),
            )?;
            write_string_atomic(
                &staged.path().join(format!("{}-power.svg", r.file)),
                &power.to_svg(),
            )?;
        }
        staged.commit()?;
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&analyze::workloop_json(&w))?
        );
    } else {
        for r in results {
            println!("{} (cycle frequency {} Hz):", r.file, r.cycle_frequency_hz);
            for c in &r.cycles {
                println!(
                    "  cycle {:>2}  work {:>12.6e} J  net power {:>12.6e} W",
                    c.cycle, c.work_j, c.net_power_w
                );
            }
        }
        if results.len() > 1 {
            print!("{md}");
        }
    }
    Ok(())
}

/// The set points' percentages, for a legend: `10/90 %`, or `none`.
fn percent_list(points: &[lever::SetPointOut]) -> String {
    if points.is_empty() {
        return "none".into();
    }
    let p: Vec<String> = points.iter().map(|p| format!("{}", p.percent)).collect();
    format!("{} %", p.join("/"))
}

/// Force against position, one loop per kept cycle with arrowheads along the direction of
/// travel (a loop run anticlockwise in this plot does net positive work), and the
/// instantaneous power against percent of cycle.
fn loop_figures(t: &LeverTrace, r: &lever::WorkloopResult) -> (Figure, Figure) {
    const COLORS: [&str; 6] = [
        "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9",
    ];
    let mut loops = Panel::new("force (mN)");
    let mut power = Panel::new("instantaneous power (W)");
    for (k, c) in r.detail.iter().enumerate() {
        let range = c.first..c.first + c.percent_of_cycle.len();
        let col = COLORS[k % COLORS.len()];
        let name = format!("cycle {}: {:.3e} J", c.number, c.work_j);
        loops = loops.with(
            Series::new(
                name,
                t.position_mm[range.clone()].to_vec(),
                t.force_mn[range].to_vec(),
            )
            .color(col)
            .arrows(),
        );
        let (x, y): (Vec<f64>, Vec<f64>) = c
            .percent_of_cycle
            .iter()
            .zip(&c.power_w)
            .filter(|(_, p)| p.is_finite())
            .map(|(a, b)| (*a, *b))
            .unzip();
        power = power.with(Series::new(format!("cycle {}", c.number), x, y).color(col));
    }
    let title = format!(
        "{}: work loops at {} Hz, mean net power {:.3e} W",
        r.file,
        r.cycle_frequency_hz,
        r.mean_power_w()
    );
    (
        Figure::new(
            format!("{title} (arrows: direction of travel; anticlockwise: net work by the muscle)"),
            "position (mm)",
        )
        .with(loops),
        Figure::new(title, "percent of cycle").with(power),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_is_bounded_before_a_range_is_expanded() {
        assert_eq!(cycle_list("2:4").unwrap(), vec![2, 3, 4]);
        assert_eq!(cycle_list("2, 5").unwrap(), vec![2, 5]);
        for huge in [
            "1:18446744073709551615",
            "1:1000000000",
            "1:100001",
            "3,100001",
        ] {
            let e = cycle_list(huge).unwrap_err().to_string();
            assert!(
                e.contains("beyond the largest a recording holds (100000)"),
                "{huge}: {e}"
            );
        }
        assert!(cycle_list("1:18446744073709551616").is_err());
        assert!(cycle_list("0:3").is_err() && cycle_list("4:2").is_err());
    }
}
