//! Aurora Scientific DMC `.ddf` files (dual-mode lever software), tab-separated ASCII:
//!
//! ```text
//! DMCv5.3 Data File
//! Sample Frequency (Hz): 10000
//! Reference Area: …          (and other `Key: value` lines, kept as metadata)
//! Calibration Data:
//! Channel  AI0  AI1  …  AO0  AO1
//! Units    mm   mN   …
//! Scale (units/V)   …
//! Offset (volts)    …
//! TADs     …
//! Test Comments:
//! free text (kept as metadata `comments`)
//! Protocol Array:
//! wait_s  action  port  params       (e.g. `0.1  Stimulus-Train  Stimulator  .012, 300, 0.2, 4, 28`)
//! Test Data in Volts:
//! (blank line)
//! Sample  AI0  AI1  …  Stim
//! rows
//! ```
//!
//! Physical value = (volts + offset) × scale; time = sample / rate; `Stim` is 0/1 and its
//! rising edges are the stimulus times. Protocol start times are cumulative waits (each
//! step starts `wait_s` after the previous one). Versions 4.x and 5.x are read; another
//! version is read with a warning when its layout is this one, and refused when it is not.
//! Line ends may be LF or CRLF.

use crate::csvline::{parse_number, LineReader};
use crate::recording::{ChannelInfo, Format, Header, ProtocolStep, Role, RowSource, TimeCheck};
use crate::units::{parse_unit, Quantity};
use crate::IoError;
use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::Path;

pub struct DdfSource<R> {
    lines: LineReader<R>,
    header: Header,
    rate: f64,
    /// (data column, scale, offset) per channel, and the Sample column
    columns: Vec<(usize, f64, f64)>,
    sample_col: usize,
    n_fields: usize,
    names: Vec<String>,
    time_check: TimeCheck,
    /// Sample number and line of the row before.
    last_sample: Option<(f64, u64)>,
    /// A row read ahead (after an all-zero row, to tell the file-end marker from data).
    ahead: Option<(Vec<f64>, bool)>,
    dropped_end_marker: Option<u64>,
}

fn tab_fields(line: &str) -> Vec<&str> {
    line.split('\t').map(str::trim).collect()
}

