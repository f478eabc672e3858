//! The log-normal size distribution, `--psd lognormal:d50=D,sigma=S[,basis=B][,lo=Q][,hi=Q]`:
//! `ln d` normal with median `d50` (metres) and standard deviation `sigma`, by `basis`
//! (`volume`, the default as laser diffraction reports it; `number`; `mass`), cut at its
//! quantiles `lo` and `hi` (default 0.01 and 0.99) in that basis.

use super::curve::Basis;
use crate::error::{show, InputError};

/// A cut log-normal distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct LogNormal {
    /// Median diameter in the given basis, m.
    pub d50: f64,
    /// Standard deviation of `ln d`.
    pub sigma: f64,
    /// The basis of `d50` and of the cut.
    pub basis: Basis,
    /// Lower cut quantile.
    pub lo: f64,
    /// Upper cut quantile.
    pub hi: f64,
}

/// Largest `sigma`: beyond it a 1 %–99 % cut spans more than the size ratio allows.
pub const SIGMA_MAX: f64 = 2.0;

/// The standard normal distribution function.
fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// The standard normal quantile, by bisection of [`normal_cdf`] (platform-independent).
fn normal_quantile(q: f64) -> f64 {
    let (mut a, mut b) = (-40.0, 40.0);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if normal_cdf(m) < q {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

impl LogNormal {
    /// Parses the text after `lognormal:`.
    pub fn parse(spec: &str) -> Result<LogNormal, InputError> {
        let bad = |msg: String| InputError(format!("--psd lognormal:{spec}: {msg}"));
        let mut l = LogNormal {
            d50: f64::NAN,
            sigma: f64::NAN,
            basis: Basis::Volume,
            lo: 0.01,
            hi: 0.99,
        };
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((name, value)) = part.split_once('=') else {
                return Err(bad(format!("`{part}` must be name=value")));
            };
            let number = || {
                value
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(format!("{name} = `{value}` is not a finite number")))
            };
            match name.trim() {
                "d50" => l.d50 = number()?,
                "sigma" => l.sigma = number()?,
                "lo" => l.lo = number()?,
                "hi" => l.hi = number()?,
                "basis" => {
                    l.basis = Basis::from_name(value.trim()).ok_or_else(|| {
                        bad(format!(
                            "basis = `{value}` is not allowed (allowed: volume, number, mass)"
                        ))
                    })?
                }
                other => {
                    return Err(bad(format!(
                        "unknown parameter `{other}` (allowed: d50, sigma, basis, lo, hi)"
                    )))
                }
            }
        }
        if l.d50.is_nan() || l.d50 <= 0.0 {
            return Err(bad(format!(
                "d50 = {} is not allowed: give the median diameter in metres, > 0",
                show(l.d50)
            )));
        }
        if !(l.sigma > 0.0 && l.sigma <= SIGMA_MAX) {
            return Err(bad(format!(
                "sigma = {} is not allowed: the standard deviation of ln d must be in (0, {SIGMA_MAX}]",
                show(l.sigma)
            )));
        }
        if !(0.0 < l.lo && l.lo < l.hi && l.hi < 1.0) {
            return Err(bad(format!(
                "lo = {}, hi = {} are not allowed: the cut quantiles must satisfy 0 < lo < hi < 1",
                show(l.lo),
                show(l.hi)
            )));
        }
        Ok(l)
    }

    /// The cut's diameters.
    pub fn range(&self) -> (f64, f64) {
        let mu = libm::log(self.d50);
        (
            libm::exp(mu + self.sigma * normal_quantile(self.lo)),
            libm::exp(mu + self.sigma * normal_quantile(self.hi)),
        )
    }

    /// Median of `ln d` by volume: by number, the volume distribution is log-normal with the
    /// same `sigma` and its median moved by `exp(3 sigma²)` (Hatch–Choate).
    fn volume_mu(&self) -> f64 {
        let mu = libm::log(self.d50);
        match self.basis {
            Basis::Number => mu + 3.0 * self.sigma * self.sigma,
            Basis::Volume | Basis::Mass => mu,
        }
    }

    /// G(d) inside the cut.
    pub fn volume_cdf(&self, d: f64) -> f64 {
        let (lo, hi) = self.range();
        let mu = self.volume_mu();
        let at = |x: f64| normal_cdf((libm::log(x) - mu) / self.sigma);
        (at(d) - at(lo)) / (at(hi) - at(lo))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_quantile_inverts_the_tabulated_values() {
        // Tables: Φ⁻¹(0.975) = 1.959964, Φ⁻¹(0.99) = 2.326348, Φ⁻¹(0.5) = 0.
        assert!((normal_quantile(0.975) - 1.959_964).abs() < 1e-6);
        assert!((normal_quantile(0.99) - 2.326_348).abs() < 1e-6);
        assert!(normal_quantile(0.5).abs() < 1e-12);
    }

    #[test]
    fn bad_specs_name_the_parameter() {
        let cases = [
            ("d50=1e-3", "sigma = NaN is not allowed"),
            ("sigma=0.5", "d50 = NaN is not allowed"),
            ("d50=1e-3,sigma=3", "sigma = 3 is not allowed"),
            ("d50=1e-3,sigma=0.5,lo=0.6,hi=0.5", "lo = 0.6, hi = 0.5"),
            (
                "d50=1e-3,sigma=0.5,basis=area",
                "basis = `area` is not allowed",
            ),
            ("d50=1e-3,sigma=x", "sigma = `x` is not a finite number"),
            ("d50=1e-3,s=1", "unknown parameter `s`"),
            ("d50", "`d50` must be name=value"),
        ];
        for (spec, want) in cases {
            let e = LogNormal::parse(spec).expect_err(spec).0;
            assert!(e.contains(want), "{spec}: {e}");
        }
    }
}
