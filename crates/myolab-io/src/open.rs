//! Opening any recording: format detection, and the streaming operations behind
//! `myolab inspect` and `myolab import`.

use crate::atomic::write_atomic;
use crate::csv_source::{ColumnMap, CsvSource};
use crate::ddf::DdfSource;
use crate::recording::ChannelInfo;
use crate::recording::{
    protocol_stimulus_times, EdgeDetector, Format, Header, Recording, Role, RowSource,
};
use crate::sto::{write_sto_header, StoSource};
use crate::IoError;
use serde::Serialize;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// Detect the format: by content first (`DMCv…` → DDF, a header ended by `endheader` →
/// storage), then by extension (`.ddf`, `.sto`, `.mot`), else CSV.
pub fn detect(path: &Path) -> Result<Format, IoError> {
    let mut head = [0u8; 4096];
    let n = crate::input::open_regular(path)?
        .read(&mut head)
        .map_err(|e| IoError::io(path, e))?;
    let text = String::from_utf8_lossy(&head[..n]);
    let text = text.trim_start_matches('\u{feff}');
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    Ok(
        if text.starts_with("DMCv") || ext.as_deref() == Some("ddf") {
            Format::AuroraDdf
        } else if text.lines().any(|l| l.trim() == "endheader")
            || matches!(ext.as_deref(), Some("sto" | "mot"))
        {
            Format::OpensimStorage
        } else {
            Format::Csv
        },
    )
}

/// Open a recording of any format as a stream. The column map applies to CSV files.
pub fn open(path: &Path, map: &ColumnMap) -> Result<Box<dyn RowSource>, IoError> {
    let format = detect(path)?;
    let reader = BufReader::with_capacity(1 << 16, crate::input::open_regular(path)?);
    open_reader(reader, path, format, map)
}

/// As [`open`], from any buffered reader (`path` names it in messages).
pub fn open_reader<R: BufRead + 'static>(
    reader: R,
    path: &Path,
    format: Format,
    map: &ColumnMap,
) -> Result<Box<dyn RowSource>, IoError> {
    if format != Format::Csv && map.selects_columns() {
        // options that do not apply are refused, never silently ignored
        return Err(IoError::Content {
            path: path.into(),
            what: format!(
                "trial, column and unit selections (--trial, --column, --unit, --columns) apply to CSV files; this is {}, whose channels and units come from the file",
                match format {
                    Format::AuroraDdf => "an Aurora .ddf file",
                    _ => "an OpenSim storage file",
                }
            ),
        });
    }
    let source: Box<dyn RowSource> = match format {
        Format::AuroraDdf => Box::new(DdfSource::new(reader, path)?),
        Format::OpensimStorage => Box::new(StoSource::new(reader, path)?),
        Format::Csv => Box::new(CsvSource::new(reader, path, map)?),
    };
    Corrected::wrap(source, map)
}

/// The gear ratio and position sign of a [`ColumnMap`], applied to any source: force
/// channels × G, length channels ÷ G (and × −1 when inverted), stated in the header's
/// metadata. The one place these corrections are made.
struct Corrected {
    inner: Box<dyn RowSource>,
    header: Header,
    factors: Vec<f64>,
}

impl Corrected {
    fn wrap(inner: Box<dyn RowSource>, map: &ColumnMap) -> Result<Box<dyn RowSource>, IoError> {
        let g = map.gear_ratio.unwrap_or(1.0);
        if !(g.is_finite() && g > 0.0) {
            return Err(IoError::Content {
                path: inner.header().path.clone(),
                what: format!("gear ratio {g}: must be finite and > 0"),
            });
        }
        if g == 1.0 && !map.invert_position {
            return Ok(inner);
        }
        let sign = if map.invert_position { -1.0 } else { 1.0 };
        let mut header = inner.header().clone();
        let factors = header
            .channels
            .iter()
            .map(|c| match c.role {
                Role::Force | Role::ForceCommand => g,
                Role::Length | Role::LengthCommand | Role::Velocity => sign / g,
                _ => 1.0,
            })
            .collect();
        header.metadata.insert("gear_ratio".into(), g.to_string());
        if map.invert_position {
            header
                .metadata
                .insert("position_inverted".into(), "true".into());
        }
        Ok(Box::new(Self {
            inner,
            header,
            factors,
        }))
    }
}

