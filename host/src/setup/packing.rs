//! Sets up one packing: size classes, reduced units, box, core model and the initial gas.

use crate::engine::simulation::Simulation;
use crate::error::{show, InputError};
pub use crate::setup::numerics::Numerics;
use crate::setup::physics::{validate_alpha, Physics, Reduced};
use crate::setup::placement;
use crate::setup::sizes::Sizes;
use polypack_core::{Force, Length, Model, ModelSpec, Ratio, TopWall};

/// Packing fraction the final packing is assumed to reach when sizing a cubic box.
pub const EXPECTED_FRACTION: f64 = 0.64;

/// Everything about one packing besides its dynamic state.
#[derive(Debug, Clone)]
pub struct Packing {
    /// The simulation.
    pub sim: Simulation,
    /// Size ratio.
    pub alpha: f64,
    /// Seed of the initial placement.
    pub seed: u64,
    /// Reduced units.
    pub reduced: Reduced,
    /// Particles per class.
    pub counts: Vec<usize>,
    /// Class masses (reduced).
    pub masses: Vec<f64>,
    /// Wall mass (reduced).
    pub wall_mass: f64,
    /// Box side lengths (reduced).
    pub box_len: [f64; 2],
    /// Total particle volume (reduced).
    pub particle_volume: f64,
    /// The time step (reduced).
    pub dt: f64,
    /// `k_n`, N/m.
    pub stiffness: f64,
    /// The fixed-point inputs of the core model (kept to rebuild it, e.g. when tiling).
    pub spec: SpecValues,
}

/// Owned copy of a [`ModelSpec`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpecValues {
    /// Class radii.
    pub radii: Vec<Length>,
    /// Class masses.
    pub masses: Vec<Ratio>,
    /// Box side along x and y.
    pub side: Length,
    /// Damping coefficient.
    pub damping: Ratio,
    /// Damping-ratio cap.
    pub damping_ratio_cap: Ratio,
    /// Background drag rate.
    pub drag: Ratio,
    /// Time step.
    pub dt: Ratio,
    /// Verlet skin.
    pub skin: Length,
    /// Top wall mass.
    pub wall_mass: Ratio,
    /// Load on the top wall.
    pub wall_load: Force,
    /// Top wall speed cap.
    pub wall_speed_cap: polypack_core::Speed,
    /// Gravity's velocity change per step.
    pub gravity_kick: polypack_core::Speed,
}

impl SpecValues {
    /// The core model of these values.
    pub fn model(&self) -> Result<Model, polypack_core::Error> {
        Model::new(&self.model_spec())
    }

    /// These values as the core's spec.
    pub fn model_spec(&self) -> ModelSpec<'_> {
        ModelSpec {
            radii: &self.radii,
            masses: &self.masses,
            box_x: self.side,
            box_y: self.side,
            damping: self.damping,
            damping_ratio_cap: self.damping_ratio_cap,
            drag: self.drag,
            dt: self.dt,
            skin: self.skin,
            wall_mass: self.wall_mass,
            wall_load: self.wall_load,
            wall_speed_cap: self.wall_speed_cap,
            gravity_kick: self.gravity_kick,
        }
    }
}

impl Packing {
    /// `k_n`, N/m.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// Reduced diameter of class `c`.
    pub fn diameter(&self, c: usize) -> f64 {
        self.reduced.diameters[c]
    }

    /// Every particle's position in units of `d_min` (times `scale`, e.g. `d_min` in m for
    /// SI), in the particle order of the output files.
    pub fn positions_f64(&self, scale: f64) -> Vec<[f64; 3]> {
        self.sim
            .positions
            .iter()
            .map(|x| x.map(|c| c.to_num::<f64>() * scale))
            .collect()
    }

    /// Current packing fraction of the whole cell (bottom wall to top wall).
    pub fn phi(&self) -> f64 {
        self.particle_volume / (self.box_len[0] * self.box_len[1] * self.sim.wall.z.to_num::<f64>())
    }

    /// Elastic force of the particles on the top wall (`totals` of a census of this
    /// packing) over the applied load: 1 when the wall is at rest on the packing.
    pub fn wall_balance(&self, totals: &polypack_core::ContactTotals) -> f64 {
        let force = Force::from_bits(totals.top_force_bits).to_num::<f64>();
        force / self.spec.wall_load.to_num::<f64>()
    }

