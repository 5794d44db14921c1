//! A lab's analyses of lever recordings, from the file to the numbers: twitch and tetanus
//! kinetics and work-loop work and power (the definitions are in
//! [`myolab_core::analysis`]; docs/analysis.md). Any recording format is read; force is
//! taken in mN and position in mm, whatever the file's units; the gear ratio and the
//! position sign are applied here, once.
//!
//! **Time base.** workloopR puts the `n`-th row (1-based) of a `.ddf` file at `n / fs`; myolab's
//! readers put sample number `k` at `k / fs`, and the first row of a lever file is sample 0.
//! The times reported here are workloopR's (`(k + 1) / fs` for sample `k` of a file with a
//! nominal sample rate), so that numbers can be compared with a lab's workloopR results directly; files
//! without a nominal rate (a CSV with a time column) keep their own times.

use crate::csv_source::ColumnMap;
use crate::recording::{ProtocolStep, Recording, Role};
use crate::IoError;
use myolab_core::analysis::{isometric, workloop};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What is done to a recording before it is analysed (applied by the readers,
/// [`ColumnMap::gear_ratio`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corrections {
    /// workloopR's `fix_GR`: force × G, position ÷ G.
    pub gear_ratio: f64,
    /// workloopR's `invert_position`: position × −1.
    pub invert_position: bool,
}

impl Default for Corrections {
    fn default() -> Self {
        Self {
            gear_ratio: 1.0,
            invert_position: false,
        }
    }
}

/// A recording as the analyses see it: time (workloopR's base), position (mm), force (mN),
/// the stimulus channel (or the stimuli as 0/1 samples), and what the protocol says.
#[derive(Debug, Clone)]
pub struct LeverTrace {
    pub path: PathBuf,
    pub sample_rate_hz: f64,
    pub time_s: Vec<f64>,
    pub position_mm: Vec<f64>,
    pub force_mn: Vec<f64>,
    pub stimulus: Vec<f64>,
    pub protocol: Vec<ProtocolStep>,
    pub warnings: Vec<String>,
}

