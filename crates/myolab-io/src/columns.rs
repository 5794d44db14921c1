//! Numeric column files (CSV): spike-time lists and sampled traces.
//!
//! Policy: every cell where a number is required must parse as a finite decimal number
//! (`.` as decimal separator); NaN, infinities, empty cells and decimal commas are errors
//! that name the line and column. A first row that does not parse as numbers is a header.

use crate::IoError;
use std::path::Path;

/// A table of numeric columns with optional header names.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericTable {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
    /// File line of each data row (1-based), for error messages downstream.
    pub lines: Vec<u64>,
}

impl NumericTable {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }
}

fn parse_cell(
    path: &Path,
    line: u64,
    column: usize,
    name: &str,
    cell: &str,
) -> Result<f64, IoError> {
    let err = |reason| IoError::Value {
        path: path.to_path_buf(),
        line,
        column,
        name: name.to_string(),
        value: cell.to_string(),
        reason,
    };
    let t = cell.trim();
    if t.is_empty() {
        return Err(err("empty cell where a number is required"));
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(err("NaN and infinite values are not accepted")),
        Err(_) if t.contains(',') && t.replacen(',', ".", 1).parse::<f64>().is_ok() => {
            Err(err("decimal comma: use `.` as the decimal separator"))
        }
        Err(_) => Err(err("not a number")),
    }
}

/// Read a CSV file of numeric columns. All rows must have the same number of fields.
pub fn read_numeric_table(path: &Path) -> Result<NumericTable, IoError> {
    let text = std::fs::read_to_string(path).map_err(|e| IoError::io(path, e))?;
    parse_numeric_table(path, &text)
}

/// As [`read_numeric_table`], from text already in memory (`path` names it in errors).
pub fn parse_numeric_table(path: &Path, text: &str) -> Result<NumericTable, IoError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut names: Vec<String> = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let mut lines = Vec::new();
    let mut first = true;
    for rec in rdr.records() {
        let rec = rec.map_err(|e| csv_error(path, text, e))?;
        let line = rec.position().map_or(0, |p| p.line());
        if first {
            first = false;
            let numeric = rec.iter().all(|c| c.trim().parse::<f64>().is_ok());
            columns = vec![Vec::new(); rec.len()];
            if !numeric {
                names = rec.iter().map(|s| s.to_string()).collect();
                let mut seen = std::collections::HashSet::new();
                for (i, n) in names.iter().enumerate() {
                    if n.is_empty() {
                        return Err(IoError::Format {
                            path: path.into(),
                            line,
                            message: format!("column {} has an empty header", i + 1),
                        });
                    }
                    if !seen.insert(n) {
                        return Err(IoError::Format {
                            path: path.into(),
                            line,
                            message: format!("duplicate column `{n}`"),
                        });
                    }
                }
                continue;
            }
            names = (1..=rec.len()).map(|i| format!("column{i}")).collect();
        }
        for (j, cell) in rec.iter().enumerate() {
            columns[j].push(parse_cell(path, line, j + 1, &names[j], cell)?);
        }
        lines.push(line);
    }
    if lines.is_empty() {
        return Err(IoError::Content {
            path: path.into(),
            what: if names.is_empty() {
                "the file is empty".into()
            } else {
                "the header has no data rows".into()
            },
        });
    }
    Ok(NumericTable {
        names,
        columns,
        lines,
    })
}

fn csv_error(path: &Path, text: &str, e: csv::Error) -> IoError {
    let line = e.position().map_or(0, |p| p.line());
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            let raw = text
                .lines()
                .nth(line.saturating_sub(1) as usize)
                .unwrap_or("")
                .trim();
            // one extra field per number, each split at a comma: the file uses decimal commas
            let decimal_comma = *len == 2 * *expected_len
                && raw
                    .split(',')
                    .collect::<Vec<_>>()
                    .chunks(2)
                    .all(|c| c.join(".").trim().parse::<f64>().is_ok());
            if decimal_comma {
                format!("`{raw}`: {len} fields where the first row has {expected_len}; this looks like a decimal comma: use `.` as the decimal separator")
            } else {
                format!("{len} fields where the first row has {expected_len}")
            }
        }
        _ => e.to_string(),
    };
    IoError::Format {
        path: path.into(),
        line,
        message,
    }
}

