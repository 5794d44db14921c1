//! Plans whose fit windows were recorded under an isotonic (servo) lever (`[[fit.window]]
//! isotonic = { threshold_force_n = F }`): the model is simulated against the lever and its
//! length compared with the recorded length. The truth is simulated here by
//! `myolab_core::simulate` directly, ten times finer than the plan integrates, so the lever's
//! holding, yielding and return are not the fit's own code grading itself.

use myolab_core::activation::{StimulusActivation, StimulusDynamics};
use myolab_core::boundary::{Boundary, ServoLever};
use myolab_core::integrate::Rk4;
use myolab_core::model::{presets, MuscleModel, TwoElement, TwoElementParams};
use myolab_core::simulate::{simulate, Protocol};
use myolab_pipeline::plan::plan_dir;
use myolab_pipeline::validate::{load_plan, validate, ModelSource};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::path::{Path, PathBuf};

const RATE_HZ: f64 = 2000.0;
const FORCE_NOISE_N: f64 = 0.02;
const LENGTH_NOISE_MM: f64 = 0.005;

/// The cat-soleus preset with F_max 20 N (preset 25) and v_max 6 l_opt/s (preset 4.65),
/// driven through a first-order activation (12 and 40 ms, active state 4 ms, delay 3 ms); the
/// recordings' zero of length 65 mm of muscle-tendon length.
fn truth() -> (TwoElement, StimulusActivation, f64) {
    let p = TwoElementParams {
        f_max_n: 20.0,
        v_max_lopt_per_s: 6.0,
        ..presets::cat_soleus()
    };
    let act = StimulusActivation::new(
        StimulusDynamics::FirstOrder {
            tau_act_s: 0.012,
            tau_deact_s: 0.04,
        },
        0.003,
        0.004,
    )
    .unwrap();
    (TwoElement::new(p).unwrap(), act, 65.0)
}

/// A 0.6 s recording at 2 kHz of `model` held by `boundary` under a 100 Hz train of 30
/// stimuli from 0.05 s, with noise of SD `force_noise_n` on force and `length_noise_mm` on
/// length, as a CSV in `dir`.
fn record<const N: usize, M: MuscleModel<N>>(
    dir: &Path,
    name: &str,
    model: &M,
    act: &StimulusActivation,
    offset_mm: f64,
    boundary: &Boundary,
    (force_noise_n, length_noise_mm, seed): (f64, f64, u64),
) -> PathBuf {
    let stimuli: Vec<f64> = (0..30).map(|k| 0.05 + k as f64 / 100.0).collect();
    let signal = act.signal(&stimuli).unwrap();
    let sim = simulate(
        model,
        &mut Rk4::new(1e-5).unwrap(),
        &Protocol {
            activation: &signal,
            excitation: None,
            boundary,
            duration_s: 0.6,
            output_rate_hz: RATE_HZ,
        },
    )
    .unwrap();
    let t = sim.trace.column("time_s").unwrap();
    let l = sim.trace.column("length_mm").unwrap();
    let (_, f) = sim.trace.column_starting("force_").unwrap();
    let to_n = model.force_unit().in_newtons();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (fn_, ln) = (
        Normal::new(0.0, force_noise_n).unwrap(),
        Normal::new(0.0, length_noise_mm).unwrap(),
    );
    let ks: Vec<usize> = stimuli
        .iter()
        .map(|s| (s * RATE_HZ).round() as usize)
        .collect();
    let mut s = String::from("time (s),length (mm),force (N),stimulus\n");
    for k in 0..t.len() {
        s.push_str(&format!(
            "{:.6},{:.6},{:.6},{}\n",
            t[k],
            l[k] - offset_mm + ln.sample(&mut rng),
            to_n * f[k] + fn_.sample(&mut rng),
            u8::from(ks.contains(&k))
        ));
    }
    let p = dir.join(format!("{name}.csv"));
    std::fs::write(&p, s).unwrap();
    p
}

