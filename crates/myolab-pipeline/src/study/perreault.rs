//! Perreault, Heckman & Sandercock's Hill-model error study on the Huxley virtual muscle: its
//! configuration, the run, and the folder it writes (results.json, report.md, figures).
//! `myolab study perreault` and Python's `myolab.study.perreault` call [`run`].

use crate::error::{ConfigError, Result};
use myolab_core::model::huxley::HuxleyParams;
use myolab_io::atomic::write_string_atomic;
use myolab_report::bars::{BarChart, Bars};
use myolab_report::{Figure, Panel, Series};
use myolab_study::perreault::{
    self, linear_fit, PerreaultResults, Scored, Stimulation, PERTURBATIONS, RATES_HZ,
};
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PerreaultConfig {
    /// Base seed (stimulation trains, natural pools, noise) and the perturbation seed.
    #[serde(default)]
    pub seed: Option<u64>,
    #[serde(default)]
    pub perturbation_seed: Option<u64>,
    /// Screening threshold on the percent-RMS error (default 20, the paper's).
    #[serde(default)]
    pub threshold_percent: Option<f64>,
    /// Overrides of the virtual muscle's parameters (`HuxleyParams` names).
    #[serde(default)]
    pub muscle: Option<toml::Table>,
}

/// The percent-RMS error of the electrical trial at `rate` (constant or `random` intervals)
/// under perturbation `p`; NaN when the study has none.
pub fn err_of(v: &[Scored], rate: f64, random: bool, p: &perreault::Perturbation) -> f64 {
    v.iter()
        .find(|s| {
            s.perturbation == *p
                && matches!(s.stimulation, Stimulation::Electrical { rate_hz, random: r } if rate_hz == rate && r == random)
        })
        .map(|s| s.percent_rms)
        .unwrap_or(f64::NAN)
}

/// What a run of the study produced (its folder is written).
#[derive(Debug)]
pub struct Outcome {
    pub results: PerreaultResults,
    /// Per electrical rate: (rate, intercept, slope, R²) of percent RMS against RMS velocity.
    pub slopes: Vec<(f64, f64, f64, f64)>,
    pub threshold_percent: f64,
    pub seconds: f64,
    /// The summary `study perreault --json` prints.
    pub summary: serde_json::Value,
    pub warnings: Vec<String>,
}

