//! `host figures DIR`: the figures redrawn from a directory's CSV files.

use crate::error::{Error, InputError};

/// Draws the figures of `dir`; a missing or malformed CSV is bad input (exit code 2).
pub(super) fn figures(
    dir: &std::path::Path,
    pdc_alpha: Option<f64>,
    quiet: bool,
) -> Result<(), Error> {
    let written = crate::figures::draw_all(dir, pdc_alpha)
        .map_err(|e| Error::Input(InputError(e.to_string())))?;
    if !quiet {
        let place = written
            .first()
            .and_then(|p| p.parent())
            .unwrap_or(dir)
            .display();
        eprintln!("figures: {} SVG files in {place}", written.len());
    }
    Ok(())
}
