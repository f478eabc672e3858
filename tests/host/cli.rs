//! The `host` command end to end: a small sweep writes every file of the output contract, a
//! rerun resumes instead of recomputing, and bad input is refused cleanly.

use crate::support;
use polypack_host::cli::execute;
use std::fs;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("polypack-test-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&p);
    p
}

fn header(path: &Path) -> Vec<String> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_string)
        .collect()
}

fn host(args: &[&str]) -> polypack_host::cli::Outcome {
    let mut v = vec!["host"];
    v.extend_from_slice(args);
    execute(v)
}

const SMALL: &[&str] = &[
    "--particles",
    "150",
    "--force",
    "--quiet",
    "--damping-ratio-cap",
    "1",
    "--net-tol",
    "0.02",
];

#[test]
fn small_sweep_writes_the_output_contract_and_resumes() {
    let out = tmp("sweep");
    let o = out.to_str().unwrap();
    let mut args = vec!["sweep", "--alpha", "1,2", "--out", o];
    args.extend_from_slice(SMALL);
    let first = host(&args);
    assert_eq!(first.code, 0, "{}", first.stderr);
    let summary = header(&out.join("summary.csv"));
    for col in [
        "alpha",
        "particles",
        "seed",
        "phi",
        "phi_bulk",
        "z",
        "z_mech",
        "rattler_fraction",
        "floating_fraction",
        "p_c3",
        "p_c4",
        "p_c5",
        "p_c6",
        "p_c7",
        "steps",
        "sim_time_s",
        "wall_time_s",
        "max_overlap_ratio",
        "state_hash",
    ] {
        assert!(summary.iter().any(|c| c == col), "summary.csv lacks {col}");
    }
    assert_eq!(
        header(&out.join("connectivity.csv")),
        ["alpha", "seed", "c", "count", "fraction"]
    );
    assert_eq!(
        header(&out.join("connectivity_bulk.csv")),
        ["alpha", "seed", "c", "count", "fraction"]
    );
    assert_eq!(
        header(&out.join("connectivity_by_size.csv")),
        ["alpha", "seed", "class", "d_r", "c", "count", "fraction"]
    );
    // The bulk window holds some of the particles, not all.
    let total = |name: &str| -> f64 {
        let rows = polypack_host::io::csv_table::read_rows(&out.join(name)).unwrap();
        rows.iter().map(|r| r[3].parse::<f64>().unwrap()).sum()
    };
    let (whole, bulk) = (total("connectivity.csv"), total("connectivity_bulk.csv"));
    assert_eq!(whole, 300.0);
    assert!(bulk > 0.0 && bulk < whole, "{bulk} of {whole} in the bulk");
    // One seed per α: the statistics are the values themselves, with sd 0.
    assert_eq!(
        header(&out.join("summary_stats.csv")),
        ["alpha", "quantity", "seeds", "mean", "sd", "min", "max"]
    );
    let stats = polypack_host::io::csv_table::read_rows(&out.join("summary_stats.csv")).unwrap();
    let summary_rows = polypack_host::io::csv_table::read_rows(&out.join("summary.csv")).unwrap();
    let phi_col = summary.iter().position(|c| c == "phi").unwrap();
    for (alpha, row) in ["1", "2"].iter().zip(&summary_rows) {
        let phi = stats
            .iter()
            .find(|r| r[0] == *alpha && r[1] == "phi")
            .unwrap_or_else(|| panic!("no phi row for alpha {alpha}"));
        assert_eq!(phi[2], "1");
        let mean: f64 = phi[3].parse().unwrap();
        let want: f64 = row[phi_col].parse().unwrap();
        assert!((mean - want).abs() < 1e-6, "{mean} against {want}");
        assert_eq!(phi[4].parse::<f64>().unwrap(), 0.0);
    }
    let md = fs::read_to_string(out.join("paper_comparison.md")).unwrap();
    assert!(
        md.contains("| quantity | paper | α = 1 (1 seed) | α = 2 (1 seed) |"),
        "{md}"
    );
    assert!(md.contains("| Φ, whole cell |"), "{md}");
    for a in ["alpha-1", "alpha-2"] {
        for f in [
            "particles.csv",
            "contacts.csv",
            "phi_profile.csv",
            "rdf.csv",
            "snapshot.xyz",
            "snapshot.vtk",
            "snapshot.dump",
            "packing.npz",
            "config.toml",
            "checkpoint.bin",
            "result.csv",
        ] {
            assert!(out.join(a).join(f).exists(), "{a}/{f} missing");
        }
    }
    let rows = fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(rows.lines().count(), 3);
    // The state hash column is 16 hex digits.
    let hash = rows
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next_back()
        .unwrap()
        .to_string();
    assert!(
        hash.len() == 16 && hash.chars().all(|c| c.is_ascii_hexdigit()),
        "{hash}"
    );

    // Rerun: both packings are skipped, the summary is identical.
    let mtime = fs::metadata(out.join("alpha-2/particles.csv"))
        .unwrap()
        .modified()
        .unwrap();
    let args2: Vec<&str> = args
        .iter()
        .map(|s| if *s == "--quiet" { "--threads" } else { s })
        .collect();
    let mut args2 = args2;
    args2.insert(
        args2.iter().position(|s| *s == "--threads").unwrap() + 1,
        "2",
    );
    let second = host(&args2);
    assert_eq!(second.code, 0, "{}", second.stderr);
    assert_eq!(fs::read_to_string(out.join("summary.csv")).unwrap(), rows);
    assert_eq!(
        fs::metadata(out.join("alpha-2/particles.csv"))
            .unwrap()
            .modified()
            .unwrap(),
        mtime,
        "recomputed instead of skipping"
    );
    // The bulky outputs of a finished packing (not committed) come back from its final
    // checkpoint, the same bytes, without stepping further.
    let regenerated = [
        "particles.csv",
        "contacts.csv",
        "phi_profile.csv",
        "rdf.csv",
        "snapshot.vtk",
        "snapshot.xyz",
        "snapshot.dump",
        "packing.npz",
    ];
    let before: Vec<Vec<u8>> = regenerated
        .iter()
        .map(|f| fs::read(out.join("alpha-2").join(f)).unwrap())
        .collect();
    for f in regenerated {
        fs::remove_file(out.join("alpha-2").join(f)).unwrap();
    }
    let third = host(&args);
    assert_eq!(third.code, 0, "{}", third.stderr);
    assert_eq!(fs::read_to_string(out.join("summary.csv")).unwrap(), rows);
    for (f, b) in regenerated.iter().zip(&before) {
        assert!(
            &fs::read(out.join("alpha-2").join(f)).unwrap() == b,
            "{f} came back different"
        );
    }
    // A packing finished before one of them existed gets it at the next rerun.
    fs::remove_file(out.join("alpha-2/rdf.csv")).unwrap();
    assert_eq!(host(&args).code, 0);
    assert!(fs::read(out.join("alpha-2/rdf.csv")).unwrap() == before[3]);
    // A result row written by an older polypack (fewer columns) is analysed again from the
    // final checkpoint: the same row as before.
    let result = out.join("alpha-1/result.csv");
    let full = fs::read_to_string(&result).unwrap();
    let older: String = full
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect();
    fs::write(&result, older).unwrap();
    let fourth = host(&args);
    assert_eq!(fourth.code, 0, "{}", fourth.stderr);
    assert_eq!(fs::read_to_string(&result).unwrap(), full);
    assert_eq!(fs::read_to_string(out.join("summary.csv")).unwrap(), rows);
    let _ = fs::remove_dir_all(&out);
}

