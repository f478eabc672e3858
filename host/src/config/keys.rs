//! The one table of a packing's settings. Every key's section, name, meaning, kind and place in
//! [`RunConfig`] is written once, here; the command-line flags, the configuration file (read
//! and written), `host config --default`, the job hash and the list of differences all walk it.

use crate::config::RunConfig;
use crate::protocol::{wall_power_from_name, wall_power_name, Masses, Method, WALL_POWER_NAMES};

/// A key's value: floats stay floats and counts stay integers, exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A real number.
    Real(f64),
    /// A non-negative integer.
    Count(u64),
    /// One of a key's named choices.
    Name(&'static str),
}

impl Value {
    /// The value's bits, as the job hash takes them.
    pub fn bits(self) -> u64 {
        match self {
            Value::Real(v) => v.to_bits(),
            Value::Count(v) => v,
            // FNV-1a 64 of the name: a fixed value per choice, whatever the order of the list.
            Value::Name(n) => n.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
            }),
        }
    }
}

/// Whether a key changes a packing's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Part of the compaction (and so of the job).
    Compaction,
    /// Part of the job, not of the compaction: the settle phase.
    Settle,
    /// Only decides when to give up: not part of the job.
    StopOnly,
    /// Only decides how fast the packing is computed, never its bits: not part of the job
    /// (its hash takes the value its records had while it was one, `config::file::hashed_as`).
    Speed,
    /// The relaxation's: part of the job when it relaxes with FIRE, not part of a damped one
    /// (whose trajectory they do not touch).
    Relax,
}

/// One setting.
#[derive(Debug, Clone, Copy)]
pub struct Key {
    /// Its table in the file (`""` = the top level).
    pub section: &'static str,
    /// Its name in the file; its flag is `--` and the name with `-` for `_`.
    pub name: &'static str,
    /// Its flag without the leading `--`, shared by `run`, `sweep` and `convergence`; empty
    /// for α and the seed (each subcommand's own), `init_fnv` (from `--init`) and
    /// `contact_law` (the build's).
    pub flag: &'static str,
    /// What it means (the flag's help and the comment in `host config --default`).
    pub help: &'static str,
    /// An integer key (else a real number, or a choice).
    pub count: bool,
    /// The names a choice key takes (empty for a number).
    pub choices: &'static [&'static str],
    /// Whether it is part of the job.
    pub role: Role,
    /// Reads it from a configuration.
    pub get: fn(&RunConfig) -> Value,
    /// Writes it into a configuration (a count beyond the field's range saturates, and is
    /// then refused by validation).
    pub set: fn(&mut RunConfig, Value),
}

impl Key {
    /// `--flag`, as messages and comments name the key.
    pub fn flag_name(&self) -> String {
        format!("--{}", self.name.replace('_', "-"))
    }
}

fn real(v: Value) -> f64 {
    match v {
        Value::Real(x) => x,
        Value::Count(n) => n as f64,
        Value::Name(_) => f64::NAN,
    }
}

fn count(v: Value) -> u64 {
    match v {
        Value::Count(n) => n,
        // The file reader never hands a real to a count key.
        Value::Real(x) => x as u64,
        Value::Name(_) => 0,
    }
}

fn name(v: Value) -> &'static str {
    match v {
        Value::Name(n) => n,
        // The readers hand a choice key only one of its names.
        _ => "",
    }
}

