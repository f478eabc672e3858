//! Parsing of list arguments: `--alpha 1..5`, `1..5:0.5`, `1,2,3.5`; `--seeds 1..3`, `1,4,9`.

use crate::error::InputError;
use crate::setup::physics::validate_alpha;

/// Most values one list argument may give (a sweep of more packings is surely a typo).
pub const MAX_VALUES: usize = 10_000;

fn number(s: &str, what: &str) -> Result<f64, InputError> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| InputError(format!("{what} = {s:?} is not a number")))
}

/// Size ratios of an `--alpha` argument, each in [1, 64].
pub fn alphas(spec: &str) -> Result<Vec<f64>, InputError> {
    let bad = || {
        InputError(format!(
            "--alpha = {spec:?} is malformed: expected A, A..B, A..B:STEP or a,b,c"
        ))
    };
    let out = if let Some((range, step)) = spec
        .split_once(':')
        .map(|(r, s)| (r, Some(s)))
        .or(Some((spec, None)))
    {
        if let Some((lo, hi)) = range.split_once("..") {
            let lo = number(lo, "--alpha start")?;
            let hi = number(hi, "--alpha end")?;
            let step = match step {
                Some(s) => number(s, "--alpha step")?,
                None => 1.0,
            };
            if !(step.is_finite() && step > 0.0 && hi >= lo) {
                return Err(bad());
            }
            let k = ((hi - lo) / step + 1e-9).floor();
            if k >= MAX_VALUES as f64 {
                return Err(InputError(format!(
                    "--alpha = {spec:?} gives {} values: at most {MAX_VALUES} per sweep",
                    crate::error::show(k + 1.0)
                )));
            }
            let k = k as usize;
            (0..=k).map(|i| lo + i as f64 * step).collect::<Vec<f64>>()
        } else if step.is_some() {
            return Err(bad());
        } else {
            spec.split(',')
                .map(|s| number(s, "--alpha"))
                .collect::<Result<Vec<f64>, _>>()?
        }
    } else {
        return Err(bad());
    };
    for &a in &out {
        validate_alpha(a)?;
    }
    if out.is_empty() {
        return Err(bad());
    }
    Ok(out)
}

/// Seeds of a `--seeds` argument.
pub fn seeds(spec: &str) -> Result<Vec<u64>, InputError> {
    let bad = || {
        InputError(format!(
            "--seeds = {spec:?} is malformed: expected S, A..B or a,b,c (non-negative integers)"
        ))
    };
    let int = |s: &str| s.trim().parse::<u64>().map_err(|_| bad());
    if let Some((lo, hi)) = spec.split_once("..") {
        let (lo, hi) = (int(lo)?, int(hi)?);
        if hi < lo {
            return Err(bad());
        }
        if hi - lo >= MAX_VALUES as u64 {
            return Err(InputError(format!(
                "--seeds = {spec:?} gives {} seeds: at most {MAX_VALUES} per sweep",
                (hi - lo).saturating_add(1)
            )));
        }
        Ok((lo..=hi).collect())
    } else {
        spec.split(',').map(int).collect()
    }
}

/// Parses `--shard I/N` (1 <= I <= N).
pub fn shard(spec: &str) -> Result<(usize, usize), InputError> {
    let bad = || {
        InputError(format!(
            "--shard = {spec:?} is malformed: expected I/N with 1 <= I <= N (e.g. 2/4)"
        ))
    };
    let (i, n) = spec.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_forms() {
        assert_eq!(shard("2/4").unwrap(), (2, 4));
        assert_eq!(shard("1/1").unwrap(), (1, 1));
        for bad in ["0/3", "4/3", "2", "a/b", "1/0"] {
            assert!(shard(bad).unwrap_err().0.contains("--shard"), "{bad}");
        }
    }

    #[test]
    fn alpha_forms() {
        assert_eq!(alphas("1..5").unwrap(), vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(alphas("1..3:0.5").unwrap(), vec![1.0, 1.5, 2.0, 2.5, 3.0]);
        assert_eq!(alphas("1,2,3.5").unwrap(), vec![1.0, 2.0, 3.5]);
        assert_eq!(alphas("2").unwrap(), vec![2.0]);
        assert!(alphas("0.5").unwrap_err().0.contains("alpha = 0.5"));
        assert!(alphas("x").unwrap_err().0.contains("not a number"));
        assert!(alphas("5..1").is_err());
        assert!(alphas("1..5:0").is_err());
        assert!(alphas("1,2:0.5").is_err());
    }

    #[test]
    fn seed_forms() {
        assert_eq!(seeds("1..3").unwrap(), vec![1, 2, 3]);
        assert_eq!(seeds("4,9").unwrap(), vec![4, 9]);
        assert!(seeds("-1").is_err());
    }
}
