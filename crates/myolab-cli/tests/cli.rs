//! End-to-end runs of the `myolab` binary.

use std::path::PathBuf;

mod common;
use common::{myolab, repo};

fn examples() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        // fit/validate plans are run by tests/validate.rs
        .filter(|p| !std::fs::read_to_string(p).unwrap().contains("[[predict]]"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_example_simulates_and_reports() {
    let ex = examples();
    assert!(ex.len() >= 6, "examples found: {ex:?}");
    let dir = tempfile::tempdir().unwrap();
    for e in ex {
        let out = dir.path().join("trace.csv");
        let svg = dir.path().join("trace.svg");
        let o = myolab()
            .arg("simulate")
            .arg(&e)
            .arg("--out")
            .arg(&out)
            .arg("--plot")
            .arg(&svg)
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{}: {}",
            e.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let peak = summary["peak_force"].as_f64().unwrap();
        assert!(
            peak.is_finite() && peak > 0.0,
            "{}: peak {peak}",
            e.display()
        );
        assert!(summary["stats"]["steps"].as_u64().unwrap() > 0);
        let csv = std::fs::read_to_string(&out).unwrap();
        let header = csv.lines().next().unwrap();
        assert!(
            header.starts_with("time_s,length_mm,velocity_mm_per_s,force_"),
            "{header}"
        );
        let rows = csv.lines().count() - 1;
        assert_eq!(rows as u64, summary["samples"].as_u64().unwrap());
        for line in csv.lines().skip(1) {
            assert!(
                line.split(',')
                    .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite)),
                "{}: {line}",
                e.display()
            );
        }
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    }
}

#[test]
fn demo_writes_traces_figures_and_an_index() {
    let dir = tempfile::tempdir().unwrap();
    let o = myolab()
        .arg("demo")
        .arg("--out")
        .arg(dir.path())
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 11);
    for f in [
        "index.md",
        "cat-soleus/overview.svg",
        "stick-insect/overview-isometric.svg",
        "stick-insect/isotonic-40mN.svg",
        "cat-soleus/20hz-pm8mm.csv",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    // each demo experiment is written beside its trace and reproduces it through `simulate`
    let toml = dir.path().join("stick-insect/isometric-100hz.toml");
    let again = dir.path().join("again.csv");
    assert!(myolab()
        .arg("simulate")
        .arg(&toml)
        .arg("--out")
        .arg(&again)
        .status()
        .unwrap()
        .success());
    assert_eq!(
        std::fs::read_to_string(&again).unwrap(),
        std::fs::read_to_string(dir.path().join("stick-insect/isometric-100hz.csv")).unwrap()
    );
    // isometric force rises with stimulation rate (40 < 60 < 80 < 100 Hz)
    let peaks: Vec<f64> = rows
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| {
            r["file"]
                .as_str()
                .unwrap()
                .starts_with("stick-insect/isometric")
        })
        .map(|r| r["summary"]["peak_force"].as_f64().unwrap())
        .collect();
    assert_eq!(peaks.len(), 4);
    assert!(peaks.windows(2).all(|w| w[0] < w[1]), "{peaks:?}");
}

