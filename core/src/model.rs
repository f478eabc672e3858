//! The immutable description of a scene and the per-class tables derived from it once.

use crate::error::{Body, Error};
use crate::units::{Force, Length, Ratio, KICK_FRAC, LENGTH_FRAC, RATIO_FRAC, SPEED_FRAC};

/// Most size classes a model can hold.
pub const MAX_CLASSES: usize = 16;
/// Most grid levels (one per doubling of the diameter).
pub const MAX_LEVELS: usize = 8;
/// Most contacts a particle is assumed to have in the time-step bound (the kissing number of
/// equal spheres; a sphere among larger ones has fewer).
pub const BOUND_CONTACTS: i64 = 12;

/// What the caller specifies, in reduced units (see the crate docs).
#[derive(Debug, Clone, Copy)]
pub struct ModelSpec<'a> {
    /// Radius of each size class.
    pub radii: &'a [Length],
    /// Mass of each size class.
    pub masses: &'a [Ratio],
    /// Periodic length of the box along x.
    pub box_x: Length,
    /// Periodic length of the box along y.
    pub box_y: Length,
    /// Normal damping coefficient `c_n / sqrt(k_n m_min)`; zero leaves the dashpot out.
    pub damping: Ratio,
    /// If positive, each contact's damping is capped at this damping ratio:
    /// `c_ij = min(c_n, 2 ζ_cap sqrt(k_n m_eff,ij))`. Zero applies `damping` literally.
    pub damping_ratio_cap: Ratio,
    /// Background viscous drag rate `γ` (units of `1/T`): every particle and the top wall
    /// feel `−γ m v`, integrated implicitly like the dashpot. It damps the soft collective
    /// modes that contact dashpots barely touch and bounds the wall's speed in the gas
    /// (terminal speed `load / (γ M_wall)`); the rest points, force-balanced static
    /// packings, are the same. Zero leaves it out.
    pub drag: Ratio,
    /// Time step in units of `T`.
    pub dt: Ratio,
    /// Verlet skin: pairs closer than the sum of radii plus the skin enter the list.
    pub skin: Length,
    /// Mass of the top wall.
    pub wall_mass: Ratio,
    /// Applied load pushing the top wall down (`σzz · L_x · L_y`).
    pub wall_load: Force,
    /// If positive, the top wall's speed is clamped to this after every kick. Under constant
    /// load in a dilute gas the wall otherwise accelerates all the way down and hits the
    /// forming packing hard enough to compress it far past its static state and rebound; a
    /// cap bounds the compaction rate (an inertial number) the way a servo-controlled wall
    /// does. Rest points are unchanged. Zero leaves the wall free.
    pub wall_speed_cap: crate::units::Speed,
    /// Velocity change per step along z from gravity, `−g dt` (negative is down), for the
    /// particles only: the top wall's load is the applied stress alone. Zero leaves the term
    /// out.
    pub gravity_kick: crate::units::Speed,
}

/// How the force kernel takes its list entries ([`Model::set_force_kernel`]);
/// every way gives the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceKernel {
    /// One entry at a time (the default on a CPU without AVX-512 IFMA).
    Entries,
    /// By blocks of entries, their contact tests and overlap series entry by entry.
    Blocks,
    /// By blocks, their contact tests and overlap series eight at a time on AVX-512 IFMA
    /// lanes (the default where the CPU has them).
    Lanes,
}

/// Which list holds a pair of particles ([`Model::set_pair_listing`]); every way gives the
/// same bits (a pair's force is computed from its owner's side, the particle of the smaller
/// size level or, within a level, of lower id, whichever list holds it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairListing {
    /// [`PairListing::Later`] from [`crate::neighbor::LATER_FROM`] particles on,
    /// [`PairListing::Owner`] below (the default).
    BySize,
    /// The owner's list.
    Owner,
    /// The list of the particle stored later, the pair marked reversed when the other owns
    /// it: the force loop then meets each partner just after its own turn, in the cache.
    Later,
}

