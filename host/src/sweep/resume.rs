//! Where a packing starts, decided from what its directory holds, by reading only: finished
//! earlier, continued from its checkpoint, or afresh. A directory holding a packing that
//! cannot be shown to be this job's is refused, with nothing changed, unless `--restart`.

use crate::analysis::outputs::REGENERATED;
use crate::analysis::summary::SummaryRow;
use crate::config::RunConfig;
use crate::error::InputError;
use crate::io::checkpoint::{decode, Checkpoint, CheckpointError};
use std::fs;
use std::path::Path;

/// Where a packing starts.
#[derive(Debug)]
pub enum Start {
    /// Finished earlier: its summary row.
    Finished(Box<SummaryRow>),
    /// Continue from this checkpoint (of this job, or of one that compacts alike and had not
    /// begun to settle).
    Resume(Box<Checkpoint>),
    /// From the initial state (any stale outputs are removed first).
    Fresh,
}

/// Why a packing directory's record could not be read.
#[derive(Debug)]
pub enum RecordError {
    /// There is no `config.toml`.
    Missing,
    /// It cannot be read or parsed.
    Unreadable(String),
}

/// The message that refuses to touch a packing directory.
fn refuse(dir: &Path, why: &str) -> InputError {
    InputError(format!(
        "{}: {why}; nothing was changed. To discard it and compute this packing afresh, pass --restart (or choose another --out)",
        dir.display()
    ))
}

/// The summary row of a finished packing's `result.csv`, if it is whole (one row that
/// parses, of the job's α, N and seed) and the outputs not committed with it
/// ([`REGENERATED`]) are beside it; otherwise the outputs are regenerated from the final
/// checkpoint.
pub fn finished_row(dir: &Path, cfg: &RunConfig) -> Option<SummaryRow> {
    if REGENERATED.iter().any(|f| !dir.join(f).exists()) {
        return None;
    }
    let rows = SummaryRow::read(&dir.join("result.csv")).ok()?;
    let [row] = rows.as_slice() else { return None };
    let ours =
        row.alpha == cfg.alpha && row.particles == cfg.particles as u64 && row.seed == cfg.seed;
    ours.then(|| row.clone())
}

/// The job recorded in the configuration file at `path` (read as `--config` reads it), for
/// comparing with `cfg`.
pub fn read_record(path: &Path, cfg: &RunConfig) -> Result<RunConfig, RecordError> {
    if !path.exists() {
        return Err(RecordError::Missing);
    }
    let settings = crate::config::file::read(path).map_err(|e| RecordError::Unreadable(e.0))?;
    let mut old = RunConfig::default();
    settings.apply(&mut old);
    // The --init path is not recorded, only its file's hash.
    old.init = cfg.init.clone();
    Ok(old)
}

/// The checkpoint in `dir` if the job `cfg` may continue it, else why not.
fn checkpoint(dir: &Path, cfg: &RunConfig) -> Result<Checkpoint, String> {
    let bytes = fs::read(dir.join("checkpoint.bin"))
        .map_err(|e| format!("checkpoint.bin cannot be read: {e}"))?;
    let c = decode(&bytes, cfg.particles).map_err(|e| format!("checkpoint.bin is {e}"))?;
    let id = cfg.identity();
    if c.continues(id) {
        Ok(c)
    } else {
        let e = CheckpointError::OtherJob {
            found: c.id.job,
            expected: id.job,
        };
        Err(format!("checkpoint.bin: {e}"))
    }
}

/// Decides where the packing `cfg` starts in `dir`, reading only.
pub fn plan(cfg: &RunConfig, dir: &Path, restart: bool) -> Result<Start, InputError> {
    let has_result = dir.join("result.csv").exists();
    let has_checkpoint = dir.join("checkpoint.bin").exists();
    if !has_result && !has_checkpoint {
        return Ok(Start::Fresh);
    }
    if restart {
        // Continuing a checkpoint of the same compaction gives the bits of a fresh start.
        return Ok(match checkpoint(dir, cfg) {
            Ok(c) => Start::Resume(Box::new(c)),
            Err(_) => Start::Fresh,
        });
    }
    let old = match read_record(&dir.join("config.toml"), cfg) {
        Err(RecordError::Missing) => {
            return Err(refuse(
                dir,
                "holds a packing (result.csv or checkpoint.bin) but no config.toml says which job it is",
            ))
        }
        Err(RecordError::Unreadable(e)) => {
            return Err(refuse(dir, &format!("config.toml cannot be read ({e})")))
        }
        Ok(old) => old,
    };
    if old.same_job(cfg) {
        if let Some(row) = finished_row(dir, cfg).filter(|_| has_result) {
            return Ok(Start::Finished(Box::new(row)));
        }
        if !has_checkpoint {
            // A result without its checkpoint: recomputing it gives the same bits.
            return Ok(Start::Fresh);
        }
        return checkpoint(dir, cfg)
            .map(|c| Start::Resume(Box::new(c)))
            .map_err(|why| refuse(dir, &why));
    }
    if !has_result && old.identity().compaction == cfg.identity().compaction {
        // Still compacting under other settle settings: nothing finished is lost.
        if let Ok(c) = checkpoint(dir, cfg) {
            return Ok(Start::Resume(Box::new(c)));
        }
    }
    let differences = crate::config::file::differences(&old, cfg);
    Err(refuse(
        dir,
        &format!(
            "holds the packing of another job (config.toml differs: {})",
            differences.join(", ")
        ),
    ))
}