    /// Sets the background drag to `drag` (γ times the smallest-pair contact time, as
    /// [`Numerics::drag`]) from the next step on.
    pub fn set_drag(&mut self, drag: f64) -> Result<(), polypack_core::Error> {
        self.spec.drag = Ratio::saturating_from_num(drag / self.reduced.contact_time());
        self.sim.model = self.spec.model()?;
        Ok(())
    }

    /// A speed of `si` m/s in reduced units (saturated at the format's range).
    pub fn reduced_speed(&self, si: f64) -> polypack_core::Speed {
        polypack_core::Speed::saturating_from_num(si * self.reduced.time / self.reduced.d_min)
    }

    /// Caps the top wall's speed at `cap` (reduced; 0 = no cap) from the next step on.
    pub fn set_wall_speed_cap(
        &mut self,
        cap: polypack_core::Speed,
    ) -> Result<(), polypack_core::Error> {
        self.spec.wall_speed_cap = cap;
        self.sim.model = self.spec.model()?;
        Ok(())
    }

    /// Switches to the relaxation's model (no dashpot, no drag, no wall speed cap) and returns
    /// its FIRE tables: force limits `tol · σzz · d_i²` per class and `tol` times the load for
    /// the wall; the time step ceiling `dt_max` times the compaction's, capped at the scene's
    /// stability bound with the masses the relaxation moves with: `moving_masses` per class,
    /// in `m_min` (empty: each class its own).
    pub fn start_relaxation(
        &mut self,
        tol: f64,
        dt_max: f64,
        moving_masses: &[f64],
        wall_power: polypack_core::WallPower,
    ) -> Result<polypack_core::FireModel, polypack_core::Error> {
        self.spec.damping = Ratio::ZERO;
        self.spec.damping_ratio_cap = Ratio::ZERO;
        self.spec.drag = Ratio::ZERO;
        self.spec.wall_speed_cap = polypack_core::Speed::ZERO;
        self.sim.model = self.spec.model()?;
        let masses: Vec<Ratio> = moving_masses
            .iter()
            .map(|&m| Ratio::saturating_from_num(m))
            .collect();
        let moving = SpecValues {
            masses: if masses.is_empty() {
                self.spec.masses.clone()
            } else {
                masses.clone()
            },
            ..self.spec.clone()
        };
        let bound = polypack_core::model::stable_dt_bound(&moving.model_spec())?;
        let ceiling = (bound.to_num::<f64>() / self.spec.dt.to_num::<f64>()).min(dt_max);
        let limits: Vec<Force> = (0..self.spec.radii.len())
            .map(|c| {
                Force::saturating_from_num(tol * self.reduced.stress * self.diameter(c).powi(2))
            })
            .collect();
        polypack_core::FireModel::new(
            &self.sim.model,
            &polypack_core::FireSpec {
                dt_max: Ratio::saturating_from_num(ceiling.max(1.0)),
                masses: &masses,
                force_limits: &limits,
                wall_limit: Force::saturating_from_num(tol * self.spec.wall_load.to_num::<f64>()),
                wall_power,
            },
        )
    }

    /// `σ V` with `V` the current cell volume (reduced energy units).
    pub fn stress_volume(&self) -> f64 {
        self.reduced.stress * self.box_len[0] * self.box_len[1] * self.sim.wall.z.to_num::<f64>()
    }
}

/// Checks the particle number against Table 1's rule (`force` overrides).
pub fn check_particles(sizes: &Sizes, alpha: f64, n: usize, force: bool) -> Result<(), InputError> {
    if n == 0 {
        return Err(InputError(
            "--particles = 0 is not allowed: must be at least 1".into(),
        ));
    }
    if let Some(min) = sizes.fewest_particles(alpha) {
        if n < min && !force {
            let of = match sizes {
                Sizes::Paper => format!("N_p^min = {min} for alpha = {alpha}"),
                Sizes::Given(g) => format!("{min} for --psd {}", g.source),
            };
            return Err(InputError(format!(
                "--particles = {n} is below {of} (50 particles in the largest class, paper's Table 1); use --force to run anyway"
            )));
        }
    }
    Ok(())
}