/// An isometric tetanus at the zero of length and tetani against the lever at 4 and 10 N
/// (a fifth and a half of F_max: the muscle shortens at two speeds), and at 7 N (held out
/// of the fit, predicted). The isometric one has no
/// length noise: under length control a lever's length follows its command, and the noise
/// of a length channel would pass through the stiff tendon into that window's force (about
/// 35 N/mm; docs/validation.md), which is not what this test is about.
fn recordings(dir: &Path) -> Vec<(String, PathBuf, Option<f64>)> {
    let (m, act, offset) = truth();
    let mut out = vec![(
        "isometric".to_string(),
        record(
            dir,
            "isometric",
            &m,
            &act,
            offset,
            &Boundary::isometric(offset).unwrap(),
            (FORCE_NOISE_N, 0.0, 1),
        ),
        None,
    )];
    for (seed, load) in [(2, 4.0), (3, 10.0), (4, 7.0)] {
        let name = format!("isotonic-{load}N");
        let lever = Boundary::Isotonic(ServoLever::new(offset, load).unwrap());
        let p = record(
            dir,
            &name,
            &m,
            &act,
            offset,
            &lever,
            (FORCE_NOISE_N, LENGTH_NOISE_MM, seed),
        );
        out.push((name, p, Some(load)));
    }
    out
}

