//! `myolab demo`: both seed models under the papers' protocols, on embedded defaults.
//!
//! Each demo simulation is an experiment file held as text here and run through exactly
//! the code path of `myolab simulate`, so the demo is also a test of that path.

use crate::{parse_toml, plot};
use anyhow::{Context, Result};
use myolab_io::atomic::write_string_atomic;
use myolab_io::trace_csv::write_trace_csv;
use myolab_pipeline::run;
use myolab_report::{Figure, Panel, Series, PALETTE};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Operating point of the cat-soleus perturbations: 8 mm below 65 mm, the preset's
/// muscle-tendon length at optimal fibre length (taken as the physiological maximum).
const CAT_OPERATING_MM: f64 = 57.0;

fn cat_experiment(rate: f64, peak_mm: f64) -> String {
    let boundary = if peak_mm > 0.0 {
        format!(
            "[boundary]\nkind = \"length_controlled\"\n[boundary.length]\nkind = \"band_limited\"\noperating_mm = {CAT_OPERATING_MM}\npeak_mm = {peak_mm}\nbandwidth_hz = 5.0\nduration_s = 2.0\nseed = 1\nstart_s = 1.0\n"
        )
    } else {
        format!("[boundary]\nkind = \"isometric\"\nlength_mm = {CAT_OPERATING_MM}\n")
    };
    format!(
        r#"name = "cat soleus, {rate} Hz, {what}"
duration_s = 3.5
[model]
kind = "two_element"
preset = "cat_soleus"
[stimulus]
kind = "constant_rate"
rate_hz = {rate}
start_s = 0.2
stop_s = 3.2
[activation]
kind = "first_order"
tau_act_s = {ta}
tau_deact_s = {td}
scaling = {g}
{boundary}[integrator]
kind = "rk4"
step_s = 1e-4
"#,
        what = if peak_mm > 0.0 {
            format!("5 Hz ±{peak_mm} mm perturbation")
        } else {
            "isometric".into()
        },
        ta = myolab_core::model::presets::CAT_TAU_ACT_S,
        td = myolab_core::model::presets::CAT_TAU_DEACT_S,
        g = myolab_core::model::presets::CAT_PULSE_GAIN,
    )
}

fn insect_isometric(rate: f64) -> String {
    format!(
        r#"name = "stick insect E, isometric {rate} Hz"
duration_s = 1.6
[model]
kind = "four_element"
preset = "stick_insect_E"
[stimulus]
kind = "constant_rate"
rate_hz = {rate}
start_s = 0.2
stop_s = 1.2
[activation]
kind = "low_pass"
filter = 0.99
scaling = 4.91
[boundary]
kind = "isometric"
length_mm = {l}
[integrator]
kind = "sdirk2"
step_s = 1e-3
"#,
        l = myolab_core::model::presets::STICK_INSECT_SET_LENGTH_MM
    )
}

fn insect_isotonic() -> String {
    format!(
        r#"name = "stick insect E, isotonic against 40 mN, burst of random-interval spikes"
duration_s = 1.6
[model]
kind = "four_element"
preset = "stick_insect_E"
[stimulus]
kind = "random_interval"
rate_hz = 150.0
cv = 0.5
start_s = 0.2
stop_s = 0.9
seed = 2
[activation]
kind = "low_pass"
filter = 0.98
scaling = 3.4
[boundary]
kind = "isotonic"
set_length_mm = {l}
threshold_force_mn = 40.0
[integrator]
kind = "sdirk2"
step_s = 1e-3
"#,
        l = myolab_core::model::presets::STICK_INSECT_SET_LENGTH_MM
    )
}

#[derive(Serialize)]
struct Row {
    file: String,
    summary: run::Summary,
}

