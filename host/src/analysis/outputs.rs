//! Turns a finished packing into its structure and its files (the output contract of docs/output-format.md).

use crate::analysis::structure::{analyse, Cell, Link, Structure};
use crate::analysis::summary::SummaryRow;
use crate::io::atomic;
use crate::setup::packing::Packing;
use polypack_core::hash::state_hash;
use polypack_core::ContactPartner;
use std::fmt::Write as _;
use std::io;
use std::path::Path;

/// Bulk window margin next to each wall, in units of `d_max` (at most a quarter of the cell
/// height, so small cells keep a window).
pub const BULK_MARGIN_DMAX: f64 = 3.0;

/// Header of `connectivity.csv` and `connectivity_bulk.csv`, per packing and per sweep.
pub const CONNECTIVITY_HEADER: &[&str] = &["alpha", "seed", "c", "count", "fraction"];

/// Header of `connectivity_by_size.csv`, per packing and per sweep.
pub const BY_SIZE_HEADER: &[&str] = &["alpha", "seed", "class", "d_r", "c", "count", "fraction"];

/// A contact with everything the outputs need.
#[derive(Debug, Clone, Copy)]
struct Chain {
    i: usize,
    partner: ContactPartner,
    overlap: f64,
}

/// What a finished packing yields.
#[derive(Debug, Clone)]
pub struct Finished {
    /// The structure.
    pub structure: Structure,
    /// The summary row.
    pub row: SummaryRow,
    /// `δ_max / d_max`.
    pub max_overlap_ratio: f64,
    /// FNV-1a of the final state.
    pub hash: u64,
}

/// Analyses the packing and writes its directory (particles, contacts, snapshots, result).
pub fn finish(p: &mut Packing, dir: &Path, wall_seconds: f64) -> io::Result<Finished> {
    let census = p
        .sim
        .census()
        .map_err(|e| io::Error::other(e.to_string()))?;
    let n = p.sim.len();
    let class: Vec<usize> = (0..n).map(|i| p.sim.class_of(i)).collect();
    let diameter: Vec<f64> = class.iter().map(|&c| p.diameter(c)).collect();
    let z: Vec<f64> = p
        .sim
        .positions
        .iter()
        .map(|x| x[2].to_num::<f64>())
        .collect();
    let height = p.sim.wall.z.to_num::<f64>();
    let chains: Vec<Chain> = census
        .contacts
        .iter()
        .map(|c| Chain {
            i: c.i as usize,
            partner: c.partner,
            overlap: c.overlap.to_num::<f64>(),
        })
        .collect();
    let links: Vec<Link> = census.contacts.iter().map(Link::from).collect();
    let d_max = p.reduced.diameters.iter().copied().fold(1.0, f64::max);
    let cell = Cell {
        z: &z,
        diameter: &diameter,
        class: &class,
        classes: p.counts.len(),
        area: p.box_len[0] * p.box_len[1],
        height,
    };
    let structure = analyse(&cell, &links, (BULK_MARGIN_DMAX * d_max).min(0.25 * height));
    let max_overlap = chains.iter().map(|c| c.overlap).fold(0.0, f64::max);
    let max_overlap_ratio = max_overlap / d_max;
    let wall_force_ratio = p.wall_balance(&census.totals);
    let hash = state_hash(&p.sim.positions, &p.sim.velocities, &p.sim.wall);
    let sim_time = p.sim.steps as f64 * p.dt * p.reduced.time;
    let s = &structure;
    let row = SummaryRow {
        alpha: p.alpha,
        particles: n as u64,
        seed: p.seed,
        phi: s.phi,
        phi_bulk: s.phi_bulk,
        z: s.z,
        z_mech: s.z_mech,
        z_bulk: s.z_bulk,
        rattler_fraction: s.rattler_fraction,
        floating_fraction: s.floating_fraction,
        p_c: [s.pc(3), s.pc(4), s.pc(5), s.pc(6), s.pc(7)],
        z_mech_bulk: s.z_mech_bulk,
        floating_fraction_bulk: s.pc_bulk(0),
        p_c_bulk: [
            s.pc_bulk(3),
            s.pc_bulk(4),
            s.pc_bulk(5),
            s.pc_bulk(6),
            s.pc_bulk(7),
        ],
        steps: p.sim.steps,
        sim_time_s: sim_time,
        wall_time_s: wall_seconds,
        max_overlap_ratio,
        wall_force_ratio,
        bulk_lo: s.bulk_window.0,
        bulk_hi: s.bulk_window.1,
        state_hash: hash,
    };

    write_particles(p, dir, &class, &diameter, &census)?;
    // Contact forces in newtons: k_n δ, δ in d_min.
    let newtons = p.reduced.d_min * p.stiffness();
    write_contacts(dir, &chains, newtons)?;
    atomic::write(
        &dir.join("snapshot.xyz"),
        xyz(p, &diameter, &class).as_bytes(),
    )?;
    atomic::write(
        &dir.join("snapshot.vtk"),
        vtk(p, &diameter, &class, &chains, newtons).as_bytes(),
    )?;

    write_connectivity(p, dir, s)?;
    // Written last: its presence marks the packing as finished.
    SummaryRow::write(&dir.join("result.csv"), std::slice::from_ref(&row))?;
    Ok(Finished {
        structure,
        row,
        max_overlap_ratio,
        hash,
    })
}