/// Run the study (configuration file `config`, or the defaults) into the folder `out`,
/// resuming what its store holds, its tasks run as `execution` says.
pub fn run(config: Option<&Path>, out: &Path, execution: &super::Execution) -> Result<Outcome> {
    let (cfg, text) = match config {
        Some(p) => crate::text::load_toml::<PerreaultConfig>(p)?,
        None => (PerreaultConfig::default(), String::new()),
    };
    let go = || -> Result<Outcome> {
        let started = std::time::Instant::now();
        let muscle: HuxleyParams =
            crate::experiment::overlay(HuxleyParams::default(), cfg.muscle.as_ref()).map_err(
                |mut e| {
                    e.table = "muscle".into();
                    e
                },
            )?;
        myolab_core::model::huxley::Huxley::new(muscle)
            .map_err(|e| ConfigError::param("muscle", e))?;
        let seed = cfg.seed.unwrap_or(1);
        let threshold = cfg.threshold_percent.unwrap_or(20.0);
        if threshold.is_nan() || threshold <= 0.0 {
            return Err(ConfigError::new(
                "",
                "threshold_percent",
                format!("threshold_percent {threshold}: must be positive"),
            )
            .into());
        }
        let resolved = serde_json::json!({
            "seed": seed,
            "perturbation_seed": cfg.perturbation_seed.unwrap_or(1),
            "threshold_percent": threshold,
            "muscle": muscle,
        });
        let folder = myolab_study::StudyFolder::claim(out, "perreault", &resolved)?;
        let mut warnings = folder.warnings.clone();
        let runner = execution.runner(folder.store(), seed);
        let r = perreault::run(
            &muscle,
            cfg.perturbation_seed.unwrap_or(1),
            &runner,
            threshold,
        )?;
        warnings.extend(r.warnings.iter().cloned());
        let slopes = velocity_slopes(&r);
        write_perreault(out, &r, &slopes)?;
        let seconds = started.elapsed().as_secs_f64();
        folder.write_run_stats(r.tasks_run, r.tasks_loaded, seconds)?;
        let accepted = r.screening.iter().filter(|s| s.accepted).count();
        let errors: Vec<_> = r
            .electrical
            .iter()
            .map(|s| serde_json::json!({"trial": s.trial, "percent_rms": s.percent_rms, "rms_velocity_mm_per_s": s.rms_velocity_mm_per_s}))
            .collect();
        let summary = serde_json::json!({
            "estimates": r.estimated.estimates,
            "electrical": errors,
            "velocity_fits": slopes.iter().map(|(rate, a, b, r2)| serde_json::json!({"rate_hz": rate, "intercept_percent": a, "slope_percent_per_mm_per_s": b, "r_squared": r2})).collect::<Vec<_>>(),
            "natural": r.natural.iter().map(|s| serde_json::json!({"trial": s.trial, "force_level_n": s.force_level_n, "percent_rms": s.percent_rms})).collect::<Vec<_>>(),
            "screening": {"accepted": accepted, "rejected": r.screening.len() - accepted, "threshold_percent": threshold,
                           "rejected_drifting": r.screening.iter().filter(|s| s.drifting && !s.accepted).count(),
                           "drifting": r.screening.iter().filter(|s| s.drifting).count()},
            "tasks_run": r.tasks_run, "tasks_loaded": r.tasks_loaded, "seconds": seconds,
        });
        Ok(Outcome {
            results: r,
            slopes,
            threshold_percent: threshold,
            seconds,
            summary,
            warnings,
        })
    };
    go().map_err(|e| match config {
        Some(p) => crate::text::locate(p, &text, e),
        None => e,
    })
}

/// Per electrical rate (constant and random intervals together): a line of percent-RMS
/// error against RMS velocity: (rate, intercept, slope, R²).
fn velocity_slopes(r: &PerreaultResults) -> Vec<(f64, f64, f64, f64)> {
    RATES_HZ
        .iter()
        .map(|&rate| {
            let pts: Vec<&Scored> = r
                .electrical
                .iter()
                .filter(|s| matches!(s.stimulation, Stimulation::Electrical { rate_hz, .. } if rate_hz == rate))
                .collect();
            let x: Vec<f64> = pts.iter().map(|s| s.rms_velocity_mm_per_s).collect();
            let y: Vec<f64> = pts.iter().map(|s| s.percent_rms).collect();
            let (a, b, r2) = linear_fit(&x, &y);
            (rate, a, b, r2)
        })
        .collect()
}

