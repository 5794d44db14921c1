//! The output rule, in one place (docs/reliability.md).
//!
//! Every command declares what it reads and what it writes before it does any work, and
//! [`Outputs::check`] refuses, naming both paths:
//!
//! - an output that is one of the inputs (same file, by path or by inode), or a folder
//!   output that contains an input: nothing writes over what it reads;
//! - two outputs on one path;
//! - an output file whose folder does not exist, that is a folder, a symbolic link, a
//!   device, FIFO or socket (anything but a regular file), or read-only; an output folder
//!   that is anything but a folder;
//! - an existing output folder that holds files myolab did not write (no [`MARKER`]).
//!
//! It also removes the temporaries that killed runs of earlier processes left in the output
//! folders ([`remove_stale_temporaries`]). Multi-file outputs are built in a [`StagedDir`]
//! beside their target and renamed into place only when the command succeeded, so a
//! failure leaves the target as it was.

use crate::IoError;
use std::fs;
use std::path::{Component, Path, PathBuf};

/// The file that marks a folder as written by a myolab command (it names the command).
pub const MARKER: &str = ".myolab-output";

#[derive(Debug, Clone)]
struct Named {
    what: String,
    path: PathBuf,
}

/// What a command reads and writes; see the module documentation.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    reads: Vec<Named>,
    files: Vec<Named>,
    dirs: Vec<Named>,
}

impl Outputs {
    pub fn new() -> Self {
        Self::default()
    }

    /// An input file (or folder of inputs); `what` names it in messages (`"plan"`).
    pub fn reads(mut self, what: impl Into<String>, path: &Path) -> Self {
        self.reads.push(Named {
            what: what.into(),
            path: path.to_path_buf(),
        });
        self
    }

    /// Several inputs under one name.
    pub fn reads_all<'a>(
        mut self,
        what: &str,
        paths: impl IntoIterator<Item = &'a PathBuf>,
    ) -> Self {
        for p in paths {
            self = self.reads(what, p);
        }
        self
    }

    /// An output file; `what` names it in messages (`"--out"`).
    pub fn file(mut self, what: impl Into<String>, path: &Path) -> Self {
        self.files.push(Named {
            what: what.into(),
            path: path.to_path_buf(),
        });
        self
    }

    /// An optional output file.
    pub fn maybe_file(self, what: impl Into<String>, path: Option<&Path>) -> Self {
        match path {
            Some(p) => self.file(what, p),
            None => self,
        }
    }

    /// An optional input.
    pub fn maybe_reads(self, what: impl Into<String>, path: Option<&Path>) -> Self {
        match path {
            Some(p) => self.reads(what, p),
            None => self,
        }
    }

    /// An optional output folder.
    pub fn maybe_dir(self, what: impl Into<String>, path: Option<&Path>) -> Self {
        match path {
            Some(p) => self.dir(what, p),
            None => self,
        }
    }

    /// An output folder that the command owns whole (written through a [`StagedDir`]).
    pub fn dir(mut self, what: impl Into<String>, path: &Path) -> Self {
        self.dirs.push(Named {
            what: what.into(),
            path: path.to_path_buf(),
        });
        self
    }

    /// Apply the rule; see the module documentation. Also removes stale temporaries of dead
    /// processes from every output's folder.
    pub fn check(&self) -> Result<(), IoError> {
        let refuse = |path: &Path, what: String| IoError::Content {
            path: path.to_path_buf(),
            what,
        };
        let reads: Vec<(PathBuf, &Named)> =
            self.reads.iter().map(|r| (identity(&r.path), r)).collect();
        let mut outs: Vec<(PathBuf, &Named)> = Vec::new();
        for f in &self.files {
            let id = identity(&f.path);
            let meta = fs::symlink_metadata(&f.path);
            if let Ok(m) = &meta {
                if m.file_type().is_symlink() {
                    return Err(refuse(&f.path, format!("{} is a symbolic link: myolab writes neither through nor over links; name the file itself", f.what)));
                }
                if m.is_dir() {
                    return Err(refuse(
                        &f.path,
                        format!("{} is a folder, where a file is expected", f.what),
                    ));
                }
                // a device or FIFO would be replaced (`--out /dev/null` once was)
                if let Some(why) = crate::input::not_replaceable(m) {
                    return Err(refuse(&f.path, format!("{} {why}; name a file", f.what)));
                }
                if m.permissions().readonly() {
                    return Err(refuse(
                        &f.path,
                        format!("{} exists and is read-only: it is not replaced", f.what),
                    ));
                }
            }
            let parent = parent_of(&f.path);
            if !parent.is_dir() {
                return Err(refuse(
                    &f.path,
                    format!(
                        "{}: the folder `{}` does not exist",
                        f.what,
                        parent.display()
                    ),
                ));
            }
            for (rid, r) in &reads {
                if *rid == id || same_file(&r.path, &f.path) {
                    return Err(refuse(
                        &f.path,
                        format!(
                            "{} is also the {} this command reads ({}): refusing to write over it",
                            f.what,
                            r.what,
                            r.path.display()
                        ),
                    ));
                }
            }
            outs.push((id, f));
        }
        for d in &self.dirs {
            let id = identity(&d.path);
            for (rid, r) in &reads {
                if rid.starts_with(&id) {
                    return Err(refuse(
                        &d.path,
                        format!(
                            "{} contains the {} this command reads ({}): refusing to write over it",
                            d.what,
                            r.what,
                            r.path.display()
                        ),
                    ));
                }
            }
            match fs::symlink_metadata(&d.path) {
                Ok(m) if !m.is_dir() => {
                    return Err(refuse(
                        &d.path,
                        format!("{} exists and is not a folder", d.what),
                    ))
                }
                Ok(_) => {
                    if !is_ours_or_empty(&d.path) {
                        return Err(refuse(
                            &d.path,
                            format!(
                                "{} holds files that myolab did not write (no `{MARKER}`): \
                                 choose a new or empty folder",
                                d.what
                            ),
                        ));
                    }
                }
                Err(_) => {}
            }
            outs.push((id, d));
        }
        for (i, (a, na)) in outs.iter().enumerate() {
            for (b, nb) in &outs[..i] {
                if a == b || a.starts_with(b) || b.starts_with(a) {
                    return Err(refuse(
                        &na.path,
                        format!(
                            "{} and {} name the same place ({} and {}): give each output its own path",
                            nb.what,
                            na.what,
                            nb.path.display(),
                            na.path.display()
                        ),
                    ));
                }
            }
        }
        for f in &self.files {
            remove_stale_temporaries(&parent_of(&f.path));
        }
        for d in &self.dirs {
            remove_stale_temporaries(&parent_of(&d.path));
        }
        Ok(())
    }
}

