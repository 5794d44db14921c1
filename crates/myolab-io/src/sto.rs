//! OpenSim storage files (`.sto`, `.mot`): a header of `key=value` lines ended by
//! `endheader`, a tab-separated label line starting with `time`, then rows.
//!
//! Columns whose labels carry a unit (`length_mm`, `force_N`, as myolab writes them) are
//! read in that unit. OpenSim's own columns carry SI units by convention but say nothing in
//! their labels; they are read as role `other` with unit `?`, and a warning says so, rather
//! than guessing. Writing puts units in the labels, so a round trip is exact.

use crate::csvline::{parse_number, LineReader};
use crate::recording::{ChannelInfo, Format, Header, Role, RowSource, TimeCheck};
use crate::units::{parse_unit, split_name_unit, Quantity};
use crate::IoError;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::Path;

pub struct StoSource<R> {
    lines: LineReader<R>,
    header: Header,
    factors: Vec<f64>,
    time_factor: f64,
    n_fields: usize,
    labels: Vec<String>,
    rows_declared: Option<u64>,
    rows_read: u64,
    time_check: TimeCheck,
}

fn fields(line: &str) -> Vec<&str> {
    if line.contains('\t') {
        line.split('\t').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

impl<R: BufRead> StoSource<R> {
    pub fn new(reader: R, path: &Path) -> Result<Self, IoError> {
        let mut lines = LineReader::new(reader, path);
        let mut metadata = BTreeMap::new();
        let mut rows_declared = None;
        let mut first = true;
        loop {
            let Some(l) = lines.next_line()? else {
                return Err(IoError::Content {
                    path: path.into(),
                    what: "no `endheader` line: not an OpenSim storage file".into(),
                });
            };
            let l = l.to_string();
            let t = l.trim();
            if t == "endheader" {
                break;
            }
            if let Some((k, v)) = t.split_once('=') {
                let k = k.trim();
                if k == "nRows" {
                    rows_declared = Some(v.trim().parse().map_err(|_| IoError::Format {
                        path: path.into(),
                        line: lines.line_no(),
                        message: format!(
                            "`nRows={}`: the row count must be a whole number",
                            v.trim()
                        ),
                    })?);
                } else if !STORAGE_KEYS.contains(&k) {
                    metadata.insert(k.to_string(), v.trim().to_string());
                }
            } else if first && !t.is_empty() && t != "myolab recording" {
                metadata.insert("name".into(), t.to_string());
            }
            first = false;
        }
        let label_line = loop {
            match lines.next_line()? {
                None => {
                    return Err(IoError::Content {
                        path: path.into(),
                        what: "no column labels after `endheader`".into(),
                    })
                }
                Some(l) if l.trim().is_empty() => continue,
                Some(l) => break l.to_string(),
            }
        };
        let labels: Vec<String> = fields(&label_line).iter().map(|s| s.to_string()).collect();
        let mut seen = BTreeMap::new();
        for (i, l) in labels.iter().enumerate() {
            if let Some(j) = seen.insert(l.clone(), i) {
                return Err(lines.error(format!(
                    "duplicate column `{l}` (columns {} and {})",
                    j + 1,
                    i + 1
                )));
            }
        }
        let (tname, tunit) = split_name_unit(labels.first().map(String::as_str).unwrap_or(""));
        if !tname.eq_ignore_ascii_case("time") {
            return Err(lines.error(format!(
                "first column must be `time`, found `{}`",
                labels.first().cloned().unwrap_or_default()
            )));
        }
        let time_factor = match tunit.as_deref().map(parse_unit) {
            None => 1.0, // OpenSim: seconds
            Some(Some(u)) if u.quantity == Quantity::Time => u.factor,
            Some(_) => {
                return Err(lines.error(format!("time column `{}` has no time unit", labels[0])))
            }
        };
        let mut warnings = Vec::new();
        let mut channels = Vec::new();
        let mut factors = Vec::new();
        let mut unitless = Vec::new();
        for l in &labels[1..] {
            let (name, unit) = split_name_unit(l);
            let parsed = unit.as_deref().and_then(parse_unit);
            let role = match Role::parse(&name) {
                Some(r) => r,
                None => match parsed.map(|u| u.quantity) {
                    Some(Quantity::Length) if name.contains("length") => Role::Length,
                    Some(Quantity::Force) if name.contains("force") => Role::Force,
                    _ => Role::Other,
                },
            };
            let (unit, factor) = match parsed {
                Some(u) => (u.canonical.to_string(), u.factor),
                None if matches!(role, Role::Stimulus | Role::Activation) => ("1".to_string(), 1.0),
                None => {
                    unitless.push(l.clone());
                    ("?".to_string(), 1.0)
                }
            };
            channels.push(ChannelInfo {
                name: l.clone(),
                role,
                unit,
                trial: None,
            });
            factors.push(factor);
        }
        if !unitless.is_empty() {
            warnings.push(format!("{} columns have no unit in their label and are kept as read (OpenSim's convention is SI: m, N, s): {}", unitless.len(), unitless.join(", ")));
        }
        let header = Header {
            format: Format::OpensimStorage,
            path: path.into(),
            sample_rate_hz: None,
            channels,
            protocol: Vec::new(),
            metadata,
            warnings,
        };
        Ok(Self {
            lines,
            header,
            factors,
            time_factor,
            n_fields: labels.len(),
            labels,
            rows_declared,
            rows_read: 0,
            time_check: TimeCheck::default(),
        })
    }
}

impl<R: BufRead> RowSource for StoSource<R> {
    fn header(&self) -> &Header {
        &self.header
    }

    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, IoError> {
        if !self.lines.next_nonblank()? {
            // a storage file declares its row count: fewer (or more) rows is a cut or
            // damaged file, not a detail
            return match self.rows_declared {
                Some(n) if n != self.rows_read => Err(IoError::Content {
                    path: self.lines.path().to_path_buf(),
                    what: format!(
                        "the header says nRows={n}, the file has {} rows: it looks cut short or damaged",
                        self.rows_read
                    ),
                }),
                _ => Ok(false),
            };
        }
        self.lines.require_terminated()?;
        let line = self.lines.current();
        let f = fields(line);
        let line_no = self.lines.line_no();
        self.lines.check_width(f.len(), self.n_fields, "labels")?;
        let path = self.lines.path();
        row.clear();
        let t = parse_number(path, line_no, 1, &self.labels[0], f[0])? * self.time_factor;
        self.time_check.check(path, line_no, t)?;
        row.push(t);
        for (j, factor) in self.factors.iter().enumerate() {
            row.push(parse_number(path, line_no, j + 2, &self.labels[j + 1], f[j + 1])? * factor);
        }
        self.rows_read += 1;
        Ok(true)
    }
}

/// Header keys that describe the storage layout, not the recording.
const STORAGE_KEYS: [&str; 5] = ["version", "nRows", "nColumns", "inDegrees", "DataType"];

/// Write an OpenSim storage header for `rows` rows of the given labels (time first), with
/// the recording's metadata as further `key=value` lines (OpenSim skips keys it does not know).
pub fn write_sto_header(
    w: &mut dyn Write,
    name: &str,
    labels: &[String],
    rows: u64,
    metadata: &BTreeMap<String, String>,
) -> std::io::Result<()> {
    writeln!(w, "{name}")?;
    writeln!(w, "version=1")?;
    writeln!(w, "nRows={rows}")?;
    writeln!(w, "nColumns={}", labels.len())?;
    writeln!(w, "inDegrees=no")?;
    for (k, v) in metadata {
        if !STORAGE_KEYS.contains(&k.as_str()) && !k.contains('=') {
            writeln!(w, "{k}={}", v.replace(['\n', '\r'], " / "))?;
        }
    }
    writeln!(w, "endheader")?;
    writeln!(w, "{}", labels.join("\t"))
}
