//! LAMMPS data files (`atom_style sphere`, SI units) of a packing's current state, so the
//! same scene can be run by LAMMPS side by side or analysed with LAMMPS tools.

use crate::engine::simulation::Simulation;
use crate::error::InputError;
use crate::setup::packing::Packing;
use polypack_core::{Force, Length, Ratio, Speed, TopWall};
use std::fmt::Write as _;

/// The packing as a LAMMPS data file: box periodic in x and y from 0 to L, z from 0 to the
/// top wall; one atom type; per atom `id type diameter density x y z` (m, kg/m³), then the
/// velocities (m/s). Values carry 17 significant digits, so a reader gets the f64 of each
/// fixed-point value back exactly.
pub fn data_file(p: &Packing) -> String {
    let d_min = p.reduced.d_min;
    let speed = d_min / p.reduced.time;
    let density = p.reduced.m_min / (std::f64::consts::PI / 6.0 * d_min * d_min * d_min);
    let top = p.sim.wall.z.to_num::<f64>() * d_min;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "LAMMPS data file from polypack: alpha {} seed {} (SI units)\n",
        p.alpha, p.seed
    );
    let _ = writeln!(s, "{} atoms\n1 atom types\n", p.sim.len());
    let _ = writeln!(s, "0 {:.17e} xlo xhi", p.box_len[0] * d_min);
    let _ = writeln!(s, "0 {:.17e} ylo yhi", p.box_len[1] * d_min);
    let _ = writeln!(s, "0 {top:.17e} zlo zhi\n");
    let _ = writeln!(s, "Atoms # sphere\n");
    for (i, x) in p.sim.positions.iter().enumerate() {
        let d = p.diameter(p.sim.class_of(i)) * d_min;
        let _ = writeln!(
            s,
            "{} 1 {d:.17e} {density:.17e} {:.17e} {:.17e} {:.17e}",
            i + 1,
            x[0].to_num::<f64>() * d_min,
            x[1].to_num::<f64>() * d_min,
            x[2].to_num::<f64>() * d_min
        );
    }
    let _ = writeln!(s, "\nVelocities\n");
    for (i, v) in p.sim.velocities.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} {:.17e} {:.17e} {:.17e} 0 0 0",
            i + 1,
            v[0].to_num::<f64>() * speed,
            v[1].to_num::<f64>() * speed,
            v[2].to_num::<f64>() * speed
        );
    }
    s
}

/// An atom of a LAMMPS data file (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    /// Atom ID (positive, as LAMMPS numbers them).
    pub id: u64,
    /// Diameter, m.
    pub diameter: f64,
    /// Density, kg/m³.
    pub density: f64,
    /// Centre, m.
    pub x: [f64; 3],
    /// Velocity, m/s (zero when the file has no Velocities section).
    pub v: [f64; 3],
}

/// The parts of a LAMMPS data file (atom_style sphere) a packing needs.
#[derive(Debug, Clone, PartialEq)]
pub struct DataFile {
    /// `(lo, hi)` along x, y, z, m.
    pub bounds: [(f64, f64); 3],
    /// Atoms in ID order.
    pub atoms: Vec<Atom>,
}

