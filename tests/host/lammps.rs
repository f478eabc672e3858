//! LAMMPS data files: export then import gives back the exact fixed-point state, the CLI
//! starts a packing from a file and records which one, and bad files are named by line.

use crate::support::paper_packing;
use polypack_host::io::lammps::{data_file, load_state, parse_data};
use polypack_host::setup::packing::Numerics;
use polypack_host::setup::physics::Physics;
use std::path::Path;

#[test]
fn export_then_import_is_exact() {
    let num = Numerics::default();
    let mut p = paper_packing(&Physics::default(), 3.0, 200, 4, &num).expect("setup");
    p.sim.run(3000).expect("steps");
    let text = data_file(&p);
    let data = parse_data(&text, Path::new("x.data")).expect("parse");
    assert_eq!(data.atoms.len(), 200);
    // A fresh packing of the same scene, with another seed: every bit comes from the file.
    let mut q = paper_packing(&Physics::default(), 3.0, 200, 9, &num).expect("setup");
    load_state(&mut q, &data, Path::new("x.data")).expect("load");
    assert_eq!(q.sim.positions, p.sim.positions);
    assert_eq!(q.sim.velocities, p.sim.velocities);
    assert_eq!(q.sim.wall.z, p.sim.wall.z);
    assert_eq!(q.sim.classes, p.sim.classes);
    assert_eq!(q.spec, p.spec);
    assert_eq!(q.counts, p.counts);
    // And it steps on identically (a data file has no wall velocity: give it the same).
    q.sim.wall.vz = p.sim.wall.vz;
    p.sim.run(500).expect("steps");
    q.sim.run(500).expect("steps");
    assert_eq!(
        q.sim.positions, p.sim.positions,
        "stepping diverged after import"
    );
}

#[test]
fn bad_data_files_are_named_by_line() {
    let f = Path::new("in.data");
    let good = "title\n\n2 atoms\n0 4e-3 xlo xhi\n0 4e-3 ylo yhi\n0 4e-3 zlo zhi\n\nAtoms # sphere\n\n1 1 1.25e-3 2500 1e-3 1e-3 1e-3\n2 1 1.25e-3 2500 3e-3 1e-3 1e-3\n";
    assert!(parse_data(good, f).is_ok());
    let e = parse_data(
        &good.replace("2 1 1.25e-3 2500 3e-3", "2 1 abc 2500 3e-3"),
        f,
    )
    .unwrap_err()
    .0;
    assert!(e.contains("in.data line 11") && e.contains("`abc`"), "{e}");
    let e = parse_data(&good.replace("2 atoms", "3 atoms"), f)
        .unwrap_err()
        .0;
    assert!(
        e.contains("header says 3 atoms") && e.contains("has 2"),
        "{e}"
    );
    let e = parse_data(&good.replace("Atoms # sphere", "Atoms # atomic"), f)
        .unwrap_err()
        .0;
    assert!(e.contains("atom_style sphere"), "{e}");
    // A diameter that is no class of the scene.
    let mut p = paper_packing(&Physics::default(), 1.0, 2, 1, &Numerics::default()).expect("setup");
    let data = parse_data(&good.replace("2 1 1.25e-3", "2 1 1.0e-3"), f).unwrap();
    let e = load_state(&mut p, &data, f).unwrap_err().0;
    assert!(e.contains("atom 2 has diameter 1e-3 m"), "{e}");
}