#[test]
fn interrupted_packing_resumes_from_its_checkpoint_to_the_same_bits() {
    let base = tmp("resume-ref");
    let cut = tmp("resume-cut");
    let mut args = vec!["run", "--alpha", "1", "--out", base.to_str().unwrap()];
    args.extend_from_slice(SMALL);
    let full = host(&args);
    assert_eq!(full.code, 0, "{}", full.stderr);
    // The same job, stopped early by --max-steps (it fails and leaves a checkpoint), then rerun.
    let mut a = vec![
        "run",
        "--alpha",
        "1",
        "--out",
        cut.to_str().unwrap(),
        "--max-steps",
        "30000",
    ];
    a.extend_from_slice(SMALL);
    let stopped = host(&a);
    assert_eq!(
        stopped.code, 1,
        "expected not converged: {}",
        stopped.stderr
    );
    assert!(
        stopped.stderr.contains("not converged after 30000 steps"),
        "{}",
        stopped.stderr
    );
    assert!(cut.join("alpha-1/checkpoint.bin").exists());
    // --max-steps is part of the configuration, so resume with the original one: the
    // checkpoint of the stopped run is only reused if the job is the same. Rewrite it.
    let toml = fs::read_to_string(base.join("alpha-1/config.toml")).unwrap();
    fs::write(cut.join("alpha-1/config.toml"), toml).unwrap();
    let resumed = host(
        &args
            .iter()
            .map(|s| {
                if *s == base.to_str().unwrap() {
                    cut.to_str().unwrap()
                } else {
                    s
                }
            })
            .collect::<Vec<_>>(),
    );
    assert_eq!(resumed.code, 0, "{}", resumed.stderr);
    let last = |o: &str| {
        o.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .next_back()
            .unwrap()
            .to_string()
    };
    assert_eq!(
        last(&resumed.stdout),
        last(&full.stdout),
        "state hash after resume"
    );
    let _ = fs::remove_dir_all(&base);
    let _ = fs::remove_dir_all(&cut);
}