/// Reads a LAMMPS data file as `write_data` writes it for atom_style sphere: the header's
/// atom count and box bounds, `Atoms # sphere` lines `id type diameter density x y z [ix iy
/// iz]`, and optional `Velocities` lines `id vx vy vz [wx wy wz]`. Every field is checked:
/// ids and types positive integers, diameters and densities positive, coordinates finite,
/// image flags integers (0 in z, which has walls); a triclinic box (`xy xz yz`) cannot be
/// represented and is refused. Errors name the line.
pub fn parse_data(text: &str, file: &std::path::Path) -> Result<DataFile, InputError> {
    let at =
        |line: usize, msg: String| InputError(format!("{} line {line}: {msg}", file.display()));
    let num = |line: usize, s: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| at(line, format!("`{s}` is not a finite number")))
    };
    let mut count = None;
    let mut bounds = [None; 3];
    let mut atoms: Vec<Atom> = Vec::new();
    let mut velocities: Vec<(u64, [f64; 3], usize)> = Vec::new();
    let mut section = "";
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        if k == 0 {
            continue; // the title line
        }
        let content = raw.split('#').next().unwrap_or("").trim();
        let head = raw.trim();
        if head.starts_with("Atoms") {
            if head.contains('#') && !head.contains("sphere") {
                return Err(at(
                    line,
                    format!("`{head}`: only atom_style sphere is read"),
                ));
            }
            section = "atoms";
            continue;
        }
        if ["Velocities", "Masses", "Bonds", "Pair Coeffs"]
            .iter()
            .any(|s| head.starts_with(s))
        {
            section = if head.starts_with("Velocities") {
                "velocities"
            } else {
                "other"
            };
            continue;
        }
        if content.is_empty() {
            continue;
        }
        let f: Vec<&str> = content.split_whitespace().collect();
        let positive = |line: usize, s: &str, what: &str| {
            s.parse::<u64>()
                .ok()
                .filter(|&v| v >= 1)
                .ok_or_else(|| at(line, format!("`{s}` is not an {what} (a positive integer)")))
        };
        match section {
            "" => {
                if f.len() == 2 && f[1] == "atoms" {
                    let n = f[0]
                        .parse::<usize>()
                        .map_err(|_| at(line, format!("`{}` is not an atom count", f[0])))?;
                    if n > crate::setup::limits::MAX_PARTICLES {
                        return Err(at(
                            line,
                            format!(
                                "{n} atoms: at most {} particles",
                                crate::setup::limits::MAX_PARTICLES
                            ),
                        ));
                    }
                    count = Some(n);
                } else if f.len() == 6 && f[3..] == ["xy", "xz", "yz"] {
                    return Err(at(
                        line,
                        "a triclinic box (xy xz yz) cannot be represented: polypack's cell is orthogonal".into(),
                    ));
                } else if f.len() == 4 && f[3].ends_with("hi") {
                    let axis = ["xhi", "yhi", "zhi"].iter().position(|a| *a == f[3]);
                    if let Some(a) = axis {
                        bounds[a] = Some((num(line, f[0])?, num(line, f[1])?));
                    }
                }
            }
            "atoms" => {
                if f.len() != 7 && f.len() != 10 {
                    return Err(at(
                        line,
                        format!("{} fields: atom_style sphere has id type diameter density x y z [ix iy iz]", f.len()),
                    ));
                }
                let id = positive(line, f[0], "atom id")?;
                positive(line, f[1], "atom type")?;
                let [diameter, density] =
                    [(f[2], "diameter"), (f[3], "density")].map(|(s, what)| {
                        num(line, s).and_then(|v| {
                            if v > 0.0 {
                                Ok(v)
                            } else {
                                Err(at(line, format!("{what} `{s}` must be > 0")))
                            }
                        })
                    });
                let x = [num(line, f[4])?, num(line, f[5])?, num(line, f[6])?];
                // Image flags only say how often an atom crossed the periodic seams: positions
                // inside the box are all a packing needs, but z has walls, not a seam.
                for flag in f.iter().skip(7) {
                    if flag.parse::<i64>().is_err() {
                        return Err(at(line, format!("image flag `{flag}` is not an integer")));
                    }
                }
                if f.len() == 10 && f[9] != "0" {
                    return Err(at(
                        line,
                        format!("image flag `{}` in z: z has walls and must be 0", f[9]),
                    ));
                }
                atoms.push(Atom {
                    id,
                    diameter: diameter?,
                    density: density?,
                    x,
                    v: [0.0; 3],
                });
            }
            "velocities" => {
                if f.len() != 4 && f.len() != 7 {
                    return Err(at(
                        line,
                        format!(
                            "{} fields: a velocity line is id vx vy vz [wx wy wz]",
                            f.len()
                        ),
                    ));
                }
                let id = positive(line, f[0], "atom id")?;
                // Frictionless spheres do not rotate: angular velocities must only be numbers.
                for w in f.iter().skip(4) {
                    num(line, w)?;
                }
                velocities.push((
                    id,
                    [num(line, f[1])?, num(line, f[2])?, num(line, f[3])?],
                    line,
                ));
            }
            _ => {}
        }
    }
    let whole = |msg: String| InputError(format!("{}: {msg}", file.display()));
    let count = count.ok_or_else(|| whole("no `N atoms` line in the header".into()))?;
    if atoms.len() != count {
        return Err(whole(format!(
            "the header says {count} atoms, the Atoms section has {}",
            atoms.len()
        )));
    }
    let b = |a: usize| {
        bounds[a].ok_or_else(|| {
            whole(format!(
                "no `{}lo {}hi` line",
                ["x", "y", "z"][a],
                ["x", "y", "z"][a]
            ))
        })
    };
    let bounds = [b(0)?, b(1)?, b(2)?];
    for (a, (lo, hi)) in bounds.iter().enumerate() {
        if hi <= lo {
            return Err(whole(format!(
                "the box is empty along {}: {lo:e} to {hi:e}",
                ["x", "y", "z"][a]
            )));
        }
    }
    atoms.sort_by_key(|a| a.id);
    if let Some(w) = atoms.windows(2).find(|w| w[0].id == w[1].id) {
        return Err(whole(format!("atom id {} appears twice", w[0].id)));
    }
    for (id, v, line) in velocities {
        let k = atoms.binary_search_by_key(&id, |a| a.id).map_err(|_| {
            at(
                line,
                format!("velocity of atom {id}, which is not in Atoms"),
            )
        })?;
        atoms[k].v = v;
    }
    Ok(DataFile { bounds, atoms })
}

