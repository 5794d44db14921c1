//! Configuration files as text: read with a size limit, parsed with located errors, and
//! errors found after parsing pointed at the line of the key that set the value.

use crate::error::{Error, Result};
use crate::locate as keys;
use std::path::Path;

/// Largest configuration file (experiment, plan, study configuration, column map) read.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// Read a configuration file as text: at most [`MAX_CONFIG_BYTES`] (so `/dev/zero` is an
/// error, not an exhausted memory), UTF-8, a byte-order mark dropped.
pub fn read_text(path: &Path) -> Result<String> {
    use std::io::Read;
    let text_err = |problem: String| Error::Text {
        path: path.to_path_buf(),
        problem,
    };
    // a FIFO, a device or a folder refused before it is opened (a FIFO would block)
    let file = myolab_io::input::open_regular(path).map_err(|e| match e {
        myolab_io::IoError::Io { cause, .. } => text_err(format!("cannot read: {cause}")),
        myolab_io::IoError::Content { what, .. } => text_err(what),
        other => text_err(other.to_string()),
    })?;
    let mut bytes = Vec::new();
    file.take(MAX_CONFIG_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| text_err(format!("cannot read: {e}")))?;
    if bytes.len() as u64 > MAX_CONFIG_BYTES {
        return Err(text_err(format!(
            "larger than {} MiB: not a configuration file",
            MAX_CONFIG_BYTES >> 20
        )));
    }
    let mut text = String::from_utf8(bytes).map_err(|e| {
        text_err(format!(
            "not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to() + 1
        ))
    })?;
    if text.starts_with('\u{feff}') {
        text.drain(..3);
    }
    Ok(text)
}

/// Parse a TOML document into `T`; errors name the file, line, column and key.
pub fn parse_toml<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
        let (line, column, key) = keys::refine(text, line, col, e.message());
        Error::Parse {
            path: path.to_path_buf(),
            line,
            column,
            key,
            message: e.message().to_string(),
        }
    })
}

/// Read and parse a TOML configuration file; returns the value and the text (for
/// [`locate`]).
pub fn load_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<(T, String)> {
    let text = read_text(path)?;
    let value = parse_toml(path, &text)?;
    Ok((value, text))
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

/// An error of the run that the file `path` (holding `text`) set up, named by that file: a
/// [`Error::Config`] becomes `file:line: [table] key: message` at the line of its key; any
/// other error gets the file's name in front, unless it names it already.
pub fn locate(path: &Path, text: &str, e: Error) -> Error {
    match e {
        Error::Config(c) => Error::Located {
            path: path.to_path_buf(),
            line: keys::key_line(text, &c.table, &c.key),
            table: c.table,
            key: c.key,
            message: c.message,
        },
        other => {
            // a run-time error (no equilibrium, a non-finite state, a failed Newton
            // iteration) still names the file that set the run up
            if other.to_string().contains(&path.display().to_string()) {
                other
            } else {
                Error::In {
                    path: path.to_path_buf(),
                    inner: Box::new(other),
                }
            }
        }
    }
}

/// TOML text with every float literal of more than 20 characters (`toml` writes an `f64` in
/// full positional form: 1e149 as 150 digits) rewritten in exponent form, the shortest that
/// reads back to the same `f64` (`{:e}`); strings and comments are left alone. So that a
/// file a person reads never holds a 300-digit number.
pub fn compact_floats(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let mut in_string: Option<char> = None;
        let mut token = String::new();
        let flush = |token: &mut String, out: &mut String| {
            if token.len() > 20 {
                if let Ok(v) = token.parse::<f64>() {
                    if v.is_finite() && token.contains('.') {
                        out.push_str(&format!("{v:e}"));
                        token.clear();
                        return;
                    }
                }
            }
            out.push_str(token);
            token.clear();
        };
        let mut comment = false;
        for c in line.chars() {
            if comment {
                out.push(c);
                continue;
            }
            match in_string {
                Some(q) => {
                    out.push(c);
                    if c == q {
                        in_string = None;
                    }
                }
                None if c == '"' || c == '\'' => {
                    flush(&mut token, &mut out);
                    in_string = Some(c);
                    out.push(c);
                }
                None if c == '#' => {
                    flush(&mut token, &mut out);
                    comment = true;
                    out.push(c);
                }
                None if c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E') => {
                    token.push(c)
                }
                None => {
                    flush(&mut token, &mut out);
                    out.push(c);
                }
            }
        }
        flush(&mut token, &mut out);
    }
    out
}

#[cfg(test)]
mod compact_tests {
    use super::compact_floats;

    #[test]
    fn long_floats_are_written_in_exponent_form_and_read_back_the_same() {
        let big = 4.98364872499919e149_f64;
        let tiny = 4.6525588895730435e-272_f64;
        #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
        struct T {
            a: f64,
            b: f64,
            c: f64,
            s: String,
        }
        let t = T {
            a: big,
            b: tiny,
            c: 0.25,
            s: "0.000000000000000000000000001".into(),
        };
        let text = toml::to_string(&t).unwrap();
        assert!(text.len() > 300, "{text}");
        let short = compact_floats(&text);
        assert!(short.len() < 120, "{short}");
        assert!(short.contains("c = 0.25"));
        let back: T = toml::from_str(&short).unwrap();
        assert_eq!(back, t);
    }
}
