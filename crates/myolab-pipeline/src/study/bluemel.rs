//! The study of Blümel et al. (2012), muscle-specific against mean parameters, on the
//! virtual population or on the user's recordings: its configuration, the run, and the
//! folder it writes (results.json, report.md, Table 2, Figs. 6-8). `myolab study bluemel` and
//! Python's `myolab.study.bluemel` call [`run`].

use crate::error::{ConfigError, Error, Result};
use crate::experiment::{resolve, ModelCfg, ModelKind};
use myolab_core::model::{FourElementParams, MassReading};
use myolab_io::atomic::write_string_atomic;
use myolab_io::recording::Role;
use myolab_report::bars::{BarChart, Bars};
use myolab_report::{Figure, Panel, Series};
use myolab_study::bluemel::{
    self, model_trace, statistics, table2, Condition, Design, Patterns, Source, StudyResults,
    StudyStats, CONDITIONS, CONFIGURATIONS, RATE_HZ,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Base seed of the population, the patterns and the noise (default 1).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Spike-time files of physiological patterns 1-3 (default: synthetic bursts).
    #[serde(default)]
    pub pattern_files: Option<Vec<PathBuf>>,
    /// The user's muscles; when given, the study runs on them instead of the population.
    #[serde(default, rename = "muscle")]
    pub muscles: Vec<MuscleCfg>,
    /// The virtual truth's D-line mass reading, `"physical"` (default) or
    /// `"normalized_force"` (docs/models.md §5.2); the fitted model is massless either way.
    #[serde(default)]
    pub virtual_mass_reading: Option<String>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleCfg {
    pub name: char,
    /// Preset (default `stick_insect_<name>`) and parameter overrides.
    #[serde(default)]
    pub preset: Option<String>,
    #[serde(default)]
    pub parameters: Option<toml::Table>,
    /// Condition key (`iso-40hz` … `tonic-p3`) → recording file (any format the readers
    /// take: force in an isometric, length in an isotonic recording; stimulus channel used
    /// when present, else the design's stimulation).
    pub recordings: BTreeMap<String, PathBuf>,
}

fn design(cfg: &StudyConfig, dir: &Path) -> Result<Design> {
    let seed = cfg.seed.unwrap_or(1);
    let patterns = match &cfg.pattern_files {
        None => Patterns::synthetic(seed),
        Some(files) => {
            if files.len() != 3 {
                return Err(ConfigError::new(
                    "",
                    "pattern_files",
                    format!("give three files (patterns 1, 2, 3), found {}", files.len()),
                )
                .into());
            }
            let read = |p: &PathBuf| crate::experiment::read_stimulus_file(&resolve(dir, p), None);
            Patterns([read(&files[0])?, read(&files[1])?, read(&files[2])?])
        }
    };
    let reading = match cfg.virtual_mass_reading.as_deref() {
        None => MassReading::Physical,
        Some(_) if !cfg.muscles.is_empty() => return Err(ConfigError::new(
            "",
            "virtual_mass_reading",
            "applies to the virtual population only (the study's own recordings carry their physics, and the fitted model is massless)",
        )
        .into()),
        Some(name) => MassReading::from_name(name).ok_or_else(|| {
            ConfigError::new(
                "",
                "virtual_mass_reading",
                format!("unknown reading `{name}` (known: physical, normalized_force)"),
            )
        })?,
    };
    if cfg.muscles.is_empty() {
        let muscles = bluemel::virtual_population_with(seed, &patterns, reading);
        return Ok(Design {
            base_seed: seed,
            patterns,
            source: Source::Virtual { muscles },
        });
    }
    let mut muscles = Vec::new();
    let mut traces = Vec::new();
    let mut spikes = Vec::new();
    for (i, m) in cfg.muscles.iter().enumerate() {
        let table = format!("muscle.{i}");
        let preset = m
            .preset
            .clone()
            .unwrap_or(format!("stick_insect_{}", m.name));
        let built = ModelCfg {
            kind: ModelKind::FourElement,
            preset: Some(preset),
            parameters: m.parameters.clone(),
            mass_reading: None,
            curves: None,
        }
        .build()
        .map_err(|e| {
            ConfigError::new(
                &table,
                &e.key,
                format!("[[muscle]] {}: {}", m.name, e.message),
            )
        })?;
        let params: FourElementParams = match built {
            crate::experiment::BuiltModel::Four(f) => *f.params(),
            _ => unreachable!("four-element kind"),
        };
        let known: Vec<String> = CONDITIONS.iter().map(|c| c.key()).collect();
        for k in m.recordings.keys() {
            if !known.contains(k) {
                return Err(ConfigError {
                    table: "muscle.recordings".into(),
                    key: k.clone(),
                    message: format!(
                        "[[muscle]] {}: unknown condition `{k}`; known: {}",
                        m.name,
                        known.join(", ")
                    ),
                }
                .into());
            }
        }
        let mut tr = Vec::new();
        let mut sp = Vec::new();
        for c in CONDITIONS {
            let file = m.recordings.get(&c.key()).ok_or_else(|| {
                ConfigError::new(
                    &table,
                    "recordings",
                    format!(
                        "[[muscle]] {}: no recording for condition `{}` (all ten are needed)",
                        m.name,
                        c.key()
                    ),
                )
            })?;
            let (t, s) = read_condition(&resolve(dir, file), c, &patterns)?;
            tr.push(t);
            sp.push(s);
        }
        muscles.push((m.name, params));
        traces.push(tr);
        spikes.push(sp);
    }
    Ok(Design {
        base_seed: seed,
        patterns,
        source: Source::Recorded {
            muscles,
            traces,
            spikes,
        },
    })
}

/// A user's recording of one condition, resampled to 1 kHz from 0 (linear interpolation).
fn read_condition(path: &Path, c: Condition, patterns: &Patterns) -> Result<(Vec<f64>, Vec<f64>)> {
    let rec = myolab_io::open::read_recording(path, &Default::default())?;
    let (role, unit) = if c.is_isotonic() {
        (Role::Length, "mm")
    } else {
        (Role::Force, "mN")
    };
    let (info, x) = rec.channel(role).ok_or_else(|| {
        Error::input(
            path,
            format!("condition {} needs a {} channel", c.key(), role.as_str()),
        )
    })?;
    if info.unit != unit {
        return Err(Error::input(
            path,
            format!(
                "channel `{}` is in {}, the stick-insect model works in {unit}",
                info.name, info.unit
            ),
        ));
    }
    let t = &rec.time_s;
    let end = t[t.len() - 1];
    let n = (end * RATE_HZ).floor() as usize + 1;
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    for i in 0..n {
        let ti = i as f64 / RATE_HZ;
        while k + 2 < t.len() && t[k + 1] <= ti {
            k += 1;
        }
        let u = ((ti - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
        out.push(x[k] + u * (x[k + 1] - x[k]));
    }
    let spikes = if rec.stimulus_times_s.is_empty() {
        c.spikes(patterns)
    } else {
        rec.stimulus_times_s.clone()
    };
    Ok((out, spikes))
}

/// What a run of the study produced (its folder is written).
#[derive(Debug)]
pub struct Outcome {
    pub design: Design,
    pub results: StudyResults,
    pub stats: StudyStats,
    pub seconds: f64,
    /// The summary `study bluemel --json` prints.
    pub summary: serde_json::Value,
    /// The folder's and the runner's warnings (a recomputed store entry, …).
    pub warnings: Vec<String>,
}

/// Run the study (configuration file `config`, or the paper's design on the virtual
/// population) into the folder `out`, resuming what its store holds, its tasks run as
/// `execution` says.
pub fn run(config: Option<&Path>, out: &Path, execution: &super::Execution) -> Result<Outcome> {
    let (cfg, text, dir) = match config {
        Some(p) => {
            let (cfg, text): (StudyConfig, String) = crate::text::load_toml(p)?;
            (cfg, text, crate::plan::plan_dir(p))
        }
        None => (StudyConfig::default(), String::new(), PathBuf::from(".")),
    };
    let go = || -> Result<Outcome> {
        let started = std::time::Instant::now();
        let design = design(&cfg, &dir)?;
        // the configuration as resolved: defaults filled in, paths from the config's folder
        let resolved = serde_json::json!({
            "seed": design.base_seed,
            "pattern_files": cfg.pattern_files.as_ref().map(|f| f.iter().map(|p| resolve(&dir, p)).collect::<Vec<_>>()),
            "muscles": cfg.muscles,
        });
        let folder = myolab_study::StudyFolder::claim(out, "bluemel", &resolved)?;
        let mut warnings = folder.warnings.clone();
        let runner = execution.runner(folder.store(), design.base_seed);
        let results = bluemel::run(&design, &runner)?;
        warnings.extend(results.warnings.iter().cloned());
        let stats = statistics(&results)?;
        write_outputs(out, &design, &results, &stats)?;
        let seconds = started.elapsed().as_secs_f64();
        folder.write_run_stats(results.tasks_run, results.tasks_loaded, seconds)?;
        let summary = summary(&design, &results, &stats, seconds);
        Ok(Outcome {
            design,
            results,
            stats,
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

fn summary(
    design: &Design,
    results: &StudyResults,
    stats: &StudyStats,
    seconds: f64,
) -> serde_json::Value {
    let configs: Vec<_> = stats
        .configurations
        .iter()
        .map(|c| {
            serde_json::json!({
                "config": c.config, "description": c.description,
                "mean_nrmsd_both": c.both.mean, "mean_nrmsd_isometric": c.isometric.mean,
                "mean_nrmsd_isotonic": c.isotonic.mean,
            })
        })
        .collect();
    let pairs: BTreeMap<_, _> = stats
        .config_pairs
        .iter()
        .map(|(k, t)| (k.clone(), t.p))
        .collect();
    serde_json::json!({
        "source": match design.source { Source::Virtual { .. } => "virtual population", Source::Recorded { .. } => "recordings" },
        "configurations": configs,
        "p_values": {
            "rm_anova_configs_both": stats.configs_both.p, "rm_anova_configs_both_gg": stats.configs_both.p_gg,
            "rm_anova_configs_isometric_gg": stats.configs_isometric.p_gg,
            "rm_anova_configs_isotonic_gg": stats.configs_isotonic.p_gg,
            "paired_t_configs": pairs,
            "welch_isometric_vs_isotonic": stats.isometric_vs_isotonic.p,
            "filter_vs_frequency_gg": stats.filter_vs_frequency.p_gg,
            "scaling_vs_frequency_gg": stats.scaling_vs_frequency.p_gg,
            "filter_fixed_vs_physiological": stats.filter_fixed_vs_physiological.p,
            "filter_isometric_vs_isotonic": stats.filter_isometric_vs_isotonic.p,
        },
        "simulations": results.nrmsd.iter().map(|c| c.iter().map(|m| m.len()).sum::<usize>()).sum::<usize>(),
        "tasks_run": results.tasks_run, "tasks_loaded": results.tasks_loaded,
        "seconds": seconds,
    })
}

#[allow(clippy::needless_range_loop)] // condition index serves three tables
fn write_outputs(out: &Path, design: &Design, r: &StudyResults, st: &StudyStats) -> Result<()> {
    write_string_atomic(
        &out.join("results.json"),
        &serde_json::to_string_pretty(&serde_json::json!({ "results": r, "statistics": st }))
            .expect("results serialise"),
    )?;
    // Fig. 6
    let groups = vec!["Both".to_string(), "Isometric".into(), "Isotonic".into()];
    // every simulation's NRMSD behind its bar: per configuration, all / isometric / isotonic
    let values = |c: usize, keep: &dyn Fn(Condition) -> bool| -> Vec<f64> {
        r.nrmsd[c]
            .iter()
            .flat_map(|m| {
                m.iter()
                    .zip(CONDITIONS)
                    .filter(|(_, k)| keep(*k))
                    .map(|(v, _)| *v)
            })
            .collect()
    };
    let n = values(0, &|_| true).len();
    let source = match design.source {
        Source::Virtual { .. } => "virtual population: simulated recordings",
        Source::Recorded { .. } => "recordings",
    };
    let chart = BarChart {
        title: format!(
            "NRMSD per configuration: bars mean ± SD, dots the {n} simulations ({source})"
        ),
        y_label: "NRMSD (%)".into(),
        groups,
        series: st
            .configurations
            .iter()
            .enumerate()
            .map(|(c, cs)| Bars {
                name: format!("({}) {}", cs.config, short(&cs.description)),
                values: vec![cs.both.mean, cs.isometric.mean, cs.isotonic.mean],
                errors: vec![cs.both.sd, cs.isometric.sd, cs.isotonic.sd],
                points: vec![
                    values(c, &|_| true),
                    values(c, &|k| !k.is_isotonic()),
                    values(c, &|k| k.is_isotonic()),
                ],
            })
            .collect(),
        // the bars set the scale; the few simulations far above it are marked at the top
        y_max: Some(
            1.2 * st
                .configurations
                .iter()
                .flat_map(|c| [&c.both, &c.isometric, &c.isotonic])
                .map(|g| g.mean + g.sd)
                .fold(0.0, f64::max),
        ),
    };
    write_string_atomic(&out.join("fig6.svg"), &chart.to_svg())?;
    // Fig. 7: the muscle nearest the mean of configuration (a)
    let mean_a = st.configurations[0].both.mean;
    let m7 = (0..r.muscles.len())
        .min_by(|&a, &b| {
            let e = |m: usize| {
                (r.nrmsd[0][m].iter().sum::<f64>() / CONDITIONS.len() as f64 - mean_a).abs()
            };
            e(a).total_cmp(&e(b))
        })
        .expect("muscles");
    let data = match design.source {
        Source::Virtual { .. } => "virtual recording",
        Source::Recorded { .. } => "recording",
    };
    let mut fig7 = Figure::new(
        format!(
            "Muscle {} (nearest the mean error of configuration a): {data} and model, every condition",
            r.muscles[m7]
        ),
        "time (s)",
    );
    for j in 0..CONDITIONS.len() {
        let (t, rec, sim) = traces(design, r, 0, m7, j)?;
        fig7 = fig7.with(panel(CONDITIONS[j], &t, rec, sim, r.nrmsd[0][m7][j], data));
    }
    let fig7 = fig7.one_legend();
    write_string_atomic(&out.join("fig7.svg"), &fig7.to_svg())?;
    // Fig. 8: best, nearest-mean and worst isometric pattern-1 simulation per configuration
    let j = CONDITIONS
        .iter()
        .position(|&c| c == Condition::IsometricPattern(1))
        .expect("p1");
    for (c, (name, desc)) in CONFIGURATIONS.iter().enumerate() {
        let errs: Vec<f64> = (0..r.muscles.len()).map(|m| r.nrmsd[c][m][j]).collect();
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        let by = |f: &dyn Fn(f64) -> f64| {
            (0..errs.len())
                .min_by(|&a, &b| f(errs[a]).total_cmp(&f(errs[b])))
                .expect("muscles")
        };
        let picks = [
            ("best", by(&|e| e)),
            ("nearest the mean", by(&|e| (e - mean).abs())),
            ("worst", by(&|e| -e)),
        ];
        let mut fig = Figure::new(
            format!("({name}) {desc}: isometric, pattern 1 ({data} and model)"),
            "time (s)",
        );
        for (label, m) in picks {
            let (t, rec, sim) = traces(design, r, c, m, j)?;
            let mut p = panel(CONDITIONS[j], &t, rec, sim, errs[m], data);
            p.y_label = format!(
                "{label}: muscle {} (mN), NRMSD {:.1} %",
                r.muscles[m], errs[m]
            );
            fig = fig.with(p);
        }
        write_string_atomic(
            &out.join(format!("fig8-{name}.svg")),
            &fig.one_legend().to_svg(),
        )?;
    }
    write_string_atomic(&out.join("report.md"), &report(design, r, st, m7))?;
    Ok(())
}

fn short(d: &str) -> String {
    d.replace("muscle-specific", "specific")
        .replace("across-muscle ", "")
        .replace(" parameters", "")
}

fn traces(
    design: &Design,
    r: &StudyResults,
    c: usize,
    m: usize,
    j: usize,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let what = || format!("muscle {} condition {}", m + 1, CONDITIONS[j].key());
    let rec = design
        .recording(m, j)
        .map_err(|e| Error::trial(&what(), e))?;
    let (p, a) = bluemel::configuration(
        c,
        &r.params[m],
        &r.activation[m],
        &r.mean_params,
        &r.mean_activation,
    );
    let cond = CONDITIONS[j];
    let (f, s) = if cond.is_isotonic() {
        (a.filter_isotonic, a.scaling_isotonic)
    } else {
        (a.filter_isometric, a.scaling_isometric)
    };
    let sim = model_trace(&p, cond, &design.spikes(m, j), f, s, rec.len())
        .map_err(|e| Error::trial(&what(), e))?;
    let t = (0..rec.len()).map(|i| i as f64 / RATE_HZ).collect();
    Ok((t, rec, sim))
}

/// One condition's recording and model trace; `data` names the recording ("virtual
/// recording" for the simulated population, so no reader takes it for measured data).
fn panel(c: Condition, t: &[f64], rec: Vec<f64>, sim: Vec<f64>, e: f64, data: &str) -> Panel {
    let unit = if c.is_isotonic() {
        "length, mm"
    } else {
        "force, mN"
    };
    Panel::new(format!("{} ({unit}), NRMSD {e:.1} %", c.key()))
        .with(Series::new(data, t.to_vec(), rec).color("#000000"))
        .with(Series::new("model", t.to_vec(), sim).color("#D55E00"))
}

fn report(design: &Design, r: &StudyResults, st: &StudyStats, m7: usize) -> String {
    let mut s =
        String::from("# Muscle-specific vs mean parameters (Blümel et al. 2012), reproduced\n\n");
    match &design.source {
        Source::Virtual { .. } => {
            let rs = design.patterns.rate_stats();
            let _ = writeln!(
                s,
                "**Data: the virtual population** (simulated, not measured; `docs/studies.md`): nine muscles A-I with Table 1's k1, k2, curv_ω, other parameters drawn around the defaults, recordings from a richer truth (mass-damper mechanics, slow fibres, facilitation, faster isotonic activation decay, 1 % noise). Base seed {}. Physiological patterns (instantaneous rate within bursts, mean ± SD): 1: {:.0} ± {:.0} Hz, 2: {:.0} ± {:.0} Hz, 3: {:.0} ± {:.0} Hz (the paper: 76 ± 53, 187 ± 69, 128 ± 76).\n",
                design.base_seed, rs[0].0, rs[0].1, rs[1].0, rs[1].1, rs[2].0, rs[2].1
            );
        }
        Source::Recorded { .. } => {
            s.push_str("**Data: the recordings listed in the study's configuration.**\n\n")
        }
    }
    s.push_str("## Activation fits (section 3.3-3.4)\n\n| muscle | filter iso | scaling iso | filter isotonic | scaling isotonic |\n|---|---|---|---|---|\n");
    for (m, a) in r.muscles.iter().zip(&r.activation) {
        let _ = writeln!(
            s,
            "| {m} | {:.4} | {:.3} | {:.4} | {:.3} |",
            a.filter_isometric, a.scaling_isometric, a.filter_isotonic, a.scaling_isotonic
        );
    }
    let a = r.mean_activation;
    let _ = writeln!(
        s,
        "| mean | {:.4} | {:.3} | {:.4} | {:.3} |\n\nFilter vs stimulation frequency (rm-ANOVA, 40-100 Hz): F = {:.2}, p = {:.2e} (GG {:.2e}); scaling: F = {:.2}, p = {:.2e} (GG {:.2e}). Filter, fixed-frequency vs physiological isometric (paired t): p = {:.2e}. Filter, physiological isometric vs isotonic (paired t): mean difference {:.4}, p = {:.2e}.\n",
        a.filter_isometric, a.scaling_isometric, a.filter_isotonic, a.scaling_isotonic,
        st.filter_vs_frequency.f, st.filter_vs_frequency.p, st.filter_vs_frequency.p_gg,
        st.scaling_vs_frequency.f, st.scaling_vs_frequency.p, st.scaling_vs_frequency.p_gg,
        st.filter_fixed_vs_physiological.p,
        st.filter_isometric_vs_isotonic.mean_difference, st.filter_isometric_vs_isotonic.p,
    );
    s.push_str("## Table 2: NRMSD (%) of the muscle-specific configuration (a), mean ± SD\n\n| muscle | all conditions | isometric | isotonic |\n|---|---|---|---|\n");
    for (m, all, iso, ton) in table2(r, 0) {
        let _ = writeln!(
            s,
            "| {m} | {:.1} ± {:.1} | {:.1} ± {:.1} | {:.1} ± {:.1} |",
            all.mean, all.sd, iso.mean, iso.sd, ton.mean, ton.sd
        );
    }
    let c0 = &st.configurations[0];
    let _ = writeln!(
        s,
        "| all | {:.1} ± {:.1} | {:.1} ± {:.1} | {:.1} ± {:.1} |\n\nIsometric vs isotonic (Welch): p = {:.3} (the paper: 0.13).\n",
        c0.both.mean, c0.both.sd, c0.isometric.mean, c0.isometric.sd, c0.isotonic.mean, c0.isotonic.sd, st.isometric_vs_isotonic.p
    );
    s.push_str("## Fig. 6: configurations\n\n![Fig. 6](fig6.svg)\n\n| configuration | both | isometric | isotonic | the paper (both) |\n|---|---|---|---|---|\n");
    let paper = ["8.7", "18.1", "18.1 (as b)", "13.7"];
    for (c, p) in st.configurations.iter().zip(paper) {
        let _ = writeln!(
            s,
            "| ({}) {} | {:.1} ± {:.1} | {:.1} ± {:.1} | {:.1} ± {:.1} | {p} |",
            c.config,
            c.description,
            c.both.mean,
            c.both.sd,
            c.isometric.mean,
            c.isometric.sd,
            c.isotonic.mean,
            c.isotonic.sd
        );
    }
    let _ = writeln!(
        s,
        "\nRepeated-measures ANOVA across the four configurations (subjects: the {} simulations of each configuration): both F = {:.1}, p = {:.2e}, Greenhouse-Geisser ε = {:.3}, p = {:.2e}, Mauchly W = {:.3} (p = {:.2e}); isometric p(GG) = {:.2e}; isotonic p(GG) = {:.2e}.\n\nPaired t-tests (all simulations):\n",
        st.configs_both.subjects, st.configs_both.f, st.configs_both.p, st.configs_both.epsilon_gg, st.configs_both.p_gg,
        st.configs_both.mauchly_w, st.configs_both.mauchly_p, st.configs_isometric.p_gg, st.configs_isotonic.p_gg
    );
    for (k, t) in &st.config_pairs {
        let _ = writeln!(
            s,
            "- {k}: mean difference {:.2} %, t = {:.2}, p = {:.2e}",
            t.mean_difference, t.t, t.p
        );
    }
    let _ = writeln!(
        s,
        "\n## Fig. 7: muscle {} (nearest the mean error), every condition\n\n![Fig. 7](fig7.svg)\n\n## Fig. 8: best, nearest-mean and worst isometric pattern-1 simulation per configuration\n\n![a](fig8-a.svg) ![b](fig8-b.svg) ![c](fig8-c.svg) ![d](fig8-d.svg)\n",
        r.muscles[m7]
    );
    s
}
