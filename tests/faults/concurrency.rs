//! One process owns an output directory at a time: a second command on it, from this
//! process or another, is refused naming the holder, and leaves every file as it was.

use super::{finished_copy, fixture_hash, refused, result_hash, run_tiny, scratch, TINY};
use crate::host::cli::spawn_host;
use polypack_host::io::out_lock::{OutLock, OWNER_FILE};
use std::fs;

#[test]
fn a_held_directory_is_refused_naming_the_holder() {
    let dir = finished_copy("lock-held");
    let lock = OutLock::acquire(&dir).expect("lock");
    let o = dir.to_str().expect("utf-8");
    for args in [
        vec![
            "run",
            "--alpha",
            "2",
            "--out",
            o,
            "--particles",
            "30",
            "--force",
        ],
        vec![
            "sweep",
            "--alpha",
            "2,3",
            "--out",
            o,
            "--particles",
            "30",
            "--force",
        ],
        vec!["figures", o],
        vec!["merge", "--out", o, o],
    ] {
        let message = if args[0] == "merge" {
            "is a whole sweep, not a shard"
        } else {
            "is in use by another polypack process (pid"
        };
        refused(&dir, &args, false, 2, message);
    }
    drop(lock);
    assert!(!dir.join(OWNER_FILE).exists());
    let r = run_tiny(&dir, "1", &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// A packing running in another process holds its directory: a second process is refused;
/// once the first is killed (no clean-up), the kernel has released the lock.
#[test]
fn a_running_process_holds_its_directory_until_it_ends() {
    let dir = scratch("lock-child");
    let o = dir.to_str().expect("utf-8").to_string();
    let args = [
        "run",
        "--alpha",
        "1",
        "--particles",
        "400",
        "--force",
        "--quiet",
        "--out",
        &o,
    ];
    let mut child = spawn_host(&args);
    let start = std::time::Instant::now();
    while !dir.join(OWNER_FILE).exists() {
        assert!(
            child.try_wait().expect("wait").is_none(),
            "the child ended early"
        );
        assert!(
            start.elapsed().as_secs() < 60,
            "the child never took the lock"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let pid = format!("pid {}", child.id());
    let r = super::host(&args);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("is in use by another polypack process") && r.stderr.contains(&pid),
        "{}",
        r.stderr
    );
    child.kill().expect("kill");
    child.wait().expect("reap");
    let mut tiny = vec!["run", "--alpha", "2", "--out", &o];
    tiny.extend_from_slice(TINY);
    let r = super::host(&tiny);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(result_hash(&dir), fixture_hash());
    let _ = fs::remove_dir_all(&dir);
}
