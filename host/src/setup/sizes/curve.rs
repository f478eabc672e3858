//! A requested size distribution as a cumulative *volume* curve G(d), whatever basis it was
//! given in (number, volume or mass), and its inverse.

use super::lognormal::LogNormal;
use super::sieve::SieveCurve;

/// How a curve's diameters are measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Metres: the curve sets `d_max`.
    Metres,
    /// Relative to any unit (e.g. `d_min`): the curve sets the shape, `--d-max` the scale.
    Relative,
}

/// What a cumulative fraction counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basis {
    /// Fraction of the particles.
    Number,
    /// Fraction of the solid volume.
    Volume,
    /// Fraction of the mass (one density: the same as volume).
    Mass,
}

impl Basis {
    /// The basis of a name (`number`, `volume`, `mass`).
    pub fn from_name(name: &str) -> Option<Basis> {
        match name {
            "number" => Some(Basis::Number),
            "volume" => Some(Basis::Volume),
            "mass" => Some(Basis::Mass),
            _ => None,
        }
    }
}

/// A requested size distribution.
#[derive(Debug, Clone, PartialEq)]
pub enum VolumeCurve {
    /// A measured curve (sieve or laser diffraction), from a CSV file.
    Sieve(SieveCurve),
    /// A log-normal distribution, cut at two quantiles.
    LogNormal(LogNormal),
}

/// Bisection steps of [`VolumeCurve::quantile`]: halving a span of at most 2^7 in `ln d`
/// 64 times reaches the f64 resolution of `ln d`.
const BISECTIONS: usize = 64;

impl VolumeCurve {
    /// The smallest and largest diameter the curve covers.
    pub fn range(&self) -> (f64, f64) {
        match self {
            VolumeCurve::Sieve(s) => s.range(),
            VolumeCurve::LogNormal(l) => l.range(),
        }
    }

    /// The unit of the diameters.
    pub fn scale(&self) -> Scale {
        match self {
            VolumeCurve::Sieve(s) => s.scale,
            VolumeCurve::LogNormal(_) => Scale::Metres,
        }
    }

    /// G(d): the fraction of the solid volume in particles of diameter at most `d`, from 0 at
    /// the smallest diameter to 1 at the largest.
    pub fn cdf(&self, d: f64) -> f64 {
        let (lo, hi) = self.range();
        if d <= lo {
            return 0.0;
        }
        if d >= hi {
            return 1.0;
        }
        match self {
            VolumeCurve::Sieve(s) => s.volume_cdf(d),
            VolumeCurve::LogNormal(l) => l.volume_cdf(d),
        }
        .clamp(0.0, 1.0)
    }

    /// The diameter where G reaches `g` (by bisection in `ln d`, so the same on every
    /// platform: only `libm` and IEEE arithmetic).
    pub fn quantile(&self, g: f64) -> f64 {
        let (lo, hi) = self.range();
        let (mut a, mut b) = (libm::log(lo), libm::log(hi));
        for _ in 0..BISECTIONS {
            let m = 0.5 * (a + b);
            if self.cdf(libm::exp(m)) < g {
                a = m;
            } else {
                b = m;
            }
        }
        libm::exp(0.5 * (a + b))
    }
}