impl<R: BufRead> DdfSource<R> {
    pub fn new(reader: R, path: &Path) -> Result<Self, IoError> {
        let mut lines = LineReader::new(reader, path);
        let first = lines
            .next_line()?
            .ok_or_else(|| IoError::Content {
                path: path.into(),
                what: "the file is empty".into(),
            })?
            .trim()
            .to_string();
        let version = first
            .strip_prefix("DMCv")
            .and_then(|r| r.strip_suffix("Data File"))
            .map(|v| v.trim().to_string())
            .ok_or_else(|| lines.error(format!("not an Aurora DMC data file: first line is `{first}`, expected `DMCv<version> Data File`")))?;
        let mut warnings = Vec::new();
        let major = version
            .split('.')
            .next()
            .and_then(|m| m.parse::<u32>().ok());
        let known = matches!(major, Some(4 | 5));
        if !known {
            warnings.push(format!(
                "DMC version `{version}` is untested; read because its layout matches 5.x"
            ));
        }
        let mut metadata = BTreeMap::new();
        metadata.insert("dmc_version".to_string(), version.clone());
        let mut rate = None;
        let mut calib: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut protocol = Vec::new();
        let mut comments = Vec::new();
        #[derive(PartialEq)]
        enum Section {
            Preamble,
            Calibration,
            Comments,
            Protocol,
        }
        let mut section = Section::Preamble;
        let mut clock = 0.0;
        let layout_error = |what: &str| IoError::Content {
            path: path.into(),
            what: format!(
                "unknown .ddf version `{version}` with a layout that cannot be read: {what}"
            ),
        };
        loop {
            let Some(raw) = lines.next_line()? else {
                return Err(if known {
                    IoError::Content {
                        path: path.into(),
                        what: "no `Test Data in Volts:` section".into(),
                    }
                } else {
                    layout_error("no `Test Data in Volts:` section")
                });
            };
            let line = raw.trim_end().to_string();
            let t = line.trim();
            match t {
                "Calibration Data:" => {
                    section = Section::Calibration;
                    continue;
                }
                "Test Comments:" => {
                    section = Section::Comments;
                    continue;
                }
                "Protocol Array:" => {
                    section = Section::Protocol;
                    continue;
                }
                "Test Data in Volts:" => break,
                _ => {}
            }
            match section {
                Section::Preamble => {
                    if let Some((k, v)) = t.split_once(':') {
                        let (k, v) = (k.trim(), v.trim());
                        if k == "Sample Frequency (Hz)" {
                            rate = Some(parse_number(path, lines.line_no(), 2, k, v)?);
                        }
                        metadata.insert(k.to_string(), v.to_string());
                    }
                }
                Section::Calibration => {
                    let f = tab_fields(&line);
                    if f.len() > 1 {
                        calib.insert(
                            f[0].to_string(),
                            f[1..].iter().map(|s| s.to_string()).collect(),
                        );
                    }
                }
                Section::Comments => {
                    if !t.is_empty() {
                        comments.push(t.to_string());
                    }
                }
                Section::Protocol => {
                    if t.is_empty() {
                        continue;
                    }
                    let f = tab_fields(&line);
                    let wait = parse_number(path, lines.line_no(), 1, "wait_s", f[0])?;
                    clock += wait;
                    let action = f.get(1).copied().unwrap_or("");
                    let port = f.get(2).copied().unwrap_or("").to_string();
                    let params_text = f.get(3).copied().unwrap_or("").to_string();
                    let params: Vec<f64> = if params_text.is_empty() {
                        Vec::new()
                    } else {
                        params_text
                            .split(',')
                            .enumerate()
                            .map(|(i, p)| {
                                parse_number(
                                    path,
                                    lines.line_no(),
                                    4,
                                    &format!("{action} parameter {}", i + 1),
                                    p,
                                )
                            })
                            .collect::<Result<_, _>>()?
                    };
                    let need = |n: usize| -> Result<(), IoError> {
                        if params.len() < n {
                            Err(IoError::Format {
                                path: path.into(),
                                line: lines.line_no(),
                                message: format!(
                                    "`{action}` needs {n} parameters, found {}: `{params_text}`",
                                    params.len()
                                ),
                            })
                        } else {
                            Ok(())
                        }
                    };
                    let step = match action {
                        "Stimulus-Train" => {
                            need(5)?;
                            ProtocolStep::StimulusTrain {
                                start_s: clock,
                                offset_s: params[0],
                                rate_hz: params[1],
                                pulse_width_ms: params[2],
                                pulses: params[3].round().max(0.0) as u32,
                                cycle_hz: params[4],
                            }
                        }
                        "Sine Wave" => {
                            need(3)?;
                            ProtocolStep::SineWave {
                                start_s: clock,
                                frequency_hz: params[0],
                                amplitude: params[1],
                                cycles: params[2],
                            }
                        }
                        "Stimulus-Twitch" => ProtocolStep::StimulusTwitch {
                            start_s: clock,
                            params,
                        },
                        "Stimulus-Tetanus" => ProtocolStep::StimulusTetanus {
                            start_s: clock,
                            params,
                        },
                        "Stop" => ProtocolStep::Stop { start_s: clock },
                        other => {
                            warnings.push(format!(
                                "protocol line {}: action `{other}` kept but not interpreted",
                                lines.line_no()
                            ));
                            ProtocolStep::Other {
                                start_s: clock,
                                name: other.to_string(),
                                port,
                                params: params_text,
                            }
                        }
                    };
                    protocol.push(step);
                }
            }
        }
        if !comments.is_empty() {
            metadata.insert("comments".into(), comments.join("\n"));
        }
        let rate = rate.ok_or_else(|| {
            if known {
                IoError::Content {
                    path: path.into(),
                    what: "no `Sample Frequency (Hz):` line".into(),
                }
            } else {
                layout_error("no `Sample Frequency (Hz):` line")
            }
        })?;
        if rate <= 0.0 {
            return Err(IoError::Content {
                path: path.into(),
                what: format!("sample frequency {rate} Hz must be > 0"),
            });
        }
        let chan = calib
            .get("Channel")
            .ok_or_else(|| {
                if known {
                    IoError::Content {
                        path: path.into(),
                        what: "calibration table has no `Channel` row".into(),
                    }
                } else {
                    layout_error("no calibration `Channel` row")
                }
            })?
            .clone();
        let row = |key: &str| -> Result<Vec<String>, IoError> {
            let r = calib.get(key).cloned().ok_or_else(|| IoError::Content {
                path: path.into(),
                what: format!("calibration table has no `{key}` row"),
            })?;
            if r.len() < chan.len() {
                return Err(IoError::Content {
                    path: path.into(),
                    what: format!(
                        "calibration row `{key}` has {} values for {} channels",
                        r.len(),
                        chan.len()
                    ),
                });
            }
            Ok(r)
        };
        let units = row("Units")?;
        let scales = row("Scale (units/V)")?;
        let offsets = row("Offset (volts)")?;

        // blank line(s), then the data header
        let header_line = loop {
            match lines.next_line()? {
                None => {
                    return Err(IoError::Content {
                        path: path.into(),
                        what: "no data header after `Test Data in Volts:`".into(),
                    })
                }
                Some(l) if l.trim().is_empty() => continue,
                Some(l) => break l.to_string(),
            }
        };
        let names: Vec<String> = tab_fields(&header_line)
            .iter()
            .map(|s| s.to_string())
            .collect();
        let sample_col = names.iter().position(|n| n == "Sample").ok_or_else(|| {
            lines.error(format!(
                "data header has no `Sample` column: `{header_line}`"
            ))
        })?;
        let mut channels = Vec::new();
        let mut columns = Vec::new();
        // stimulus times come from one channel: the digital `Stim` column where there is
        // one; an analogue stimulus monitor (unit TTL) beside it keeps its own name
        let has_stim = names.iter().any(|n| n == "Stim");
        let mut unitless = Vec::new();
        for (i, n) in names.iter().enumerate() {
            if i == sample_col {
                continue;
            }
            if n == "Stim" {
                channels.push(ChannelInfo {
                    name: n.clone(),
                    role: Role::Stimulus,
                    unit: "1".into(),
                    trial: None,
                });
                columns.push((i, 1.0, 0.0));
                continue;
            }
            let Some(c) = chan.iter().position(|c| c == n) else {
                return Err(lines.error(format!("data column `{n}` has no calibration")));
            };
            let line = lines.line_no();
            let scale = parse_number(path, line, i + 1, &format!("{n} scale"), &scales[c])?;
            let offset = parse_number(path, line, i + 1, &format!("{n} offset"), &offsets[c])?;
            let (role, unit, factor) = match parse_unit(&units[c]) {
                Some(u) => {
                    let output = n.starts_with("AO");
                    let role = match (u.quantity, output) {
                        (Quantity::Length, false) => Role::Length,
                        (Quantity::Length, true) => Role::LengthCommand,
                        (Quantity::Force, false) => Role::Force,
                        (Quantity::Force, true) => Role::ForceCommand,
                        (Quantity::Dimensionless, _) if !has_stim => Role::Stimulus,
                        _ => Role::Other,
                    };
                    (role, u.canonical.to_string(), u.factor)
                }
                None if units[c].trim().is_empty() => {
                    unitless.push(n.clone());
                    (Role::Other, "?".to_string(), 1.0)
                }
                None => {
                    warnings.push(format!(
                        "channel {n}: unknown unit `{}`, kept in its own unit",
                        units[c]
                    ));
                    (Role::Other, units[c].clone(), 1.0)
                }
            };
            channels.push(ChannelInfo {
                name: n.clone(),
                role,
                unit,
                trial: None,
            });
            columns.push((i, scale * factor, offset));
        }
        if !unitless.is_empty() {
            // said once, not once per channel: lever files list every input, used or not
            warnings.push(format!(
                "channels without a unit (unused inputs?): {}",
                unitless.join(", ")
            ));
        }
        let header = Header {
            format: Format::AuroraDdf,
            path: path.into(),
            sample_rate_hz: Some(rate),
            channels,
            protocol,
            metadata,
            warnings,
        };
        Ok(Self {
            lines,
            header,
            rate,
            columns,
            sample_col,
            n_fields: names.len(),
            names,
            time_check: TimeCheck::default(),
            last_sample: None,
            ahead: None,
            dropped_end_marker: None,
        })
    }

