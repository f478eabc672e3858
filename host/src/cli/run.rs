//! `host run` and `host sweep`: the jobs of the command line, validated as a whole, run under
//! the lock of the output directory, then the figures and the summary table.

use super::figures::figures;
use super::lists;
use super::options::Common;
use crate::analysis::summary::SummaryRow;
use crate::error::{Error, InputError};
use crate::io::out_lock::OutLock;
use crate::sweep::Sweep;
use std::fmt::Write as _;

/// The sweep of `--alpha` and `--seeds` with the shared options.
pub(super) fn jobs(
    alpha: &str,
    seeds: &str,
    common: &Common,
    explicit: &[String],
) -> Result<Sweep, InputError> {
    let seeds = lists::seeds(seeds)?;
    let mut explicit = explicit.to_vec();
    // A requested distribution sets α: one packing per seed.
    let alphas = if common.requests_sizes()? {
        if explicit.iter().any(|e| e == "alpha") {
            return Err(InputError(format!(
                "--alpha {alpha} is not allowed with a requested size distribution (--psd, or the [sizes] of --config): its classes set the size ratio"
            )));
        }
        vec![f64::NAN]
    } else {
        // A sweep's α and seeds are its lists: a file's alpha and seed do not apply.
        explicit.push("alpha".to_string());
        lists::alphas(alpha)?
    };
    explicit.push("seed".to_string());
    let mut jobs = Vec::new();
    for &a in &alphas {
        for &s in &seeds {
            jobs.push(common.config(a, s, &explicit)?);
        }
    }
    Ok(common.sweep(jobs))
}

/// Validates the whole sweep, then locks its output directory for the runs and the figures.
pub(super) fn run(sweep: Sweep, threads: usize, stdout: &mut String) -> Result<(), Error> {
    sweep.validate(threads)?;
    let lock = OutLock::acquire(&sweep.out)?;
    let rows = sweep.run_locked(&lock, threads)?;
    figures(
        &sweep.out,
        None,
        sweep.progress == crate::protocol::progress::Verbosity::Quiet,
    )?;
    print_rows(&rows, stdout);
    Ok(())
}

/// The summary table on stdout.
pub(super) fn print_rows(rows: &[SummaryRow], stdout: &mut String) {
    let _ = writeln!(stdout, "{}", crate::analysis::summary::HEADER.join(","));
    for r in rows {
        let _ = writeln!(stdout, "{}", r.record().join(","));
    }
}
