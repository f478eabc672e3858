//! A requested curve into at most 16 classes of equal requested volume, and how far the
//! packing's classes (with whole particle counts) are from the request.

use super::curve::VolumeCurve;
use crate::setup::physics::MIN_PER_CLASS;

/// Most classes a packing may have (the core's limit).
pub const MAX_CLASSES: usize = polypack_core::model::MAX_CLASSES;

/// Points of the quadrature of the requested Sauter diameter.
const SAUTER_POINTS: usize = 2048;

/// Splits `curve` into `classes` classes of equal volume: class `k` holds the volume between
/// G = k/K and (k+1)/K and its diameter is that slice's volume median, G⁻¹((k + ½)/K), which
/// puts the largest gap between the requested and the discrete cumulative volume curve at
/// its least, 1/(2K). Diameters in the curve's unit.
pub fn class_diameters(curve: &VolumeCurve, classes: usize) -> Vec<f64> {
    let k = classes as f64;
    (0..classes)
        .map(|i| curve.quantile((i as f64 + 0.5) / k))
        .collect()
}

/// The packing's volume fraction per class for `counts` particles.
fn realised_fractions(diameters: &[f64], counts: &[usize]) -> Vec<f64> {
    let v: Vec<f64> = diameters
        .iter()
        .zip(counts)
        .map(|(d, &n)| n as f64 * d * d * d)
        .collect();
    let total: f64 = v.iter().sum();
    v.iter().map(|x| x / total).collect()
}

/// The largest difference between the requested cumulative volume curve and the packing's
/// (a step at each class diameter): the Kolmogorov–Smirnov distance, taken on both sides
/// of each step, where the largest gaps of a step function against a rising curve lie.
/// `absolute`: the class diameters in the curve's unit.
pub fn cumulative_error(curve: &VolumeCurve, absolute: &[f64], counts: &[usize]) -> f64 {
    let realised = realised_fractions(absolute, counts);
    let mut below = 0.0;
    let mut worst: f64 = 0.0;
    for (&d, r) in absolute.iter().zip(&realised) {
        let g = curve.cdf(d);
        let above = below + r;
        worst = worst.max((g - below).abs()).max((g - above).abs());
        below = above;
    }
    worst
}

/// Relative error of the packing's Sauter diameter `d32` (volume over surface: what sets a
/// bed's specific surface and its Kozeny–Carman permeability) against the request's.
pub fn sauter_error(curve: &VolumeCurve, absolute: &[f64], counts: &[usize]) -> f64 {
    let m = SAUTER_POINTS as f64;
    // d32 = 1 / ∫ (1/d) dG: midpoint rule in G.
    let inverse: f64 = (0..SAUTER_POINTS)
        .map(|j| 1.0 / curve.quantile((j as f64 + 0.5) / m))
        .sum::<f64>()
        / m;
    let requested = 1.0 / inverse;
    let realised_inverse: f64 = realised_fractions(absolute, counts)
        .iter()
        .zip(absolute)
        .map(|(r, d)| r / d)
        .sum();
    (1.0 / realised_inverse - requested) / requested
}

/// Fewest particles for at least [`MIN_PER_CLASS`] in the class of the largest particles
/// (the paper's Table 1 rule for any classes): `Σ_k floor(50 w_k / w_K)` with `w = v / d³`
/// the number weight of a class of volume fraction `v`.
pub fn fewest_particles(diameters: &[f64], volume_fractions: &[f64]) -> usize {
    let w: Vec<f64> = diameters
        .iter()
        .zip(volume_fractions)
        .map(|(d, v)| v / (d * d * d))
        .collect();
    let largest = w[w.len() - 1];
    // A hair of slack, so that a ratio the quantiles give as 7.999999999 counts as 8.
    w.iter()
        .map(|x| libm::floor(MIN_PER_CLASS as f64 * x / largest + 1e-9) as usize)
        .sum()
}
