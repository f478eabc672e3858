//! Physical parameters (SI), the size distribution of the paper, and their reduction to the
//! core's units (length `d_min`, mass `m_min`, time `sqrt(m_min / k_n)`).

use crate::error::{show, InputError};

/// Number of size classes of the paper's discretisation.
pub const CLASSES: usize = 10;
/// Fewest particles the class of the largest particles must hold (paper, Table 1).
pub const MIN_PER_CLASS: usize = 50;

/// The physical parameters of a packing, SI units (paper's Table 2 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physics {
    /// Normal stiffness `k_n`, N/m.
    pub stiffness: f64,
    /// Normal damping `c_n`, kg/s.
    pub damping: f64,
    /// Particle density, kg/m³.
    pub density: f64,
    /// Applied stress on the top wall `σzz`, Pa.
    pub stress: f64,
    /// Largest diameter `d_max`, m.
    pub d_max: f64,
    /// Gravitational acceleration along −z on the particles, m/s² (0 in the paper's
    /// protocol, and then the term is left out of the step).
    pub gravity: f64,
}

/// Allowed largest diameters, m: a nanometre to a kilometre. Beyond, the reduced units
/// (`d_min`, `m_min`, `sqrt(m_min / k_n)`) leave the range of f64 or of the fixed point long
/// before anything physical is modelled.
pub const D_MAX_RANGE: (f64, f64) = (1e-9, 1e3);

/// Target `δ_max / d_max` of the paper ("nearly rigid").
pub const TARGET_OVERLAP_RATIO: f64 = 1e-3;
/// Ratio of the largest to the mean contact force assumed when choosing `d_max`.
pub const FORCE_PEAK_FACTOR: f64 = 4.0;

impl Default for Physics {
    fn default() -> Self {
        let stiffness = 1e6;
        let stress = 2e5;
        Physics {
            stiffness,
            damping: 1500.0,
            density: 2500.0,
            stress,
            d_max: default_d_max(stiffness, stress),
            gravity: 0.0,
        }
    }
}

/// `d_max` for `δ_max/d_max ≈ 1e-3`. A contact of a sphere of diameter `d` under stress `σ`
/// carries a mean force of about `σ d²` (`π σ d² / (Φ Z)` with Φ Z ≈ 3.8), so
/// `δ/d ≈ σ d / k_n`; the largest forces are a few times the mean ([`FORCE_PEAK_FACTOR`]):
/// `d_max = 1e-3 k_n / (4 σ)` = 1.25 mm for Table 2.
pub fn default_d_max(stiffness: f64, stress: f64) -> f64 {
    TARGET_OVERLAP_RATIO * stiffness / (FORCE_PEAK_FACTOR * stress)
}

impl Physics {
    /// Refuses non-finite or non-positive values (damping may be zero).
    pub fn validate(&self) -> Result<(), InputError> {
        let positive = [
            ("--kn", self.stiffness),
            ("--density", self.density),
            ("--sigma", self.stress),
            ("--d-max", self.d_max),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(InputError(format!(
                    "{name} = {} is not allowed: must be a finite number > 0",
                    show(v)
                )));
            }
        }
        if !(D_MAX_RANGE.0..=D_MAX_RANGE.1).contains(&self.d_max) {
            let source = if self.d_max == default_d_max(self.stiffness, self.stress) {
                format!(
                    " (the default 1e-3 k_n / (4 sigma) of --kn = {} and --sigma = {}: give --d-max, or change those)",
                    show(self.stiffness),
                    show(self.stress)
                )
            } else {
                String::new()
            };
            return Err(InputError(format!(
                "--d-max = {} m is not allowed: must be in [{:e}, {:e}] m{source}",
                show(self.d_max),
                D_MAX_RANGE.0,
                D_MAX_RANGE.1
            )));
        }
        for (name, v) in [("--cn", self.damping), ("--gravity", self.gravity)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(InputError(format!(
                    "{name} = {} is not allowed: must be a finite number >= 0",
                    show(v)
                )));
            }
        }
        Ok(())
    }
}

impl Reduced {
    /// Gravity in reduced units, `g T² / d_min`.
    pub fn gravity(&self, physics: &Physics) -> f64 {
        physics.gravity * self.time * self.time / self.d_min
    }
}

/// Reduced diameters of the classes, `d_i = 1 + i (α − 1) / (N_c − 1)`; one class when α = 1.
pub fn class_diameters(alpha: f64) -> Vec<f64> {
    if alpha == 1.0 {
        return vec![1.0];
    }
    (0..CLASSES)
        .map(|i| 1.0 + i as f64 * (alpha - 1.0) / (CLASSES - 1) as f64)
        .collect()
}

/// Checks a size ratio.
pub fn validate_alpha(alpha: f64) -> Result<(), InputError> {
    if !(alpha.is_finite() && (1.0..=64.0).contains(&alpha)) {
        return Err(InputError(format!(
            "alpha = {} is not allowed: must be a number in [1, 64]",
            show(alpha)
        )));
    }
    Ok(())
}