macro_rules! key {
    ($section:literal, $name:literal, $flag:literal, real, $role:ident, $help:literal, |$c:ident| $field:expr) => {
        Key {
            section: $section,
            name: $name,
            flag: $flag,
            help: $help,
            count: false,
            choices: &[],
            role: Role::$role,
            get: |$c| Value::Real($field),
            set: |$c, v| $field = real(v),
        }
    };
    ($section:literal, $name:literal, $flag:literal, count $t:ty, $role:ident, $help:literal, |$c:ident| $field:expr) => {
        Key {
            section: $section,
            name: $name,
            flag: $flag,
            help: $help,
            count: true,
            choices: &[],
            role: Role::$role,
            get: |$c| Value::Count($field as u64),
            set: |$c, v| $field = <$t>::try_from(count(v)).unwrap_or(<$t>::MAX),
        }
    };
    ($section:literal, $name:literal, $flag:literal, choice $choices:expr, $role:ident, $help:literal, |$c:ident| $field:expr, $from:path, $to:path) => {
        Key {
            section: $section,
            name: $name,
            flag: $flag,
            help: $help,
            count: false,
            choices: $choices,
            role: Role::$role,
            get: |$c| Value::Name($to($field)),
            set: |$c, v| {
                if let Some(x) = $from(name(v)) {
                    $field = x;
                }
            },
        }
    };
}