impl RowSource for Corrected {
    fn header(&self) -> &Header {
        &self.header
    }
    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, IoError> {
        if !self.inner.next_row(row)? {
            return Ok(false);
        }
        for (v, f) in row[1..].iter_mut().zip(&self.factors) {
            *v *= f;
        }
        Ok(true)
    }
    fn final_warnings(&mut self) -> Vec<String> {
        self.inner.final_warnings()
    }
}

/// Read a whole recording into memory.
pub fn read_recording(path: &Path, map: &ColumnMap) -> Result<Recording, IoError> {
    struct Boxed(Box<dyn RowSource>);
    impl RowSource for Boxed {
        fn header(&self) -> &Header {
            self.0.header()
        }
        fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, IoError> {
            self.0.next_row(row)
        }
        fn final_warnings(&mut self) -> Vec<String> {
            self.0.final_warnings()
        }
    }
    Recording::collect(Boxed(open(path, map)?))
}

#[derive(Debug, Serialize)]
pub struct ChannelSummary {
    pub name: String,
    pub role: Role,
    pub unit: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trial: Option<String>,
    pub min: f64,
    pub max: f64,
}

/// What `myolab inspect` reports. Computed in one pass over the samples; memory is bounded
/// by the channel count and the number of stimulus events, not the file size.
#[derive(Debug, Serialize)]
pub struct Inspection {
    pub format: Format,
    pub sample_rate_hz: Option<f64>,
    pub samples: u64,
    pub start_s: f64,
    pub duration_s: f64,
    pub channels: Vec<ChannelSummary>,
    pub trials: Vec<String>,
    pub stimulus_times_s: Vec<f64>,
    pub stimulus_count: usize,
    pub stimulus_rate_hz: Option<f64>,
    pub protocol: Vec<crate::recording::ProtocolStep>,
    pub metadata: std::collections::BTreeMap<String, String>,
    pub warnings: Vec<String>,
}

/// At most this many stimulus times are kept by [`inspect`] (the count is always exact), so
/// that its memory does not grow with the file.
pub const MAX_LISTED_STIMULI: usize = 10_000;

pub fn inspect(mut source: Box<dyn RowSource>) -> Result<Inspection, IoError> {
    let header = source.header().clone();
    let n = header.channels.len();
    let stim: Vec<usize> = (0..n)
        .filter(|&i| header.channels[i].role == Role::Stimulus)
        .collect();
    let mut edges = vec![EdgeDetector::default(); stim.len()];
    let mut min = vec![f64::INFINITY; n];
    let mut max = vec![f64::NEG_INFINITY; n];
    let (mut samples, mut first, mut last, mut dt_min, mut dt_max) =
        (0u64, f64::NAN, f64::NAN, f64::INFINITY, 0.0f64);
    let mut stimulus = Vec::new();
    let mut stimulus_count = 0usize;
    let mut last_stimulus = f64::NAN;
    let mut row = Vec::with_capacity(n + 1);
    while source.next_row(&mut row)? {
        let t = row[0];
        if samples == 0 {
            first = t;
        } else {
            dt_min = dt_min.min(t - last);
            dt_max = dt_max.max(t - last);
        }
        last = t;
        samples += 1;
        for j in 0..n {
            min[j] = min[j].min(row[1 + j]);
            max[j] = max[j].max(row[1 + j]);
        }
        for (e, &j) in edges.iter_mut().zip(&stim) {
            if e.push(row[1 + j]) {
                stimulus_count += 1;
                last_stimulus = t;
                if stimulus.len() < MAX_LISTED_STIMULI {
                    stimulus.push(t);
                }
            }
        }
    }
    let mut warnings = header.warnings.clone();
    if stimulus_count > stimulus.len() {
        warnings.push(format!(
            "stimulus_times_s lists the first {} of {stimulus_count} stimuli",
            stimulus.len()
        ));
    }
    warnings.extend(source.final_warnings());
    if samples == 0 {
        return Err(IoError::Content {
            path: header.path.clone(),
            what: "the header has no data rows".into(),
        });
    }
    let duration = last - first;
    let rate = sample_rate_hz(header.sample_rate_hz, first, last, samples);
    if samples > 1 {
        let mean_dt = duration / (samples - 1) as f64;
        if dt_max - dt_min > 1e-6 * mean_dt.max(1e-12) + 1e-12 {
            warnings.push(format!(
                "sampling is not uniform: intervals from {dt_min:e} s to {dt_max:e} s"
            ));
        }
    }
    if stim.is_empty() && !header.protocol.is_empty() {
        let p =
            protocol_stimulus_times(&header.protocol, last).map_err(|what| IoError::Content {
                path: header.path.clone(),
                what,
            })?;
        warnings.extend(p.warnings);
        stimulus_count = p.times_s.len();
        last_stimulus = p.times_s.last().copied().unwrap_or(f64::NAN);
        stimulus = p.times_s;
        if stimulus.len() > MAX_LISTED_STIMULI {
            stimulus.truncate(MAX_LISTED_STIMULI);
            warnings.push(format!(
                "stimulus_times_s lists the first {MAX_LISTED_STIMULI} of {stimulus_count} stimuli"
            ));
        }
    }
    // rate over all stimuli, also those beyond the listed ones
    let stimulus_rate_hz = (stimulus_count > 1)
        .then(|| (stimulus_count - 1) as f64 / (last_stimulus - stimulus[0]))
        .filter(|r| r.is_finite());
    let mut trials: Vec<String> = header
        .channels
        .iter()
        .filter_map(|c| c.trial.clone())
        .collect();
    trials.sort();
    trials.dedup();
    Ok(Inspection {
        format: header.format,
        sample_rate_hz: rate,
        samples,
        start_s: first,
        duration_s: duration,
        channels: header
            .channels
            .iter()
            .enumerate()
            .map(|(i, c)| ChannelSummary {
                name: c.name.clone(),
                role: c.role,
                unit: c.unit.clone(),
                trial: c.trial.clone(),
                min: min[i],
                max: max[i],
            })
            .collect(),
        trials,
        stimulus_count,
        stimulus_times_s: stimulus,
        stimulus_rate_hz,
        protocol: header.protocol,
        metadata: header.metadata,
        warnings,
    })
}

