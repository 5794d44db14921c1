//! `myolab compare`: the table on stdout, and with --out the folder (JSON, CSV, markdown, a
//! figure per trial), written whole.

mod common;
use common::{myolab, repo};

#[test]
fn compare_writes_its_table_and_a_figure_per_trial() {
    let plan = repo().join("examples/herzog-leonard-2002.toml");
    let variant = repo().join("examples/plans/herzog-pe-shape-fixed.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let o = myolab()
        .arg("compare")
        .arg(&plan)
        .arg(&variant)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("| trial | herzog-leonard-2002 | pe-shape-fixed |")
            && stdout.contains("| AIC |"),
        "{stdout}"
    );
    for f in [
        "compare.json",
        "compare.csv",
        "compare.md",
        "F43.svg",
        "F50.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(v["plans"].as_array().unwrap().len(), 2);
    assert_eq!(v["plans"][1]["parameters"], 4);
    // one plan is not a comparison
    let o = myolab().arg("compare").arg(&plan).output().unwrap();
    assert!(!o.status.success());
}
