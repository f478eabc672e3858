//! A sweep's tables gathered from its packing directories, and a saved packing loaded back.

use crate::analysis::outputs::{BY_SIZE_HEADER, CONNECTIVITY_HEADER};
use crate::analysis::summary::SummaryRow;
use crate::config::RunConfig;
use crate::error::{Error, InputError};
use crate::io::atomic;
use crate::io::checkpoint::restore;
use crate::io::csv_table::read_rows;
use crate::setup::limits::check_memory;
use crate::setup::packing::check_particles;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Writes a sweep's tables into `out` from its finished packings (directory and summary row,
/// in job order): `summary.csv`; `connectivity.csv`, `connectivity_bulk.csv` and
/// `connectivity_by_size.csv` gathered from the packing directories; `summary_stats.csv`,
/// the per-α statistics over seeds of those tables; and `paper_comparison.md`, the paper's
/// numbers next to them.
pub fn write_tables(out: &Path, finished: &[(PathBuf, SummaryRow)]) -> Result<(), Error> {
    let io = |e: io::Error| Error::Run(format!("writing sweep tables: {e}"));
    let rows: Vec<SummaryRow> = finished.iter().map(|(_, r)| r.clone()).collect();
    SummaryRow::write(&out.join("summary.csv"), &rows).map_err(io)?;
    for (name, header) in [
        ("connectivity.csv", CONNECTIVITY_HEADER),
        ("connectivity_bulk.csv", CONNECTIVITY_HEADER),
        ("connectivity_by_size.csv", BY_SIZE_HEADER),
    ] {
        let mut gathered = Vec::new();
        for (dir, _) in finished {
            gathered.extend(read_rows(&dir.join(name)).map_err(|e| Error::Run(e.to_string()))?);
        }
        atomic::write_csv(&out.join(name), header, &gathered).map_err(io)?;
    }
    let stats = crate::analysis::seed_stats::rows(out).map_err(|e| Error::Run(e.to_string()))?;
    atomic::write_csv(
        &out.join("summary_stats.csv"),
        crate::analysis::seed_stats::STATS_HEADER,
        &stats,
    )
    .map_err(io)?;
    atomic::write(
        &out.join("paper_comparison.md"),
        crate::analysis::comparison::markdown(&stats).as_bytes(),
    )
    .map_err(io)?;
    Ok(())
}

/// The packing saved in a packing directory: its `config.toml` set up again and its
/// `checkpoint.bin` restored, which must belong to that configuration (for exports,
/// benchmarks and profiling of a finished state).
pub fn load_packing(dir: &Path) -> Result<(RunConfig, crate::setup::packing::Packing), InputError> {
    let settings = crate::config::file::read(&dir.join("config.toml"))?;
    let mut cfg = RunConfig::default();
    settings.apply(&mut cfg);
    if cfg.init_fnv != 0 {
        // Its box and classes came from the --init file, which the directory does not hold.
        return Err(InputError(format!(
            "{}: started from an --init file, which cannot be reloaded from the directory yet",
            dir.display()
        )));
    }
    check_particles(&cfg.sizes, cfg.alpha, cfg.particles, true)?;
    check_memory(cfg.particles, 1, 1)?;
    let mut p = cfg.setup()?;
    let ckpt = dir.join("checkpoint.bin");
    let bad = |e: String| InputError(format!("{}: {e}", ckpt.display()));
    let bytes = fs::read(&ckpt).map_err(|e| bad(e.to_string()))?;
    restore(&mut p, &bytes, cfg.identity()).map_err(|e| {
        bad(format!(
            "{e}; rerun the packing there (the same command, with --restart) to write a checkpoint of its job"
        ))
    })?;
    Ok((cfg, p))
}
