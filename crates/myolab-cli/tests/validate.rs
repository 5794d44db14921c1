//! End-to-end runs of `myolab fit`, `myolab validate` and `myolab screen`.

use myolab_core::activation::{ActivationDynamics, FirstOrder};
use myolab_core::boundary::Boundary;
use myolab_core::integrate::Rk4;
use myolab_core::model::{presets, TwoElement};
use myolab_core::signal::{Excitation, LengthProgram};
use myolab_core::simulate::{simulate, Protocol};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod common;
use common::{myolab, repo, run_json};

fn trial<'a>(v: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    v["trials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("no trial {name}"))
}

#[test]
fn herzog_leonard_plan_fits_predicts_and_reloads() {
    let plan = repo().join("examples/herzog-leonard-2002.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let v = run_json([
        "validate".as_ref(),
        plan.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--json".as_ref(),
    ]);
    let fit = &v["fit"];
    assert_eq!(fit["converged"], true);
    assert_eq!(fit["estimates"].as_array().unwrap().len(), 5);
    for e in fit["estimates"].as_array().unwrap() {
        let se = e["std_error"].as_f64().unwrap();
        assert!(se.is_finite() && se > 0.0, "{e}");
    }
    for name in ["F43", "F44", "F45", "F47", "F49", "F50"] {
        let t = trial(&v, name);
        let e = t["percent_rms"].as_f64().unwrap();
        assert!(e.is_finite() && e >= 0.0, "{name}: {e}");
        assert!(t["nrmsd"].as_f64().unwrap().is_finite());
        assert!(out.join(format!("{name}.svg")).exists());
        assert!(out.join(format!("{name}.csv")).exists());
    }
    // the isometric trial the activation came from is recreated; the longer the active
    // stretch, the worse the prediction (force enhancement, which a Hill model lacks)
    let e = |n| trial(&v, n)["percent_rms"].as_f64().unwrap();
    assert!(e("F43") < 3.0, "F43 {}", e("F43"));
    assert!(
        e("F45") < e("F47") && e("F47") < e("F50"),
        "{} {} {}",
        e("F45"),
        e("F47"),
        e("F50")
    );
    // the model under-predicts the force after the stretch
    let csv = std::fs::read_to_string(out.join("F50.csv")).unwrap();
    let late: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|c| c.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|r| r[0] > 8.0 && r[0] < 9.5)
        .map(|r| r[4])
        .collect();
    let mean_err = late.iter().sum::<f64>() / late.len() as f64;
    assert!(mean_err < -2.0, "error after the stretch {mean_err} N");
    for f in [
        "summary.csv",
        "summary.md",
        "validation.json",
        "fitted.toml",
        "activation-F43.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // the fitted file reloads and gives the same predictions
    let out2 = dir.path().join("v2");
    let fitted = out.join("fitted.toml");
    let v2 = run_json([
        "validate".as_ref(),
        plan.as_os_str(),
        "--out".as_ref(),
        out2.as_os_str(),
        "--model".as_ref(),
        fitted.as_os_str(),
        "--json".as_ref(),
    ]);
    assert!(v2["fit"].is_null());
    for name in ["F43", "F50"] {
        let (a, b) = (
            trial(&v, name)["percent_rms"].as_f64().unwrap(),
            trial(&v2, name)["percent_rms"].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-6 * a.max(1.0), "{name}: {a} vs {b}");
    }
    // `myolab fit` alone writes the same model
    let f2 = dir.path().join("fit.toml");
    let r = run_json([
        "fit".as_ref(),
        plan.as_os_str(),
        "--out".as_ref(),
        f2.as_os_str(),
        "--plot".as_ref(),
        dir.path().join("plots").as_os_str(),
        "--json".as_ref(),
    ]);
    assert_eq!(r["estimates"], fit["estimates"]);
    assert!(dir.path().join("plots/fit-F49.svg").exists());
    // figures for a reviewer: the condition in the title, the fit windows shaded, no
    // activation axis for the passive trial
    let svg = |p: std::path::PathBuf| std::fs::read_to_string(p).unwrap();
    let f43 = svg(dir.path().join("plots/fit-F43.svg"));
    assert!(
        f43.contains("F43 (isometric at 0 mm): the fitted model"),
        "title"
    );
    assert!(f43.contains(">fit window</text>") && f43.contains("<title>fit window</title>"));
    assert!(f43.contains(">activation (0-1)<"));
    let f49 = svg(dir.path().join("plots/fit-F49.svg"));
    assert!(f49.contains("F49 (passive stretch 0 → 9 mm)") && !f49.contains(">activation (0-1)<"));
    let v49 = svg(out.join("F49.svg"));
    assert!(
        v49.contains("F49 (passive stretch 0 → 9 mm): percent RMS")
            && !v49.contains(">activation (0-1)<")
    );
    assert!(svg(out.join("F45.svg")).contains(">activation (0-1)<"));
}

