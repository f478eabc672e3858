//! The summary row of one packing: one header, one writer and one reader for `result.csv`,
//! `summary.csv` and everything that reads them (resume, merge, statistics, figures, the
//! convergence table).

use crate::io::csv_table::{read_rows, TableError};
use std::path::Path;

/// Columns of `summary.csv` (and of each packing's `result.csv`), in order.
pub const HEADER: &[&str] = &[
    "alpha",
    "particles",
    "seed",
    "phi",
    "phi_bulk",
    "z",
    "z_mech",
    "z_bulk",
    "rattler_fraction",
    "floating_fraction",
    "p_c3",
    "p_c4",
    "p_c5",
    "p_c6",
    "p_c7",
    "z_mech_bulk",
    "floating_fraction_bulk",
    "p_c3_bulk",
    "p_c4_bulk",
    "p_c5_bulk",
    "p_c6_bulk",
    "p_c7_bulk",
    "steps",
    "sim_time_s",
    "wall_time_s",
    "max_overlap_ratio",
    "wall_force_ratio",
    "bulk_lo",
    "bulk_hi",
    "state_hash",
];

/// Contact numbers whose share P_c is a column (`p_c3` .. `p_c7`).
pub const PC_COLUMNS: std::ops::RangeInclusive<usize> = 3..=7;

/// One packing's results. Fractions and P_c are of all particles (whole cell) or of those
/// centred in the bulk window (`_bulk`); heights in `d_min`.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Size ratio.
    pub alpha: f64,
    /// Particles.
    pub particles: u64,
    /// Placement seed.
    pub seed: u64,
    /// Packing fraction of the whole cell.
    pub phi: f64,
    /// Packing fraction of the bulk window.
    pub phi_bulk: f64,
    /// Mean contact number.
    pub z: f64,
    /// Mean contact number without rattlers.
    pub z_mech: f64,
    /// Mean contact number in the bulk window.
    pub z_bulk: f64,
    /// Rattlers (fewer than four contacts, removed iteratively).
    pub rattler_fraction: f64,
    /// Particles with no contact at all.
    pub floating_fraction: f64,
    /// P_c(3) .. P_c(7), whole cell.
    pub p_c: [f64; 5],
    /// `z_mech` over the stable particles centred in the bulk window.
    pub z_mech_bulk: f64,
    /// Floating fraction in the bulk window.
    pub floating_fraction_bulk: f64,
    /// P_c(3) .. P_c(7), bulk window.
    pub p_c_bulk: [f64; 5],
    /// Steps run.
    pub steps: u64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the compaction, s.
    pub wall_time_s: f64,
    /// Largest overlap over `d_max`.
    pub max_overlap_ratio: f64,
    /// The particles' force on the top wall over the load.
    pub wall_force_ratio: f64,
    /// Bottom of the bulk window.
    pub bulk_lo: f64,
    /// Top of the bulk window.
    pub bulk_hi: f64,
    /// FNV-1a 64 of the final raw state.
    pub state_hash: u64,
}

impl SummaryRow {
    /// The row as CSV fields, in [`HEADER`] order, each with its fixed precision (a row read
    /// back and written again gives the same bytes).
    pub fn record(&self) -> Vec<String> {
        let mut r = vec![
            format!("{}", self.alpha),
            self.particles.to_string(),
            self.seed.to_string(),
            format!("{:.6}", self.phi),
            format!("{:.6}", self.phi_bulk),
            format!("{:.4}", self.z),
            format!("{:.4}", self.z_mech),
            format!("{:.4}", self.z_bulk),
            format!("{:.5}", self.rattler_fraction),
            format!("{:.5}", self.floating_fraction),
        ];
        r.extend(self.p_c.iter().map(|p| format!("{p:.5}")));
        r.push(format!("{:.4}", self.z_mech_bulk));
        r.push(format!("{:.5}", self.floating_fraction_bulk));
        r.extend(self.p_c_bulk.iter().map(|p| format!("{p:.5}")));
        r.extend([
            self.steps.to_string(),
            format!("{:.6e}", self.sim_time_s),
            format!("{:.2}", self.wall_time_s),
            format!("{:.3e}", self.max_overlap_ratio),
            format!("{:.5}", self.wall_force_ratio),
            format!("{:.4}", self.bulk_lo),
            format!("{:.4}", self.bulk_hi),
            format!("{:016x}", self.state_hash),
        ]);
        r
    }

    /// Parses CSV fields in [`HEADER`] order: every number finite, the counts integers, the
    /// hash 16 hex digits.
    pub fn parse(fields: &[String]) -> Result<SummaryRow, String> {
        if fields.len() != HEADER.len() {
            return Err(format!(
                "{} fields, the summary has {} columns",
                fields.len(),
                HEADER.len()
            ));
        }
        let real = |k: usize| -> Result<f64, String> {
            fields[k]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{} `{}` is not a finite number", HEADER[k], fields[k]))
        };
        let count = |k: usize| -> Result<u64, String> {
            fields[k]
                .parse::<u64>()
                .map_err(|_| format!("{} `{}` is not a count", HEADER[k], fields[k]))
        };
        let five = |first: usize| -> Result<[f64; 5], String> {
            Ok([
                real(first)?,
                real(first + 1)?,
                real(first + 2)?,
                real(first + 3)?,
                real(first + 4)?,
            ])
        };
        let hash = &fields[29];
        let state_hash = u64::from_str_radix(hash, 16)
            .ok()
            .filter(|_| hash.len() == 16)
            .ok_or_else(|| format!("state_hash `{hash}` is not 16 hex digits"))?;
        Ok(SummaryRow {
            alpha: real(0)?,
            particles: count(1)?,
            seed: count(2)?,
            phi: real(3)?,
            phi_bulk: real(4)?,
            z: real(5)?,
            z_mech: real(6)?,
            z_bulk: real(7)?,
            rattler_fraction: real(8)?,
            floating_fraction: real(9)?,
            p_c: five(10)?,
            z_mech_bulk: real(15)?,
            floating_fraction_bulk: real(16)?,
            p_c_bulk: five(17)?,
            steps: count(22)?,
            sim_time_s: real(23)?,
            wall_time_s: real(24)?,
            max_overlap_ratio: real(25)?,
            wall_force_ratio: real(26)?,
            bulk_lo: real(27)?,
            bulk_hi: real(28)?,
            state_hash,
        })
    }

