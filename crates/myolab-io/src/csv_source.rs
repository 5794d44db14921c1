//! CSV recordings: units in the headers, one or more trials per file.
//!
//! Columns: a time column (a header whose name is `time` or `t`, any case, with a time
//! unit), then channels. A channel's role comes from its name (`force…`, `F43` → force,
//! `length…`, `L43`, `position…` → length, `stim…` → stimulus, `velocity…`, `activation`)
//! or, failing that, its unit; its trial from trailing digits of a one-letter name
//! (`F43`/`L43` → trial `43`). A column map overrides all of this.
//!
//! Comment lines `# key: value` above the header are read as metadata (muscle,
//! condition, trial, source, …); `myolab import` writes them.
//!
//! Row policy, stated once here:
//! - a row with a time value must have a number in every selected column (an empty cell is
//!   an error naming line and column);
//! - rows with no time value may only trail the table: they are dropped, and a warning says
//!   how many and which columns went on there (the Herzog & Leonard F50/L50 case). A timed
//!   row after an untimed one is an error.
//! - numbers follow [`crate::csvline::parse_number`].

use crate::csvline::{parse_number, sniff_delimiter, split_fields, LineReader};
use crate::recording::{ChannelInfo, Format, Header, Role, RowSource, TimeCheck};
use crate::units::{parse_unit, split_name_unit, Quantity};
use crate::IoError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::Path;

/// Which columns to read, given on the command line or in a TOML file:
///
/// ```toml
/// trial = "43"            # optional: the trial to read in a multi-trial file
/// [columns]               # optional: role = "header as in the file"
/// time = "Time (s)"
/// force = "F43 (N)"
/// length = "L43 (mm)"
/// [units]                 # optional: units for columns whose header has none
/// force = "N"
/// ```
#[derive(Debug, Clone, Default, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trial: Option<String>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub columns: BTreeMap<String, String>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub units: BTreeMap<String, String>,
    /// Gear ratio of the lever arm, for every format (workloopR's `fix_GR`): force × G,
    /// length ÷ G.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_ratio: Option<f64>,
    /// Multiply length by −1, for every format (workloopR's `invert_position`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub invert_position: bool,
}

impl ColumnMap {
    /// Whether the map changes nothing: no selection, no gear ratio, no inversion.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Whether the map selects columns, trials or units: that is for CSV files only.
    pub fn selects_columns(&self) -> bool {
        self.trial.is_some() || !self.columns.is_empty() || !self.units.is_empty()
    }
}

struct Selected {
    index: usize,
    factor: f64,
}

pub struct CsvSource<R> {
    lines: LineReader<R>,
    header: Header,
    delim: char,
    time: Selected,
    selected: Vec<Selected>,
    all_names: Vec<String>,
    n_fields: usize,
    time_check: TimeCheck,
    untimed: Option<(u64, u64, Vec<usize>)>,
}

fn role_from_name(name: &str) -> Option<Role> {
    let l = name.to_ascii_lowercase();
    let one_letter_trial =
        |c: char| l.starts_with(c) && l.len() > 1 && l[1..].chars().all(|d| d.is_ascii_digit());
    if l.starts_with("force") || one_letter_trial('f') {
        Some(Role::Force)
    } else if l.starts_with("length") || l.starts_with("position") || one_letter_trial('l') {
        Some(Role::Length)
    } else if l.starts_with("stim") {
        Some(Role::Stimulus)
    } else if l.starts_with("velocity") {
        Some(Role::Velocity)
    } else if l.starts_with("activation") {
        Some(Role::Activation)
    } else {
        None
    }
}

/// A column of no known role takes one from its unit: a length unit makes it the length, a
/// force unit the force.
fn role_by_unit(role: Role, unit: Quantity) -> Role {
    match (role, unit) {
        (Role::Other, Quantity::Length) => Role::Length,
        (Role::Other, Quantity::Force) => Role::Force,
        (r, _) => r,
    }
}

fn trial_of(name: &str) -> Option<String> {
    let mut chars = name.chars();
    let first = chars.next()?;
    let rest: String = chars.collect();
    (first.is_ascii_alphabetic() && !rest.is_empty() && rest.chars().all(|c| c.is_ascii_digit()))
        .then_some(rest)
}

