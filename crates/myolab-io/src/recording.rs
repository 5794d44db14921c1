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

/// Spike times a protocol delivers, and what was left out.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ProtocolStimuli {
    pub times_s: Vec<f64>,
    pub warnings: Vec<String>,
}

/// Spike times the protocol delivers (stimulus trains and twitches) within `[0, end_s)`,
/// for driving a simulation with exactly what the lever did. Tetanus parameters are not
/// interpreted.
///
/// A `Stimulus-Train` delivers `pulses` pulses at `rate_hz` from `offset_s` after its
/// start, and, with `cycle_hz > 0`, repeats every `1/cycle_hz` until the next `Stop`; when
/// a `Sine Wave` that starts with the train (at or after its start, before that `Stop`)
/// runs longer, the train repeats while the sine runs (the lever's behaviour on real
/// work-loop files: one train per length cycle, the `Stop` in the table notwithstanding).
/// Times before 0 (a negative offset) are dropped with a warning. The count is estimated
/// from the parameters first and refused beyond [`myolab_core::limits::MAX_SPIKES`], so a
/// cycle frequency of 1e9 Hz is an error, not an exhausted memory.
pub fn protocol_stimulus_times(
    protocol: &[ProtocolStep],
    end_s: f64,
) -> Result<ProtocolStimuli, String> {
    let mut out = ProtocolStimuli::default();
    let mut dropped = 0usize;
    for (i, step) in protocol.iter().enumerate() {
        let stop = protocol[i + 1..]
            .iter()
            .find_map(|s| matches!(s, ProtocolStep::Stop { .. }).then(|| s.start_s()))
            .unwrap_or(end_s);
        match step {
            ProtocolStep::StimulusTrain {
                start_s,
                offset_s,
                rate_hz,
                pulses,
                cycle_hz,
                ..
            } => {
                let sine_end = protocol[i + 1..]
                    .iter()
                    .filter_map(|s| match s {
                        ProtocolStep::SineWave {
                            start_s: s0,
                            frequency_hz,
                            cycles,
                            ..
                        } if *s0 >= *start_s && *s0 < stop && *frequency_hz > 0.0 => {
                            Some(s0 + cycles / frequency_hz)
                        }
                        _ => None,
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                let until = if *cycle_hz > 0.0 {
                    stop.max(sine_end)
                } else {
                    stop
                }
                .min(end_s);
                let cycles = if *cycle_hz > 0.0 {
                    ((until - start_s) * cycle_hz).ceil().max(1.0)
                } else {
                    1.0
                };
                if *pulses == 0 {
                    continue;
                }
                let count = cycles * *pulses as f64;
                if !(count.is_finite() && count <= myolab_core::limits::MAX_SPIKES) {
                    return Err(format!(
                        "protocol `Stimulus-Train` at {start_s} s (cycle {cycle_hz} Hz, {pulses} pulses) would deliver {count:e} stimuli before {until} s: more than the limit of 1e6"
                    ));
                }
                if *pulses > 0 && !(*rate_hz > 0.0 && rate_hz.is_finite()) {
                    return Err(format!(
                        "protocol `Stimulus-Train` at {start_s} s: pulse rate {rate_hz} Hz must be > 0"
                    ));
                }
                for c in 0..cycles as usize {
                    let cycle_start = start_s
                        + if *cycle_hz > 0.0 {
                            c as f64 / cycle_hz
                        } else {
                            0.0
                        };
                    if c > 0 && cycle_start >= until {
                        break;
                    }
                    for k in 0..*pulses {
                        let t = cycle_start + offset_s + k as f64 / rate_hz;
                        if t < 0.0 {
                            dropped += 1;
                        } else if t < until {
                            out.times_s.push(t);
                        }
                    }
                }
            }
            ProtocolStep::StimulusTwitch { start_s, .. } => {
                if *start_s >= 0.0 && *start_s < end_s {
                    out.times_s.push(*start_s)
                }
            }
            _ => {}
        }
    }
    if dropped > 0 {
        out.warnings.push(format!(
            "{dropped} protocol stimuli fall before the recording's start (t < 0) and were dropped"
        ));
    }
    out.times_s.sort_by(f64::total_cmp);
    Ok(out)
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

/// Rising edges of a 0/1 pulse channel: the sample times where it crosses 0.5 upwards
/// (the streaming rule of `inspect`, which cannot see a channel's range before its end).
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

/// The threshold a recorded stimulus channel's pulses are read at: half-way between its
/// lowest and highest sample, as Reuvers & Kistemaker's `get_stim` reads a stimulator's
/// output in volts (about 8 V pulses), and never below 0.5 (so a 0/1 channel is read at
/// 0.5, and a channel of noise without pulses has none).
pub fn pulse_threshold(values: &[f64]) -> f64 {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if lo.is_finite() && hi.is_finite() {
        (0.5 * (lo + hi)).max(0.5)
    } else {
        0.5
    }
}

/// The pulses of a recorded stimulus channel: for each rising crossing of
/// [`pulse_threshold`] (the first sample above it, after one not above it) the time of the
/// next sample not above it, its end (`None` for a pulse still high at the last sample). A
/// pulse already high at the first sample has no start in the record and is not counted.
pub fn pulses(time_s: &[f64], values: &[f64]) -> Vec<(f64, Option<f64>)> {
    let th = pulse_threshold(values);
    let mut out: Vec<(f64, Option<f64>)> = Vec::new();
    let mut high = values.first().is_some_and(|&v| v > th);
    let mut open = false;
    for (&t, &v) in time_s.iter().zip(values).skip(1) {
        let now = v > th;
        if now && !high {
            out.push((t, None));
            open = true;
        } else if !now && high && open {
            out.last_mut().expect("an open pulse").1 = Some(t);
            open = false;
        }
        high = now;
    }
    out
}

/// A recording held in memory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recording {
    pub header: Header,
    pub time_s: Vec<f64>,
    /// One vector per channel of `header.channels`.
    pub data: Vec<Vec<f64>>,
    pub stimulus_times_s: Vec<f64>,
    /// The end of each stimulus pulse (s), one per entry of `stimulus_times_s`, where the
    /// file records it (a stimulus channel: the first sample below the threshold after the
    /// pulse, [`pulses`]); empty where it does not (a protocol's stimuli), or where a pulse
    /// is still high at the last sample.
    pub stimulus_ends_s: Vec<f64>,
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
        let mut time_s = Vec::new();
        let mut data = vec![Vec::new(); n];
        let mut row = Vec::with_capacity(n + 1);
        while source.next_row(&mut row)? {
            time_s.push(row[0]);
            for (j, v) in row[1..].iter().enumerate() {
                data[j].push(*v);
            }
        }
        // pulses of every stimulus channel, in time order
        let mut all: Vec<(f64, Option<f64>)> = stim
            .iter()
            .flat_map(|&j| pulses(&time_s, &data[j]))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut stimulus_times_s: Vec<f64> = all.iter().map(|p| p.0).collect();
        let mut stimulus_ends_s: Vec<f64> = all.iter().map_while(|p| p.1).collect();
        if stimulus_ends_s.len() != stimulus_times_s.len() {
            stimulus_ends_s.clear();
        }
        let extra = source.final_warnings();
        let mut header = source.header().clone();
        header.warnings.extend(extra);
        if stim.is_empty() && !header.protocol.is_empty() {
            let end = time_s.last().copied().unwrap_or(0.0);
            let p = protocol_stimulus_times(&header.protocol, end).map_err(|what| {
                IoError::Content {
                    path: header.path.clone(),
                    what,
                }
            })?;
            stimulus_times_s = p.times_s;
            stimulus_ends_s.clear();
            header.warnings.extend(p.warnings);
        }
        Ok(Self {
            header,
            time_s,
            data,
            stimulus_times_s,
            stimulus_ends_s,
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn train(
        start_s: f64,
        offset_s: f64,
        rate_hz: f64,
        pulses: u32,
        cycle_hz: f64,
    ) -> ProtocolStep {
        ProtocolStep::StimulusTrain {
            start_s,
            offset_s,
            rate_hz,
            pulse_width_ms: 0.2,
            pulses,
            cycle_hz,
        }
    }

    #[test]
    fn a_cycled_train_repeats_while_the_sine_runs() {
        // the real work-loop protocol: 4 pulses at 300 Hz from 12 ms, cycled at 28 Hz, a
        // 6-cycle 28 Hz sine from the same time, `Stop` 0.11 s later in the table
        let p = vec![
            train(0.0, 0.012, 300.0, 4, 28.0),
            ProtocolStep::SineWave {
                start_s: 0.0,
                frequency_hz: 28.0,
                amplitude: 0.5,
                cycles: 6.0,
            },
            ProtocolStep::Stop { start_s: 0.11 },
        ];
        let t = protocol_stimulus_times(&p, 0.3).unwrap().times_s;
        assert_eq!(t.len(), 24, "six trains of four");
        assert!((t[0] - 0.012).abs() < 1e-12);
        assert!((t[4] - (0.012 + 1.0 / 28.0)).abs() < 1e-12);
        assert!((t[20] - (0.012 + 5.0 / 28.0)).abs() < 1e-12);
        // without a sine the train stops at `Stop`
        let t = protocol_stimulus_times(&[p[0].clone(), p[2].clone()], 0.3)
            .unwrap()
            .times_s;
        assert_eq!(t.len(), 12);
    }

    #[test]
    fn absurd_cycles_are_refused_and_negative_times_dropped() {
        let e = protocol_stimulus_times(&[train(0.0, 0.0, 300.0, 4, 1e9)], 7.0).unwrap_err();
        assert!(e.contains("limit of 1e6"), "{e}");
        let p = protocol_stimulus_times(&[train(0.0, -0.005, 1000.0, 10, 0.0)], 1.0).unwrap();
        assert_eq!(p.times_s.len(), 5);
        assert!(p.times_s.iter().all(|&t| t >= 0.0));
        assert!(
            p.warnings[0].contains("5 protocol stimuli"),
            "{:?}",
            p.warnings
        );
    }

    proptest! {
        /// Any protocol: either refused for its size, or stimuli that are sorted, inside
        /// [0, end), within the limit, and exactly the pulses the definition gives.
        #[test]
        fn protocol_expansion_is_bounded_sorted_and_exact(
            start in 0.0f64..0.5,
            offset in -0.05f64..0.05,
            rate in 1.0f64..2000.0,
            pulses in 0u32..50,
            cycle in prop_oneof![Just(0.0), 0.1f64..200.0, 1e6f64..1e12],
            sine in proptest::option::of((0.0f64..0.3, 1.0f64..50.0, 0.5f64..20.0)),
            stop in proptest::option::of(0.0f64..1.0),
            end in 0.01f64..2.0,
        ) {
            let mut p = vec![train(start, offset, rate, pulses, cycle)];
            if let Some((s0, f, c)) = sine {
                p.push(ProtocolStep::SineWave { start_s: start + s0, frequency_hz: f, amplitude: 1.0, cycles: c });
            }
            if let Some(s) = stop {
                p.push(ProtocolStep::Stop { start_s: start + s });
            }
            match protocol_stimulus_times(&p, end) {
                Err(e) => prop_assert!(e.contains("limit of 1e6"), "{}", e),
                Ok(out) => {
                    let t = &out.times_s;
                    prop_assert!(t.len() as f64 <= myolab_core::limits::MAX_SPIKES);
                    prop_assert!(t.windows(2).all(|w| w[0] <= w[1]));
                    prop_assert!(t.iter().all(|&x| (0.0..end).contains(&x)));
                    // the definition, by brute force over cycles
                    let stop_t = stop.map_or(end, |s| start + s);
                    let sine_end = sine
                        .filter(|(s0, _, _)| start + s0 < stop_t)
                        .map_or(f64::NEG_INFINITY, |(s0, f, c)| start + s0 + c / f);
                    let until = if cycle > 0.0 { stop_t.max(sine_end) } else { stop_t }.min(end);
                    let mut want = Vec::new();
                    let mut c = 0usize;
                    while pulses > 0 {
                        let cs = start + if cycle > 0.0 { c as f64 / cycle } else { 0.0 };
                        if c > 0 && (cs >= until || cycle == 0.0) { break; }
                        for k in 0..pulses {
                            let x = cs + offset + k as f64 / rate;
                            if x >= 0.0 && x < until { want.push(x); }
                        }
                        c += 1;
                    }
                    want.sort_by(f64::total_cmp);
                    prop_assert_eq!(t, &want);
                }
            }
        }
    }
}
