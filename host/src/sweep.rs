//! Runs packings (one, or a sweep over α and seeds) into an output directory, resuming what a
//! previous run left: finished packings are skipped, unfinished ones continue from their
//! checkpoint, and the result is the same bits as an uninterrupted run.

use crate::atomic;
use crate::config::RunConfig;
use crate::packing::check_particles;
use crate::progress::Reporter;
use crate::protocol::{checkpoint_bytes, compact, restore, Phase, Watch};
use crate::report::{finish, BY_SIZE_HEADER, CONNECTIVITY_HEADER, SUMMARY_HEADER};
use crate::scene::InputError;
use crate::thread_share::ThreadShare;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a worker thread leaves the outcome of one packing.
type Slot = std::sync::Mutex<Option<Result<Vec<String>, SweepError>>>;

/// Checks between checkpoints.
pub const CHECKPOINT_EVERY: u64 = 20;

/// A sweep: the configurations of its packings, in order.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Packings.
    pub jobs: Vec<RunConfig>,
    /// Output directory.
    pub out: PathBuf,
    /// Refuse-to-run check of Table 1 overridden.
    pub force: bool,
    /// No progress lines.
    pub quiet: bool,
    /// Directory name of each job; empty: `alpha-<α>` (or `alpha-<α>-seed-<s>`).
    pub labels: Vec<String>,
}

/// Why a sweep stopped.
#[derive(Debug)]
pub enum SweepError {
    /// Bad input (exit code 2).
    Input(InputError),
    /// A packing failed (exit code 1).
    Run(String),
}

impl From<InputError> for SweepError {
    fn from(e: InputError) -> Self {
        SweepError::Input(e)
    }
}

/// Directory of one packing: `alpha-<α>` when the sweep has one seed, else
/// `alpha-<α>-seed-<s>`.
pub fn packing_dir(out: &Path, cfg: &RunConfig, several_seeds: bool) -> PathBuf {
    if several_seeds {
        out.join(format!("alpha-{}-seed-{}", cfg.alpha, cfg.seed))
    } else {
        out.join(format!("alpha-{}", cfg.alpha))
    }
}

/// Makes sure `out` exists and is writable before anything runs.
pub fn prepare_out(out: &Path) -> Result<(), InputError> {
    let unwritable = |e: io::Error| {
        InputError(format!(
            "--out = {} is not a writable directory: {e}",
            out.display()
        ))
    };
    fs::create_dir_all(out).map_err(unwritable)?;
    let probe = out.join(".polypack-write-test");
    fs::write(&probe, b"").map_err(unwritable)?;
    fs::remove_file(&probe).map_err(unwritable)?;
    Ok(())
}

impl Sweep {
    /// Share `i` of `n` (1-based) of the packings: packing `k` (sweep order) goes to share
    /// `k mod n + 1`. Each keeps the directory name it has in the whole sweep.
    pub fn share(mut self, i: usize, n: usize) -> Sweep {
        let seeds: std::collections::BTreeSet<u64> = self.jobs.iter().map(|j| j.seed).collect();
        let several = seeds.len() > 1;
        let names: Vec<String> = (0..self.jobs.len())
            .map(|k| self.dir_of(k, several))
            .map(|d| {
                d.file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default()
            })
            .collect();
        let keep = |k: &usize| k % n + 1 == i;
        self.labels = names
            .into_iter()
            .enumerate()
            .filter(|(k, _)| keep(k))
            .map(|(_, l)| l)
            .collect();
        self.jobs = std::mem::take(&mut self.jobs)
            .into_iter()
            .enumerate()
            .filter(|(k, _)| keep(k))
            .map(|(_, j)| j)
            .collect();
        self
    }

    /// Validates every job up front, so bad input fails before anything is written.
    pub fn validate(&self) -> Result<(), InputError> {
        for j in &self.jobs {
            crate::scene::validate_alpha(j.alpha)?;
            j.physics.validate()?;
            j.numerics.validate()?;
            j.stop.validate()?;
            check_particles(j.alpha, j.particles, self.force)?;
        }
        Ok(())
    }

    /// Runs every packing on one thread, then writes the sweep tables.
    pub fn run(&self) -> Result<Vec<Vec<String>>, SweepError> {
        self.run_parallel(1)
    }

