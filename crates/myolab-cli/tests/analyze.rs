//! `myolab analyze` end to end on lever files laid out as a real Aurora DMC 5.x lever writes
//! them (generated here, not copied from anywhere): ten analogue/output channels, an
//! analogue stimulus monitor (`AI2`, unit TTL) beside the digital `Stim` column, unused
//! inputs without units, and the all-zero end-of-file marker row. Expected values are
//! computed by hand from the generating formulas.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

mod common;
use common::myolab;

const FS: f64 = 10_000.0;

/// A real-layout `.ddf` (`myolab_io::ddf::write_lever_file`): `rows` samples of position
/// (mm), force (mN) and stimulus, then the end-of-file marker.
fn ddf(path: &Path, protocol: &str, rows: usize, sample: impl Fn(usize) -> (f64, f64, f64)) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    myolab_io::ddf::write_lever_file(
        &mut f,
        FS,
        protocol,
        (0..rows).map(|k| {
            let (x, force, stim) = sample(k);
            (x, force, stim > 0.5)
        }),
    )
    .unwrap();
}

const WORK_LOOP_PROTOCOL: &str = "0.000000\tStimulus-Train\tStimulator\t.012, 300, 0.2, 4, 28\t\n0.000000\tSine Wave\tLength Out\t28, 0.5, 6\t\n0.110000\tStop\t\t\t";

/// Stimulus pulses of the work-loop protocol as the lever's Stim channel shows them: two
/// samples (0.2 ms) from one sample after each protocol time.
fn work_loop_pulse(k: usize) -> bool {
    (0..6).any(|c| {
        (0..4).any(|p| {
            let start =
                ((0.012 + p as f64 / 300.0 + c as f64 / 28.0) * FS - 1e-6).ceil() as usize + 1;
            k == start || k == start + 1
        })
    })
}

/// Position −6 + 0.5 sin(2π·28 t) mm for 6 cycles, force 200 + 50 cos(2π·28 t) mN.
fn work_loop(path: &Path) {
    let rows = 3000;
    ddf(path, WORK_LOOP_PROTOCOL, rows, |k| {
        let t = k as f64 / FS;
        let ph = 2.0 * PI * 28.0 * t.min(6.0 / 28.0);
        (
            -6.0 + 0.5 * ph.sin(),
            200.0 + 50.0 * ph.cos(),
            if work_loop_pulse(k) { 1.0 } else { 0.0 },
        )
    });
}

fn json(args: &[&std::ffi::OsStr]) -> serde_json::Value {
    let o = myolab().args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn os(s: &str) -> &std::ffi::OsStr {
    s.as_ref()
}

#[test]
fn the_reader_on_a_real_layout_file_counts_each_pulse_once_and_drops_the_end_marker() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("wl.ddf");
    work_loop(&f);
    let v = json(&[os("inspect"), f.as_os_str(), os("--json")]);
    assert_eq!(
        v["samples"], 3000,
        "the end-of-file marker row was read as a sample"
    );
    assert_eq!(
        v["stimulus_count"], 24,
        "six trains of four, each pulse once"
    );
    let roles: Vec<(String, String)> = v["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["name"].as_str().unwrap().into(),
                c["role"].as_str().unwrap().into(),
            )
        })
        .collect();
    assert!(roles.contains(&("AI2".into(), "other".into())), "{roles:?}");
    assert!(
        roles.contains(&("Stim".into(), "stimulus".into())),
        "{roles:?}"
    );
    let force = v["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "AI1")
        .unwrap();
    assert!(force["min"].as_f64().unwrap() > 149.0, "{force}");
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert_eq!(
        warnings
            .iter()
            .filter(|w| w.contains("without a unit"))
            .count(),
        1,
        "{warnings:?}"
    );
    assert!(
        warnings.iter().any(|w| w.contains("end-of-file marker")),
        "{warnings:?}"
    );
    // the protocol, expanded, gives the Stim channel's pulses to within two samples (the
    // lever's one-sample lag, and pulse times between samples)
    let rec = myolab_io::open::read_recording(&f, &Default::default()).unwrap();
    let from_protocol = myolab_io::recording::protocol_stimulus_times(&rec.header.protocol, 0.3)
        .unwrap()
        .times_s;
    assert_eq!(from_protocol.len(), rec.stimulus_times_s.len());
    for (p, s) in from_protocol.iter().zip(&rec.stimulus_times_s) {
        assert!((s - p).abs() < 2.0 / FS, "protocol {p} vs Stim {s}");
    }
    assert!((rec.stimulus_times_s[0] - 0.0121).abs() < 1e-9);
}

