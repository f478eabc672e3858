//! Bad configuration files (`--config`): refused with the file, the line and what is wrong;
//! TOML's own forms are read as TOML means them.

use super::{finished_copy, refused, run_tiny, scratch};
use std::fs;

const CASES: &[(&str, &str)] = &[
    (
        "alpha = 2\n[numerics]\ndt = 0.1\n",
        "line 3: unknown key `dt` in [numerics] (allowed: dt_factor, skin",
    ),
    ("[physic]\nkn = 1\n", "line 1: unknown section [physic] (allowed: [physics], [numerics], [stop], [relax], [sizes])"),
    ("[sizes]\nsource = \"x\"\n", "line 1: [sizes] needs `diameters`, an array of numbers"),
    (
        "[sizes]\nsource = \"x\"\ndiameters = [1.0, 2.0]\nvolume_fractions = [0.5, 0.2]\ncumulative_error = 0\nsauter_error = 0\nleft_out = 0\n",
        "[sizes] of x: the volume fractions must be > 0 and sum to 1 (they sum to 0.7)",
    ),
    (
        "[sizes]\nsource = \"x\"\ndiameters = [2.0, 1.0]\nvolume_fractions = [0.5, 0.5]\ncumulative_error = 0\nsauter_error = 0\nleft_out = 0\n",
        "[sizes] of x: the diameters must start at 1 (d_min) and not decrease",
    ),
    (
        "version = \"0.1.0\"\nparticles = 40\n",
        "contact_law = 1 is not allowed: this build computes contact law 3 only",
    ),
    ("[sizes]\nshape = 1\n", "unknown key `shape` in [sizes] (allowed: source, diameters"),
    ("frobnicate = 1\n", "line 1: unknown key `frobnicate` at the top level (allowed: alpha, particles, seed, init_fnv, contact_law, version)"),
    ("seed = 1\nseed = 2\n", "line 2: duplicate key"),
    (
        "[stop]\nwindow = 3\n[stop]\nwindow = 4\n",
        "line 3: duplicate key",
    ),
    (
        "[stop]\nwindow = 2.5\n",
        "line 2: `window` = 2.5 is not a non-negative integer",
    ),
    (
        "seed = -1\n",
        "line 1: `seed` = -1 is not a non-negative integer",
    ),
    (
        "seed = 18446744073709551615\n",
        "line 1:",
    ),
    ("seed = 18446744073709551616\n", "line 1:"),
    (
        "alpha = \"2\"\n",
        "line 1: `alpha` = \"2\" is not a number",
    ),
    (
        "alpha = 2\nparticles = 3.5\n",
        "line 2: `particles` = 3.5 is not a non-negative integer",
    ),
    ("just text\n", "line 1:"),
    ("[physics\nkn = 1\n", "line 1:"),
    ("[physics]\nkn = nan\n", "--kn = NaN is not allowed"),
    ("[physics]\nkn = inf\n", "--kn = inf is not allowed"),
    ("[physics]\nkn = -1e6\n", "--kn = -1000000 is not allowed"),
    (
        "[numerics]\ndt_factor = 0.9\n",
        "--dt-factor = 0.9 is not allowed here",
    ),
    ("particles = 0\n", "--particles = 0"),
    (
        "init_fnv = 12345\n",
        "this configuration starts from an imported state (init_fnv)",
    ),
    ("physics = 3\n", "line 1: unknown key `physics` at the top level"),
    (
        "[relax]\nrelax = \"gradient\"\n",
        "line 2: `relax` = \"gradient\" is not allowed (allowed: \"fire\", \"damped\")",
    ),
    (
        "[relax]\nrelax = 1\n",
        "line 2: `relax` = 1 is not allowed (allowed: \"fire\", \"damped\")",
    ),
    ("[relax]\nfire_tol = -1\n", "--fire-tol = -1 is not allowed"),
    (
        "[stop]\nmax_steps = 1e9\n",
        "line 2: `max_steps` = 1000000000.0 is not a non-negative integer",
    ),
];

#[test]
fn bad_configuration_files_are_refused_naming_file_and_line() {
    let dir = finished_copy("config-files");
    let file = scratch("config-files-input").with_extension("toml");
    let f = file.to_str().expect("utf-8");
    for (text, message) in CASES {
        fs::write(&file, text).expect("write the file");
        let args = ["run", "--force", "--config", f];
        refused(&dir, &args, true, 2, message);
        if message.starts_with("line") {
            let named = format!("{f} {message}");
            refused(&dir, &args, true, 2, &named);
        }
    }
    let _ = fs::remove_file(&file);
}

/// `particles = 30_000`-style separators, integers for floats, and a seed above 2^53 are
/// read exactly: a packing's own config.toml reruns it to the same bits.
#[test]
fn toml_forms_and_large_seeds_rerun_a_packing_exactly() {
    let dir = scratch("config-forms");
    let seed = "9007199254740993"; // 2^53 + 1: no f64 holds it
    let first = run_tiny(&dir, seed, &[]);
    assert_eq!(first.code, 0, "{}", first.stderr);
    let record = fs::read_to_string(dir.join("alpha-2/config.toml")).expect("record");
    assert!(record.contains(&format!("seed = {seed}")), "{record}");
    let again = scratch("config-forms-again");
    let file = again.with_extension("toml");
    fs::write(
        &file,
        record
            .replace("particles = 30", "particles = 3_0")
            .replace("alpha = 2.0", "alpha = 2"),
    )
    .expect("write");
    let o = again.to_str().expect("utf-8");
    let r = super::host(&[
        "run",
        "--force",
        "--quiet",
        "--config",
        file.to_str().expect("utf-8"),
        "--out",
        o,
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(super::result_hash(&again), super::result_hash(&dir));
    let _ = fs::remove_file(&file);
}
