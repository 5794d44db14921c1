//! myolab-stats against scipy 1.17 and pingouin 0.7 (fixtures from scripts/make_fixtures.py).

use myolab_stats::{one_sample_t, paired_t, rm_anova, welch_t, TTest};
use serde_json::Value;

fn fixtures() -> Value {
    serde_json::from_str(include_str!("fixtures/reference.json")).unwrap()
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(what: &str, got: f64, want: f64, rel: f64) {
    let ok = (got - want).abs() <= rel * want.abs().max(1e-300) || (got - want).abs() < 1e-14;
    assert!(ok, "{what}: myolab {got:e}, reference {want:e}");
}

fn check_t(name: &str, got: TTest, want: &Value) {
    close(
        &format!("{name} t"),
        got.t,
        want["t"].as_f64().unwrap(),
        1e-10,
    );
    close(
        &format!("{name} df"),
        got.df,
        want["df"].as_f64().unwrap(),
        1e-10,
    );
    close(
        &format!("{name} p"),
        got.p,
        want["p"].as_f64().unwrap(),
        1e-8,
    );
}

#[test]
fn t_tests_match_scipy() {
    let f = fixtures();
    let cases = f["t_tests"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for c in cases {
        let (a, b, cc) = (vec_of(&c["a"]), vec_of(&c["b"]), vec_of(&c["c"]));
        check_t("paired", paired_t(&a, &b).unwrap(), &c["paired"]);
        check_t("welch", welch_t(&a, &cc).unwrap(), &c["welch"]);
        check_t(
            "one sample",
            one_sample_t(&a, 10.0).unwrap(),
            &c["one_sample_mu10"],
        );
    }
}

#[test]
fn repeated_measures_anova_matches_pingouin() {
    let f = fixtures();
    let cases = f["rm_anova"].as_array().unwrap();
    assert_eq!(cases.len(), 6);
    let mut violated = 0;
    for (i, c) in cases.iter().enumerate() {
        let data: Vec<Vec<f64>> = c["data"].as_array().unwrap().iter().map(vec_of).collect();
        let r = rm_anova(&data).unwrap();
        let g = |k: &str| c[k].as_f64().unwrap();
        let tag = |s: &str| format!("case {i} {s}");
        close(&tag("F"), r.f, g("F"), 1e-10);
        close(&tag("df1"), r.df_conditions, g("df1"), 0.0);
        close(&tag("df2"), r.df_error, g("df2"), 0.0);
        close(&tag("p"), r.p, g("p"), 1e-8);
        close(
            &tag("SS conditions"),
            r.ss_conditions,
            g("ss_conditions"),
            1e-10,
        );
        close(&tag("SS error"), r.ss_error, g("ss_error"), 1e-10);
        close(&tag("ε GG"), r.epsilon_gg, g("eps_gg"), 1e-10);
        close(&tag("ε HF"), r.epsilon_hf, g("eps_hf"), 1e-10);
        close(&tag("p GG"), r.p_gg, g("p_gg"), 1e-8);
        close(&tag("p HF"), r.p_hf, g("p_hf"), 1e-8);
        if r.conditions > 2 {
            close(
                &tag("p GG (pingouin's own)"),
                r.p_gg,
                g("p_gg_pingouin"),
                1e-8,
            );
            close(&tag("Mauchly W"), r.mauchly_w, g("mauchly_w"), 1e-9);
            close(&tag("Mauchly χ²"), r.mauchly_chi2, g("mauchly_chi2"), 1e-9);
            close(&tag("Mauchly df"), r.mauchly_df, g("mauchly_df"), 0.0);
            close(&tag("Mauchly p"), r.mauchly_p, g("mauchly_p"), 1e-8);
            violated += usize::from(r.epsilon_gg < 0.75);
        }
    }
    assert!(
        violated >= 1,
        "the fixtures must include a design where sphericity fails"
    );
}
