//! The size distribution of a packing: the paper's (uniform in volume between `d_min` and
//! `α d_min`, 10 classes of equal volume; the default) or any requested one (`--psd`: a
//! measured curve from a CSV file, or a cut log-normal), discretised into at most 16
//! classes with the discretisation error reported.

pub mod curve;
pub mod discretise;
pub mod lognormal;
pub mod sieve;

use crate::error::{show, InputError};
use crate::setup::physics::{self, split_counts, MIN_PER_CLASS};
use curve::{Scale, VolumeCurve};
use std::path::Path;

/// A packing's size classes.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Sizes {
    /// The paper's: uniform in volume between `d_min` and `α d_min`.
    #[default]
    Paper,
    /// A requested distribution, discretised.
    Given(GivenSizes),
}

/// A requested distribution's classes (what a packing's record keeps: a rerun needs neither
/// the curve nor its file) and how far they are from the request.
#[derive(Debug, Clone, PartialEq)]
pub struct GivenSizes {
    /// What was asked for: the `--psd` text.
    pub source: String,
    /// Class diameters in units of the smallest, increasing.
    pub diameters: Vec<f64>,
    /// Requested volume fraction of each class (they sum to 1).
    pub volume_fractions: Vec<f64>,
    /// Largest gap between the requested and the packing's cumulative volume curve.
    pub cumulative_error: f64,
    /// Relative error of the packing's Sauter diameter `d32`.
    pub sauter_error: f64,
    /// Fraction of the request outside the curve's points, left out.
    pub left_out: f64,
}

/// A resolved `--psd`: the classes, and the largest diameter in metres when the request set it.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The classes.
    pub sizes: GivenSizes,
    /// `d_max` in metres, for a curve in metres (`None`: `--d-max` sets the scale).
    pub d_max: Option<f64>,
}

/// Classes when `--psd-classes` is not given: the core's limit.
pub const DEFAULT_CLASSES: usize = discretise::MAX_CLASSES;

impl Sizes {
    /// The class diameters in `d_min`.
    pub fn diameters(&self, alpha: f64) -> Vec<f64> {
        match self {
            Sizes::Paper => physics::class_diameters(alpha),
            Sizes::Given(g) => g.diameters.clone(),
        }
    }

    /// Particles per class for `n` in all, by largest remainder.
    pub fn counts(&self, alpha: f64, n: usize) -> Vec<usize> {
        match self {
            Sizes::Paper => physics::class_counts(alpha, n),
            Sizes::Given(g) => split_counts(&g.diameters, &g.volume_fractions, n),
        }
    }

    /// Fewest particles for 50 in the largest class (`None`: one class, no limit).
    pub fn fewest_particles(&self, alpha: f64) -> Option<usize> {
        match self {
            Sizes::Paper => physics::np_min(alpha),
            Sizes::Given(g) if g.diameters.len() > 1 => Some(discretise::fewest_particles(
                &g.diameters,
                &g.volume_fractions,
            )),
            Sizes::Given(_) => None,
        }
    }

    /// The size ratio of these classes, as `alpha` must be.
    pub fn alpha(&self) -> Option<f64> {
        match self {
            Sizes::Paper => None,
            Sizes::Given(g) => g.diameters.last().copied(),
        }
    }

    /// Checks a record's classes: 1 to 16, diameters from 1 increasing, fractions > 0
    /// summing to 1.
    pub fn validate(&self) -> Result<(), InputError> {
        let Sizes::Given(g) = self else {
            return Ok(());
        };
        let bad = |msg: String| Err(InputError(format!("[sizes] of {}: {msg}", g.source)));
        let k = g.diameters.len();
        if k == 0 || k > discretise::MAX_CLASSES || g.volume_fractions.len() != k {
            return bad(format!(
                "{k} diameters and {} volume fractions: there must be as many, 1 to {}",
                g.volume_fractions.len(),
                discretise::MAX_CLASSES
            ));
        }
        if g.diameters[0] != 1.0 || g.diameters.windows(2).any(|w| w[1].is_nan() || w[1] < w[0]) {
            return bad("the diameters must start at 1 (d_min) and not decrease".into());
        }
        let sum: f64 = g.volume_fractions.iter().sum();
        if g.volume_fractions
            .iter()
            .any(|v| !(v.is_finite() && *v > 0.0))
            || (sum - 1.0).abs() > 1e-9
        {
            return bad(format!(
                "the volume fractions must be > 0 and sum to 1 (they sum to {})",
                show(sum)
            ));
        }
        physics::validate_alpha(g.diameters[k - 1])
    }
}