#[test]
fn models_lists_the_seed_and_peer_models_with_sources() {
    let o = myolab().args(["models", "--json"]).output().unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let kinds: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        [
            "two_element",
            "two_element_titin",
            "two_element_enhanced",
            "four_element",
            "four_element_massless",
            "van_soest_hatze",
            "stimulus_activation",
            "Thelen2003Muscle",
            "Millard2012EquilibriumMuscle",
            "DeGrooteFregly2016Muscle"
        ]
    );
    // OpenSim's defaults, as its Python package reports them (Thelen's τ_deact is 0.05 s)
    let thelen = &v
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["kind"] == "Thelen2003Muscle")
        .unwrap()["parameters"];
    let tau = thelen
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "deactivation_time_constant")
        .unwrap();
    assert_eq!(
        (tau["default"].as_f64(), tau["unit"].as_str()),
        (Some(0.05), Some("s"))
    );
    for m in v.as_array().unwrap() {
        for p in m["parameters"].as_array().unwrap() {
            assert!(
                !p["source"].as_str().unwrap().is_empty()
                    && !p["unit"].as_str().unwrap().is_empty()
            );
            assert!(
                ["measured", "derived", "assumed"].contains(&p["basis"].as_str().unwrap()),
                "{p}"
            );
        }
    }
    // what each preset value rests on: cat soleus's l_opt is measured, its F_max assumed
    let basis = |name: &str| {
        v[0]["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .map(|p| p["basis"].as_str().unwrap().to_string())
    };
    assert_eq!(basis("l_opt_mm").as_deref(), Some("measured"));
    assert_eq!(basis("f_max_n").as_deref(), Some("assumed"));
    // every other two-element preset has its own table: a rat muscle's F_max is measured
    // (Johnson et al. 2011), its force-length width cat soleus's and so assumed
    let others = v[0]["other_presets"].as_array().unwrap();
    let names: Vec<&str> = others.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["rat_soleus", "rat_medial_gastrocnemius", "rat_edl"]);
    let presets: Vec<&str> = v[0]["presets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    assert_eq!(presets[0], "cat_soleus");
    assert_eq!(presets[1..], names[..]);
    let row = |preset: &serde_json::Value, name: &str| {
        preset["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .cloned()
            .unwrap()
    };
    let mg = &others[1];
    assert_eq!(row(mg, "f_max_n")["basis"], "measured");
    assert!((row(mg, "f_max_n")["default"].as_f64().unwrap() - 13.38).abs() < 0.01);
    assert!(row(mg, "f_max_n")["source"]
        .as_str()
        .unwrap()
        .contains("Johnson"));
    assert_eq!(row(mg, "fl_omega")["basis"], "assumed");
    assert_eq!(row(mg, "v_max_lopt_per_s")["basis"], "derived");
    let text = myolab().arg("models").output().unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("Blümel"));
    assert!(text.contains("preset rat_soleus: rat soleus"), "{text}");
}

/// Replace `from` by `to` in an example and run it; return (exit ok, stderr, output existed).
fn run_broken(example: &str, from: &str, to: &str) -> (bool, String, bool) {
    let src = std::fs::read_to_string(repo().join("examples").join(example)).unwrap();
    assert!(src.contains(from), "{example} has no `{from}`");
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    for f in std::fs::read_dir(repo().join("examples/data")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, data.join(f.file_name().unwrap())).unwrap();
    }
    let exp = dir.path().join("bad.toml");
    std::fs::write(&exp, src.replacen(from, to, 1)).unwrap();
    let out = dir.path().join("out.csv");
    let o = myolab()
        .arg("simulate")
        .arg(&exp)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out.exists(),
    )
}

