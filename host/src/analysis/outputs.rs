//! Turns a finished packing into its structure and its files (the output contract of docs/output-format.md).

use crate::analysis::profiles::{
    phi_profile, radial_distribution, Centres, PROFILE_BIN, RDF_BIN, RDF_RANGE_DMAX,
};
use crate::analysis::snapshots::{lammps_dump, vtk, xyz, Chain};
use crate::analysis::structure::{analyse, Cell, Link, Structure};
use crate::analysis::summary::SummaryRow;
use crate::io::{atomic, npz};
use crate::setup::packing::Packing;
use polypack_core::hash::state_hash;
use polypack_core::ContactPartner;
use std::io;
use std::path::Path;

/// A finished packing's outputs that are not committed with it (the bulky ones, and those
/// newer than some committed packings): a rerun writes them again from the final checkpoint
/// when any is missing.
pub const REGENERATED: &[&str] = &[
    "particles.csv",
    "contacts.csv",
    "phi_profile.csv",
    "rdf.csv",
    "snapshot.xyz",
    "snapshot.vtk",
    "snapshot.dump",
    "packing.npz",
    "size_classes.csv",
];

/// Bulk window margin next to each wall, in units of `d_max` (at most a quarter of the cell
/// height, so small cells keep a window).
pub const BULK_MARGIN_DMAX: f64 = 3.0;

/// Header of `connectivity.csv` and `connectivity_bulk.csv`, per packing and per sweep.
pub const CONNECTIVITY_HEADER: &[&str] = &["alpha", "seed", "c", "count", "fraction"];

