//! Shared by the end-to-end tests: the binary, the repository root, a JSON run.
#![allow(dead_code)] // each test file uses a subset

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn myolab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_myolab"))
}

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Run `myolab ARGS`, require success, parse standard output as JSON.
pub fn run_json<I: IntoIterator<Item = S>, S: AsRef<OsStr>>(args: I) -> serde_json::Value {
    let o = myolab().args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}