    /// Parse the next data line into `row`; `Some(all_zero)` tells whether every channel's
    /// raw value was exactly 0 (the file-end marker's signature), `None` at the end.
    fn read_line(&mut self, row: &mut Vec<f64>) -> Result<Option<bool>, IoError> {
        if !self.lines.next_nonblank()? {
            return Ok(None);
        }
        self.lines.require_terminated()?;
        let line = self.lines.current();
        let f = tab_fields(line);
        let line_no = self.lines.line_no();
        self.lines
            .check_width(f.len(), self.n_fields, "data header")?;
        let path = self.lines.path();
        row.clear();
        let sample = parse_number(
            path,
            line_no,
            self.sample_col + 1,
            "Sample",
            f[self.sample_col],
        )?;
        if sample.fract() != 0.0 {
            return Err(IoError::Value {
                path: path.to_path_buf(),
                line: line_no,
                column: self.sample_col + 1,
                name: "Sample".into(),
                value: f[self.sample_col].to_string(),
                reason: "sample numbers are whole numbers",
            });
        }
        if let Some((prev, prev_line)) = self.last_sample {
            if sample != prev + 1.0 && sample > prev {
                return Err(IoError::Format {
                    path: path.to_path_buf(),
                    line: line_no,
                    message: format!(
                        "sample {sample} follows sample {prev} (line {prev_line}): {} samples are missing",
                        sample - prev - 1.0
                    ),
                });
            }
        }
        let t = sample / self.rate;
        self.time_check.check(path, line_no, t)?;
        self.last_sample = Some((sample, line_no));
        row.push(t);
        let mut all_zero = true;
        for &(i, scale, offset) in &self.columns {
            let volts = parse_number(path, line_no, i + 1, &self.names[i], f[i])?;
            all_zero &= volts == 0.0;
            // Stim is already 0/1 (scale 1, offset 0)
            row.push((volts + offset) * scale);
        }
        Ok(Some(all_zero))
    }
}

