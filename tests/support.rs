//! Small scenes built by hand.

use polypack_core::{Force, Length, Model, Ratio, Speed, TopWall};
use polypack_host::engine::simulation::Simulation;
use polypack_host::error::InputError;
use polypack_host::protocol::{compact, Hooks, StopCriterion, Watch};
use polypack_host::setup::packing::{setup, Numerics, Packing, SpecValues};
use polypack_host::setup::physics::Physics;
use polypack_host::setup::sizes::Sizes;

/// A scene of equal classes `radii`/`masses` in a cubic-ish box, walls at 0 and `height`.
pub struct Scene {
    pub radii: Vec<f64>,
    pub masses: Vec<f64>,
    pub side: f64,
    pub damping: f64,
    pub drag: f64,
    pub dt: f64,
    pub skin: f64,
    pub wall_mass: f64,
    pub load: f64,
    /// Gravity (reduced, along −z).
    pub gravity: f64,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            radii: vec![0.5],
            masses: vec![1.0],
            side: 10.0,
            damping: 0.0,
            drag: 0.0,
            dt: 0.01,
            skin: 0.1,
            wall_mass: 1.0,
            load: 0.0,
            gravity: 0.0,
        }
    }
}

impl Scene {
    pub fn model(&self) -> Model {
        self.spec().model().expect("valid test scene")
    }

    /// The scene's core inputs.
    pub fn spec(&self) -> SpecValues {
        SpecValues {
            radii: self.radii.iter().map(|&r| Length::from_num(r)).collect(),
            masses: self.masses.iter().map(|&m| Ratio::from_num(m)).collect(),
            side: Length::from_num(self.side),
            damping: Ratio::from_num(self.damping),
            damping_ratio_cap: Ratio::ZERO,
            drag: Ratio::from_num(self.drag),
            dt: Ratio::from_num(self.dt),
            skin: Length::from_num(self.skin),
            wall_mass: Ratio::from_num(self.wall_mass),
            wall_load: Force::from_num(self.load),
            wall_speed_cap: Speed::ZERO,
            gravity_kick: Speed::from_num(-self.gravity * self.dt),
        }
    }

    /// A simulation of particles at `pos` (reduced units) with velocities `vel`.
    pub fn sim(
        &self,
        classes: Vec<u8>,
        pos: &[[f64; 3]],
        vel: &[[f64; 3]],
        wall_z: f64,
    ) -> Simulation {
        let positions = pos.iter().map(|p| p.map(Length::from_num)).collect();
        let mut s = Simulation::new(
            self.model(),
            classes,
            positions,
            TopWall {
                z: Length::from_num(wall_z),
                vz: Speed::ZERO,
            },
        );
        for (v, w) in s.velocities.iter_mut().zip(vel) {
            *v = w.map(Speed::from_num);
        }
        s
    }
}

pub fn to_f(x: &[Length; 3]) -> [f64; 3] {
    x.map(|c| c.to_num::<f64>())
}

/// A 400-sphere column at α = 1 (seed `seed`), each contact's damping capped at critical,
/// compacted and settled by the default protocol (contact changes allowed to 1 %), with the
/// protocol's watch as it ended.
pub fn compacted_column(seed: u64) -> (Packing, Watch) {
    let num = Numerics {
        damping_ratio_cap: 1.0,
        ..Numerics::default()
    };
    let mut p = setup(
        &Physics::default(),
        &polypack_host::setup::sizes::Sizes::Paper,
        1.0,
        400,
        seed,
        &num,
    )
    .expect("setup");
    let stop = StopCriterion {
        net_tol: 0.01,
        ..StopCriterion::default()
    };
    let mut watch = Watch::default();
    compact(
        &mut p,
        &stop,
        None,
        &mut watch,
        &mut Hooks {
            checkpoint_every: 0,
            checkpoint: &mut |_, _| Ok(()),
            progress: &mut |_| {},
            interrupted: &|| false,
        },
    )
    .expect("compacts");
    (p, watch)
}

/// Every file under `dir` (recursively) with its bytes, sorted by path: two snapshots are
/// equal when not one byte of the tree changed.
pub fn snapshot(dir: &std::path::Path) -> Vec<(std::path::PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(bytes) = std::fs::read(&p) {
                out.push((p, bytes));
            }
        }
    }
    out.sort();
    out
}

/// A packing of the paper's size distribution at `alpha`: `n` spheres placed with `seed`.
pub fn paper_packing(
    physics: &Physics,
    alpha: f64,
    n: usize,
    seed: u64,
    num: &Numerics,
) -> Result<Packing, InputError> {
    setup(physics, &Sizes::Paper, alpha, n, seed, num)
}

/// A FIRE model of one class on `model`: `dt` up to 5 × the model's, each body's force limit
/// `limit` (particles and the top wall), the wall in the power test as `wall_power` says.
pub fn fire_model(
    model: &polypack_core::Model,
    limit: f64,
    wall_power: polypack_core::WallPower,
) -> Result<polypack_core::FireModel, polypack_core::Error> {
    use polypack_core::{FireModel, FireSpec, Force, Ratio};
    FireModel::new(
        model,
        &FireSpec {
            dt_max: Ratio::from_num(5),
            masses: &[],
            force_limits: &[Force::from_num(limit)],
            wall_limit: Force::from_num(limit),
            wall_power,
        },
    )
}