/// The Verlet skin changes how often the neighbour list is rebuilt, not the bits, so it is
/// not part of the job: a packing stopped at one skin resumes at another (its checkpoint is
/// accepted) and ends in the state hash of a run at the default skin straight through.
#[test]
fn the_skin_changes_neither_the_bits_nor_the_job() {
    let base = tmp("skin-ref");
    let cut = tmp("skin-cut");
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["run", "--alpha", "1", "--out", out.to_str().unwrap()];
        args.extend_from_slice(SMALL);
        args.extend_from_slice(extra);
        host(&args)
    };
    let full = run(&base, &[]);
    assert_eq!(full.code, 0, "{}", full.stderr);
    let stopped = run(&cut, &["--skin", "0.05", "--max-steps", "30000"]);
    assert_eq!(stopped.code, 1, "expected a checkpoint: {}", stopped.stderr);
    assert!(cut.join("alpha-1/checkpoint.bin").exists());
    // Without --restart a packing of another job would be refused (exit code 2).
    let resumed = run(&cut, &["--skin", "0.6"]);
    assert_eq!(resumed.code, 0, "{}", resumed.stderr);
    let hash = |o: &str| {
        o.lines()
            .nth(1)
            .and_then(|l| l.split(',').next_back())
            .map(str::to_string)
    };
    assert_eq!(hash(&resumed.stdout), hash(&full.stdout), "state hash");
    let _ = fs::remove_dir_all(&base);
    let _ = fs::remove_dir_all(&cut);
}

/// A packing finished by a protocol without the settle phase (as every packing before it
/// was), rerun with it, settles from its final checkpoint and ends in the bits of a run that
/// settled in one go; its stale result row is replaced.
#[test]
fn a_packing_compacted_without_settling_settles_on_to_the_bits_of_one_run() {
    let whole = tmp("settle-whole");
    let parts = tmp("settle-parts");
    // The settle phase belongs to the damped method.
    let run = |out: &Path, extra: &[&str]| {
        let mut a = vec![
            "run",
            "--alpha",
            "1",
            "--relax",
            "damped",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(SMALL);
        a.extend_from_slice(extra);
        host(&a)
    };
    let hash = |o: &str| {
        o.lines()
            .nth(1)
            .unwrap()
            .rsplit(',')
            .next()
            .unwrap()
            .to_string()
    };
    let steps = |o: &str| {
        let col = o
            .lines()
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "steps")
            .unwrap();
        o.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(col)
            .unwrap()
            .to_string()
    };
    let full = run(&whole, &[]);
    assert_eq!(full.code, 0, "{}", full.stderr);
    let compacted = run(&parts, &["--settle-drag", "0", "--wall-tol", "0"]);
    assert_eq!(compacted.code, 0, "{}", compacted.stderr);
    assert!(
        steps(&compacted.stdout).parse::<u64>().unwrap()
            < steps(&full.stdout).parse::<u64>().unwrap(),
        "the settle phase adds steps: {} against {}",
        compacted.stdout,
        full.stdout
    );
    // As an older polypack wrote it: without the settle keys.
    let cfg = parts.join("alpha-1/config.toml");
    let old: String = fs::read_to_string(&cfg)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("settle_drag") && !l.starts_with("wall_tol"))
        .map(|l| format!("{l}\n"))
        .collect();
    fs::write(&cfg, old).unwrap();
    // Another job's finished packing is refused, nothing changed; --restart continues from
    // the compaction they share, which gives the bits of a fresh start.
    let before = support::snapshot(&parts);
    let refused = run(&parts, &[]);
    assert_eq!(refused.code, 2, "{}", refused.stderr);
    assert!(
        refused
            .stderr
            .contains("config.toml differs: stop.settle_drag 0 -> 0.2"),
        "{}",
        refused.stderr
    );
    assert_eq!(
        support::snapshot(&parts),
        before,
        "a refused run changed files"
    );
    let settled = run(&parts, &["--restart"]);
    assert_eq!(settled.code, 0, "{}", settled.stderr);
    assert_eq!(hash(&settled.stdout), hash(&full.stdout), "state hash");
    assert_eq!(steps(&settled.stdout), steps(&full.stdout), "steps");
    let row = fs::read_to_string(parts.join("alpha-1/result.csv")).unwrap();
    assert!(row.contains(&hash(&full.stdout)), "{row}");
    let _ = fs::remove_dir_all(&whole);
    let _ = fs::remove_dir_all(&parts);
}

