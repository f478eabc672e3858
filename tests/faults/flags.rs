//! Bad flags against a directory holding a finished packing: refused with exit code 2 and a
//! message naming the value and what is allowed, before anything on disk is touched.

use super::{finished_copy, refused};

/// `(arguments, message)`: each is run with `--out` the finished packing's directory.
const CASES: &[(&[&str], &str)] = &[
    // A refused time step must not delete the finished packing it was pointed at.
    (&["run", "--alpha", "2", "--particles", "30", "--force", "--dt-factor", "0.5"], "--dt-factor = 0.5 is not allowed here: the time step exceeds this scene's stability bound"),
    (&["run", "--alpha", "2", "--particles", "30", "--force", "--dt-factor", "0.5"], "the largest stable --dt-factor is 0.1837"),
    (&["run", "--alpha", "0.5"], "alpha = 0.5 is not allowed"),
    (&["run", "--alpha", "65"], "alpha = 65 is not allowed"),
    (&["run", "--alpha", "NaN"], "alpha = NaN is not allowed"),
    (&["run", "--alpha", "inf"], "alpha = inf is not allowed"),
    (&["run", "--alpha", "abc"], "invalid value 'abc'"),
    (&["run", "--alpha", "1e300"], "alpha = 1e300 is not allowed"),
    (&["run", "--seed", "-1"], "invalid value '-1'"),
    (&["run", "--seed", "18446744073709551615"], "--seed = 18446744073709551615 is not allowed: must be in 0..=9223372036854775807"),
    (&["run", "--seed", "18446744073709551616"], "invalid value '18446744073709551616'"),
    (&["run", "--particles", "0"], "--particles = 0"),
    (&["run", "--particles", "-5"], "invalid value '-5'"),
    (&["run", "--particles", "4294967296", "--force"], "--particles = 4294967296 is not allowed: at most 134217728"),
    (&["run", "--particles", "18446744073709551615", "--force"], "is not allowed: at most 134217728"),
    (&["run", "--particles", "100000000", "--force"], "GiB of memory are available"),
    (&["run", "--alpha", "5", "--particles", "1000"], "below N_p^min = 10549"),
    (&["run", "--threads", "0"], "--threads = 0 is not allowed: must be in 1..=256"),
    (&["run", "--threads", "10000"], "--threads = 10000 is not allowed: must be in 1..=256"),
    (&["run", "--threads", "18446744073709551615"], "--threads = 18446744073709551615 is not allowed"),
    (&["sweep", "--threads", "257"], "--threads = 257 is not allowed"),
    (&["run", "--kn", "-1"], "--kn = -1 is not allowed"),
    (&["run", "--kn", "0"], "--kn = 0 is not allowed"),
    (&["run", "--kn", "NaN"], "--kn = NaN is not allowed"),
    (&["run", "--kn", "1e-300"], "--d-max = 1.25e-309 m is not allowed"),
    (&["run", "--kn", "1e-300"], "the default 1e-3 k_n / (4 sigma) of --kn = 1e-300"),
    (&["run", "--kn", "1e300"], "--d-max = 1.25e291 m is not allowed"),
    (&["run", "--sigma", "1e-300"], "of --kn = 1000000 and --sigma = 1e-300"),
    (&["run", "--sigma", "-5"], "--sigma = -5 is not allowed"),
    (&["run", "--sigma", "inf"], "--sigma = inf is not allowed"),
    (&["run", "--cn", "-1"], "--cn = -1 is not allowed"),
    (&["run", "--cn", "1e300"], "the reduced damping c_n / sqrt(k_n m_min) (from --cn, --kn, --density, --d-max) = 6.2541121523573755e299 is out of the fixed-point range"),
    (&["run", "--density", "0"], "--density = 0 is not allowed"),
    (&["run", "--density", "1e300"], "the reduced wall speed cap (from --wall-speed-cap, --kn, --density, --d-max)"),
    (&["run", "--d-max", "0"], "--d-max = 0 is not allowed"),
    (&["run", "--d-max", "1e9"], "--d-max = 1000000000 m is not allowed: must be in [1e-9, 1e3] m"),
    (&["run", "--gravity", "-9.81"], "--gravity = -9.81 is not allowed"),
    (&["run", "--gravity", "1e300"], "the reduced gravity kick per step"),
    (&["run", "--dt-factor", "0"], "--dt-factor = 0 is not allowed"),
    (&["run", "--dt-factor", "2"], "--dt-factor = 2 is not allowed"),
    (&["run", "--skin", "0"], "--skin = 0 is not allowed"),
    (&["run", "--skin", "3"], "--skin = 3 is not allowed"),
    (&["run", "--wall-mass-ratio", "0"], "--wall-mass-ratio = 0 is not allowed"),
    (&["run", "--wall-mass-ratio", "1e-12"], "or the top wall when --wall-mass-ratio is small); the bound is below the time step's resolution"),
    (&["run", "--wall-mass-ratio", "1e-7"], "or the top wall when --wall-mass-ratio is small); the largest stable --dt-factor is 0.001494"),
    (&["run", "--wall-mass-ratio", "1e-30"], "the wall mass (from --wall-mass-ratio) is not allowed"),
    (&["run", "--gas-fraction", "0.5"], "--gas-fraction = 0.5 is not allowed"),
    (&["run", "--damping-ratio-cap", "-1"], "--damping-ratio-cap = -1 is not allowed"),
    (&["run", "--damping-ratio-cap", "1e300"], "--damping-ratio-cap = 1e300 is not allowed"),
    (&["run", "--drag", "11"], "--drag = 11 is not allowed"),
    (&["run", "--wall-speed-cap", "-3"], "--wall-speed-cap = -3 m/s is not allowed"),
    (&["run", "--check-every", "0"], "--check-every = 0 is not allowed"),
    (&["run", "--ke-tol", "-1"], "--ke-tol = -1 is not allowed"),
    (&["run", "--phi-tol", "NaN"], "--phi-tol = NaN is not allowed"),
    (&["run", "--net-tol", "-0.1"], "--net-tol = -0.1 is not allowed"),
    (&["run", "--pc-tol", "inf"], "--pc-tol = inf is not allowed"),
    (&["run", "--window", "0"], "--window = 0 is not allowed"),
    (&["run", "--max-steps", "-1"], "invalid value '-1'"),
    (&["run", "--wall-tol", "2"], "--wall-tol = 2 is not allowed"),
    (&["run", "--settle-drag", "-1"], "--settle-drag = -1 is not allowed"),
    (&["run", "--relax", "gradient"], "invalid value 'gradient' for '--relax <RELAX>'"),
    (&["run", "--fire-mass", "heavy"], "invalid value 'heavy' for '--fire-mass <FIRE_MASS>'"),
    (&["run", "--fire-tol", "0"], "--fire-tol = 0 is not allowed: must be in [1e-9, 1)"),
    (&["run", "--fire-tol", "NaN"], "--fire-tol = NaN is not allowed"),
    (&["run", "--fire-dt-max", "0.5"], "--fire-dt-max = 0.5 is not allowed: must be in [1, 1000]"),
    (&["run", "--trigger-wall", "1"], "--trigger-wall = 1 is not allowed: must be in (0, 1)"),
    (&["run", "--trigger-phi", "-0.0001"], "--trigger-phi = -0.0001 is not allowed"),
    (&["run", "--trigger-ke", "0"], "--trigger-ke = 0 is not allowed: must be a finite number > 0"),
    (&["run", "--approach-speed", "1000"], "--approach-speed = 1000 is not allowed: must be in [0, 100] m/s"),
    (&["run", "--approach-phi", "0.8"], "--approach-phi = 0.8 is not allowed: must be in [0, 0.74)"),
    (&["run", "--frobnicate"], "unexpected argument '--frobnicate'"),
    (&["run", "--config", "/nonexistent/polypack.toml"], "/nonexistent/polypack.toml: cannot read"),
    (&["run", "--init", "/nonexistent/in.data"], "--init /nonexistent/in.data: cannot read"),
    (&["sweep", "--alpha", "1..5:0"], "--alpha = \"1..5:0\" is malformed"),
    (&["sweep", "--alpha", "1..x"], "--alpha end = \"x\" is not a number"),
    (&["sweep", "--alpha", "5..1"], "--alpha = \"5..1\" is malformed"),
    (&["sweep", "--alpha", "1..64:0.001"], "--alpha = \"1..64:0.001\" gives 63001 values: at most 10000 per sweep"),
    (&["sweep", "--alpha", "1,,2"], "--alpha = \"\" is not a number"),
    (&["sweep", "--alpha", "1,99"], "alpha = 99 is not allowed"),
    (&["sweep", "--seeds", "3..1"], "--seeds = \"3..1\" is malformed"),
    (&["sweep", "--seeds", "1..100000"], "--seeds = \"1..100000\" gives 100000 seeds: at most 10000 per sweep"),
    (&["sweep", "--seeds", "x"], "--seeds = \"x\" is malformed"),
    (&["sweep", "--seeds", "1,18446744073709551615"], "--seed = 18446744073709551615 is not allowed"),
    (&["sweep", "--shard", "3/2"], "--shard = \"3/2\" is malformed"),
    (&["sweep", "--shard", "0/2"], "--shard = \"0/2\" is malformed"),
    (&["sweep", "--shard", "a/b"], "--shard = \"a/b\" is malformed"),
    (&["convergence", "--threads", "0"], "--threads = 0 is not allowed"),
    (&["convergence", "--alpha", "0"], "alpha = 0 is not allowed"),
];

#[test]
fn bad_flags_are_refused_and_leave_a_finished_packing_alone() {
    let dir = finished_copy("flags");
    for (args, message) in CASES {
        refused(&dir, args, true, 2, message);
    }
    assert!(dir.join("alpha-2/result.csv").exists() && dir.join("alpha-2/checkpoint.bin").exists());
}

/// Commands that read a directory refuse a path that is not one, naming it.
#[test]
fn commands_on_missing_directories_name_them() {
    let dir = finished_copy("flags-dirs");
    let missing = dir.join("no-such-dir");
    let m = missing.to_str().expect("utf-8");
    let out = dir.join("x.data");
    for (args, message) in [
        (vec!["figures", m], "no-such-dir is not a directory"),
        (
            vec!["export-lammps", m, "--out", out.to_str().expect("utf-8")],
            "no-such-dir/config.toml: cannot read",
        ),
        (
            vec!["merge", "--out", m],
            "the following required arguments were not provided",
        ),
        (
            vec!["merge", "--out", m, m],
            "no-such-dir/sweep.toml: cannot read",
        ),
    ] {
        refused(&dir, &args, false, 2, message);
        assert!(!missing.exists(), "{args:?} created {m}");
    }
}