/// Simulated recordings of the Herzog-Leonard design at another stretch speed (9 mm/s), in
/// one CSV with other column names, from a known two-element model with a parallel element.
/// The Herzog plan, with only the file and column selectors changed, must run on it and,
/// because the truth here *is* a Hill model, recover it and predict the stretches well.
fn write_same_design(path: &Path) -> (f64, f64) {
    let mut p = presets::cat_soleus();
    p.f_max_n = 23.0;
    p.fl_omega = 1.6;
    p.pe_scale = 0.04;
    p.pe_shape = 8.0;
    let offset = 66.0;
    let m = TwoElement::new(p).unwrap();
    let u = Excitation::steps(&[(0.0, 0.0), (1.0, 1.0), (10.0, 0.0)]).unwrap();
    let on = FirstOrder::new(0.08, 0.1, 1.0).unwrap().respond(&u, 0.0);
    let off = FirstOrder::new(0.08, 0.1, 1.0)
        .unwrap()
        .respond(&Excitation::constant(0.0).unwrap(), 0.0);
    // (name, activation on?, start mm, end mm)
    let trials = [
        ("101", true, 0.0, 0.0),
        ("102", true, 9.0, 9.0),
        ("103", true, 6.0, 9.0),
        ("104", true, 3.0, 9.0),
        ("105", false, 0.0, 9.0),
        ("106", true, 0.0, 9.0),
    ];
    let speed = 9.0;
    let mut cols: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let mut t_out = Vec::new();
    for (k, &(_, active, a, b)) in trials.iter().enumerate() {
        let prog = if a == b {
            LengthProgram::constant(offset + a).unwrap()
        } else {
            // every stretch ends at 5.2 s, as in the recordings
            LengthProgram::ramp(offset + a, offset + b, speed, 5.2 - (b - a) / speed).unwrap()
        };
        let bnd = Boundary::LengthControlled(prog);
        let sim = simulate(
            &m,
            &mut Rk4::new(1e-4).unwrap(),
            &Protocol {
                activation: if active { &on } else { &off },
                excitation: None,
                boundary: &bnd,
                duration_s: 14.99,
                output_rate_hz: 100.0,
            },
        )
        .unwrap();
        t_out = sim.trace.column("time_s").unwrap().to_vec();
        // 0.1 N of force noise and 0.02 mm of length noise, seeded per trial
        let mut s = 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k as u64 + 1);
        let mut noise = move |sd: f64| {
            let mut u = || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            sd * (-2.0 * u().max(1e-300).ln()).sqrt() * (std::f64::consts::TAU * u()).cos()
        };
        let f: Vec<f64> = sim
            .trace
            .column("force_N")
            .unwrap()
            .iter()
            .map(|f| f + noise(0.1))
            .collect();
        let l: Vec<f64> = sim
            .trace
            .column("length_mm")
            .unwrap()
            .iter()
            .map(|l| l - offset + noise(0.02))
            .collect();
        cols.push((f, l));
    }
    let mut s = String::from("Time (s)");
    for (n, ..) in &trials {
        write!(s, ",F{n} (N),L{n} (mm)").unwrap();
    }
    s.push('\n');
    for i in 0..t_out.len() {
        write!(s, "{:.2}", t_out[i]).unwrap();
        for (f, l) in &cols {
            write!(s, ",{},{}", f[i], l[i]).unwrap();
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
    (p.f_max_n, offset)
}

#[test]
fn the_same_plan_runs_on_other_recordings_of_the_design() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("stretch-9mm-per-s.csv");
    let (f_max, offset) = write_same_design(&data);
    let text = std::fs::read_to_string(repo().join("examples/herzog-leonard-2002.toml")).unwrap();
    let mut changed = text.replace(
        "../data/herzog-leonard-2002/figure6-7a.csv",
        data.to_str().unwrap(),
    );
    for (old, new) in [
        ("43", "101"),
        ("44", "102"),
        ("45", "103"),
        ("47", "104"),
        ("49", "105"),
        ("50", "106"),
    ] {
        changed = changed.replace(&format!("trial = \"{old}\""), &format!("trial = \"{new}\""));
    }
    assert_ne!(changed, text);
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, changed).unwrap();
    let out = dir.path().join("v");
    let v = run_json([
        "validate".as_ref(),
        plan.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--json".as_ref(),
    ]);
    let est = |n: &str| {
        v["fit"]["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["name"] == n)
            .unwrap()["value"]
            .as_f64()
            .unwrap()
    };
    assert!(
        (est("f_max_n") - f_max).abs() < 0.02 * f_max,
        "f_max {}",
        est("f_max_n")
    );
    assert!(
        (est("length_offset_mm") - offset).abs() < 1.0,
        "offset {}",
        est("length_offset_mm")
    );
    // a Hill-model truth is predicted well by its own fit, stretches included
    for name in ["F43", "F44", "F45", "F47", "F50"] {
        let e = trial(&v, name)["percent_rms"].as_f64().unwrap();
        assert!(e < 4.0, "{name}: {e} %");
    }
}

