//! The options `run`, `sweep` and `convergence` share, and the configuration of one packing
//! they resolve to (flags over a `--config` file over the defaults).

use crate::config::RunConfig;
use crate::error::InputError;
use crate::protocol::StopCriterion;
use crate::setup::packing::Numerics;
use crate::setup::physics::{self, Physics};
use clap::Args;
use std::path::PathBuf;

/// Options shared by `run` and `sweep`.
#[derive(Debug, Args)]
pub struct Common {
    /// Number of particles per packing.
    #[arg(long, default_value_t = 25_000)]
    pub particles: usize,
    /// Run even if --particles is below N_p^min of Table 1.
    #[arg(long)]
    pub force: bool,
    /// Discard what a packing directory holds when it is not this job's packing (another
    /// configuration, or a missing or unreadable config.toml), instead of refusing.
    #[arg(long)]
    pub restart: bool,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Threads: packings of a sweep run concurrently, and threads left over step each packing in
    /// parallel; once no packing is left to start, the packings still running take the
    /// threads of finished ones (`run` uses them all for its one packing). Results are
    /// identical for any value.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Configuration file (TOML, as `host config --default` prints or a packing's
    /// config.toml); flags given on the command line override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start from this LAMMPS data file (atom_style sphere, SI units, as `write_data` or
    /// `host export-lammps` writes it) instead of a random gas; --particles follows it.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Normal stiffness k_n, N/m.
    #[arg(long, default_value_t = 1e6)]
    pub kn: f64,
    /// Normal damping c_n, kg/s.
    #[arg(long, default_value_t = 1500.0)]
    pub cn: f64,
    /// Particle density, kg/m^3.
    #[arg(long, default_value_t = 2500.0)]
    pub density: f64,
    /// Applied stress sigma_zz on the top wall, Pa.
    #[arg(long, default_value_t = 2e5)]
    pub sigma: f64,
    /// Largest diameter d_max, m (default: 1e-3 k_n / (4 sigma), so delta_max/d_max ~ 1e-3).
    #[arg(long)]
    pub d_max: Option<f64>,
    /// Gravity along -z on the particles, m/s^2 (the paper's protocol has none; the top
    /// wall's load stays sigma_zz alone).
    #[arg(long, default_value_t = 0.0)]
    pub gravity: f64,
    /// Time step as a fraction of the smallest-pair contact time.
    #[arg(long, default_value_t = Numerics::default().dt_factor)]
    pub dt_factor: f64,
    /// Verlet skin, in d_min.
    #[arg(long, default_value_t = Numerics::default().skin)]
    pub skin: f64,
    /// Top wall mass as a fraction of the total particle mass.
    #[arg(long, default_value_t = Numerics::default().wall_mass_ratio)]
    pub wall_mass_ratio: f64,
    /// Packing fraction of the initial random gas.
    #[arg(long, default_value_t = Numerics::default().gas_fraction)]
    pub gas_fraction: f64,
    /// Cap on each contact's damping ratio (0 = apply c_n literally).
    #[arg(long, default_value_t = Numerics::default().damping_ratio_cap)]
    pub damping_ratio_cap: f64,
    /// Background viscous drag rate on particles and top wall, times the smallest-pair
    /// contact time (0 = none; damps slow collective modes, bounds the wall speed).
    #[arg(long, default_value_t = Numerics::default().drag)]
    pub drag: f64,
    /// Cap on the top wall's speed, m/s (0 = none): bounds the compaction rate, so the wall
    /// does not slam into the forming packing.
    #[arg(long, default_value_t = Numerics::default().wall_speed_cap)]
    pub wall_speed_cap: f64,
    /// Steps between stop-criterion checks.
    #[arg(long, default_value_t = StopCriterion::default().check_every)]
    pub check_every: u64,
    /// Stop when KE < ke_tol * sigma * V ...
    #[arg(long, default_value_t = StopCriterion::default().ke_tol)]
    pub ke_tol: f64,
    /// ... and |d phi| between checks < phi_tol ...
    #[arg(long, default_value_t = StopCriterion::default().phi_tol)]
    pub phi_tol: f64,
    /// ... and contact-number changes between checks <= net_tol * N ...
    #[arg(long, default_value_t = StopCriterion::default().net_tol)]
    pub net_tol: f64,
    /// ... or the contact-number distribution P_c moved by <= pc_tol between checks
    /// (total-variation distance; weak contacts of a large packing flicker long after P_c is
    /// settled) ...
    #[arg(long, default_value_t = StopCriterion::default().pc_tol)]
    pub pc_tol: f64,
    /// ... for this many consecutive checks.
    #[arg(long, default_value_t = StopCriterion::default().window)]
    pub window: u32,
    /// Give up (exit code 1) after this many steps.
    #[arg(long, default_value_t = StopCriterion::default().max_steps)]
    pub max_steps: u64,
    /// Once those tests pass, settle: set the background drag to this (gamma times the
    /// smallest-pair contact time, like --drag; 0 = keep it) ...
    #[arg(long, default_value_t = StopCriterion::default().settle_drag)]
    pub settle_drag: f64,
    /// ... and stop when, with the tests above, the particles' force on the top wall is
    /// within wall_tol of the load for --window checks (0 = no wall test; with
    /// --settle-drag 0 too, no settle phase).
    #[arg(long, default_value_t = StopCriterion::default().wall_tol)]
    pub wall_tol: f64,
}