impl<R: BufRead> CsvSource<R> {
    pub fn new(reader: R, path: &Path, map: &ColumnMap) -> Result<Self, IoError> {
        let mut lines = LineReader::new(reader, path);
        // comment lines `# key: value` before the header are metadata (myolab writes them)
        let mut metadata = BTreeMap::new();
        let header_line = loop {
            match lines.next_line()? {
                None => {
                    return Err(IoError::Content {
                        path: path.into(),
                        what: "the file is empty".into(),
                    })
                }
                Some(l) if l.trim_start().starts_with('#') => {
                    if let Some((k, v)) = l.trim_start().trim_start_matches('#').split_once(':') {
                        metadata.insert(k.trim().to_string(), v.trim().to_string());
                    }
                    continue;
                }
                Some(l) if l.trim().is_empty() => continue,
                Some(l) => break l.to_string(),
            }
        };
        let header_no = lines.line_no();
        let delim = sniff_delimiter(&header_line);
        let fields = split_fields(&header_line, delim)
            .map_err(|(c, m)| lines.error(format!("column {c}: {m}")))?;
        let names: Vec<String> = fields.iter().map(|f| f.text.to_string()).collect();
        let mut seen = BTreeMap::new();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(lines.error(format!("column {} has an empty header", i + 1)));
            }
            if let Some(j) = seen.insert(n.clone(), i) {
                return Err(lines.error(format!(
                    "duplicate column `{n}` (columns {} and {})",
                    j + 1,
                    i + 1
                )));
            }
        }
        let find = |name: &str| -> Result<usize, IoError> {
            names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| IoError::Content {
                    path: path.into(),
                    what: format!("no column `{name}` (columns: {})", names.join(", ")),
                })
        };
        for role in map.columns.keys().chain(map.units.keys()) {
            if role != "time" && Role::parse(role).is_none() {
                return Err(IoError::Content { path: path.into(), what: format!("column map: unknown role `{role}` (time, length, force, stimulus, velocity, activation, length_command, force_command, other)") });
            }
        }
        // the unit of a column: from its header, or from the map's [units] for its role
        let unit_of = |i: usize,
                       role_key: Option<&str>|
         -> Result<(String, f64, Quantity), IoError> {
            let (_, u) = split_name_unit(&names[i]);
            let sym = match (u, role_key.and_then(|r| map.units.get(r))) {
                (Some(u), _) => u,
                (None, Some(u)) => u.clone(),
                (None, None) => {
                    return Err(IoError::Format {
                        path: path.into(),
                        line: header_no,
                        message: format!("column {} `{}` has no unit: write it in the header (`{} (mm)`, `{}_mN`) or give it in the column map's [units]", i + 1, names[i], names[i], names[i]),
                    })
                }
            };
            // empty brackets (`STIM [ ]`, as labs' exports write a channel without a unit)
            // are a unit-less channel
            let unit = if sym.trim().is_empty() {
                parse_unit("1")
            } else {
                parse_unit(&sym)
            };
            let unit = unit.ok_or_else(|| IoError::Format {
                path: path.into(),
                line: header_no,
                message: format!("column {} `{}`: unknown unit `{sym}`", i + 1, names[i]),
            })?;
            Ok((unit.canonical.to_string(), unit.factor, unit.quantity))
        };

        // time column
        let time_index = match map.columns.get("time") {
            Some(n) => find(n)?,
            None => names
                .iter()
                .position(|n| matches!(split_name_unit(n).0.to_ascii_lowercase().as_str(), "time" | "t"))
                .ok_or_else(|| lines.error(format!("no time column (a header named `time` or `t` with a unit, e.g. `time_s`); columns: {}", names.join(", "))))?,
        };
        let (tu, tf, tq) = unit_of(time_index, Some("time"))?;
        if tq != Quantity::Time {
            return Err(lines.error(format!(
                "time column `{}` has unit `{tu}`, not a time unit",
                names[time_index]
            )));
        }
        let time = Selected {
            index: time_index,
            factor: tf,
        };

        // channels
        let mut channels = Vec::new();
        let mut selected = Vec::new();
        let warnings_for_add = std::cell::RefCell::new(Vec::new());
        let add = |i: usize,
                   role: Role,
                   role_key: Option<&str>,
                   channels: &mut Vec<ChannelInfo>,
                   selected: &mut Vec<Selected>|
         -> Result<(), IoError> {
            // pulse and activation channels are dimensionless: no unit needed
            let no_unit = split_name_unit(&names[i]).1.is_none()
                && !role_key.is_some_and(|r| map.units.contains_key(r));
            let (unit, factor, q) = match role {
                Role::Stimulus | Role::Activation if no_unit => {
                    ("1".to_string(), 1.0, Quantity::Dimensionless)
                }
                // a column of no known role may go without a unit; it is kept as read
                Role::Other if no_unit => ("?".to_string(), 1.0, Quantity::Dimensionless),
                _ => unit_of(i, role_key)?,
            };
            let role = role_by_unit(role, q);
            if unit == "?" {
                warnings_for_add.borrow_mut().push(format!(
                    "column {} `{}` has no unit and no known role: kept as read",
                    i + 1,
                    names[i]
                ));
            }
            channels.push(ChannelInfo {
                name: names[i].clone(),
                role,
                unit,
                trial: trial_of(&split_name_unit(&names[i]).0),
            });
            selected.push(Selected { index: i, factor });
            Ok(())
        };
        // columns the map names take their roles; every other column is mapped as without a
        // map, except to a role the map names (so `--column force="fGM [N]"` picks one of two
        // force channels and leaves time, length and stimulus to their headers)
        let mut named_roles = Vec::new();
        let mut named_columns = vec![time_index];
        for (role, col) in &map.columns {
            if role == "time" {
                continue;
            }
            let r = Role::parse(role).expect("checked above");
            let i = find(col)?;
            add(i, r, Some(role), &mut channels, &mut selected)?;
            named_roles.push(r);
            named_columns.push(i);
        }
        {
            let trials: std::collections::BTreeSet<String> = names
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != time_index)
                .filter_map(|(_, n)| trial_of(&split_name_unit(n).0))
                .collect();
            if let Some(t) = &map.trial {
                if !trials.contains(t) {
                    return Err(IoError::Content {
                        path: path.into(),
                        what: format!(
                            "no trial `{t}` (trials: {})",
                            trials.into_iter().collect::<Vec<_>>().join(", ")
                        ),
                    });
                }
            }
            // the trial to fill in from: the map's, else the one trial its named columns
            // belong to (`force = "F49 (N)"` in a multi-trial file brings `L49 (mm)`)
            let named_trials: std::collections::BTreeSet<String> = named_columns[1..]
                .iter()
                .filter_map(|&i| trial_of(&split_name_unit(&names[i]).0))
                .collect();
            let trial = map.trial.clone().or_else(|| {
                (named_trials.len() == 1)
                    .then(|| named_trials.iter().next().cloned())
                    .flatten()
            });
            for (i, name) in names.iter().enumerate() {
                if named_columns.contains(&i) {
                    continue;
                }
                let base = split_name_unit(name).0;
                if let Some(t) = &trial {
                    if trial_of(&base).as_deref() != Some(t) {
                        continue;
                    }
                }
                let role = role_from_name(&base).unwrap_or(Role::Other);
                if !named_roles.is_empty() {
                    // beside named columns, only the roles the map leaves open are filled in
                    // (by name, or by unit for a column of no known role)
                    let by_unit = match split_name_unit(name).1.as_deref().and_then(parse_unit) {
                        Some(u) => role_by_unit(role, u.quantity),
                        None => role,
                    };
                    if by_unit == Role::Other || named_roles.contains(&by_unit) {
                        continue;
                    }
                }
                let key = role.as_str();
                add(i, role, Some(key), &mut channels, &mut selected)?;
            }
            if trials.len() > 1 && map.trial.is_none() && named_roles.is_empty() {
                warnings_for_add.borrow_mut().push(format!(
                    "{} trials in one file ({}); select one with --trial",
                    trials.len(),
                    trials.iter().cloned().collect::<Vec<_>>().join(", ")
                ));
            }
        }
        let warnings = warnings_for_add.into_inner();
        let header = Header {
            format: Format::Csv,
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
            delim,
            time,
            selected,
            n_fields: names.len(),
            all_names: names,
            time_check: TimeCheck::default(),
            untimed: None,
        })
    }
}