#[test]
fn bad_plans_name_the_file_line_and_value() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("examples/herzog-leonard-2002.toml")).unwrap();
    let data = repo().join("data/herzog-leonard-2002/figure6-7a.csv");
    let text = text.replace(
        "../data/herzog-leonard-2002/figure6-7a.csv",
        data.to_str().unwrap(),
    );
    let cases = [
        (
            "{ name = \"pe_shape\", positive = true }",
            "{ name = \"pe_shap\", positive = true }",
            "pe_shap",
        ),
        (
            "start_s = 2.0\nend_s = 3.2",
            "start_s = 20.0\nend_s = 23.2",
            "fewer than 2 samples",
        ),
        (
            "activation = { invert = \"F43\" }",
            "activation = { invert = \"F99\" }",
            "F99",
        ),
        ("kind = \"steady\"", "kind = \"stedy\"", "stedy"),
        // issue 37 item 11: a smoothing window beyond the recording, a negative weight
        ("smoothing_s = 0.1", "smoothing_s = 1e9", "smoothing_s"),
        (
            "kind = \"steady\"",
            "kind = \"steady\"\nweight = -1.0",
            "`weight` = -1: must be finite and > 0",
        ),
        // the model's own domain, as `simulate` checks it (issue 37 item 6)
        (
            "activation = { invert = \"F43\" }",
            "activation = { constant = 2.0 }",
            "the two_element model is defined for activations in [0, 1]",
        ),
    ];
    for (from, to, needle) in cases {
        assert!(text.contains(from), "{from}");
        let plan = dir.path().join("bad.toml");
        std::fs::write(&plan, text.replacen(from, to, 1)).unwrap();
        let out = dir.path().join("out");
        let o = myolab()
            .arg("validate")
            .arg(&plan)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{to}");
        assert!(
            err.contains("bad.toml") && err.contains(needle),
            "{to}: {err}"
        );
        assert!(!out.join("summary.csv").exists(), "{to}: partial output");
    }
}