#[test]
fn bad_input_names_file_line_and_field_and_writes_nothing() {
    let cases: &[(&str, &str, &str, &str)] = &[
        // (example, from, to, expected fragment of the message)
        (
            "stick-insect-work-loop.toml",
            "tau_s = 0.0995",
            "tau_s = -0.1",
            "bad.toml:16: [activation] `tau_s`",
        ),
        (
            "stick-insect-work-loop.toml",
            "amplitude_mm = 0.1",
            "amplitude = 0.1",
            "bad.toml:25:1: `amplitude`: unknown field `amplitude`, expected one of",
        ),
        (
            "stick-insect-isometric.toml",
            "duration_s = 1.6",
            "",
            "missing field `duration_s`",
        ),
        (
            "stick-insect-isometric.toml",
            "rate_hz = 100.0",
            "rate_hz = \"fast\"",
            "`rate_hz`: invalid type: string \"fast\"",
        ),
        (
            "stick-insect-isometric.toml",
            "scaling = 4.91",
            "scaling = 4.91\nspeed = 3",
            "unknown field `speed`",
        ),
        (
            "stick-insect-isotonic.toml",
            "f_max_mn = 120.0",
            "f_max_mn = -120.0",
            "[model.parameters] `f_max_mn`: parameter `f_max_mn` = -120",
        ),
        (
            "stick-insect-isotonic.toml",
            "f_max_mn = 120.0",
            "fmax = 120.0",
            "unknown parameter `fmax`",
        ),
        (
            "stick-insect-isotonic.toml",
            "threshold_force_mn = 40.0",
            "threshold_force_mn = 40.0\nthreshold_force_n = 0.04",
            "give exactly one of",
        ),
        (
            "cat-soleus-perturbation.toml",
            "output_rate_hz = 1000.0",
            "output_rate_hz = -5.0",
            "bad.toml:5: `output_rate_hz`",
        ),
        (
            "cat-soleus-perturbation.toml",
            "preset = \"cat_soleus\"",
            "preset = \"dog\"",
            "unknown preset `dog` for two_element (known: cat_soleus, rat_soleus, rat_medial_gastrocnemius, rat_edl)",
        ),
        (
            "cat-soleus-perturbation.toml",
            "kind = \"rk4\"",
            "kind = \"euler\"",
            "unknown variant `euler`",
        ),
        (
            "cat-soleus-random-interval.toml",
            "cv = 0.3",
            "cv = -0.3",
            "[stimulus] `cv`",
        ),
        (
            "stick-insect-isotonic.toml",
            "path = \"data/burst-spikes.csv\"",
            "path = \"data/missing.csv\"",
            "missing.csv",
        ),
    ];
    for (ex, from, to, want) in cases {
        let (ok, err, wrote) = run_broken(ex, from, to);
        assert!(!ok, "{ex} with `{to}` should fail");
        assert!(!wrote, "{ex} with `{to}` left an output file");
        assert!(
            err.contains(want),
            "{ex} with `{to}`:\n  got  {err}\n  want {want}"
        );
    }
}