#[test]
fn workloop_work_and_power_are_the_hand_computed_ones() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("wl.ddf");
    work_loop(&f);
    let out = tmp.path().join("out");
    let v = json(&[
        os("analyze"),
        os("workloop"),
        f.as_os_str(),
        os("--cycles"),
        os("p2p"),
        os("--keep"),
        os("2:4"),
        os("--json"),
        os("--out"),
        out.as_os_str(),
    ]);
    assert_eq!(v["file"], "wl.ddf");
    assert_eq!(v["cycle_frequency_hz"], 28.0);
    let cycles = v["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 3);
    // −∮F dL = −π·A·B = −π·0.5 mm·50 mN; net power = work × 28 Hz
    let work = -PI * 0.5 * 50.0 * 1e-6;
    for c in cycles {
        let w = c["work_J"].as_f64().unwrap();
        let p = c["net_power_W"].as_f64().unwrap();
        assert!((w - work).abs() < 2e-3 * work.abs(), "{c}");
        assert!((p - work * 28.0).abs() < 1e-2 * (work * 28.0).abs(), "{c}");
    }
    let trace = std::fs::read_to_string(out.join("wl.ddf.csv")).unwrap();
    assert!(trace.starts_with("time_s,position_mm,force_mN,stimulus,cycle,velocity_m_per_s,filtered_velocity_m_per_s,power_W,percent_of_cycle\n"));
    assert!(out.join("summary.csv").exists() && out.join("summary.md").exists());
    // the loops show their direction of travel: four arrowheads per kept cycle
    let plots = tmp.path().join("plots");
    json(&[
        os("analyze"),
        os("workloop"),
        f.as_os_str(),
        os("--cycles"),
        os("p2p"),
        os("--keep"),
        os("2:4"),
        os("--json"),
        os("--plot"),
        plots.as_os_str(),
    ]);
    let svgs: Vec<String> = std::fs::read_dir(&plots)
        .unwrap()
        .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
        .collect();
    assert!(
        svgs.iter()
            .any(|s| s.matches(r#"class="arrow""#).count() == 12
                && s.contains("direction of travel")),
        "no loop figure with 12 arrows"
    );
    // the gear ratio scales force up and position down: work is unchanged
    let g = json(&[
        os("analyze"),
        os("workloop"),
        f.as_os_str(),
        os("--cycles"),
        os("p2p"),
        os("--keep"),
        os("2:4"),
        os("--gear-ratio"),
        os("2"),
        os("--json"),
    ]);
    let w2 = g["cycles"][0]["work_J"].as_f64().unwrap();
    assert!(
        (w2 - cycles[0]["work_J"].as_f64().unwrap()).abs() < 1e-12,
        "{w2}"
    );
    // a negative gear ratio gets the domain error 0 gets, not the parser's "unexpected
    // argument" (issue 35)
    for g in ["-2", "0"] {
        let o = myolab()
            .args([
                os("analyze"),
                os("workloop"),
                f.as_os_str(),
                os("--gear-ratio"),
                os(g),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(&format!("gear ratio {g}: must be finite and > 0")),
            "{g}: {err}"
        );
    }
}

#[test]
fn a_batch_is_sorted_by_name_summarised_and_time_corrected() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("trials");
    std::fs::create_dir(&dir).unwrap();
    for name in ["02_b.ddf", "01_a.ddf", "03_c.ddf"] {
        work_loop(&dir.join(name));
    }
    let v = json(&[
        os("analyze"),
        os("workloop"),
        dir.as_os_str(),
        os("--cycles"),
        os("p2p"),
        os("--keep"),
        os("2:4"),
        os("--time-correct"),
        os("--json"),
    ]);
    let files: Vec<&str> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["file"].as_str().unwrap())
        .collect();
    assert_eq!(files, ["01_a.ddf", "02_b.ddf", "03_c.ddf"]);
    let s = v["summary"].as_array().unwrap();
    assert_eq!(s.len(), 3);
    // identical trials: no drift to remove
    for r in s {
        let (w, c) = (
            r["mean_work_J"].as_f64().unwrap(),
            r["time_corrected_work_J"].as_f64().unwrap(),
        );
        assert!((w - c).abs() < 1e-15, "{r}");
    }
}