/// The core's refusal of a scene, in terms of the flags that set it.
fn scene_error(e: polypack_core::Error, num: &Numerics, contact_time: f64) -> InputError {
    use polypack_core::Error;
    match e {
        Error::UnstableTimeStep { bound_bits, .. } => {
            let largest = Ratio::from_bits(bound_bits).to_num::<f64>() / contact_time;
            let allowed = if bound_bits > 0 {
                // Rounded down to four digits, so that the value shown is itself stable.
                let scale = 10f64.powi(3 - largest.log10().floor() as i32);
                let shown = (largest * scale).floor() / scale;
                format!("the largest stable --dt-factor is {}", show(shown))
            } else {
                "the bound is below the time step's resolution: no --dt-factor is stable".into()
            };
            InputError(format!(
                "--dt-factor = {} is not allowed here: the time step exceeds this scene's stability bound (the lightest body on its stiffest contact: the smallest particles, or the top wall when --wall-mass-ratio is small); {allowed}",
                show(num.dt_factor)
            ))
        }
        Error::InvalidParameter { name, allowed } => {
            let source = match name {
                "dt" => "the time step (from --dt-factor)",
                "skin" => "--skin",
                "box" => "the box (from --particles and --alpha)",
                "damping" => "the damping (from --cn)",
                "drag" => "--drag",
                "wall_mass" => "the wall mass (from --wall-mass-ratio)",
                "wall_load" => "the wall load (from --sigma)",
                "wall_speed_cap" => "--wall-speed-cap",
                "damping_ratio_cap" => "--damping-ratio-cap",
                _ => "the size classes (from --alpha)",
            };
            InputError(format!(
                "{source} is not allowed: in reduced units it must be {allowed}"
            ))
        }
        other => InputError(format!("invalid scene: {other}")),
    }
}

/// `v` in the fixed-point type `T`; `name` says what it is and which flags it comes from.
fn fixed<T: fixed::traits::Fixed>(name: &str, v: f64) -> Result<T, InputError> {
    T::checked_from_num(v).ok_or_else(|| {
        InputError(format!(
            "{name} = {} is out of the fixed-point range [{:e}, {:e}]",
            show(v),
            T::MIN.to_num::<f64>(),
            T::MAX.to_num::<f64>()
        ))
    })
}

/// Builds the packing: classes, box (x-y side chosen so the final packing is about cubic),
/// the core model and a random gas at `gas_fraction`.
pub fn setup(
    physics: &Physics,
    sizes: &Sizes,
    alpha: f64,
    n: usize,
    seed: u64,
    num: &Numerics,
) -> Result<Packing, InputError> {
    validate_alpha(alpha)?;
    physics.validate()?;
    num.validate()?;
    sizes.validate()?;
    let reduced = Reduced::new(physics, alpha, sizes.diameters(alpha));
    let counts = sizes.counts(alpha, n);
    let d = &reduced.diameters;
    let masses: Vec<f64> = d.iter().map(|d| d * d * d).collect();
    let vol: f64 = counts
        .iter()
        .zip(d)
        .map(|(c, d)| *c as f64 * std::f64::consts::PI / 6.0 * d * d * d)
        .sum();
    let total_mass: f64 = counts.iter().zip(&masses).map(|(c, m)| *c as f64 * m).sum();
    let d_max = d.iter().copied().fold(1.0, f64::max);
    let min_side = 2.0 * (d_max + num.skin) * 1.001;
    let side = libm::cbrt(vol / EXPECTED_FRACTION).max(min_side);
    // At least two largest diameters, so the tiniest systems (N = 1, a single layer) fit too.
    let height = (vol / (num.gas_fraction * side * side)).max(2.0 * d_max);
    let dt = num.dt_factor * reduced.contact_time();
    let wall_mass = num.wall_mass_ratio * total_mass;

    let radii: Vec<Length> = d
        .iter()
        .map(|d| fixed("radius", d / 2.0))
        .collect::<Result<_, _>>()?;
    let mass_fx: Vec<Ratio> = masses
        .iter()
        .map(|m| fixed("mass", *m))
        .collect::<Result<_, _>>()?;
    let side_fx: Length = fixed("the box side in d_min (from --particles and --alpha)", side)?;
    let spec = ModelSpec {
        radii: &radii,
        masses: &mass_fx,
        box_x: side_fx,
        box_y: side_fx,
        damping: fixed(
            "the reduced damping c_n / sqrt(k_n m_min) (from --cn, --kn, --density, --d-max)",
            reduced.damping,
        )?,
        damping_ratio_cap: fixed("--damping-ratio-cap", num.damping_ratio_cap)?,
        drag: fixed("--drag per contact time", num.drag / reduced.contact_time())?,
        dt: fixed("the time step (from --dt-factor)", dt)?,
        skin: fixed("--skin", num.skin)?,
        wall_mass: fixed(
            "the wall mass in m_min (from --wall-mass-ratio, --particles, --alpha)",
            wall_mass,
        )?,
        wall_load: fixed::<Force>(
            "the reduced load sigma d_min L^2 / k_n (from --sigma, --kn, --d-max, --particles)",
            reduced.stress * side * side,
        )?,
        wall_speed_cap: fixed(
            "the reduced wall speed cap (from --wall-speed-cap, --kn, --density, --d-max)",
            num.wall_speed_cap * reduced.time / reduced.d_min,
        )?,
        gravity_kick: fixed(
            "the reduced gravity kick per step (from --gravity, --kn, --density, --d-max, --dt-factor)",
            -reduced.gravity(physics) * dt,
        )?,
    };
    let model = Model::new(&spec).map_err(|e| scene_error(e, num, reduced.contact_time()))?;
    let spec_values = SpecValues {
        radii: radii.clone(),
        masses: mass_fx.clone(),
        side: spec.box_x,
        damping: spec.damping,
        damping_ratio_cap: spec.damping_ratio_cap,
        drag: spec.drag,
        dt: spec.dt,
        skin: spec.skin,
        wall_mass: spec.wall_mass,
        wall_load: spec.wall_load,
        wall_speed_cap: spec.wall_speed_cap,
        gravity_kick: spec.gravity_kick,
    };
    let side_fx = side_fx.to_bits();
    let box_len = [side_fx, side_fx];
    let side = Length::from_bits(side_fx).to_num::<f64>();

    let mut classes: Vec<u8> = Vec::with_capacity(n);
    for (c, &k) in counts.iter().enumerate() {
        classes.extend(std::iter::repeat_n(c as u8, k));
    }
    let radius_bits: Vec<i64> = classes
        .iter()
        .map(|&c| radii[c as usize].to_bits())
        .collect();
    let h: Length = fixed(
        "the initial gas height in d_min (from --gas-fraction and --particles)",
        height,
    )?;
    let positions =
        placement::place(&radius_bits, box_len, h.to_bits(), seed).map_err(InputError)?;
    if counts.len() == 1 {
        classes.clear();
    }
    let wall = TopWall {
        z: h,
        vz: polypack_core::Speed::ZERO,
    };
    Ok(Packing {
        sim: Simulation::new(model, classes, positions, wall),
        alpha,
        seed,
        reduced,
        counts,
        masses,
        wall_mass,
        box_len: [side, side],
        particle_volume: vol,
        dt,
        stiffness: physics.stiffness,
        spec: spec_values,
    })
}

