//! `myolab inspect` and `myolab import`.

use anyhow::Result;
use myolab_io::csv_source::ColumnMap;
use myolab_io::open::{import, inspect, open};
use std::path::{Path, PathBuf};

/// Which channels to read: `--trial` and the column options ([`Columns`]).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct Selection {
    /// Trial to read in a file holding several (e.g. 43 for columns F43/L43).
    #[arg(long)]
    pub trial: Option<String>,
    #[command(flatten)]
    pub columns: Columns,
}

/// `--columns MAP.toml`, `--column role=header`, `--unit role=unit` (later options
/// override the file). `screen` takes these without `--trial`, which there names a file.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct Columns {
    /// Column map file (TOML: trial, [columns] role = "header", [units] role = "unit").
    #[arg(long = "columns", value_name = "MAP.toml")]
    pub map_file: Option<PathBuf>,
    /// Column for a role, as `role=header` (roles: time, length, force, stimulus, …).
    #[arg(long = "column", value_name = "ROLE=HEADER")]
    pub column: Vec<String>,
    /// Unit for a role whose header has none, as `role=unit`.
    #[arg(long = "unit", value_name = "ROLE=UNIT")]
    pub unit: Vec<String>,
    /// Gear ratio G of the lever arm (any format): force × G, length ÷ G.
    #[arg(long, allow_negative_numbers = true)]
    pub gear_ratio: Option<f64>,
    /// Multiply length by −1 (any format).
    #[arg(long)]
    pub invert_position: bool,
}

impl Selection {
    pub fn map(&self) -> Result<ColumnMap> {
        let mut map = self.columns.map()?;
        if self.trial.is_some() {
            map.trial = self.trial.clone();
        }
        Ok(map)
    }

    pub fn map_file(&self) -> Option<&Path> {
        self.columns.map_file.as_deref()
    }
}

impl Columns {
    pub fn map(&self) -> Result<ColumnMap> {
        let mut map = match &self.map_file {
            Some(p) => {
                let text = crate::read_text(p)?;
                crate::parse_toml::<ColumnMap>(p, &text)?
            }
            None => ColumnMap::default(),
        };
        for (opt, list, target) in [
            ("--column", &self.column, &mut map.columns),
            ("--unit", &self.unit, &mut map.units),
        ] {
            for kv in list {
                let (k, v) = kv
                    .split_once('=')
                    .ok_or_else(|| anyhow::anyhow!("{opt} `{kv}`: expected role=value"))?;
                target.insert(k.trim().to_string(), v.trim().to_string());
            }
        }
        if self.gear_ratio.is_some() {
            map.gear_ratio = self.gear_ratio;
        }
        map.invert_position |= self.invert_position;
        Ok(map)
    }
}

pub fn inspect_cmd(file: &Path, sel: &Selection, json: bool) -> Result<()> {
    let report = inspect(open(file, &sel.map()?)?)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "{}: {:?}, {} samples over {:.4} s from {:.4} s",
        file.display(),
        report.format,
        report.samples,
        report.duration_s,
        report.start_s
    );
    if let Some(r) = report.sample_rate_hz {
        println!("  sample rate: {r} Hz");
    }
    for c in &report.channels {
        let trial = c
            .trial
            .as_deref()
            .map(|t| format!(" [trial {t}]"))
            .unwrap_or_default();
        println!(
            "  {:<20} {:<15} {:<5} {} .. {}{trial}",
            c.name,
            c.role.as_str(),
            c.unit,
            c.min,
            c.max
        );
    }
    if report.stimulus_count > 0 {
        let rate = report
            .stimulus_rate_hz
            .map(|r| format!(", mean rate {r:.2} Hz"))
            .unwrap_or_default();
        println!(
            "  stimuli: {}{rate}, first at {} s",
            report.stimulus_count, report.stimulus_times_s[0]
        );
    }
    for p in &report.protocol {
        println!("  protocol: {}", serde_json::to_string(p)?);
    }
    for (k, v) in &report.metadata {
        println!("  {k}: {v}");
    }
    for w in &report.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}

pub fn import_cmd(
    file: &Path,
    out: &Path,
    sel: &Selection,
    all_channels: bool,
    json: bool,
) -> Result<()> {
    myolab_io::output::Outputs::new()
        .reads("recording", file)
        .maybe_reads("--columns", sel.map_file())
        .file("--out", out)
        .check()?;
    let r = import(file, &sel.map()?, out, all_channels)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{} -> {}: {} samples, columns {}",
            file.display(),
            out.display(),
            r.samples,
            r.columns.join(", ")
        );
        for w in &r.warnings {
            eprintln!("warning: {w}");
        }
    }
    Ok(())
}
