//! The options the independent model check asked for (issue 18, items 3-6), end to end.

mod common;
use common::{myolab, run_json};

/// Run `myolab ARGS`, require failure, return standard error.
fn fails(args: &[&std::ffi::OsStr]) -> String {
    let o = myolab().args(args).output().unwrap();
    assert!(!o.status.success(), "{args:?} succeeded");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `myolab simulate EXPERIMENT`, expected to fail.
fn simulate_fails(experiment: &std::path::Path) -> String {
    let out = experiment.with_extension("csv");
    fails(&[
        "simulate".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        experiment.as_os_str(),
    ])
}

/// `myolab study bluemel --config CONFIG`, expected to fail.
fn study_fails(config: &std::path::Path) -> String {
    let out = config.with_extension("out");
    fails(&[
        "study".as_ref(),
        "bluemel".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "--config".as_ref(),
        config.as_os_str(),
    ])
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const STICK_INSECT_HEUN: &str = r#"
name = "E, isometric 100 Hz, improved Euler at 1 ms"
duration_s = 1.6
[model]
kind = "four_element"
preset = "stick_insect_E"
MASS
[stimulus]
kind = "constant_rate"
rate_hz = 100.0
start_s = 0.2
stop_s = 1.2
[activation]
kind = "low_pass"
filter = 0.99
scaling = 4.91
[boundary]
kind = "isometric"
length_mm = 1.65
[integrator]
kind = "heun"
step_s = 0.001
"#;

#[test]
fn item3_heun_at_1ms_runs_the_normalized_force_reading_and_not_the_physical_one() {
    let dir = tempfile::tempdir().unwrap();
    let phys = write(
        dir.path(),
        "phys.toml",
        &STICK_INSECT_HEUN.replace("MASS", ""),
    );
    let err = simulate_fails(&phys);
    assert!(err.contains("non-finite"), "{err}");

    let nf = write(
        dir.path(),
        "nf.toml",
        &STICK_INSECT_HEUN.replace("MASS", "mass_reading = \"normalized_force\""),
    );
    let out = dir.path().join("nf.csv");
    let s = run_json([
        "simulate".as_ref(),
        "--json".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        nf.as_os_str(),
    ]);
    let peak = s["peak_force"].as_f64().unwrap_or_else(|| panic!("{s}"));
    // the same muscle's massless peak is 88-92 mN (tests/d_line_units.rs)
    assert!((85.0..95.0).contains(&peak), "{s}");

    let bad = write(
        dir.path(),
        "bad.toml",
        &STICK_INSECT_HEUN.replace("MASS", "mass_reading = \"grams\""),
    );
    let err = simulate_fails(&bad);
    assert!(
        err.contains("bad.toml:7") && err.contains("unknown reading `grams`"),
        "{err}"
    );
    let massless = write(
        dir.path(),
        "ml.toml",
        &STICK_INSECT_HEUN
            .replace("MASS", "mass_reading = \"normalized_force\"")
            .replace("\"four_element\"", "\"four_element_massless\""),
    );
    let err = simulate_fails(&massless);
    assert!(
        err.contains("applies only to kind = \"four_element\""),
        "{err}"
    );
}

#[test]
fn item3_the_study_reads_the_virtual_truth_either_way_and_refuses_the_key_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(
        dir.path(),
        "cfg.toml",
        "virtual_mass_reading = \"normalized_force\"\n[[muscle]]\nname = \"A\"\n[muscle.recordings]\n",
    );
    let err = study_fails(&cfg);
    assert!(
        // located at its line, as every configuration error
        err.contains("cfg.toml:1: `virtual_mass_reading`: applies to the virtual population only"),
        "{err}"
    );
    let cfg = write(dir.path(), "bad.toml", "virtual_mass_reading = \"kg\"\n");
    let err = study_fails(&cfg);
    assert!(err.contains("unknown reading `kg`"), "{err}");
}

const CAT_TWITCHES: &str = r#"
name = "cat 5 Hz twitches"
duration_s = 2.0
[model]
kind = "two_element"
preset = "cat_soleus"
[model.parameters]
force_capacity_floor = DELTA
[stimulus]
kind = "constant_rate"
rate_hz = 5.0
start_s = 0.2
stop_s = 1.8
[activation]
kind = "first_order"
tau_act_s = 0.113
tau_deact_s = 0.142
scaling = 9.0
initial = INITIAL
[boundary]
kind = "isometric"
length_mm = 65.0
[integrator]
kind = "sdirk2"
step_s = 1e-3
"#;

/// The force of the relaxed muscle (N) before the train: the first sample of the trace.
fn rest_force(dir: &std::path::Path, delta: &str, initial: &str) -> f64 {
    let exp = write(
        dir,
        &format!("cat-{delta}-{initial}.toml"),
        &CAT_TWITCHES
            .replace("DELTA", delta)
            .replace("INITIAL", initial),
    );
    simulated(&exp, "force_N")[0]
}

#[test]
fn item5_the_capacity_floor_sets_the_rest_force_and_may_be_zero_above_zero_activation() {
    let dir = tempfile::tempdir().unwrap();
    // the relaxed muscle pulls δ·F_max (F_max 25 N)
    for (delta, want) in [("0.01", 0.25), ("0.001", 0.025)] {
        let f = rest_force(dir.path(), delta, "0.0");
        assert!((f - want).abs() < 1e-6, "δ {delta}: {f} N");
    }
    // δ = 0 with an activation that starts above 0: the rest force is the activation's own
    let f = rest_force(dir.path(), "0.0", "0.001");
    assert!(f > 0.0 && f < 0.025, "{f} N");
    // δ = 0 where the activation touches 0: refused at the key that fixes it
    let exp = write(
        dir.path(),
        "zero.toml",
        &CAT_TWITCHES
            .replace("DELTA", "0.0")
            .replace("INITIAL", "0.0"),
    );
    let err = simulate_fails(&exp);
    assert!(
        err.contains("zero.toml:19")
            && err.contains("with force_capacity_floor = 0 the activation must stay above 0"),
        "{err}"
    );
    assert!(!exp.with_extension("csv").exists());
}

/// Simulate `experiment` (which must succeed) and return one column of its trace.
fn simulated(experiment: &std::path::Path, column: &str) -> Vec<f64> {
    let csv = experiment.with_extension("csv");
    run_json([
        "simulate".as_ref(),
        "--json".as_ref(),
        "--out".as_ref(),
        csv.as_os_str(),
        experiment.as_os_str(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let col = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == column)
        .unwrap();
    lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn item4_the_literal_reading_of_eq3_leads_by_one_filter_step() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(common::repo().join("examples/stick-insect-isometric.toml"))
        .unwrap();
    let mut traces = Vec::new();
    for reading in ["zero_order_hold", "literal"] {
        let exp = write(
            dir.path(),
            &format!("{reading}.toml"),
            &base.replace(
                "scaling = 4.91",
                &format!("scaling = 4.91\neq3_reading = \"{reading}\""),
            ),
        );
        traces.push(simulated(&exp, "force_mN"));
    }
    let (zoh, lit) = (&traces[0], &traces[1]);
    // the same force one sample (1 ms) earlier, to the solver's precision
    let shift = (0..zoh.len() - 1)
        .map(|i| (lit[i] - zoh[i + 1]).abs())
        .fold(0.0, f64::max);
    assert!(shift < 1e-9, "{shift} mN");
    // and the difference the independent check measured: 2.55 mN at most
    let d = zoh
        .iter()
        .zip(lit)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!((d - 2.55).abs() < 0.01, "{d} mN");

    let bad = write(
        dir.path(),
        "bad.toml",
        &base.replace("scaling = 4.91", "scaling = 4.91\neq3_reading = \"sample\""),
    );
    let err = simulate_fails(&bad);
    assert!(err.contains("unknown reading `sample`"), "{err}");
}

#[test]
fn item6_a_replayed_perturbation_is_the_same_sequence_faster_with_velocity_times_the_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let example = common::repo().join("examples/cat-soleus-bandwidth-replay.toml");
    let text = std::fs::read_to_string(&example).unwrap();
    let replayed = simulated(&write(dir.path(), "r.toml", &text), "velocity_mm_per_s");
    let lengths = simulated(&write(dir.path(), "r2.toml", &text), "length_mm");
    let base_text = text
        .replace("replay_bandwidth_hz = 10.0\n", "")
        .replace("duration_s = 2.5", "duration_s = 3.5");
    let base_v = simulated(
        &write(dir.path(), "b.toml", &base_text),
        "velocity_mm_per_s",
    );
    let base_l = simulated(&write(dir.path(), "b2.toml", &base_text), "length_mm");
    // at 1 kHz from t = 0, the perturbation from sample 1000: replayed sample 1000 + k is
    // base sample 1000 + 2k
    for k in 0..1000 {
        let (r, b) = (1000 + k, 1000 + 2 * k);
        assert!(
            (lengths[r] - base_l[b]).abs() < 1e-9,
            "length at sample {r}"
        );
        assert!(
            (replayed[r] - 2.0 * base_v[b]).abs() < 1e-6 * (1.0 + base_v[b].abs()),
            "velocity at sample {r}: {} vs 2 × {}",
            replayed[r],
            base_v[b]
        );
    }
    // the replay lasts half as long: back at the operating point from t = 2 s
    assert!(lengths[2001..].iter().all(|&l| l == 57.0));
    let bad = write(
        dir.path(),
        "bad.toml",
        &text.replace("replay_bandwidth_hz = 10.0", "replay_bandwidth_hz = -1.0"),
    );
    let err = simulate_fails(&bad);
    assert!(
        err.contains("bad.toml:39") && err.contains("replay_bandwidth_hz` = -1"),
        "{err}"
    );
}

/// Issue 17: tabulated curves are an explicit option of `simulate`, within their bound of
/// the exact run, refused where they would be ignored.
#[test]
fn tabulated_curves_are_an_explicit_option_close_to_the_exact_curves() {
    let dir = tempfile::tempdir().unwrap();
    let base =
        std::fs::read_to_string(common::repo().join("examples/cat-soleus-perturbation.toml"))
            .unwrap();
    let exact = simulated(&write(dir.path(), "exact.toml", &base), "force_N");
    let tab = simulated(
        &write(
            dir.path(),
            "tab.toml",
            &base.replace(
                "preset = \"cat_soleus\"",
                "preset = \"cat_soleus\"\ncurves = \"tabulated\"",
            ),
        ),
        "force_N",
    );
    let d = exact
        .iter()
        .zip(&tab)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d > 0.0 && d < 1e-6, "{d} N");
    let bad = write(
        dir.path(),
        "bad.toml",
        &base.replace(
            "preset = \"cat_soleus\"",
            "preset = \"cat_soleus\"\ncurves = \"splines\"",
        ),
    );
    assert!(simulate_fails(&bad).contains("unknown curves `splines`"));
    let plan = std::fs::read_to_string(common::repo().join("examples/herzog-leonard-2002.toml"))
        .unwrap()
        .replace(
            "preset = \"cat_soleus\"",
            "preset = \"cat_soleus\"\ncurves = \"tabulated\"",
        )
        .replace(
            "../data/",
            &format!("{}/", common::repo().join("data").display()),
        );
    let p = write(dir.path(), "plan.toml", &plan);
    let err = fails(&[
        "fit".as_ref(),
        p.as_os_str(),
        "--out".as_ref(),
        dir.path().join("f.toml").as_os_str(),
    ]);
    assert!(
        err.contains("`curves`") && err.contains("plans fit and validate with the exact curves"),
        "{err}"
    );
}