impl Common {
    /// The configuration of one packing: the flags, then the `--config` file's values for
    /// every key whose flag was not given (`explicit`: ids of flags on the command line).
    pub fn config(
        &self,
        alpha: f64,
        seed: u64,
        explicit: &[String],
    ) -> Result<RunConfig, InputError> {
        check_seed(seed)?;
        let mut c = self.flag_config(alpha, seed);
        let mut particles_from_file = false;
        if let Some(path) = &self.config {
            let file = crate::config::file::read(path)?;
            file.apply_unless(&mut c, |key| explicit.iter().any(|e| e == key));
            if !explicit.iter().any(|e| e == "d_max") && !file.has("physics", "d_max") {
                c.physics.d_max = physics::default_d_max(c.physics.stiffness, c.physics.stress);
            }
            particles_from_file = file.has("", "particles");
        }
        match &self.init {
            Some(path) => {
                let bytes = std::fs::read(path).map_err(|e| {
                    InputError(format!("--init {}: cannot read: {e}", path.display()))
                })?;
                let fnv = crate::config::init_fnv(&bytes);
                if c.init_fnv != 0 && c.init_fnv != fnv {
                    return Err(InputError(format!(
                        "--init {}: not the state this configuration started from (init_fnv {} in the file, {fnv} here)",
                        path.display(),
                        c.init_fnv
                    )));
                }
                let text = String::from_utf8_lossy(&bytes);
                let data = crate::io::lammps::parse_data(&text, path)?;
                if !explicit.iter().any(|e| e == "particles") && !particles_from_file {
                    c.particles = data.atoms.len();
                }
                if c.particles != data.atoms.len() {
                    return Err(InputError(format!(
                        "--init {} holds {} atoms, --particles is {}",
                        path.display(),
                        data.atoms.len(),
                        c.particles
                    )));
                }
                c.init = Some(path.clone());
                c.init_fnv = fnv;
            }
            None if c.init_fnv != 0 => {
                return Err(InputError(
                    "this configuration starts from an imported state (init_fnv): pass the same file with --init".into(),
                ))
            }
            None => {}
        }
        Ok(c)
    }

    /// The configuration from the flags alone.
    fn flag_config(&self, alpha: f64, seed: u64) -> RunConfig {
        RunConfig {
            alpha,
            particles: self.particles,
            seed,
            physics: Physics {
                stiffness: self.kn,
                damping: self.cn,
                density: self.density,
                stress: self.sigma,
                d_max: self
                    .d_max
                    .unwrap_or_else(|| physics::default_d_max(self.kn, self.sigma)),
                gravity: self.gravity,
            },
            numerics: Numerics {
                dt_factor: self.dt_factor,
                skin: self.skin,
                wall_mass_ratio: self.wall_mass_ratio,
                gas_fraction: self.gas_fraction,
                damping_ratio_cap: self.damping_ratio_cap,
                drag: self.drag,
                wall_speed_cap: self.wall_speed_cap,
            },
            stop: StopCriterion {
                check_every: self.check_every,
                ke_tol: self.ke_tol,
                phi_tol: self.phi_tol,
                net_tol: self.net_tol,
                pc_tol: self.pc_tol,
                window: self.window,
                max_steps: self.max_steps,
                settle_drag: self.settle_drag,
                wall_tol: self.wall_tol,
            },
            init: None,
            init_fnv: 0,
        }
    }
}

/// Seeds are TOML integers in a packing's record: at most `i64::MAX`.
fn check_seed(seed: u64) -> Result<(), InputError> {
    if seed > i64::MAX as u64 {
        return Err(InputError(format!(
            "--seed = {seed} is not allowed: must be in 0..={}",
            i64::MAX
        )));
    }
    Ok(())
}