    /// Runs the packings on up to `threads` worker threads (each packing is independent and
    /// deterministic, so the results do not depend on `threads`), then writes the sweep
    /// tables in job order. Returns the summary rows.
    pub fn run_parallel(&self, threads: usize) -> Result<Vec<Vec<String>>, SweepError> {
        self.validate()?;
        prepare_out(&self.out)?;
        let seeds: std::collections::BTreeSet<u64> = self.jobs.iter().map(|j| j.seed).collect();
        let several = seeds.len() > 1;
        let reporter = Reporter::new(self.quiet);
        let next = std::sync::atomic::AtomicUsize::new(0);
        let results: Vec<Slot> = self
            .jobs
            .iter()
            .map(|_| std::sync::Mutex::new(None))
            .collect();
        // Packings first (they are independent); threads left over, and those of runners
        // with no packing left, step the running packings in parallel (bit-identical either
        // way; see `crate::thread_share`).
        let workers = threads.clamp(1, self.jobs.len().max(1));
        let share = std::sync::Arc::new(ThreadShare::new(threads, workers));
        std::thread::scope(|s| {
            for _ in 0..workers {
                s.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(cfg) = self.jobs.get(k) else { break };
                        let r =
                            self.run_one(cfg, &self.dir_of(k, several), share.clone(), &reporter);
                        let failed = r.is_err();
                        if let Ok(mut slot) = results[k].lock() {
                            *slot = Some(r);
                        }
                        if failed {
                            break;
                        }
                    }
                    share.leave();
                });
            }
        });
        let mut finished = Vec::new();
        for (k, (cfg, slot)) in self.jobs.iter().zip(results).enumerate() {
            let r = slot.into_inner().ok().flatten();
            let row = match r {
                Some(r) => r?,
                None => {
                    return Err(SweepError::Run(format!(
                        "alpha {} seed {}: not run (an earlier packing failed)",
                        cfg.alpha, cfg.seed
                    )))
                }
            };
            finished.push((self.dir_of(k, several), row));
        }
        write_tables(&self.out, &finished)?;
        Ok(finished.into_iter().map(|(_, r)| r).collect())
    }

    fn dir_of(&self, k: usize, several_seeds: bool) -> PathBuf {
        match self.labels.get(k) {
            Some(label) => self.out.join(label),
            None => packing_dir(&self.out, &self.jobs[k], several_seeds),
        }
    }

    fn run_one(
        &self,
        cfg: &RunConfig,
        dir: &Path,
        share: std::sync::Arc<ThreadShare>,
        reporter: &Reporter,
    ) -> Result<Vec<String>, SweepError> {
        let io = |e: io::Error| SweepError::Run(format!("{}: {e}", dir.display()));
        fs::create_dir_all(dir).map_err(io)?;
        let toml = cfg.to_toml();
        let cfg_path = dir.join("config.toml");
        let result = dir.join("result.csv");
        let ckpt = dir.join("checkpoint.bin");
        let same_text = fs::read_to_string(&cfg_path).is_ok_and(|old| old == toml);
        let record = read_record(&cfg_path, cfg);
        let same_job = same_text || record.as_ref() == Some(cfg);
        // The same compaction with another settle phase (or none): its checkpoint is reused
        // if it is still compacting, or finished the compaction without settling.
        let same_compaction = !same_job && record.as_ref().is_some_and(|r| r.same_compaction(cfg));
        if same_job && !same_text {
            // Written by an older polypack with fewer keys (the missing ones at the defaults
            // it ran with): the same job; the record is brought up to date.
            atomic::write(&cfg_path, toml.as_bytes()).map_err(io)?;
        }
        if !same_job {
            // A different (or no) job was here: start afresh, or from its compaction.
            let _ = fs::remove_file(&result);
            if !same_compaction {
                let _ = fs::remove_file(&ckpt);
            }
            atomic::write(&cfg_path, toml.as_bytes()).map_err(io)?;
        }
        // A finished packing is skipped, unless its bulky outputs (not committed) are gone:
        // then its final checkpoint is restored and they are written again, the same bits.
        // A result written by an older polypack with other columns is analysed again too.
        if same_job && result.exists() && dir.join("particles.csv").exists() {
            let rows = read_rows(&result).map_err(io)?;
            if let Some(r) = rows
                .into_iter()
                .next()
                .filter(|r| r.len() == SUMMARY_HEADER.len())
            {
                reporter.note(&format!(
                    "alpha {} seed {}: finished earlier, skipped",
                    cfg.alpha, cfg.seed
                ));
                return Ok(r);
            }
        }
        let mut p = cfg.setup()?;
        p.sim.share_threads(share);
        if let Some(path) = &cfg.init {
            let text = fs::read_to_string(path).map_err(|e| {
                SweepError::Input(InputError(format!("--init {}: {e}", path.display())))
            })?;
            let data = crate::lammps::parse_data(&text, path)?;
            crate::lammps::load_state(&mut p, &data, path)?;
        }
        let mut watch = Watch::default();
        let mut wall_before = 0.0;
        if (same_job || same_compaction) && ckpt.exists() {
            let bytes = fs::read(&ckpt).map_err(io)?;
            let mut resumed = p.clone();
            watch = restore(&mut resumed, &bytes)
                .map_err(|e| SweepError::Run(format!("{}: {e}", ckpt.display())))?;
            if same_compaction && watch.phase == Phase::Settle {
                // Settled under other settings: only the compaction was the same, and its end
                // is not kept. Start afresh.
                watch = Watch::default();
            } else {
                p = resumed;
            }
        }
        if p.sim.steps > 0 {
            wall_before = fs::read_to_string(dir.join("wall_time.txt"))
                .ok()
                .and_then(|s| s.trim().parse().ok())
                .unwrap_or(0.0);
            reporter.note(&format!(
                "alpha {} seed {}: resuming from step {}",
                cfg.alpha, cfg.seed, p.sim.steps
            ));
        }
        let start = Instant::now();
        // The checkpoint and the wall time it took to get there, written together.
        let save_at = |p: &crate::packing::Packing, w: &Watch, wall: f64| -> io::Result<()> {
            atomic::write(&ckpt, &checkpoint_bytes(p, w))?;
            atomic::write(&dir.join("wall_time.txt"), format!("{wall}").as_bytes())
        };
        let mut save = |p: &crate::packing::Packing, w: &Watch| {
            save_at(p, w, wall_before + start.elapsed().as_secs_f64())
        };
        let live = reporter.packing(cfg.stop.max_steps);
        let mut progress = |pr: &crate::protocol::Progress| live.update(pr);
        let finished_before = watch.finished(&cfg.stop);
        compact(
            &mut p,
            &cfg.stop,
            &mut watch,
            CHECKPOINT_EVERY,
            &mut save,
            &mut progress,
        )
        .map_err(|e| SweepError::Run(format!("alpha {} seed {}: {e}", cfg.alpha, cfg.seed)))?;
        // Regenerating the outputs of a finished packing adds nothing to its compaction time.
        // The final checkpoint records the same wall time as the result row, so a later
        // re-analysis from it reports that time exactly.
        let wall = if finished_before {
            wall_before
        } else {
            let wall = wall_before + start.elapsed().as_secs_f64();
            save_at(&p, &watch, wall).map_err(io)?;
            wall
        };
        let done = finish(&mut p, dir, wall).map_err(io)?;
        drop(live);
        reporter.note(&format!(
            "alpha {} seed {}: done in {} steps, phi {:.4} z_mech {:.3} hash {:016x}",
            cfg.alpha, cfg.seed, p.sim.steps, done.structure.phi, done.structure.z_mech, done.hash
        ));
        Ok(done.row)
    }
}