impl<R: BufRead> RowSource for CsvSource<R> {
    fn header(&self) -> &Header {
        &self.header
    }

    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, IoError> {
        loop {
            if !self.lines.next_nonblank()? {
                return Ok(false);
            }
            self.lines.require_terminated()?;
            let line = self.lines.current();
            let line_no = self.lines.line_no();
            let fields = match split_fields(line, self.delim) {
                Ok(f) => f,
                Err((c, m)) => return Err(self.lines.error(format!("column {c}: {m}"))),
            };
            self.lines
                .check_width(fields.len(), self.n_fields, "header")?;
            let path = self.lines.path();
            let t_cell = &fields[self.time.index].text;
            if t_cell.trim().is_empty() {
                let continuing: Vec<usize> = fields
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| !f.text.trim().is_empty())
                    .map(|(i, _)| i)
                    .collect();
                let entry = self.untimed.get_or_insert((line_no, 0, Vec::new()));
                entry.1 += 1;
                for c in continuing {
                    if !entry.2.contains(&c) {
                        entry.2.push(c);
                    }
                }
                continue;
            }
            if let Some((first, _, _)) = &self.untimed {
                return Err(IoError::Format { path: path.to_path_buf(), line: line_no, message: format!("a timed row follows rows without time (from line {first}); rows without a time value may only trail the table") });
            }
            row.clear();
            let t = parse_number(
                path,
                line_no,
                self.time.index + 1,
                &self.all_names[self.time.index],
                t_cell,
            )? * self.time.factor;
            self.time_check.check(path, line_no, t)?;
            row.push(t);
            for s in &self.selected {
                let v = parse_number(
                    path,
                    line_no,
                    s.index + 1,
                    &self.all_names[s.index],
                    &fields[s.index].text,
                )?;
                row.push(v * s.factor);
            }
            return Ok(true);
        }
    }

    fn final_warnings(&mut self) -> Vec<String> {
        match &self.untimed {
            None => Vec::new(),
            Some((first, count, cols)) => {
                let names: Vec<&str> = cols.iter().map(|&c| self.all_names[c].as_str()).collect();
                vec![format!(
                    "dropped {count} rows from line {first} on that have no time value{}",
                    if names.is_empty() {
                        String::new()
                    } else {
                        format!(
                            " (columns {} go on there; their sampling rate is unknown)",
                            names.join(", ")
                        )
                    }
                )]
            }
        }
    }
}
