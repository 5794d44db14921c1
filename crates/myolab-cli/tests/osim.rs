//! `myolab osim` from the reference `.osim` files alone (properties read from the file,
//! OpenSim's defaults for the rest, OpenSim's initialisation) against OpenSim 4.6's own
//! trajectories, to 1e-6 of the max isometric force (1e-3 N).

mod common;
use common::{myolab, repo};

fn reference(name: &str) -> std::path::PathBuf {
    repo()
        .join("crates/myolab-core/tests/reference/opensim")
        .join(name)
}

fn read_csv(path: &std::path::Path, column: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = head.iter().position(|h| *h == column).unwrap();
    lines
        .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
        .collect()
}

const ISOSTEP: &str = "0:0.05,0.1:0.05,0.11:1,0.6:1,0.61:0.05,1:0.05";

#[test]
fn every_reference_model_reproduces_opensim_from_its_osim_file() {
    let dir = tempfile::tempdir().unwrap();
    for (stem, sine, excitation) in [
        ("thelen_isostep", false, ISOSTEP),
        ("thelen_sine", true, "0.5"),
        ("thelen_sine_pennated", true, "0.5"),
        ("millard_isostep", false, ISOSTEP),
        ("millard_sine", true, "0.5"),
        ("millard_sine_pennated", true, "0.5"),
        ("degroote_isostep", false, ISOSTEP),
        ("degroote_sine", true, "0.5"),
        ("degroote_sine_pennated", true, "0.5"),
    ] {
        let out = dir.path().join(format!("{stem}.csv"));
        let osim = reference(&format!("opensim_{stem}.osim"));
        let mut cmd = myolab();
        cmd.arg("osim")
            .arg(&osim)
            .args(["--length", "0.3", "--excitation", excitation, "--out"])
            .arg(&out);
        if sine {
            cmd.args(["--amplitude", "0.02", "--frequency", "1"]);
        }
        let o = cmd.output().unwrap();
        assert!(
            o.status.success(),
            "{stem}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let got = read_csv(&out, "tendon_force_N");
        let want = read_csv(&reference(&format!("opensim_{stem}.csv")), "tendon_force");
        assert_eq!(got.len(), want.len(), "{stem}");
        let worst = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (g - w).abs())
            .fold(0.0, f64::max);
        eprintln!("{stem}: max |tendon force − OpenSim| = {worst:e} N");
        assert!(worst < 1e-3, "{stem}: {worst} N");
    }
}

#[test]
fn names_the_muscles_to_choose_from_and_refuses_a_bad_excitation() {
    let dir = tempfile::tempdir().unwrap();
    let two = dir.path().join("two.osim");
    let one = std::fs::read_to_string(reference("opensim_millard_isostep.osim")).unwrap();
    let body = &one[one.find("<Millard2012EquilibriumMuscle").unwrap()
        ..one.find("</Millard2012EquilibriumMuscle>").unwrap()
            + "</Millard2012EquilibriumMuscle>".len()];
    std::fs::write(
        &two,
        format!(
            "<Model>{body}{}</Model>",
            body.replace("name=\"muscle\"", "name=\"other\"")
        ),
    )
    .unwrap();
    let out = dir.path().join("o.csv");
    let o = myolab()
        .args(["osim"])
        .arg(&two)
        .args(["--excitation", "0.5", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && err.contains("two.osim")
            && err.contains("2 muscles: name one (muscle (Millard2012EquilibriumMuscle), other"),
        "{err}"
    );
    let o = myolab()
        .args(["osim"])
        .arg(&two)
        .args(["--muscle", "other", "--excitation", "0:0.1,0.2:2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("item 2 (`0.2:2`): excitation 2 is outside [0, 1]"),
        "{err}"
    );
    assert!(!out.exists());
    // the named one runs, at the default length (optimal fibre, slack tendon)
    let v = common::run_json([
        "osim".as_ref(),
        two.as_os_str(),
        "--muscle".as_ref(),
        "other".as_ref(),
        "--excitation".as_ref(),
        "0.2".as_ref(),
        "--duration".as_ref(),
        "0.1".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "--json".as_ref(),
    ]);
    assert_eq!(v["muscle"], "other");
    assert!((v["mtu_length_m"].as_f64().unwrap() - 0.3).abs() < 1e-15);
    assert_eq!(v["samples"], 101);
}

/// Issue 37 item 3: the limits every simulation has, before anything is read or allocated,
/// each refused with its option and value, none a panic, an abort or an endless run.
#[test]
fn osim_refuses_what_no_muscle_can_run_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let osim = reference("opensim_thelen_sine.osim");
    let refused = |args: &[&str], model: &std::path::Path, says: &str| {
        let o = myolab()
            .arg("osim")
            .arg(model)
            .args(["--excitation", "0.5"])
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            matches!(o.status.code(), Some(c) if c != 0 && c != 101),
            "{args:?}: {err}"
        );
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}");
    };
    refused(
        &["--duration", "1e300"],
        &osim,
        "duration 1e300: gives more than 1e7 output samples",
    );
    refused(
        &["--duration", "1e7"],
        &osim,
        "more than 1e7 output samples",
    );
    refused(
        &["--rate", "1e300"],
        &osim,
        "rate 1e300: is above the limit of 1e6 Hz",
    );
    refused(
        &["--amplitude", "0.01", "--frequency", "1e12"],
        &osim,
        "above half the output rate",
    );
    refused(&["--length", "0"], &osim, "must stay above 0 m");
    refused(
        &["--length", "0.01", "--amplitude", "0.02"],
        &osim,
        "must stay above 0 m",
    );
    refused(
        &["--length", "1e300"],
        &osim,
        "more than 3 times the muscle's own",
    );
    #[cfg(unix)]
    {
        refused(
            &[],
            std::path::Path::new("/dev/zero"),
            "a character device, not a regular file",
        );
        // --out onto a device: refused, and the device stays one
        let o = myolab()
            .arg("osim")
            .arg(&osim)
            .args(["--excitation", "0.5", "--out", "/dev/null"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains("not a regular file"),
            "{err}"
        );
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
    }
}