#[test]
fn a_twitch_has_hand_computed_kinetics_in_workloopr_time() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("twitch.ddf");
    // baseline 224 mN, stimulus at sample 1001 (two samples), a linear rise of 2 mN per
    // sample to 424 mN at sample 1101, a fall of 1 mN per sample back to 224 at sample 1301
    ddf(
        &f,
        "0.000000\tStimulus-Twitch\tStimulator\t.1,.2\t\n0.400000\tStop\t\t\t",
        4000,
        |k| {
            let force = match k {
                0..=1001 => 224.0,
                1002..=1101 => 224.0 + 2.0 * (k - 1001) as f64,
                1102..=1301 => 424.0 - (k - 1101) as f64,
                _ => 224.0,
            };
            (-6.0, force, if k == 1001 || k == 1002 { 1.0 } else { 0.0 })
        },
    );
    let v = json(&[os("analyze"), os("isometric"), f.as_os_str(), os("--json")]);
    let close = |key: &str, want: f64| {
        let got = v[key].as_f64().unwrap();
        assert!((got - want).abs() < 1e-9, "{key}: {got} vs {want}");
    };
    // workloopR's time base: sample k at (k + 1)/fs
    close("stimulus_time_s", 1002.0 / FS);
    close("stimulus_force_mN", 224.0);
    close("peak_time_s", 1102.0 / FS);
    close("peak_force_mN", 424.0);
    close("time_to_peak_s", 100.0 / FS);
    // 10 %: 244 mN, first sample above is 1012 (246); 90 %: 404, first above 1092 (406)
    let r = &v["rising"];
    assert_eq!(r[0]["percent"], 10.0);
    assert!(
        (r[0]["time_s"].as_f64().unwrap() - 1013.0 / FS).abs() < 1e-9,
        "{r}"
    );
    assert!(
        (r[1]["force_mN"].as_f64().unwrap() - 406.0).abs() < 1e-9,
        "{r}"
    );
    assert!(
        (r[1]["time_s"].as_f64().unwrap() - 1093.0 / FS).abs() < 1e-9,
        "{r}"
    );
    // relaxing 90 %: last above 404 is 1120 (405); 50 %: last above 324 is 1200 (325)
    let x = &v["relaxing"];
    assert!(
        (x[0]["force_mN"].as_f64().unwrap() - 405.0).abs() < 1e-9,
        "{x}"
    );
    assert!(
        (x[1]["time_s"].as_f64().unwrap() - 1201.0 / FS).abs() < 1e-9,
        "{x}"
    );
    close("half_relaxation_s", 99.0 / FS);
    // the figure marks the stimulus, the peak and the four set points at their force
    let plots = tmp.path().join("plots");
    json(&[
        os("analyze"),
        os("isometric"),
        f.as_os_str(),
        os("--json"),
        os("--plot"),
        plots.as_os_str(),
    ]);
    let svg = std::fs::read_to_string(plots.join("twitch.ddf.svg")).unwrap();
    assert_eq!(svg.matches(r#"class="marker""#).count(), 6);
    assert!(svg.contains("stimulus, peak, rising 10/90 %, relaxing 90/50 %"));
}

#[test]
fn analyses_refuse_what_they_cannot_do_with_a_located_message() {
    let tmp = tempfile::tempdir().unwrap();
    let twitch = tmp.path().join("twitch.ddf");
    ddf(
        &twitch,
        "0.000000\tStimulus-Twitch\tStimulator\t.1,.2\t\n0.400000\tStop\t\t\t",
        2000,
        |k| {
            (
                -6.0,
                224.0 + if (1001..1100).contains(&k) { 50.0 } else { 0.0 },
                if k == 1001 { 1.0 } else { 0.0 },
            )
        },
    );
    let o = myolab()
        .args([os("analyze"), os("workloop"), twitch.as_os_str()])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains("twitch.ddf") && e.contains("looks like an isometric recording"),
        "{e}"
    );
    let wl = tmp.path().join("wl.ddf");
    work_loop(&wl);
    let o = myolab()
        .args([
            os("analyze"),
            os("workloop"),
            wl.as_os_str(),
            os("--keep"),
            os("9:12"),
        ])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("cycle 9 does not exist"),
        "{e}"
    );
    let o = myolab()
        .args([
            os("analyze"),
            os("isometric"),
            twitch.as_os_str(),
            os("--rising"),
            os("0,50"),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    // no stimulus channel
    let csv: PathBuf = tmp.path().join("nostim.csv");
    std::fs::write(
        &csv,
        "time_s,length_mm,force_mN\n0,1,2\n0.001,1,3\n0.002,1,2\n",
    )
    .unwrap();
    let o = myolab()
        .args([os("analyze"), os("isometric"), csv.as_os_str()])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("nostim.csv") && e.contains("stimulus"),
        "{e}"
    );
}

