//! Bad LAMMPS data files given to `--init`: every column is used or checked; what cannot be
//! represented is refused with the line and exit code 2, and nothing on disk changes.

use super::{finished_copy, refused, scratch};
use std::fs;

/// Replaces field `k` of the line of atom 1 in `text`.
fn atom_field(text: &str, k: usize, value: &str) -> String {
    text.lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            if f.len() == 7 && f[0] == "1" && f[1] == "1" {
                let mut f = f.clone();
                f[k] = value;
                f.join(" ")
            } else {
                l.to_string()
            }
        })
        .map(|l| l + "\n")
        .collect()
}

#[test]
fn bad_lammps_files_are_refused_naming_the_line() {
    let dir = finished_copy("lammps-files");
    let data = scratch("lammps-files-input").with_extension("data");
    let d = data.to_str().expect("utf-8");
    super::export(&dir, &data);
    let good = fs::read_to_string(&data).expect("exported");
    let first_velocity = good
        .lines()
        .find(|l| l.starts_with("1 ") && l.split_whitespace().count() == 7 && l.ends_with(" 0 0 0"))
        .expect("a velocity line")
        .to_string();
    let cases: Vec<(String, &str)> = vec![
        (atom_field(&good, 3, "1000"), "atom 1 has density 1e3 kg/m^3; the configuration's particles all have 2.5e3 kg/m^3 (--density)"),
        (atom_field(&good, 3, "0"), "line 12: density `0` must be > 0"),
        (atom_field(&good, 3, "-2500"), "line 12: density `-2500` must be > 0"),
        (atom_field(&good, 2, "0"), "line 12: diameter `0` must be > 0"),
        (atom_field(&good, 2, "1e-3"), "atom 1 has diameter 1e-3 m; the classes of alpha 2 are"),
        (atom_field(&good, 2, "nan"), "line 12: `nan` is not a finite number"),
        (atom_field(&good, 0, "0"), "line 12: `0` is not an atom id (a positive integer)"),
        (atom_field(&good, 0, "2"), "atom id 2 appears twice"),
        (atom_field(&good, 1, "0"), "line 12: `0` is not an atom type (a positive integer)"),
        (atom_field(&good, 1, "x"), "line 12: `x` is not an atom type"),
        (atom_field(&good, 6, "-1e-3"), "atom 1 lies at z = -1e-3 m, outside the walls"),
        (atom_field(&good, 6, "1"), "atom 1 lies at z = 1e0 m, outside the walls"),
        (atom_field(&good, 4, "inf"), "line 12: `inf` is not a finite number"),
        (good.replace("zlo zhi\n", "zlo zhi\n0 0 0 xy xz yz\n"), "line 9: a triclinic box (xy xz yz) cannot be represented"),
        (good.replace("30 atoms", "31 atoms"), "the header says 31 atoms, the Atoms section has 30"),
        (good.replace("30 atoms", "99999999999999 atoms"), "line 3: 99999999999999 atoms: at most 134217728 particles"),
        (good.replace("30 atoms", "many atoms"), "line 3: `many` is not an atom count"),
        (good.replace("Atoms # sphere", "Atoms # atomic"), "only atom_style sphere is read"),
        (good.replace(" xlo xhi", " xlo_ xhi_"), "no `xlo xhi` line"),
        (good.replace("0 2.69018749999986543e-3 ylo yhi", "0 2.5e-3 ylo yhi"), "polypack's cells are square in x–y"),
        (good.replace("0 2.69018749999986543e-3 xlo xhi", "1 1 xlo xhi"), "the box is empty along x"),
        (good.replace(&first_velocity, &format!("{first_velocity} 7")), "8 fields: a velocity line is id vx vy vz [wx wy wz]"),
        (good.replace(&first_velocity, &first_velocity.replacen("1 ", "99 ", 1)), "velocity of atom 99, which is not in Atoms"),
        (good.replace(&first_velocity, &first_velocity.replace(" 0 0 0", " 0 x 0")), "`x` is not a finite number"),
        (atom_field(&good, 6, "1.2e-3 0 0 1"), "image flag `1` in z: z has walls and must be 0"),
        (atom_field(&good, 6, "1.2e-3 0 a 0"), "image flag `a` is not an integer"),
        ("\u{0}\u{1}binary".to_string(), "no `N atoms` line in the header"),
    ];
    for (text, message) in &cases {
        fs::write(&data, text).expect("write");
        refused(
            &dir,
            &["run", "--alpha", "2", "--force", "--init", d],
            true,
            2,
            message,
        );
    }
    let _ = fs::remove_file(&data);
}