/// Resolves `--psd SPEC` into `classes` classes for `n` particles: `SPEC` is
/// `lognormal:...` or the path of a CSV curve.
pub fn resolve(spec: &str, classes: usize, n: usize) -> Result<Resolved, InputError> {
    if classes == 0 || classes > discretise::MAX_CLASSES {
        return Err(InputError(format!(
            "--psd-classes = {classes} is not allowed: must be 1 to {}",
            discretise::MAX_CLASSES
        )));
    }
    let curve = match spec.strip_prefix("lognormal:") {
        Some(rest) => VolumeCurve::LogNormal(lognormal::LogNormal::parse(rest)?),
        None => VolumeCurve::Sieve(sieve::SieveCurve::read(Path::new(spec))?),
    };
    let left_out = match &curve {
        VolumeCurve::Sieve(s) => s.outside,
        VolumeCurve::LogNormal(l) => l.lo + (1.0 - l.hi),
    };
    let absolute = discretise::class_diameters(&curve, classes);
    let smallest = absolute[0];
    let diameters: Vec<f64> = absolute.iter().map(|d| d / smallest).collect();
    let ratio = diameters[classes - 1];
    if !(1.0..=64.0).contains(&ratio) {
        return Err(InputError(format!(
            "--psd {spec}: its classes span a size ratio of {} (d_max / d_min), above the allowed 64: cut the curve narrower",
            show(ratio)
        )));
    }
    let volume_fractions = vec![1.0 / classes as f64; classes];
    let counts = split_counts(&diameters, &volume_fractions, n);
    let sizes = GivenSizes {
        source: spec.to_string(),
        cumulative_error: discretise::cumulative_error(&curve, &absolute, &counts),
        sauter_error: discretise::sauter_error(&curve, &absolute, &counts),
        diameters,
        volume_fractions,
        left_out,
    };
    let d_max = (curve.scale() == Scale::Metres).then(|| absolute[classes - 1]);
    Ok(Resolved { sizes, d_max })
}