/// Every key, in file order. The job hash takes them in this order too, the compaction's
/// keys before the settle phase's, so this order is part of every checkpoint's job hash.
pub const KEYS: &[Key] = &[
    key!("", "alpha", "", real, Compaction, "Size ratio d_max / d_min (>= 1).", |c| c.alpha),
    key!("", "particles", "particles", count usize, Compaction, "Number of particles per packing.", |c| c.particles),
    key!("", "seed", "", count u64, Compaction, "Placement seed.", |c| c.seed),
    key!("", "init_fnv", "", count u64, Compaction, "Hash of the --init file the packing started from (0 = a random gas).", |c| c.init_fnv),
    key!("", "contact_law", "", count u64, Compaction, "Version of the contact law's arithmetic the packing was computed with (this build's only).", |c| c.contact_law),
    key!("physics", "kn", "kn", real, Compaction, "Normal stiffness k_n, N/m.", |c| c.physics.stiffness),
    key!("physics", "cn", "cn", real, Compaction, "Normal damping c_n, kg/s.", |c| c.physics.damping),
    key!("physics", "density", "density", real, Compaction, "Particle density, kg/m^3.", |c| c.physics.density),
    key!("physics", "sigma", "sigma", real, Compaction, "Applied stress sigma_zz on the top wall, Pa.", |c| c.physics.stress),
    key!("physics", "d_max", "d-max", real, Compaction, "Largest diameter d_max, m (default: 1e-3 k_n / (4 sigma), so delta_max/d_max ~ 1e-3).", |c| c.physics.d_max),
    key!("physics", "gravity", "gravity", real, Compaction, "Gravity along -z on the particles, m/s^2 (the paper's protocol has none; the top wall's load stays sigma_zz alone).", |c| c.physics.gravity),
    key!("numerics", "dt_factor", "dt-factor", real, Compaction, "Time step as a fraction of the smallest-pair contact time.", |c| c.numerics.dt_factor),
    key!("numerics", "skin", "skin", real, Speed, "Verlet skin, in d_min: how far the neighbour list looks past contact, so how often it is rebuilt; the same bits for any value.", |c| c.numerics.skin),
    key!("numerics", "wall_mass_ratio", "wall-mass-ratio", real, Compaction, "Top wall mass as a fraction of the total particle mass.", |c| c.numerics.wall_mass_ratio),
    key!("numerics", "gas_fraction", "gas-fraction", real, Compaction, "Packing fraction of the initial random gas.", |c| c.numerics.gas_fraction),
    key!("numerics", "damping_ratio_cap", "damping-ratio-cap", real, Compaction, "Cap on each contact's damping ratio (0 = apply c_n literally).", |c| c.numerics.damping_ratio_cap),
    key!("numerics", "drag", "drag", real, Compaction, "Background viscous drag rate on particles and top wall, times the smallest-pair contact time (0 = none).", |c| c.numerics.drag),
    key!("numerics", "wall_speed_cap", "wall-speed-cap", real, Compaction, "Cap on the top wall's speed, m/s (0 = none): bounds the compaction rate.", |c| c.numerics.wall_speed_cap),
    key!("stop", "check_every", "check-every", count u64, Compaction, "Steps between checks (stop tests, progress, checkpoints; the relaxation's intervals and its restart test).", |c| c.stop.check_every),
    key!("stop", "window", "window", count u32, Compaction, "damped: consecutive checks the stop tests must pass.", |c| c.stop.window),
    key!("stop", "ke_tol", "ke-tol", real, Compaction, "damped: stop when KE < ke_tol * sigma * V ...", |c| c.stop.ke_tol),
    key!("stop", "phi_tol", "phi-tol", real, Compaction, "... and |d phi| between checks < phi_tol ...", |c| c.stop.phi_tol),
    key!("stop", "net_tol", "net-tol", real, Compaction, "... and contact-number changes between checks <= net_tol * N ...", |c| c.stop.net_tol),
    key!("stop", "pc_tol", "pc-tol", real, Compaction, "... or the contact-number distribution P_c moved by <= pc_tol between checks (total-variation distance).", |c| c.stop.pc_tol),
    key!("stop", "max_steps", "max-steps", count u64, StopOnly, "Give up (exit code 1, with a checkpoint) at the last check within this many steps; raising it continues the run.", |c| c.stop.max_steps),
    key!("stop", "settle_drag", "settle-drag", real, Settle, "damped: once those tests pass, settle: set the background drag to this (like --drag; 0 = keep it) ...", |c| c.stop.settle_drag),
    key!("stop", "wall_tol", "wall-tol", real, Settle, "... and stop when, with the tests above, the particles' force on the top wall is within wall_tol of the load (0 = no wall test; with --settle-drag 0 too, no settle phase).", |c| c.stop.wall_tol),
    key!("relax", "relax", "relax", choice Method::NAMES, Relax, "How a packing ends: fire (compact until the wall carries the load, then FIRE relaxation at constant stress) or damped (the dashpot compaction and settle phase, with the stop tests above).", |c| c.relax.method, Method::from_name, Method::name),
    key!("relax", "approach_speed", "approach-speed", real, Relax, "fire: the top wall's speed cap during the approach through the gas, m/s (0 = --wall-speed-cap throughout) ...", |c| c.relax.approach_speed),
    key!("relax", "approach_phi", "approach-phi", real, Relax, "... which lasts while phi < approach_phi (0 = until the wall first carries half the load).", |c| c.relax.approach_phi),
    key!("relax", "trigger_wall", "trigger-wall", real, Relax, "fire: the compaction ends when the particles' force on the top wall is within trigger_wall of the load ...", |c| c.relax.trigger_wall),
    key!("relax", "trigger_phi", "trigger-phi", real, Relax, "... and |d phi| between checks < trigger_phi ...", |c| c.relax.trigger_phi),
    key!("relax", "trigger_ke", "trigger-ke", real, Relax, "... and KE < trigger_ke * sigma * V.", |c| c.relax.trigger_ke),
    key!("relax", "fire_tol", "fire-tol", real, Relax, "fire: relaxed when every particle's net force is at most fire_tol * sigma * d_i^2 and the wall's within fire_tol of the load.", |c| c.relax.tol),
    key!("relax", "fire_dt_max", "fire-dt-max", real, Relax, "fire: the largest time step, in units of the compaction's (capped at the scene's stability bound).", |c| c.relax.dt_max),
    key!("relax", "fire_mass", "fire-mass", choice Masses::NAMES, Relax, "fire: the masses the relaxation moves with: own (each class its own), equal (every class the smallest's) or area (each (d/d_min)^2 times the smallest's, so every class vibrates at about one frequency); rest points do not depend on masses.", |c| c.relax.masses, Masses::from_name, Masses::name),
    key!("relax", "fire_wall", "fire-wall", choice WALL_POWER_NAMES, Relax, "fire: how the top wall takes part in FIRE's power test: own (it stops alone when it moves against its force, so its oscillation on the top layer does not stop the particles) or shared (one more body of the global power and norms, FIRE 2.0 as published); rest points do not depend on it.", |c| c.relax.wall_power, wall_power_from_name, wall_power_name),
];

/// The key `section.name`.
pub fn find(section: &str, name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.section == section && k.name == name)
}
