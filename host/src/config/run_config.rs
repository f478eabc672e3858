//! The resolved configuration of one packing: every input that determines its bits, written
//! as TOML next to the results so the packing can be rerun exactly and a resume can check it
//! is continuing the same job.

use crate::config::file::{hashed_as, keeps_the_old_hash};
use crate::config::keys::{Role, KEYS};
use crate::io::checkpoint::JobId;
use crate::protocol::{Method, RelaxSettings, StopCriterion};
use crate::setup::packing::Numerics;
use crate::setup::physics::Physics;
use crate::setup::sizes::Sizes;

/// Inputs of one packing.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Size ratio.
    pub alpha: f64,
    /// Particles.
    pub particles: usize,
    /// Placement seed.
    pub seed: u64,
    /// Physical parameters.
    pub physics: Physics,
    /// Numerical settings.
    pub numerics: Numerics,
    /// Stop criterion.
    pub stop: StopCriterion,
    /// How the packing ends.
    pub relax: RelaxSettings,
    /// LAMMPS data file of the initial state (`--init`), instead of the random gas.
    pub init: Option<std::path::PathBuf>,
    /// FNV-1a of that file's bytes, 52 bits (0 = no file): the configuration records which
    /// state it started from, so a rerun can check it is given the same one.
    pub init_fnv: u64,
    /// The contact law's version ([`polypack_core::contact_law::VERSION`] for a job this
    /// build can compute; an older record's differs).
    pub contact_law: u64,
    /// The size classes: the paper's for `alpha`, or a requested distribution's (`--psd`,
    /// whose size ratio is then `alpha`).
    pub sizes: Sizes,
}

impl Default for RunConfig {
    /// The defaults of `host run`: α = 1, 25,000 particles, seed 1, Table 2, default numerics.
    fn default() -> Self {
        RunConfig {
            alpha: 1.0,
            particles: 25_000,
            seed: 1,
            physics: Physics::default(),
            numerics: Numerics::default(),
            stop: StopCriterion::default(),
            relax: RelaxSettings::default(),
            init: None,
            init_fnv: 0,
            sizes: Sizes::Paper,
            contact_law: polypack_core::contact_law::VERSION,
        }
    }
}

impl RunConfig {
    /// Whether `other` compacts exactly as this configuration does: the same but for the
    /// settle phase. A checkpoint taken during the compaction of one is one of the other.
    pub fn same_compaction(&self, other: &RunConfig) -> bool {
        self.identity().compaction == other.identity().compaction
    }

    /// The packing this configuration starts from: placed, not yet stepped (an `--init`
    /// file's state is loaded by the caller, which holds the file).
    pub fn setup(&self) -> Result<crate::setup::packing::Packing, crate::error::InputError> {
        crate::setup::packing::setup(
            &self.physics,
            &self.sizes,
            self.alpha,
            self.particles,
            self.seed,
            &self.numerics,
        )
    }

    /// The packing this configuration starts from, with an `--init` file's state loaded
    /// (the file must still be the one the configuration records).
    pub fn prepare(&self) -> Result<crate::setup::packing::Packing, crate::error::InputError> {
        let mut p = self.setup()?;
        if let Some(path) = &self.init {
            let bad =
                |e: String| crate::error::InputError(format!("--init {}: {e}", path.display()));
            let bytes = std::fs::read(path).map_err(|e| bad(format!("cannot read: {e}")))?;
            let fnv = init_fnv(&bytes);
            if self.init_fnv != 0 && fnv != self.init_fnv {
                return Err(bad(format!(
                    "not the state this configuration started from (init_fnv {} recorded, {fnv} now)",
                    self.init_fnv
                )));
            }
            let data = crate::io::lammps::parse_data(&String::from_utf8_lossy(&bytes), path)?;
            crate::io::lammps::load_state(&mut p, &data, path)?;
        }
        Ok(p)
    }

    /// TOML text (the `toml` crate's; floats read back to the same bits).
    pub fn to_toml(&self) -> String {
        format!(
            "# polypack resolved configuration: every input that determines this packing, bit for bit\n{}",
            crate::config::file::write(self)
        )
    }

