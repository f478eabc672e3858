//! LAMMPS data files (`atom_style sphere`, SI units) of a packing's current state, so the
//! same scene can be run by LAMMPS side by side or analysed with LAMMPS tools.

use crate::packing::Packing;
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
