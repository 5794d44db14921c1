//! Reuvers & Kistemaker's rat medial gastrocnemius (rat 1, `../shared/data/
//! reuvers-2025-rat-gm/`): the lab's files read as written, every recording recognised as
//! the protocol it was, and the lab's own model (van Soest & Bobbert with Hatze's calcium
//! dynamics, their improved-method estimates) predicting every recording as the authors'
//! own simulations do, scored as their accuracy paper scores it. Skipped, with a message,
//! where the shared folder is absent.

use myolab_io::csv_source::ColumnMap;
use myolab_pipeline::muscle::{self, AnyMuscle, Kind};
use std::path::{Path, PathBuf};

fn shared() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/reuvers-2025-rat-gm");
    if d.is_dir() {
        Some(d)
    } else {
        eprintln!("skipped: {} is absent", d.display());
        None
    }
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    v.sort();
    v
}

/// The authors' `parameters_IM.json` pasted into a muscle file, key for key.
fn muscle_file(dir: &Path, out: &Path) -> PathBuf {
    muscle_file_of(dir, out, "IM")
}

/// The authors' `parameters_{method}.json` (IM: improved, TM: traditional) as a muscle file.
fn muscle_file_of(dir: &Path, out: &Path, method: &str) -> PathBuf {
    let text = std::fs::read_to_string(dir.join(format!("authors-model/parameters_{method}.json")))
        .unwrap();
    let v: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text).unwrap();
    let mut s = String::from("[model]\nkind = \"van_soest_hatze\"\n[model.parameters]\n");
    for (k, x) in v {
        s.push_str(&format!("{k} = {x}\n"));
    }
    let p = out.join(format!("rat1-{method}.toml"));
    std::fs::write(&p, s).unwrap();
    p
}

fn force_map() -> ColumnMap {
    let mut map = ColumnMap::default();
    map.columns.insert("force".into(), "fGM [N]".into());
    map
}

/// The mean `rmse_percent_fmax` (of the authors' 15.51 N) of `m`'s predictions of rat 1's
/// recordings in `folder`.
fn mean_score(dir: &Path, folder: &str, m: &AnyMuscle) -> f64 {
    let scores: Vec<f64> = files(&dir.join("recordings").join(folder))
        .iter()
        .map(|f| {
            let r = muscle::read(f, &force_map()).unwrap();
            muscle::predict_any(m, &r, Some(15.51))
                .unwrap()
                .lab
                .unwrap()
                .rmse_percent_fmax
        })
        .collect();
    scores.iter().sum::<f64>() / scores.len() as f64
}

fn csv_column(p: &Path, col: usize) -> Vec<f64> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn the_lab_files_need_one_choice_and_every_protocol_is_recognised() {
    let Some(dir) = shared() else { return };
    let one = dir.join("recordings/ISOM/GMe1_ISOM05_OR.csv");
    // two force channels: refused, naming both and how to choose
    let e = muscle::read(&one, &ColumnMap::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`fGM [N]`") && e.contains("`fGL [N]`") && e.contains("--column force="),
        "{e}"
    );
    for (folder, kind) in [
        ("ISOM", Kind::Tetanus),
        ("QR", Kind::QuickRelease),
        ("SR", Kind::Ramp),
        ("SSC", Kind::WorkLoop),
    ] {
        for f in files(&dir.join("recordings").join(folder)) {
            let r = muscle::read(&f, &force_map()).unwrap();
            assert_eq!(r.kind, kind, "{}", f.display());
            // the stimulator's volts read as pulses with their ends
            assert_eq!(r.stimulus_ends_s.len(), r.stimuli_s.len());
            assert!(r.stimuli_s.len() >= 3);
        }
    }
}