/// A plan fitting F_max and v_max (from the preset's 25 N and 4.65 l_opt/s) to the
/// isometric tetanus (force) and the isotonic ones (length, weighted by the ratio of the
/// noises so that every residual counts alike), the activation fixed at the truth.
fn plan(dir: &Path, files: &[(String, PathBuf, Option<f64>)], isotonic: &str) -> PathBuf {
    let mut text = String::from(
        "[model]\nkind = \"two_element\"\n[recordings]\nlength_offset_mm = 65.0\nsmoothing_s = 0.01\n\
         [activation]\nkind = \"first_order\"\ntau_act_s = 0.012\ntau_deact_s = 0.04\npulse_width_s = 0.004\nemd_s = 0.003\n",
    );
    for (name, f, _) in files {
        text.push_str(&format!(
            "[[trial]]\nname = \"{name}\"\nfile = {:?}\n",
            f.display().to_string()
        ));
    }
    text.push_str(
        "[fit]\nparameter = [\n  { name = \"f_max_n\", positive = true },\n  { name = \"v_max_lopt_per_s\", positive = true },\n]\n",
    );
    let weight = FORCE_NOISE_N / LENGTH_NOISE_MM;
    let lever = |load: f64| {
        format!(
            "isotonic = {{ {} }}\n",
            isotonic.replace("LOAD", &load.to_string())
        )
    };
    // the 7 N trial is held out of the fit
    for (name, _, load) in files.iter().filter(|f| f.2 != Some(7.0)) {
        text.push_str(&format!(
            "[[fit.window]]\ntrial = \"{name}\"\nstart_s = 0.0\nend_s = 0.6\nkind = \"trace\"\nactivation = {{ fit = \"first_order\" }}\n"
        ));
        if let Some(load) = load {
            text.push_str(&format!("weight = {weight}\n{}", lever(*load)));
        }
    }
    for (name, _, load) in files {
        text.push_str(&format!(
            "[[predict]]\ntrial = \"{name}\"\nactivation = {{ fit = \"first_order\" }}\n{}",
            load.map_or(String::new(), lever)
        ));
    }
    let p = dir.join("isotonic.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn isotonic_windows_recover_the_shortening_speed_from_the_lever_s_length() {
    let dir = tempfile::tempdir().unwrap();
    let files = recordings(dir.path());
    let path = plan(dir.path(), &files, "threshold_force_n = LOAD");
    let run = fit_and_check(
        &path,
        ("isotonic-4N", "isotonic-10N", 0.5),
        &[("f_max_n", 20.0), ("v_max_lopt_per_s", 6.0)],
        (FORCE_NOISE_N, LENGTH_NOISE_MM),
    );
    // the isotonic trials predicted against their lever, the 7 N one the fit never saw:
    // their shortening at the length channel's noise, their force (the lever's) at the
    // force channel's; the isometric one scored on force
    for t in &run.validation.trials {
        eprintln!(
            "{}: {} percent RMS {:.3} %, RMSE {} N, {:?} mm",
            t.name, t.compared, t.percent_rms, t.rmse_n, t.rmse_mm
        );
        assert!(t.rmse_n < 1.1 * FORCE_NOISE_N, "{}: {} N", t.name, t.rmse_n);
        if t.name == "isometric" {
            assert_eq!((t.compared, t.rmse_mm), ("force_n", None));
        } else {
            assert_eq!(t.compared, "shortening_mm");
            let mm = t.rmse_mm.unwrap();
            assert!(mm < 1.1 * LENGTH_NOISE_MM, "{}: {mm} mm", t.name);
        }
    }
    let p = run
        .predictions
        .iter()
        .find(|p| p.trial == "isotonic-7N")
        .unwrap();
    assert_eq!(p.length_mm.as_ref().map(Vec::len), Some(p.force_n.len()));
    assert!(run.predictions[0].length_mm.is_none());
}

/// Fit the plan at `path` and check it: the muscle shortens more under the `light` trial's
/// load than under the `heavy` one's, by more than `least` mm; each estimate within 3 SE of
/// its truth; each window's RMS residual within 10 % of its noise (force in N, length in mm:
/// `noise`); both isotonic windows named as such.
fn fit_and_check(
    path: &Path,
    (light, heavy, least): (&str, &str, f64),
    truths: &[(&str, f64)],
    (force_noise, length_noise): (f64, f64),
) -> myolab_pipeline::validate::ValidationRun {
    let (plan, _) = load_plan(path).unwrap();
    let (data, _) = plan.load_trials(&plan_dir(path)).unwrap();
    let shortening = |name: &str| {
        let d = &data[name];
        d.smooth_length_mm[0]
            - d.smooth_length_mm
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min)
    };
    let (l, h) = (shortening(light), shortening(heavy));
    eprintln!("shortening: {l:.3} mm in {light}, {h:.3} mm in {heavy}");
    assert!(l > h && h > least, "{l} {h}");
    let run = validate(&plan, path, &data, ModelSource::Plan, false).unwrap();
    let report = run.validation.fit.as_ref().unwrap();
    assert!(report.converged && report.problems.is_empty(), "{report:?}");
    for &(name, truth) in truths {
        let e = report.estimates.iter().find(|e| e.name == name).unwrap();
        let z = (e.value - truth) / e.std_error;
        eprintln!(
            "{name}: {} ± {} (truth {truth}, start {}, z = {z:.2})",
            e.value, e.std_error, e.initial
        );
        assert!(z.abs() < 3.0, "{name}: z = {z}");
    }
    for w in &report.windows {
        eprintln!("{}: RMS residual {}", w.window, w.rmse_n);
        let noise = if w.window.ends_with(myolab_pipeline::plan::ISOTONIC_WINDOW) {
            length_noise
        } else {
            force_noise
        };
        assert!(
            (w.rmse_n / noise - 1.0).abs() < 0.1,
            "{}: {}",
            w.window,
            w.rmse_n
        );
    }
    let isotonic = report
        .windows
        .iter()
        .filter(|w| w.window.contains("isotonic"));
    assert_eq!(isotonic.count(), 2);
    run
}