fn write_perreault(
    out: &Path,
    r: &PerreaultResults,
    slopes: &[(f64, f64, f64, f64)],
) -> Result<()> {
    write_string_atomic(
        &out.join("results.json"),
        &serde_json::to_string_pretty(r).expect("results serialise"),
    )?;
    let rates: Vec<f64> = RATES_HZ.to_vec();
    // Fig. 1B: error vs rate at ±1 and ±8 mm (5 Hz), constant and random intervals
    let mut p1 = Panel::new("percent RMS error (%)");
    for (k, p) in [PERTURBATIONS[0], PERTURBATIONS[1]].iter().enumerate() {
        for (random, dash) in [(false, ""), (true, " random")] {
            let y: Vec<f64> = rates
                .iter()
                .map(|&rate| err_of(&r.electrical, rate, random, p))
                .collect();
            let c = myolab_report::PALETTE
                [(2 * k + random as usize + 1) % myolab_report::PALETTE.len()];
            p1 =
                p1.with(Series::new(format!("±{} mm{dash}", p.peak_mm), rates.clone(), y).color(c));
        }
    }
    p1.height = 320.0;
    write_string_atomic(
        &out.join("fig1b.svg"),
        &Figure::new(
            "Hill-model error vs stimulation rate (5 Hz bandwidth)",
            "stimulation rate (Hz)",
        )
        .with(p1)
        .to_svg(),
    )?;
    // Fig. 2A: each bandwidth × amplitude
    let mut p2 = Panel::new("percent RMS error (%)");
    for (k, p) in PERTURBATIONS.iter().enumerate() {
        let y: Vec<f64> = rates
            .iter()
            .map(|&rate| err_of(&r.electrical, rate, false, p))
            .collect();
        p2 = p2.with(
            Series::new(
                format!("{} Hz, ±{} mm", p.bandwidth_hz, p.peak_mm),
                rates.clone(),
                y,
            )
            .color(myolab_report::PALETTE[(k + 1) % 7]),
        );
    }
    p2.height = 320.0;
    write_string_atomic(
        &out.join("fig2a.svg"),
        &Figure::new(
            "Error for each bandwidth × amplitude (constant intervals)",
            "stimulation rate (Hz)",
        )
        .with(p2)
        .to_svg(),
    )?;
    // Fig. 2B: error vs RMS velocity with a line per rate
    let mut p3 = Panel::new("percent RMS error (%)");
    for (k, &(rate, a, b, r2)) in slopes.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = r
            .electrical
            .iter()
            .filter(|s| matches!(s.stimulation, Stimulation::Electrical { rate_hz, .. } if rate_hz == rate))
            .map(|s| (s.rms_velocity_mm_per_s, s.percent_rms))
            .collect();
        pts.sort_by(|x, y| x.0.total_cmp(&y.0));
        let c = myolab_report::PALETTE[(k + 1) % 7];
        let (x0, x1) = (pts[0].0, pts[pts.len() - 1].0);
        p3 = p3
            .with(
                Series::new(
                    format!("{rate} Hz data"),
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                )
                .color(c)
                .width(0.8),
            )
            .with(
                Series::new(
                    format!("{rate} Hz: {b:.2}, R² {r2:.2}"),
                    vec![x0, x1],
                    vec![a + b * x0, a + b * x1],
                )
                .color(c)
                .width(2.0),
            );
    }
    p3.height = 360.0;
    write_string_atomic(
        &out.join("fig2b.svg"),
        &Figure::new(
            "Error vs RMS muscle velocity, a line per stimulation rate",
            "RMS velocity (mm/s)",
        )
        .with(p3)
        .to_svg(),
    )?;
    // Fig. 3B: natural trials, error vs force level
    let mut p4 = Panel::new("percent RMS error (%)");
    for (k, p) in [PERTURBATIONS[0], PERTURBATIONS[1]].iter().enumerate() {
        for (accepted, label) in [(true, "accepted"), (false, "rejected")] {
            let mut pts: Vec<(f64, f64)> = r
                .natural
                .iter()
                .zip(&r.screening)
                .filter(|(s, sc)| s.perturbation == *p && sc.accepted == accepted)
                .map(|(s, _)| (s.force_level_n, s.percent_rms))
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|x, y| x.0.total_cmp(&y.0));
            p4 = p4.with(
                Series::new(
                    format!("±{} mm, {label}", p.peak_mm),
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                )
                .color(myolab_report::PALETTE[(2 * k + !accepted as usize + 1) % 7]),
            );
        }
    }
    p4.height = 320.0;
    write_string_atomic(
        &out.join("fig3b.svg"),
        &Figure::new(
            "Natural activation: Hill-model error vs force level",
            "force before the perturbation (N)",
        )
        .with(p4)
        .to_svg(),
    )?;
    // Fig. 3C: firing-rate distribution, estimated by screening vs the pool's true one
    let acc: Vec<_> = r.screening.iter().filter(|s| s.accepted).collect();
    let mean = |f: &dyn Fn(&perreault::Screening) -> &Vec<f64>, j: usize| {
        if acc.is_empty() {
            f64::NAN
        } else {
            acc.iter().map(|s| f(s)[j]).sum::<f64>() / acc.len() as f64 * 100.0
        }
    };
    let chart = BarChart {
        title: format!(
            "Firing-rate distribution of the {} accepted natural trials (bars: mean share of force; dots: trials; simulated)",
            acc.len()
        ),
        y_label: "share of force (%)".into(),
        groups: vec!["10 Hz".into(), "20 Hz".into(), "30 Hz".into()],
        series: vec![
            Bars {
                name: "estimated by screening".into(),
                values: (0..3).map(|j| mean(&|s| &s.estimated_share, j)).collect(),
                errors: vec![0.0; 3],
                points: (0..3)
                    .map(|j| acc.iter().map(|s| s.estimated_share[j] * 100.0).collect())
                    .collect(),
            },
            Bars {
                name: "pool's true distribution".into(),
                values: (0..3).map(|j| mean(&|s| &s.true_share, j)).collect(),
                errors: vec![0.0; 3],
                points: (0..3)
                    .map(|j| acc.iter().map(|s| s.true_share[j] * 100.0).collect())
                    .collect(),
            },
        ],
        y_max: None,
    };
    write_string_atomic(&out.join("fig3c.svg"), &chart.to_svg())?;
    write_string_atomic(&out.join("report.md"), &perreault_report(r, slopes))?;
    Ok(())
}

