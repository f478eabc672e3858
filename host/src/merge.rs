//! `host merge --out DIR SHARD...`: joins the outputs of `host sweep --shard I/N` runs into
//! one sweep directory, the same files a single-process sweep writes.

use crate::atomic;
use crate::scene::InputError;
use crate::sweep::{read_rows, write_tables, SweepError};
use std::fs;
use std::path::{Path, PathBuf};

/// One finished packing found in a shard.
#[derive(Debug)]
struct Found {
    alpha: f64,
    seed: u64,
    dir: PathBuf,
    row: Vec<String>,
}

fn bad(msg: String) -> SweepError {
    SweepError::Input(InputError(msg))
}

/// The packings of one shard directory, from its `summary.csv`.
fn shard_packings(shard: &Path) -> Result<Vec<Found>, SweepError> {
    let summary = shard.join("summary.csv");
    let rows = read_rows(&summary).map_err(|e| bad(format!("shard {}: {e}", shard.display())))?;
    rows.into_iter()
        .enumerate()
        .map(|(k, row)| {
            let field = |i: usize| row.get(i).map(String::as_str).unwrap_or("");
            let line = k + 2;
            let alpha: f64 = field(0).parse().map_err(|_| {
                bad(format!(
                    "{} line {line}: alpha `{}` is not a number",
                    summary.display(),
                    field(0)
                ))
            })?;
            let seed: u64 = field(2).parse().map_err(|_| {
                bad(format!(
                    "{} line {line}: seed `{}` is not an integer",
                    summary.display(),
                    field(2)
                ))
            })?;
            // A shard names its packings as the whole sweep does, with or without the seed.
            let dir = [
                shard.join(format!("alpha-{alpha}-seed-{seed}")),
                shard.join(format!("alpha-{alpha}")),
            ]
            .into_iter()
            .find(|d| d.join("result.csv").exists())
            .ok_or_else(|| {
                bad(format!(
                    "shard {}: no finished packing directory for alpha {alpha} seed {seed}",
                    shard.display()
                ))
            })?;
            Ok(Found {
                alpha,
                seed,
                dir,
                row,
            })
        })
        .collect()
}

/// Copies every file of `from` into `to` (each written to a temporary sibling and renamed).
fn copy_dir(from: &Path, to: &Path) -> Result<(), SweepError> {
    let io =
        |e: std::io::Error| SweepError::Run(format!("{} -> {}: {e}", from.display(), to.display()));
    fs::create_dir_all(to).map_err(io)?;
    let mut names: Vec<PathBuf> = fs::read_dir(from)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    names.sort();
    for p in names {
        let bytes = fs::read(&p).map_err(io)?;
        let name = p.file_name().unwrap_or_default();
        atomic::write(&to.join(name), &bytes).map_err(io)?;
    }
    Ok(())
}

/// Merges the shard directories into `out`: packings in sweep order (α, then seed), tables
/// and figures as a single-process sweep writes them. Returns the summary rows.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<Vec<Vec<String>>, SweepError> {
    if shards.is_empty() {
        return Err(bad("host merge: give at least one shard directory".into()));
    }
    let mut all = Vec::new();
    for s in shards {
        all.extend(shard_packings(s)?);
    }
    all.sort_by(|a, b| a.alpha.total_cmp(&b.alpha).then(a.seed.cmp(&b.seed)));
    if let Some(w) = all
        .windows(2)
        .find(|w| w[0].alpha == w[1].alpha && w[0].seed == w[1].seed)
    {
        return Err(bad(format!(
            "alpha {} seed {} is in two shards ({} and {})",
            w[0].alpha,
            w[0].seed,
            w[0].dir.display(),
            w[1].dir.display()
        )));
    }
    crate::sweep::prepare_out(out).map_err(SweepError::Input)?;
    let seeds: std::collections::BTreeSet<u64> = all.iter().map(|f| f.seed).collect();
    let several = seeds.len() > 1;
    let mut finished = Vec::new();
    for f in all {
        let name = if several {
            format!("alpha-{}-seed-{}", f.alpha, f.seed)
        } else {
            format!("alpha-{}", f.alpha)
        };
        let to = out.join(name);
        copy_dir(&f.dir, &to)?;
        finished.push((to, f.row));
    }
    write_tables(out, &finished)?;
    Ok(finished.into_iter().map(|(_, r)| r).collect())
}