#[test]
fn an_isotonic_threshold_may_be_given_in_mn_and_is_refused_where_it_does_not_apply() {
    let dir = tempfile::tempdir().unwrap();
    let files = recordings(dir.path());
    // in mN: the same fit as in N
    let fit_with = |isotonic: &str| {
        let path = plan(dir.path(), &files, isotonic);
        let (plan, _) = load_plan(&path).unwrap();
        let (data, _) = plan.load_trials(&plan_dir(&path)).unwrap();
        validate(&plan, &path, &data, ModelSource::Plan, false)
            .map(|r| r.validation.fit.unwrap().estimates[1].value)
            .map_err(|e| {
                let text = std::fs::read_to_string(&path).unwrap();
                myolab_pipeline::locate(&path, &text, e).to_string()
            })
    };
    let n = fit_with("threshold_force_n = LOAD").unwrap();
    let mn = fit_with("threshold_force_mn = LOAD000").unwrap();
    assert!((n - mn).abs() < 1e-9 * n, "{n} {mn}");
    for (isotonic, says) in [
        (
            "threshold_force_n = LOAD, threshold_force_mn = LOAD000",
            "[fit.window.1] `isotonic`: give exactly one of `threshold_force_n` and `threshold_force_mn`",
        ),
        (
            "threshold_force_n = -LOAD",
            "[fit.window.1] `isotonic`: threshold -4 N: must be finite and positive",
        ),
    ] {
        let e = fit_with(isotonic).unwrap_err();
        assert!(e.contains(says), "{says}\n  got: {e}");
        assert!(e.contains(".toml:"), "located: {e}");
    }
    // a steady window is compared with the steady state under length control
    let path = plan(dir.path(), &files, "threshold_force_n = LOAD");
    let text = std::fs::read_to_string(&path).unwrap();
    let steady = text.replacen(
        "trial = \"isotonic-4N\"\nstart_s = 0.0\nend_s = 0.6\nkind = \"trace\"\nactivation = { fit = \"first_order\" }",
        "trial = \"isotonic-4N\"\nstart_s = 0.0\nend_s = 0.6\nkind = \"steady\"\nactivation = 1.0",
        1,
    );
    assert_ne!(steady, text);
    std::fs::write(&path, &steady).unwrap();
    let (plan, _) = load_plan(&path).unwrap();
    let (data, _) = plan.load_trials(&plan_dir(&path)).unwrap();
    let e = validate(&plan, &path, &data, ModelSource::Plan, false).unwrap_err();
    let e = myolab_pipeline::locate(&path, &steady, e).to_string();
    assert!(
        e.contains("[fit.window.1] `isotonic`: applies to kind = \"trace\" windows"),
        "{e}"
    );
}

#[test]
fn the_four_element_model_is_fitted_to_isotonic_recordings_too() {
    // Blümel et al.'s muscle against their lever: stick-insect muscle A (massless) with
    // F_max 80 mN and a v_max scale of 55 mm/s (preset 100 mN and 40 mm/s), low-pass
    // activation (τ 40 ms, active state 5 ms, delay 3 ms); an isometric tetanus at the CE's
    // optimum and tetani against 20 and 40 mN; 0.5 mN and 0.5 µm of noise
    use myolab_fit::trace::TraceModel;
    let mut p = presets::stick_insect('A').unwrap();
    p.f_max_mn = 80.0;
    p.v_max_scale_mm_per_s = 55.0;
    let offset = p.optimal_ce_length_mm().unwrap();
    let m: myolab_core::model::FourElementMassless = TraceModel::build(p).unwrap();
    let act =
        StimulusActivation::new(StimulusDynamics::LowPass { tau_s: 0.04 }, 0.003, 0.005).unwrap();
    let (force_noise, length_noise) = (5e-4, 5e-4);
    let dir = tempfile::tempdir().unwrap();
    let iso = record(
        dir.path(),
        "isometric",
        &m,
        &act,
        offset,
        &Boundary::isometric(offset).unwrap(),
        (force_noise, 0.0, 11),
    );
    let mut text = format!(
        "[model]\nkind = \"four_element_massless\"\n[recordings]\nlength_offset_mm = {offset}\nsmoothing_s = 0.01\n\
         [activation]\nkind = \"low_pass\"\ntau_s = 0.04\npulse_width_s = 0.005\nemd_s = 0.003\n\
         [[trial]]\nname = \"isometric\"\nfile = {:?}\n",
        iso.display().to_string()
    );
    for (seed, load_mn) in [(12, 20.0), (13, 40.0)] {
        // the lever's threshold in the model's unit (mN)
        let lever = Boundary::Isotonic(ServoLever::new(offset, load_mn).unwrap());
        let f = record(
            dir.path(),
            &format!("isotonic-{load_mn}mN"),
            &m,
            &act,
            offset,
            &lever,
            (force_noise, length_noise, seed),
        );
        text.push_str(&format!(
            "[[trial]]\nname = \"isotonic-{load_mn}mN\"\nfile = {:?}\n",
            f.display().to_string()
        ));
    }
    text.push_str(
        "[fit]\nparameter = [\n  { name = \"f_max_mn\", positive = true },\n  { name = \"v_max_scale_mm_per_s\", positive = true },\n]\n\
         [[fit.window]]\ntrial = \"isometric\"\nstart_s = 0.0\nend_s = 0.6\nkind = \"trace\"\nactivation = { fit = \"low_pass\" }\n",
    );
    for load_mn in [20.0, 40.0] {
        text.push_str(&format!(
            "[[fit.window]]\ntrial = \"isotonic-{load_mn}mN\"\nstart_s = 0.0\nend_s = 0.6\nkind = \"trace\"\nactivation = {{ fit = \"low_pass\" }}\nweight = {}\nisotonic = {{ threshold_force_mn = {load_mn} }}\n",
            force_noise / length_noise
        ));
    }
    text.push_str("[[predict]]\ntrial = \"isometric\"\nactivation = { fit = \"low_pass\" }\n");
    for load_mn in [20.0, 40.0] {
        text.push_str(&format!(
            "[[predict]]\ntrial = \"isotonic-{load_mn}mN\"\nactivation = {{ fit = \"low_pass\" }}\nisotonic = {{ threshold_force_mn = {load_mn} }}\n"
        ));
    }
    let path = dir.path().join("plan.toml");
    std::fs::write(&path, text).unwrap();
    let run = fit_and_check(
        &path,
        ("isotonic-20mN", "isotonic-40mN", 20.0 * length_noise),
        &[("f_max_mn", 80.0), ("v_max_scale_mm_per_s", 55.0)],
        (force_noise, length_noise),
    );
    for t in &run.validation.trials[1..] {
        let mm = t.rmse_mm.unwrap();
        eprintln!(
            "{}: shortening RMSE {mm} mm, {:.2} %",
            t.name, t.percent_rms
        );
        assert!(mm < 1.1 * length_noise, "{}: {mm} mm", t.name);
    }
}