/// Header of `connectivity_by_size.csv`, per packing and per sweep.
pub const BY_SIZE_HEADER: &[&str] = &["alpha", "seed", "class", "d_r", "c", "count", "fraction"];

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

    let contacts: Vec<usize> = census
        .pair_counts
        .iter()
        .zip(&census.wall_counts)
        .map(|(a, b)| *a as usize + *b as usize)
        .collect();
    write_particles(p, dir, &class, &diameter, &contacts)?;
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

    atomic::write(
        &dir.join("snapshot.dump"),
        lammps_dump(p, &diameter, &class, &contacts).as_bytes(),
    )?;
    write_profiles(p, dir, &z, &diameter, s.bulk_window, d_max)?;
    let arrays = npz_arrays(p, &diameter, &class, &contacts, &chains, newtons, hash);
    atomic::write(&dir.join("packing.npz"), &npz::archive(&arrays)?)?;
    write_connectivity(p, dir, s)?;
    write_size_classes(p, dir)?;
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
    contacts: &[usize],
) -> io::Result<()> {
    let n = p.sim.len();
    let mut rows = Vec::with_capacity(n);
    for (i, &c) in contacts.iter().enumerate() {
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

/// `size_classes.csv`: each class's diameter (in `d_min` and in metres), its particles and
/// its share of the solid volume, as the packing holds them.
fn write_size_classes(p: &Packing, dir: &Path) -> io::Result<()> {
    let volume: Vec<f64> = p
        .counts
        .iter()
        .enumerate()
        .map(|(c, &n)| n as f64 * p.diameter(c).powi(3))
        .collect();
    let total: f64 = volume.iter().sum();
    let rows: Vec<Vec<String>> = p
        .counts
        .iter()
        .enumerate()
        .map(|(c, &n)| {
            vec![
                c.to_string(),
                format!("{}", p.diameter(c)),
                format!("{:e}", p.diameter(c) * p.reduced.d_min),
                n.to_string(),
                format!("{:.6}", volume[c] / total),
            ]
        })
        .collect();
    atomic::write_csv(
        &dir.join("size_classes.csv"),
        &[
            "class",
            "diameter_dmin",
            "diameter_m",
            "count",
            "volume_fraction",
        ],
        &rows,
    )
}

/// `phi_profile.csv` (Φ(z) between the walls) and `rdf.csv` (g(r) of the bulk window's
/// centres), lengths in `d_min`.
fn write_profiles(
    p: &Packing,
    dir: &Path,
    z: &[f64],
    diameter: &[f64],
    window: (f64, f64),
    d_max: f64,
) -> io::Result<()> {
    let height = p.sim.wall.z.to_num::<f64>();
    let area = p.box_len[0] * p.box_len[1];
    let rows: Vec<Vec<String>> = phi_profile(z, diameter, area, height, PROFILE_BIN)
        .iter()
        .map(|s| {
            [s.lo, s.hi, height - s.hi, height - s.lo, s.phi]
                .iter()
                .map(|v| format!("{v:.6}"))
                .collect()
        })
        .collect();
    atomic::write_csv(
        &dir.join("phi_profile.csv"),
        &["z_lo", "z_hi", "from_top_lo", "from_top_hi", "phi"],
        &rows,
    )?;
    let positions = p.positions_f64(1.0);
    // Every shell inside the cell: no farther than the window is from each wall.
    let margin = window.0.min(height - window.1);
    let r_max = (RDF_RANGE_DMAX * d_max)
        .min(margin)
        .min(0.5 * p.box_len[0].min(p.box_len[1]));
    let centres = Centres {
        positions: &positions,
        box_len: p.box_len,
    };
    let rows: Vec<Vec<String>> = radial_distribution(&centres, window, r_max, RDF_BIN)
        .iter()
        .map(|s| {
            vec![
                format!("{:.4}", s.lo),
                format!("{:.4}", s.hi),
                format!("{:.6}", s.g),
            ]
        })
        .collect();
    atomic::write_csv(&dir.join("rdf.csv"), &["r_lo", "r_hi", "g"], &rows)
}

/// The arrays of `packing.npz`, in SI units (the analysis tools' own), with the units and
/// the contact encoding said inside it.
fn npz_arrays(
    p: &Packing,
    diameter: &[f64],
    class: &[usize],
    contacts: &[usize],
    chains: &[Chain],
    newtons: f64,
    hash: u64,
) -> Vec<npz::Array> {
    let n = p.sim.len();
    let m = p.reduced.d_min;
    let positions: Vec<f64> = p.positions_f64(m).into_iter().flatten().collect();
    let radii: Vec<f64> = diameter.iter().map(|d| d / 2.0 * m).collect();
    let pairs: Vec<i64> = chains
        .iter()
        .flat_map(|c| {
            let j = match c.partner {
                ContactPartner::Particle(j) => j as i64,
                ContactPartner::BottomWall => -1,
                ContactPartner::TopWall => -2,
            };
            [c.i as i64, j]
        })
        .collect();
    let k = chains.len();
    vec![
        npz::Array::text(
            "units",
            "lengths in m, forces in N; pairs: (i, j) with j = -1 the bottom wall, -2 the top wall",
        ),
        npz::Array::f64("positions", &[n, 3], &positions),
        npz::Array::f64("radii", &[n], &radii),
        npz::Array::i64(
            "class",
            &[n],
            &class.iter().map(|&c| c as i64).collect::<Vec<_>>(),
        ),
        npz::Array::i64(
            "contact_number",
            &[n],
            &contacts.iter().map(|&c| c as i64).collect::<Vec<_>>(),
        ),
        npz::Array::f64(
            "class_diameters",
            &[p.counts.len()],
            &p.reduced
                .diameters
                .iter()
                .map(|d| d * m)
                .collect::<Vec<_>>(),
        ),
        npz::Array::f64(
            "box",
            &[3],
            &[
                p.box_len[0] * m,
                p.box_len[1] * m,
                p.sim.wall.z.to_num::<f64>() * m,
            ],
        ),
        npz::Array::bool("periodic", &[3], &[true, true, false]),
        npz::Array::f64("d_min", &[], &[m]),
        npz::Array::f64("alpha", &[], &[p.alpha]),
        npz::Array::i64("seed", &[], &[p.seed as i64]),
        npz::Array::text("state_hash", &format!("{hash:016x}")),
        npz::Array::i64("pairs", &[k, 2], &pairs),
        npz::Array::f64(
            "overlap",
            &[k],
            &chains.iter().map(|c| c.overlap * m).collect::<Vec<_>>(),
        ),
        npz::Array::f64(
            "normal_force",
            &[k],
            &chains
                .iter()
                .map(|c| c.overlap * newtons)
                .collect::<Vec<_>>(),
        ),
    ]
}