pub fn run(target: &Path, json: bool) -> Result<()> {
    let staged = myolab_io::output::StagedDir::begin(target, "demo")?;
    let out = staged.path();
    for sub in ["cat-soleus", "stick-insect"] {
        std::fs::create_dir_all(out.join(sub))
            .with_context(|| format!("{}: cannot create", out.join(sub).display()))?;
    }
    let mut rows = Vec::new();
    let simulate = |rel: &str, text: String| -> Result<run::RunOutput> {
        let label = Path::new("demo").join(rel);
        let exp: myolab_pipeline::Experiment = parse_toml(&label, &text)?;
        let r = run::run_experiment(&exp, Path::new("."))?;
        write_trace_csv(&out.join(format!("{rel}.csv")), &r.sim.trace)?;
        let fig = plot::trace_figure(&r.summary.name, &r.sim.trace, &r.spikes);
        write_string_atomic(&out.join(format!("{rel}.svg")), &fig.to_svg())?;
        write_string_atomic(&out.join(format!("{rel}.toml")), &text)?;
        Ok(r)
    };

    // Perreault et al.: 10, 20, 30 Hz with and without a 5 Hz ±8 mm perturbation
    let mut cat_panels = Vec::new();
    let mut perturbation: Option<Panel> = None;
    for rate in [10.0, 20.0, 30.0] {
        let iso = simulate(
            &format!("cat-soleus/{rate:.0}hz-isometric"),
            cat_experiment(rate, 0.0),
        )?;
        let pert = simulate(
            &format!("cat-soleus/{rate:.0}hz-pm8mm"),
            cat_experiment(rate, 8.0),
        )?;
        let t = iso.sim.trace.column("time_s").unwrap().to_vec();
        cat_panels.push(
            Panel::new(format!("{rate:.0} Hz: force (N)"))
                .with(
                    Series::new(
                        "isometric",
                        t.clone(),
                        iso.sim.trace.column("force_N").unwrap().to_vec(),
                    )
                    .color(PALETTE[0]),
                )
                .with(
                    Series::new(
                        "±8 mm, 5 Hz",
                        t,
                        pert.sim.trace.column("force_N").unwrap().to_vec(),
                    )
                    .color(PALETTE[1]),
                )
                .events("stimulus", iso.spikes.clone()),
        );
        if perturbation.is_none() {
            // the same seeded perturbation drives every rate: drawn once
            let t = pert.sim.trace.column("time_s").unwrap().to_vec();
            perturbation = Some(
                Panel::new("muscle length (mm)").with(
                    Series::new(
                        "random band-limited perturbation (5 Hz, ±8 mm about 57 mm)",
                        t,
                        pert.sim.trace.column("length_mm").unwrap().to_vec(),
                    )
                    .color(PALETTE[1]),
                ),
            );
        }
        rows.push(Row {
            file: format!("cat-soleus/{rate:.0}hz-isometric.csv"),
            summary: iso.summary,
        });
        rows.push(Row {
            file: format!("cat-soleus/{rate:.0}hz-pm8mm.csv"),
            summary: pert.summary,
        });
    }
    let mut fig = Figure::new("Cat soleus, two-element model (simulated): constant-rate stimulation, isometric vs a random band-limited 5 Hz ±8 mm perturbation", "time (s)");
    cat_panels.extend(perturbation);
    fig.panels = cat_panels;
    write_string_atomic(&out.join("cat-soleus/overview.svg"), &fig.to_svg())?;

    // Blümel et al.: isometric 40-100 Hz trains and an isotonic contraction against 40 mN
    let mut panel = Panel::new("force (mN)");
    for (i, rate) in [40.0, 60.0, 80.0, 100.0].into_iter().enumerate() {
        let r = simulate(
            &format!("stick-insect/isometric-{rate:.0}hz"),
            insect_isometric(rate),
        )?;
        if i == 0 {
            // the 40 Hz train's stimuli; the other trains span the same 0.2-1.2 s
            panel = panel.events(
                "stimuli of the 40 Hz train (all trains 0.2-1.2 s)",
                r.spikes.clone(),
            );
        }
        let t = r.sim.trace.column("time_s").unwrap().to_vec();
        panel = panel.with(
            Series::new(
                format!("{rate:.0} Hz"),
                t,
                r.sim.trace.column("force_mN").unwrap().to_vec(),
            )
            .color(PALETTE[i]),
        );
        rows.push(Row {
            file: format!("stick-insect/isometric-{rate:.0}hz.csv"),
            summary: r.summary,
        });
    }
    let fig = Figure::new(
        "Stick insect (muscle E), four-element model (simulated): isometric 1 s trains at 40-100 Hz",
        "time (s)",
    )
    .with(panel);
    write_string_atomic(
        &out.join("stick-insect/overview-isometric.svg"),
        &fig.to_svg(),
    )?;
    let r = simulate("stick-insect/isotonic-40mN", insect_isotonic())?;
    rows.push(Row {
        file: "stick-insect/isotonic-40mN.csv".into(),
        summary: r.summary,
    });

    let mut md = String::from("# myolab demo\n\nWritten by `myolab demo`. Each `.toml` beside a trace is the experiment that made it (`myolab simulate` runs it again).\n\n| trace | model | peak force | at (s) | integrator steps |\n|---|---|---|---|---|\n");
    for r in &rows {
        let s = &r.summary;
        let _ = writeln!(
            md,
            "| [{}]({}) | {} | {:.3} {} | {:.3} | {} |",
            s.name,
            r.file,
            s.model,
            s.peak_force,
            s.force_column.trim_start_matches("force_"),
            s.peak_force_time_s,
            s.stats.steps
        );
    }
    md.push_str("\nFigures: `cat-soleus/overview.svg`, `stick-insect/overview-isometric.svg`, and one `.svg` per trace.\n");
    write_string_atomic(&out.join("index.md"), &md)?;
    staged.commit()?;
    let out = target;
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!(
            "wrote {} simulations to {} (see index.md)",
            rows.len(),
            out.display()
        );
    }
    Ok(())
}