/// The report line of a requested distribution.
pub fn describe(g: &GivenSizes, d_max: f64) -> String {
    let k = g.diameters.len();
    let d_min = d_max / g.diameters[k - 1];
    format!(
        "psd {}: {k} classes of equal volume, d {:.4e} to {:.4e} m (ratio {:.3}); largest cumulative-volume gap {:.4}, Sauter d32 off by {:+.2} %, {:.2} % of the request outside its range left out; at least {} particles for {MIN_PER_CLASS} in the largest class",
        g.source,
        d_min,
        d_max,
        g.diameters[k - 1],
        g.cumulative_error,
        100.0 * g.sauter_error,
        100.0 * g.left_out,
        discretise::fewest_particles(&g.diameters, &g.volume_fractions)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_curve(name: &str, text: &str) -> String {
        let p =
            std::env::temp_dir().join(format!("polypack-psd-{name}-{}.csv", std::process::id()));
        std::fs::write(&p, text).expect("write curve");
        p.to_string_lossy().into_owned()
    }

    /// By volume G(d) = ln d / ln 4 on [1, 4]. Two classes sit at G = 1/4 and 3/4: d = √2 and
    /// 2√2 (ratio 2). 900 particles split 800 : 100 (equal volume, 1 : 8 per particle), so
    /// the realised steps are 1/2 each and the largest gap is 1/4. Sauter diameter:
    /// requested 1 / ∫ dG/d = ln 4 / (3/4), realised 1 / (½/√2 + ½/(2√2)); Table 1's rule
    /// asks 50 + 50·8 particles.
    #[test]
    fn two_classes_of_a_log_uniform_volume_curve_match_the_hand_computation() {
        let path = temp_curve(
            "loguniform",
            "diameter_relative,cumulative_volume\n1,0\n4,1\n",
        );
        let r = resolve(&path, 2, 900).expect("resolve");
        let _ = std::fs::remove_file(&path);
        assert_eq!(
            r.d_max, None,
            "relative diameters leave the scale to --d-max"
        );
        let g = r.sizes;
        assert!((g.diameters[1] - 2.0).abs() < 1e-12, "{:?}", g.diameters);
        let sizes = Sizes::Given(g.clone());
        assert_eq!(sizes.counts(2.0, 900), [800, 100]);
        assert!(
            (g.cumulative_error - 0.25).abs() < 1e-12,
            "{}",
            g.cumulative_error
        );
        let s2 = std::f64::consts::SQRT_2;
        let requested = libm::log(4.0) / 0.75;
        let realised = 1.0 / (0.5 / s2 + 0.5 / (2.0 * s2));
        let want = (realised - requested) / requested;
        assert!(
            (g.sauter_error - want).abs() < 1e-6,
            "{} vs {want}",
            g.sauter_error
        );
        assert_eq!(sizes.fewest_particles(2.0), Some(450));
        assert_eq!(g.left_out, 0.0);
    }

    /// Volume-basis log-normal cut at 10 % and 90 %: the classes sit at the normal quantiles of
    /// 0.2, 0.4, 0.6, 0.8 (tables: ∓0.841621, ∓0.253347), so d_k / d_0 = exp(σ (z_k − z_0)),
    /// and the largest class is at d50 exp(0.841621 σ) m.
    #[test]
    fn log_normal_classes_sit_at_the_tabulated_normal_quantiles() {
        let r = resolve("lognormal:d50=2e-3,sigma=0.5,lo=0.1,hi=0.9", 4, 10_000).expect("resolve");
        let z = [-0.841_621, -0.253_347, 0.253_347, 0.841_621];
        for (k, d) in r.sizes.diameters.iter().enumerate() {
            let want = libm::exp(0.5 * (z[k] - z[0]));
            assert!((d - want).abs() < 1e-5, "class {k}: {d} vs {want}");
        }
        let d_max = r.d_max.expect("metres");
        assert!((d_max / (2e-3 * libm::exp(0.5 * 0.841_621)) - 1.0).abs() < 1e-5);
        assert!((r.sizes.left_out - 0.2).abs() < 1e-15);
        assert!(r.sizes.cumulative_error <= 1.0 / 8.0 + 1e-3);
    }

    /// By number, a log-normal's volume distribution is log-normal with its median moved by
    /// exp(3σ²) (Hatch–Choate): the volume median of a barely cut number distribution.
    #[test]
    fn a_number_log_normal_has_the_hatch_choate_volume_median() {
        let l = lognormal::LogNormal::parse("d50=1e-4,sigma=0.3,basis=number,lo=1e-7,hi=0.9999999")
            .expect("parse");
        let median = VolumeCurve::LogNormal(l).quantile(0.5);
        let want = 1e-4 * libm::exp(3.0 * 0.09);
        assert!((median / want - 1.0).abs() < 1e-4, "{median} vs {want}");
    }

    /// The same curve by number and by mass, written as a CSV: a number curve puts more
    /// volume into its large particles, so its classes sit higher.
    #[test]
    fn the_fraction_column_decides_the_basis() {
        let mass = temp_curve(
            "mass",
            "diameter_um,cumulative_mass_percent\n100,0\n200,50\n400,100\n",
        );
        let number = temp_curve(
            "number",
            "diameter_um,cumulative_number_percent\n100,0\n200,50\n400,100\n",
        );
        let by_mass = resolve(&mass, 4, 10_000).expect("mass");
        let by_number = resolve(&number, 4, 10_000).expect("number");
        let _ = (std::fs::remove_file(&mass), std::fs::remove_file(&number));
        assert!(by_number.d_max.unwrap() > by_mass.d_max.unwrap());
        assert!(by_mass.d_max.unwrap() < 400e-6 && by_mass.d_max.unwrap() > 200e-6);
    }

    #[test]
    fn bad_requests_name_the_value() {
        let e = resolve("lognormal:d50=1e-3,sigma=0.5", 17, 100)
            .unwrap_err()
            .0;
        assert!(
            e.contains("--psd-classes = 17 is not allowed: must be 1 to 16"),
            "{e}"
        );
        let e = resolve("lognormal:d50=1e-3,sigma=2,lo=1e-4,hi=0.9999", 16, 100)
            .unwrap_err()
            .0;
        assert!(e.contains("above the allowed 64"), "{e}");
        let e = resolve("/nonexistent/curve.csv", 4, 100).unwrap_err().0;
        assert!(
            e.contains("--psd /nonexistent/curve.csv: cannot read"),
            "{e}"
        );
    }
}