#[test]
fn bad_input_is_refused_with_exit_code_2_and_writes_nothing() {
    let out = tmp("bad");
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join("keep.txt"), "precious").unwrap();
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["run", "--alpha", "0.5"], "alpha = 0.5"),
        (&["run", "--alpha", "abc"], "invalid value 'abc'"),
        (
            &["sweep", "--alpha", "1..5:0"],
            "--alpha = \"1..5:0\" is malformed",
        ),
        (
            &["sweep", "--alpha", "1..x"],
            "--alpha end = \"x\" is not a number",
        ),
        (&["run", "--particles", "0"], "--particles = 0"),
        (&["run", "--wall-tol", "2"], "--wall-tol = 2"),
        (&["run", "--settle-drag", "-1"], "--settle-drag = -1"),
        (&["run", "--kn", "-1"], "--kn = -1"),
        (&["run", "--kn", "0"], "--kn = 0"),
        (&["run", "--density", "0"], "--density = 0"),
        (&["run", "--sigma", "-5"], "--sigma = -5"),
        (&["run", "--gravity", "-9.81"], "--gravity = -9.81"),
        (
            &["run", "--alpha", "5", "--particles", "1000"],
            "below N_p^min = 10549",
        ),
        (
            &["run", "--frobnicate"],
            "unexpected argument '--frobnicate'",
        ),
        (&["run", "--threads", "0"], "--threads = 0"),
        (
            &[
                "run",
                "--psd",
                "lognormal:d50=1e-3,sigma=0.3",
                "--alpha",
                "2",
            ],
            "--alpha is not allowed with a requested size distribution",
        ),
        (
            &[
                "sweep",
                "--psd",
                "lognormal:d50=1e-3,sigma=0.3",
                "--alpha",
                "1..3",
            ],
            "--alpha 1..3 is not allowed with a requested size distribution",
        ),
        (
            &["run", "--psd", SIEVE, "--d-max", "1e-3"],
            "--d-max and --psd",
        ),
        (
            &["run", "--psd", "lognormal:d50=1e-3,sigma=9"],
            "sigma = 9 is not allowed",
        ),
        (
            &["run", "--psd", "missing.csv"],
            "--psd missing.csv: cannot read",
        ),
        (
            &[
                "run",
                "--psd",
                SIEVE,
                "--psd-classes",
                "4",
                "--particles",
                "500",
            ],
            "--particles = 500 is below 1214 for --psd",
        ),
        (&["run", "--psd-classes", "4"], "--psd"),
    ];
    for (args, msg) in cases {
        let mut v: Vec<&str> = args.to_vec();
        v.extend_from_slice(&["--out", o]);
        let r = host(&v);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(
            r.stderr.contains(msg),
            "{args:?}: stderr {:?} lacks {msg:?}",
            r.stderr
        );
        let names: Vec<_> = fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            names,
            vec![std::ffi::OsString::from("keep.txt")],
            "{args:?} wrote into --out"
        );
    }
    let r = host(&["run", "--out", "/proc/polypack-unwritable"]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("is not a writable directory"),
        "{}",
        r.stderr
    );
    assert_eq!(
        fs::read_to_string(out.join("keep.txt")).unwrap(),
        "precious"
    );
    let _ = fs::remove_dir_all(&out);
}

/// The sieve curve of the tests (a uniform medium sand, mm, percent passing by mass).
const SIEVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/sieve-sand.csv");