    /// The job this configuration describes: hashes of every input that can change its
    /// trajectory. `--max-steps` only decides when to give up, so it is left out: raising it
    /// continues the same job; nor does the Verlet skin count, which changes only how often
    /// the neighbour list is rebuilt. The `[relax]` keys are part of a FIRE job only (a damped job's
    /// hash is the one it had before they existed), and a FIRE job shares its compaction with
    /// no other job: its compaction ends at its own trigger. A key added after records existed
    /// is left out at the value those records mean (law 1's `contact_law`, FIRE's shared
    /// `fire_wall`), so they keep their hash.
    pub fn identity(&self) -> JobId {
        let fire = self.relax.method == Method::Fire;
        let mut h = Fields::default();
        let mut compaction = None;
        for key in KEYS {
            // Law 1's records and FIRE records from before the wall's own power test predate
            // their keys: their hash is the one they were written with.
            if keeps_the_old_hash(key, (key.get)(self)) {
                continue;
            }
            match key.role {
                Role::StopOnly => continue,
                Role::Speed => {
                    if let Some(v) = hashed_as(key) {
                        h.add(key.name, v.bits());
                    }
                    continue;
                }
                Role::Relax if !fire => continue,
                Role::Settle if compaction.is_none() => compaction = Some(h.finish()),
                _ => {}
            }
            h.add(key.name, (key.get)(self).bits());
        }
        // The paper's classes follow from alpha (a job's hash is the one it had before
        // requested distributions existed); a requested one adds its classes.
        if let Sizes::Given(g) = &self.sizes {
            for (d, v) in g.diameters.iter().zip(&g.volume_fractions) {
                h.add("psd_diameter", d.to_bits());
                h.add("psd_volume_fraction", v.to_bits());
            }
        }
        let job = h.finish();
        JobId {
            job,
            compaction: if fire { job } else { compaction.unwrap_or(job) },
        }
    }

    /// Whether `other` is the same job (equal but for settings that only decide when to stop).
    pub fn same_job(&self, other: &RunConfig) -> bool {
        self.identity().job == other.identity().job
    }
}

/// FNV-1a 64 over named 64-bit fields, in a fixed order (independent of how a file formats
/// the values).
#[derive(Debug, Clone)]
struct Fields(u64);

impl Default for Fields {
    fn default() -> Self {
        Fields(0xcbf2_9ce4_8422_2325)
    }
}

