//! Numerical settings of a packing (not physics): each is a flag of `host run`/`host sweep`.

use crate::error::{show, InputError};
use crate::setup::placement;

/// Numerical settings (not physics): each is a flag of `host run` / `host sweep`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Numerics {
    /// Time step as a fraction of the contact time of two smallest particles.
    pub dt_factor: f64,
    /// Verlet skin in units of `d_min`.
    pub skin: f64,
    /// Top-wall mass as a fraction of the total particle mass.
    pub wall_mass_ratio: f64,
    /// Packing fraction of the initial gas.
    pub gas_fraction: f64,
    /// Cap on each contact's damping ratio `ζ = c / (2 sqrt(k m_eff))`; 0 = Table 2 literally.
    pub damping_ratio_cap: f64,
    /// Background drag rate `γ` times the smallest-pair contact time (0 = none): see
    /// [`polypack_core::ModelSpec::drag`].
    pub drag: f64,
    /// Cap on the top wall's speed, m/s (0 = none): see
    /// [`polypack_core::ModelSpec::wall_speed_cap`].
    pub wall_speed_cap: f64,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            dt_factor: 1.0 / 50.0,
            skin: 0.15,
            wall_mass_ratio: 0.1,
            gas_fraction: placement::GAS_FRACTION,
            damping_ratio_cap: 1.0,
            drag: 0.0,
            wall_speed_cap: 3.0,
        }
    }
}

impl Numerics {
    /// Refuses out-of-range settings, naming the flag.
    pub fn validate(&self) -> Result<(), InputError> {
        let checks = [
            ("--dt-factor", self.dt_factor, 0.0, 1.0),
            ("--skin", self.skin, 0.0, 2.0),
            ("--wall-mass-ratio", self.wall_mass_ratio, 0.0, 1e3),
            ("--gas-fraction", self.gas_fraction, 0.0, 0.4),
        ];
        if !(self.damping_ratio_cap.is_finite() && (0.0..=1e6).contains(&self.damping_ratio_cap)) {
            return Err(InputError(format!(
                "--damping-ratio-cap = {} is not allowed: must be in [0, 1e6] (0 = no cap)",
                show(self.damping_ratio_cap)
            )));
        }
        if !(self.wall_speed_cap.is_finite() && (0.0..=1e3).contains(&self.wall_speed_cap)) {
            return Err(InputError(format!(
                "--wall-speed-cap = {} m/s is not allowed: must be in [0, 1000] (0 = no cap)",
                show(self.wall_speed_cap)
            )));
        }
        if !(self.drag.is_finite() && (0.0..=10.0).contains(&self.drag)) {
            return Err(InputError(format!(
                "--drag = {} is not allowed: must be in [0, 10] (0 = no drag)",
                show(self.drag)
            )));
        }
        for (name, v, lo, hi) in checks {
            if !(v.is_finite() && v > lo && v <= hi) {
                return Err(InputError(format!(
                    "{name} = {} is not allowed: must be in ({lo}, {hi}]",
                    show(v)
                )));
            }
        }
        Ok(())
    }
}
