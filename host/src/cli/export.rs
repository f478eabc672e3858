//! `host export-lammps DIR --out FILE`: a packing's saved state as a LAMMPS data file.

use crate::error::Error;

/// `host export-lammps`: the packing of `dir` (its config.toml and checkpoint) as LAMMPS data.
pub(super) fn export_lammps(dir: &std::path::Path, out: &std::path::Path) -> Result<(), Error> {
    let (_, p) = crate::sweep::load_packing(dir)?;
    crate::io::atomic::write(out, crate::io::lammps::data_file(&p).as_bytes())
        .map_err(|e| Error::Run(format!("{}: {e}", out.display())))
}