/// A packing of a sieve curve: its classes, counts and metres follow the curve, its record
/// keeps the classes (so it reruns to the same bits without the file), and a different
/// number of classes is a different job.
#[test]
fn a_sieve_curve_packs_and_its_record_reruns_it_without_the_file() {
    let dir = tmp("psd");
    let first = dir.join("first");
    let mut a = vec!["run", "--psd", SIEVE, "--psd-classes", "4"];
    a.extend_from_slice(&["--out", first.to_str().unwrap()]);
    a.extend_from_slice(SMALL);
    let o = host(&a);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let packing = first.join("psd");
    let record = fs::read_to_string(packing.join("config.toml")).unwrap();
    assert!(
        record.contains("[sizes]") && record.contains("sieve-sand.csv"),
        "{record}"
    );
    // The classes' diameters in metres lie inside the curve's 0.25-1 mm, their counts add
    // up, and by volume each class holds about a quarter.
    let text = fs::read_to_string(packing.join("size_classes.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows.iter().map(|r| r[3]).sum::<f64>(), 150.0);
    for r in &rows {
        assert!(r[2] > 0.25e-3 && r[2] < 1e-3, "{r:?}");
        assert!((r[4] - 0.25).abs() < 0.1, "{r:?}");
    }
    // The curve is in metres, so its largest class sets d_max.
    let d_max: f64 = record
        .lines()
        .find_map(|l| l.strip_prefix("d_max = "))
        .and_then(|v| v.parse().ok())
        .expect("d_max in the record");
    assert!(
        (rows[3][2] / d_max - 1.0).abs() < 1e-9,
        "{} vs {d_max}",
        rows[3][2]
    );
    // The record alone reruns it.
    let again = dir.join("again");
    let o2 = host(&[
        "run",
        "--config",
        packing.join("config.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert_eq!(o2.code, 0, "{}", o2.stderr);
    let hash = |o: &str| o.trim_end().rsplit(',').next().unwrap_or("").to_string();
    assert_eq!(
        hash(&o2.stdout),
        hash(&o.stdout),
        "same state hash from the record"
    );
    // Into the same directory with other classes: another job, refused.
    let mut b = vec!["run", "--psd", SIEVE, "--psd-classes", "3"];
    b.extend_from_slice(&["--out", first.to_str().unwrap()]);
    b.extend_from_slice(SMALL);
    let o3 = host(&b);
    assert_eq!(o3.code, 2, "{}", o3.stderr);
    assert!(o3.stderr.contains("sizes --psd"), "{}", o3.stderr);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn table1_prints_the_papers_minimum_particle_numbers() {
    let r = host(&["table1"]);
    assert_eq!(r.code, 0);
    assert_eq!(r.stdout, "alpha,classes,min_per_class,np_min\n1,1,50,-\n2,10,50,1582\n3,10,50,3468\n4,10,50,6378\n5,10,50,10549\n");
}

/// Set in a child copy of this test binary: the `host` arguments it runs (tab-separated).
const CHILD_ARGS: &str = "POLYPACK_TEST_HOST_ARGS";

/// Starts `host ARGS` in a child copy of this test binary ([`child_host_process`]), as the
/// binary runs it (signal handlers installed), its output discarded.
pub fn spawn_host<S: AsRef<str>>(args: &[S]) -> std::process::Child {
    let joined: Vec<&str> = args.iter().map(AsRef::as_ref).collect();
    std::process::Command::new(std::env::current_exe().expect("the test binary"))
        .args(["--exact", "host::cli::child_host_process", "--nocapture"])
        .env(CHILD_ARGS, joined.join("\t"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn the child")
}

/// Runs `host` with [`CHILD_ARGS`] as the binary does (signal handlers installed) when this
/// binary was started as a child by a test; otherwise does nothing.
#[test]
fn child_host_process() {
    if let Ok(args) = std::env::var(CHILD_ARGS) {
        polypack_host::protocol::interrupt::install().expect("signal handlers");
        let o = host(&args.split('\t').collect::<Vec<_>>());
        std::process::exit(i32::from(o.code));
    }
}

/// The state hash of every row of a sweep's summary.
fn hashes(out: &Path) -> Vec<String> {
    let rows = polypack_host::io::csv_table::read_rows(&out.join("summary.csv")).expect("summary");
    rows.iter()
        .map(|r| r.last().cloned().unwrap_or_default())
        .collect()
}

/// A sweep whose process is killed (SIGKILL, no chance to clean up) after its first
/// checkpoint, then rerun, ends in the same bits as an uninterrupted sweep.
#[test]
fn a_killed_sweep_rerun_gives_the_uninterrupted_bits() {
    let whole = tmp("kill-ref");
    let cut = tmp("kill-cut");
    let args = |out: &Path| {
        let mut a = vec![
            "sweep".to_string(),
            "--alpha".into(),
            "1,2".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ];
        a.extend(SMALL.iter().map(|s| s.to_string()));
        a
    };
    let full = host(&args(&whole).iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(full.code, 0, "{}", full.stderr);

    let mut child = spawn_host(&args(&cut));
    let checkpoint = cut.join("alpha-1/checkpoint.bin");
    let start = std::time::Instant::now();
    while !checkpoint.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the child finished before its first checkpoint: make the scene bigger"
        );
        assert!(start.elapsed().as_secs() < 120, "no checkpoint after 120 s");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().expect("kill");
    child.wait().expect("reap");
    // The first checkpoint comes at 20 of the 100+ checks of α = 1: it was cut mid-run.
    assert!(
        !cut.join("alpha-1/result.csv").exists(),
        "alpha 1 had finished before the kill"
    );

    let rerun = host(&args(&cut).iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(rerun.code, 0, "{}", rerun.stderr);
    assert_eq!(
        hashes(&cut),
        hashes(&whole),
        "state hashes after kill and rerun"
    );
    let _ = fs::remove_dir_all(&whole);
    let _ = fs::remove_dir_all(&cut);
}

/// `host config --default` prints a file `--config` reads; a packing's own config.toml
/// reruns it to the same bits; flags override the file; a bad key names file and line.
#[test]
fn config_files_rerun_exactly_and_flags_override_them() {
    let dir = tmp("config");
    fs::create_dir_all(&dir).unwrap();
    let printed = host(&["config", "--default"]);
    assert_eq!(printed.code, 0);
    let file = dir.join("default.toml");
    fs::write(&file, &printed.stdout).unwrap();
    // The printed defaults change nothing: the same packing as without --config.
    let plain = dir.join("plain");
    let mut a = vec!["run", "--alpha", "1", "--out", plain.to_str().unwrap()];
    a.extend_from_slice(SMALL);
    let first = host(&a);
    assert_eq!(first.code, 0, "{}", first.stderr);
    let via = dir.join("via");
    let mut b = vec!["run", "--config", file.to_str().unwrap()];
    b.extend_from_slice(&["--alpha", "1", "--out", via.to_str().unwrap()]);
    b.extend_from_slice(SMALL);
    let second = host(&b);
    assert_eq!(second.code, 0, "{}", second.stderr);
    let cfg = |d: &Path| fs::read_to_string(d.join("alpha-1/config.toml")).unwrap();
    assert_eq!(cfg(&via), cfg(&plain), "the default file changed the job");
    // A packing's own config.toml reruns it exactly, α, N and stop criterion included.
    let again = dir.join("again");
    let own = plain.join("alpha-1/config.toml");
    let c = host(&[
        "run",
        "--config",
        own.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert_eq!(c.code, 0, "{}", c.stderr);
    assert_eq!(cfg(&again), cfg(&plain));
    let hash = |o: &str| o.trim_end().rsplit(',').next().unwrap_or("").to_string();
    assert_eq!(hash(&c.stdout), hash(&first.stdout), "same state hash");
    // A flag wins over the file.
    let over = dir.join("over");
    let mut d = vec!["run", "--config", own.to_str().unwrap(), "--sigma", "1e5"];
    d.extend_from_slice(&[
        "--out",
        over.to_str().unwrap(),
        "--max-steps",
        "10",
        "--quiet",
    ]);
    let _ = host(&d);
    let text = cfg(&over);
    assert!(text.contains("sigma = 100000.0"), "{text}");
    assert!(text.contains("particles = 150"), "file value kept: {text}");
    // A bad key: exit code 2, file and line named, nothing run.
    let bad = dir.join("bad.toml");
    fs::write(&bad, "alpha = 2\n[numerics]\ndt = 0.1\n").unwrap();
    let o = host(&[
        "run",
        "--config",
        bad.to_str().unwrap(),
        "--out",
        dir.join("x").to_str().unwrap(),
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("bad.toml line 3: unknown key `dt` in [numerics] (allowed: dt_factor"),
        "{}",
        o.stderr
    );
    let _ = fs::remove_dir_all(&dir);
}

/// The CLI habits: `--version`, `--help` with examples, shell completions.
#[test]
fn version_help_and_completions() {
    let v = host(&["--version"]);
    assert_eq!(v.code, 0);
    assert!(v.stdout.contains(env!("CARGO_PKG_VERSION")), "{}", v.stdout);
    let h = host(&["--help"]);
    assert_eq!(h.code, 0);
    assert!(h.stdout.contains("Examples:") && h.stdout.contains("host sweep --alpha 1..5"));
    for shell in ["bash", "zsh", "fish"] {
        let c = host(&["completions", shell]);
        assert_eq!(c.code, 0, "{shell}: {}", c.stderr);
        assert!(
            c.stdout.contains("sweep") && c.stdout.contains("wall-speed-cap"),
            "{shell}"
        );
    }
    let bad = host(&["completions", "tcsh"]);
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("tcsh"), "{}", bad.stderr);
}

/// Summary rows without the wall time (the one column that differs between runs).
fn without_wall_time(path: &Path) -> Vec<String> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "wall_time_s").unwrap();
    lines
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(k, _)| *k != col)
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

/// `--shard 1/2` and `--shard 2/2` run disjoint halves; `host merge` joins them into the
/// files of a single-process sweep (same bits; only wall times differ).
#[test]
fn sharded_sweep_merges_into_the_single_process_sweep() {
    let root = tmp("shards");
    let one = root.join("one");
    let sweep = |out: &Path, shard: Option<&str>| {
        let mut a = vec!["sweep", "--alpha", "1,2", "--seeds", "1,2", "--out"];
        a.push(out.to_str().unwrap());
        if let Some(s) = shard {
            a.extend_from_slice(&["--shard", s]);
        }
        a.extend_from_slice(SMALL);
        let o = host(&a);
        assert_eq!(o.code, 0, "{}", o.stderr);
    };
    sweep(&one, None);
    let (s1, s2) = (root.join("s1"), root.join("s2"));
    sweep(&s1, Some("1/2"));
    sweep(&s2, Some("2/2"));
    assert_eq!(without_wall_time(&s1.join("summary.csv")).len(), 2);
    let merged = root.join("merged");
    let m = host(&[
        "merge",
        "--quiet",
        "--out",
        merged.to_str().unwrap(),
        s2.to_str().unwrap(),
        s1.to_str().unwrap(),
    ]);
    assert_eq!(m.code, 0, "{}", m.stderr);
    assert_eq!(
        without_wall_time(&merged.join("summary.csv")),
        without_wall_time(&one.join("summary.csv"))
    );
    for f in [
        "connectivity.csv",
        "connectivity_by_size.csv",
        "alpha-2-seed-1/particles.csv",
        "alpha-1-seed-2/contacts.csv",
        "alpha-1-seed-2/checkpoint.bin",
    ] {
        assert!(
            fs::read(merged.join(f)).unwrap() == fs::read(one.join(f)).unwrap(),
            "{f} differs"
        );
    }
    assert!(merged.join("figures/fig3_phi.svg").exists());
    // The same packing in two shards is refused.
    let twice = host(&[
        "merge",
        "--out",
        root.join("bad").to_str().unwrap(),
        s1.to_str().unwrap(),
        s1.to_str().unwrap(),
    ]);
    assert_eq!(twice.code, 2);
    assert!(twice.stderr.contains("in two shards"), "{}", twice.stderr);
    let bad = host(&[
        "sweep",
        "--shard",
        "3/2",
        "--out",
        root.join("x").to_str().unwrap(),
    ]);
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("--shard"), "{}", bad.stderr);
    let _ = fs::remove_dir_all(&root);
}

/// `host export-lammps` writes the final state as a LAMMPS data file: the atoms, their
/// diameters and positions (SI) agree with particles.csv (reduced, d_min = d_max / α).
#[test]
fn export_lammps_writes_the_packing_state() {
    let out = tmp("lammps");
    let mut a = vec!["run", "--alpha", "2", "--out", out.to_str().unwrap()];
    a.extend_from_slice(SMALL);
    let r = host(&a);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let file = out.join("a2.data");
    let e = host(&[
        "export-lammps",
        out.join("alpha-2").to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(e.code, 0, "{}", e.stderr);
    let text = fs::read_to_string(&file).unwrap();
    assert!(text.contains("150 atoms") && text.contains("Atoms # sphere"));
    let d_min = 1.25e-3 / 2.0;
    let atoms: Vec<Vec<f64>> = text
        .split("Atoms # sphere")
        .nth(1)
        .unwrap()
        .split("Velocities")
        .next()
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(atoms.len(), 150);
    let parts =
        polypack_host::io::csv_table::read_rows(&out.join("alpha-2/particles.csv")).unwrap();
    for (atom, p) in atoms.iter().zip(&parts) {
        let f = |k: usize| p[k].parse::<f64>().unwrap();
        assert!(
            (atom[2] - f(2) * d_min).abs() < 1e-12,
            "diameter {atom:?} {p:?}"
        );
        for k in 0..3 {
            assert!(
                (atom[4 + k] - f(3 + k) * d_min).abs() < 1e-12,
                "{atom:?} {p:?}"
            );
        }
    }
    let bad = host(&[
        "export-lammps",
        out.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(bad.code, 2, "a directory without config.toml");
    assert!(bad.stderr.contains("config.toml"), "{}", bad.stderr);
    let _ = fs::remove_dir_all(&out);
}

/// `host run --init FILE` starts from a LAMMPS data file; the packing's config.toml records
/// the file's hash, so rerunning it without that file (or with another) is refused.
#[test]
fn run_from_an_imported_state_records_it() {
    let out = tmp("init");
    let mut a = vec![
        "run",
        "--alpha",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--max-steps",
        "20000",
    ];
    a.extend_from_slice(&["--force", "--quiet", "--particles", "150"]);
    let first = host(&a);
    assert_eq!(first.code, 1, "stopped early on purpose: {}", first.stderr);
    let data = out.join("a2.data");
    let e = host(&[
        "export-lammps",
        out.join("alpha-2").to_str().unwrap(),
        "--out",
        data.to_str().unwrap(),
    ]);
    assert_eq!(e.code, 0, "{}", e.stderr);
    let from = out.join("from");
    let mut b = vec![
        "run",
        "--alpha",
        "2",
        "--init",
        data.to_str().unwrap(),
        "--force",
        "--quiet",
    ];
    b.extend_from_slice(&["--net-tol", "0.02", "--out", from.to_str().unwrap()]);
    let r = host(&b);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let cfg = fs::read_to_string(from.join("alpha-2/config.toml")).unwrap();
    assert!(
        cfg.contains("particles = 150") && cfg.contains("init_fnv = "),
        "{cfg}"
    );
    let own = from.join("alpha-2/config.toml");
    let again = host(&[
        "run",
        "--config",
        own.to_str().unwrap(),
        "--out",
        from.to_str().unwrap(),
    ]);
    assert_eq!(again.code, 2);
    assert!(
        again.stderr.contains("pass the same file with --init"),
        "{}",
        again.stderr
    );
    fs::write(
        out.join("other.data"),
        fs::read_to_string(&data)
            .unwrap()
            .replace("LAMMPS", "lammps"),
    )
    .unwrap();
    let other = host(&[
        "run",
        "--config",
        own.to_str().unwrap(),
        "--init",
        out.join("other.data").to_str().unwrap(),
        "--out",
        from.to_str().unwrap(),
    ]);
    assert_eq!(other.code, 2);
    assert!(
        other
            .stderr
            .contains("not the state this configuration started from"),
        "{}",
        other.stderr
    );
    let _ = fs::remove_dir_all(&out);
}

/// `host ARGS` in a child copy of this test binary, as the binary runs it: its exit code and
/// stderr (where progress and notes go).
fn host_stderr(args: &[&str]) -> (Option<i32>, String) {
    let out = std::process::Command::new(std::env::current_exe().expect("the test binary"))
        .args(["--exact", "host::cli::child_host_process", "--nocapture"])
        .env(CHILD_ARGS, args.join("\t"))
        .stdout(std::process::Stdio::null())
        .output()
        .expect("run the child");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Beyond the particle number up to which the FIRE end is measured to be the faster one, a run
/// says so on stderr before it starts, and points to the damped end; at that number, or with
/// the damped end, it does not.
#[test]
fn a_fire_job_beyond_its_measured_size_says_so() {
    let note = "note: above 3000 particles the FIRE end can take more steps than --relax damped";
    for (particles, relax, noted) in [
        ("3001", "fire", true),
        ("3000", "fire", false),
        ("3001", "damped", false),
    ] {
        let out = tmp(&format!("size-note-{particles}-{relax}"));
        let (_, stderr) = host_stderr(&[
            "run",
            "--alpha",
            "1",
            "--particles",
            particles,
            "--relax",
            relax,
            "--max-steps",
            "1000",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            stderr.contains(note),
            noted,
            "{particles} {relax}: {stderr}"
        );
        if noted {
            assert!(stderr.contains("(REPRODUCTION.md); --particles is 3001"));
        }
        let _ = fs::remove_dir_all(&out);
    }
}