fn content(path: &Path, what: impl Into<String>) -> IoError {
    IoError::Content {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

impl LeverTrace {
    /// Read `path` and apply `corrections`.
    pub fn read(path: &Path, corrections: Corrections) -> Result<Self, IoError> {
        // the readers apply the corrections (one place for every command)
        let map = ColumnMap {
            gear_ratio: Some(corrections.gear_ratio),
            invert_position: corrections.invert_position,
            ..Default::default()
        };
        Self::from_recording(crate::open::read_recording(path, &map)?)
    }

    /// A recording already read (and corrected) as the analyses see it.
    pub fn from_recording(rec: Recording) -> Result<Self, IoError> {
        let path = rec.header.path.clone();
        let n = rec.time_s.len();
        if n < 2 {
            return Err(content(&path, "fewer than two samples"));
        }
        let (finfo, force) = rec
            .channel(Role::Force)
            .ok_or_else(|| content(&path, "no force channel"))?;
        let to_mn = match finfo.unit.as_str() {
            "mN" => 1.0,
            "N" => 1e3,
            u => return Err(content(&path, format!("force in `{u}`: not a force unit"))),
        };
        let (linfo, length) = rec
            .channel(Role::Length)
            .ok_or_else(|| content(&path, "no length (position) channel"))?;
        if linfo.unit != "mm" {
            return Err(content(
                &path,
                format!("length in `{}`: expected mm", linfo.unit),
            ));
        }
        let position_mm = length.to_vec();
        let force_mn = force.iter().map(|f| f * to_mn).collect();
        let stimulus = match rec.channel(Role::Stimulus) {
            Some((_, s)) => s.to_vec(),
            None => {
                // stimuli from the protocol, as 0/1 samples at their nearest sample
                let mut s = vec![0.0; n];
                for &t in &rec.stimulus_times_s {
                    let k = rec.time_s.partition_point(|&x| x < t);
                    if k < n {
                        s[k] = 1.0;
                    }
                }
                s
            }
        };
        let (sample_rate_hz, time_s) = match rec.header.sample_rate_hz {
            // sample k at (k + 1)/fs: workloopR's n/fs for the n-th (1-based) row of a file
            // whose samples start at 0
            Some(fs) => (fs, rec.time_s.iter().map(|t| t + 1.0 / fs).collect()),
            None => {
                let span = rec.time_s[n - 1] - rec.time_s[0];
                ((n - 1) as f64 / span, rec.time_s.clone())
            }
        };
        Ok(Self {
            path,
            sample_rate_hz,
            time_s,
            position_mm,
            force_mn,
            stimulus,
            protocol: rec.header.protocol,
            warnings: rec.header.warnings,
        })
    }

    /// The protocol's `Sine Wave` frequency.
    pub fn cycle_frequency_hz(&self) -> Option<f64> {
        self.protocol.iter().find_map(|s| match s {
            ProtocolStep::SineWave { frequency_hz, .. } => Some(*frequency_hz),
            _ => None,
        })
    }

    /// The protocol's stimulus train: pulses and pulse rate.
    pub fn stimulus_train(&self) -> Option<(u32, f64)> {
        self.protocol.iter().find_map(|s| match s {
            ProtocolStep::StimulusTrain {
                pulses, rate_hz, ..
            } => Some((*pulses, *rate_hz)),
            _ => None,
        })
    }

    fn is_tetanus(&self) -> bool {
        self.protocol
            .iter()
            .any(|s| matches!(s, ProtocolStep::StimulusTetanus { .. }))
            || {
                let mut edges = crate::recording::EdgeDetector::default();
                self.stimulus.iter().filter(|&&v| edges.push(v)).count() > 1
            }
    }
}

/// `myolab analyze isometric`: one recording's timing (JSON keys as documented).
#[derive(Debug, Clone, Serialize)]
pub struct IsometricResult {
    pub file: String,
    pub stimulus_time_s: f64,
    #[serde(rename = "stimulus_force_mN")]
    pub stimulus_force_mn: f64,
    pub peak_time_s: f64,
    #[serde(rename = "peak_force_mN")]
    pub peak_force_mn: f64,
    pub time_to_peak_s: f64,
    /// From the peak to the last sample above half the rise (None if the force never
    /// falls below it).
    pub half_relaxation_s: Option<f64>,
    pub rising: Vec<SetPointOut>,
    pub relaxing: Vec<SetPointOut>,
    pub tetanus: bool,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct SetPointOut {
    pub percent: f64,
    pub time_s: f64,
    #[serde(rename = "force_mN")]
    pub force_mn: f64,
}

impl From<isometric::SetPoint> for SetPointOut {
    fn from(p: isometric::SetPoint) -> Self {
        Self {
            percent: p.percent,
            time_s: p.time_s,
            force_mn: p.force_mn,
        }
    }
}

/// Twitch or tetanus kinetics of `trace`. `relaxing = None` takes workloopR's default: 90
/// and 50 % for a twitch, none for a tetanus (a protocol `Stimulus-Tetanus` or more than one
/// stimulus).
pub fn isometric(
    trace: &LeverTrace,
    rising: &[f64],
    relaxing: Option<&[f64]>,
) -> Result<IsometricResult, IoError> {
    let tetanus = trace.is_tetanus();
    let relaxing = relaxing.unwrap_or(if tetanus { &[] } else { &[90.0, 50.0] });
    let err = |e: myolab_core::analysis::AnalysisError| content(&trace.path, e.to_string());
    let t = isometric::timing(
        &trace.time_s,
        &trace.force_mn,
        &trace.stimulus,
        rising,
        relaxing,
    )
    .map_err(err)?;
    let half = isometric::timing(
        &trace.time_s,
        &trace.force_mn,
        &trace.stimulus,
        &[],
        &[50.0],
    )
    .ok()
    .map(|h| h.relaxing[0].time_s - trace.time_s[t.peak])
    .filter(|d| *d > 0.0);
    Ok(IsometricResult {
        file: file_name(&trace.path),
        stimulus_time_s: trace.time_s[t.stimulus],
        stimulus_force_mn: trace.force_mn[t.stimulus],
        peak_time_s: trace.time_s[t.peak],
        peak_force_mn: trace.force_mn[t.peak],
        time_to_peak_s: trace.time_s[t.peak] - trace.time_s[t.stimulus],
        half_relaxation_s: half,
        rising: t.rising.into_iter().map(Into::into).collect(),
        relaxing: t.relaxing.into_iter().map(Into::into).collect(),
        tetanus,
    })
}

/// How a work-loop file is analysed.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkloopOptions {
    pub cycles: workloop::CycleDef,
    /// Cycle numbers to keep (workloopR's `keep_cycles`).
    pub keep: Vec<usize>,
    /// workloopR's velocity multiplier `M`.
    pub velocity_sign: f64,
    /// Overrides the protocol's `Sine Wave` frequency.
    pub cycle_frequency_hz: Option<f64>,
}

impl Default for WorkloopOptions {
    /// workloopR's defaults: L0-to-L0 cycles 4 to 6, `M = −1`.
    fn default() -> Self {
        Self {
            cycles: workloop::CycleDef::Lo,
            keep: vec![4, 5, 6],
            velocity_sign: -1.0,
            cycle_frequency_hz: None,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct CycleOut {
    pub cycle: usize,
    #[serde(rename = "work_J")]
    pub work_j: f64,
    #[serde(rename = "net_power_W")]
    pub net_power_w: f64,
}

/// `myolab analyze workloop`: one file's cycles (JSON keys as documented) and the
/// per-sample trace.
#[derive(Debug, Clone, Serialize)]
pub struct WorkloopResult {
    pub file: String,
    pub cycle_frequency_hz: f64,
    pub cycles: Vec<CycleOut>,
    #[serde(skip)]
    pub detail: Vec<workloop::Cycle>,
    #[serde(skip)]
    pub stimulus: Option<(u32, f64)>,
}

impl WorkloopResult {
    pub fn mean_work_j(&self) -> f64 {
        self.cycles.iter().map(|c| c.work_j).sum::<f64>() / self.cycles.len() as f64
    }
    pub fn mean_power_w(&self) -> f64 {
        self.cycles.iter().map(|c| c.net_power_w).sum::<f64>() / self.cycles.len() as f64
    }

    /// The trace CSV: per sample of the kept cycles, time, position, force, stimulus,
    /// cycle, velocity, filtered velocity, power and percent of cycle.
    pub fn trace_csv(&self, trace: &LeverTrace) -> String {
        use std::fmt::Write;
        let mut s = String::from("time_s,position_mm,force_mN,stimulus,cycle,velocity_m_per_s,filtered_velocity_m_per_s,power_W,percent_of_cycle\n");
        for c in &self.detail {
            for (j, pct) in c.percent_of_cycle.iter().enumerate() {
                let i = c.first + j;
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{}",
                    trace.time_s[i],
                    trace.position_mm[i],
                    trace.force_mn[i],
                    trace.stimulus[i],
                    c.number,
                    num(c.velocity_m_per_s[j]),
                    num(c.filtered_velocity_m_per_s[j]),
                    num(c.power_w[j]),
                    pct
                );
            }
        }
        s
    }
}

/// NaN as an empty cell (the first sample of a cycle has no velocity).
fn num(x: f64) -> String {
    if x.is_finite() {
        x.to_string()
    } else {
        String::new()
    }
}

pub fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// Work and power per cycle of one work-loop recording.
pub fn workloop(trace: &LeverTrace, o: &WorkloopOptions) -> Result<WorkloopResult, IoError> {
    let err = |e: myolab_core::analysis::AnalysisError| content(&trace.path, e.to_string());
    let lo = trace
        .position_mm
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = trace
        .position_mm
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let f = match o.cycle_frequency_hz.or_else(|| trace.cycle_frequency_hz()) {
        Some(f) => f,
        None if hi - lo < 1e-3 => {
            return Err(content(
                &trace.path,
                "no cyclic length change: this looks like an isometric recording",
            ))
        }
        None => {
            return Err(content(
                &trace.path,
                "no `Sine Wave` step in the protocol to take the cycle frequency from: give --cycle-frequency",
            ))
        }
    };
    let labels =
        workloop::cycles(&trace.position_mm, trace.sample_rate_hz, f, o.cycles).map_err(err)?;
    let detail = workloop::analyze(
        &trace.position_mm,
        &trace.force_mn,
        &labels,
        &o.keep,
        trace.sample_rate_hz,
        o.velocity_sign,
    )
    .map_err(err)?;
    Ok(WorkloopResult {
        file: file_name(&trace.path),
        cycle_frequency_hz: f,
        cycles: detail
            .iter()
            .map(|c| CycleOut {
                cycle: c.number,
                work_j: c.work_j,
                net_power_w: c.net_power_w,
            })
            .collect(),
        detail,
        stimulus: trace.stimulus_train(),
    })
}

/// The recordings named by `inputs`: files as given, folders expanded to the `.ddf`, `.csv`
/// and `.sto` files in them; sorted by file name (workloopR's `read_analyze_wl_dir` order).
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, IoError> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            for e in std::fs::read_dir(p).map_err(|e| IoError::io(p, e))? {
                let path = e.map_err(|e| IoError::io(p, e))?.path();
                let ext = path
                    .extension()
                    .and_then(|e| e.to_str())
                    .map(str::to_ascii_lowercase);
                if path.is_file() && matches!(ext.as_deref(), Some("ddf" | "csv" | "sto")) {
                    out.push(path);
                }
            }
        } else {
            out.push(p.clone());
        }
    }
    out.sort_by_key(|p| file_name(p));
    if out.is_empty() {
        return Err(IoError::Content {
            path: inputs.first().cloned().unwrap_or_default(),
            what: "no recordings (.ddf, .csv, .sto) found".into(),
        });
    }
    Ok(out)
}
