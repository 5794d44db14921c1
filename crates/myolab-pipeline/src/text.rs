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
    let file = std::fs::File::open(path).map_err(|e| text_err(format!("cannot read: {e}")))?;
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
