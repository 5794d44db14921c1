//! `myolab plot RECORDING...`: raw recordings as a reviewer reads them: length and force on
//! one time axis, stimuli marked, units and file names on every axis and legend.

use anyhow::Result;
use myolab_io::csv_source::ColumnMap;
use myolab_io::recording::Role;
use myolab_report::{Figure, Panel, Series};
use std::path::{Path, PathBuf};

const COLORS: [&str; 6] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9",
];

pub fn plot_cmd(files: &[PathBuf], out: Option<&Path>) -> Result<()> {
    let out = match out {
        Some(o) => o.to_path_buf(),
        None => {
            let stem = files[0].file_stem().unwrap_or_default().to_string_lossy();
            PathBuf::from(format!("{stem}.svg"))
        }
    };
    myolab_io::output::Outputs::new()
        .reads_all("recording", files)
        .file("--out", &out)
        .check()?;
    let mut length: Option<Panel> = None;
    let mut force: Option<Panel> = None;
    let mut stimuli = Vec::new();
    for (k, f) in files.iter().enumerate() {
        let rec = myolab_io::open::read_recording(f, &ColumnMap::default())?;
        let name = myolab_io::lever::file_name(f);
        let col = COLORS[k % COLORS.len()];
        if let Some((info, v)) = rec.channel(Role::Length) {
            let p = length
                .take()
                .unwrap_or_else(|| Panel::new(format!("length ({})", info.unit)));
            length =
                Some(p.with(Series::new(name.clone(), rec.time_s.clone(), v.to_vec()).color(col)));
        }
        if let Some((info, v)) = rec.channel(Role::Force) {
            let p = force
                .take()
                .unwrap_or_else(|| Panel::new(format!("force ({})", info.unit)));
            force =
                Some(p.with(Series::new(name.clone(), rec.time_s.clone(), v.to_vec()).color(col)));
        }
        stimuli.extend(rec.stimulus_times_s.iter().copied());
    }
    let title = if files.len() == 1 {
        format!("{} (recorded)", myolab_io::lever::file_name(&files[0]))
    } else {
        format!("{} recordings", files.len())
    };
    let mut fig = Figure::new(title, "time (s)");
    if let Some(mut p) = force {
        if !stimuli.is_empty() {
            p = p.events("stimulus", stimuli);
        }
        fig = fig.with(p);
    }
    if let Some(p) = length {
        fig = fig.with(p);
    }
    if fig.panels.is_empty() {
        anyhow::bail!("{}: no length or force channel to plot", files[0].display());
    }
    myolab_io::atomic::write_string_atomic(&out, &fig.to_svg())?;
    println!("-> {}", out.display());
    Ok(())
}
