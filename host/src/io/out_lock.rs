//! One process owns an output directory at a time: an exclusive advisory lock (`flock`) on
//! the directory itself, held for as long as the [`OutLock`] lives. The kernel drops it when
//! the process ends, however it ends, so a killed run never leaves a stale lock. While it is
//! held, `.polypack.owner` in the directory names the holder for the message that refuses a
//! second process.

use crate::error::InputError;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The file naming the process that holds the lock.
pub const OWNER_FILE: &str = ".polypack.owner";

/// The exclusive lock on an output directory.
#[derive(Debug)]
pub struct OutLock {
    dir: PathBuf,
    _handle: File,
}

impl OutLock {
    /// Creates `out` if needed and locks it; refuses if another process (or another command
    /// of this one) holds it, naming the holder. Call only once the job is validated: this
    /// may create the directory.
    pub fn acquire(out: &Path) -> Result<OutLock, InputError> {
        let unwritable = |e: std::io::Error| {
            InputError(format!(
                "--out = {} is not a writable directory: {e}",
                out.display()
            ))
        };
        fs::create_dir_all(out).map_err(unwritable)?;
        let handle = File::open(out).map_err(unwritable)?;
        match try_lock_briefly(&handle) {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let owner = fs::read_to_string(out.join(OWNER_FILE)).unwrap_or_default();
                let owner = owner.trim();
                let who = if owner.is_empty() {
                    "another polypack process".to_string()
                } else {
                    format!("another polypack process ({owner})")
                };
                return Err(InputError(format!(
                    "--out = {} is in use by {who}; wait for it to finish or choose another --out",
                    out.display()
                )));
            }
            Err(fs::TryLockError::Error(e)) => {
                return Err(InputError(format!(
                    "--out = {}: cannot lock the directory: {e}",
                    out.display()
                )))
            }
        }
        let owner = format!(
            "pid {}: {}\n",
            std::process::id(),
            std::env::args().collect::<Vec<_>>().join(" ")
        );
        // Writing the owner proves the directory writable before any job starts.
        crate::io::atomic::write(&out.join(OWNER_FILE), owner.as_bytes()).map_err(unwritable)?;
        Ok(OutLock {
            dir: out.to_path_buf(),
            _handle: handle,
        })
    }

    /// The locked directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// How long a held lock is retried before the directory counts as in use.
const LOCK_PATIENCE: Duration = Duration::from_millis(1000);

/// Tries the lock until it is free or [`LOCK_PATIENCE`] has passed. Why wait at all: a child
/// forked by another thread of a process that held the lock for a moment (a Python program
/// embedding polypack, a test harness) shares the lock until it execs, which under load can
/// take milliseconds; a real owner holds it for its whole run.
fn try_lock_briefly(handle: &File) -> Result<(), fs::TryLockError> {
    let start = Instant::now();
    loop {
        match handle.try_lock() {
            Err(fs::TryLockError::WouldBlock) if start.elapsed() < LOCK_PATIENCE => {
                std::thread::sleep(Duration::from_millis(20));
            }
            other => return other,
        }
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        // Still holding the lock: nobody else writes this file now.
        let _ = fs::remove_file(self.dir.join(OWNER_FILE));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A second lock on the same directory is refused, naming the holder, until the first is
    /// dropped; the owner file goes with it.
    #[test]
    fn a_second_lock_is_refused_until_the_first_is_released() {
        let dir = std::env::temp_dir().join(format!("polypack-lock-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let first = OutLock::acquire(&dir).expect("first");
        let e = OutLock::acquire(&dir).expect_err("second").0;
        assert!(
            e.contains("is in use by another polypack process (pid ")
                && e.contains(&std::process::id().to_string()),
            "{e}"
        );
        drop(first);
        assert!(!dir.join(OWNER_FILE).exists());
        let again = OutLock::acquire(&dir).expect("after release");
        assert_eq!(again.dir(), dir.as_path());
        drop(again);
        fs::remove_dir_all(&dir).expect("clean up");
    }
}