/// The folder a path lives in (`.` for a bare file name).
pub fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// An absolute, symlink-resolved name for `path`, also when it does not exist yet: the
/// deepest existing ancestor is canonicalised and the rest appended.
pub fn identity(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(c) = fs::canonicalize(cur) {
            let mut out = c;
            for comp in rest.iter().rev() {
                match comp {
                    Component::ParentDir => {
                        out.pop();
                    }
                    Component::CurDir => {}
                    c => out.push(c.as_os_str()),
                }
            }
            return out;
        }
        match (cur.parent(), cur.components().next_back()) {
            (Some(p), Some(c)) => {
                rest.push(c);
                cur = p;
            }
            _ => return abs,
        }
    }
}

#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &Path, _: &Path) -> bool {
    false
}

fn is_ours_or_empty(dir: &Path) -> bool {
    dir.join(MARKER).is_file() || fs::read_dir(dir).map_or(false, |mut it| it.next().is_none())
}

/// Whether process `pid` is alive. Where that cannot be told (no `/proc`), it is taken to
/// be alive, so that nothing of a running process is ever removed.
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc_root = Path::new("/proc");
    if !proc_root.join("self").exists() {
        return true;
    }
    proc_root.join(pid.to_string()).exists()
}

/// The process id in a temporary's name `.NAME.PID.tmp` or `.NAME.PID.tmpdir` /
/// `.NAME.PID.old`, if it is one.
fn temporary_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let stem = rest
        .strip_suffix(".tmp")
        .or_else(|| rest.strip_suffix(".tmpdir"))
        .or_else(|| rest.strip_suffix(".old"))?;
    let (_, pid) = stem.rsplit_once('.')?;
    pid.parse().ok()
}

/// Remove, from `dir`, the temporaries of myolab's writers whose process is dead: a killed
/// run's `.NAME.PID.tmp` files and `.NAME.PID.tmpdir` folders. Returns how many it removed.
/// Errors are ignored (a temporary that cannot be removed is left for the next run).
pub fn remove_stale_temporaries(dir: &Path) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = temporary_pid(&name.to_string_lossy()) else {
            continue;
        };
        if process_alive(pid) {
            continue;
        }
        let p = e.path();
        let ok = if p.is_dir() {
            fs::remove_dir_all(&p).is_ok()
        } else {
            fs::remove_file(&p).is_ok()
        };
        removed += ok as usize;
    }
    removed
}

