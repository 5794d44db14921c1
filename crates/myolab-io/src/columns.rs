//! Numeric column files (CSV) such as myolab's own traces; recordings with units, trials
//! and roles are read by [`crate::csv_source`], spike lists by [`crate::spikes`].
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

/// The largest numeric table read whole (a recording streams instead).
pub const MAX_TABLE_BYTES: u64 = 256 << 20;

/// Read a CSV file of numeric columns. All rows must have the same number of fields.
pub fn read_numeric_table(path: &Path) -> Result<NumericTable, IoError> {
    let text = crate::input::read_text_bounded(path, MAX_TABLE_BYTES, "a numeric table")?;
    parse_numeric_table(path, &text)
}

/// As [`read_numeric_table`], from text already in memory (`path` names it in errors).
pub fn parse_numeric_table(path: &Path, text: &str) -> Result<NumericTable, IoError> {
    use crate::csvline::{parse_number, sniff_delimiter, split_fields, LineReader};
    let mut lines = LineReader::new(text.as_bytes(), path);
    let mut names: Vec<String> = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let mut rows = Vec::new();
    let mut delim = ',';
    while lines.advance()? {
        let line = lines.current();
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let no = lines.line_no();
        if columns.is_empty() {
            delim = sniff_delimiter(line);
        }
        let fields =
            split_fields(line, delim).map_err(|(c, m)| lines.error(format!("column {c}: {m}")))?;
        if columns.is_empty() {
            columns = vec![Vec::new(); fields.len()];
            if !fields.iter().all(|f| f.text.trim().parse::<f64>().is_ok()) {
                names = fields.iter().map(|f| f.text.to_string()).collect();
                let mut seen = std::collections::HashSet::new();
                for (i, n) in names.iter().enumerate() {
                    if n.is_empty() {
                        return Err(lines.error(format!("column {} has an empty header", i + 1)));
                    }
                    if !seen.insert(n) {
                        return Err(lines.error(format!("duplicate column `{n}`")));
                    }
                }
                continue;
            }
            names = (1..=fields.len()).map(|i| format!("column{i}")).collect();
        }
        if fields.len() != columns.len() {
            return Err(lines.error(crate::csvline::field_count_message(
                line,
                fields.len(),
                columns.len(),
                "first row",
            )));
        }
        for (j, f) in fields.iter().enumerate() {
            columns[j].push(parse_number(path, no, j + 1, &names[j], &f.text)?);
        }
        rows.push(no);
    }
    if rows.is_empty() {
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
        lines: rows,
    })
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

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let text = String::from_utf8_lossy(&bytes);
            let _ = parse(&text);
        }
    }
}
