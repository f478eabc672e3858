//! `paper_comparison.md`: the numbers the paper reports next to a sweep's, mean ±
//! sample sd over seeds per α, drawn from the rows of `summary_stats.csv`.

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Mean, sample sd and number of seeds of one quantity at one α.
#[derive(Debug, Clone, Copy)]
struct Stat {
    seeds: usize,
    mean: f64,
    sd: f64,
}

/// How a quantity is printed.
#[derive(Debug, Clone, Copy)]
enum Style {
    /// Fixed decimals.
    Fixed(usize),
    /// As a percentage, one decimal.
    Percent,
    /// Two significant digits, scientific.
    Scientific,
    /// Thousands, no decimals (step counts).
    Thousands,
}

/// One table row: label, what the paper says, the quantity in `summary_stats.csv`, style.
const ROWS: &[(&str, &str, &str, Style)] = &[
    (
        "Φ, whole cell",
        "0.643 (α = 1) … 0.71 (α = 5), near-linear",
        "phi",
        Style::Fixed(4),
    ),
    ("Φ, bulk window", "(same)", "phi_bulk", Style::Fixed(4)),
    ("Z, all particles", "≈ 6", "z", Style::Fixed(3)),
    (
        "Z_mech (rattlers removed), whole",
        "≈ 6",
        "z_mech",
        Style::Fixed(3),
    ),
    ("Z_mech, bulk", "≈ 6", "z_mech_bulk", Style::Fixed(3)),
    (
        "floating (c = 0), whole",
        "almost none at α = 4, 5",
        "floating_fraction",
        Style::Percent,
    ),
    (
        "floating, bulk",
        "(same)",
        "floating_fraction_bulk",
        Style::Percent,
    ),
    (
        "rattlers (c < 4, iterated)",
        "–",
        "rattler_fraction",
        Style::Percent,
    ),
    ("P_c(3), whole", "≈ 0", "p_c3", Style::Fixed(4)),
    ("P_c(3), bulk", "≈ 0", "p_c3_bulk", Style::Fixed(4)),
    (
        "P_c(4), whole",
        "grows from α = 3 to ≈ ½ at α = 5",
        "p_c4",
        Style::Fixed(3),
    ),
    ("P_c(4), bulk", "(same)", "p_c4_bulk", Style::Fixed(3)),
    (
        "P_c(4) of c ≥ 4, whole",
        "(same)",
        "p_c4_of_c_ge_4",
        Style::Fixed(3),
    ),
    (
        "P_c(4) of c ≥ 4, bulk",
        "(same)",
        "p_c4_of_c_ge_4_bulk",
        Style::Fixed(3),
    ),
    ("P_c(5), whole", "≈ 20 %", "p_c5", Style::Fixed(3)),
    ("P_c(5), bulk", "(same)", "p_c5_bulk", Style::Fixed(3)),
    (
        "P_c(5) of c ≥ 4, whole",
        "(same)",
        "p_c5_of_c_ge_4",
        Style::Fixed(3),
    ),
    (
        "P_c(5) of c ≥ 4, bulk",
        "(same)",
        "p_c5_of_c_ge_4_bulk",
        Style::Fixed(3),
    ),
    (
        "P_c(6), whole",
        "peak at α = 1, falls with α",
        "p_c6",
        Style::Fixed(3),
    ),
    ("P_c(6), bulk", "(same)", "p_c6_bulk", Style::Fixed(3)),
    (
        "P_c(6) of c ≥ 4, whole",
        "(same)",
        "p_c6_of_c_ge_4",
        Style::Fixed(3),
    ),
    ("P_c(7), whole", "fewer with α", "p_c7", Style::Fixed(3)),
    (
        "P_dc(d_r = 1, c = 4), of all",
        "> 30 % at α = 5, the largest share",
        "p_dc_smallest_c4",
        Style::Fixed(3),
    ),
    (
        "P_dc(1, 4), of c ≥ 4",
        "(same)",
        "p_dc_smallest_c4_of_c_ge_4",
        Style::Fixed(3),
    ),
    (
        "δ_max / d_max",
        "~1e-3 (chosen)",
        "max_overlap_ratio",
        Style::Scientific,
    ),
    (
        "top-wall force / load",
        "1 (static)",
        "wall_force_ratio",
        Style::Fixed(3),
    ),
    ("steps (thousands)", "–", "steps", Style::Thousands),
    ("simulated time (s)", "–", "sim_time_s", Style::Scientific),
    ("wall time (s)", "–", "wall_time_s", Style::Fixed(0)),
];

fn cell(s: Stat, style: Style) -> String {
    let pm = |m: String, d: String| {
        if s.seeds > 1 {
            format!("{m} ± {d}")
        } else {
            m
        }
    };
    match style {
        Style::Fixed(k) => pm(format!("{:.k$}", s.mean), format!("{:.k$}", s.sd)),
        Style::Percent => pm(
            format!("{:.1} %", 100.0 * s.mean),
            format!("{:.1} %", 100.0 * s.sd),
        ),
        Style::Scientific => pm(format!("{:.1e}", s.mean), format!("{:.1e}", s.sd)),
        Style::Thousands => pm(format!("{:.0}", s.mean / 1e3), format!("{:.0}", s.sd / 1e3)),
    }
}

