//! A packing's snapshots for the viewers: extended XYZ (OVITO), legacy VTK polydata with force
//! chains (ParaView) and a LAMMPS `dump custom` text snapshot (OVITO, LPP, PyGran).

use crate::setup::packing::Packing;
use polypack_core::ContactPartner;
use std::fmt::Write as _;

/// A contact with everything the outputs need.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Chain {
    /// The particle.
    pub(crate) i: usize,
    /// The other body.
    pub(crate) partner: ContactPartner,
    /// Overlap, `d_min`.
    pub(crate) overlap: f64,
}

/// LAMMPS `dump custom` (`id type radius x y z contacts`), SI units as `host export-lammps`
/// writes them: ids from 1, type = class + 1, periodic x and y (`pp`), fixed walls in z
/// (`ff`), the step count as the timestep.
pub(crate) fn lammps_dump(
    p: &Packing,
    diameter: &[f64],
    class: &[usize],
    contacts: &[usize],
) -> String {
    let n = p.sim.len();
    let m = p.reduced.d_min;
    let mut s = String::with_capacity(100 * n);
    let _ = writeln!(s, "ITEM: TIMESTEP\n{}", p.sim.steps);
    let _ = writeln!(s, "ITEM: NUMBER OF ATOMS\n{n}");
    let _ = writeln!(
        s,
        "ITEM: BOX BOUNDS pp pp ff\n0 {:e}\n0 {:e}\n0 {:e}",
        p.box_len[0] * m,
        p.box_len[1] * m,
        p.sim.wall.z.to_num::<f64>() * m
    );
    let _ = writeln!(s, "ITEM: ATOMS id type radius x y z contacts");
    for (i, x) in p.positions_f64(m).into_iter().enumerate() {
        let _ = writeln!(
            s,
            "{} {} {:e} {:e} {:e} {:e} {}",
            i + 1,
            class[i] + 1,
            diameter[i] / 2.0 * m,
            x[0],
            x[1],
            x[2],
            contacts[i]
        );
    }
    s
}

/// Extended XYZ (OVITO reads it): positions in `d_min`, radius, class, contacts.
pub(crate) fn xyz(p: &Packing, diameter: &[f64], class: &[usize]) -> String {
    let n = p.sim.len();
    let mut s = String::with_capacity(80 * n);
    let _ = writeln!(s, "{n}");
    let _ = writeln!(
        s,
        "Lattice=\"{} 0 0 0 {} 0 0 0 {}\" Properties=species:S:1:pos:R:3:radius:R:1:class:I:1 pbc=\"T T F\" unit=d_min d_min_m={:e}",
        p.box_len[0],
        p.box_len[1],
        p.sim.wall.z.to_num::<f64>(),
        p.reduced.d_min
    );
    for i in 0..n {
        let x = &p.sim.positions[i];
        let _ = writeln!(
            s,
            "P {} {} {} {} {}",
            x[0],
            x[1],
            x[2],
            diameter[i] / 2.0,
            class[i]
        );
    }
    s
}

/// Legacy VTK polydata (ParaView reads it): particles as vertices with radius and class, force
/// chains as lines between centres (to the periodic image across a seam) with the force.
pub(crate) fn vtk(
    p: &Packing,
    diameter: &[f64],
    class: &[usize],
    chains: &[Chain],
    newtons: f64,
) -> String {
    let n = p.sim.len();
    let pos = p.positions_f64(1.0);
    let mut points = pos.clone();
    let mut lines = Vec::new();
    for c in chains {
        if let ContactPartner::Particle(j) = c.partner {
            let (a, b) = (pos[c.i], pos[j as usize]);
            let mut end = b;
            for k in 0..2 {
                let l = p.box_len[k];
                let d = b[k] - a[k];
                if d > l / 2.0 {
                    end[k] -= l;
                } else if d < -l / 2.0 {
                    end[k] += l;
                }
            }
            let e = if end == b {
                j as usize
            } else {
                points.push(end);
                points.len() - 1
            };
            lines.push((c.i, e, c.overlap * newtons));
        }
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# vtk DataFile Version 3.0\npolypack packing alpha {}\nASCII\nDATASET POLYDATA",
        p.alpha
    );
    let _ = writeln!(s, "POINTS {} double", points.len());
    for x in &points {
        let _ = writeln!(s, "{} {} {}", x[0], x[1], x[2]);
    }
    let _ = writeln!(s, "VERTICES {} {}", n, 2 * n);
    for i in 0..n {
        let _ = writeln!(s, "1 {i}");
    }
    let _ = writeln!(s, "LINES {} {}", lines.len(), 3 * lines.len());
    for (a, b, _) in &lines {
        let _ = writeln!(s, "2 {a} {b}");
    }
    let _ = writeln!(
        s,
        "POINT_DATA {}\nSCALARS radius double 1\nLOOKUP_TABLE default",
        points.len()
    );
    for k in 0..points.len() {
        let _ = writeln!(s, "{}", if k < n { diameter[k] / 2.0 } else { 0.0 });
    }
    let _ = writeln!(s, "SCALARS class int 1\nLOOKUP_TABLE default");
    for k in 0..points.len() {
        let _ = writeln!(s, "{}", if k < n { class[k] as i64 } else { -1 });
    }
    let _ = writeln!(
        s,
        "CELL_DATA {}\nSCALARS normal_force_n double 1\nLOOKUP_TABLE default",
        n + lines.len()
    );
    for _ in 0..n {
        let _ = writeln!(s, "0");
    }
    for (_, _, f) in &lines {
        let _ = writeln!(s, "{f:e}");
    }
    s
}