/// Derived, immutable tables for the kernels.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) n_classes: usize,
    pub(crate) radius: [i64; MAX_CLASSES],
    /// `(R_i + R_j)^2`, raw, twice the Length fraction.
    pub(crate) contact2: [[u128; MAX_CLASSES]; MAX_CLASSES],
    /// The contact law's constants of each class pair.
    pub(crate) pair_law: [[crate::contact_law::PairLaw; MAX_CLASSES]; MAX_CLASSES],
    /// The same for the force kernel's lanes, by `ci · MAX_CLASSES + cj`.
    pub(crate) lane_laws: crate::lanes::LaneLaws,
    /// Whether the force kernel takes list entries by blocks ...
    pub(crate) blocked: bool,
    /// ... and classifies them on IFMA lanes (only where the CPU has them).
    pub(crate) lanes: bool,
    /// Which list holds a pair within a size level.
    pub(crate) pair_listing: PairListing,
    /// `(R_i + R_j + skin)^2`, raw, twice the Length fraction.
    pub(crate) cutoff2: [[u128; MAX_CLASSES]; MAX_CLASSES],
    /// `dt / m`, raw Q.60.
    pub(crate) kick: [i64; MAX_CLASSES],
    /// Class masses, raw Q32.32.
    pub(crate) mass: [i64; MAX_CLASSES],
    /// `c_ij dt / m_eff` for a pair of classes, raw Q32.32.
    pub(crate) damp_pair: [[i64; MAX_CLASSES]; MAX_CLASSES],
    /// `c dt / m` against the immovable bottom wall.
    pub(crate) damp_bottom: [i64; MAX_CLASSES],
    /// `c dt (1/m + 1/M_wall)` against the top wall.
    pub(crate) damp_top: [i64; MAX_CLASSES],
    /// Damping coefficient of a pair of classes, raw Q32.32.
    pub(crate) coef_pair: [[i64; MAX_CLASSES]; MAX_CLASSES],
    /// Damping coefficient against the bottom wall.
    pub(crate) coef_bottom: [i64; MAX_CLASSES],
    /// Damping coefficient against the top wall.
    pub(crate) coef_top: [i64; MAX_CLASSES],
    /// `dt / M_wall`, raw Q.60.
    pub(crate) wall_kick: i64,
    /// Drag coefficient `γ m` of each class, raw Q32.32 (zero without drag).
    pub(crate) drag_coef: [i64; MAX_CLASSES],
    /// `γ M_wall`, raw Q32.32.
    pub(crate) drag_wall: i64,
    /// `γ dt`, raw Q32.32: the drag's share of every implicit divisor.
    pub(crate) drag_dt: i64,
    pub(crate) damping: i64,
    pub(crate) dt: i64,
    pub(crate) box_len: [i64; 2],
    /// The shift of each periodic image code of a list entry ([`crate::image`]).
    pub(crate) image_shift: [[i64; 2]; crate::image::SIDED_CODES],
    pub(crate) skin: i64,
    /// `(skin / 2)^2`, raw, twice the Length fraction.
    pub(crate) half_skin2: u128,
    /// The largest per-axis displacement `t` with `3 t² ≤ (skin / 2)²`: a particle moved no
    /// further along each axis has not left its half skin (the drift lanes' quick test).
    pub(crate) axis_half_skin: u64,
    /// Largest speed component the step resolves, raw Q.48.
    pub(crate) speed_limit: i64,
    pub(crate) wall_load: i64,
    /// Wall speed cap, raw Q.48 (0 = none).
    pub(crate) wall_speed_cap: i64,
    /// `−g dt`, raw Q.48 (0 = no gravity).
    pub(crate) gravity_kick: i64,
    pub(crate) level_of: [u8; MAX_CLASSES],
    pub(crate) n_levels: usize,
    /// Cell size of each level: `2 R_max(level) + skin`.
    pub(crate) level_cell: [i64; MAX_LEVELS],
    /// Largest radius in each level.
    pub(crate) level_rmax: [i64; MAX_LEVELS],
}

fn invalid(name: &'static str, allowed: &'static str) -> Error {
    Error::InvalidParameter { name, allowed }
}

fn overflow(quantity: &'static str) -> Error {
    Error::Overflow {
        quantity,
        body: Body::Scene,
    }
}

/// `(a << shift) / b` for positive raw values, checked into `i64`.
fn ratio_bits(a: i64, b: i64, shift: u32, what: &'static str) -> Result<i64, Error> {
    let q = ((a as i128) << shift) / (b as i128);
    i64::try_from(q).map_err(|_| overflow(what))
}

