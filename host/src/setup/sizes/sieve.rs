//! A measured size distribution from a CSV file: diameter against cumulative fraction, as a
//! sieve analysis (percent passing) or a laser-diffraction report gives it.
//!
//! The header names the columns and so says what they hold: the diameter as `diameter_m`,
//! `diameter_mm`, `diameter_um` or `diameter_relative` (any unit: the shape only, `--d-max`
//! sets the scale), and the fraction as `cumulative_number`, `cumulative_volume` or
//! `cumulative_mass`, with `_percent` appended for 0–100. Lines starting with `#` are
//! comments. Between points the fraction is linear in `ln d` (a sieve curve's semi-log
//! plot); by number it is turned into volume exactly on each such segment.

use super::curve::{Basis, Scale};
use crate::error::{show, InputError};
use std::path::Path;

/// A measured curve, as cumulative volume fractions at its points.
#[derive(Debug, Clone, PartialEq)]
pub struct SieveCurve {
    /// The unit of the diameters.
    pub scale: Scale,
    /// Diameters, increasing (metres for [`Scale::Metres`]).
    pub diameters: Vec<f64>,
    /// The basis the file gave.
    pub basis: Basis,
    /// The given cumulative fractions, normalised to run from 0 to 1 over the points.
    pub fractions: Vec<f64>,
    /// Cumulative volume at each point, 0 to 1.
    pub volume: Vec<f64>,
    /// Fraction (in the file's basis) below the first point and above the last, left out.
    pub outside: f64,
}

/// The diameter columns a header may name, with their factor to metres (`None`: relative).
const DIAMETER_COLUMNS: [(&str, Option<f64>); 4] = [
    ("diameter_m", Some(1.0)),
    ("diameter_mm", Some(1e-3)),
    ("diameter_um", Some(1e-6)),
    ("diameter_relative", None),
];

impl SieveCurve {
    /// Reads the curve at `path`.
    pub fn read(path: &Path) -> Result<SieveCurve, InputError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError(format!("--psd {}: cannot read: {e}", path.display())))?;
        SieveCurve::parse(&text, path)
    }

    /// Parses a curve's text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<SieveCurve, InputError> {
        let bad = |line: usize, msg: String| {
            InputError(format!("--psd {} line {line}: {msg}", path.display()))
        };
        let mut rows = text
            .lines()
            .enumerate()
            .map(|(k, l)| (k + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((header_line, header)) = rows.next() else {
            return Err(InputError(format!(
                "--psd {}: no header (expected e.g. `diameter_mm,cumulative_mass_percent`)",
                path.display()
            )));
        };
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        let allowed_d = "diameter_m, diameter_mm, diameter_um or diameter_relative";
        let allowed_f =
            "cumulative_number, cumulative_volume or cumulative_mass, optionally with _percent";
        if cols.len() != 2 {
            return Err(bad(
                header_line,
                format!(
                    "the header `{header}` must name two columns: the diameter ({allowed_d}) and the cumulative fraction ({allowed_f})"
                ),
            ));
        }
        let Some(&(_, to_metres)) = DIAMETER_COLUMNS.iter().find(|(n, _)| *n == cols[0]) else {
            return Err(bad(
                header_line,
                format!(
                    "unknown diameter column `{}` (allowed: {allowed_d})",
                    cols[0]
                ),
            ));
        };
        let (fraction, percent) = match cols[1].strip_suffix("_percent") {
            Some(f) => (f, true),
            None => (cols[1], false),
        };
        let basis = fraction
            .strip_prefix("cumulative_")
            .and_then(Basis::from_name)
            .ok_or_else(|| {
                bad(
                    header_line,
                    format!(
                        "unknown fraction column `{}` (allowed: {allowed_f})",
                        cols[1]
                    ),
                )
            })?;
        let full = if percent { 100.0 } else { 1.0 };
        let mut diameters: Vec<f64> = Vec::new();
        let mut given: Vec<f64> = Vec::new();
        for (line, row) in rows {
            let fields: Vec<&str> = row.split(',').map(str::trim).collect();
            if fields.len() != 2 {
                return Err(bad(line, format!("`{row}` must hold two numbers")));
            }
            let number = |s: &str, what: &str| {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(line, format!("{what} `{s}` is not a finite number")))
            };
            let d = number(fields[0], "diameter")? * to_metres.unwrap_or(1.0);
            let f = number(fields[1], "fraction")?;
            if d <= 0.0 {
                return Err(bad(line, format!("diameter {} must be > 0", show(d))));
            }
            if let Some(&prev) = diameters.last() {
                if d <= prev {
                    return Err(bad(
                        line,
                        format!(
                            "diameter {} must be larger than the row before's {}",
                            show(d),
                            show(prev)
                        ),
                    ));
                }
            }
            if !(0.0..=full).contains(&f) {
                return Err(bad(
                    line,
                    format!("fraction {} must be in [0, {full}]", show(f)),
                ));
            }
            if let Some(&prev) = given.last() {
                if f < prev {
                    return Err(bad(
                        line,
                        format!(
                            "fraction {} must not fall below the row before's {} (the curve is cumulative)",
                            show(f),
                            show(prev)
                        ),
                    ));
                }
            }
            diameters.push(d);
            given.push(f / full);
        }
        let (first, last) = match (given.first(), given.last()) {
            (Some(&a), Some(&b)) if given.len() >= 2 && b > a => (a, b),
            _ => {
                return Err(InputError(format!(
                    "--psd {}: the curve needs at least two rows with a rising fraction",
                    path.display()
                )))
            }
        };
        let fractions: Vec<f64> = given.iter().map(|f| (f - first) / (last - first)).collect();
        let volume = volume_at_points(&diameters, &fractions, basis);
        Ok(SieveCurve {
            scale: if to_metres.is_some() {
                Scale::Metres
            } else {
                Scale::Relative
            },
            diameters,
            basis,
            fractions,
            volume,
            outside: first + (1.0 - last),
        })
    }

    /// The first and last diameter.
    pub fn range(&self) -> (f64, f64) {
        (self.diameters[0], self.diameters[self.diameters.len() - 1])
    }

    /// G(d) for `d` inside the range.
    pub fn volume_cdf(&self, d: f64) -> f64 {
        let k = self
            .diameters
            .partition_point(|&x| x <= d)
            .clamp(1, self.diameters.len() - 1)
            - 1;
        let (d0, d1) = (self.diameters[k], self.diameters[k + 1]);
        let (g0, g1) = (self.volume[k], self.volume[k + 1]);
        match self.basis {
            Basis::Volume | Basis::Mass => g0 + (g1 - g0) * libm::log(d / d0) / libm::log(d1 / d0),
            // On the segment the number density in ln d is constant, so the volume grows
            // like d³ − d0³.
            Basis::Number => {
                let (c0, c1, c) = (d0 * d0 * d0, d1 * d1 * d1, d * d * d);
                g0 + (g1 - g0) * (c - c0) / (c1 - c0)
            }
        }
    }
}

