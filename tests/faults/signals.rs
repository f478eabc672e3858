//! SIGINT and SIGTERM stop a run at its next check with a checkpoint written (exit code 130);
//! the same command then continues it to the bits of an uninterrupted run.

use super::{host, scratch};
use crate::host::cli::spawn_host;
use std::fs;
use std::path::Path;

const SCENE: &[&str] = &[
    "run",
    "--alpha",
    "1",
    "--particles",
    "150",
    "--force",
    "--quiet",
    "--net-tol",
    "0.02",
];

fn args(out: &Path) -> Vec<String> {
    let mut a: Vec<String> = SCENE.iter().map(|s| s.to_string()).collect();
    a.extend([
        "--out".to_string(),
        out.to_str().expect("utf-8").to_string(),
    ]);
    a
}

fn hash(out: &Path) -> String {
    let t = fs::read_to_string(out.join("alpha-1/result.csv")).expect("result");
    t.lines()
        .nth(1)
        .and_then(|l| l.rsplit(',').next())
        .expect("hash")
        .to_string()
}

#[test]
fn an_interrupted_run_checkpoints_and_resumes_to_the_same_bits() {
    let whole = scratch("signal-whole");
    let a = args(&whole);
    let full = host(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(full.code, 0, "{}", full.stderr);
    for signal in ["INT", "TERM"] {
        let cut = scratch(&format!("signal-{signal}"));
        let a = args(&cut);
        let mut child = spawn_host(&a);
        // Once the run has its record, it is stepping: interrupt it.
        let start = std::time::Instant::now();
        while !cut.join("alpha-1/config.toml").exists() {
            assert!(start.elapsed().as_secs() < 60, "the child never started");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        std::thread::sleep(std::time::Duration::from_millis(300));
        let sent = std::process::Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .expect("kill");
        assert!(sent.success());
        let status = child.wait().expect("reap");
        assert_eq!(
            status.code(),
            Some(130),
            "SIG{signal}: exit status {status:?}"
        );
        assert!(
            cut.join("alpha-1/checkpoint.bin").exists(),
            "SIG{signal}: no checkpoint"
        );
        assert!(
            !cut.join("alpha-1/result.csv").exists(),
            "SIG{signal}: it had finished"
        );
        let again = host(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(again.code, 0, "{}", again.stderr);
        assert!(
            again.stderr.is_empty() || !again.stderr.contains("error"),
            "{}",
            again.stderr
        );
        assert_eq!(
            hash(&cut),
            hash(&whole),
            "SIG{signal}: resumed to other bits"
        );
        let _ = fs::remove_dir_all(&cut);
    }
    let _ = fs::remove_dir_all(&whole);
}
