//! A full disk: a run that cannot write fails with the path and the system's reason, leaves
//! no temporary file behind, and does not touch the finished packing beside it. Needs a small
//! tmpfs (root); elsewhere the test says it is skipped.

use super::{finished_copy, scratch};
use crate::support::snapshot;
use std::fs;
use std::io::Write;
use std::process::Command;

#[test]
fn a_full_disk_fails_cleanly_and_keeps_the_finished_packing() {
    let mount = scratch("disk");
    fs::create_dir_all(&mount).expect("mkdir");
    let m = mount.to_str().expect("utf-8");
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=1m", "tmpfs", m])
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tmpfs at {m} (needs root)");
        return;
    }
    let out = mount.join("out");
    let fixture = finished_copy("disk-fixture");
    let copied = Command::new("cp")
        .args([
            "-r",
            fixture.to_str().expect("utf-8"),
            out.to_str().expect("utf-8"),
        ])
        .status();
    assert!(
        copied.is_ok_and(|s| s.success()),
        "copy the fixture into the tmpfs"
    );
    // Fill the disk, then free a little: enough for the lock and the record, not the run.
    let filler = mount.join("filler");
    let mut f = fs::File::create(&filler).expect("filler");
    let chunk = vec![7u8; 4096];
    while f.write_all(&chunk).is_ok() {}
    let len = f.metadata().expect("size").len();
    f.set_len(len.saturating_sub(12 * 1024)).expect("free some");
    drop(f);
    let before = snapshot(&out.join("alpha-2"));
    let o = out.to_str().expect("utf-8");
    let r = super::host(&[
        "run",
        "--alpha",
        "3",
        "--out",
        o,
        "--particles",
        "30",
        "--force",
        "--quiet",
    ]);
    let unmount = || {
        let _ = Command::new("umount").arg(m).status();
    };
    let temps: Vec<_> = snapshot(&out)
        .into_iter()
        .filter(|(p, _)| p.to_string_lossy().ends_with(".tmp"))
        .collect();
    let after = snapshot(&out.join("alpha-2"));
    unmount();
    let _ = fs::remove_dir_all(&mount);
    assert_ne!(r.code, 0, "a run on a full disk succeeded");
    assert!(r.stderr.contains("No space left on device"), "{}", r.stderr);
    assert!(
        temps.is_empty(),
        "temporary files left: {:?}",
        temps.iter().map(|t| &t.0).collect::<Vec<_>>()
    );
    assert!(after == before, "the finished packing changed");
}