/// Paper's Table 1: per-class counts `floor(50 (α / d_i)^3)` (rounded down in f64) so the
/// largest class holds exactly 50 and every class the same volume; their sum is `N_p^min`.
pub fn min_class_counts(alpha: f64) -> Vec<usize> {
    class_diameters(alpha)
        .iter()
        .map(|d| libm::floor(MIN_PER_CLASS as f64 * libm::pow(alpha / d, 3.0)) as usize)
        .collect()
}

/// `N_p^min` of Table 1 (`None` for the monodisperse α = 1).
pub fn np_min(alpha: f64) -> Option<usize> {
    (alpha > 1.0).then(|| min_class_counts(alpha).iter().sum())
}

/// Splits `n` particles over the paper's classes in proportion to `d_i^-3` (equal volume
/// per class).
pub fn class_counts(alpha: f64, n: usize) -> Vec<usize> {
    let d = class_diameters(alpha);
    split_counts(&d, &vec![1.0; d.len()], n)
}

/// Splits `n` particles over classes of diameters `d` and volume weights `v`, in proportion
/// to `v_i d_i^-3`, by largest remainder so the total is exact; ties go to the smaller class
/// index.
pub fn split_counts(d: &[f64], v: &[f64], n: usize) -> Vec<usize> {
    let w: Vec<f64> = d.iter().zip(v).map(|(d, v)| v / (d * d * d)).collect();
    let total: f64 = w.iter().sum();
    let exact: Vec<f64> = w.iter().map(|w| n as f64 * w / total).collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| libm::floor(*e) as usize).collect();
    let mut left = n - counts.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..d.len()).collect();
    order.sort_by(|&a, &b| {
        let ra = exact[a] - counts[a] as f64;
        let rb = exact[b] - counts[b] as f64;
        rb.total_cmp(&ra).then(a.cmp(&b))
    });
    for &k in &order {
        if left == 0 {
            break;
        }
        counts[k] += 1;
        left -= 1;
    }
    counts
}

/// Reduced quantities of one packing.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduced {
    /// `d_min`, m.
    pub d_min: f64,
    /// `m_min`, kg.
    pub m_min: f64,
    /// Time unit `sqrt(m_min / k_n)`, s.
    pub time: f64,
    /// `c_n / sqrt(k_n m_min)`.
    pub damping: f64,
    /// `σ d_min / k_n`: the load per unit (reduced) area.
    pub stress: f64,
    /// Reduced class diameters.
    pub diameters: Vec<f64>,
}

impl Reduced {
    /// Reduction of `physics` for classes of `diameters` (in `d_min`, the largest `alpha`).
    pub fn new(physics: &Physics, alpha: f64, diameters: Vec<f64>) -> Reduced {
        let d_min = physics.d_max / alpha;
        let m_min = physics.density * std::f64::consts::PI / 6.0 * d_min * d_min * d_min;
        let time = libm::sqrt(m_min / physics.stiffness);
        Reduced {
            d_min,
            m_min,
            time,
            damping: physics.damping / libm::sqrt(physics.stiffness * m_min),
            stress: physics.stress * d_min / physics.stiffness,
            diameters,
        }
    }

    /// Contact duration of two smallest particles, undamped: `π sqrt(m_min / (2 k_n))`.
    pub fn contact_time(&self) -> f64 {
        std::f64::consts::PI / std::f64::consts::SQRT_2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_matches_the_paper_within_rounding() {
        // Paper: 1581, 3467, 6376, 10548. Rounding each class down in f64 gives:
        let ours: Vec<usize> = [2.0, 3.0, 4.0, 5.0]
            .iter()
            .map(|&a| np_min(a).unwrap())
            .collect();
        let paper = [1581usize, 3467, 6376, 10548];
        for (o, p) in ours.iter().zip(paper) {
            assert!(o.abs_diff(p) <= 2, "ours {o} vs paper {p}");
        }
        assert_eq!(np_min(1.0), None);
    }

    #[test]
    fn class_counts_are_exact_and_volume_balanced() {
        for &a in &[1.0, 2.0, 3.5, 5.0] {
            let c = class_counts(a, 25_000);
            assert_eq!(c.iter().sum::<usize>(), 25_000);
            let d = class_diameters(a);
            let vols: Vec<f64> = c
                .iter()
                .zip(&d)
                .map(|(n, d)| *n as f64 * d * d * d)
                .collect();
            let mean = vols.iter().sum::<f64>() / vols.len() as f64;
            for v in vols {
                // largest class (fewest particles) is off by at most one particle's volume
                assert!((v - mean).abs() <= a * a * a + 1e-9, "{v} vs {mean}");
            }
        }
    }

    #[test]
    fn default_d_max_is_1_25_mm() {
        assert!((Physics::default().d_max - 1.25e-3).abs() < 1e-12);
    }
}
