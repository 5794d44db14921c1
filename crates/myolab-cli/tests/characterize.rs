//! End-to-end runs of `myolab characterize` and `myolab predict` on the shipped example
//! recordings (`examples/characterize/`, simulated with known truth: see
//! crates/myolab-pipeline/tests/characterize.rs).

mod common;
use common::{myolab, repo, run_json};

/// Run `myolab ARGS` to its end.
fn output<I: IntoIterator<Item = S>, S: AsRef<std::ffi::OsStr>>(args: I) -> std::process::Output {
    myolab().args(args).output().unwrap()
}

fn example(name: &str) -> std::path::PathBuf {
    repo().join("examples/characterize").join(name)
}

#[test]
fn characterize_then_predict_held_out_loops_from_their_own_stimulus() {
    let dir = tempfile::tempdir().unwrap();
    let muscle = dir.path().join("muscle.toml");
    let plots = dir.path().join("fig");
    let c = run_json([
        "characterize".as_ref(),
        example("twitch.csv").as_os_str(),
        example("tetanus.csv").as_os_str(),
        example("loop-4.csv").as_os_str(),
        "--out".as_ref(),
        muscle.as_os_str(),
        "--plot".as_ref(),
        plots.as_os_str(),
        "--json".as_ref(),
    ]);
    let kinds: Vec<&str> = c["recordings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["twitch", "tetanus", "work_loop"]);
    // the examples' truth (pipeline test): F_max 20 N, τ_act 12 ms, τ_deact 40 ms
    let est = |name: &str| {
        c["fit"]["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["name"] == name)
            .map(|e| {
                (
                    e["value"].as_f64().unwrap(),
                    e["std_error"].as_f64().unwrap(),
                )
            })
            .unwrap_or_else(|| panic!("{name} not estimated"))
    };
    // (the within-2-SE recovery test is the pipeline's, at 10 kHz; at these examples' 2 kHz
    // the resting baseline is a mean of 40 samples, whose error the SEs do not carry)
    for (name, truth) in [
        ("f_max_n", 20.0),
        ("tau_act_s", 0.012),
        ("tau_deact_s", 0.04),
    ] {
        let (v, se) = est(name);
        assert!(
            (v / truth - 1.0).abs() < 0.01 && se > 0.0,
            "{name}: {v} ± {se}"
        );
    }
    assert!(c["assumed"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a["name"] == "length_offset_mm"));
    for f in ["twitch.svg", "tetanus.svg", "loop-4.svg"] {
        assert!(plots.join(f).is_file(), "{f}");
    }
    let text = std::fs::read_to_string(&muscle).unwrap();
    assert!(text.contains("[activation]") && text.contains("[characterize]"));
    // the slow activation component is tested (the tetanus) and, the truth having one
    // component, left out; the note says so, in the JSON and the muscle file
    let notes = c["notes"].as_array().unwrap();
    assert!(
        notes
            .iter()
            .any(|n| n.as_str().unwrap().ends_with("not kept")),
        "{notes:?}"
    );
    assert!(text.contains("slow activation component tested"));
    // switched off, it is not tested, and the answer is the same
    let muscle_off = dir.path().join("muscle-off.toml");
    let off = run_json([
        "characterize".as_ref(),
        example("twitch.csv").as_os_str(),
        example("tetanus.csv").as_os_str(),
        example("loop-4.csv").as_os_str(),
        "--out".as_ref(),
        muscle_off.as_os_str(),
        "--no-slow-activation".as_ref(),
        "--json".as_ref(),
    ]);
    assert_eq!(
        off["notes"][0].as_str().unwrap(),
        "slow activation component not tested (switched off)"
    );
    assert_eq!(off["fit"]["estimates"], c["fit"]["estimates"]);

    let out = dir.path().join("pred");
    let p = run_json([
        "predict".as_ref(),
        muscle.as_os_str(),
        example("loop-2.csv").as_os_str(),
        example("loop-6.csv").as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--plot".as_ref(),
        "--json".as_ref(),
    ]);
    let recs = p["recordings"].as_array().unwrap();
    assert_eq!(recs.len(), 2);
    for r in recs {
        // the examples' force noise is 0.02 N: a held-out loop is predicted within it
        let rmse = r["rmse"].as_f64().unwrap();
        assert!(rmse < 0.022, "{}: {rmse}", r["file"]);
        assert!(r["percent_rms"].as_f64().unwrap() < 3.0);
        assert!(r["nrmsd"].as_f64().unwrap() > 0.0);
    }
    for f in [
        "loop-2.csv",
        "loop-2.svg",
        "loop-6.csv",
        "loop-6.svg",
        "predictions.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("predictions.json")).unwrap())
            .unwrap();
    assert_eq!(written, p);

    // the same muscle in a tetanus against 7 N on a servo lever: recognised as isotonic,
    // predicted against its lever and scored on its shortening. Characterized from length-
    // driven recordings alone, it predicts the lever's shortening to 8.3 µm (0.27 % RMS),
    // 1.7 times the length noise of 5 µm (a prediction across protocols; fitted on lever
    // recordings, the pipeline's test predicts a held-out load at the noise)
    let out = dir.path().join("pred-isotonic");
    let p = run_json([
        "predict".as_ref(),
        muscle.as_os_str(),
        example("isotonic-7N.csv").as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--plot".as_ref(),
        "--json".as_ref(),
    ]);
    let r = &p["recordings"][0];
    assert_eq!(
        (r["kind"].as_str(), r["compared"].as_str()),
        (Some("isotonic"), Some("shortening_mm"))
    );
    let mm = r["rmse"].as_f64().unwrap();
    let force = r["rmse_force_n"].as_f64().unwrap();
    eprintln!("isotonic-7N: shortening RMSE {mm} mm, force RMSE {force} N");
    assert!(mm < 0.01, "{mm} mm");
    assert!(force < 0.03, "{force} N");
    let csv = std::fs::read_to_string(out.join("isotonic-7N.csv")).unwrap();
    assert!(
        csv.starts_with("time_s,length_mm,measured_above_rest_N,predicted_above_rest_N,activation,measured_force_N,predicted_force_N,predicted_length_mm\n"),
        "{}",
        &csv[..120]
    );
    assert_eq!(csv.lines().nth(1).unwrap().split(',').count(), 8);
    let svg = std::fs::read_to_string(out.join("isotonic-7N.svg")).unwrap();
    assert!(svg.contains("against its lever"));
}

#[test]
fn a_single_twitch_is_refused_naming_what_it_cannot_determine_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let muscle = dir.path().join("muscle.toml");
    let o = output([
        "characterize".as_ref(),
        example("twitch.csv").as_os_str(),
        "--out".as_ref(),
        muscle.as_os_str(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cannot be trusted") && err.contains("pulse_width_s"),
        "{err}"
    );
    assert!(err.contains("a twitch and a tetanus"), "{err}");
    assert!(!muscle.exists());
    // accepted, it is written
    let o = output([
        "characterize".as_ref(),
        example("twitch.csv").as_os_str(),
        "--out".as_ref(),
        muscle.as_os_str(),
        "--accept-poor-fit".as_ref(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(muscle.is_file());
}

#[test]
fn predict_refuses_a_fit_file_without_activation_and_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let fitted = dir.path().join("fitted.toml");
    let o = output([
        "fit".as_ref(),
        repo().join("examples/herzog-leonard-2002.toml").as_os_str(),
        "--out".as_ref(),
        fitted.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = output([
        "predict".as_ref(),
        fitted.as_os_str(),
        example("loop-2.csv").as_os_str(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("fitted.toml") && err.contains("no [activation] table"),
        "{err}"
    );
    let o = output([
        "characterize".as_ref(),
        example("twitch.csv").as_os_str(),
        "--out".as_ref(),
        dir.path().join("m.toml").as_os_str(),
        "--activation".as_ref(),
        "second_order".as_ref(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--activation second_order"));
    // the output guard: characterize does not write over a recording it reads
    let copy = dir.path().join("twitch.csv");
    std::fs::copy(example("twitch.csv"), &copy).unwrap();
    let before = std::fs::read(&copy).unwrap();
    let o = output([
        "characterize".as_ref(),
        copy.as_os_str(),
        "--out".as_ref(),
        copy.as_os_str(),
        "--accept-poor-fit".as_ref(),
    ]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read(&copy).unwrap(), before);
}

#[test]
fn an_unknown_integrator_and_a_selection_beside_descriptions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let muscle = dir.path().join("muscle.toml");
    let herzog = repo().join("examples/characterize/herzog/f43.toml");
    let o = output([
        "characterize".as_ref(),
        herzog.as_os_str(),
        "--out".as_ref(),
        muscle.as_os_str(),
        "--integrator".as_ref(),
        "euler".as_ref(),
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--integrator euler") && e.contains("sdirk2"),
        "{e}"
    );
    let o = output([
        "characterize".as_ref(),
        herzog.as_os_str(),
        "--out".as_ref(),
        muscle.as_os_str(),
        "--gear-ratio".as_ref(),
        "2".as_ref(),
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("f43.toml") && e.contains("not on the command line"),
        "{e}"
    );
    assert!(!muscle.exists());
}

#[test]
fn characterize_does_not_write_over_the_data_a_description_reads() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("trials.csv");
    std::fs::copy(
        repo().join("data/herzog-leonard-2002/figure6-7a.csv"),
        &data,
    )
    .unwrap();
    let before = std::fs::read(&data).unwrap();
    let desc = dir.path().join("f43.toml");
    std::fs::write(&desc, "file = \"trials.csv\"\ntrial = \"43\"\n").unwrap();
    let o = output([
        "characterize".as_ref(),
        desc.as_os_str(),
        "--out".as_ref(),
        data.as_os_str(),
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("trials.csv"), "{e}");
    assert_eq!(std::fs::read(&data).unwrap(), before);
}

#[test]
fn given_values_are_kept_and_bad_ones_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let muscle = dir.path().join("muscle.toml");
    let passive = repo().join("examples/characterize/herzog/f49.toml");
    let run = |given: &[&str]| {
        let mut args: Vec<std::ffi::OsString> = vec![
            "characterize".into(),
            passive.clone().into(),
            "--integrator".into(),
            "sdirk2".into(),
            "--out".into(),
            muscle.clone().into(),
        ];
        for g in given {
            args.push("--given".into());
            args.push(g.into());
        }
        output(args)
    };
    for (bad, says) in [
        ("l_opt_mm", "--given `l_opt_mm`: expected NAME=VALUE"),
        ("l_opt_mm=long", "--given `l_opt_mm=long`"),
        ("bogus=3", "given: unknown parameter `bogus` = 3"),
        ("l_opt_mm=0", "l_opt_mm"),
    ] {
        let o = run(&[bad]);
        assert!(!o.status.success(), "{bad}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says), "{bad}: {e}");
        assert!(!muscle.exists(), "{bad}");
    }
    // the passive trial with its exponent and l_opt given: only pe_scale is fitted
    let o = run(&["pe_shape=5", "l_opt_mm=40"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&muscle).unwrap();
    let file: toml::Value = toml::from_str(&text).unwrap();
    let p = &file["model"]["parameters"];
    assert_eq!(p["pe_shape"].as_float(), Some(5.0));
    assert_eq!(p["l_opt_mm"].as_float(), Some(40.0));
    let given: Vec<&str> = file["characterize"]["assumed"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|a| a["determined_by"].as_str() == Some("given (--given)"))
        .map(|a| a["name"].as_str().unwrap())
        .collect();
    assert_eq!(given, ["pe_shape", "l_opt_mm"]);
    let fitted: Vec<&String> = file["fit"]["estimates"]
        .as_table()
        .unwrap()
        .keys()
        .collect();
    assert_eq!(fitted, ["pe_scale"]);
}

/// A passive stretch of 0.5 mm (from 0.5 to 1.5 s, 2 s at 1 kHz) of stick-insect muscle A
/// with `k1_un` 2.0 and `k2_per_mm` 4.5, 0.5 mN noise (a fixed pseudo-random sequence),
/// simulated with the massless four-element model from a CE at its optimum (the length
/// offset characterize assumes for it).
fn four_element_stretch(path: &std::path::Path) -> (f64, f64) {
    use myolab_core::activation::ActivationSignal;
    use myolab_fit::trace::TraceModel;
    let mut p = myolab_core::model::presets::stick_insect('A').unwrap();
    p.k1_un = 2.0;
    p.k2_per_mm = 4.5;
    let m = myolab_core::model::FourElement::new(p).unwrap().massless();
    let rest = p.optimal_ce_length_mm().unwrap();
    let t: Vec<f64> = (0..=2000).map(|k| k as f64 * 1e-3).collect();
    let l: Vec<f64> = t.iter().map(|&x| 0.5 * (x - 0.5).clamp(0.0, 1.0)).collect();
    let lm: Vec<f64> = l.iter().map(|x| rest + x).collect();
    let act = ActivationSignal::prescribed(vec![0.0, 2.0], vec![0.0, 0.0]).unwrap();
    let f = m
        .force_n(
            &t,
            &lm,
            &act,
            myolab_fit::hill::TraceIntegrator::Rk4 { step_s: 2e-5 },
        )
        .unwrap();
    // a xorshift and Box-Muller: normal noise without a dependency
    let mut x = 7u64;
    let mut uniform = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut csv = String::from("time (s),length (mm),force (N),stimulus\n");
    for k in 0..t.len() {
        let (a, b) = (uniform().max(1e-300), uniform());
        let noise = 5e-4 * (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos();
        csv.push_str(&format!("{:.4},{:.6},{:.7},0\n", t[k], l[k], f[k] + noise));
    }
    std::fs::write(path, csv).unwrap();
    (p.k1_un, p.k2_per_mm)
}

#[test]
fn a_four_element_muscle_is_characterized_and_predicted_and_refused_where_it_does_not_apply() {
    let dir = tempfile::tempdir().unwrap();
    let stretch = dir.path().join("stretch.csv");
    let (k1, k2) = four_element_stretch(&stretch);
    let muscle = dir.path().join("muscle.toml");
    let characterize = |extra: &[&str]| {
        let mut args: Vec<std::ffi::OsString> = vec![
            "characterize".into(),
            stretch.clone().into(),
            "--out".into(),
            muscle.clone().into(),
        ];
        args.extend(extra.iter().map(Into::into));
        output(args)
    };
    for (bad, says) in [
        (
            &["--model", "five_element"][..],
            "--model five_element: expected two_element, four_element or van_soest_hatze",
        ),
        (
            &["--model", "four_element", "--preset", "cat_soleus"][..],
            "unknown preset `cat_soleus` for four_element_massless (known: stick_insect_A,",
        ),
        (
            &["--model", "four_element", "--given", "l_opt_mm=10"][..],
            "given: unknown parameter `l_opt_mm` = 10 (the four_element_massless model's: f_max_mn,",
        ),
    ] {
        let o = characterize(bad);
        assert!(!o.status.success(), "{bad:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says), "{bad:?}: {e}");
        assert!(!muscle.exists(), "{bad:?}");
    }
    // k1 is the passive force extrapolated to a CE length of 0: over a stretch from 1.47 to
    // 1.97 mm it and the exponent are nearly collinear, and the fit says so (refused, with
    // nothing written, unless accepted)
    let o = characterize(&["--model", "four_element"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("`k1_un and k2_per_mm`: correlated -0.99"), "{e}");
    assert!(!muscle.exists());
    let o = characterize(&["--model", "four_element", "--accept-poor-fit", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(c["model"], "four_element_massless");
    assert_eq!(c["preset"], "stick_insect_A");
    // the passive stage alone, its two values within 3 SE of the truth
    let estimates = c["fit"]["estimates"].as_array().unwrap();
    let names: Vec<&str> = estimates
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["k1_un", "k2_per_mm"]);
    assert_eq!(c["fit"]["problems"].as_array().unwrap().len(), 1);
    for (e, truth) in estimates.iter().zip([k1, k2]) {
        let (v, se) = (
            e["value"].as_f64().unwrap(),
            e["std_error"].as_f64().unwrap(),
        );
        assert!(
            (v - truth).abs() < 3.0 * se,
            "{}: {v} ± {se} (truth {truth})",
            e["name"]
        );
    }
    let text = std::fs::read_to_string(&muscle).unwrap();
    let file: toml::Value = toml::from_str(&text).unwrap();
    assert_eq!(
        file["model"]["kind"].as_str(),
        Some("four_element_massless")
    );
    assert!(file["model"]["parameters"]["f_max_mn"].as_float().is_some());
    // predict simulates the same model: the stretch at the noise
    let p = run_json([
        "predict".as_ref(),
        muscle.as_os_str(),
        stretch.as_os_str(),
        "--json".as_ref(),
    ]);
    let rmse = p["recordings"][0]["rmse"].as_f64().unwrap();
    assert!(rmse < 5.5e-4, "rmse {rmse} N");
    // `validate --model` predicts a four-element plan's [[predict]] with the muscle file
    // the same as `predict` does (the plan's force in N; the passive stretch at activation 0)
    let plan = dir.path().join("plan.toml");
    std::fs::write(
        &plan,
        "[model]\nkind = \"four_element_massless\"\n[recordings]\nlength_offset_mm = 1.0\n\
         [[trial]]\nname = \"stretch\"\nfile = \"stretch.csv\"\n\
         [[predict]]\ntrial = \"stretch\"\nactivation = { constant = 0.0 }\n",
    )
    .unwrap();
    let v = run_json([
        "validate".as_ref(),
        plan.as_os_str(),
        "--out".as_ref(),
        dir.path().join("v4").as_os_str(),
        "--model".as_ref(),
        muscle.as_os_str(),
        "--json".as_ref(),
    ]);
    let plan_rmse = v["trials"][0]["rmse_n"].as_f64().unwrap();
    assert!(plan_rmse < 5.5e-4, "rmse {plan_rmse} N");
    // an inversion is the two-element model's: a plan that inverts is refused by the
    // muscle file's kind, before anything is fitted or predicted
    let o = output([
        "validate".as_ref(),
        repo().join("examples/herzog-leonard-2002.toml").as_os_str(),
        "--out".as_ref(),
        dir.path().join("v").as_os_str(),
        "--model".as_ref(),
        muscle.as_os_str(),
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("inverts the two-element model") && e.contains("a four_element_massless model"),
        "{e}"
    );
    assert!(!dir.path().join("v").exists());
}

#[test]
fn predict_runs_a_labs_model_file_and_scores_it_on_the_labs_scale() {
    let muscle = repo().join("examples/van-soest-hatze/rat1-IM.toml");
    let rec = example("loop-4.csv");
    // a scale that is no force is refused before anything runs
    for bad in ["-1", "0", "nan"] {
        let o = output([
            "predict".as_ref(),
            muscle.as_os_str(),
            rec.as_os_str(),
            "--fmax-n".as_ref(),
            bad.as_ref(),
        ]);
        assert!(!o.status.success());
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--fmax-n"),
            "{bad}"
        );
    }
    let shared =
        repo().join("../shared/data/reuvers-2025-rat-gm/recordings/SSC/GMe1_SSC_PA01_1_OR.csv");
    if !shared.is_file() {
        eprintln!("skipped the rat recording: {} is absent", shared.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pred");
    let p = run_json([
        "predict".as_ref(),
        muscle.as_os_str(),
        shared.as_os_str(),
        "--column".as_ref(),
        "force=fGM [N]".as_ref(),
        "--fmax-n".as_ref(),
        "15.51".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "--json".as_ref(),
    ]);
    let r = &p["recordings"][0];
    assert_eq!(r["kind"], "work_loop");
    assert_eq!(r["fmax_n"], 15.51);
    // 7.05 % over the first train's onset to the last one's offset (the authors' own trace
    // of this recording is the same to 2e-6 of F_max, tests/reuvers.rs)
    let e = r["rmse_percent_fmax"].as_f64().unwrap();
    assert!((e - 7.05).abs() < 0.01, "{e}");
    let w = r["window_s"].as_array().unwrap();
    assert!((w[0].as_f64().unwrap() - 1.01).abs() < 0.001, "{w:?}");
    let csv = std::fs::read_to_string(out.join("GMe1_SSC_PA01_1_OR.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with(",measured_force_N,predicted_force_N"));
    // compare on muscle files: the same file twice gives the same column twice, on one scale
    let cmp_out = dir.path().join("cmp");
    let c = run_json([
        "compare".as_ref(),
        muscle.as_os_str(),
        muscle.as_os_str(),
        "--recordings".as_ref(),
        shared.as_os_str(),
        "--column".as_ref(),
        "force=fGM [N]".as_ref(),
        "--fmax-n".as_ref(),
        "15.51".as_ref(),
        "--out".as_ref(),
        cmp_out.as_os_str(),
        "--json".as_ref(),
    ]);
    let row = &c["recordings"][0]["rmse_percent_fmax"];
    assert_eq!(row[0], row[1]);
    assert!((row[0].as_f64().unwrap() - e).abs() < 1e-12);
    for f in ["compare.json", "compare.csv", "compare.md"] {
        assert!(cmp_out.join(f).is_file(), "{f}");
    }
}