/// Cumulative volume at each point of a curve linear in `ln d` between points.
fn volume_at_points(d: &[f64], f: &[f64], basis: Basis) -> Vec<f64> {
    if basis != Basis::Number {
        return f.to_vec();
    }
    // ∫ d³ dF over a segment where dF/d(ln d) is constant.
    let mut acc = vec![0.0];
    for k in 0..d.len() - 1 {
        let slope = (f[k + 1] - f[k]) / libm::log(d[k + 1] / d[k]);
        // Products, not `powi`: IEEE multiplication is the same on every platform.
        let cube = |x: f64| x * x * x;
        let v = slope * (cube(d[k + 1]) - cube(d[k])) / 3.0;
        acc.push(acc[k] + v);
    }
    let total = acc[acc.len() - 1];
    acc.iter().map(|v| v / total).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SieveCurve, InputError> {
        SieveCurve::parse(text, Path::new("c.csv"))
    }

    #[test]
    fn a_percent_passing_curve_in_millimetres_reads_as_volume_in_metres() {
        let c = parse("# sand\ndiameter_mm,cumulative_mass_percent\n0.1,0\n1,50\n10,100\n")
            .expect("parse");
        assert_eq!(c.scale, Scale::Metres);
        assert_eq!(c.range(), (1e-4, 1e-2));
        assert_eq!(c.volume, [0.0, 0.5, 1.0]);
        // Linear in ln d: halfway between 0.1 and 1 mm in ln d is sqrt(0.1) mm.
        let g = c.volume_cdf(libm::sqrt(0.1) * 1e-3);
        assert!((g - 0.25).abs() < 1e-12, "{g}");
    }

    /// By number, each segment's volume is ∫ d³ dF with F linear in ln d: for two segments of
    /// equal number fraction the volumes are in the ratio of their (d1³ − d0³).
    #[test]
    fn a_number_curve_becomes_volume_by_the_exact_segment_integral() {
        let c = parse("diameter_relative,cumulative_number\n1,0\n2,0.5\n4,1\n").expect("parse");
        let v1 = (8.0 - 1.0) / libm::log(2.0);
        let v2 = (64.0 - 8.0) / libm::log(2.0);
        assert!((c.volume[1] - v1 / (v1 + v2)).abs() < 1e-15);
        assert_eq!(c.scale, Scale::Relative);
    }

    #[test]
    fn material_outside_the_points_is_left_out_and_counted() {
        let c = parse("diameter_um,cumulative_volume\n10,0.1\n100,0.9\n").expect("parse");
        assert_eq!(c.fractions, [0.0, 1.0]);
        assert!((c.outside - 0.2).abs() < 1e-15);
    }

    #[test]
    fn bad_curves_are_refused_by_line_and_value() {
        let cases = [
            ("", "no header"),
            ("d,cumulative_mass\n", "unknown diameter column `d`"),
            ("diameter_m,passing\n", "unknown fraction column `passing`"),
            ("diameter_m,cumulative_mass,x\n", "must name two columns"),
            (
                "diameter_m,cumulative_mass\n1,0\n1,1\n",
                "line 3: diameter 1 must be larger",
            ),
            (
                "diameter_m,cumulative_mass\n1,0.5\n2,0.4\n",
                "line 3: fraction 0.4 must not fall",
            ),
            (
                "diameter_m,cumulative_mass\n-1,0\n",
                "line 2: diameter -1 must be > 0",
            ),
            (
                "diameter_m,cumulative_mass\n1,1.5\n",
                "line 2: fraction 1.5 must be in [0, 1]",
            ),
            (
                "diameter_m,cumulative_mass_percent\n1,101\n",
                "fraction 101 must be in [0, 100]",
            ),
            (
                "diameter_m,cumulative_mass\n1,nan\n",
                "fraction `nan` is not a finite number",
            ),
            (
                "diameter_m,cumulative_mass\n1;0\n",
                "`1;0` must hold two numbers",
            ),
            (
                "diameter_m,cumulative_mass\n1,0.5\n2,0.5\n",
                "at least two rows with a rising",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text).expect_err(text).0;
            assert!(e.contains(want), "{text:?}: {e}");
            assert!(e.starts_with("--psd c.csv"), "{e}");
        }
    }
}
