//! How a packing ends: the settings of the FIRE relaxation at constant stress, or the damped
//! protocol's settle phase instead.

use crate::error::{show, InputError};
use polypack_core::WallPower;

/// How a packing ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Compaction until the wall carries about the load and Φ has plateaued, then FIRE
    /// relaxation at constant stress to a force-balanced packing.
    #[default]
    Fire,
    /// Compaction with the dashpot until the stop tests pass, then the settle phase.
    Damped,
}

/// The largest particle number at which the FIRE end is measured to take fewer steps than the
/// damped end (the main job's 3000 spheres); at 25,000, the paper's study, it takes two to
/// three and a half times as many, to packings balanced about a hundred times better
/// (REPRODUCTION.md).
pub const FIRE_MEASURED_PARTICLES: usize = 3000;

/// The note for FIRE-ended jobs of up to `particles` particles, when that is beyond
/// [`FIRE_MEASURED_PARTICLES`].
pub fn fire_size_note(particles: usize) -> Option<String> {
    (particles > FIRE_MEASURED_PARTICLES).then(|| {
        format!(
            "note: above {FIRE_MEASURED_PARTICLES} particles the FIRE end can take more steps than --relax damped: at 25000 (the paper's study) it took two to three and a half times as many, for packings balanced about a hundred times better whose statistics differ from the damped end's (REPRODUCTION.md); --particles is {particles}"
        )
    })
}

impl Method {
    /// The names the `relax` key takes.
    pub const NAMES: &'static [&'static str] = &["fire", "damped"];

    /// The key's name of this method.
    pub fn name(self) -> &'static str {
        match self {
            Method::Fire => "fire",
            Method::Damped => "damped",
        }
    }

    /// The method of a name of [`Method::NAMES`].
    pub fn from_name(name: &str) -> Option<Method> {
        match name {
            "fire" => Some(Method::Fire),
            "damped" => Some(Method::Damped),
            _ => None,
        }
    }
}

/// The masses a FIRE relaxation moves with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Masses {
    /// Each class its own mass.
    #[default]
    Own,
    /// Every class the smallest particles' mass: large particles move as fast as small ones.
    Equal,
    /// Each class `(d / d_min)²` times the smallest mass: a sphere's contacts, and so its
    /// stiffness, grow like its surface, so every class then vibrates at about one frequency.
    Area,
}

impl Masses {
    /// The names the `fire_mass` key takes.
    pub const NAMES: &'static [&'static str] = &["own", "equal", "area"];

    /// The key's name of this choice.
    pub fn name(self) -> &'static str {
        match self {
            Masses::Own => "own",
            Masses::Equal => "equal",
            Masses::Area => "area",
        }
    }

    /// The choice of a name of [`Masses::NAMES`].
    pub fn from_name(name: &str) -> Option<Masses> {
        match name {
            "own" => Some(Masses::Own),
            "equal" => Some(Masses::Equal),
            "area" => Some(Masses::Area),
            _ => None,
        }
    }
}

impl Masses {
    /// The mass of each class (in `m_min`) of classes of `diameters` (in `d_min`), or none
    /// for each class's own.
    pub fn of(self, diameters: &[f64]) -> Vec<f64> {
        match self {
            Masses::Own => Vec::new(),
            Masses::Equal => vec![1.0; diameters.len()],
            Masses::Area => diameters.iter().map(|d| d * d).collect(),
        }
    }
}

/// The names the `fire_wall` key takes, in [`WallPower`]'s order.
pub const WALL_POWER_NAMES: &[&str] = &["own", "shared"];

/// The `fire_wall` key's name of `w`.
pub fn wall_power_name(w: WallPower) -> &'static str {
    match w {
        WallPower::Own => "own",
        WallPower::Shared => "shared",
    }
}

/// The choice of a name of [`WALL_POWER_NAMES`].
pub fn wall_power_from_name(name: &str) -> Option<WallPower> {
    match name {
        "own" => Some(WallPower::Own),
        "shared" => Some(WallPower::Shared),
        _ => None,
    }
}

/// The end of a packing. Every field is a key of the `[relax]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelaxSettings {
    /// How the packing ends.
    pub method: Method,
    /// FIRE: the top wall's speed cap (m/s) during the approach through the gas (0 = the
    /// wall speed cap throughout) ...
    pub approach_speed: f64,
    /// ... which lasts while Φ is below this (0: until the wall first carries half the load).
    pub approach_phi: f64,
    /// FIRE: the compaction ends when the particles' force on the top wall is within this
    /// fraction of the load ...
    pub trigger_wall: f64,
    /// ... and Φ changed by less than this since the previous check ...
    pub trigger_phi: f64,
    /// ... and the kinetic energy is below this times `σzz V`.
    pub trigger_ke: f64,
    /// FIRE: relaxed when every particle's net force is at most `tol · σzz · d_i²` and the
    /// top wall's at most `tol` times the load.
    pub tol: f64,
    /// FIRE: the largest time step, in units of the compaction's.
    pub dt_max: f64,
    /// FIRE: the masses it moves with.
    pub masses: Masses,
    /// FIRE: how the top wall takes part in the power test.
    pub wall_power: WallPower,
}

impl Default for RelaxSettings {
    fn default() -> Self {
        RelaxSettings {
            method: Method::Fire,
            approach_speed: 0.0,
            approach_phi: 0.0,
            trigger_wall: 0.1,
            trigger_phi: 1e-4,
            trigger_ke: 1e-4,
            tol: 1e-4,
            dt_max: 10.0,
            masses: Masses::Own,
            wall_power: WallPower::Own,
        }
    }
}

impl RelaxSettings {
    /// Refuses settings that could never end or make no sense, naming the flag.
    pub fn validate(&self) -> Result<(), InputError> {
        let bad = |name: &str, v: f64, allowed: &str| {
            Err(InputError(format!(
                "{name} = {} is not allowed: must be {allowed}",
                show(v)
            )))
        };
        if !(self.approach_speed.is_finite() && (0.0..=100.0).contains(&self.approach_speed)) {
            return bad(
                "--approach-speed",
                self.approach_speed,
                "in [0, 100] m/s (0 = the wall speed cap)",
            );
        }
        if !(self.approach_phi.is_finite() && (0.0..0.74).contains(&self.approach_phi)) {
            return bad(
                "--approach-phi",
                self.approach_phi,
                "in [0, 0.74) (0 = until the wall first carries half the load)",
            );
        }
        if !(self.trigger_wall.is_finite() && self.trigger_wall > 0.0 && self.trigger_wall < 1.0) {
            return bad("--trigger-wall", self.trigger_wall, "in (0, 1)");
        }
        if !(self.trigger_phi.is_finite() && self.trigger_phi > 0.0 && self.trigger_phi < 1.0) {
            return bad("--trigger-phi", self.trigger_phi, "in (0, 1)");
        }
        if !(self.trigger_ke.is_finite() && self.trigger_ke > 0.0) {
            return bad("--trigger-ke", self.trigger_ke, "a finite number > 0");
        }
        if !(self.tol.is_finite() && self.tol >= 1e-9 && self.tol < 1.0) {
            return bad("--fire-tol", self.tol, "in [1e-9, 1)");
        }
        if !(self.dt_max.is_finite() && (1.0..=1000.0).contains(&self.dt_max)) {
            return bad("--fire-dt-max", self.dt_max, "in [1, 1000]");
        }
        Ok(())
    }
}