impl Model {
    /// Checks the spec and derives the kernel tables.
    ///
    /// Errors: [`Error::InvalidParameter`] for a non-positive radius, mass, step, skin or wall
    /// mass, a negative damping or load, more than [`MAX_CLASSES`] classes, or a box shorter
    /// than twice the largest cut-off (the minimum-image convention needs it);
    /// [`Error::UnstableTimeStep`] when `dt` exceeds [`stable_dt_bound`].
    pub fn new(spec: &ModelSpec<'_>) -> Result<Model, Error> {
        let n = spec.radii.len();
        if n == 0 || n > MAX_CLASSES {
            return Err(invalid("classes", "1 to 16 size classes"));
        }
        if spec.masses.len() != n {
            return Err(invalid("masses", "one mass per size class"));
        }
        if spec.radii.iter().any(|r| *r <= 0) {
            return Err(invalid("radius", "> 0"));
        }
        if spec
            .radii
            .iter()
            .any(|r| r.to_bits() > 1i64 << (LENGTH_FRAC + 12))
        {
            return Err(invalid("radius", "at most 4096 d_min"));
        }
        if spec.masses.iter().any(|m| *m <= 0) {
            return Err(invalid("mass", "> 0"));
        }
        if spec.dt <= 0 {
            return Err(invalid("dt", "> 0"));
        }
        if spec.skin <= 0 || spec.skin.to_bits() > 1i64 << (LENGTH_FRAC + 12) {
            return Err(invalid("skin", "> 0 and at most 4096 d_min"));
        }
        // Sides up to 2^20 d_min keep every coordinate sum and squared separation in range.
        for side in [spec.box_x, spec.box_y] {
            if side.to_bits() > 1i64 << (LENGTH_FRAC + 20) {
                return Err(invalid("box", "x and y sides at most 2^20 d_min"));
            }
        }
        if spec.damping < 0 {
            return Err(invalid("damping", ">= 0"));
        }
        if spec.drag < 0 {
            return Err(invalid("drag", ">= 0"));
        }
        if spec.wall_mass <= 0 {
            return Err(invalid("wall_mass", "> 0"));
        }
        if spec.wall_load < 0 {
            return Err(invalid("wall_load", ">= 0"));
        }
        if spec.wall_speed_cap < 0 {
            return Err(invalid("wall_speed_cap", ">= 0 (0 = no cap)"));
        }
        let bound = stable_dt_bound(spec)?;
        if spec.dt > bound {
            return Err(Error::UnstableTimeStep {
                dt_bits: spec.dt.to_bits(),
                bound_bits: bound.to_bits(),
            });
        }

        let dt = spec.dt.to_bits();
        let c = spec.damping.to_bits();
        let skin = spec.skin.to_bits();
        // The feature test once per model (cpuid is slow in a virtual machine).
        let lanes = crate::lanes::available();
        let mut m = Model {
            n_classes: n,
            radius: [0; MAX_CLASSES],
            contact2: [[0; MAX_CLASSES]; MAX_CLASSES],
            cutoff2: [[0; MAX_CLASSES]; MAX_CLASSES],
            pair_law: [[crate::contact_law::PairLaw::default(); MAX_CLASSES]; MAX_CLASSES],
            lane_laws: crate::lanes::LaneLaws::default(),
            blocked: lanes,
            pair_listing: PairListing::BySize,
            lanes,
            kick: [0; MAX_CLASSES],
            mass: [0; MAX_CLASSES],
            damp_pair: [[0; MAX_CLASSES]; MAX_CLASSES],
            damp_bottom: [0; MAX_CLASSES],
            damp_top: [0; MAX_CLASSES],
            coef_pair: [[0; MAX_CLASSES]; MAX_CLASSES],
            coef_bottom: [0; MAX_CLASSES],
            coef_top: [0; MAX_CLASSES],
            wall_kick: 0,
            drag_coef: [0; MAX_CLASSES],
            drag_wall: 0,
            drag_dt: 0,
            damping: c,
            dt,
            box_len: [spec.box_x.to_bits(), spec.box_y.to_bits()],
            // Filled once the box is known to be valid (a product with an unchecked side
            // could overflow).
            image_shift: [[0; 2]; crate::image::SIDED_CODES],
            skin,
            half_skin2: 0,
            axis_half_skin: 0,
            speed_limit: 0,
            wall_load: spec.wall_load.to_bits(),
            wall_speed_cap: spec.wall_speed_cap.to_bits(),
            gravity_kick: spec.gravity_kick.to_bits(),
            level_of: [0; MAX_CLASSES],
            n_levels: 0,
            level_cell: [0; MAX_LEVELS],
            level_rmax: [0; MAX_LEVELS],
        };
        let half = (skin / 2) as i128;
        m.half_skin2 = (half * half) as u128;
        m.axis_half_skin = u64::try_from((m.half_skin2 / 3).isqrt()).unwrap_or(u64::MAX);

        // Per contact type: coefficient c (capped at the damping ratio if asked) and the
        // dashpot term c dt / m_eff = c dt (1/m_i + 1/m_j) of the implicit update.
        let cap = spec.damping_ratio_cap.to_bits();
        if cap < 0 {
            return Err(invalid("damping_ratio_cap", ">= 0"));
        }
        let wall_m = spec.wall_mass.to_bits();
        let coef = |m_eff: i128| -> i64 {
            if cap == 0 || c == 0 {
                return c;
            }
            // 2 ζ sqrt(m_eff) with k_n = 1, Q32.32.
            let root = ((m_eff.max(0) as u128) << RATIO_FRAC).isqrt() as i128;
            let capped = (2 * cap as i128 * root) >> RATIO_FRAC;
            (c as i128).min(capped) as i64
        };
        let m_eff = |a: i64, b: i64| -> i128 { (a as i128 * b as i128) / (a as i128 + b as i128) };
        let term = |coef: i64, masses: &[i64]| -> Result<i64, Error> {
            let cdt = (coef as i128 * dt as i128) >> RATIO_FRAC;
            let mut sum = 0i128;
            for &mass in masses {
                sum += (cdt << RATIO_FRAC) / mass as i128;
            }
            i64::try_from(sum).map_err(|_| overflow("c dt / m_eff"))
        };
        for (a, (r, mass)) in spec.radii.iter().zip(spec.masses).enumerate() {
            let ma = mass.to_bits();
            m.radius[a] = r.to_bits();
            m.kick[a] = ratio_bits(dt, ma, KICK_FRAC, "dt / m")?;
            m.mass[a] = ma;
            m.coef_bottom[a] = coef(ma as i128);
            m.damp_bottom[a] = term(m.coef_bottom[a], &[ma])?;
            m.coef_top[a] = coef(m_eff(ma, wall_m));
            m.damp_top[a] = term(m.coef_top[a], &[ma, wall_m])?;
        }
        for a in 0..n {
            for b in 0..n {
                let s = (m.radius[a] + m.radius[b]) as i128;
                let sc = s + skin as i128;
                m.contact2[a][b] = (s * s) as u128;
                m.cutoff2[a][b] = (sc * sc) as u128;
                let (ma, mb) = (spec.masses[a].to_bits(), spec.masses[b].to_bits());
                m.coef_pair[a][b] = coef(m_eff(ma, mb));
                m.pair_law[a][b] = crate::contact_law::PairLaw::new(s as i64, m.coef_pair[a][b])
                    .ok_or(invalid(
                        "damping",
                        "at most ~2^44 per (R_i + R_j)^2 of each pair, reduced",
                    ))?;
                m.lane_laws.set(a * MAX_CLASSES + b, &m.pair_law[a][b]);
                m.lane_laws.set_radius(a, m.radius[a]);
                // Summed in a fixed order so the table is exactly symmetric.
                let (lo, hi) = if a <= b { (ma, mb) } else { (mb, ma) };
                m.damp_pair[a][b] = term(m.coef_pair[a][b], &[lo, hi])?;
            }
        }
        m.wall_kick = ratio_bits(dt, spec.wall_mass.to_bits(), KICK_FRAC, "dt / M_wall")?;
        let gamma = spec.drag.to_bits() as i128;
        let product = |a: i128, what: &'static str| -> Result<i64, Error> {
            i64::try_from((gamma * a) >> RATIO_FRAC).map_err(|_| overflow(what))
        };
        for a in 0..n {
            m.drag_coef[a] = product(m.mass[a] as i128, "drag * mass")?;
        }
        m.drag_wall = product(wall_m as i128, "drag * wall mass")?;
        m.drag_dt = product(dt as i128, "drag * dt")?;