/// Spike times in seconds: the first column (`time_s` or the only column), non-decreasing.
pub fn read_spike_times(path: &Path) -> Result<Vec<f64>, IoError> {
    let t = read_numeric_table(path)?;
    let i = t
        .names
        .iter()
        .position(|n| n == "time_s" || n == "spike_time_s")
        .unwrap_or(0);
    let times = t.columns[i].clone();
    check_increasing(path, &t, i, false)?;
    Ok(times)
}

/// A sampled trace: the time column (`time_s`, else the first) and the value column
/// `value` (or the second column). Time must increase strictly.
pub fn read_time_series(path: &Path, value: Option<&str>) -> Result<(Vec<f64>, Vec<f64>), IoError> {
    let t = read_numeric_table(path)?;
    if t.columns.len() < 2 {
        return Err(IoError::Content {
            path: path.into(),
            what: "needs a time column and a value column".into(),
        });
    }
    let ti = t.names.iter().position(|n| n == "time_s").unwrap_or(0);
    let vi = match value {
        Some(name) => t
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| IoError::Content {
                path: path.into(),
                what: format!("no column `{name}` (columns: {})", t.names.join(", ")),
            })?,
        None => (0..t.columns.len())
            .find(|&i| i != ti)
            .expect("two columns"),
    };
    check_increasing(path, &t, ti, true)?;
    Ok((t.columns[ti].clone(), t.columns[vi].clone()))
}

fn check_increasing(
    path: &Path,
    t: &NumericTable,
    col: usize,
    strict: bool,
) -> Result<(), IoError> {
    let c = &t.columns[col];
    for i in 1..c.len() {
        if c[i] < c[i - 1] || (strict && c[i] == c[i - 1]) {
            return Err(IoError::Format {
                path: path.into(),
                line: t.lines[i],
                message: format!(
                    "`{}` must increase{}: {} follows {} (line {})",
                    t.names[col],
                    if strict { " strictly" } else { "" },
                    c[i],
                    c[i - 1],
                    t.lines[i - 1]
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn parse(text: &str) -> Result<NumericTable, IoError> {
        parse_numeric_table(Path::new("x.csv"), text)
    }

    #[test]
    fn header_is_detected_and_values_parsed() {
        let t = parse("time_s,length_mm\n0,1.5\n0.1,1.6\n").unwrap();
        assert_eq!(t.names, ["time_s", "length_mm"]);
        assert_eq!(t.column("length_mm").unwrap(), [1.5, 1.6]);
        assert_eq!(t.lines, [2, 3]);
        let t = parse("0.1\n0.2\n").unwrap();
        assert_eq!(t.columns[0], [0.1, 0.2]);
    }

    #[test]
    fn errors_name_line_column_and_value() {
        let e = parse("a,b\n1,2\n3,x\n").unwrap_err().to_string();
        assert_eq!(e, "x.csv:3: column 2 (`b`): not a number: `x`");
        let e = parse("a,b\n1,2\n3,NaN\n").unwrap_err().to_string();
        assert!(e.contains(":3: column 2") && e.contains("NaN"), "{e}");
        let e = parse("a\n1\n\"2,5\"\n").unwrap_err().to_string();
        assert!(e.contains("decimal comma"), "{e}");
        let e = parse("a,b\n1,2\n3\n").unwrap_err().to_string();
        assert!(
            e.contains(":3:") && e.contains("1 fields where the first row has 2"),
            "{e}"
        );
        let e = parse("a,a\n1,2\n").unwrap_err().to_string();
        assert!(e.contains("duplicate column `a`"), "{e}");
        assert!(parse("").unwrap_err().to_string().contains("empty"));
        assert!(parse("a,b\n")
            .unwrap_err()
            .to_string()
            .contains("no data rows"));
    }

    #[test]
    fn time_must_increase_and_both_values_are_reported() {
        let dir = std::env::temp_dir().join(format!("myolab-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.csv");
        std::fs::write(&p, "time_s,v\n0,1\n0.2,1\n0.1,1\n").unwrap();
        let e = read_time_series(&p, None).unwrap_err().to_string();
        assert!(e.contains(":4:") && e.contains("0.1 follows 0.2"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let text = String::from_utf8_lossy(&bytes);
            let _ = parse(&text);
        }
    }
}