#[test]
fn screening_accepts_steady_trials_and_rejects_drift() {
    let s = repo().join("examples/screening");
    let refs: Vec<PathBuf> = ["10", "20", "30"]
        .iter()
        .map(|r| s.join(format!("references/ref-{r}hz.csv")))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("screen.csv");
    let mut args: Vec<&std::ffi::OsStr> = vec!["screen".as_ref(), "--reference".as_ref()];
    args.extend(refs.iter().map(|r| r.as_os_str()));
    let trials = s.join("trials");
    args.extend([
        "--trials".as_ref(),
        trials.as_os_str(),
        "--out".as_ref(),
        table.as_os_str(),
        "--json".as_ref(),
    ]);
    let v = run_json(&args);
    let get = |n: &str| {
        v["trials"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["trial"] == n)
            .unwrap()
            .clone()
    };
    assert_eq!(get("steady-25hz.csv")["accepted"], true);
    assert_eq!(get("steady-15hz-irregular.csv")["accepted"], true);
    assert_eq!(get("drift-10-to-30hz.csv")["accepted"], false);
    let c = get("steady-25hz.csv")["contributions"]
        .as_array()
        .unwrap()
        .clone();
    let frac: f64 = c.iter().map(|c| c["fraction"].as_f64().unwrap()).sum();
    assert!((frac - 1.0).abs() < 1e-9);
    // 25 Hz is carried by the 20 and 30 Hz references, not by 10 Hz
    assert!(c[0]["fraction"].as_f64().unwrap() < 0.05, "{c:?}");
    assert!(std::fs::read_to_string(&table).unwrap().lines().count() == 4);
    // a reference screened against the references is itself, exactly
    let one = run_json([
        "screen".as_ref(),
        "--reference".as_ref(),
        refs[0].as_os_str(),
        refs[1].as_os_str(),
        refs[2].as_os_str(),
        "--trial".as_ref(),
        refs[1].as_os_str(),
        "--json".as_ref(),
    ]);
    let t = &one["trials"][0];
    assert!(t["percent_rms"].as_f64().unwrap() < 1e-6, "{t}");
    assert!((t["contributions"][1]["weight"].as_f64().unwrap() - 1.0).abs() < 1e-6);
    // a missing file is named
    let o = myolab()
        .args(["screen", "--reference", "nope.csv", "--trial", "nope.csv"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.csv"));
}

/// The ready plans of the standard experiments recover the muscle their simulated
/// recordings came from (truth in examples/plans/experiments/*.toml).
#[test]
fn ready_plans_of_the_standard_experiments_recover_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[(&str, f64)]); 4] = [
        ("force-length", &[("f_max_n", 22.0), ("fl_omega", 1.0)]),
        (
            "passive-force-length",
            &[("pe_scale", 0.03), ("pe_shape", 7.0)],
        ),
        ("series-elasticity", &[("tendon_strain_at_fmax", 0.05)]),
        (
            "force-velocity",
            &[("v_max_lopt_per_s", 4.0), ("fv_curvature", 0.168_449)],
        ),
    ];
    for (plan, truth) in cases {
        let p = repo().join(format!("examples/plans/{plan}.toml"));
        let out = dir.path().join(format!("{plan}.toml"));
        let r = run_json([
            "fit".as_ref(),
            p.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--json".as_ref(),
        ]);
        assert_eq!(r["converged"], true, "{plan}");
        for &(name, value) in truth {
            let est = r["estimates"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["name"] == name)
                .unwrap()["value"]
                .as_f64()
                .unwrap();
            // the passive stretch is read as a steady state at 2 mm/s: 0.3 % from the truth
            assert!(
                (est - value).abs() < 5e-3 * value,
                "{plan} {name}: {est} vs {value}"
            );
        }
        assert!(out.exists());
    }
}

/// The Herzog plan with its [fit] replaced: the maximum shortening speed fitted on an
/// isometric plateau (velocity zero), which cannot determine it.
fn undetermined_plan(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("examples/herzog-leonard-2002.toml")).unwrap();
    let head = &text[..text.find("[fit]").unwrap()];
    let predict = &text[text.find("[[predict]]").unwrap()..];
    let plan = format!(
        "{head}[fit]\nparameter = [\n  {{ name = \"f_max_n\", positive = true }},\n  {{ name = \"v_max_lopt_per_s\", positive = true }},\n]\n\n[[fit.window]]\ntrial = \"F43\"\nstart_s = 2.5\nend_s = 10.0\nkind = \"steady\"\nactivation = 1.0\nvelocity = \"zero\"\nevery = 5\n\n{predict}"
    )
    .replace("../data/", &format!("{}/data/", repo().display()));
    let p = dir.join("undetermined.toml");
    std::fs::write(&p, plan).unwrap();
    p
}

