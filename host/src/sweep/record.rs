//! `sweep.toml`: which packings a sweep (or one shard of it) is part of, so that `host merge`
//! can tell a complete shard set of one sweep from shards of different sweeps or a set with
//! one missing.

use crate::error::InputError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file name in a sweep's output directory.
pub const FILE: &str = "sweep.toml";

/// One packing of the whole sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PackingEntry {
    /// Its directory name.
    pub dir: String,
    /// Size ratio.
    pub alpha: f64,
    /// Seed.
    pub seed: u64,
    /// Its job hash ([`crate::io::checkpoint::JobId::job`]), hex.
    pub job: String,
}

/// The record of a sweep or of one shard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepRecord {
    /// `[i, n]` for share `i` of `n` (`host sweep --shard I/N`); absent for a whole sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<[usize; 2]>,
    /// Every packing of the whole sweep, in sweep order (packing `k` belongs to share
    /// `k mod n + 1`).
    pub packing: Vec<PackingEntry>,
}

impl SweepRecord {
    /// The record as TOML.
    pub fn to_toml(&self) -> String {
        // Strings, finite floats and small integers only: always representable.
        toml::to_string(self).unwrap_or_default()
    }

    /// Reads `dir/sweep.toml`.
    pub fn read(dir: &Path) -> Result<SweepRecord, InputError> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            InputError(format!(
                "{}: cannot read ({e}): not the output of `host sweep`, or of an older polypack (rerun the same sweep command there: its finished packings are kept)",
                path.display()
            ))
        })?;
        toml::from_str(&text).map_err(|e| {
            InputError(format!(
                "{}: {}",
                path.display(),
                e.message().trim().replace('\n', "; ")
            ))
        })
    }

    /// Whether packing `k` of the whole sweep belongs to this share.
    pub fn holds(&self, k: usize) -> bool {
        match self.shard {
            Some([i, n]) => n > 0 && k % n + 1 == i,
            None => true,
        }
    }
}