        // Speed limit: a step may move a particle at most d_min/4 (so collisions are resolved),
        // and the dashpot force of a contact must stay far inside the Force range.
        let quarter_over_dt = ratio_bits(1i64 << (RATIO_FRAC - 2), dt, SPEED_FRAC, "1/dt")?;
        let mut limit = quarter_over_dt.min(1i64 << (SPEED_FRAC + 12));
        if c > 0 {
            // 2^20 / c, computed wide: a tiny c gives no bound at all.
            let q = ((1i128 << (RATIO_FRAC + 20)) << SPEED_FRAC) / c as i128;
            limit = limit.min(q.min(i64::MAX as i128) as i64);
        }
        m.speed_limit = limit;
        // A step's gravity kick far below the speed limit, so a blow-up is caught as one.
        if m.gravity_kick.unsigned_abs() > (limit >> 10) as u64 {
            return Err(invalid(
                "gravity",
                "|g dt| at most 1/1024 of the speed limit",
            ));
        }

        m.assign_levels(spec)?;
        Ok(m)
    }

    /// Groups classes into grid levels, one per doubling of the diameter, so a small particle
    /// only ever scans the few cells of each level around it.
    fn assign_levels(&mut self, spec: &ModelSpec<'_>) -> Result<(), Error> {
        let n = self.n_classes;
        let rmin = self.radius[..n].iter().copied().min().unwrap_or(1);
        let mut raw = [0u8; MAX_CLASSES];
        for a in 0..n {
            let mut l = 0u8;
            while (l as usize) < MAX_LEVELS - 1 && self.radius[a] >= rmin << (l + 1) {
                l += 1;
            }
            raw[a] = l;
        }
        // Dense numbering of the occupied levels, in order of size.
        let mut dense = [u8::MAX; MAX_LEVELS];
        let mut count = 0usize;
        for l in 0..MAX_LEVELS as u8 {
            if raw[..n].contains(&l) {
                dense[l as usize] = count as u8;
                count += 1;
            }
        }
        self.n_levels = count;
        for a in 0..n {
            let l = dense[raw[a] as usize];
            self.level_of[a] = l;
            let l = l as usize;
            self.level_rmax[l] = self.level_rmax[l].max(self.radius[a]);
        }
        for l in 0..count {
            self.level_cell[l] = 2 * self.level_rmax[l] + self.skin;
        }
        let cut_max = 2 * self.level_rmax[count - 1] + self.skin;
        if spec.box_x.to_bits() < 2 * cut_max || spec.box_y.to_bits() < 2 * cut_max {
            return Err(invalid(
                "box",
                "x and y sides at least 2 (d_max + skin) for the minimum-image convention",
            ));
        }
        self.image_shift = crate::image::shift_table(self.box_len);
        Ok(())
    }

    /// Refuses the position `x` of particle `i` unless x and y lie in `[0, L)` and z within
    /// `±2^20 d_min` (the range every kernel's sums are proved for).
    pub(crate) fn check_position(&self, i: usize, x: &[Length; 3]) -> Result<(), Error> {
        for axis in 0..2 {
            if !(0..self.box_len[axis]).contains(&x[axis].to_bits()) {
                return Err(Error::OutOfBox {
                    body: Body::Particle(i),
                    axis,
                });
            }
        }
        if x[2].to_bits().unsigned_abs() > 1u64 << (LENGTH_FRAC + 20) {
            return Err(Error::OutOfBox {
                body: Body::Particle(i),
                axis: 2,
            });
        }
        Ok(())
    }

    /// Number of size classes.
    pub fn classes(&self) -> usize {
        self.n_classes
    }

    /// Radius of class `c`.
    pub fn radius(&self, c: usize) -> Length {
        Length::from_bits(self.radius[c])
    }

    /// Box side lengths along x and y.
    pub fn box_len(&self) -> [Length; 2] {
        [
            Length::from_bits(self.box_len[0]),
            Length::from_bits(self.box_len[1]),
        ]
    }

    /// The load on the top wall.
    pub fn wall_load(&self) -> crate::units::Force {
        crate::units::Force::from_bits(self.wall_load)
    }

    /// The time step.
    pub fn dt(&self) -> Ratio {
        Ratio::from_bits(self.dt)
    }

    /// How the force kernel takes its list entries.
    pub fn force_kernel(&self) -> ForceKernel {
        match (self.blocked, self.lanes) {
            (false, _) => ForceKernel::Entries,
            (true, false) => ForceKernel::Blocks,
            (true, true) => ForceKernel::Lanes,
        }
    }

    /// Sets how the force kernel takes its list entries (the bits are the same
    /// every way) and returns the way set: [`ForceKernel::Lanes`] on a CPU without them
    /// gives [`ForceKernel::Blocks`].
    pub fn set_force_kernel(&mut self, kernel: ForceKernel) -> ForceKernel {
        self.blocked = kernel != ForceKernel::Entries;
        self.lanes = kernel == ForceKernel::Lanes && crate::lanes::available();
        self.force_kernel()
    }

    /// Which list holds a pair within a size level.
    pub fn pair_listing(&self) -> PairListing {
        self.pair_listing
    }

    /// Sets which list holds a pair within a size level from the next list build on (the
    /// bits are the same every way).
    pub fn set_pair_listing(&mut self, listing: PairListing) {
        self.pair_listing = listing;
    }

    /// Largest speed component the step accepts before reporting a blow-up.
    pub fn speed_limit(&self) -> crate::units::Speed {
        crate::units::Speed::from_bits(self.speed_limit)
    }

    /// Whether the dashpot is present (`damping > 0`).
    pub fn damped(&self) -> bool {
        self.damping > 0
    }

    /// Number of grid levels in use.
    pub fn levels(&self) -> usize {
        self.n_levels
    }

    /// Grid cells needed (over all levels, plus one offset per level) for particles spread
    /// over a height `z_extent`.
    /// Saturates at `usize::MAX` for grids no buffer could hold.
    pub fn grid_cells_needed(&self, z_extent: Length) -> usize {
        let mut total = 0usize;
        for l in 0..self.n_levels {
            let h = self.level_cell[l];
            let nx = (self.box_len[0] / h).max(1) as usize;
            let ny = (self.box_len[1] / h).max(1) as usize;
            let nz = (z_extent.to_bits().max(0) / h) as usize + 1;
            total = nx
                .saturating_mul(ny)
                .saturating_mul(nz)
                .saturating_add(1)
                .saturating_add(total);
        }
        total
    }
}

