//! `summary_stats.csv`: per α, the mean, sample standard deviation, minimum and maximum over
//! seeds of every summary quantity, and of the connectivity numbers the paper quotes under
//! the normalisations it may have used (all particles, or only those with at least four
//! contacts), for the whole cell and the bulk window.

use crate::analysis::summary::SummaryRow;
use crate::io::csv_table::{Table, TableError};
use std::collections::BTreeMap;
use std::path::Path;

/// Header of `summary_stats.csv`.
pub const STATS_HEADER: &[&str] = &["alpha", "quantity", "seeds", "mean", "sd", "min", "max"];

/// The `summary.csv` columns summarised, in `summary.csv` order.
fn summary_quantities() -> impl Iterator<Item = &'static str> {
    SummaryRow::quantity_names().iter().copied()
}

/// Contact numbers whose share among the particles with at least four contacts is reported.
const STABLE_SHARES: std::ops::RangeInclusive<usize> = 4..=7;

/// Fewest contacts counted in the "of c ≥ 4" normalisation.
const MIN_STABLE: usize = crate::analysis::structure::STABLE_CONTACTS;

/// A packing: α in thousandths (as the figures key it) and its seed.
type Packing = (i64, u64);

/// Per packing, the values of named quantities.
type Values = BTreeMap<Packing, BTreeMap<String, f64>>;

fn packing_keys(t: &Table) -> Result<Vec<Packing>, TableError> {
    let alphas = t.numbers("alpha")?;
    let seeds = t.numbers("seed")?;
    Ok(alphas
        .iter()
        .zip(seeds)
        .map(|(a, s)| ((a * 1000.0).round() as i64, s as u64))
        .collect())
}

/// Counts per packing and contact number, `[c] = count`, from a connectivity table.
fn histograms(t: &Table) -> Result<BTreeMap<Packing, Vec<f64>>, TableError> {
    let keys = packing_keys(t)?;
    let cs = t.numbers("c")?;
    let counts = t.numbers("count")?;
    let mut out: BTreeMap<Packing, Vec<f64>> = BTreeMap::new();
    for ((k, c), n) in keys.into_iter().zip(cs).zip(counts) {
        let h = out.entry(k).or_default();
        let c = c as usize;
        if h.len() <= c {
            h.resize(c + 1, 0.0);
        }
        h[c] += n;
    }
    Ok(out)
}

/// Adds `p_c{c}_of_c_ge_4{suffix}`: the share of `c` among particles with at least four.
fn add_stable_shares(values: &mut Values, hist: &BTreeMap<Packing, Vec<f64>>, suffix: &str) {
    for (k, h) in hist {
        let stable: f64 = h.iter().skip(MIN_STABLE).sum();
        let v = values.entry(*k).or_default();
        for c in STABLE_SHARES {
            let share = h.get(c).copied().unwrap_or(0.0) / stable.max(1.0);
            v.insert(format!("p_c{c}_of_c_ge_4{suffix}"), share);
        }
    }
}

/// Adds the smallest class's share with four contacts (the paper's P_dc(1, 4)), of all
/// particles and of those with at least four contacts.
fn add_smallest_class(values: &mut Values, by_size: &Table) -> Result<(), TableError> {
    let keys = packing_keys(by_size)?;
    let classes = by_size.numbers("class")?;
    let cs = by_size.numbers("c")?;
    let counts = by_size.numbers("count")?;
    // [all, c >= 4, smallest class with c = 4]
    let mut sums: BTreeMap<Packing, [f64; 3]> = BTreeMap::new();
    for k in 0..keys.len() {
        let s = sums.entry(keys[k]).or_default();
        s[0] += counts[k];
        if cs[k] >= MIN_STABLE as f64 {
            s[1] += counts[k];
        }
        if classes[k] == 0.0 && cs[k] == 4.0 {
            s[2] += counts[k];
        }
    }
    for (k, [all, stable, small4]) in sums {
        let v = values.entry(k).or_default();
        v.insert("p_dc_smallest_c4".into(), small4 / all.max(1.0));
        v.insert(
            "p_dc_smallest_c4_of_c_ge_4".into(),
            small4 / stable.max(1.0),
        );
    }
    Ok(())
}

/// Mean and sample standard deviation (0 for a single value).
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Mean, sample standard deviation, minimum and maximum.
fn describe(v: &[f64]) -> [f64; 4] {
    let (mean, sd) = mean_sd(v);
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [mean, sd, min, max]
}