#[test]
fn import_of_a_real_layout_file_names_one_stimulus_and_leaves_unused_channels_out() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("wl.ddf");
    work_loop(&f);
    let out = tmp.path().join("wl.csv");
    let v = json(&[
        os("import"),
        f.as_os_str(),
        os("--out"),
        out.as_os_str(),
        os("--json"),
    ]);
    let cols: Vec<&str> = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(
        cols.iter().filter(|c| c.starts_with("stimulus")).count(),
        1,
        "{cols:?}"
    );
    assert!(
        !cols
            .iter()
            .any(|c| c.starts_with("ai3") || c.starts_with("ai7")),
        "{cols:?}"
    );
    assert!(
        cols.contains(&"ai2"),
        "the analogue monitor keeps its name: {cols:?}"
    );
    let all = tmp.path().join("all.csv");
    let v = json(&[
        os("import"),
        f.as_os_str(),
        os("--out"),
        all.as_os_str(),
        os("--all-channels"),
        os("--json"),
    ]);
    assert_eq!(v["columns"].as_array().unwrap().len(), cols.len() + 5);
    // options that do not apply to a .ddf are refused, not ignored
    for opt in [
        ["--unit", "force=N"],
        ["--column", "force=AI1"],
        ["--trial", "3"],
    ] {
        let o = myolab()
            .args([
                os("import"),
                f.as_os_str(),
                os("--out"),
                tmp.path().join("x.csv").as_os_str(),
                os(opt[0]),
                os(opt[1]),
            ])
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && e.contains("apply to CSV files"),
            "{opt:?}: {e}"
        );
    }
    // the gear ratio applies to every reader: force × 2, length ÷ 2
    let g = tmp.path().join("g.csv");
    json(&[
        os("import"),
        f.as_os_str(),
        os("--out"),
        g.as_os_str(),
        os("--gear-ratio"),
        os("2"),
        os("--json"),
    ]);
    let first_row = |p: &Path| -> Vec<f64> {
        let text = std::fs::read_to_string(p).unwrap();
        let line = text
            .lines()
            .find(|l| l.starts_with("0.0001,"))
            .unwrap()
            .to_string();
        line.split(',').map(|x| x.parse().unwrap()).collect()
    };
    let (a, b) = (first_row(&out), first_row(&g));
    let i_force = cols.iter().position(|c| *c == "force_mN").unwrap();
    let i_len = cols.iter().position(|c| *c == "length_mm").unwrap();
    assert!(
        (b[i_force] - 2.0 * a[i_force]).abs() < 1e-9 && (b[i_len] - a[i_len] / 2.0).abs() < 1e-9
    );
}

#[test]
fn plot_draws_length_force_and_stimuli_with_units_and_names() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("wl.ddf");
    work_loop(&f);
    let svg = tmp.path().join("wl.svg");
    let o = myolab()
        .args([os("plot"), f.as_os_str(), os("--out"), svg.as_os_str()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    for want in [
        "force (mN)",
        "length (mm)",
        "time (s)",
        "wl.ddf",
        "stimulus",
    ] {
        assert!(text.contains(want), "{want} not in the figure");
    }
    // and the figure is not written over its recording
    let o = myolab()
        .args([os("plot"), f.as_os_str(), os("--out"), f.as_os_str()])
        .output()
        .unwrap();
    assert!(!o.status.success());
}
