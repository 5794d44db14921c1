//! A line-oriented CSV tokenizer with exact error positions.
//!
//! Lab exports are numeric tables, one record per line; quoted fields may hold the
//! delimiter but never a line break. Owning the tokenizer lets every error name its line and
//! column, lets an unterminated quote be an error instead of swallowing the rest of the file,
//! and lets the readers stream one line at a time (memory bounded by [`MAX_LINE_BYTES`]).

use crate::IoError;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Longest line a reader accepts; the streaming memory bound of every text reader.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// One field of a line: its text (quotes removed) and its 1-based column number.
#[derive(Debug, Clone, PartialEq)]
pub struct Field<'a> {
    pub text: std::borrow::Cow<'a, str>,
    pub column: usize,
}

/// Split `line` at `delim`, honouring double quotes (`""` inside quotes is a quote).
pub fn split_fields(line: &str, delim: char) -> Result<Vec<Field<'_>>, (usize, &'static str)> {
    let mut out = Vec::new();
    let mut column = 1;
    let mut rest = line;
    loop {
        if let Some(inner) = rest
            .trim_start_matches([' ', '\t'])
            .strip_prefix('"')
            .filter(|_| delim != '\t' || !rest.starts_with('\t'))
        {
            let mut text = String::new();
            let mut chars = inner.char_indices();
            let mut end = None;
            while let Some((i, c)) = chars.next() {
                if c == '"' {
                    if inner[i + 1..].starts_with('"') {
                        text.push('"');
                        chars.next();
                    } else {
                        end = Some(i + 1);
                        break;
                    }
                } else {
                    text.push(c);
                }
            }
            let Some(e) = end else {
                return Err((column, "unterminated quote"));
            };
            out.push(Field {
                text: text.into(),
                column,
            });
            let after = inner[e..].trim_start_matches(|c| c == ' ' || (c == '\t' && delim != '\t'));
            if after.is_empty() {
                return Ok(out);
            }
            match after.strip_prefix(delim) {
                Some(r) => rest = r,
                None => return Err((column, "text after a closing quote")),
            }
        } else {
            match rest.find(delim) {
                Some(i) => {
                    out.push(Field {
                        text: rest[..i].trim().into(),
                        column,
                    });
                    rest = &rest[i + delim.len_utf8()..];
                }
                None => {
                    out.push(Field {
                        text: rest.trim().into(),
                        column,
                    });
                    return Ok(out);
                }
            }
        }
        column += 1;
    }
}

/// Reads lines (LF or CRLF), counting them, refusing over-long lines and invalid UTF-8.
pub struct LineReader<R> {
    inner: R,
    path: PathBuf,
    line_no: u64,
    buf: Vec<u8>,
    terminated: bool,
}

