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