/// Least-squares line through `(x, y)`: slope, intercept and the largest |residual|.
fn line_fit(points: &[(f64, f64)]) -> (f64, f64, f64) {
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let intercept = my - slope * mx;
    let worst = points
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).abs())
        .fold(0.0, f64::max);
    (slope, intercept, worst)
}

/// The Markdown comparison for the `summary_stats.csv` rows `stats` (as
/// [`crate::analysis::seed_stats::rows`] returns them).
pub fn markdown(stats: &[Vec<String>]) -> String {
    let mut by: BTreeMap<(i64, String), Stat> = BTreeMap::new();
    for r in stats {
        let num = |k: usize| r.get(k).and_then(|s| s.parse::<f64>().ok());
        if let (Some(a), Some(q), Some(n), Some(m), Some(sd)) =
            (num(0), r.get(1), num(2), num(3), num(4))
        {
            let stat = Stat {
                seeds: n as usize,
                mean: m,
                sd,
            };
            by.insert(((a * 1000.0).round() as i64, q.clone()), stat);
        }
    }
    let alphas: Vec<i64> = {
        let mut a: Vec<i64> = by.keys().map(|(a, _)| *a).collect();
        a.dedup();
        a
    };
    let alpha = |k: i64| k as f64 / 1000.0;
    let mut out = String::from(
        "# The paper's numbers next to this sweep's\n\n\
         Mean ± sample standard deviation over seeds (`summary_stats.csv`). \"Whole\" is the \
         whole cell, \"bulk\" the particles centred in the bulk window (`bulk_lo..bulk_hi` in \
         `summary.csv`); \"of c ≥ 4\" divides by the particles with at least four contacts \
         instead of all particles. Written by `host sweep` with its tables.\n\n",
    );
    let _ = write!(out, "| quantity | paper |");
    for &a in &alphas {
        let seeds = by.get(&(a, "phi".to_string())).map_or(0, |s| s.seeds);
        let plural = if seeds == 1 { "" } else { "s" };
        let _ = write!(out, " α = {} ({seeds} seed{plural}) |", alpha(a));
    }
    out.push_str("\n|---|---|");
    out.push_str(&"---|".repeat(alphas.len()));
    out.push('\n');
    for (label, paper, q, style) in ROWS {
        if !alphas.iter().any(|&a| by.contains_key(&(a, q.to_string()))) {
            continue;
        }
        let _ = write!(out, "| {label} | {paper} |");
        for &a in &alphas {
            let text = by
                .get(&(a, q.to_string()))
                .map_or("–".to_string(), |s| cell(*s, *style));
            let _ = write!(out, " {text} |");
        }
        out.push('\n');
    }
    for (name, q) in [("whole cell", "phi"), ("bulk window", "phi_bulk")] {
        let points: Vec<(f64, f64)> = alphas
            .iter()
            .filter_map(|&a| by.get(&(a, q.to_string())).map(|s| (alpha(a), s.mean)))
            .collect();
        if points.len() >= 3 {
            let (slope, intercept, worst) = line_fit(&points);
            let _ = write!(
                out,
                "\nΦ({name}) against α, least-squares line: {intercept:.4} + {slope:.4} α, \
                 largest residual {worst:.4} (the paper: 0.643 at α = 1 to 0.71 at α = 5, \
                 slope ≈ 0.017).\n"
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(a: &str, q: &str, n: &str, m: &str, sd: &str) -> Vec<String> {
        [a, q, n, m, sd, m, m]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    #[test]
    fn a_line_through_exact_points_has_no_residual() {
        let (s, i, w) = line_fit(&[(1.0, 0.6), (2.0, 0.65), (3.0, 0.7)]);
        assert!((s - 0.05).abs() < 1e-12 && (i - 0.55).abs() < 1e-12 && w < 1e-12);
    }

    #[test]
    fn table_rows_show_mean_and_sd_per_alpha_and_the_phi_fit() {
        let stats = vec![
            row("1", "phi", "3", "0.6344", "0.0003"),
            row("2", "phi", "3", "0.6487", "0.0002"),
            row("3", "phi", "3", "0.6702", "0.0003"),
            row("1", "floating_fraction", "3", "0.0087", "0.0012"),
            row("3", "steps", "3", "1036000", "39000"),
        ];
        let md = markdown(&stats);
        assert!(
            md.contains(
                "| quantity | paper | α = 1 (3 seeds) | α = 2 (3 seeds) | α = 3 (3 seeds) |"
            ),
            "{md}"
        );
        assert!(md.contains("| Φ, whole cell | 0.643 (α = 1) … 0.71 (α = 5), near-linear | 0.6344 ± 0.0003 | 0.6487 ± 0.0002 | 0.6702 ± 0.0003 |"), "{md}");
        assert!(
            md.contains(
                "| floating (c = 0), whole | almost none at α = 4, 5 | 0.9 % ± 0.1 % | – | – |"
            ),
            "{md}"
        );
        assert!(
            md.contains("| steps (thousands) | – | – | – | 1036 ± 39 |"),
            "{md}"
        );
        // 0.6344, 0.6487, 0.6702: slope 0.0179, intercept 0.6153.
        assert!(md.contains("0.6153 + 0.0179 α"), "{md}");
        assert!(
            !md.contains("Φ, bulk window"),
            "rows without data are left out"
        );
    }
}
