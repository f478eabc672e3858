//! Runs packings (one, or a sweep over α and seeds) into an output directory, resuming what a
//! previous run left: finished packings are skipped, unfinished ones continue from their
//! checkpoint, and the result is the same bits as an uninterrupted run.

pub(crate) mod convergence;
pub(crate) mod merge;
pub(crate) mod record;
pub(crate) mod resume;
mod tables;

pub use tables::{load_packing, write_tables};

use crate::analysis::outputs::finish;
use crate::analysis::summary::SummaryRow;
use crate::config::RunConfig;
use crate::engine::threaded::thread_share::ThreadShare;
use crate::error::{Error, InputError};
use crate::io::atomic;
use crate::io::checkpoint::encode;
use crate::io::out_lock::OutLock;
use crate::protocol::progress::Reporter;
use crate::protocol::relax_settings::{fire_size_note, Method};
use crate::protocol::{pack, Hooks, RunError, Watch};
use crate::setup::limits::{check_memory, validate_threads};
use crate::setup::packing::check_particles;
use crate::sweep::record::{PackingEntry, SweepRecord};
use crate::sweep::resume::{plan, Start};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a worker thread leaves the outcome of one packing.
type Slot = std::sync::Mutex<Option<Result<SummaryRow, Error>>>;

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
    /// How much progress to show.
    pub progress: crate::protocol::progress::Verbosity,
    /// Directory name of each job; empty: `alpha-<α>` (or `alpha-<α>-seed-<s>`).
    pub labels: Vec<String>,
    /// Discard what the packing directories hold instead of refusing another job's packing.
    pub restart: bool,
    /// The whole sweep, when this is one share of it ([`Sweep::share`]).
    pub whole: Option<SweepRecord>,
}

/// Directory of one packing: `alpha-<α>` (`psd` for a requested size distribution) when the
/// sweep has one seed, else with `-seed-<s>` appended.
pub fn packing_dir(out: &Path, cfg: &RunConfig, several_seeds: bool) -> PathBuf {
    let sizes = match cfg.sizes {
        crate::setup::sizes::Sizes::Paper => format!("alpha-{}", cfg.alpha),
        crate::setup::sizes::Sizes::Given(_) => "psd".to_string(),
    };
    if several_seeds {
        out.join(format!("{sizes}-seed-{}", cfg.seed))
    } else {
        out.join(sizes)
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
            crate::setup::physics::validate_alpha(j.alpha)?;
            j.physics.validate()?;
            j.numerics.validate()?;
            j.stop.validate()?;
            j.relax.validate()?;
            j.sizes.validate()?;
            if j.contact_law != polypack_core::contact_law::VERSION {
                return Err(InputError(format!(
                    "contact_law = {} is not allowed: this build computes contact law {} only (the configuration is the record of an older build; to compute its packing with this one, set contact_law = {1} in it)",
                    j.contact_law,
                    polypack_core::contact_law::VERSION
                )));
            }
            check_particles(&j.sizes, j.alpha, j.particles, self.force)?;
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
    pub fn run_parallel(&self, threads: usize) -> Result<Vec<SummaryRow>, Error> {
        self.validate(threads)?;
        let lock = OutLock::acquire(&self.out)?;
        self.run_locked(&lock, threads)
    }

    /// Runs the packings on up to `threads` worker threads (each packing is independent and
    /// deterministic, so the results do not depend on `threads`), then writes the sweep
    /// tables in job order; returns the summary rows. Every packing directory is checked
    /// first (`resume::plan`): a refusal leaves every file as it was. Call after
    /// [`Sweep::validate`], holding the lock of the output directory.
    pub fn run_locked(&self, lock: &OutLock, threads: usize) -> Result<Vec<SummaryRow>, Error> {
        debug_assert_eq!(lock.dir(), self.out.as_path());
        let several = self.several_seeds();
        let starts = (0..self.jobs.len())
            .map(|k| plan(&self.jobs[k], &self.dir_of(k, several), self.restart))
            .map(|s| s.map(|s| std::sync::Mutex::new(Some(s))))
            .collect::<Result<Vec<_>, InputError>>()?;
        atomic::write(
            &self.out.join(crate::sweep::record::FILE),
            self.record().to_toml().as_bytes(),
        )
        .map_err(|e| Error::Run(format!("{}: {e}", self.out.display())))?;
        let reporter = Reporter::new(self.progress);
        let fire_jobs = self.jobs.iter().filter(|j| j.relax.method == Method::Fire);
        if let Some(note) = fire_jobs
            .map(|j| j.particles)
            .max()
            .and_then(fire_size_note)
        {
            reporter.note(&note);
        }
        let next = std::sync::atomic::AtomicUsize::new(0);
        let results: Vec<Slot> = self
            .jobs
            .iter()
            .map(|_| std::sync::Mutex::new(None))
            .collect();
        // Packings first (they are independent); threads left over, and those of runners
        // with no packing left, step the running packings in parallel (bit-identical either
        // way; see `crate::engine::threaded::thread_share`).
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
                            None => Err(Error::Run("a sweep worker failed".into())),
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
                    return Err(Error::Run(format!(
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
    ) -> Result<SummaryRow, Error> {
        let io = |e: io::Error| Error::Run(format!("{}: {e}", dir.display()));
        let remove = |name: &str| match fs::remove_file(dir.join(name)) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => Err(io(e)),
            _ => Ok(()),
        };
        let resumed = match start {
            Start::Finished(row) => {
                let row = *row;
                reporter.note(&format!(
                    "alpha {} seed {}: finished earlier, skipped",
                    cfg.alpha, cfg.seed
                ));
                return Ok(row);
            }
            Start::Resume(c) => Some(*c),
            Start::Fresh => None,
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
        if let crate::setup::sizes::Sizes::Given(g) = &cfg.sizes {
            reporter.note(&format!(
                "alpha {} seed {}: {}",
                cfg.alpha,
                cfg.seed,
                crate::setup::sizes::describe(g, cfg.physics.d_max)
            ));
        }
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
        let save_at =
            |p: &crate::setup::packing::Packing, w: &Watch, wall: f64| -> io::Result<()> {
                atomic::write(&ckpt, &encode(p, w, id))?;
                atomic::write(&dir.join("wall_time.txt"), format!("{wall}").as_bytes())
            };
        let mut save = |p: &crate::setup::packing::Packing, w: &Watch| {
            save_at(p, w, wall_before + start.elapsed().as_secs_f64())
        };
        let live = reporter.packing();
        let mut progress = |pr: &crate::protocol::Progress| live.update(pr);
        let finished_before = watch.finished(&cfg.stop, cfg.relax.method);
        pack(
            &mut p,
            &cfg.stop,
            &cfg.relax,
            &mut watch,
            &mut Hooks {
                checkpoint_every: CHECKPOINT_EVERY,
                checkpoint: &mut save,
                progress: &mut progress,
                interrupted: &crate::protocol::interrupt::requested,
            },
        )
        .map_err(|e| {
            let msg = format!("alpha {} seed {}: {e}", cfg.alpha, cfg.seed);
            match e {
                RunError::Interrupted { .. } => Error::Interrupted(msg),
                _ => Error::Run(msg),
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
