//! `host merge` joins only a complete set of shards of one sweep; anything else is refused
//! before the output directory is touched.

use super::{host, refused, scratch, TINY};
use crate::support::snapshot;
use std::fs;
use std::path::{Path, PathBuf};

fn shard(root: &Path, name: &str, spec: &str, particles: &str) -> PathBuf {
    let dir = root.join(name);
    let o = dir.to_str().expect("utf-8");
    let r = host(&[
        "sweep",
        "--alpha",
        "2,3",
        "--shard",
        spec,
        "--out",
        o,
        "--particles",
        particles,
        "--force",
        "--quiet",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    dir
}

#[test]
fn incomplete_or_mixed_shard_sets_are_refused() {
    let root = scratch("merge");
    let s1 = shard(&root, "s1", "1/2", TINY[1]);
    let s2 = shard(&root, "s2", "2/2", TINY[1]);
    let other = shard(&root, "other", "2/2", "31");
    let whole = root.join("whole");
    let w = whole.to_str().expect("utf-8");
    assert_eq!(
        host(&[
            "sweep",
            "--alpha",
            "2,3",
            "--out",
            w,
            "--particles",
            "30",
            "--force",
            "--quiet"
        ])
        .code,
        0
    );
    let unfinished = root.join("unfinished");
    fs::create_dir_all(&unfinished).expect("mkdir");
    for e in fs::read_dir(&s2).expect("list").flatten() {
        if e.path().is_file() {
            fs::copy(e.path(), unfinished.join(e.file_name())).expect("copy");
        }
    }
    fs::create_dir_all(unfinished.join("alpha-3")).expect("mkdir");
    fs::copy(
        s2.join("alpha-3/config.toml"),
        unfinished.join("alpha-3/config.toml"),
    )
    .expect("copy");
    let changed = root.join("changed");
    fs::create_dir_all(changed.join("alpha-3")).expect("mkdir");
    for e in fs::read_dir(&s2).expect("list").flatten() {
        if e.path().is_file() {
            fs::copy(e.path(), changed.join(e.file_name())).expect("copy");
        }
    }
    for e in fs::read_dir(s2.join("alpha-3")).expect("list").flatten() {
        fs::copy(e.path(), changed.join("alpha-3").join(e.file_name())).expect("copy");
    }
    let record = changed.join("alpha-3/config.toml");
    let t = fs::read_to_string(&record).expect("record");
    fs::write(&record, t.replace("seed = 1\n", "seed = 2\n")).expect("write");
    let bare = root.join("bare");
    fs::create_dir_all(&bare).expect("mkdir");

    let out = root.join("merged");
    let o = out.to_str().expect("utf-8");
    let p = |d: &PathBuf| d.to_str().expect("utf-8").to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![p(&s1)],
            "the shard set is incomplete: share 2/2 missing",
        ),
        (vec![p(&s2)], "share 1/2 missing"),
        (vec![p(&s1), p(&s1)], "share 1/2 is given twice"),
        (vec![p(&s1), p(&other)], "is a shard of another sweep"),
        (vec![p(&whole)], "is a whole sweep, not a shard"),
        (vec![p(&s1), p(&whole)], "is a whole sweep, not a shard"),
        (
            vec![p(&s1), p(&unfinished)],
            "not finished (no complete result.csv and outputs): rerun its shard",
        ),
        (
            vec![p(&s1), p(&changed)],
            "its config.toml is not the job its shard recorded",
        ),
        (vec![p(&bare)], "sweep.toml: cannot read"),
    ];
    let shards_before: Vec<_> = [&s1, &s2, &other, &whole]
        .iter()
        .map(|d| snapshot(d))
        .collect();
    for (shards, message) in &cases {
        let mut a = vec!["merge", "--out", o];
        a.extend(shards.iter().map(String::as_str));
        refused(&root.join("none"), &a, false, 2, message);
        assert!(
            !out.exists(),
            "{shards:?}: the output directory was created"
        );
    }
    let after: Vec<_> = [&s1, &s2, &other, &whole]
        .iter()
        .map(|d| snapshot(d))
        .collect();
    assert!(after == shards_before, "a refused merge changed a shard");
    // Into a directory that holds another job's packing under the same name: refused.
    let occupied = root.join("occupied");
    let oc = occupied.to_str().expect("utf-8");
    assert_eq!(
        host(&[
            "run",
            "--alpha",
            "2",
            "--seed",
            "9",
            "--out",
            oc,
            "--particles",
            "30",
            "--force",
            "--quiet"
        ])
        .code,
        0
    );
    refused(
        &occupied,
        &["merge", "--out", oc, &p(&s1), &p(&s2)],
        false,
        2,
        "holds the packing of another job",
    );
    // The complete set merges.
    let r = host(&["merge", "--quiet", "--out", o, &p(&s2), &p(&s1)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(
        fs::read(out.join("sweep.toml")).expect("merged record"),
        fs::read(whole.join("sweep.toml")).expect("whole record")
    );
    let _ = fs::remove_dir_all(&root);
}