impl<R: BufRead> LineReader<R> {
    pub fn new(inner: R, path: &Path) -> Self {
        Self {
            inner,
            path: path.to_path_buf(),
            line_no: 0,
            buf: Vec::new(),
            terminated: true,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of the line last returned (1-based).
    pub fn line_no(&self) -> u64 {
        self.line_no
    }

    /// The next line without its terminator, or `None` at the end of the input.
    pub fn next_line(&mut self) -> Result<Option<&str>, IoError> {
        if self.advance()? {
            Ok(Some(self.current()))
        } else {
            Ok(None)
        }
    }

    /// The line read by the last successful [`Self::advance`].
    pub fn current(&self) -> &str {
        // advance() checked that the buffer is UTF-8
        std::str::from_utf8(&self.buf).unwrap_or("")
    }

    /// Read the next line; `false` at the end of the input.
    pub fn advance(&mut self) -> Result<bool, IoError> {
        self.buf.clear();
        let n = std::io::Read::take(&mut self.inner, MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut self.buf)
            .map_err(|e| IoError::io(&self.path, e))?;
        if n == 0 {
            return Ok(false);
        }
        self.line_no += 1;
        if self.buf.len() > MAX_LINE_BYTES {
            return Err(self.error(format!("line longer than {MAX_LINE_BYTES} bytes")));
        }
        self.terminated = self.buf.last() == Some(&b'\n');
        while matches!(self.buf.last(), Some(b'\n' | b'\r')) {
            self.buf.pop();
        }
        // a byte-order mark (spreadsheets' "CSV UTF-8") is not part of the text
        if self.line_no == 1 && self.buf.starts_with(&[0xEF, 0xBB, 0xBF]) {
            self.buf.drain(..3);
        }
        match std::str::from_utf8(&self.buf) {
            Ok(_) => Ok(true),
            Err(e) => Err(self.error(format!(
                "not UTF-8 text (byte {} of the line)",
                e.valid_up_to() + 1
            ))),
        }
    }

    /// Whether the line last read ended with a line break. The last line of a file that
    /// was cut short (a copy interrupted, a recording stopped mid-write) does not.
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// Error unless the line last read ended with a line break: in a recording, a last
    /// line without one is taken to be cut short (`9.04716` read as `9`).
    pub fn require_terminated(&self) -> Result<(), IoError> {
        if self.terminated {
            Ok(())
        } else {
            Err(self.error(
                "the file ends inside this line (no line break after it): it looks cut short; \
                 a recording's last line ends with a line break"
                    .into(),
            ))
        }
    }

    /// Advance to the next line that is not blank; `false` at the end of the input.
    pub fn next_nonblank(&mut self) -> Result<bool, IoError> {
        while self.advance()? {
            if !self.current().trim().is_empty() {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Error unless the current line has `want` fields (`header` names what set `want`).
    pub fn check_width(&self, got: usize, want: usize, header: &str) -> Result<(), IoError> {
        if got == want {
            Ok(())
        } else {
            Err(self.error(field_count_message(self.current(), got, want, header)))
        }
    }

    pub fn error(&self, message: String) -> IoError {
        IoError::Format {
            path: self.path.clone(),
            line: self.line_no,
            message,
        }
    }
}

/// Parse a number where one is required. Policy (the same in every reader): finite decimal
/// numbers with `.` as separator; NaN, infinities, empty cells and decimal commas are errors.
pub fn parse_number(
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

/// The message for a row whose field count differs from the header's, with a hint when
/// the extra fields look like numbers split at decimal commas.
pub fn field_count_message(line: &str, got: usize, want: usize, header: &str) -> String {
    let looks_decimal = got > want
        && line
            .as_bytes()
            .windows(3)
            .any(|w| w[0].is_ascii_digit() && w[1] == b',' && w[2].is_ascii_digit());
    let hint = if looks_decimal {
        "; if this looks like a decimal comma, use `.` as the decimal separator"
    } else {
        ""
    };
    format!(
        "`{}`: {got} fields where the {header} has {want}{hint}",
        line.trim()
    )
}

/// Pick the delimiter from a header line: tab, then semicolon, else comma.
pub fn sniff_delimiter(header: &str) -> char {
    if header.contains('\t') {
        '\t'
    } else if header.contains(';') && !header.contains(',') {
        ';'
    } else {
        ','
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_quotes_and_reports_columns() {
        let f = split_fields("a, \"b,c\" ,d", ',').unwrap();
        assert_eq!(
            f.iter().map(|x| x.text.as_ref()).collect::<Vec<_>>(),
            ["a", "b,c", "d"]
        );
        assert_eq!(
            split_fields("\"a\"x,b", ',').unwrap_err(),
            (1, "text after a closing quote")
        );
        let f = split_fields("a,\"b,c\",\"say \"\"hi\"\"\"", ',').unwrap();
        assert_eq!(
            f.iter().map(|x| x.text.as_ref()).collect::<Vec<_>>(),
            ["a", "b,c", "say \"hi\""]
        );
        assert_eq!(f[2].column, 3);
        assert_eq!(
            split_fields("1,\"2", ',').unwrap_err(),
            (2, "unterminated quote")
        );
        assert_eq!(split_fields("", ',').unwrap().len(), 1);
    }

    #[test]
    fn a_byte_order_mark_is_dropped_and_a_cut_last_line_is_seen() {
        let mut r = LineReader::new("\u{feff}time_s\n1\n9.0".as_bytes(), Path::new("x"));
        assert_eq!(r.next_line().unwrap(), Some("time_s"));
        assert!(r.terminated());
        assert_eq!(r.next_line().unwrap(), Some("1"));
        assert_eq!(r.next_line().unwrap(), Some("9.0"));
        assert!(!r.terminated());
        let e = r.require_terminated().unwrap_err().to_string();
        assert!(e.contains("x:3") && e.contains("cut short"), "{e}");
    }

    #[test]
    fn lines_handle_crlf_and_count() {
        let mut r = LineReader::new("a\r\nb\nc".as_bytes(), Path::new("x"));
        assert_eq!(r.next_line().unwrap(), Some("a"));
        assert_eq!(r.next_line().unwrap(), Some("b"));
        assert_eq!(r.next_line().unwrap(), Some("c"));
        assert_eq!(r.line_no(), 3);
        assert_eq!(r.next_line().unwrap(), None);
    }
}