impl<R: BufRead> RowSource for DdfSource<R> {
    fn header(&self) -> &Header {
        &self.header
    }

    /// Rows in physical units. The lever software ends a file with a marker row: the next
    /// sample number with every channel at exactly 0 V. A last row that reads all zeros is
    /// taken for that marker and dropped, with a note ([`RowSource::final_warnings`]); an
    /// all-zero row inside the data is data.
    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, IoError> {
        let all_zero = match self.ahead.take() {
            Some((r, z)) => {
                *row = r;
                z
            }
            None => match self.read_line(row)? {
                Some(z) => z,
                None => return Ok(false),
            },
        };
        if all_zero {
            let line = self.lines.line_no();
            let mut next = Vec::with_capacity(row.len());
            match self.read_line(&mut next)? {
                Some(z) => self.ahead = Some((next, z)),
                None => {
                    self.dropped_end_marker = Some(line);
                    return Ok(false);
                }
            }
        }
        Ok(true)
    }

    fn final_warnings(&mut self) -> Vec<String> {
        self.dropped_end_marker
            .map(|line| {
                format!("line {line}: the last row reads 0 V on every channel: the lever software's end-of-file marker, dropped")
            })
            .into_iter()
            .collect()
    }
}

/// Write a `.ddf` file laid out as a DMC 5.x lever writes it at `rate_hz`: position on
/// `AI0` (mm, 1 mm/V), force on `AI1` (mN, 500 mN/V), an analogue stimulus monitor on `AI2`
/// (TTL, 0.2/V), unused inputs `AI3`…`AI7` without units, outputs `AO0`/`AO1`, the digital
/// `Stim` column, and the all-zero end-of-file marker row. `protocol` is the protocol table
/// (tab-separated lines). For tests, benchmarks and examples: the layout of real files
/// without their data.
pub fn write_lever_file(
    w: &mut dyn std::io::Write,
    rate_hz: f64,
    protocol: &str,
    samples: impl IntoIterator<Item = (f64, f64, bool)>,
) -> std::io::Result<()> {
    writeln!(w, "DMCv5.3 Data File\nSample Frequency (Hz): {rate_hz}\nReference Area: NaN sq. mm\nReference Force: NaN mN\nReference Length: NaN mm\nCalibration Data:")?;
    writeln!(
        w,
        "Channel\tAI0\tAI1\tAI2\tAI3\tAI4\tAI5\tAI6\tAI7\tAO0\tAO1"
    )?;
    writeln!(w, "Units\tmm\tmN\tTTL\t\t\t\t\t\tmm\tmN")?;
    writeln!(w, "Scale (units/V)\t1.000000\t500.000000\t0.200000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t1.000000\t500.000000")?;
    writeln!(w, "Offset (volts)\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000")?;
    writeln!(w, "TADs\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000")?;
    writeln!(
        w,
        "Test Comments:\n\n\nProtocol Array:\n\n{protocol}\n\n\nTest Data in Volts:\n"
    )?;
    writeln!(
        w,
        "Sample\tAI0\tAI1\tAI2\tAI3\tAI4\tAI5\tAI6\tAI7\tAO0\tAO1\tStim"
    )?;
    let mut k = 0usize;
    for (x, f, stim) in samples {
        // the monitor reads about 4 V during a pulse, with a little noise
        let monitor = if stim { 4.0 } else { 0.0 } + 0.001 * ((k % 7) as f64 - 3.0);
        writeln!(
            w,
            "{k}\t{x:.6}\t{:.6}\t{monitor:.6}\t0.000403\t-0.019597\t-0.002823\t-0.007662\t-0.003468\t0.000000\t0.000000\t{}",
            f / 500.0,
            stim as u8
        )?;
        k += 1;
    }
    writeln!(w, "{k}\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0")
}