/// A recording's sample rate (Hz): the one its header states, else the mean over its
/// `samples` from `first_s` to `last_s` (`None` for a single sample).
pub fn sample_rate_hz(stated: Option<f64>, first_s: f64, last_s: f64, samples: u64) -> Option<f64> {
    stated.or_else(|| (samples > 1).then(|| 1.0 / ((last_s - first_s) / (samples - 1) as f64)))
}

/// What `myolab import` wrote.
#[derive(Debug, Serialize)]
pub struct Imported {
    pub format: Format,
    pub out_format: &'static str,
    pub samples: u64,
    pub columns: Vec<String>,
    pub warnings: Vec<String>,
}

/// Output format of `import`, from the output file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutFormat {
    Csv,
    Sto,
}

impl OutFormat {
    pub fn from_path(p: &Path) -> Result<Self, IoError> {
        match p
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("csv") => Ok(OutFormat::Csv),
            Some("sto") | Some("mot") => Ok(OutFormat::Sto),
            _ => Err(IoError::Content {
                path: p.into(),
                what: "output must end in .csv or .sto".into(),
            }),
        }
    }
}

/// The columns `import` writes for `channels`: `time_s`, then each channel by its canonical
/// name (role and unit, `force_mN`); a second channel of the same role and unit numbers its
/// base (`force2_mN`).
pub fn import_column_names(channels: &[ChannelInfo]) -> Vec<String> {
    let mut columns = vec!["time_s".to_string()];
    for c in channels {
        let first = c.canonical_name();
        let mut name = first.clone();
        let mut k = 1;
        while columns.contains(&name) {
            k += 1;
            let (base, unit) = crate::units::split_name_unit(&first);
            let sep = if base.ends_with(|ch: char| ch.is_ascii_digit()) {
                "_"
            } else {
                ""
            };
            name = match unit {
                Some(u) => format!("{base}{sep}{k}_{}", u.replace("mm/s", "mm_per_s")),
                None => format!("{base}{sep}{k}"),
            };
        }
        columns.push(name);
    }
    columns
}

/// Whether `import` leaves a channel out unless asked for all: an input with no role and no
/// unit (lever files list every input) is left out when it is also all zero.
pub fn maybe_unused(channel: &ChannelInfo) -> bool {
    channel.role == Role::Other && channel.unit == "?"
}

