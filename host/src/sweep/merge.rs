//! `host merge --out DIR SHARD...`: joins the outputs of `host sweep --shard I/N` runs into
//! one sweep directory, the same files a single-process sweep writes. Only a complete set of
//! shards of one sweep is merged: every share 1..N once, all recording the same packings and
//! jobs, and every packing finished under the job its shard recorded.

use crate::analysis::summary::SummaryRow;
use crate::error::Error;
use crate::error::InputError;
use crate::io::atomic;
use crate::io::out_lock::OutLock;
use crate::sweep::record::{SweepRecord, FILE};
use crate::sweep::resume::{finished_row, plan, read_record};
use crate::sweep::write_tables;
use std::fs;
use std::path::{Path, PathBuf};

fn bad(msg: String) -> Error {
    Error::Input(InputError(msg))
}

/// Copies every file of `from` into `to` (each written to a temporary sibling and renamed).
fn copy_dir(from: &Path, to: &Path) -> Result<(), Error> {
    let io = |e: std::io::Error| Error::Run(format!("{} -> {}: {e}", from.display(), to.display()));
    fs::create_dir_all(to).map_err(io)?;
    let mut names: Vec<PathBuf> = fs::read_dir(from)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter(|p| {
            !p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    names.sort();
    for p in names {
        let bytes = fs::read(&p).map_err(io)?;
        let name = p.file_name().unwrap_or_default();
        atomic::write(&to.join(name), &bytes).map_err(io)?;
    }
    Ok(())
}

/// The shard records, checked to be one complete set: returns the whole sweep's record and,
/// per packing, the shard directory holding it.
fn complete_set(shards: &[PathBuf]) -> Result<(SweepRecord, Vec<PathBuf>), Error> {
    let records = shards
        .iter()
        .map(|s| SweepRecord::read(s).map_err(Error::Input))
        .collect::<Result<Vec<_>, _>>()?;
    let first = &records[0];
    let Some([_, n]) = first.shard else {
        return Err(bad(format!(
            "{} is a whole sweep, not a shard (`host sweep --shard I/N`): nothing to merge",
            shards[0].display()
        )));
    };
    let mut by_share: Vec<Option<&Path>> = vec![None; n];
    for (dir, r) in shards.iter().zip(&records) {
        let Some([i, m]) = r.shard else {
            return Err(bad(format!(
                "{} is a whole sweep, not a shard",
                dir.display()
            )));
        };
        if m != n || r.packing != first.packing {
            return Err(bad(format!(
                "{} is a shard of another sweep than {} (other shard count, packings or settings): merge the shards of one sweep",
                dir.display(),
                shards[0].display()
            )));
        }
        let slot = by_share.get_mut(i.wrapping_sub(1)).ok_or_else(|| {
            bad(format!(
                "{}: share {i} of {n} is out of range",
                dir.display()
            ))
        })?;
        if let Some(other) = slot {
            return Err(bad(format!(
                "share {i}/{n} is given twice ({} and {}): the packings would be in two shards",
                other.display(),
                dir.display()
            )));
        }
        *slot = Some(dir);
    }
    let missing: Vec<String> = (1..=n)
        .filter(|i| by_share[i - 1].is_none())
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "the shard set is incomplete: share {} missing (the sweep has {n} shares)",
            missing.join(", ")
        )));
    }
    let homes = (0..first.packing.len())
        .map(|k| by_share[k % n].unwrap_or(Path::new("")).to_path_buf())
        .collect();
    let mut whole = first.clone();
    whole.shard = None;
    Ok((whole, homes))
}

/// Merges the shard directories into `out`: packings in sweep order, tables and figures as
/// a single-process sweep writes them. Every check is made before `out` is touched. Returns
/// the summary rows.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<(Vec<SummaryRow>, OutLock), Error> {
    if shards.is_empty() {
        return Err(bad("host merge: give at least one shard directory".into()));
    }
    let (whole, homes) = complete_set(shards)?;
    let mut found = Vec::new();
    for (entry, home) in whole.packing.iter().zip(&homes) {
        let dir = home.join(&entry.dir);
        let what = format!(
            "alpha {} seed {} ({})",
            entry.alpha,
            entry.seed,
            dir.display()
        );
        let record = read_record(
            &dir.join("config.toml"),
            &crate::config::RunConfig::default(),
        )
        .map_err(|_| {
            bad(format!(
                "{what}: no readable config.toml: the shard is not finished"
            ))
        })?;
        if format!("{:016x}", record.identity().job) != entry.job {
            return Err(bad(format!(
                "{what}: its config.toml is not the job its shard recorded"
            )));
        }
        let row = finished_row(&dir, &record).ok_or_else(|| {
            bad(format!(
                "{what}: not finished (no complete result.csv and outputs): rerun its shard"
            ))
        })?;
        found.push((entry, record, dir, row));
    }
    let lock = OutLock::acquire(out).map_err(Error::Input)?;
    // A packing already in `out` must be the same job: merging never replaces another.
    for (entry, record, _, _) in &found {
        if let Err(e) = plan(record, &out.join(&entry.dir), false) {
            return Err(Error::Input(e));
        }
    }
    let mut finished = Vec::new();
    for (entry, _, dir, row) in found {
        let to = out.join(&entry.dir);
        copy_dir(&dir, &to)?;
        finished.push((to, row));
    }
    atomic::write(&out.join(FILE), whole.to_toml().as_bytes())
        .map_err(|e| Error::Run(format!("{}: {e}", out.display())))?;
    write_tables(out, &finished)?;
    Ok((finished.into_iter().map(|(_, r)| r).collect(), lock))
}