/// Every recording of one folder (`QR`, `SR`, `ISOM`, `SSC`) predicted with the authors'
/// improved-method estimates: each within 0.1 % of F_max (RMS over the recording) of the
/// authors' own simulation, and the folder's mean `rmse_percent_fmax` (of 15.51 N, over the
/// accuracy paper's windows) equal to their published figure `table` to its digits.
fn predicts_as_its_authors(folder: &str, table: f64, count: usize) {
    let Some(dir) = shared() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let m = AnyMuscle::load(&muscle_file(&dir, tmp.path())).unwrap();
    let fmax = m.fmax_n();
    let mut scores = Vec::new();
    for f in files(&dir.join("recordings").join(folder)) {
        let r = muscle::read(&f, &force_map()).unwrap();
        let p = muscle::predict_any(&m, &r, Some(15.51)).unwrap();
        let name = f
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .replace("_OR", "_IM");
        let theirs = csv_column(
            &dir.join("authors-model/simulations")
                .join(folder)
                .join(name),
            3,
        );
        let rms = (p
            .predicted_force_n
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / theirs.len() as f64)
            .sqrt();
        assert!(
            rms < 1e-3 * fmax,
            "{}: {rms} N from the authors' Fsee",
            f.display()
        );
        scores.push(p.lab.unwrap().rmse_percent_fmax);
    }
    assert_eq!(scores.len(), count);
    let mean = scores.iter().sum::<f64>() / scores.len() as f64;
    eprintln!(
        "{folder}: {} recordings, {mean:.2} % of F_max (published {table})",
        scores.len()
    );
    assert!(
        (mean - table).abs() < 0.051,
        "{folder}: {mean} against {table}"
    );
}

#[test]
fn the_labs_model_predicts_the_quick_releases_as_its_authors() {
    predicts_as_its_authors("QR", 3.3, 11);
}

#[test]
fn the_labs_model_predicts_the_step_ramps_as_its_authors() {
    predicts_as_its_authors("SR", 2.8, 11);
}

#[test]
fn the_labs_model_predicts_the_isometric_trials_as_its_authors() {
    predicts_as_its_authors("ISOM", 5.4, 12);
}

#[test]
fn the_labs_model_predicts_the_stretch_shortening_cycles_as_its_authors() {
    predicts_as_its_authors("SSC", 5.4, 54);
}

