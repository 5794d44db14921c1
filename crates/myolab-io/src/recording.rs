//! The toolkit's recording: a time base, channels with roles and canonical units, stimulus
//! times, protocol and metadata. Readers produce it through [`RowSource`], which streams one
//! sample at a time, so a file never needs to fit in memory unless the caller collects it.

use crate::IoError;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a channel measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Length,
    Force,
    Stimulus,
    /// Length commanded by the lever (Aurora analogue output).
    LengthCommand,
    /// Force commanded by the lever.
    ForceCommand,
    Velocity,
    Activation,
    Other,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Length => "length",
            Role::Force => "force",
            Role::Stimulus => "stimulus",
            Role::LengthCommand => "length_command",
            Role::ForceCommand => "force_command",
            Role::Velocity => "velocity",
            Role::Activation => "activation",
            Role::Other => "other",
        }
    }

    pub fn parse(s: &str) -> Option<Role> {
        Some(match s {
            "length" => Role::Length,
            "force" => Role::Force,
            "stimulus" => Role::Stimulus,
            "length_command" => Role::LengthCommand,
            "force_command" => Role::ForceCommand,
            "velocity" => Role::Velocity,
            "activation" => Role::Activation,
            "other" => Role::Other,
            _ => return None,
        })
    }
}

/// One channel: where it came from and what it is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelInfo {
    /// Name in the source file.
    pub name: String,
    pub role: Role,
    /// Canonical unit (`mm`, `N`, `mN`, `mm/s`, `1`, …), or `?` when unknown.
    pub unit: String,
    /// Trial the channel belongs to, in files with several (`F43`, `L43` → `43`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trial: Option<String>,
}

impl ChannelInfo {
    /// Column name in the toolkit's recording CSV: role and unit (`length_mm`, `force_N`,
    /// `stimulus`); channels of role `other` keep their own name.
    pub fn canonical_name(&self) -> String {
        let unit = self.unit.replace("mm/s", "mm_per_s");
        match self.role {
            Role::Stimulus | Role::Activation => self.role.as_str().to_string(),
            Role::Other if unit == "?" || unit == "1" => {
                sanitize(&crate::units::split_name_unit(&self.name).0)
            }
            Role::Other => format!(
                "{}_{unit}",
                sanitize(&crate::units::split_name_unit(&self.name).0)
            ),
            r if unit == "?" || unit == "1" => r.as_str().to_string(),
            r => format!("{}_{unit}", r.as_str()),
        }
    }
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// One step of a lever protocol (Aurora `.ddf` "Protocol Array"), with its start time.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum ProtocolStep {
    /// Pulse trains: `pulses` pulses at `rate_hz`, `offset_s` after the step starts,
    /// repeated at `cycle_hz` until the next `stop` (once if `cycle_hz` is 0).
    StimulusTrain {
        start_s: f64,
        offset_s: f64,
        rate_hz: f64,
        pulse_width_ms: f64,
        pulses: u32,
        cycle_hz: f64,
    },
    StimulusTwitch {
        start_s: f64,
        params: Vec<f64>,
    },
    StimulusTetanus {
        start_s: f64,
        params: Vec<f64>,
    },
    /// Sinusoidal length change: `frequency_hz`, `amplitude` (lever length units), `cycles`.
    SineWave {
        start_s: f64,
        frequency_hz: f64,
        amplitude: f64,
        cycles: f64,
    },
    Stop {
        start_s: f64,
    },
    /// An action myolab does not interpret, kept verbatim.
    Other {
        start_s: f64,
        name: String,
        port: String,
        params: String,
    },
}

impl ProtocolStep {
    pub fn start_s(&self) -> f64 {
        match self {
            ProtocolStep::StimulusTrain { start_s, .. }
            | ProtocolStep::StimulusTwitch { start_s, .. }
            | ProtocolStep::StimulusTetanus { start_s, .. }
            | ProtocolStep::SineWave { start_s, .. }
            | ProtocolStep::Stop { start_s }
            | ProtocolStep::Other { start_s, .. } => *start_s,
        }
    }
}

/// Spike times the protocol delivers (stimulus trains and twitches), for driving a
/// simulation with exactly what the lever did. Tetanus parameters are not interpreted.
pub fn protocol_stimulus_times(protocol: &[ProtocolStep], end_s: f64) -> Vec<f64> {
    let mut times = Vec::new();
    for (i, step) in protocol.iter().enumerate() {
        let stop = protocol[i + 1..]
            .iter()
            .find_map(|s| matches!(s, ProtocolStep::Stop { .. }).then(|| s.start_s()))
            .unwrap_or(end_s)
            .min(end_s);
        match step {
            ProtocolStep::StimulusTrain {
                start_s,
                offset_s,
                rate_hz,
                pulses,
                cycle_hz,
                ..
            } => {
                let mut cycle_start = *start_s;
                loop {
                    for k in 0..*pulses {
                        let t = cycle_start + offset_s + k as f64 / rate_hz;
                        if t < stop {
                            times.push(t);
                        }
                    }
                    if *cycle_hz <= 0.0 {
                        break;
                    }
                    cycle_start += 1.0 / cycle_hz;
                    if cycle_start >= stop {
                        break;
                    }
                }
            }
            ProtocolStep::StimulusTwitch { start_s, .. } => times.push(*start_s),
            _ => {}
        }
    }
    times.sort_by(f64::total_cmp);
    times
}

