//! Muscle files of kind `van_soest_hatze`: van Soest & Bobbert's Hill model with Hatze's
//! calcium dynamics ([`myolab_core::model::van_soest_hatze`]), with a lab's own estimates,
//! and its predictions driven as its authors drive it (Reuvers & Kistemaker 2025,
//! `helpers.py`).
//!
//! A file is complete with
//!
//! ```toml
//! [model]
//! kind = "van_soest_hatze"
//! [model.parameters]     # the authors' keys and SI values, as parameters_IM.json holds them
//! fmax = 15.51
//! lce_opt = 0.01372
//! b_act = [5.17, 0.596, 0.0]
//! # … every key of VanSoestHatzeParams
//! ```
//!
//! and may add `length_offset_mm` (default 0: the recordings' length is the muscle-tendon
//! length) and `[integration]` tolerances (`rtol`, `atol`, `max_step_s`). Unknown and
//! missing keys are errors naming the key and its line.
//!
//! Prediction: the recording's length plus the offset, in metres, is the muscle-tendon
//! length (linear between samples); each pulse train is one block of stimulation from its
//! first pulse's start to its last pulse's end (a pulse's end is where the stimulus channel
//! falls below its threshold; where a file records no ends, a protocol's or a description's
//! stimuli, each pulse is taken as half the median interval between pulses wide, a lone one as [`crate::muscle::ASSUMED_PULSE_WIDTH_S`]); the state starts at
//! rest, γ = γ₀, the CE in force equilibrium at the first sample's length.

use crate::error::{Error, Result};
use crate::muscle::MuscleRecording;
use myolab_core::model::van_soest_hatze::{
    Simulated, Tolerance, VanSoestHatze, VanSoestHatzeParams,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The kind, as in a muscle file's `[model] kind`.
pub const KIND: &str = "van_soest_hatze";

/// A muscle of this kind: the model, the length offset and the integration.
#[derive(Debug, Clone)]
pub struct Muscle {
    pub model: VanSoestHatze,
    pub length_offset_mm: f64,
    pub tolerance: Tolerance,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    model: ModelTable,
    #[serde(default)]
    length_offset_mm: f64,
    #[serde(default)]
    integration: Option<Integration>,
    /// The report `characterize --model van_soest_hatze` writes (read, not used).
    #[serde(default)]
    #[allow(dead_code)]
    characterize: Option<toml::Value>,
    /// The reader options ([`crate::muscle::stored_reader`] reads them).
    #[serde(default)]
    #[allow(dead_code)]
    recordings: Option<myolab_io::csv_source::ColumnMap>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelTable {
    #[allow(dead_code)] // read to choose this loader; checked by it
    kind: String,
    parameters: VanSoestHatzeParams,
}

/// `[integration]`: RODAS3's tolerances ([`Tolerance`]; defaults rtol 1e-7, atol 1e-9,
/// 1 ms).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Integration {
    rtol: f64,
    atol: f64,
    max_step_s: f64,
}

/// Read a muscle file of kind `van_soest_hatze`.
pub fn load(path: &Path) -> Result<Muscle> {
    let bad = |problem: String| Error::Fitted {
        path: path.to_path_buf(),
        problem,
    };
    let (f, _): (File, _) = crate::text::load_toml(path)?;
    let model = VanSoestHatze::new(f.model.parameters)
        .map_err(|e| bad(format!("[model.parameters] {e}")))?;
    if !f.length_offset_mm.is_finite() {
        return Err(bad(format!(
            "length_offset_mm = {}: must be finite",
            f.length_offset_mm
        )));
    }
    let tolerance = match f.integration {
        None => Tolerance::default(),
        Some(i) => {
            for (k, v) in [
                ("rtol", i.rtol),
                ("atol", i.atol),
                ("max_step_s", i.max_step_s),
            ] {
                if !(v.is_normal() && v > 0.0) {
                    return Err(bad(format!(
                        "[integration] {k} = {v}: must be finite and > 0"
                    )));
                }
            }
            Tolerance {
                rtol: i.rtol,
                atol: i.atol,
                max_step_s: i.max_step_s,
            }
        }
    };
    Ok(Muscle {
        model,
        length_offset_mm: f.length_offset_mm,
        tolerance,
    })
}

/// The muscle driven by the recording's length and pulse trains: the SEE force (N) per
/// sample, and the state.
pub fn simulate(m: &Muscle, r: &MuscleRecording) -> Result<Simulated> {
    let lmtc: Vec<f64> = r
        .length_mm
        .iter()
        .map(|l| (l + m.length_offset_mm) * 1e-3)
        .collect();
    m.model
        .simulate(&r.time_s, &lmtc, &r.trains(), m.tolerance)
        .map_err(|e| Error::input(&r.path, format!("prediction: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::{reader_for, with_reader, AnyMuscle};
    use myolab_io::csv_source::ColumnMap;

    fn example() -> String {
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/van-soest-hatze/rat1-IM.toml"),
        )
        .unwrap()
    }

    #[test]
    fn the_shipped_file_loads_with_the_authors_values() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.toml");
        std::fs::write(&p, example()).unwrap();
        let m = load(&p).unwrap();
        assert_eq!(*m.model.params(), VanSoestHatzeParams::RAT1_IMPROVED);
        assert_eq!(m.length_offset_mm, 0.0);
        assert_eq!(m.tolerance, Tolerance::default());
    }

    #[test]
    fn reader_options_kept_in_the_file_are_applied_unless_the_command_line_gives_its_own() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.toml");
        let mut map = ColumnMap::default();
        map.columns.insert("force".into(), "fGM [N]".into());
        map.gear_ratio = Some(2.0);
        std::fs::write(&p, with_reader(example(), &map)).unwrap();
        // still a loadable muscle file of its kind
        assert!(matches!(
            AnyMuscle::load(&p).unwrap(),
            AnyMuscle::VanSoestHatze(_)
        ));
        let (used, note) = reader_for(&p, ColumnMap::default()).unwrap();
        assert_eq!(used, map);
        assert!(note.unwrap().contains("fGM [N]"));
        let mut other = ColumnMap::default();
        other.gear_ratio = Some(3.0);
        let (used, note) = reader_for(&p, other.clone()).unwrap();
        assert_eq!(used, other);
        assert!(note.unwrap().contains("read otherwise"));
        // a file without the table: the command line's, and no note
        std::fs::write(&p, example()).unwrap();
        assert_eq!(reader_for(&p, other.clone()).unwrap(), (other, None));
        // and a map that changes nothing adds no table
        assert_eq!(with_reader(example(), &ColumnMap::default()), example());
    }
}
