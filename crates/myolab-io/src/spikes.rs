//! Spike-time files: one column of seconds (header optional), or a CSV with a time column
//! and a `trial` column, grouping spikes by trial. Times must not decrease within a trial.

use crate::csvline::{parse_number, sniff_delimiter, split_fields, LineReader};
use crate::units::{parse_unit, split_name_unit, Quantity};
use crate::IoError;
use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::Path;

/// Spikes per trial (`""` for a file without a trial column), in seconds.
pub fn read_spike_trials(
    reader: impl BufRead,
    path: &Path,
) -> Result<BTreeMap<String, Vec<f64>>, IoError> {
    let mut lines = LineReader::new(reader, path);
    let mut out: BTreeMap<String, Vec<(f64, u64)>> = BTreeMap::new();
    /// Column layout, fixed by the first line.
    struct Layout {
        delim: char,
        time: usize,
        trial: Option<usize>,
        factor: f64,
        width: usize,
        names: Vec<String>,
    }
    let mut layout: Option<Layout> = None;
    while let Some(line) = lines.next_line()? {
        let line = line.to_string();
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let no = lines.line_no();
        if layout.is_none() {
            let delim = sniff_delimiter(&line);
            let fields = split_fields(&line, delim)
                .map_err(|(c, m)| lines.error(format!("column {c}: {m}")))?;
            let names: Vec<String> = fields.iter().map(|f| f.text.to_string()).collect();
            if names.iter().all(|n| n.parse::<f64>().is_ok()) {
                // no header: one column of seconds
                layout = Some(Layout {
                    delim,
                    time: 0,
                    trial: None,
                    factor: 1.0,
                    width: names.len(),
                    names: (1..=names.len()).map(|i| format!("column{i}")).collect(),
                });
            } else {
                let trial = names.iter().position(|n| n.eq_ignore_ascii_case("trial"));
                let time = names
                    .iter()
                    .position(|n| Some(names.iter().position(|m| m == n).unwrap()) != trial)
                    .unwrap_or(0);
                let (_, unit) = split_name_unit(&names[time]);
                let factor = match unit.as_deref().map(parse_unit) {
                    None => 1.0,
                    Some(Some(u)) if u.quantity == Quantity::Time => u.factor,
                    _ => {
                        return Err(lines.error(format!(
                            "spike time column `{}` needs a time unit",
                            names[time]
                        )))
                    }
                };
                layout = Some(Layout {
                    delim,
                    time,
                    trial,
                    factor,
                    width: names.len(),
                    names,
                });
                continue;
            }
        }
        let Layout {
            delim,
            time,
            trial,
            factor,
            width,
            names,
        } = layout.as_ref().expect("set above");
        let fields = split_fields(&line, *delim)
            .map_err(|(c, m)| lines.error(format!("column {c}: {m}")))?;
        if fields.len() != *width {
            return Err(lines.error(crate::csvline::field_count_message(
                &line,
                fields.len(),
                *width,
                "header",
            )));
        }
        let t = parse_number(path, no, time + 1, &names[*time], &fields[*time].text)? * factor;
        let key = trial
            .map(|i| fields[i].text.to_string())
            .unwrap_or_default();
        let list = out.entry(key.clone()).or_default();
        if let Some(&(prev, prev_line)) = list.last() {
            if t < prev {
                return Err(lines.error(format!(
                    "spike time {t} s is earlier than {prev} s (line {prev_line}){}",
                    if key.is_empty() {
                        String::new()
                    } else {
                        format!(" in trial `{key}`")
                    }
                )));
            }
        }
        list.push((t, no));
    }
    if out.is_empty() {
        return Err(IoError::Content {
            path: path.into(),
            what: "no spike times".into(),
        });
    }
    Ok(out
        .into_iter()
        .map(|(k, v)| (k, v.into_iter().map(|x| x.0).collect()))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_column_and_trial_files() {
        let one = read_spike_trials("0.1\n0.2\n".as_bytes(), Path::new("s.csv")).unwrap();
        assert_eq!(one[""], [0.1, 0.2]);
        let t = read_spike_trials(
            "time_ms,trial\n100,a\n50,b\n200,a\n".as_bytes(),
            Path::new("s.csv"),
        )
        .unwrap();
        assert_eq!(t["a"], [0.1, 0.2]);
        assert_eq!(t["b"], [0.05]);
        let e = read_spike_trials(
            "time_s,trial\n0.2,a\n0.1,a\n".as_bytes(),
            Path::new("s.csv"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("s.csv:3") && e.contains("trial `a`"), "{e}");
    }
}