/// Replaces the state of `p` (set up for the same α, physics and numerics) with the atoms of
/// `data`: the box side, every position and velocity, and the top wall at `zhi`. Each atom's
/// diameter must be one of the packing's class diameters; the box must be square in x–y.
pub fn load_state(
    p: &mut Packing,
    data: &DataFile,
    file: &std::path::Path,
) -> Result<(), InputError> {
    let err = |msg: String| InputError(format!("--init {}: {msg}", file.display()));
    let r = &p.reduced;
    let (d_min, speed) = (r.d_min, r.d_min / r.time);
    let [(x0, x1), (y0, y1), (z0, z1)] = data.bounds;
    let side = (x1 - x0) / d_min;
    if ((y1 - y0) - (x1 - x0)).abs() > 1e-9 * (x1 - x0) {
        return Err(err(format!(
            "the box is {:e} m × {:e} m: polypack's cells are square in x–y",
            x1 - x0,
            y1 - y0
        )));
    }
    let diameters = &r.diameters;
    let density = r.m_min / (std::f64::consts::PI / 6.0 * d_min * d_min * d_min);
    let mut classes = Vec::with_capacity(data.atoms.len());
    for a in &data.atoms {
        if (a.density - density).abs() > 1e-9 * density {
            return Err(err(format!(
                "atom {} has density {:e} kg/m^3; the configuration's particles all have {:e} kg/m^3 (--density)",
                a.id, a.density, density
            )));
        }
        if !(z0..=z1).contains(&a.x[2]) {
            return Err(err(format!(
                "atom {} lies at z = {:e} m, outside the walls at zlo {z0:e} and zhi {z1:e}",
                a.id, a.x[2]
            )));
        }
        let d = a.diameter / d_min;
        let c = diameters
            .iter()
            .position(|&dc| (dc - d).abs() <= 1e-6 * dc)
            .ok_or_else(|| {
                let allowed: Vec<String> = diameters
                    .iter()
                    .map(|dc| format!("{:e}", dc * d_min))
                    .collect();
                err(format!(
                    "atom {} has diameter {:e} m; the classes of alpha {} are {} m",
                    a.id,
                    a.diameter,
                    p.alpha,
                    allowed.join(", ")
                ))
            })?;
        classes.push(c as u8);
    }
    let fx = |v: f64, what: &str| {
        Length::checked_from_num(v)
            .ok_or_else(|| err(format!("{what} = {v:e} d_min is out of range")))
    };
    let side_fx = fx(side, "box side")?;
    let l = side_fx.to_bits();
    let mut positions = Vec::with_capacity(classes.len());
    for a in &data.atoms {
        let x = fx((a.x[0] - x0) / d_min, "x")?.to_bits().rem_euclid(l);
        let y = fx((a.x[1] - y0) / d_min, "y")?.to_bits().rem_euclid(l);
        let z = fx((a.x[2] - z0) / d_min, "z")?;
        positions.push([Length::from_bits(x), Length::from_bits(y), z]);
    }
    let mut counts = vec![0usize; diameters.len()];
    for &c in &classes {
        counts[c as usize] += 1;
    }
    let old_mass: f64 = p
        .counts
        .iter()
        .zip(&p.masses)
        .map(|(c, m)| *c as f64 * m)
        .sum();
    let new_mass: f64 = counts
        .iter()
        .zip(&p.masses)
        .map(|(c, m)| *c as f64 * m)
        .sum();
    let wall_mass = p.wall_mass * new_mass / old_mass;
    let mut spec = p.spec.clone();
    spec.side = side_fx;
    spec.wall_load = Force::checked_from_num(r.stress * side * side)
        .ok_or_else(|| err("the load on so large a box is out of range".into()))?;
    spec.wall_mass = Ratio::checked_from_num(wall_mass)
        .ok_or_else(|| err("the wall mass is out of range".into()))?;
    let model = spec
        .model()
        .map_err(|e| err(format!("invalid scene: {e}")))?;
    let wall = TopWall {
        z: fx((z1 - z0) / d_min, "top wall z")?,
        vz: Speed::ZERO,
    };
    if counts.iter().filter(|&&c| c > 0).count() <= 1 && diameters.len() == 1 {
        classes.clear();
    }
    let mut sim = Simulation::new(model, classes, positions, wall);
    for (v, a) in sim.velocities.iter_mut().zip(&data.atoms) {
        for k in 0..3 {
            v[k] = Speed::checked_from_num(a.v[k] / speed).ok_or_else(|| {
                err(format!(
                    "atom {}: speed {:e} m/s is out of range",
                    a.id, a.v[k]
                ))
            })?;
        }
    }
    sim.set_threads(p.sim.threads());
    p.particle_volume = counts
        .iter()
        .zip(diameters)
        .map(|(c, d)| *c as f64 * std::f64::consts::PI / 6.0 * d * d * d)
        .sum();
    p.sim = sim;
    p.counts = counts;
    p.wall_mass = wall_mass;
    p.box_len = [side_fx.to_num::<f64>(); 2];
    p.spec = spec;
    Ok(())
}
