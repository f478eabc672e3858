//! Fault suite: bad input and bad states, tried as a careless user or script would. For
//! every case: the exit code, the message, and that no byte of an earlier result changed.
//! A module per class: flags, configuration files, LAMMPS files, checkpoints, the state of
//! a packing directory, merges, two processes on one directory, signals and a full disk.

mod checkpoints;
mod concurrency;
mod config_files;
mod directory;
mod disk;
mod flags;
mod lammps_files;
mod merges;
mod signals;

use crate::support::snapshot;
use polypack_host::cli::{execute, Outcome};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The flags of the fixture packing: tiny, so that every case that runs one is quick.
pub const TINY: &[&str] = &["--particles", "30", "--force", "--quiet"];

/// A fresh, empty scratch directory for `name`.
pub fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("polypack-fault-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&p);
    p
}

/// `host ARGS`.
pub fn host(args: &[&str]) -> Outcome {
    let mut v = vec!["host"];
    v.extend_from_slice(args);
    execute(v)
}

/// `host run --alpha 2 --seed SEED` with [`TINY`] and `extra` into `out`.
pub fn run_tiny(out: &Path, seed: &str, extra: &[&str]) -> Outcome {
    let o = out.to_str().expect("utf-8 path");
    let mut a = vec!["run", "--alpha", "2", "--seed", seed, "--out", o];
    a.extend_from_slice(TINY);
    a.extend_from_slice(extra);
    host(&a)
}

/// A finished tiny packing (α = 2, seed 1), built once per test binary.
fn fixture() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("fixture");
        let r = run_tiny(&dir, "1", &[]);
        assert_eq!(r.code, 0, "fixture: {}", r.stderr);
        dir
    })
}

/// A copy of the finished fixture in a fresh directory `name`.
pub fn finished_copy(name: &str) -> PathBuf {
    let to = scratch(name);
    copy_tree(fixture(), &to);
    to
}

fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).expect("mkdir");
    for e in fs::read_dir(from).expect("list") {
        let e = e.expect("entry");
        let target = to.join(e.file_name());
        if e.path().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            fs::copy(e.path(), &target).expect("copy");
        }
    }
}

/// Exports the fixture copy `dir`'s packing as a LAMMPS data file at `data`.
pub fn export(dir: &Path, data: &Path) {
    let packing = dir.join("alpha-2");
    let args = ["export-lammps", packing.to_str().expect("utf-8"), "--out"];
    let r = host(&[&args[..], &[data.to_str().expect("utf-8")]].concat());
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// The state hash the fixture ended in.
pub fn fixture_hash() -> String {
    result_hash(fixture())
}

/// The state hash of the packing in `out/alpha-2`.
pub fn result_hash(out: &Path) -> String {
    let text = fs::read_to_string(out.join("alpha-2/result.csv")).expect("result.csv");
    let row = text.lines().nth(1).expect("a row");
    row.rsplit(',').next().expect("hash").to_string()
}

/// Runs `args` (with `--out dir` appended when `out` is set) and checks it is refused: exit
/// `code`, a message containing `message`, and not one byte under `dir` changed.
pub fn refused(dir: &Path, args: &[&str], out: bool, code: u8, message: &str) {
    let before = snapshot(dir);
    let mut v: Vec<&str> = args.to_vec();
    let o = dir.to_str().expect("utf-8 path");
    if out {
        v.extend_from_slice(&["--out", o]);
    }
    let r = host(&v);
    assert_eq!(r.code, code, "{args:?}: exit code; stderr {}", r.stderr);
    assert!(
        r.stderr.contains(message),
        "{args:?}: stderr {:?} lacks {message:?}",
        r.stderr
    );
    assert!(
        r.stderr.starts_with("error: ") && r.stderr.len() < 1500,
        "{args:?}: a short error: {:?}",
        r.stderr
    );
    assert!(
        snapshot(dir) == before,
        "{args:?} changed files under {}",
        dir.display()
    );
}