#[test]
fn a_muscle_file_of_the_labs_model_names_a_missing_or_unknown_key() {
    let Some(dir) = shared() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(muscle_file(&dir, tmp.path())).unwrap();
    let p = tmp.path().join("bad.toml");
    std::fs::write(&p, good.replace("slopfac", "slopefac")).unwrap();
    let e = AnyMuscle::load(&p).unwrap_err().to_string();
    assert!(e.contains("slopefac") && e.contains("bad.toml"), "{e}");
    let without: String = good
        .lines()
        .filter(|l| !l.starts_with("kCa"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&p, without).unwrap();
    let e = AnyMuscle::load(&p).unwrap_err().to_string();
    assert!(e.contains("kCa"), "{e}");
    std::fs::write(&p, good.replace("n = 2.0", "n = 3.0")).unwrap();
    let e = AnyMuscle::load(&p).unwrap_err().to_string();
    assert!(e.contains("`n` = 3") && e.contains("parabola"), "{e}");
}

/// `characterize --model van_soest_hatze` on rat 1's isometric, quick-release and step-ramp
/// recordings, then every recording predicted from that muscle: at least as well as the
/// authors' own estimates predict them (their table: QR 3.3, SR 2.8, ISOM 5.4, SSC 5.4 % of
/// F_max; the SSCs were never fitted, by them or here).
#[test]
fn characterized_on_its_own_recordings_the_labs_model_predicts_the_held_out_cycles_as_well_as_the_authors(
) {
    use myolab_pipeline::characterize::van_soest_hatze as vsh;
    let Some(dir) = shared() else { return };
    let mut train = Vec::new();
    for folder in ["ISOM", "QR", "SR"] {
        for f in files(&dir.join("recordings").join(folder)) {
            train.push(muscle::read(&f, &force_map()).unwrap());
        }
    }
    let c = vsh::characterize(&train, &[], 0.0, None).unwrap();
    assert!(c.problems.is_empty(), "{:?}", c.problems);
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("fitted.toml");
    std::fs::write(&file, vsh::muscle_file_text(&c, "test")).unwrap();
    let m = AnyMuscle::load(&file).unwrap();
    for (folder, published) in [("QR", 3.3), ("SR", 2.8), ("ISOM", 5.4), ("SSC", 5.4)] {
        let mean = mean_score(&dir, folder, &m);
        eprintln!("{folder}: {mean:.2} % of F_max (the authors' estimates: {published})");
        assert!(
            mean <= published,
            "{folder}: {mean} against the authors' {published}"
        );
    }
    // the estimates beside the authors' (improved method): within 10 % where the recordings
    // determine them the same way (F_max, the SEE's slack length, the calcium time constants)
    let p = c.parameters;
    for (name, got, theirs) in [
        ("fmax", p.fmax, 15.51),
        ("lsee0", p.lsee0, 0.02881),
        ("tact", p.tact, 0.05515),
        ("tdeact", p.tdeact, 0.02709),
    ] {
        assert!(
            (got / theirs - 1.0).abs() < 0.1,
            "{name}: {got} against {theirs}"
        );
    }
}

/// Both of the authors' estimates compared by `compare --recordings` on every recording: the
/// improved method's row of their table (whose simulations are shared) and the traditional
/// method's (whose are not: myolab's predictions alone give it), to the table's digits.
#[test]
fn compare_puts_both_of_the_authors_estimates_side_by_side_and_gives_both_rows_of_their_table() {
    use myolab_pipeline::compare_muscles::compare_muscles;
    let Some(dir) = shared() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let muscles = [
        muscle_file_of(&dir, tmp.path(), "IM"),
        muscle_file_of(&dir, tmp.path(), "TM"),
    ];
    let recordings: Vec<PathBuf> = ["ISOM", "QR", "SR", "SSC"]
        .iter()
        .flat_map(|f| files(&dir.join("recordings").join(f)))
        .collect();
    let c = compare_muscles(&muscles, &recordings, &force_map(), Some(15.51)).unwrap();
    // mean ± SD per kind, improved then traditional (Reuvers & Kistemaker's table)
    let table = [
        (Kind::QuickRelease, [(3.3, 1.5), (5.6, 3.4)]),
        (Kind::Ramp, [(2.8, 0.9), (5.6, 0.8)]),
        (Kind::Tetanus, [(5.4, 3.0), (6.8, 3.2)]),
        (Kind::WorkLoop, [(5.4, 3.1), (6.2, 3.0)]),
    ];
    for (kind, rows) in table {
        let k = c.summary.iter().find(|s| s.kind == kind).unwrap();
        for (j, (mean, sd)) in rows.iter().enumerate() {
            eprintln!(
                "{kind:?} {}: {:.2} ± {:.2} (published {mean} ± {sd})",
                c.models[j], k.mean[j], k.sd[j]
            );
            assert!(
                (k.mean[j] - mean).abs() < 0.1,
                "{kind:?} method {j}: {} against {mean}",
                k.mean[j]
            );
            assert!(
                (k.sd[j] - sd).abs() < 0.1,
                "{kind:?} method {j}: SD {} against {sd}",
                k.sd[j]
            );
        }
    }
    assert!(c.markdown().contains("| work_loop | 54 |"));
}

/// Issue 31's "done when", in the library: the default characterize (the two-element model
/// from the cat-soleus preset, every start the data's) on rat 1's ISOM, QR and SR recordings
/// is accepted (no fit problem; two recordings it reproduces poorly are warnings) and
/// predicts the held-out stretch-shortening cycles at or below the authors' 5.4 % of F_max
/// (measured 4.13 %). Its other kinds are not at the authors' (ISOM 5.57, QR 6.74, SR 3.70
/// against 5.4, 3.3, 2.8: docs/characterize.md), so they are printed, not asserted. About
/// 4 minutes on 2 cores.
#[test]
fn the_default_characterize_predicts_the_held_out_cycles_at_or_below_the_authors_error() {
    use myolab_pipeline::characterize::{characterize, Options};
    let Some(dir) = shared() else { return };
    let mut train = Vec::new();
    for folder in ["ISOM", "QR", "SR"] {
        for f in files(&dir.join("recordings").join(folder)) {
            train.push(muscle::read(&f, &force_map()).unwrap());
        }
    }
    let c = characterize(&train, &Options::default()).unwrap();
    assert!(c.report.problems.is_empty(), "{:?}", c.report.problems);
    let m = AnyMuscle::Characterized(c.muscle);
    for (folder, published) in [("QR", 3.3), ("SR", 2.8), ("ISOM", 5.4), ("SSC", 5.4)] {
        let mean = mean_score(&dir, folder, &m);
        eprintln!("{folder}: {mean:.2} % of F_max (the authors' estimates: {published})");
        if folder == "SSC" {
            assert!(
                mean <= published,
                "SSC: {mean} against the authors' {published}"
            );
        }
    }
}