fn perreault_report(r: &PerreaultResults, slopes: &[(f64, f64, f64, f64)]) -> String {
    let mut s = String::from("# Hill-model error on a virtual cat soleus (Perreault, Heckman & Sandercock), reproduced\n\n");
    s.push_str("**Data: simulated.** The virtual muscle is a Huxley two-state cross-bridge model with spike-driven calcium (`docs/models.md` §10); see `docs/studies.md` for the design.\n\n## Hill parameters estimated from the virtual muscle's standard experiments\n\n| parameter | value | SE |\n|---|---|---|\n");
    for (n, v, se) in &r.estimated.estimates {
        let _ = writeln!(s, "| {n} | {v:.4} | {se:.4} |");
    }
    for (random, label) in [(false, "constant"), (true, "random (gamma, CV 0.3)")] {
        let _ = writeln!(s, "\n## Percent RMS error, {label} intervals\n\n| perturbation | RMS velocity (mm/s) | 10 Hz | 20 Hz | 30 Hz | 100 Hz |\n|---|---|---|---|---|---|");
        for p in &PERTURBATIONS {
            let v = r
                .electrical
                .iter()
                .find(|x| x.perturbation == *p)
                .map(|x| x.rms_velocity_mm_per_s)
                .unwrap_or(f64::NAN);
            let _ = write!(s, "| {} Hz, ±{} mm | {v:.1} |", p.bandwidth_hz, p.peak_mm);
            for rate in RATES_HZ {
                let _ = write!(s, " {:.1} % |", err_of(&r.electrical, rate, random, p));
            }
            s.push('\n');
        }
    }
    s.push_str("\n![Fig. 1B](fig1b.svg)\n\n![Fig. 2A](fig2a.svg)\n\n## Error vs RMS velocity (Fig. 2B)\n\n| rate | intercept (%) | slope (% per mm/s) | R² |\n|---|---|---|---|\n");
    for (rate, a, b, r2) in slopes {
        let _ = writeln!(s, "| {rate} Hz | {a:.1} | {b:.3} | {r2:.3} |");
    }
    s.push_str("\n![Fig. 2B](fig2b.svg)\n\n## Natural activation and screening (Fig. 3)\n\n| trial | force level (N) | Hill error | screening error | accepted | estimated share 10/20/30 Hz | true share |\n|---|---|---|---|---|---|---|\n");
    for (n, sc) in r.natural.iter().zip(&r.screening) {
        let pct = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:.0}", 100.0 * x))
                .collect::<Vec<_>>()
                .join("/")
        };
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.1} % | {:.1} % | {} | {} | {} |",
            n.trial,
            n.force_level_n,
            n.percent_rms,
            sc.percent_rms,
            if sc.accepted { "yes" } else { "no" },
            pct(&sc.estimated_share),
            pct(&sc.true_share)
        );
    }
    s.push_str("\n![Fig. 3B](fig3b.svg)\n\n![Fig. 3C](fig3c.svg)\n");
    s
}
