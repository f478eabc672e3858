//! Runs packings (one, or a sweep over α and seeds) into an output directory, resuming what a
//! previous run left: finished packings are skipped, unfinished ones continue from their
//! checkpoint, and the result is the same bits as an uninterrupted run.

use crate::atomic;
use crate::checkpoint::{encode, restore};
use crate::config::RunConfig;
use crate::limits::{check_memory, validate_threads};
use crate::out_lock::OutLock;
use crate::packing::check_particles;
use crate::progress::Reporter;
use crate::protocol::{compact, RunError, Watch};
use crate::report::{finish, BY_SIZE_HEADER, CONNECTIVITY_HEADER, SUMMARY_HEADER};
use crate::resume::{plan, Start};
use crate::scene::InputError;
use crate::sweep_record::{PackingEntry, SweepRecord};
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
    /// Discard what the packing directories hold instead of refusing another job's packing.
    pub restart: bool,
    /// The whole sweep, when this is one share of it ([`Sweep::share`]).
    pub whole: Option<SweepRecord>,
}

/// Why a sweep stopped.
#[derive(Debug)]
pub enum SweepError {
    /// Bad input (exit code 2).
    Input(InputError),
    /// A packing failed (exit code 1).
    Run(String),
    /// Stopped by SIGINT or SIGTERM after writing its checkpoint (exit code 130).
    Interrupted(String),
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

impl Sweep {
    /// Share `i` of `n` (1-based) of the packings: packing `k` (sweep order) goes to share
    /// `k mod n + 1`. Each keeps the directory name it has in the whole sweep.
    pub fn share(mut self, i: usize, n: usize) -> Sweep {
        let mut whole = self.record();
        whole.shard = Some([i, n]);
        self.whole = Some(whole);
        let several = self.several_seeds();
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

    /// The record of this sweep's packings (`sweep.toml`).
    pub fn record(&self) -> SweepRecord {
        if let Some(whole) = &self.whole {
            return whole.clone();
        }
        let several = self.several_seeds();
        let packing = (0..self.jobs.len())
            .map(|k| PackingEntry {
                dir: self
                    .dir_of(k, several)
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                alpha: self.jobs[k].alpha,
                seed: self.jobs[k].seed,
                job: format!("{:016x}", self.jobs[k].identity().job),
            })
            .collect();
        SweepRecord {
            shard: None,
            packing,
        }
    }

    fn several_seeds(&self) -> bool {
        let seeds: std::collections::BTreeSet<u64> = self.jobs.iter().map(|j| j.seed).collect();
        seeds.len() > 1
    }

    /// Validates every job up front, reading but never writing: every flag, the memory the
    /// packings need, and each scene as the core will build it (time-step bound, fixed-point
    /// ranges, an `--init` file), so bad input fails before anything is written.
    pub fn validate(&self, threads: usize) -> Result<(), InputError> {
        validate_threads(threads)?;
        for j in &self.jobs {
            crate::scene::validate_alpha(j.alpha)?;
            j.physics.validate()?;
            j.numerics.validate()?;
            j.stop.validate()?;
            check_particles(j.alpha, j.particles, self.force)?;
        }
        let concurrent = threads.min(self.jobs.len()).max(1);
        let largest = self.jobs.iter().map(|j| j.particles).max().unwrap_or(0);
        check_memory(largest, concurrent, threads)?;
        for j in &self.jobs {
            j.prepare()?;
        }
        Ok(())
    }

    /// Validates, locks the output directory and runs the packings ([`Sweep::run_locked`]).
    pub fn run_parallel(&self, threads: usize) -> Result<Vec<Vec<String>>, SweepError> {
        self.validate(threads)?;
        let lock = OutLock::acquire(&self.out)?;
        self.run_locked(&lock, threads)
    }

    /// Runs the packings on up to `threads` worker threads (each packing is independent and
    /// deterministic, so the results do not depend on `threads`), then writes the sweep
    /// tables in job order; returns the summary rows. Every packing directory is checked
    /// first ([`plan`]): a refusal leaves every file as it was. Call after
    /// [`Sweep::validate`], holding the lock of the output directory.
    pub fn run_locked(
        &self,
        lock: &OutLock,
        threads: usize,
    ) -> Result<Vec<Vec<String>>, SweepError> {
        debug_assert_eq!(lock.dir(), self.out.as_path());
        let several = self.several_seeds();
        let starts = (0..self.jobs.len())
            .map(|k| plan(&self.jobs[k], &self.dir_of(k, several), self.restart))
            .map(|s| s.map(|s| std::sync::Mutex::new(Some(s))))
            .collect::<Result<Vec<_>, InputError>>()?;
        atomic::write(
            &self.out.join(crate::sweep_record::FILE),
            self.record().to_toml().as_bytes(),
        )
        .map_err(|e| SweepError::Run(format!("{}: {e}", self.out.display())))?;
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
                        let start = starts[k].lock().ok().and_then(|mut s| s.take());
                        let r = match start {
                            Some(start) => self.run_one(
                                cfg,
                                &self.dir_of(k, several),
                                start,
                                share.clone(),
                                &reporter,
                            ),
                            None => Err(SweepError::Run("a sweep worker failed".into())),
                        };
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
        start: Start,
        share: std::sync::Arc<ThreadShare>,
        reporter: &Reporter,
    ) -> Result<Vec<String>, SweepError> {
        let io = |e: io::Error| SweepError::Run(format!("{}: {e}", dir.display()));
        let remove = |name: &str| match fs::remove_file(dir.join(name)) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => Err(io(e)),
            _ => Ok(()),
        };
        let resumed = match start {
            Start::Finished(row) => {
                reporter.note(&format!(
                    "alpha {} seed {}: finished earlier, skipped",
                    cfg.alpha, cfg.seed
                ));
                return Ok(row);
            }
            Start::Resume(c) => Some(*c),
            Start::Fresh { .. } => None,
        };
        // A stale result goes before the new record is written, so that no moment shows one
        // job's record beside another's result; a stale checkpoint goes too.
        remove("result.csv")?;
        if resumed.is_none() {
            remove("checkpoint.bin")?;
            remove("wall_time.txt")?;
        }
        fs::create_dir_all(dir).map_err(io)?;
        atomic::write(&dir.join("config.toml"), cfg.to_toml().as_bytes()).map_err(io)?;
        let mut p = cfg.prepare()?;
        p.sim.share_threads(share);
        let id = cfg.identity();
        let mut watch = Watch::default();
        let mut wall_before = 0.0;
        if let Some(c) = resumed {
            watch = c.apply(&mut p);
            wall_before = fs::read_to_string(dir.join("wall_time.txt"))
                .ok()
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|w| w.is_finite() && *w >= 0.0)
                .unwrap_or(0.0);
            reporter.note(&format!(
                "alpha {} seed {}: resuming from step {}",
                cfg.alpha, cfg.seed, p.sim.steps
            ));
        }
        let start = Instant::now();
        let ckpt = dir.join("checkpoint.bin");
        // The checkpoint and the wall time it took to get there, written together.
        let save_at = |p: &crate::packing::Packing, w: &Watch, wall: f64| -> io::Result<()> {
            atomic::write(&ckpt, &encode(p, w, id))?;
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
            &crate::interrupt::requested,
        )
        .map_err(|e| {
            let msg = format!("alpha {} seed {}: {e}", cfg.alpha, cfg.seed);
            match e {
                RunError::Interrupted { .. } => SweepError::Interrupted(msg),
                _ => SweepError::Run(msg),
            }
        })?;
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

/// The packing saved in a packing directory: its `config.toml` set up again and its
/// `checkpoint.bin` restored, which must belong to that configuration (for exports,
/// benchmarks and profiling of a finished state).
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
    check_particles(cfg.alpha, cfg.particles, true)?;
    check_memory(cfg.particles, 1, 1)?;
    let mut p = cfg.setup()?;
    let ckpt = dir.join("checkpoint.bin");
    let bad = |e: String| InputError(format!("{}: {e}", ckpt.display()));
    let bytes = fs::read(&ckpt).map_err(|e| bad(e.to_string()))?;
    restore(&mut p, &bytes, cfg.identity()).map_err(|e| {
        bad(format!(
            "{e}; rerun the packing there (the same command, with --restart) to write a checkpoint of its job"
        ))
    })?;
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