/// The rows of `summary_stats.csv` for the sweep tables in `dir` (`summary.csv`,
/// `connectivity.csv`, `connectivity_bulk.csv`, `connectivity_by_size.csv`): per α in
/// ascending order, one row per quantity.
pub fn rows(dir: &Path) -> Result<Vec<Vec<String>>, TableError> {
    let mut values: Values = BTreeMap::new();
    for r in SummaryRow::read(&dir.join("summary.csv"))? {
        let v = values
            .entry(((r.alpha * 1000.0).round() as i64, r.seed))
            .or_default();
        for (q, x) in r.quantities() {
            v.insert(q.to_string(), x);
        }
    }
    let whole = histograms(&Table::read(&dir.join("connectivity.csv"))?)?;
    add_stable_shares(&mut values, &whole, "");
    let bulk = histograms(&Table::read(&dir.join("connectivity_bulk.csv"))?)?;
    add_stable_shares(&mut values, &bulk, "_bulk");
    add_smallest_class(
        &mut values,
        &Table::read(&dir.join("connectivity_by_size.csv"))?,
    )?;

    // Quantities in a fixed order: the summary's, then the derived ones by name.
    let mut derived: Vec<&String> = values
        .values()
        .flat_map(|v| v.keys())
        .filter(|q| !summary_quantities().any(|s| s == q.as_str()))
        .collect();
    derived.sort();
    derived.dedup();
    // The map shortens the summary names' `'static` to the derived names' lifetime, which
    // `chain` needs to see as one item type.
    let order: Vec<&str> = summary_quantities()
        .map(|q| -> &str { q })
        .chain(derived.iter().map(|s| s.as_str()))
        .collect();
    let alphas: std::collections::BTreeSet<i64> = values.keys().map(|(a, _)| *a).collect();
    let mut out = Vec::new();
    for a in alphas {
        for q in &order {
            let xs: Vec<f64> = values
                .range((a, 0)..=(a, u64::MAX))
                .filter_map(|(_, v)| v.get(*q).copied())
                .collect();
            if xs.is_empty() {
                continue;
            }
            let [mean, sd, min, max] = describe(&xs);
            out.push(vec![
                format!("{}", a as f64 / 1000.0),
                q.to_string(),
                xs.len().to_string(),
                format!("{mean:.6e}"),
                format!("{sd:.3e}"),
                format!("{min:.6e}"),
                format!("{max:.6e}"),
            ]);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, header: &[&str], rows: &[Vec<String>]) {
        crate::io::atomic::write_csv(&dir.join(name), header, rows).expect("write");
    }

    fn strings(v: &[f64]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    /// Two seeds at α = 2 with hand-made tables: the statistics and the shares of particles
    /// with at least four contacts, against values worked out by hand.
    #[test]
    fn statistics_over_seeds_of_hand_made_tables() {
        let dir = std::env::temp_dir().join(format!("polypack-seed-stats-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let row = |seed: u64, phi: f64| {
            let mut fields = vec!["2".to_string(), "100".to_string(), seed.to_string()];
            fields.extend(
                summary_quantities().map(|q| if q == "phi" { phi } else { 1.0 }.to_string()),
            );
            fields.extend(["1".to_string(), "2".to_string(), format!("{:016x}", seed)]);
            SummaryRow::parse(&fields).expect("a whole row")
        };
        SummaryRow::write(&dir.join("summary.csv"), &[row(1, 0.60), row(2, 0.64)]).expect("write");
        // Seed 1: c = 0, 4, 5 with 2, 3, 1 particles; seed 2: c = 4, 6 with 1, 1.
        let conn = [
            [2.0, 1.0, 0.0, 2.0, 0.0],
            [2.0, 1.0, 4.0, 3.0, 0.0],
            [2.0, 1.0, 5.0, 1.0, 0.0],
            [2.0, 2.0, 4.0, 1.0, 0.0],
            [2.0, 2.0, 6.0, 1.0, 0.0],
        ]
        .map(|r| strings(&r));
        write(
            &dir,
            "connectivity.csv",
            crate::analysis::outputs::CONNECTIVITY_HEADER,
            &conn,
        );
        write(
            &dir,
            "connectivity_bulk.csv",
            crate::analysis::outputs::CONNECTIVITY_HEADER,
            &conn[..3],
        );
        // Seed 1 by size: the smallest class holds the two floaters and two of the c = 4.
        let by = [
            [2.0, 1.0, 0.0, 1.0, 0.0, 2.0, 0.0],
            [2.0, 1.0, 0.0, 1.0, 4.0, 2.0, 0.0],
            [2.0, 1.0, 1.0, 2.0, 4.0, 1.0, 0.0],
            [2.0, 1.0, 1.0, 2.0, 5.0, 1.0, 0.0],
        ]
        .map(|r| strings(&r));
        write(
            &dir,
            "connectivity_by_size.csv",
            crate::analysis::outputs::BY_SIZE_HEADER,
            &by,
        );

        let out = rows(&dir).expect("stats");
        let get = |q: &str| -> Vec<f64> {
            let r = out
                .iter()
                .find(|r| r[1] == q)
                .unwrap_or_else(|| panic!("no {q}"));
            assert_eq!(r[0], "2");
            r[2..].iter().map(|x| x.parse().expect("number")).collect()
        };
        // The file gives means to 7 significant digits, deviations to 4.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * b.abs().max(1e-3);
        let phi = get("phi");
        assert_eq!(phi[0], 2.0);
        // 0.60 and 0.64: mean 0.62, sample sd 0.02·√2.
        assert!(
            close(phi[1], 0.62) && close(phi[2], 0.02 * 2f64.sqrt()),
            "{phi:?}"
        );
        let p4 = get("p_c4_of_c_ge_4");
        // 3/4 and 1/2: mean 0.625, sample sd 0.125·√2.
        assert!(
            close(p4[1], 0.625) && close(p4[2], 0.125 * 2f64.sqrt()),
            "{p4:?}"
        );
        assert!(close(p4[3], 0.5) && close(p4[4], 0.75));
        let p6_bulk = get("p_c6_of_c_ge_4_bulk");
        assert_eq!(p6_bulk[0], 1.0);
        assert!(close(p6_bulk[1], 0.0));
        let small = get("p_dc_smallest_c4");
        assert_eq!(small[0], 1.0);
        assert!(close(small[1], 2.0 / 6.0));
        assert!(close(get("p_dc_smallest_c4_of_c_ge_4")[1], 2.0 / 4.0));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn describe_matches_hand_computed_values() {
        let [m, sd, lo, hi] = describe(&[1.0, 2.0, 4.0]);
        assert!((m - 7.0 / 3.0).abs() < 1e-15);
        // Sample variance: ((4/3)^2 + (1/3)^2 + (5/3)^2) / 2 = 7/3.
        assert!((sd - (7.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!((lo, hi), (1.0, 4.0));
        assert_eq!(describe(&[5.0])[1], 0.0);
    }
}