impl Fields {
    fn add(&mut self, name: &str, value: u64) {
        for &b in name
            .as_bytes()
            .iter()
            .chain(&[0])
            .chain(&value.to_le_bytes())
        {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// FNV-1a 64 of `bytes`, kept to 52 bits so a configuration file's number holds it exactly.
pub fn init_fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    (h & ((1 << 52) - 1)).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Raising `max_steps` or changing the skin keeps the job; every input that changes the
    /// trajectory changes it. Under the damped method the settle settings change the job but not the compaction,
    /// and the `[relax]` keys change nothing (its hash is the one it had before they existed);
    /// under FIRE they change the job, and the compaction is the job's own.
    #[test]
    fn the_job_hash_leaves_out_the_step_limit_and_the_skin() {
        type Change = (&'static str, fn(&mut RunConfig));
        let changes: Vec<Change> = vec![
            ("alpha", |c| c.alpha = 2.0),
            ("particles", |c| c.particles += 1),
            ("seed", |c| c.seed += 1),
            ("init_fnv", |c| c.init_fnv = 5),
            ("contact_law", |c| c.contact_law = 1),
            ("kn", |c| c.physics.stiffness *= 2.0),
            ("cn", |c| c.physics.damping *= 2.0),
            ("density", |c| c.physics.density *= 2.0),
            ("sigma", |c| c.physics.stress *= 2.0),
            ("d_max", |c| c.physics.d_max *= 2.0),
            ("gravity", |c| c.physics.gravity = 9.81),
            ("dt_factor", |c| c.numerics.dt_factor /= 2.0),
            ("wall_mass_ratio", |c| c.numerics.wall_mass_ratio /= 2.0),
            ("gas_fraction", |c| c.numerics.gas_fraction /= 2.0),
            ("damping_ratio_cap", |c| c.numerics.damping_ratio_cap /= 2.0),
            ("drag", |c| c.numerics.drag = 0.1),
            ("wall_speed_cap", |c| c.numerics.wall_speed_cap /= 2.0),
            ("check_every", |c| c.stop.check_every += 1),
            ("ke_tol", |c| c.stop.ke_tol /= 2.0),
            ("phi_tol", |c| c.stop.phi_tol /= 2.0),
            ("net_tol", |c| c.stop.net_tol /= 2.0),
            ("pc_tol", |c| c.stop.pc_tol /= 2.0),
            ("window", |c| c.stop.window += 1),
        ];
        let relax: Vec<Change> = vec![
            ("approach_speed", |c| c.relax.approach_speed = 10.0),
            ("approach_phi", |c| c.relax.approach_phi = 0.5),
            ("trigger_wall", |c| c.relax.trigger_wall /= 2.0),
            ("trigger_phi", |c| c.relax.trigger_phi /= 2.0),
            ("trigger_ke", |c| c.relax.trigger_ke /= 2.0),
            ("fire_tol", |c| c.relax.tol /= 2.0),
            ("fire_dt_max", |c| c.relax.dt_max /= 2.0),
            ("fire_mass", |c| {
                c.relax.masses = crate::protocol::Masses::Equal
            }),
            ("fire_wall", |c| {
                c.relax.wall_power = polypack_core::WallPower::Shared
            }),
        ];
        let settle: Vec<Change> = vec![
            ("settle_drag", |c| c.stop.settle_drag = 0.0),
            ("wall_tol", |c| c.stop.wall_tol = 0.0),
        ];
        // The default job (FIRE, α = 1, 25,000 spheres, seed 1) keeps the hash its records
        // were written with, `results/paper/sweep.toml`'s first, from before the skin
        // left the job.
        assert_eq!(RunConfig::default().identity().job, 0x9614_c4b3_e8a5_f11d);
        for method in [Method::Damped, Method::Fire] {
            let mut base = RunConfig::default();
            base.relax.method = method;
            let id = base.identity();
            let mut c = base.clone();
            c.stop.max_steps += 1;
            c.numerics.skin /= 2.0;
            assert_eq!(c.identity(), id);
            let changed = |change: &fn(&mut RunConfig)| {
                let mut c = base.clone();
                change(&mut c);
                c.identity()
            };
            for (name, change) in &changes {
                let other = changed(change);
                assert_ne!(other.job, id.job, "{name}");
                assert_ne!(other.compaction, id.compaction, "{name}");
            }
            for (name, change) in &settle {
                let other = changed(change);
                assert_ne!(other.job, id.job, "{name}");
                assert_eq!(
                    other.compaction == id.compaction,
                    method == Method::Damped,
                    "{name}"
                );
            }
            for (name, change) in &relax {
                let other = changed(change);
                assert_eq!(other == id, method == Method::Damped, "{name}");
            }
        }
        let mut given = RunConfig::default();
        let sizes = |d: f64| {
            Sizes::Given(crate::setup::sizes::GivenSizes {
                source: "test".into(),
                diameters: vec![1.0, d],
                volume_fractions: vec![0.5, 0.5],
                cumulative_error: 0.0,
                sauter_error: 0.0,
                left_out: 0.0,
            })
        };
        given.sizes = sizes(2.0);
        let id = given.identity();
        assert_ne!(id, RunConfig::default().identity());
        given.sizes = sizes(2.5);
        assert_ne!(
            given.identity(),
            id,
            "a requested distribution's classes are in the job"
        );
        let (mut damped, fire) = (RunConfig::default(), RunConfig::default());
        damped.relax.method = Method::Damped;
        assert_ne!(damped.identity().job, fire.identity().job);
    }
}
