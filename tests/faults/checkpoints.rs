//! Checkpoints that do not belong to their packing: copied from another seed or α, damaged,
//! truncated, forged or from an older format. A rerun refuses each, saying what to do, and
//! changes nothing; `--restart` recomputes the packing to the bits of a fresh run.

use super::{finished_copy, fixture_hash, refused, result_hash, run_tiny, scratch, TINY};
use std::fs;
use std::path::Path;

/// The fixture with its result removed, so that a rerun must continue its checkpoint.
fn unfinished(name: &str) -> std::path::PathBuf {
    let dir = finished_copy(name);
    fs::remove_file(dir.join("alpha-2/result.csv")).expect("remove the result");
    dir
}

fn rerun_args(dir: &Path) -> Vec<String> {
    let mut a: Vec<String> = ["run", "--alpha", "2", "--seed", "1", "--out"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    a.push(dir.to_str().expect("utf-8").to_string());
    a.extend(TINY.iter().map(|s| s.to_string()));
    a
}

fn refused_rerun(dir: &Path, message: &str) {
    let a = rerun_args(dir);
    let args: Vec<&str> = a.iter().map(String::as_str).collect();
    refused(dir, &args, false, 2, message);
}

#[test]
fn foreign_and_damaged_checkpoints_are_refused() {
    let other_seed = scratch("ckpt-seed-3");
    assert_eq!(run_tiny(&other_seed, "3", &[]).code, 0);
    let other_alpha = scratch("ckpt-alpha-3");
    let o = other_alpha.to_str().expect("utf-8");
    let mut a = vec!["run", "--alpha", "3", "--out", o];
    a.extend_from_slice(TINY);
    assert_eq!(super::host(&a).code, 0);
    let dir = unfinished("ckpt");
    let ckpt = dir.join("alpha-2/checkpoint.bin");
    let good = fs::read(&ckpt).expect("checkpoint");
    let mut cases: Vec<(Vec<u8>, &str)> = vec![
        (
            fs::read(other_seed.join("alpha-2/checkpoint.bin")).expect("other"),
            "checkpoint.bin: it belongs to another job (job hash",
        ),
        (
            fs::read(other_alpha.join("alpha-3/checkpoint.bin")).expect("other"),
            "checkpoint.bin: it belongs to another job",
        ),
        (
            good[..good.len() - 1].to_vec(),
            "checkpoint.bin is truncated or padded",
        ),
        (good[..20].to_vec(), "checkpoint.bin is truncated or padded"),
        (
            good[..5].to_vec(),
            "checkpoint.bin is not a polypack checkpoint",
        ),
        (
            [&good[..], &[0u8]].concat(),
            "checkpoint.bin is truncated or padded",
        ),
        (Vec::new(), "checkpoint.bin is not a polypack checkpoint"),
        (
            b"not a checkpoint at all".to_vec(),
            "checkpoint.bin is not a polypack checkpoint",
        ),
        (
            [b"PPCK0002".as_slice(), &good[8..]].concat(),
            "written by an older polypack (format 0002)",
        ),
    ];
    // Flipped bits in the payload and forged lengths.
    for at in [40, 48, 56, 100, good.len() - 1] {
        let mut b = good.clone();
        b[at] ^= 0x01;
        cases.push((b, "checkpoint.bin is damaged: its checksum does not match"));
    }
    let mut forged = good.clone();
    forged[24..32].copy_from_slice(&u64::MAX.to_le_bytes());
    cases.push((forged, "truncated or padded"));
    // A forged job hash (a phase flag or a count changed with it) is another job's.
    let mut job = good.clone();
    job[8] ^= 0xff;
    job[16] ^= 0xff;
    cases.push((job, "it belongs to another job"));
    for (bytes, message) in &cases {
        fs::write(&ckpt, bytes).expect("write");
        refused_rerun(&dir, message);
        refused_rerun(&dir, "pass --restart");
    }
    // Told to, it discards the bad checkpoint and recomputes the fixture's bits.
    let r = run_tiny(&dir, "1", &["--restart"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(result_hash(&dir), fixture_hash());
    let _ = fs::remove_dir_all(&other_seed);
    let _ = fs::remove_dir_all(&other_alpha);
}

/// `host export-lammps` checks the checkpoint too, and says what to do.
#[test]
fn export_refuses_a_foreign_checkpoint() {
    let dir = finished_copy("ckpt-export");
    let other = scratch("ckpt-export-other");
    assert_eq!(run_tiny(&other, "5", &[]).code, 0);
    fs::copy(
        other.join("alpha-2/checkpoint.bin"),
        dir.join("alpha-2/checkpoint.bin"),
    )
    .expect("copy");
    let out = dir.join("x.data");
    let packing = dir.join("alpha-2");
    let args = [
        "export-lammps",
        packing.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ];
    refused(&dir, &args, false, 2, "it belongs to another job");
    refused(&dir, &args, false, 2, "with --restart");
    let _ = fs::remove_dir_all(&other);
}