/// `particles.csv`: every particle's class, diameter, position, velocity and contact number.
fn write_particles(
    p: &Packing,
    dir: &Path,
    class: &[usize],
    diameter: &[f64],
    census: &crate::engine::simulation::Census,
) -> io::Result<()> {
    let n = p.sim.len();
    let contacts = census
        .pair_counts
        .iter()
        .zip(&census.wall_counts)
        .map(|(a, b)| *a as usize + *b as usize);
    let mut rows = Vec::with_capacity(n);
    for (i, c) in contacts.enumerate() {
        let x = &p.sim.positions[i];
        let v = &p.sim.velocities[i];
        rows.push(vec![
            i.to_string(),
            class[i].to_string(),
            format!("{}", diameter[i]),
            format!("{}", x[0]),
            format!("{}", x[1]),
            format!("{}", x[2]),
            format!("{}", v[0]),
            format!("{}", v[1]),
            format!("{}", v[2]),
            c.to_string(),
        ]);
    }
    atomic::write_csv(
        &dir.join("particles.csv"),
        &[
            "id", "class", "d_r", "x", "y", "z", "vx", "vy", "vz", "contacts",
        ],
        &rows,
    )
}

/// `contacts.csv`: pairs and wall contacts with their overlap and normal force in newtons.
fn write_contacts(dir: &Path, chains: &[Chain], newtons: f64) -> io::Result<()> {
    let rows: Vec<Vec<String>> = chains
        .iter()
        .map(|c| {
            let (j, kind) = match c.partner {
                ContactPartner::Particle(j) => (j as i64, "particle"),
                ContactPartner::BottomWall => (-1, "bottom_wall"),
                ContactPartner::TopWall => (-2, "top_wall"),
            };
            vec![
                c.i.to_string(),
                j.to_string(),
                kind.into(),
                format!("{:e}", c.overlap),
                format!("{:e}", c.overlap * newtons),
            ]
        })
        .collect();
    atomic::write_csv(
        &dir.join("contacts.csv"),
        &["i", "j", "kind", "overlap", "normal_force_n"],
        &rows,
    )
}

/// The packing's connectivity tables: P(c) of the whole cell and of the bulk window, and
/// P(d_r, c).
fn write_connectivity(p: &Packing, dir: &Path, s: &Structure) -> io::Result<()> {
    let n = p.sim.len();
    for (name, counts) in [
        ("connectivity.csv", &s.pc_counts),
        ("connectivity_bulk.csv", &s.pc_counts_bulk),
    ] {
        let total = counts.iter().sum::<usize>().max(1) as f64;
        let rows: Vec<Vec<String>> = counts
            .iter()
            .enumerate()
            .map(|(c, &k)| {
                vec![
                    format!("{}", p.alpha),
                    p.seed.to_string(),
                    c.to_string(),
                    k.to_string(),
                    format!("{:.6}", k as f64 / total),
                ]
            })
            .collect();
        atomic::write_csv(&dir.join(name), CONNECTIVITY_HEADER, &rows)?;
    }
    let mut by = Vec::new();
    for (cl, counts) in s.pdc_counts.iter().enumerate() {
        for (c, &k) in counts.iter().enumerate() {
            by.push(vec![
                format!("{}", p.alpha),
                p.seed.to_string(),
                cl.to_string(),
                format!("{:.4}", p.diameter(cl)),
                c.to_string(),
                k.to_string(),
                format!("{:.6}", k as f64 / n as f64),
            ]);
        }
    }
    atomic::write_csv(&dir.join("connectivity_by_size.csv"), BY_SIZE_HEADER, &by)
}

/// Extended XYZ (OVITO reads it): positions in `d_min`, radius, class, contacts.
fn xyz(p: &Packing, diameter: &[f64], class: &[usize]) -> String {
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
fn vtk(p: &Packing, diameter: &[f64], class: &[usize], chains: &[Chain], newtons: f64) -> String {
    let n = p.sim.len();
    let pos: Vec<[f64; 3]> = p
        .sim
        .positions
        .iter()
        .map(|x| x.map(|c| c.to_num::<f64>()))
        .collect();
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
