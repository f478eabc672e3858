//! Where a packing starts, decided from what its directory holds, by reading only: finished
//! earlier, continued from its checkpoint, or afresh. A directory holding a packing that
//! cannot be shown to be this job's is refused, with nothing changed, unless `--restart`.

use crate::checkpoint::{decode, Checkpoint, CheckpointError};
use crate::config::RunConfig;
use crate::report::SUMMARY_HEADER;
use crate::scene::InputError;
use crate::sweep::read_rows;
use std::fs;
use std::path::Path;

/// Where a packing starts.
#[derive(Debug)]
pub enum Start {
    /// Finished earlier: its summary row.
    Finished(Vec<String>),
    /// Continue from this checkpoint (of this job, or of one that compacts alike and had not
    /// begun to settle).
    Resume(Box<Checkpoint>),
    /// From the initial state.
    Fresh {
        /// Whether the directory holds outputs of an earlier run to remove first.
        discard: bool,
    },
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

/// The summary row of a finished packing's `result.csv`, if it is whole: one row of the
/// current columns, every value but the hash a finite number, and the job's α, N and seed;
/// and the bulky outputs (not committed) beside it, else they are regenerated.
pub fn finished_row(dir: &Path, cfg: &RunConfig) -> Option<Vec<String>> {
    if !dir.join("particles.csv").exists() {
        return None;
    }
    let rows = read_rows(&dir.join("result.csv")).ok()?;
    let [row] = rows.as_slice() else { return None };
    let (hash, numbers) = row.split_last()?;
    let values: Vec<f64> = numbers
        .iter()
        .map(|v| v.parse::<f64>().ok())
        .collect::<Option<_>>()?;
    let whole = row.len() == SUMMARY_HEADER.len()
        && values.iter().all(|v| v.is_finite())
        && hash.len() == 16
        && u64::from_str_radix(hash, 16).is_ok()
        && values[0] == cfg.alpha
        && values[1] == cfg.particles as f64
        && values[2] == cfg.seed as f64;
    whole.then(|| row.clone())
}

/// The job recorded in the configuration file at `path` (read as `--config` reads it), for
/// comparing with `cfg`.
pub fn read_record(path: &Path, cfg: &RunConfig) -> Result<RunConfig, RecordError> {
    if !path.exists() {
        return Err(RecordError::Missing);
    }
    let settings = crate::config_file::read(path).map_err(|e| RecordError::Unreadable(e.0))?;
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
        return Ok(Start::Fresh { discard: false });
    }
    if restart {
        // Continuing a checkpoint of the same compaction gives the bits of a fresh start.
        return Ok(match checkpoint(dir, cfg) {
            Ok(c) => Start::Resume(Box::new(c)),
            Err(_) => Start::Fresh { discard: true },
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
            return Ok(Start::Finished(row));
        }
        if !has_checkpoint {
            // A result without its checkpoint: recomputing it gives the same bits.
            return Ok(Start::Fresh { discard: true });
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
    let differences = crate::config_file::differences(&old, cfg);
    Err(refuse(
        dir,
        &format!(
            "holds the packing of another job (config.toml differs: {})",
            differences.join(", ")
        ),
    ))
}
