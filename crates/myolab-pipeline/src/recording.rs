//! A recording read whole, as `myolab import` would write it: the same columns, names and
//! units, held in memory (the Python package's `read_recording`).

use crate::error::Result;
use myolab_io::csv_source::ColumnMap;
use myolab_io::open::{import_column_names, maybe_unused, read_recording, sample_rate_hz};
use myolab_io::recording::{Format, ProtocolStep};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// A recording's columns in physical units, with what its header says.
#[derive(Debug, Clone, Serialize)]
pub struct Imported {
    pub format: Format,
    /// `time_s`, then each kept channel by role and unit (`length_mm`, `force_mN`, …), as
    /// `import` names them.
    pub columns: Vec<String>,
    /// One vector per column, time first.
    #[serde(skip)]
    pub data: Vec<Vec<f64>>,
    /// Stimulus times (s) from one channel (`Stim` where present) or the protocol.
    pub stimulus_times_s: Vec<f64>,
    /// As `inspect` gives it: the header's, else the mean over the samples.
    pub sample_rate_hz: Option<f64>,
    pub protocol: Vec<ProtocolStep>,
    pub metadata: BTreeMap<String, String>,
    pub warnings: Vec<String>,
}

/// Read `path` (any format the readers take) with the column map `map`; channels without
/// role or unit that are all zero are left out unless `all_channels`, as `import` does.
pub fn import(path: &Path, map: &ColumnMap, all_channels: bool) -> Result<Imported> {
    let rec = read_recording(path, map)?;
    let mut channels = Vec::new();
    let mut data = vec![rec.time_s.clone()];
    for (c, values) in rec.header.channels.iter().zip(&rec.data) {
        if !all_channels && maybe_unused(c) && values.iter().all(|&v| v == 0.0) {
            continue;
        }
        channels.push(c.clone());
        data.push(values.clone());
    }
    Ok(Imported {
        format: rec.header.format,
        columns: import_column_names(&channels),
        data,
        stimulus_times_s: rec.stimulus_times_s,
        sample_rate_hz: match (rec.time_s.first(), rec.time_s.last()) {
            (Some(&a), Some(&b)) => {
                sample_rate_hz(rec.header.sample_rate_hz, a, b, rec.time_s.len() as u64)
            }
            _ => rec.header.sample_rate_hz,
        },
        protocol: rec.header.protocol,
        metadata: rec.header.metadata,
        warnings: rec.header.warnings,
    })
}

/// The factor that converts a force in `unit` to newtons, the two-element model's unit (a
/// unit is a conversion, not an error); `None` for a unit that is not a force myolab knows.
pub fn newtons_per(unit: &str) -> Option<f64> {
    match unit {
        "N" => Some(1.0),
        "mN" => Some(1e-3),
        _ => None,
    }
}
