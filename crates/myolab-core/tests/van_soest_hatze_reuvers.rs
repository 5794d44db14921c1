//! The van Soest-Hatze model against its authors' own simulations (Reuvers & Kistemaker
//! 2025, rat 1, improved-method parameters): every recording of `../shared/data/
//! reuvers-2025-rat-gm/`, driven by its recorded length and its pulse trains, must give the
//! authors' SEE force (their scipy Radau at rtol 1e-6) to within 0.1 % of F_max, RMS over
//! the recording. Skipped, with a message, where the shared folder is absent.

use myolab_core::model::van_soest_hatze::{
    pulse_trains, Tolerance, VanSoestHatze, VanSoestHatzeParams,
};
use std::path::{Path, PathBuf};

fn shared() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/reuvers-2025-rat-gm");
    d.is_dir().then_some(d)
}

fn csv(p: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        if cols.is_empty() {
            cols = vec![Vec::new(); v.len()];
        }
        for (c, x) in cols.iter_mut().zip(v) {
            c.push(x);
        }
    }
    cols
}

/// Rising and falling edges about the signal's mid-range, as the authors' `get_stim`.
fn pulses(t: &[f64], s: &[f64]) -> Vec<(f64, f64)> {
    let (lo, hi) = s
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let th = 0.5 * (lo + hi);
    let mut out = Vec::new();
    let mut on = None;
    for k in 0..t.len() {
        let high = s[k] > th;
        match (high, on) {
            (true, None) => on = Some(t[k]),
            (false, Some(a)) => {
                out.push((a, t[k]));
                on = None;
            }
            _ => {}
        }
    }
    out
}

#[test]
fn every_rat_recording_reproduces_the_authors_simulation() {
    let Some(dir) = shared() else {
        eprintln!("skipped: ../shared/data/reuvers-2025-rat-gm is absent");
        return;
    };
    let text = std::fs::read_to_string(dir.join("authors-model/parameters_IM.json")).unwrap();
    let p: VanSoestHatzeParams = serde_json::from_str(&text).unwrap();
    let m = VanSoestHatze::new(p).unwrap();
    let mut worst = (0.0, String::new());
    let mut count = 0;
    for kind in ["ISOM", "QR", "SR", "SSC"] {
        let mut files: Vec<_> = std::fs::read_dir(dir.join("recordings").join(kind))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for f in files {
            let rec = csv(&f);
            let name = f
                .file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .replace("_OR", "_IM");
            let sim = csv(&dir.join("authors-model/simulations").join(kind).join(name));
            let trains = pulse_trains(&pulses(&rec[0], &rec[2]));
            let got = m
                .simulate(&rec[0], &rec[1], &trains, Tolerance::default())
                .unwrap();
            let rms = (got
                .fsee_n
                .iter()
                .zip(&sim[3])
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                / got.fsee_n.len() as f64)
                .sqrt()
                / p.fmax;
            if rms > worst.0 {
                worst = (rms, f.display().to_string());
            }
            count += 1;
        }
    }
    eprintln!(
        "{count} recordings; worst RMS difference {:.2e} of F_max ({})",
        worst.0, worst.1
    );
    assert_eq!(count, 88);
    assert!(worst.0 < 1e-3, "{worst:?}");
}