/// The largest stable time step of a spec.
///
/// Gershgorin's bound on the stiffness matrix of a particle of the smallest mass `m` with at
/// most [`BOUND_CONTACTS`] contacts gives `ω² ≤ 2 · 12 · k_n / m`, so leapfrog is stable for
/// `dt < 2/ω = sqrt(m / 6)`. The top wall, with at most `1.155 L_x L_y / d_min²` contacts
/// (hexagonal close packing of the smallest spheres), adds the bound
/// `dt² · n_w · (1/M + 1/sqrt(M)) < 4`, which only binds for a very light wall.
/// The dashpot never tightens the bound: it is integrated implicitly (see the `step` module).
pub fn stable_dt_bound(spec: &ModelSpec<'_>) -> Result<Ratio, Error> {
    let m_min = spec
        .masses
        .iter()
        .copied()
        .min()
        .filter(|m| *m > 0)
        .ok_or_else(|| invalid("mass", "> 0"))?;
    let particle = isqrt_ratio((m_min.to_bits() as i128) / BOUND_CONTACTS as i128 * 2);
    // Wall: dt_max = 2 / sqrt(n_w (1/M + 1/sqrt(M))).
    let area = (spec.box_x.to_bits() as i128 * spec.box_y.to_bits() as i128)
        >> (2 * LENGTH_FRAC - RATIO_FRAC);
    let n_w = area * 1155 / 1000; // Q32.32
    let mass = spec.wall_mass.to_bits().max(1) as i128;
    let sqrt_m = isqrt_ratio(mass).to_bits().max(1) as i128;
    // 1/M + 1/sqrt(M), Q32.32
    let inv = ((1i128 << 64) / mass) + ((1i128 << 64) / sqrt_m);
    // A huge box on a feather-light wall overflows even i128: its bound is then ~0 anyway.
    let omega2 = n_w.checked_mul(inv).map_or(i128::MAX, |p| p >> RATIO_FRAC); // Q32.32
    let wall = if omega2 <= 0 {
        Ratio::MAX
    } else {
        let four_over = (4i128 << 64) / omega2; // dt² bound, Q32.32
        isqrt_ratio(four_over)
    };
    Ok(particle.min(wall))
}