/// Convert a recording to the toolkit's recording CSV (or a storage file), streaming.
/// Columns: `time_s`, then each channel by role and unit. A multi-trial CSV needs a trial.
/// Storage files declare their row count first, so for `.sto` the input is read twice.
pub fn import(
    input: &Path,
    map: &ColumnMap,
    out: &Path,
    all_channels: bool,
) -> Result<Imported, IoError> {
    let out_format = OutFormat::from_path(out)?;
    let mut source = open(input, map)?;
    let mut header = source.header().clone();
    // unused inputs (no unit, all zero: lever files list every input) are left out unless
    // asked for; finding them takes a first pass over the data
    let candidates: Vec<usize> = (0..header.channels.len())
        .filter(|&i| maybe_unused(&header.channels[i]))
        .collect();
    let mut keep: Vec<bool> = vec![true; header.channels.len()];
    let mut left_out = Vec::new();
    if !all_channels && !candidates.is_empty() {
        let mut probe = open(input, map)?;
        let mut zero = vec![true; candidates.len()];
        let mut row = Vec::new();
        while probe.next_row(&mut row)? {
            for (z, &i) in zero.iter_mut().zip(&candidates) {
                *z &= row[1 + i] == 0.0;
            }
        }
        for (z, &i) in zero.iter().zip(&candidates) {
            if *z {
                keep[i] = false;
                left_out.push(header.channels[i].name.clone());
            }
        }
    }
    header.channels = header
        .channels
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(c, _)| c.clone())
        .collect();
    let trials: std::collections::BTreeSet<_> = header
        .channels
        .iter()
        .filter_map(|c| c.trial.clone())
        .collect();
    if trials.len() > 1 {
        return Err(IoError::Content {
            path: input.into(),
            what: format!(
                "{} trials in one file ({}): choose one with --trial",
                trials.len(),
                trials.into_iter().collect::<Vec<_>>().join(", ")
            ),
        });
    }
    let columns = import_column_names(&header.channels);
    let rows = if out_format == OutFormat::Sto {
        let mut probe = open(input, map)?;
        let mut row = Vec::new();
        let mut n = 0u64;
        while probe.next_row(&mut row)? {
            n += 1;
        }
        Some(n)
    } else {
        None
    };
    // metadata travels with the recording: the source's, plus where it came from
    let mut metadata = header.metadata.clone();
    metadata.entry("source".into()).or_insert_with(|| {
        input
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let format_name = serde_json::to_value(header.format)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    metadata
        .entry("source_format".into())
        .or_insert(format_name);
    if let Some(t) = trials.iter().next().or(map.trial.as_ref()) {
        metadata.entry("trial".into()).or_insert_with(|| t.clone());
    }
    let mut samples = 0u64;
    let mut failure: Option<IoError> = None;
    let written = write_atomic(out, |w| {
        let delim = match out_format {
            OutFormat::Csv => {
                for (k, v) in &metadata {
                    writeln!(w, "# {k}: {}", v.replace(['\n', '\r'], " / "))?;
                }
                writeln!(w, "{}", columns.join(","))?;
                ","
            }
            OutFormat::Sto => {
                write_sto_header(
                    w,
                    "myolab recording",
                    &columns,
                    rows.unwrap_or(0),
                    &metadata,
                )?;
                "\t"
            }
        };
        let mut row = Vec::new();
        let mut line = String::new();
        loop {
            match source.next_row(&mut row) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    failure = Some(e);
                    return Err(std::io::Error::other("input error"));
                }
            }
            line.clear();
            let kept = std::iter::once(&true).chain(keep.iter());
            for (i, v) in row
                .iter()
                .zip(kept)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v)
                .enumerate()
            {
                if i > 0 {
                    line.push_str(delim);
                }
                use std::fmt::Write as _;
                let _ = write!(line, "{v}");
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
            samples += 1;
        }
        if samples == 0 {
            // as `inspect` refuses it: an import of no samples is no recording (and the
            // atomic writer leaves any earlier file at `out` as it was)
            failure = Some(IoError::Content {
                path: input.into(),
                what: "the recording has no samples (a header without data rows): nothing imported"
                    .into(),
            });
            return Err(std::io::Error::other("no samples"));
        }
        Ok(())
    });
    if let Some(e) = failure {
        return Err(e);
    }
    written?;
    let mut warnings = header.warnings.clone();
    warnings.extend(source.final_warnings());
    if !left_out.is_empty() {
        warnings.push(format!(
            "left out unused channels (no unit, all zero): {}; --all-channels keeps them",
            left_out.join(", ")
        ));
    }
    Ok(Imported {
        format: header.format,
        out_format: if out_format == OutFormat::Csv {
            "csv"
        } else {
            "sto"
        },
        samples,
        columns,
        warnings,
    })
}