#[test]
fn bad_data_files_name_their_line() {
    let (ok, err, _) = run_broken(
        "stick-insect-isotonic.toml",
        "path = \"data/burst-spikes.csv\"",
        "path = \"data/bad.csv\"",
    );
    assert!(!ok && err.contains("bad.csv"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    std::fs::write(
        dir.path().join("data/spikes.csv"),
        "time_s\n0.2\n0.3\n0,35\n",
    )
    .unwrap();
    let src = std::fs::read_to_string(repo().join("examples/stick-insect-isotonic.toml")).unwrap();
    std::fs::write(
        dir.path().join("e.toml"),
        src.replace("burst-spikes.csv", "spikes.csv"),
    )
    .unwrap();
    let o = myolab()
        .arg("simulate")
        .arg(dir.path().join("e.toml"))
        .arg("--out")
        .arg(dir.path().join("o.csv"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("spikes.csv:4") && err.contains("decimal comma"),
        "{err}"
    );
}

#[test]
fn inspect_reports_the_documented_json() {
    let o = myolab()
        .arg("inspect")
        .arg(repo().join("examples/data/lever-100hz.ddf"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], "aurora_ddf");
    assert_eq!(v["sample_rate_hz"], 1000.0);
    assert_eq!(v["samples"], 1200);
    let roles: Vec<&str> = v["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["role"].as_str().unwrap())
        .collect();
    assert_eq!(
        roles,
        [
            "length",
            "force",
            "length_command",
            "force_command",
            "stimulus"
        ]
    );
    assert_eq!(v["channels"][1]["unit"], "mN");
    assert_eq!(v["stimulus_times_s"].as_array().unwrap().len(), 80);
    assert_eq!(v["stimulus_times_s"][0], 0.2);
    assert_eq!(v["protocol"][0]["action"], "stimulus_train");
    assert!(v["warnings"].as_array().unwrap().is_empty());

    let o = myolab()
        .arg("inspect")
        .arg(repo().join("data/herzog-leonard-2002/figure6-7a.csv"))
        .arg("--json")
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["format"].as_str(), v["samples"].as_u64()),
        (Some("csv"), Some(1500))
    );
    assert!(v["warnings"].to_string().contains("dropped 14072 rows"));
}

#[test]
fn import_writes_the_toolkit_recording_and_refuses_ambiguity() {
    let dir = tempfile::tempdir().unwrap();
    let herzog = repo().join("data/herzog-leonard-2002/figure6-7a.csv");
    let out = dir.path().join("t45.csv");
    let o = myolab()
        .arg("import")
        .arg(&herzog)
        .args(["--trial", "45", "--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("# source: figure6-7a.csv\n# source_format: csv\n# trial: 45\n"),
        "{}",
        &text[..80]
    );
    let body: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .take(2)
        .collect();
    assert_eq!(body, ["time_s,force_N,length_mm", "0,3.254,6.1137"]);
    // a column map picks and names the roles
    let sto = dir.path().join("t49.sto");
    let o = myolab()
        .arg("import")
        .arg(&herzog)
        .args([
            "--column",
            "force=F49 (N)",
            "--column",
            "length=L49 (mm)",
            "--out",
        ])
        .arg(&sto)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sto_text = std::fs::read_to_string(&sto).unwrap();
    assert!(
        sto_text.contains("nRows=1500")
            && sto_text.contains("source=figure6-7a.csv\n")
            && sto_text.contains("endheader\ntime_s\tforce_N\tlength_mm\n")
    );
    // several trials and no choice: an error, and no file
    let none = dir.path().join("none.csv");
    let o = myolab()
        .arg("import")
        .arg(&herzog)
        .arg("--out")
        .arg(&none)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("choose one with --trial"));
    assert!(!none.exists());
    // the imported file reads back as a recording in its own right
    let o = myolab()
        .arg("inspect")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["channels"][0]["role"], "force");
    assert_eq!(v["channels"][0]["max"], 30.5669);
}

#[test]
fn bad_recordings_exit_non_zero_with_their_position() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "nan.csv",
            "time_s,force_N\n0,1\n0.001,NaN\n",
            "nan.csv:3: column 2 (`force_N`): NaN and infinite values are not accepted",
        ),
        (
            "order.csv",
            "time_s,force_N\n0,1\n0.002,1\n0.001,1\n",
            "order.csv:4: time must increase strictly: 0.001 s follows 0.002 s (line 3)",
        ),
        (
            "v9.ddf",
            "DMCv9.0 Data File\nSample Frequency (Hz): 10\nData:\n",
            "unknown .ddf version `9.0` with a layout that cannot be read",
        ),
        (
            "quote.csv",
            "time_s,force_N\n0,\"1\n",
            "quote.csv:2: column 2: unterminated quote",
        ),
    ];
    for (name, text, want) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        for cmd in ["inspect", "import"] {
            let mut c = myolab();
            c.arg(cmd).arg(&p);
            let out = dir.path().join("out.csv");
            if cmd == "import" {
                c.arg("--out").arg(&out);
            }
            let o = c.output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                !o.status.success() && err.contains(want),
                "{cmd} {name}: {err}"
            );
            assert!(!out.exists(), "{cmd} {name} left a partial output");
        }
    }
}

/// A 1 ms stimulus pulse stays 1 ms whatever the output rate: the activation of a
/// 200 Hz-output run equals that of a 1 kHz run at their common times (regression: pulses
/// were once widened to the output step).
#[test]
fn activation_does_not_depend_on_the_output_rate() {
    let e = repo().join("examples/screening/experiments/ref-20hz.toml");
    let text = std::fs::read_to_string(&e).unwrap();
    assert!(text.contains("output_rate_hz = 200.0"));
    let dir = tempfile::tempdir().unwrap();
    let mut cols = Vec::new();
    for rate in ["200.0", "1000.0"] {
        let p = dir.path().join(format!("r{rate}.toml"));
        std::fs::write(
            &p,
            text.replace(
                "output_rate_hz = 200.0",
                &format!("output_rate_hz = {rate}"),
            ),
        )
        .unwrap();
        let out = dir.path().join(format!("r{rate}.csv"));
        let o = myolab()
            .arg("simulate")
            .arg(&p)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let csv = std::fs::read_to_string(&out).unwrap();
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let k = head.iter().position(|h| *h == "activation").unwrap();
        let a: Vec<f64> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
            .collect();
        cols.push(a);
    }
    for (i, a) in cols[0].iter().enumerate() {
        let b = cols[1][i * 5];
        assert!((a - b).abs() < 1e-9, "sample {i}: {a} vs {b}");
    }
}