/// Square root of a non-negative Q32.32 raw value, as Q32.32 (rounded down).
fn isqrt_ratio(raw: i128) -> Ratio {
    let r = ((raw.max(0) as u128) << RATIO_FRAC).isqrt();
    Ratio::from_bits(i64::try_from(r).unwrap_or(i64::MAX))
}

#[cfg(test)]
// Tests compare against floating-point references computed independently of the kernels.
#[allow(clippy::float_arithmetic)]
mod tests {
    use super::*;

    fn spec<'a>(radii: &'a [Length], masses: &'a [Ratio]) -> ModelSpec<'a> {
        ModelSpec {
            radii,
            masses,
            box_x: Length::from_num(20),
            box_y: Length::from_num(20),
            damping: Ratio::from_num(100),
            damping_ratio_cap: Ratio::ZERO,
            drag: Ratio::ZERO,
            dt: Ratio::from_num(0.05),
            skin: Length::from_num(0.2),
            wall_mass: Ratio::from_num(1000),
            wall_load: Force::from_num(0.01),
            wall_speed_cap: crate::units::Speed::ZERO,
            gravity_kick: crate::units::Speed::ZERO,
        }
    }

    #[test]
    fn time_step_above_the_bound_is_refused_with_the_bound() {
        let r = [Length::from_num(0.5)];
        let m = [Ratio::ONE];
        let mut s = spec(&r, &m);
        let bound = stable_dt_bound(&s).unwrap();
        // sqrt(1/6) = 0.40825
        assert!((bound.to_num::<i64>() == 0) && bound > Ratio::from_num(0.408));
        assert!(bound < Ratio::from_num(0.4083));
        s.dt = Ratio::from_num(0.5);
        match Model::new(&s) {
            Err(Error::UnstableTimeStep { bound_bits, .. }) => {
                assert_eq!(bound_bits, bound.to_bits())
            }
            other => panic!("expected UnstableTimeStep, got {other:?}"),
        }
    }