    /// The names of the quantities statistics are taken of, in [`HEADER`] order: every
    /// column but the identifiers (α, N, seed), the window bounds and the hash.
    pub fn quantity_names() -> &'static [&'static str] {
        &HEADER[3..27]
    }

    /// The values of [`SummaryRow::quantity_names`], by name.
    pub fn quantities(&self) -> Vec<(&'static str, f64)> {
        let mut v = vec![
            self.phi,
            self.phi_bulk,
            self.z,
            self.z_mech,
            self.z_bulk,
            self.rattler_fraction,
            self.floating_fraction,
        ];
        v.extend(self.p_c);
        v.extend([self.z_mech_bulk, self.floating_fraction_bulk]);
        v.extend(self.p_c_bulk);
        v.extend([
            self.steps as f64,
            self.sim_time_s,
            self.wall_time_s,
            self.max_overlap_ratio,
            self.wall_force_ratio,
        ]);
        Self::quantity_names().iter().copied().zip(v).collect()
    }

    /// P_c(c) of the whole cell, for `c` in [`PC_COLUMNS`].
    pub fn pc(&self, c: usize) -> Option<f64> {
        c.checked_sub(3).and_then(|k| self.p_c.get(k)).copied()
    }

    /// Reads the rows of a `summary.csv` or `result.csv`; errors name the file and the line.
    pub fn read(path: &Path) -> Result<Vec<SummaryRow>, TableError> {
        let bad = |line: usize, message: String| TableError {
            file: path.to_path_buf(),
            line,
            message,
        };
        let text =
            std::fs::read_to_string(path).map_err(|e| bad(0, format!("cannot read: {e}")))?;
        let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
        if header != HEADER {
            return Err(bad(1, "not the summary header of this polypack".into()));
        }
        read_rows(path)
            .map_err(|e| bad(0, e.to_string()))?
            .iter()
            .enumerate()
            .map(|(k, r)| SummaryRow::parse(r).map_err(|m| bad(k + 2, m)))
            .collect()
    }

    /// Writes `rows` as a summary table (temporary sibling, then rename).
    pub fn write(path: &Path, rows: &[SummaryRow]) -> std::io::Result<()> {
        let records: Vec<Vec<String>> = rows.iter().map(SummaryRow::record).collect();
        crate::io::atomic::write_csv(path, HEADER, &records)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> SummaryRow {
        SummaryRow {
            alpha: 2.5,
            particles: 3000,
            seed: 7,
            phi: 0.6431234,
            phi_bulk: 0.65,
            z: 5.91234,
            z_mech: 6.1,
            z_bulk: 6.0,
            rattler_fraction: 0.02,
            floating_fraction: 0.01,
            p_c: [0.01, 0.2, 0.3, 0.3, 0.1],
            z_mech_bulk: 6.05,
            floating_fraction_bulk: 0.005,
            p_c_bulk: [0.0, 0.21, 0.31, 0.29, 0.11],
            steps: 936_000,
            sim_time_s: 1.234e-2,
            wall_time_s: 402.94,
            max_overlap_ratio: 1.1e-3,
            wall_force_ratio: 0.99995,
            bulk_lo: 3.75,
            bulk_hi: 21.0,
            state_hash: 0x1800_534f_bfb4_e082,
        }
    }

    /// Written, parsed and written again: the same fields; the quantities name their columns.
    #[test]
    fn a_row_round_trips_through_its_fields() {
        let fields = row().record();
        assert_eq!(fields.len(), HEADER.len());
        let back = SummaryRow::parse(&fields).expect("parse");
        assert_eq!(back.record(), fields);
        assert_eq!(back.state_hash, row().state_hash);
        assert_eq!(back.pc(4), Some(0.2));
        let q = back.quantities();
        assert_eq!(q.len(), SummaryRow::quantity_names().len());
        assert_eq!(q[0], ("phi", back.phi));
        assert_eq!(q[8], ("p_c4", back.p_c[1]));
        assert_eq!(q.last(), Some(&("wall_force_ratio", back.wall_force_ratio)));
    }

    #[test]
    fn damaged_rows_are_refused_naming_the_column() {
        let mut f = row().record();
        f[3] = "NaN".into();
        assert!(SummaryRow::parse(&f)
            .expect_err("NaN")
            .contains("phi `NaN`"));
        let mut f = row().record();
        f[29] = "xyz".into();
        assert!(SummaryRow::parse(&f)
            .expect_err("hash")
            .contains("state_hash"));
        let f = row().record();
        assert!(SummaryRow::parse(&f[..10])
            .expect_err("short")
            .contains("10 fields"));
    }
}