/// A multi-file output built beside its target and renamed into place by
/// [`StagedDir::commit`]. Dropped without a commit (an error, a panic), it removes itself
/// and leaves the target as it was.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    tmp: PathBuf,
    command: String,
    committed: bool,
}

impl StagedDir {
    /// Start building `target` for `command` (written into the [`MARKER`]). The target
    /// must satisfy [`Outputs::check`] (checked again here).
    pub fn begin(target: &Path, command: &str) -> Result<Self, IoError> {
        Outputs::new().dir("the output folder", target).check()?;
        let parent = parent_of(target);
        fs::create_dir_all(&parent).map_err(|e| IoError::io(&parent, e))?;
        let name = target
            .file_name()
            .ok_or_else(|| IoError::Content {
                path: target.into(),
                what: "not a folder name".into(),
            })?
            .to_string_lossy()
            .into_owned();
        let tmp = parent.join(format!(".{name}.{}.tmpdir", std::process::id()));
        if tmp.exists() {
            fs::remove_dir_all(&tmp).map_err(|e| IoError::io(&tmp, e))?;
        }
        fs::create_dir(&tmp).map_err(|e| IoError::io(&tmp, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            command: command.to_string(),
            committed: false,
        })
    }

    /// Where the files go while the command runs.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The final folder (for messages).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Put the finished folder in place of the target. An earlier output of myolab at the
    /// target is replaced whole (renamed aside, then removed); anything else is refused.
    pub fn commit(mut self) -> Result<(), IoError> {
        crate::atomic::write_string_atomic(
            &self.tmp.join(MARKER),
            &format!("written by `myolab {}`\n", self.command),
        )?;
        let old = if self.target.exists() {
            if !is_ours_or_empty(&self.target) {
                return Err(IoError::Content {
                    path: self.target.clone(),
                    what: format!("the output folder now holds files that myolab did not write (no `{MARKER}`): not replaced"),
                });
            }
            let name = self.target.file_name().expect("checked").to_string_lossy();
            let old = parent_of(&self.target).join(format!(".{name}.{}.old", std::process::id()));
            fs::rename(&self.target, &old).map_err(|e| IoError::io(&self.target, e))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = fs::rename(&self.tmp, &self.target) {
            if let Some(old) = &old {
                let _ = fs::rename(old, &self.target);
            }
            return Err(IoError::io(&self.target, e));
        }
        self.committed = true;
        crate::atomic::sync_dir(&parent_of(&self.target));
        if let Some(old) = old {
            let _ = fs::remove_dir_all(old);
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(e: IoError) -> String {
        e.to_string()
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_with_both_paths() {
        let d = tempfile::tempdir().unwrap();
        let x = d.path().join("x.toml");
        fs::write(&x, "a").unwrap();
        // the same file under another spelling
        let other = d.path().join(".").join("x.toml");
        let e = msg(Outputs::new()
            .reads("experiment", &x)
            .file("--out", &other)
            .check()
            .unwrap_err());
        assert!(
            e.contains("--out") && e.contains("experiment") && e.contains("x.toml"),
            "{e}"
        );
        // a hard link is the same file too
        let link = d.path().join("y.toml");
        fs::hard_link(&x, &link).unwrap();
        assert!(Outputs::new()
            .reads("plan", &x)
            .file("--out", &link)
            .check()
            .is_err());
    }

    #[test]
    fn a_folder_output_holding_an_input_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let data = d.path().join("data");
        fs::create_dir(&data).unwrap();
        let rec = data.join("passive.csv");
        fs::write(&rec, "t").unwrap();
        let e = msg(Outputs::new()
            .reads("recording", &rec)
            .dir("--out", &data)
            .check()
            .unwrap_err());
        assert!(e.contains("passive.csv"), "{e}");
    }

    #[test]
    fn two_outputs_on_one_path_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.svg");
        let e = msg(Outputs::new()
            .file("--out", &p)
            .file("--plot", &p)
            .check()
            .unwrap_err());
        assert!(e.contains("--out and --plot"), "{e}");
    }

    #[test]
    fn missing_folder_symlink_and_read_only_are_refused_before_work() {
        let d = tempfile::tempdir().unwrap();
        let e = msg(Outputs::new()
            .file("--plot", Path::new("/nonexistent/x.svg"))
            .check()
            .unwrap_err());
        assert!(e.contains("does not exist"), "{e}");
        #[cfg(unix)]
        {
            let target = d.path().join("t.csv");
            fs::write(&target, "keep").unwrap();
            let link = d.path().join("l.csv");
            std::os::unix::fs::symlink(&target, &link).unwrap();
            let e = msg(Outputs::new().file("--out", &link).check().unwrap_err());
            assert!(e.contains("symbolic link"), "{e}");
            // a device or a FIFO would be replaced by the rename: refused (issue 37)
            let e = msg(Outputs::new()
                .file("--out", Path::new("/dev/null"))
                .check()
                .unwrap_err());
            assert!(
                e.contains("--out is a character device, not a regular file"),
                "{e}"
            );
            let fifo = d.path().join("pipe.csv");
            let made = std::process::Command::new("mkfifo").arg(&fifo).status();
            if made.is_ok_and(|s| s.success()) {
                let e = msg(Outputs::new().file("--out", &fifo).check().unwrap_err());
                assert!(e.contains("a FIFO (named pipe), not a regular file"), "{e}");
                let e = msg(Outputs::new().dir("--out", &fifo).check().unwrap_err());
                assert!(e.contains("exists and is not a folder"), "{e}");
            }
        }
        let ro = d.path().join("ro.csv");
        fs::write(&ro, "keep").unwrap();
        let mut perm = fs::metadata(&ro).unwrap().permissions();
        perm.set_readonly(true);
        fs::set_permissions(&ro, perm).unwrap();
        // root ignores modes, but the rule does not
        let e = msg(Outputs::new().file("--out", &ro).check().unwrap_err());
        assert!(e.contains("read-only"), "{e}");
    }

    #[test]
    fn foreign_folders_are_refused_ours_are_replaced_whole() {
        let d = tempfile::tempdir().unwrap();
        let target = d.path().join("out");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("notes.txt"), "mine").unwrap();
        assert!(StagedDir::begin(&target, "validate").is_err());
        fs::remove_file(target.join("notes.txt")).unwrap();
        let s = StagedDir::begin(&target, "validate").unwrap();
        fs::write(s.path().join("summary.csv"), "1").unwrap();
        s.commit().unwrap();
        assert!(target.join(MARKER).is_file());
        // a second run replaces the first whole: no stale file of the first survives
        let s = StagedDir::begin(&target, "validate").unwrap();
        fs::write(s.path().join("other.csv"), "2").unwrap();
        s.commit().unwrap();
        assert!(!target.join("summary.csv").exists());
        assert!(target.join("other.csv").exists());
        // a failed run leaves the folder as it was, and no temporary
        let s = StagedDir::begin(&target, "validate").unwrap();
        fs::write(s.path().join("partial.csv"), "3").unwrap();
        drop(s);
        assert!(target.join("other.csv").exists() && !target.join("partial.csv").exists());
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed_live_ones_kept() {
        let d = tempfile::tempdir().unwrap();
        // a pid above the kernel's maximum (4194304) is never alive
        let dead = d.path().join(".trace.csv.4999999.tmp");
        let dead_dir = d.path().join(".out.4999999.tmpdir");
        let live = d
            .path()
            .join(format!(".trace.csv.{}.tmp", std::process::id()));
        let other = d.path().join(".hidden.tmp");
        fs::write(&dead, "x").unwrap();
        fs::create_dir(&dead_dir).unwrap();
        fs::write(&live, "x").unwrap();
        fs::write(&other, "x").unwrap();
        if Path::new("/proc/self").exists() {
            assert_eq!(remove_stale_temporaries(d.path()), 2);
            assert!(!dead.exists() && !dead_dir.exists());
        }
        assert!(live.exists() && other.exists());
    }

    #[test]
    fn temporary_names_are_parsed_strictly() {
        assert_eq!(temporary_pid(".a.b.csv.123.tmp"), Some(123));
        assert_eq!(temporary_pid(".0123abcd.json.77.tmp"), Some(77));
        assert_eq!(temporary_pid(".x.9.tmpdir"), Some(9));
        assert_eq!(temporary_pid("a.1.tmp"), None);
        assert_eq!(temporary_pid(".a.tmp"), None);
        assert_eq!(temporary_pid(".a.b.tmp"), None);
    }
}