/// Writes a sweep's tables into `out` from its finished packings (directory and summary row,
/// in job order): `summary.csv`; `connectivity.csv`, `connectivity_bulk.csv` and
/// `connectivity_by_size.csv` gathered from the packing directories; `summary_stats.csv`,
/// the per-α statistics over seeds of those tables; and `paper_comparison.md`, the paper's
/// numbers next to them.
pub fn write_tables(out: &Path, finished: &[(PathBuf, Vec<String>)]) -> Result<(), SweepError> {
    let io = |e: io::Error| SweepError::Run(format!("writing sweep tables: {e}"));
    let rows: Vec<&Vec<String>> = finished.iter().map(|(_, r)| r).collect();
    atomic::write_csv(&out.join("summary.csv"), SUMMARY_HEADER, &rows).map_err(io)?;
    for (name, header) in [
        ("connectivity.csv", CONNECTIVITY_HEADER),
        ("connectivity_bulk.csv", CONNECTIVITY_HEADER),
        ("connectivity_by_size.csv", BY_SIZE_HEADER),
    ] {
        let mut gathered = Vec::new();
        for (dir, _) in finished {
            gathered
                .extend(read_rows(&dir.join(name)).map_err(|e| SweepError::Run(e.to_string()))?);
        }
        atomic::write_csv(&out.join(name), header, &gathered).map_err(io)?;
    }
    let stats = crate::seed_stats::rows(out).map_err(|e| SweepError::Run(e.to_string()))?;
    atomic::write_csv(
        &out.join("summary_stats.csv"),
        crate::seed_stats::STATS_HEADER,
        &stats,
    )
    .map_err(io)?;
    atomic::write(
        &out.join("paper_comparison.md"),
        crate::comparison::markdown(&stats).as_bytes(),
    )
    .map_err(io)?;
    Ok(())
}

