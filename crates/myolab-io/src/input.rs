//! The input rule, in one place (docs/reliability.md): myolab opens only regular files, and
//! a whole-file read is bounded.
//!
//! A FIFO with no writer blocks `open` for ever, a device (`/dev/zero`) never ends, and a
//! folder is no file: each is refused by its metadata, before it is opened, naming the path
//! and what it is. A link is followed (to a regular file it is read; to `/dev/zero` it is
//! refused like `/dev/zero`). Whole-file reads ([`read_bounded`]) stop one byte past their
//! limit and refuse, so an endless or huge input is an error, not an exhausted memory.

use crate::IoError;
use std::fs::{self, File};
use std::io::Read;
use std::path::Path;

/// What a path that is not a regular file is, in words.
pub(crate) fn kind(m: &fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if m.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// Why an existing output path of metadata `m` is not written over: it is not a regular
/// file (the rename that replaces an output whole would put one in its place); `None` for a
/// regular file.
pub(crate) fn not_replaceable(m: &fs::Metadata) -> Option<String> {
    (!m.is_file()).then(|| {
        format!(
            "is {}, not a regular file: myolab writes only regular files (it would replace this one)",
            kind(m)
        )
    })
}

/// `path` opened for reading, where it is a regular file (after links); refused otherwise,
/// before it is opened.
pub fn open_regular(path: &Path) -> Result<File, IoError> {
    let m = fs::metadata(path).map_err(|e| IoError::io(path, e))?;
    if !m.is_file() {
        return Err(IoError::Content {
            path: path.to_path_buf(),
            what: format!(
                "is {}, not a regular file: myolab reads only regular files",
                kind(&m)
            ),
        });
    }
    File::open(path).map_err(|e| IoError::io(path, e))
}

/// The bytes of the regular file `path`, at most `limit`; a longer file is refused (what it
/// is named in the message: "an .osim model file").
pub fn read_bounded(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, IoError> {
    let file = open_regular(path)?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| IoError::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(IoError::Content {
            path: path.to_path_buf(),
            what: format!(
                "larger than {} bytes: too large for {what} (docs/reliability.md)",
                limit
            ),
        });
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_text_bounded(path: &Path, limit: u64, what: &str) -> Result<String, IoError> {
    String::from_utf8(read_bounded(path, limit, what)?).map_err(|e| IoError::Content {
        path: path.to_path_buf(),
        what: format!(
            "not UTF-8 text (byte {}): not {what}",
            e.utf8_error().valid_up_to() + 1
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_file_is_read_and_bounded() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        fs::write(&p, "12345").unwrap();
        assert_eq!(read_bounded(&p, 5, "a test").unwrap(), b"12345");
        let e = read_bounded(&p, 4, "a test").unwrap_err().to_string();
        assert!(
            e.contains("larger than 4 bytes: too large for a test"),
            "{e}"
        );
        fs::write(&p, [0xff, 0xfe]).unwrap();
        let e = read_text_bounded(&p, 10, "a test").unwrap_err().to_string();
        assert!(e.contains("not UTF-8 text (byte 1)"), "{e}");
    }

    #[test]
    fn folders_devices_and_fifos_are_refused_before_they_are_opened() {
        let d = tempfile::tempdir().unwrap();
        let e = open_regular(d.path()).unwrap_err().to_string();
        assert!(e.contains("is a folder, not a regular file"), "{e}");
        #[cfg(unix)]
        {
            let e = read_bounded(Path::new("/dev/zero"), 1 << 20, "a test")
                .unwrap_err()
                .to_string();
            assert!(e.contains("a character device"), "{e}");
            // a link to a device is the device
            let link = d.path().join("zero.osim");
            std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
            assert!(open_regular(&link)
                .unwrap_err()
                .to_string()
                .contains("device"));
            // a FIFO with no writer: refused at once (opening it would block)
            let fifo = d.path().join("pipe.csv");
            let made = std::process::Command::new("mkfifo").arg(&fifo).status();
            if made.is_ok_and(|s| s.success()) {
                let e = open_regular(&fifo).unwrap_err().to_string();
                assert!(e.contains("a FIFO"), "{e}");
            } else {
                eprintln!("skipped the FIFO case: mkfifo is not available");
            }
        }
    }
}
