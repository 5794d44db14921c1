//! Atomic file output: write to a new temporary file in the target's directory
//! (`create_new`), flush and sync it, rename it over the target, then sync the directory.
//! A target that exists and is not a regular file (a device, a FIFO) is refused. A crash or
//! an error leaves either the old file or the new one, never a truncated one; the temporary file is removed on error, and one left
//! by a killed process is removed by the next command that writes into the same folder
//! ([`crate::output::remove_stale_temporaries`]). A replaced file keeps its permissions.

use crate::IoError;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Write `path` atomically with the bytes produced by `fill`.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), IoError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| IoError::io(path, std::io::Error::other("not a file path")))?
        .to_string_lossy();
    // the rule of the output check once more, where every file output passes: a target
    // that exists and is not a regular file (a device, a FIFO, a folder) is not replaced
    if let Some(what) = fs::metadata(path)
        .ok()
        .and_then(|m| crate::input::not_replaceable(&m))
    {
        return Err(IoError::Content {
            path: path.to_path_buf(),
            what,
        });
    }
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        // a new file, never one that is there (a leftover of this process id's earlier
        // run is removed first: it is ours by its name)
        let create = || {
            fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
        };
        let file = match create() {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                fs::remove_file(&tmp)?;
                create()?
            }
            other => other?,
        };
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        // a replaced file keeps its mode (the rename would otherwise give it the default)
        if let Ok(m) = fs::metadata(path) {
            fs::set_permissions(&tmp, m.permissions())?;
        }
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(IoError::io(path, e));
    }
    sync_dir(dir);
    Ok(())
}

/// Make a rename in `dir` durable: fsync the folder itself (POSIX keeps a new name only once
/// its directory is synced; a crash just after the rename could otherwise lose it). Where a
/// folder cannot be opened or synced (not every platform and filesystem allows it) the
/// rename stands as the filesystem keeps it.
pub fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// [`write_atomic`] for a string.
pub fn write_string_atomic(path: &Path, text: &str) -> Result<(), IoError> {
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        write_string_atomic(&p, "good\n").unwrap();
        let err = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(err.is_err());
        assert_eq!(fs::read_to_string(&p).unwrap(), "good\n");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_not_replaced_by_a_regular_file() {
        // refused before anything is created beside it: /dev/null stays a device
        let e = write_string_atomic(Path::new("/dev/null"), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("a character device, not a regular file"), "{e}");
        use std::os::unix::fs::FileTypeExt;
        assert!(fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
    }

    #[test]
    fn a_leftover_temporary_of_this_process_is_replaced_not_written_into() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        let tmp = dir
            .path()
            .join(format!(".out.csv.{}.tmp", std::process::id()));
        fs::write(&tmp, "stale and longer than the new text\n").unwrap();
        write_string_atomic(&p, "new\n").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "new\n");
        assert!(!tmp.exists());
    }
}