/// The job recorded in the configuration file at `path` (read as `--config` reads it), for
/// comparing with `cfg`; `None` if there is none.
fn read_record(path: &Path, cfg: &RunConfig) -> Option<RunConfig> {
    let settings = crate::config_file::read(path).ok()?;
    let mut old = RunConfig::default();
    settings.apply(&mut old);
    // The --init path is not recorded, only its file's hash.
    old.init = cfg.init.clone();
    Some(old)
}

/// The packing saved in a packing directory: its `config.toml` set up again and its
/// `checkpoint.bin` restored (for exports, benchmarks and profiling of a finished state).
pub fn load_packing(dir: &Path) -> Result<(RunConfig, crate::packing::Packing), InputError> {
    let settings = crate::config_file::read(&dir.join("config.toml"))?;
    let mut cfg = RunConfig::default();
    settings.apply(&mut cfg);
    if cfg.init_fnv != 0 {
        // Its box and classes came from the --init file, which the directory does not hold.
        return Err(InputError(format!(
            "{}: started from an --init file, which cannot be reloaded from the directory yet",
            dir.display()
        )));
    }
    let mut p = cfg.setup()?;
    let ckpt = dir.join("checkpoint.bin");
    let bad = |e: String| InputError(format!("{}: {e}", ckpt.display()));
    let bytes = fs::read(&ckpt).map_err(|e| bad(e.to_string()))?;
    restore(&mut p, &bytes).map_err(bad)?;
    Ok((cfg, p))
}

/// Data rows of a CSV file (header skipped).
pub fn read_rows(path: &Path) -> io::Result<Vec<Vec<String>>> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| io::Error::other(format!("{}: {e}", path.display())))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| io::Error::other(format!("{}: {e}", path.display())))?;
        out.push(rec.iter().map(str::to_string).collect());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A configuration file from an older polypack, without a key added since (here
    /// `gravity`, at its default), is the same job; a changed value is not.
    #[test]
    fn an_older_record_without_a_new_key_is_the_same_job() {
        let dir = std::env::temp_dir().join(format!("polypack-same-config-{}", std::process::id()));
        fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("config.toml");
        let cfg = RunConfig::default();
        let without = |key: &str| -> String {
            cfg.to_toml()
                .lines()
                .filter(|l| !l.starts_with(key))
                .map(|l| format!("{l}\n"))
                .collect()
        };
        let old = without("gravity");
        assert_ne!(old, cfg.to_toml());
        fs::write(&path, &old).expect("write");
        assert_eq!(read_record(&path, &cfg).as_ref(), Some(&cfg));
        let mut other = cfg.clone();
        other.physics.gravity = 9.81;
        assert_ne!(read_record(&path, &other).as_ref(), Some(&other));
        other = cfg.clone();
        other.stop.pc_tol = 1e-3;
        assert_ne!(read_record(&path, &other).as_ref(), Some(&other));
        // A record from before the settle phase ran without one: not today's job, but the
        // same compaction.
        fs::write(&path, without("settle_drag").replace("wall_tol", "#")).expect("write");
        let record = read_record(&path, &cfg).expect("record");
        assert_ne!(record, cfg);
        assert_eq!((record.stop.settle_drag, record.stop.wall_tol), (0.0, 0.0));
        assert!(record.same_compaction(&cfg));
        assert!(!record.same_compaction(&other));
        fs::remove_dir_all(&dir).expect("clean up");
    }
}