/// Replicates a packing `k × k` times across the periodic x–y plane: the same per-particle
/// environment at `k²` times the size (for benchmarks and scaling studies). Wall mass and load
/// scale with the area.
pub fn tile(p: &Packing, k: usize) -> Result<Packing, polypack_core::Error> {
    let mut spec = p.spec.clone();
    let side = p.spec.side.to_bits();
    let kk = k as i64;
    spec.side = Length::from_bits(side * kk);
    spec.wall_mass = Ratio::from_bits(p.spec.wall_mass.to_bits() * kk * kk);
    spec.wall_load = Force::from_bits(p.spec.wall_load.to_bits() * kk * kk);
    let model = spec.model()?;
    let n = p.sim.len();
    let mut positions = Vec::with_capacity(n * k * k);
    let mut velocities = Vec::with_capacity(n * k * k);
    let mut classes = Vec::with_capacity(if p.sim.classes.is_empty() {
        0
    } else {
        n * k * k
    });
    for ty in 0..kk {
        for tx in 0..kk {
            for (x, v) in p.sim.positions.iter().zip(&p.sim.velocities) {
                positions.push([
                    Length::from_bits(x[0].to_bits() + tx * side),
                    Length::from_bits(x[1].to_bits() + ty * side),
                    x[2],
                ]);
                velocities.push(*v);
            }
            classes.extend_from_slice(&p.sim.classes);
        }
    }
    let mut sim = Simulation::new(model, classes, positions, p.sim.wall);
    sim.velocities = velocities;
    let mut t = p.clone();
    t.sim = sim;
    t.counts = p.counts.iter().map(|c| c * k * k).collect();
    t.wall_mass = p.wall_mass * (k * k) as f64;
    t.box_len = [p.box_len[0] * k as f64, p.box_len[1] * k as f64];
    t.particle_volume = p.particle_volume * (k * k) as f64;
    t.spec = spec;
    Ok(t)
}