#[test]
fn characterize_recognises_isotonic_recordings_and_fits_them_against_their_lever() {
    // the same recordings read as a lab's files: the tetani against 4 and 10 N are
    // recognised as isotonic (set length and threshold read from each), characterized
    // beside the isometric tetanus from the cat-soleus preset with nothing given, and the
    // 7 N one, which the fit never saw, predicted against its lever
    use myolab_io::csv_source::ColumnMap;
    use myolab_pipeline::characterize::{characterize, Options};
    use myolab_pipeline::muscle::{predict, read, Kind};
    let dir = tempfile::tempdir().unwrap();
    let files = recordings(dir.path());
    let load = |name: &str| {
        let f = files.iter().find(|f| f.0 == name).unwrap();
        read(&f.1, &ColumnMap::default()).unwrap()
    };
    let recs = vec![load("isometric"), load("isotonic-4N"), load("isotonic-10N")];
    let kinds: Vec<Kind> = recs.iter().map(|r| r.kind).collect();
    assert_eq!(kinds, [Kind::Tetanus, Kind::Isotonic, Kind::Isotonic]);
    for (r, load_n) in recs[1..].iter().zip([4.0, 10.0]) {
        let lever = r.lever.unwrap();
        eprintln!("{}: {lever:?}", r.path.display());
        // the threshold as the force's median above rest over the movement: the load less
        // the relaxed muscle's pull at rest (the capacity floor, 0.01·F_max = 0.2 N); the
        // set length as the length's mean over the 100 rest samples
        let (m, _, _) = truth();
        let rest_n = m.params().force_capacity_floor * m.params().f_max_n;
        assert!(
            (lever.threshold_n - (load_n - rest_n)).abs() < 0.01,
            "{lever:?}"
        );
        assert!(
            lever.set_length_mm.abs() < 3.0 * LENGTH_NOISE_MM / 10.0,
            "{lever:?}"
        );
        let ratio = lever.weight_n_per_mm / (FORCE_NOISE_N / LENGTH_NOISE_MM);
        assert!((0.8..1.25).contains(&ratio), "{lever:?}");
    }
    let c = characterize(
        &recs,
        &Options {
            slow_activation: false,
            ..Options::default()
        },
    )
    .unwrap();
    for s in &c.stages {
        eprintln!("stage {} {:?}: {}", s.name, s.parameters, s.rmse_n);
    }
    // every value the three determine, within 2 SE: F_max, v_max, the activation's four,
    // and the preset's curvature and tendon strain, which the truth keeps
    let (m, act, _) = truth();
    let mut truths = vec![
        ("f_max_n", 20.0),
        ("v_max_lopt_per_s", 6.0),
        ("fv_curvature", m.params().fv_curvature),
        ("tendon_strain_at_fmax", m.params().tendon_strain_at_fmax),
    ];
    for n in act.names() {
        truths.push((n, act.get(n).unwrap()));
    }
    assert_eq!(truths.len(), c.report.estimates.len());
    for e in &c.report.estimates {
        let truth = truths.iter().find(|t| t.0 == e.name).unwrap().1;
        let z = (e.value - truth) / e.std_error;
        eprintln!(
            "{} {} ± {} (truth {truth}, z = {z:.2})",
            e.name, e.value, e.std_error
        );
        assert!(z.abs() <= 2.0, "{}: z = {z}", e.name);
    }
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    // each recording reproduced at its noise: the isotonic ones' shortening and force
    for r in &c.recordings {
        eprintln!("{}: {} N, {:?} mm", r.file, r.rmse_n, r.rmse_mm);
        assert!(
            r.rmse_n < 1.15 * FORCE_NOISE_N,
            "{}: {} N",
            r.file,
            r.rmse_n
        );
        if r.kind == Kind::Isotonic {
            assert_eq!(r.compared, "shortening_mm");
            let mm = r.rmse_mm.unwrap();
            assert!(mm < 1.1 * LENGTH_NOISE_MM, "{}: {mm} mm", r.file);
        }
    }
    // the held-out 7 N tetanus, predicted against its lever from its own stimulus
    let held_out = load("isotonic-7N");
    assert_eq!(held_out.kind, Kind::Isotonic);
    let p = predict(&c.muscle, &held_out).unwrap();
    eprintln!(
        "7 N: shortening RMSE {} mm ({} % RMS), force RMSE {} N",
        p.rmse, p.percent_rms, p.rmse_force_n
    );
    assert_eq!(p.compared, "shortening_mm");
    assert!(p.rmse < 1.1 * LENGTH_NOISE_MM, "{} mm", p.rmse);
    assert!(p.rmse_force_n < 1.1 * FORCE_NOISE_N, "{} N", p.rmse_force_n);
    assert_eq!(
        p.predicted_length_mm.as_ref().map(Vec::len),
        Some(p.samples)
    );
}

