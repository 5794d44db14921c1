//! What a careless or hostile user can do, one test per class (issue "Nothing lost, nothing
//! hangs, nothing silently wrong"; the policies are in docs/reliability.md). Numbers in the
//! test names are the items.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{myolab, repo};

fn run(args: &[&std::ffi::OsStr]) -> Output {
    myolab().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn os(s: &str) -> &std::ffi::OsStr {
    s.as_ref()
}

/// A folder with the Herzog & Leonard plan and its recording side by side (`data/`).
fn herzog_copy(dir: &Path) -> PathBuf {
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::copy(
        repo().join("data/herzog-leonard-2002/figure6-7a.csv"),
        data.join("figure6-7a.csv"),
    )
    .unwrap();
    let plan = std::fs::read_to_string(repo().join("examples/herzog-leonard-2002.toml"))
        .unwrap()
        .replace(
            "../data/herzog-leonard-2002/figure6-7a.csv",
            "data/figure6-7a.csv",
        );
    let p = dir.join("plan.toml");
    std::fs::write(&p, plan).unwrap();
    p
}

fn quick_experiment(dir: &Path) -> PathBuf {
    let p = dir.join("x.toml");
    let text = std::fs::read_to_string(repo().join("examples/stick-insect-isometric.toml"))
        .unwrap()
        .replace("duration_s = 1.6", "duration_s = 0.3");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn item1_no_command_writes_over_what_it_reads_or_two_outputs_to_one_path() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = herzog_copy(tmp.path());
    let data = tmp.path().join("data");
    let before = std::fs::read(data.join("figure6-7a.csv")).unwrap();
    let o = run(&[
        os("validate"),
        plan.as_os_str(),
        os("--out"),
        data.as_os_str(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("figure6-7a.csv") && e.contains("--out"), "{e}");
    assert_eq!(std::fs::read(data.join("figure6-7a.csv")).unwrap(), before);

    let o = run(&[os("fit"), plan.as_os_str(), os("--out"), plan.as_os_str()]);
    assert!(!o.status.success(), "fit --out PLAN accepted");
    assert!(stderr(&o).contains("plan"), "{}", stderr(&o));

    let x = quick_experiment(tmp.path());
    let text = std::fs::read_to_string(&x).unwrap();
    let o = run(&[os("simulate"), x.as_os_str(), os("--out"), x.as_os_str()]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_to_string(&x).unwrap(), text);

    let same = tmp.path().join("t.svg");
    let o = run(&[
        os("simulate"),
        x.as_os_str(),
        os("--out"),
        same.as_os_str(),
        os("--plot"),
        same.as_os_str(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--out and --plot"), "{}", stderr(&o));
    assert!(!same.exists());
}

#[test]
fn item2_a_failing_validate_leaves_the_target_as_it_was() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = herzog_copy(tmp.path());
    let out = tmp.path().join("v");
    let o = run(&[
        os("validate"),
        plan.as_os_str(),
        os("--out"),
        out.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let listing = |d: &Path| {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    };
    let good = listing(&out);
    // the same plan, broken after the fit: a scoring window with no samples
    let broken = tmp.path().join("broken.toml");
    let text = std::fs::read_to_string(&plan).unwrap().replace(
        "[[predict]]\ntrial = \"F50\"\nactivation = { invert = \"F43\" }",
        "[[predict]]\ntrial = \"F50\"\nactivation = { invert = \"F43\" }\nstart_s = 100.0\nend_s = 101.0",
    );
    assert_ne!(text, std::fs::read_to_string(&plan).unwrap());
    std::fs::write(&broken, text).unwrap();
    let o = run(&[
        os("validate"),
        broken.as_os_str(),
        os("--out"),
        out.as_os_str(),
    ]);
    assert!(!o.status.success());
    assert_eq!(listing(&out), good, "a failed run changed the folder");
    // into a new folder: nothing is left behind, not even the folder
    let fresh = tmp.path().join("fresh");
    let o = run(&[
        os("validate"),
        broken.as_os_str(),
        os("--out"),
        fresh.as_os_str(),
    ]);
    assert!(!o.status.success());
    assert!(!fresh.exists());
    let hidden: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            n.starts_with('.').then_some(n)
        })
        .collect();
    assert!(hidden.is_empty(), "temporaries left: {hidden:?}");
    // a folder with someone else's files is never used
    let foreign = tmp.path().join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let o = run(&[
        os("validate"),
        plan.as_os_str(),
        os("--out"),
        foreign.as_os_str(),
    ]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 1);
}

#[test]
fn item3_a_study_folder_refuses_another_study_or_configuration_and_a_second_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s");
    std::fs::create_dir(&out).unwrap();
    // a folder another study claimed (its manifest written as the runner writes it)
    {
        let f = myolab_study::StudyFolder::claim(&out, "bluemel", &serde_json::json!({"seed": 1}))
            .unwrap();
        // while it is held, a second run is refused and says so
        let o = run(&[os("study"), os("perreault"), os("--out"), out.as_os_str()]);
        assert!(!o.status.success());
        assert!(
            stderr(&o).contains("refused, not waited for"),
            "{}",
            stderr(&o)
        );
        drop(f);
    }
    let o = run(&[os("study"), os("perreault"), os("--out"), out.as_os_str()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("holds a `bluemel` study"),
        "{}",
        stderr(&o)
    );
    // the same study with another configuration
    let cfg = tmp.path().join("c.toml");
    std::fs::write(&cfg, "seed = 2\n").unwrap();
    let o = run(&[
        os("study"),
        os("bluemel"),
        os("--config"),
        cfg.as_os_str(),
        os("--out"),
        out.as_os_str(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("another configuration"),
        "{}",
        stderr(&o)
    );
    assert!(!out.join("results.json").exists());
    // a folder with files but no manifest
    let other = tmp.path().join("o");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("fig6.svg"), "x").unwrap();
    let o = run(&[os("study"), os("bluemel"), os("--out"), other.as_os_str()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no study.json"), "{}", stderr(&o));
}

#[test]
fn item4_stale_temporaries_of_killed_runs_are_removed_by_the_next_run() {
    if !Path::new("/proc/self").exists() {
        return; // liveness cannot be told here; nothing is removed (docs/reliability.md)
    }
    let tmp = tempfile::tempdir().unwrap();
    let x = quick_experiment(tmp.path());
    // what a killed run leaves: a pid above the kernel's maximum is never alive
    let stale = tmp.path().join(".trace.csv.4999999.tmp");
    std::fs::write(&stale, vec![b'x'; 1000]).unwrap();
    let out = tmp.path().join("trace.csv");
    let o = run(&[os("simulate"), x.as_os_str(), os("--out"), out.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stale.exists(), "stale temporary kept");
}

#[test]
fn item15_every_output_path_is_checked_before_the_work() {
    let tmp = tempfile::tempdir().unwrap();
    let x = quick_experiment(tmp.path());
    let out = tmp.path().join("trace.csv");
    let o = run(&[
        os("simulate"),
        x.as_os_str(),
        os("--out"),
        out.as_os_str(),
        os("--plot"),
        os("/nonexistent/x.svg"),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("/nonexistent"), "{}", stderr(&o));
    assert!(
        !out.exists(),
        "the CSV was written before the plot path was checked"
    );
}

#[test]
fn item18_a_closed_stdout_ends_quietly() {
    use std::io::Read;
    let mut child = myolab()
        .arg("models")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take()); // the reader goes away, as `head -1` does
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!e.contains("panicked"), "{e}");
    assert!(o.status.success(), "{:?}: {e}", o.status);
}

#[test]
fn item20_read_only_outputs_and_links_are_not_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let x = quick_experiment(tmp.path());
    let ro = tmp.path().join("ro.csv");
    std::fs::write(&ro, "keep").unwrap();
    let mut p = std::fs::metadata(&ro).unwrap().permissions();
    p.set_readonly(true);
    std::fs::set_permissions(&ro, p).unwrap();
    let o = run(&[os("simulate"), x.as_os_str(), os("--out"), ro.as_os_str()]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_to_string(&ro).unwrap(), "keep");
    #[cfg(unix)]
    {
        let target = tmp.path().join("target.csv");
        std::fs::write(&target, "keep").unwrap();
        let link = tmp.path().join("link.csv");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let o = run(&[os("simulate"), x.as_os_str(), os("--out"), link.as_os_str()]);
        assert!(!o.status.success());
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
    }
}

/// A small stick-insect experiment with `edit` applied to its text (pairs of from → to).
fn experiment_with(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(quick_experiment(dir)).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from} not in the experiment");
        text = text.replacen(from, to, 1);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `simulate FILE` must fail, leave no trace file, and say each of `needles`.
fn refused(file: &Path, needles: &[&str]) {
    let out = file.with_extension("csv");
    let o = run(&[
        os("simulate"),
        file.as_os_str(),
        os("--out"),
        out.as_os_str(),
    ]);
    let e = stderr(&o);
    assert!(!o.status.success(), "{}: accepted", file.display());
    for n in needles {
        assert!(e.contains(n), "{}: `{n}` not in: {e}", file.display());
    }
    assert!(!out.exists(), "{}: output written", file.display());
}

#[test]
fn item6_absurd_sizes_are_refused_before_work_with_file_line_and_key() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (i, (edits, key)) in [
        (vec![("duration_s = 0.3", "duration_s = 1e6")], "duration_s"),
        (
            vec![("duration_s = 0.3", "duration_s = 1e16")],
            "duration_s",
        ),
        (
            vec![("duration_s = 0.3", "duration_s = 1e17")],
            "duration_s",
        ),
        (
            vec![("duration_s = 0.3", "duration_s = 1e300")],
            "duration_s",
        ),
        (
            vec![("duration_s = 0.3", "duration_s = 0.3\noutput_rate_hz = 1e9")],
            "output_rate_hz",
        ),
        (vec![("step_s = 0.001", "step_s = 1e-12")], "step_s"),
        (vec![("rate_hz = 100.0", "rate_hz = 1e9")], "rate_hz"),
    ]
    .into_iter()
    .enumerate()
    {
        let f = experiment_with(d, &format!("size{i}.toml"), &edits);
        refused(&f, &["size", key]);
    }
    // a band-limited program of 1e9 Hz or 1e9 s
    for (i, (bw, dur, key)) in [("1e9", "2.0", "bandwidth_hz"), ("5.0", "1e9", "duration_s")]
        .into_iter()
        .enumerate()
    {
        let text = std::fs::read_to_string(repo().join("examples/cat-soleus-perturbation.toml"))
            .unwrap()
            .replace("bandwidth_hz = 5.0", &format!("bandwidth_hz = {bw}"))
            .replace("duration_s = 2.0", &format!("duration_s = {dur}"));
        let f = d.join(format!("band{i}.toml"));
        std::fs::write(&f, text).unwrap();
        refused(&f, &[&format!("band{i}.toml:"), key, "2^24"]);
    }
    // the adaptive integrator's step guard
    let f = experiment_with(
        d,
        "adaptive.toml",
        &[(
            "kind = \"sdirk2\"\nstep_s = 0.001",
            "kind = \"dormand_prince\"\nrtol = 1e-12\natol = 1e-15\nmax_steps = 50",
        )],
    );
    refused(&f, &["adaptive.toml", "more than 50 steps"]);
}

#[test]
fn item7_protocol_expansion_is_bounded_by_the_stimulus_cap() {
    let tmp = tempfile::tempdir().unwrap();
    let text =
        std::fs::read_to_string(repo().join("examples/data/work-loop-protocol.ddf")).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("Stimulus-Train"))
        .expect("the example has a stimulus train")
        .to_string();
    let mut fields: Vec<String> = line.split('\t').map(str::to_string).collect();
    let mut params: Vec<String> = fields[3].split(',').map(|s| s.trim().to_string()).collect();
    params[4] = "1e9".into();
    fields[3] = params.join(", ");
    // without a Stim column, stimuli come from the protocol
    let f = tmp.path().join("cycle.ddf");
    std::fs::write(&f, text.replace(&line, &fields.join("\t"))).unwrap();
    let o = run(&[os("inspect"), f.as_os_str()]);
    let e = stderr(&o);
    assert!(
        !text
            .lines()
            .any(|l| l.starts_with("Sample") && l.contains("\tStim")),
        "the example must take its stimuli from the protocol"
    );
    assert!(!o.status.success());
    assert!(e.contains("cycle.ddf") && e.contains("limit of 1e6"), "{e}");
}

#[test]
fn item8_a_stimulus_file_is_streamed_not_read_whole() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let f = experiment_with(
        tmp.path(),
        "zero.toml",
        &[(
            "kind = \"constant_rate\"\nrate_hz = 100.0\nstart_s = 0.2\nstop_s = 1.2",
            "kind = \"file\"\npath = \"/dev/zero\"",
        )],
    );
    // refused before it is opened (issue 37: only regular files are read); before that
    // rule, the line limit (1 MiB) stopped the read: an error, not 9.7 GB
    refused(&f, &["/dev/zero", "a character device, not a regular file"]);
}

#[test]
fn item9_stimuli_before_the_start_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let f = experiment_with(
        tmp.path(),
        "neg.toml",
        &[(
            "kind = \"constant_rate\"\nrate_hz = 100.0\nstart_s = 0.2\nstop_s = 1.2",
            "kind = \"list\"\ntimes_s = [-0.01, 0.1]",
        )],
    );
    refused(&f, &["neg.toml:", "times_s", "before the start"]);
    let spikes = tmp.path().join("spikes.csv");
    std::fs::write(&spikes, "time_s\n-0.05\n0.1\n").unwrap();
    let f = experiment_with(
        tmp.path(),
        "negfile.toml",
        &[(
            "kind = \"constant_rate\"\nrate_hz = 100.0\nstart_s = 0.2\nstop_s = 1.2",
            "kind = \"file\"\npath = \"spikes.csv\"",
        )],
    );
    refused(&f, &["spikes.csv", "before the start"]);
}

#[test]
fn item10_lengths_outside_the_models_domain_are_refused_and_short_files_warned() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    refused(
        &experiment_with(d, "iso.toml", &[("length_mm = 1.65", "length_mm = -1.0")]),
        &["iso.toml:", "length_mm", "> 0"],
    );
    let work_loop =
        std::fs::read_to_string(repo().join("examples/stick-insect-work-loop.toml")).unwrap();
    let amplitude = work_loop
        .lines()
        .find(|l| l.starts_with("amplitude_mm"))
        .expect("a sine amplitude")
        .to_string();
    let f = d.join("sine.toml");
    std::fs::write(&f, work_loop.replace(&amplitude, "amplitude_mm = 500.0")).unwrap();
    refused(&f, &["sine.toml:", "amplitude_mm"]);
    let ramp = experiment_with(
        d,
        "ramp.toml",
        &[(
            "kind = \"isometric\"\nlength_mm = 1.65",
            "kind = \"length_controlled\"\n[boundary.length]\nkind = \"ramp\"\nstart_mm = 1.65\nend_mm = -5.0\nspeed_mm_per_s = 10.0",
        )],
    );
    refused(&ramp, &["ramp.toml:", "end_mm"]);
    // a length file shorter than the run: the run goes on, with a warning
    let lengths = d.join("lengths.csv");
    std::fs::write(&lengths, "time_s,length_mm\n0,1.65\n0.1,1.66\n").unwrap();
    let f = experiment_with(
        d,
        "short.toml",
        &[(
            "kind = \"isometric\"\nlength_mm = 1.65",
            "kind = \"length_controlled\"\n[boundary.length]\nkind = \"file\"\npath = \"lengths.csv\"",
        )],
    );
    let out = d.join("short.csv");
    let o = run(&[os("simulate"), f.as_os_str(), os("--out"), out.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning") && stderr(&o).contains("ends at 0.1 s"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn item11_truncated_recordings_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let csv = d.join("cut.csv");
    std::fs::write(&csv, "time_s,length_mm,force_N\n0,1,9.04716\n0.001,1,9").unwrap();
    let o = run(&[os("inspect"), csv.as_os_str()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("cut.csv:3") && stderr(&o).contains("cut short"),
        "{}",
        stderr(&o)
    );
    let sto = d.join("cut.sto");
    std::fs::write(
        &sto,
        "x\nversion=1\nnRows=3\nnColumns=2\nendheader\ntime\tforce_N\n0\t1\n0.1\t2\n",
    )
    .unwrap();
    let o = run(&[os("inspect"), sto.as_os_str()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nRows=3"), "{}", stderr(&o));
    let sto = d.join("abc.sto");
    std::fs::write(&sto, "x\nnRows=abc\nendheader\ntime\tforce_N\n0\t1\n").unwrap();
    let o = run(&[os("inspect"), sto.as_os_str()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("abc.sto:2") && stderr(&o).contains("nRows=abc"),
        "{}",
        stderr(&o)
    );
    let ddf = std::fs::read_to_string(repo().join("examples/data/lever-100hz.ddf")).unwrap();
    let cut = d.join("cut.ddf");
    let trimmed = ddf.trim_end_matches(['\n', '\r']);
    std::fs::write(&cut, &trimmed[..trimmed.len() - 2]).unwrap();
    let o = run(&[os("inspect"), cut.as_os_str()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("cut.ddf") && stderr(&o).contains("cut short"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn item12_and_13_inputs_accepted_without_a_word_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let train = "kind = \"constant_rate\"\nrate_hz = 100.0\nstart_s = 0.2\nstop_s = 1.2";
    refused(
        &experiment_with(d, "cv.toml", &[(train, "kind = \"random_interval\"\nrate_hz = 10.0\ncv = 1000.0\nstart_s = 0.0\nstop_s = 0.8\nseed = 1")]),
        &["cv.toml:", "cv", "at most 2"],
    );
    refused(
        &experiment_with(
            d,
            "pulse.toml",
            &[(train, &format!("{train}\npulse_width_s = 0.5"))],
        ),
        &["pulse.toml:", "pulse_width_s", "shortest interval"],
    );
    refused(
        &experiment_with(
            d,
            "gompertz.toml",
            &[(
                "preset = \"stick_insect_E\"",
                "preset = \"stick_insect_E\"\n[model.parameters]\ngompertz_b = -0.2",
            )],
        ),
        &["gompertz.toml:", "gompertz_b"],
    );
    // isotonic against more than F_max: the lever would never yield
    let iso = std::fs::read_to_string(repo().join("examples/stick-insect-isotonic.toml"))
        .unwrap()
        .replace("threshold_force_mn = 40.0", "threshold_force_mn = 4000.0");
    let f = d.join("isotonic.toml");
    std::fs::write(&f, iso).unwrap();
    std::fs::create_dir_all(d.join("data")).unwrap();
    std::fs::copy(
        repo().join("examples/data/burst-spikes.csv"),
        d.join("data/burst-spikes.csv"),
    )
    .unwrap();
    refused(&f, &["isotonic.toml:", "threshold_force_mn", "never yield"]);
    // activation above 1 for the two-element model
    let cat = std::fs::read_to_string(repo().join("examples/cat-soleus-perturbation.toml"))
        .unwrap()
        .replace(
            "kind = \"first_order\"\ntau_act_s = 0.113\ntau_deact_s = 0.142\nscaling = 9.0",
            "kind = \"constant\"\nvalue = 1.5",
        );
    let f = d.join("cat.toml");
    std::fs::write(&f, cat).unwrap();
    refused(&f, &["cat.toml:", "value", "[0, 1]"]);
    // plans: a parameter listed twice, every = 0, an unknown `invert` trial
    let plan = herzog_copy(d);
    let base = std::fs::read_to_string(&plan).unwrap();
    for (i, (from, to, needles)) in [
        (
            "parameter = [",
            "parameter = [\n  { name = \"f_max_n\", positive = true },",
            vec!["listed twice", "f_max_n"],
        ),
        (
            "kind = \"steady\"",
            "kind = \"steady\"\nevery = 0",
            vec!["every"],
        ),
        (
            "activation = { invert = \"F43\" }",
            "activation = { invert = \"F99\" }",
            vec!["`activation`", "F99"],
        ),
    ]
    .into_iter()
    .enumerate()
    {
        assert!(base.contains(from), "{from}");
        let p = d.join(format!("plan{i}.toml"));
        std::fs::write(&p, base.replacen(from, to, 1)).unwrap();
        let out = d.join(format!("v{i}"));
        let o = run(&[os("validate"), p.as_os_str(), os("--out"), out.as_os_str()]);
        let e = stderr(&o);
        assert!(!o.status.success(), "plan{i} accepted");
        // the error names the plan and the line of the key
        let located = format!("plan{i}.toml:");
        assert!(
            e.contains(&located)
                && e.split(&located)
                    .nth(1)
                    .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit())),
            "plan{i}: {e}"
        );
        for n in needles {
            assert!(e.contains(n), "plan{i}: `{n}` not in {e}");
        }
        assert!(!out.exists());
    }
}

#[test]
fn item14_an_empty_recording_is_refused_by_import_and_inspect() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("empty.csv", "time_s,force_N\n"),
        ("labels.sto", "x\nendheader\ntime\tforce_N\n"),
    ] {
        let f = tmp.path().join(name);
        std::fs::write(&f, text).unwrap();
        let out = tmp.path().join(format!("{name}.out.csv"));
        let o = run(&[os("import"), f.as_os_str(), os("--out"), out.as_os_str()]);
        assert!(!o.status.success(), "{name}: import accepted");
        assert!(stderr(&o).contains(name), "{}", stderr(&o));
        assert!(!out.exists(), "{name}: an empty file was written");
        let o = run(&[os("inspect"), f.as_os_str()]);
        assert!(!o.status.success(), "{name}: inspect accepted");
    }
}

#[test]
fn item16_a_byte_order_mark_is_accepted_in_every_text_reader() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("bom.csv");
    std::fs::write(&csv, "\u{feff}time_s,length_mm,force_N\n0,1,2\n0.001,1,3\n").unwrap();
    let o = run(&[os("inspect"), csv.as_os_str(), os("--json")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["samples"], 2);
    let x = quick_experiment(tmp.path());
    let text = std::fs::read_to_string(&x).unwrap();
    std::fs::write(&x, format!("\u{feff}{text}")).unwrap();
    let out = tmp.path().join("t.csv");
    let o = run(&[os("simulate"), x.as_os_str(), os("--out"), out.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn item17_run_time_errors_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    // the paper's improved Euler at 1 ms on the stiff four-element model: the state
    // becomes non-finite (issue 18 item 3); the error must say which experiment
    let f = experiment_with(
        tmp.path(),
        "heun.toml",
        &[("kind = \"sdirk2\"", "kind = \"heun\"")],
    );
    let out = tmp.path().join("heun.csv");
    let o = run(&[os("simulate"), f.as_os_str(), os("--out"), out.as_os_str()]);
    assert!(
        !o.status.success(),
        "heun at 1 ms ran the four-element model"
    );
    assert!(
        stderr(&o).contains("heun.toml") && stderr(&o).contains("non-finite"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn item20_ddf_sample_gaps_and_fractions_are_errors_and_screen_lists_trial_once() {
    let tmp = tempfile::tempdir().unwrap();
    let ddf = std::fs::read_to_string(repo().join("examples/data/lever-100hz.ddf")).unwrap();
    let data_start = ddf.find("\nSample\t").unwrap();
    let (head, data) = ddf.split_at(data_start);
    let mut lines: Vec<String> = data.lines().map(str::to_string).collect();
    // lines[0] is empty, lines[1] the header, lines[2..] rows
    for (name, edit) in [("gap.ddf", "gap"), ("frac.ddf", "frac")] {
        let mut l = lines.clone();
        let row = &mut l[5];
        let (sample, rest) = row.split_once('\t').unwrap();
        let n: f64 = sample.parse().unwrap();
        *row = match edit {
            "gap" => format!("{}\t{rest}", n + 5.0),
            _ => format!("{}\t{rest}", n + 0.5),
        };
        let f = tmp.path().join(name);
        std::fs::write(&f, format!("{head}\n{}\n", l[1..].join("\n"))).unwrap();
        let o = run(&[os("inspect"), f.as_os_str()]);
        assert!(!o.status.success(), "{name} accepted");
        assert!(stderr(&o).contains(name), "{}", stderr(&o));
    }
    lines.clear();
    let o = run(&[os("screen"), os("--help")]);
    let help = String::from_utf8_lossy(&o.stdout);
    assert_eq!(help.matches("--trial ").count(), 1, "{help}");
}

/// Issue 18 item 1: the burst example with its activation scaled up to 40 (the implicit
/// solve used to fail at 0.609 s).
#[test]
fn the_isotonic_burst_example_runs_with_scaling_up_to_40() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("data")).unwrap();
    std::fs::copy(
        repo().join("examples/data/burst-spikes.csv"),
        tmp.path().join("data/burst-spikes.csv"),
    )
    .unwrap();
    let base = std::fs::read_to_string(repo().join("examples/stick-insect-isotonic.toml")).unwrap();
    assert!(base.contains("scaling = 3.4"));
    for scaling in [10, 20, 30, 40] {
        let f = tmp.path().join(format!("burst{scaling}.toml"));
        std::fs::write(
            &f,
            base.replace("scaling = 3.4", &format!("scaling = {scaling}.0")),
        )
        .unwrap();
        let out = tmp.path().join(format!("burst{scaling}.csv"));
        let o = run(&[os("simulate"), f.as_os_str(), os("--out"), out.as_os_str()]);
        assert!(o.status.success(), "scaling {scaling}: {}", stderr(&o));
    }
}

/// Issue 18 item 2: RK4 at 1 ms on the paper's ±8 mm, 5 Hz perturbation is 10.6 N off with no
/// other sign; the run now says so (or refuses with --strict), and the stable default does not.
#[test]
fn an_unresolved_explicit_run_is_warned_about_and_refused_with_strict() {
    let tmp = tempfile::tempdir().unwrap();
    let text =
        std::fs::read_to_string(repo().join("examples/cat-soleus-perturbation.toml")).unwrap();
    assert!(text.contains("step_s = 1e-4"));
    let coarse = tmp.path().join("coarse.toml");
    std::fs::write(&coarse, text.replace("step_s = 1e-4", "step_s = 1e-3")).unwrap();
    let out = tmp.path().join("coarse.csv");
    let o = run(&[
        os("simulate"),
        coarse.as_os_str(),
        os("--out"),
        out.as_os_str(),
    ]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("warning") && stderr(&o).contains("sdirk2"),
        "{}",
        stderr(&o)
    );
    let strict = tmp.path().join("strict.csv");
    let o = run(&[
        os("simulate"),
        coarse.as_os_str(),
        os("--out"),
        strict.as_os_str(),
        os("--strict"),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--strict"),
        "{}",
        stderr(&o)
    );
    assert!(!strict.exists());
    let fine = tmp.path().join("fine.toml");
    std::fs::write(&fine, &text).unwrap();
    let o = run(&[
        os("simulate"),
        fine.as_os_str(),
        os("--out"),
        tmp.path().join("fine.csv").as_os_str(),
        os("--strict"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}