    #[test]
    fn levels_follow_diameter_doublings() {
        let r = [1.0, 1.5, 2.0, 3.9, 4.0].map(|x: f64| Length::from_num(x * 0.5));
        let m = [Ratio::ONE; 5];
        let model = Model::new(&spec(&r, &m)).unwrap();
        assert_eq!(&model.level_of[..5], &[0, 0, 1, 1, 2]);
        assert_eq!(model.levels(), 3);
    }

    #[test]
    fn damping_table_is_symmetric_and_sums_inverse_masses() {
        let r = [Length::from_num(0.5), Length::from_num(1)];
        let m = [Ratio::ONE, Ratio::from_num(8)];
        let model = Model::new(&spec(&r, &m)).unwrap();
        assert_eq!(model.damp_pair[0][1], model.damp_pair[1][0]);
        // c dt (1 + 1/8) = 100 * 0.05 * 1.125 = 5.625
        let b = Ratio::from_bits(model.damp_pair[0][1]);
        assert!((b - Ratio::from_num(5.625)).abs() < Ratio::from_num(1e-6));
    }

    #[test]
    fn damping_cap_gives_the_requested_ratio() {
        let r = [Length::from_num(0.5), Length::from_num(1)];
        let m = [Ratio::ONE, Ratio::from_num(8)];
        let mut s = spec(&r, &m);
        s.damping_ratio_cap = Ratio::from_num(0.5);
        let model = Model::new(&s).unwrap();
        // ζ = c / (2 sqrt(m_eff)): m_eff(1, 1) = 0.5, m_eff(1, 8) = 8/9.
        for (got, m_eff) in [
            (model.coef_pair[0][0], 0.5f64),
            (model.coef_pair[0][1], 8.0 / 9.0),
        ] {
            let zeta = Ratio::from_bits(got).to_num::<f64>() / (2.0 * m_eff.sqrt());
            assert!((zeta - 0.5).abs() < 1e-6, "zeta {zeta}");
        }
        assert_eq!(model.coef_pair[0][1], model.coef_pair[1][0]);
    }

    #[test]
    fn narrow_box_is_refused() {
        let r = [Length::from_num(0.5)];
        let m = [Ratio::ONE];
        let mut s = spec(&r, &m);
        s.box_x = Length::from_num(2);
        assert!(matches!(
            Model::new(&s),
            Err(Error::InvalidParameter { name: "box", .. })
        ));
    }
}
