//! The state of a packing directory: a changed, deleted or corrupt record is refused unless
//! `--restart`; settings that only decide when to stop are not part of a job; a run stopped
//! at `--max-steps` continues to the bits of one uninterrupted run; damaged results are
//! regenerated from the final checkpoint.

use super::{finished_copy, fixture_hash, host, refused, result_hash, run_tiny, scratch, TINY};
use crate::support::snapshot;
use std::fs;
use std::path::Path;

/// A change to a packing directory's files.
type Damage = fn(&Path);

/// A named edit, the flags the rerun adds, and the message it must give.
type Edit = (&'static str, Damage, &'static [&'static str], &'static str);

/// Removes key `name`'s line from the `alpha-2` packing's record, as a record written before
/// the key existed lacks it.
fn drop_key(dir: &Path, name: &str) {
    let p = dir.join("alpha-2/config.toml");
    let t = fs::read_to_string(&p).expect("record");
    let t: String = t
        .lines()
        .filter(|l| !l.starts_with(name))
        .map(|l| format!("{l}\n"))
        .collect();
    fs::write(&p, t).expect("write");
}

fn rerun(dir: &Path, extra: &[&str], message: &str) {
    let o = dir.to_str().expect("utf-8");
    let mut a = vec!["run", "--alpha", "2", "--seed", "1", "--out", o];
    a.extend_from_slice(TINY);
    a.extend_from_slice(extra);
    refused(dir, &a, false, 2, message);
}

#[test]
fn another_job_or_an_unreadable_record_is_refused_until_restart() {
    let record = |dir: &Path| dir.join("alpha-2/config.toml");
    let edits: Vec<Edit> = vec![
        (
            "seed",
            |d| {
                let p = d.join("alpha-2/config.toml");
                let t = fs::read_to_string(&p).expect("record");
                fs::write(&p, t.replace("seed = 1\n", "seed = 7\n")).expect("write");
            },
            &[],
            "holds the packing of another job (config.toml differs: seed 7 -> 1)",
        ),
        (
            "older contact law",
            // A record of a law-1 build: the same job but for the law, which it lacks.
            |d| drop_key(d, "contact_law"),
            &[],
            "holds the packing of another job (config.toml differs: contact_law 1 -> 3)",
        ),
        (
            "FIRE with the wall in the shared power",
            // A record from before the wall had its own power test lacks the key.
            |d| drop_key(d, "fire_wall"),
            &[],
            "relax.fire_wall shared -> own",
        ),
        (
            "deleted",
            |d| fs::remove_file(d.join("alpha-2/config.toml")).expect("rm"),
            &[],
            "no config.toml says which job it is",
        ),
        (
            "corrupt",
            |d| fs::write(d.join("alpha-2/config.toml"), "garbage = [\n").expect("write"),
            &[],
            "config.toml cannot be read",
        ),
        (
            "empty",
            |d| fs::write(d.join("alpha-2/config.toml"), "frob = 1\n").expect("write"),
            &[],
            "unknown key `frob` at the top level",
        ),
        (
            "kn",
            |_| {},
            &["--kn", "2e6"],
            "physics.kn 1000000 -> 2000000",
        ),
        (
            "dt",
            |_| {},
            &["--dt-factor", "0.01"],
            "numerics.dt_factor 0.02 -> 0.01",
        ),
        ("window", |_| {}, &["--window", "6"], "stop.window 5 -> 6"),
    ];
    for (name, edit, extra, message) in edits {
        let dir = finished_copy(&format!("dir-{name}"));
        edit(&dir);
        rerun(&dir, extra, message);
        rerun(
            &dir,
            extra,
            "nothing was changed. To discard it and compute this packing afresh, pass --restart",
        );
        if extra.is_empty() {
            // Discarding takes the flag; the fixture's job then gives the fixture's bits.
            let r = run_tiny(&dir, "1", &["--restart"]);
            assert_eq!(r.code, 0, "{name}: {}", r.stderr);
            assert_eq!(result_hash(&dir), fixture_hash(), "{name}");
            assert!(fs::read_to_string(record(&dir))
                .expect("record")
                .contains("seed = 1\n"));
        }
        let _ = fs::remove_dir_all(&dir);
    }
}

/// Raising `--max-steps` neither recomputes nor touches a finished packing.
#[test]
fn a_finished_packing_is_kept_when_only_the_step_limit_changes() {
    let dir = finished_copy("dir-max-steps");
    let before = snapshot(&dir);
    for limit in ["30000000", "999999999999"] {
        let o = dir.to_str().expect("utf-8");
        let mut a = vec!["run", "--alpha", "2", "--out", o, "--max-steps", limit];
        a.extend_from_slice(&TINY[..3]);
        let r = host(&a);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(
            snapshot(&dir) == before,
            "--max-steps {limit} changed files"
        );
    }
}

/// A run that gives up at `--max-steps` leaves a checkpoint; raising the limit continues it
/// to the bits of the uninterrupted fixture.
#[test]
fn a_run_stopped_at_max_steps_continues_to_the_uninterrupted_bits() {
    let dir = scratch("dir-stopped");
    let r = run_tiny(&dir, "1", &["--max-steps", "20500"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("not converged after 20000 steps"),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr
            .contains("rerun with a larger --max-steps to continue"),
        "{}",
        r.stderr
    );
    assert!(
        dir.join("alpha-2/checkpoint.bin").exists() && !dir.join("alpha-2/result.csv").exists()
    );
    let r = run_tiny(&dir, "1", &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(result_hash(&dir), fixture_hash());
    let _ = fs::remove_dir_all(&dir);
}

/// A result with NaN, a truncated one, or none: regenerated from the final checkpoint, the
/// same bits (nothing recomputed, nothing trusted that does not parse).
#[test]
fn damaged_results_are_regenerated_from_the_final_checkpoint() {
    let damage: [(&str, Damage); 4] = [
        ("nan", |p| {
            let t = fs::read_to_string(p).expect("result");
            let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
            let mut f: Vec<&str> = lines[1].split(',').collect();
            f[3] = "NaN";
            lines[1] = f.join(",");
            fs::write(p, lines.join("\n") + "\n").expect("write");
        }),
        ("truncated", |p| {
            let t = fs::read_to_string(p).expect("result");
            fs::write(p, &t[..t.len() / 2]).expect("write");
        }),
        ("empty", |p| fs::write(p, "").expect("write")),
        ("deleted", |p| fs::remove_file(p).expect("rm")),
    ];
    for (name, f) in damage {
        let dir = finished_copy(&format!("dir-result-{name}"));
        f(&dir.join("alpha-2/result.csv"));
        let r = run_tiny(&dir, "1", &[]);
        assert_eq!(r.code, 0, "{name}: {}", r.stderr);
        assert_eq!(result_hash(&dir), fixture_hash(), "{name}");
        let _ = fs::remove_dir_all(&dir);
    }
}

/// A packing started from a LAMMPS file is refused when rerun without it (it is another
/// job), and accepted with it.
#[test]
fn an_imported_packing_is_not_recomputed_from_a_random_gas() {
    let dir = finished_copy("dir-init");
    let data = dir.join("start.data");
    let d = data.to_str().expect("utf-8");
    super::export(&dir, &data);
    let out = scratch("dir-init-out");
    let o = out.to_str().expect("utf-8");
    let mut a = vec!["run", "--alpha", "2", "--out", o, "--init", d];
    a.extend_from_slice(TINY);
    let first = host(&a);
    assert_eq!(first.code, 0, "{}", first.stderr);
    let without: Vec<&str> = a
        .iter()
        .copied()
        .filter(|s| *s != "--init" && *s != d)
        .collect();
    refused(&out, &without, false, 2, "config.toml differs: init_fnv");
    let again = host(&a);
    assert_eq!(again.code, 0, "{}", again.stderr);
    let _ = fs::remove_dir_all(&out);
}