/// The isotonic example of `examples/characterize/` (the README's tour): the muscle of the
/// other examples (this file's truth) in a 100 Hz tetanus against 7 N on the servo lever.
fn write_isotonic_example(dir: &Path) -> PathBuf {
    let (m, act, offset) = truth();
    let lever = Boundary::Isotonic(ServoLever::new(offset, 7.0).unwrap());
    record(
        dir,
        "isotonic-7N",
        &m,
        &act,
        offset,
        &lever,
        (FORCE_NOISE_N, LENGTH_NOISE_MM, 21),
    )
}

#[test]
fn the_shipped_isotonic_example_is_what_the_generator_writes() {
    // to rewrite it: MYOLAB_WRITE_EXAMPLES=1 cargo test -p myolab-pipeline --test isotonic shipped
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/characterize");
    if std::env::var_os("MYOLAB_WRITE_EXAMPLES").is_some() {
        write_isotonic_example(&shipped);
    }
    let dir = tempfile::tempdir().unwrap();
    let want = std::fs::read_to_string(write_isotonic_example(dir.path())).unwrap();
    let got = std::fs::read_to_string(shipped.join("isotonic-7N.csv")).unwrap();
    assert!(
        want == got,
        "examples/characterize/isotonic-7N.csv differs from the generator's"
    );
}
