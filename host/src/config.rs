//! The resolved configuration of one packing: every input that determines its bits, written
//! as TOML next to the results so the packing can be rerun exactly and a resume can check it
//! is continuing the same job.

use crate::packing::Numerics;
use crate::protocol::StopCriterion;
use crate::scene::Physics;
use std::fmt::Write;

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
    /// LAMMPS data file of the initial state (`--init`), instead of the random gas.
    pub init: Option<std::path::PathBuf>,
    /// FNV-1a of that file's bytes, 52 bits (0 = no file): the configuration records which
    /// state it started from, so a rerun can check it is given the same one.
    pub init_fnv: u64,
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
            init: None,
            init_fnv: 0,
        }
    }
}

impl RunConfig {
    /// Whether `other` compacts exactly as this configuration does: the same but for the
    /// settle phase. A checkpoint taken during the compaction of one is one of the other.
    pub fn same_compaction(&self, other: &RunConfig) -> bool {
        let mut a = self.clone();
        a.stop.settle_drag = other.stop.settle_drag;
        a.stop.wall_tol = other.stop.wall_tol;
        a == *other
    }

    /// The packing this configuration starts from: placed, not yet stepped (an `--init`
    /// file's state is loaded by the caller, which holds the file).
    pub fn setup(&self) -> Result<crate::packing::Packing, crate::scene::InputError> {
        crate::packing::setup(
            &self.physics,
            self.alpha,
            self.particles,
            self.seed,
            &self.numerics,
        )
    }

    /// TOML text; floats in Rust's shortest round-trip form, so reading it back is exact.
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        let p = &self.physics;
        let n = &self.numerics;
        let st = &self.stop;
        let _ = writeln!(
            s,
            "# polypack resolved configuration: every input that determines this packing, bit for bit"
        );
        let _ = writeln!(s, "version = \"{}\"", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(
            s,
            "alpha = {:?}\nparticles = {}\nseed = {}",
            self.alpha, self.particles, self.seed
        );
        if self.init_fnv != 0 {
            let _ = writeln!(s, "init_fnv = {}", self.init_fnv);
        }
        let _ = writeln!(
            s,
            "\n[physics]\nkn = {:?}\ncn = {:?}\ndensity = {:?}\nsigma = {:?}\nd_max = {:?}\ngravity = {:?}",
            p.stiffness, p.damping, p.density, p.stress, p.d_max, p.gravity
        );
        let _ = writeln!(
            s,
            "\n[numerics]\ndt_factor = {:?}\nskin = {:?}\nwall_mass_ratio = {:?}\ngas_fraction = {:?}\ndamping_ratio_cap = {:?}\ndrag = {:?}\nwall_speed_cap = {:?}",
            n.dt_factor, n.skin, n.wall_mass_ratio, n.gas_fraction, n.damping_ratio_cap, n.drag, n.wall_speed_cap
        );
        let _ = writeln!(
            s,
            "\n[stop]\ncheck_every = {}\nke_tol = {:?}\nphi_tol = {:?}\nnet_tol = {:?}\npc_tol = {:?}\nwindow = {}\nmax_steps = {}\nsettle_drag = {:?}\nwall_tol = {:?}",
            st.check_every, st.ke_tol, st.phi_tol, st.net_tol, st.pc_tol, st.window, st.max_steps, st.settle_drag, st.wall_tol
        );
        s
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