/// File format of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    Csv,
    AuroraDdf,
    OpensimStorage,
}

/// Everything known about a recording before its samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Header {
    pub format: Format,
    #[serde(skip)]
    pub path: PathBuf,
    /// Nominal rate, where the file states one.
    pub sample_rate_hz: Option<f64>,
    pub channels: Vec<ChannelInfo>,
    pub protocol: Vec<ProtocolStep>,
    pub metadata: BTreeMap<String, String>,
    pub warnings: Vec<String>,
}

/// A streaming reader: the header, then one sample per call.
pub trait RowSource {
    fn header(&self) -> &Header;
    /// Fill `row` with `[time_s, channel values…]` in canonical units; `false` at the end.
    /// Time is checked to increase strictly.
    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, IoError>;
    /// Warnings that only the end of the file can tell (e.g. rows dropped), in addition
    /// to those in the header.
    fn final_warnings(&mut self) -> Vec<String> {
        Vec::new()
    }
}

/// Checks strictly increasing time for a source; reports both values and their lines.
#[derive(Debug, Default)]
pub(crate) struct TimeCheck {
    last: Option<(f64, u64)>,
}

impl TimeCheck {
    pub fn check(&mut self, path: &Path, line: u64, t: f64) -> Result<(), IoError> {
        if let Some((prev, prev_line)) = self.last {
            if t <= prev {
                return Err(IoError::Format {
                    path: path.to_path_buf(),
                    line,
                    message: format!(
                        "time must increase strictly: {t} s follows {prev} s (line {prev_line})"
                    ),
                });
            }
        }
        self.last = Some((t, line));
        Ok(())
    }
}

/// Rising edges of a 0/1 pulse channel: the sample times where it crosses 0.5 upwards.
#[derive(Debug, Default, Clone)]
pub struct EdgeDetector {
    previous: Option<f64>,
}

impl EdgeDetector {
    pub fn push(&mut self, value: f64) -> bool {
        // a pulse already high at the first sample has no rising edge in the record
        let rising = matches!(self.previous, Some(p) if p < 0.5) && value >= 0.5;
        self.previous = Some(value);
        rising
    }
}

/// A recording held in memory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recording {
    pub header: Header,
    pub time_s: Vec<f64>,
    /// One vector per channel of `header.channels`.
    pub data: Vec<Vec<f64>>,
    pub stimulus_times_s: Vec<f64>,
}

impl Recording {
    /// Read every sample of a source.
    pub fn collect(mut source: impl RowSource) -> Result<Self, IoError> {
        let n = source.header().channels.len();
        let stim: Vec<usize> = source
            .header()
            .channels
            .iter()
            .enumerate()
            .filter(|c| c.1.role == Role::Stimulus)
            .map(|c| c.0)
            .collect();
        let mut edges = vec![EdgeDetector::default(); stim.len()];
        let mut time_s = Vec::new();
        let mut data = vec![Vec::new(); n];
        let mut stimulus_times_s = Vec::new();
        let mut row = Vec::with_capacity(n + 1);
        while source.next_row(&mut row)? {
            time_s.push(row[0]);
            for (j, v) in row[1..].iter().enumerate() {
                data[j].push(*v);
            }
            for (e, &j) in edges.iter_mut().zip(&stim) {
                if e.push(row[1 + j]) {
                    stimulus_times_s.push(row[0]);
                }
            }
        }
        let extra = source.final_warnings();
        let mut header = source.header().clone();
        header.warnings.extend(extra);
        if stim.is_empty() && !header.protocol.is_empty() {
            let end = time_s.last().copied().unwrap_or(0.0);
            stimulus_times_s = protocol_stimulus_times(&header.protocol, end);
        }
        Ok(Self {
            header,
            time_s,
            data,
            stimulus_times_s,
        })
    }

    /// The first channel with `role`, with its info.
    pub fn channel(&self, role: Role) -> Option<(&ChannelInfo, &[f64])> {
        self.header
            .channels
            .iter()
            .position(|c| c.role == role)
            .map(|i| (&self.header.channels[i], self.data[i].as_slice()))
    }
}

/// The length program a protocol imposes: its first `Sine Wave` step as a work-loop sine
/// about `operating_mm` (the length before the step), amplitude in mm (the lever's length
/// unit), zero phase, for the step's cycles; `None` without a sine step. (Aurora protocols
/// also have ramps and steps; they are not in the files myolab has seen.)
pub fn protocol_length_program(
    protocol: &[ProtocolStep],
    operating_mm: f64,
) -> Result<Option<myolab_core::signal::LengthProgram>, myolab_core::ParamError> {
    for step in protocol {
        if let ProtocolStep::SineWave {
            start_s,
            frequency_hz,
            amplitude,
            cycles,
        } = step
        {
            return myolab_core::signal::LengthProgram::sine(
                operating_mm,
                *amplitude,
                *frequency_hz,
                *cycles,
                0.0,
                *start_s,
            )
            .map(Some);
        }
    }
    Ok(None)
}