#[test]
fn a_fit_the_data_do_not_determine_is_refused_naming_the_parameter_and_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let plan = undetermined_plan(dir.path());
    let out = dir.path().join("fitted.toml");
    let r = myolab()
        .args([
            "fit".as_ref(),
            plan.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(!r.status.success(), "a poor fit must fail: {stdout}");
    assert!(stderr.contains("the fit cannot be trusted"), "{stderr}");
    assert!(stderr.contains("`v_max_lopt_per_s`"), "{stderr}");
    assert!(
        stderr.contains("shortening at several known speeds"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("`f_max_n`"),
        "F_max is determined: {stderr}"
    );
    // never "converged" alone, and nothing written
    assert!(
        stdout.contains("POOR") && stdout.contains("PROBLEM"),
        "{stdout}"
    );
    assert!(!out.exists());
    let v = dir.path().join("v");
    let r = myolab()
        .args([
            "validate".as_ref(),
            plan.as_os_str(),
            "--out".as_ref(),
            v.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("`v_max_lopt_per_s`"));
    assert!(!v.exists());
    // accepted on request: written, with its problems in the report
    let report = run_json([
        "fit".as_ref(),
        plan.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--accept-poor-fit".as_ref(),
        "--json".as_ref(),
    ]);
    let problems = report["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0]["parameter"], "v_max_lopt_per_s");
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.contains("problems = [") && written.contains("v_max_lopt_per_s"));
}

#[test]
fn a_window_with_movement_or_past_its_recording_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("examples/herzog-leonard-2002.toml"))
        .unwrap()
        .replace("../data/", &format!("{}/data/", repo().display()));
    for (from, to, expect) in [
        // F45's plateau window stretched over its 6 → 9 mm stretch
        ("end_s = 4.1\n", "end_s = 6.0\n", "window 3 (trial `F45`, 2.5 to 6 s) declares velocity = \"zero\", but its length changes by"),
        // F49's window past the recording's last sample (14.99 s)
        ("end_s = 14.99\n", "end_s = 16.0\n", "window 5 (trial `F49`, 0 to 16 s) runs past the end of its recording (0 to 14.99 s)"),
    ] {
        assert!(text.contains(from));
        let p = dir.path().join("plan.toml");
        std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
        let out = dir.path().join("fitted.toml");
        let r = myolab()
            .args(["fit".as_ref(), p.as_os_str(), "--out".as_ref(), out.as_os_str()])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success());
        assert!(stderr.contains(expect), "{stderr}");
        assert!(stderr.contains("[fit.window."), "names the table: {stderr}");
        assert!(!out.exists());
    }
}

#[test]
fn clipping_during_an_inversion_is_reported_with_its_fraction() {
    let dir = tempfile::tempdir().unwrap();
    // a ceiling of 0.5 cannot reach F43's tetanic force: most of its plateau clips
    let text = std::fs::read_to_string(repo().join("examples/herzog-leonard-2002.toml"))
        .unwrap()
        .replace("../data/", &format!("{}/data/", repo().display()))
        .replacen(
            "smoothing_s = 0.1\n",
            "smoothing_s = 0.1\nmax_activation = 0.5\n",
            1,
        );
    let p = dir.path().join("plan.toml");
    std::fs::write(&p, text).unwrap();
    let out = dir.path().join("v");
    let r = myolab()
        .args([
            "validate".as_ref(),
            p.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stderr = String::from_utf8_lossy(&r.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("validation.json")).unwrap())
            .unwrap();
    let clipped = trial(&v, "F44")["inverted_clipped"].as_u64().unwrap();
    assert!(clipped > 100, "{clipped}");
    let note = format!(
        "activation inverted from F43: {clipped} of 1500 samples ({:.1} %) clipped at the ceiling",
        100.0 * clipped as f64 / 1500.0
    );
    assert!(stderr.contains(&note), "{stderr}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("## Inversion") && md.contains(&note), "{md}");
}
