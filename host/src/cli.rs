//! Command-line interface of the `host` binary.

use crate::config::RunConfig;
use crate::out_lock::OutLock;
use crate::packing::Numerics;
use crate::protocol::StopCriterion;
use crate::scene::{self, Physics};
use crate::scene::{class_diameters, min_class_counts, np_min, InputError, CLASSES, MIN_PER_CLASS};
use crate::spec;
use crate::sweep::{Sweep, SweepError};
use clap::parser::ValueSource;
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};
use std::ffi::OsString;
use std::fmt::Write as _;
use std::path::PathBuf;

/// polypack: jammed packings of frictionless polydisperse spheres, bit-reproducible.
#[derive(Debug, Parser)]
#[command(
    name = "host",
    version,
    about,
    after_help = "Examples:\n  host sweep --alpha 1..5 --particles 3000 --force --out out/quick\n  host sweep --alpha 1..5 --seeds 1..3 --out results/paper\n  host run --alpha 3 --particles 5000 --out out/a3\n  host table1"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build one packing.
    #[command(allow_negative_numbers = true)]
    Run {
        /// Size ratio d_max / d_min (>= 1).
        #[arg(long, default_value_t = 1.0)]
        alpha: f64,
        /// Placement seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Shared options.
        #[command(flatten)]
        common: Common,
    },
    /// Build packings for several size ratios (and seeds): the paper's study.
    #[command(allow_negative_numbers = true)]
    Sweep {
        /// Size ratios: A, A..B (step 1), A..B:STEP, or a,b,c.
        #[arg(long, default_value = "1..5")]
        alpha: String,
        /// Seeds: S, A..B or a,b,c.
        #[arg(long, default_value = "1")]
        seeds: String,
        /// Run only share I of N of the packings (I = 1..N; packing k of the sweep's order goes
        /// to share k mod N + 1); `host merge` joins the shares' directories.
        #[arg(long)]
        shard: Option<String>,
        /// Shared options.
        #[command(flatten)]
        common: Common,
    },
    /// Error against run time: one scene at a ladder of numerical settings against a tight
    /// reference; writes convergence.csv.
    #[command(allow_negative_numbers = true)]
    Convergence {
        /// Size ratio d_max / d_min (>= 1).
        #[arg(long, default_value_t = 3.0)]
        alpha: f64,
        /// Placement seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Shared options (the base of the ladder).
        #[command(flatten)]
        common: Common,
    },
    /// Redraw the figures (SVG, into DIR/figures/) from the CSV files of a run or sweep.
    Figures {
        /// Output directory of a finished `host run` or `host sweep`.
        dir: PathBuf,
        /// Size ratio of Fig. 5 (P_dc); default: the largest in the sweep.
        #[arg(long)]
        pdc_alpha: Option<f64>,
    },
    /// Print a configuration file: every key of a packing with its default and meaning.
    Config {
        /// Print the defaults (the only form so far).
        #[arg(long)]
        default: bool,
    },
    /// Write a packing's current state (its checkpoint) as a LAMMPS data file (atom_style
    /// sphere, SI units).
    ExportLammps {
        /// A packing directory (with config.toml and checkpoint.bin).
        dir: PathBuf,
        /// The data file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Join the output directories of `host sweep --shard I/N` runs into one sweep directory.
    Merge {
        /// Output directory of the merged sweep.
        #[arg(long)]
        out: PathBuf,
        /// The shard directories.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// No progress lines on stderr.
        #[arg(long)]
        quiet: bool,
    },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the paper's Table 1 (minimum particle numbers) as CSV.
    Table1,
}

/// Options shared by `run` and `sweep`.
#[derive(Debug, Args)]
pub struct Common {
    /// Number of particles per packing.
    #[arg(long, default_value_t = 25_000)]
    pub particles: usize,
    /// Run even if --particles is below N_p^min of Table 1.
    #[arg(long)]
    pub force: bool,
    /// Discard what a packing directory holds when it is not this job's packing (another
    /// configuration, or a missing or unreadable config.toml), instead of refusing.
    #[arg(long)]
    pub restart: bool,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Threads: packings of a sweep run concurrently, and threads left over step each packing in
    /// parallel; once no packing is left to start, the packings still running take the
    /// threads of finished ones (`run` uses them all for its one packing). Results are
    /// identical for any value.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Configuration file (TOML, as `host config --default` prints or a packing's
    /// config.toml); flags given on the command line override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start from this LAMMPS data file (atom_style sphere, SI units, as `write_data` or
    /// `host export-lammps` writes it) instead of a random gas; --particles follows it.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Normal stiffness k_n, N/m.
    #[arg(long, default_value_t = 1e6)]
    pub kn: f64,
    /// Normal damping c_n, kg/s.
    #[arg(long, default_value_t = 1500.0)]
    pub cn: f64,
    /// Particle density, kg/m^3.
    #[arg(long, default_value_t = 2500.0)]
    pub density: f64,
    /// Applied stress sigma_zz on the top wall, Pa.
    #[arg(long, default_value_t = 2e5)]
    pub sigma: f64,
    /// Largest diameter d_max, m (default: 1e-3 k_n / (4 sigma), so delta_max/d_max ~ 1e-3).
    #[arg(long)]
    pub d_max: Option<f64>,
    /// Gravity along -z on the particles, m/s^2 (the paper's protocol has none; the top
    /// wall's load stays sigma_zz alone).
    #[arg(long, default_value_t = 0.0)]
    pub gravity: f64,
    /// Time step as a fraction of the smallest-pair contact time.
    #[arg(long, default_value_t = Numerics::default().dt_factor)]
    pub dt_factor: f64,
    /// Verlet skin, in d_min.
    #[arg(long, default_value_t = Numerics::default().skin)]
    pub skin: f64,
    /// Top wall mass as a fraction of the total particle mass.
    #[arg(long, default_value_t = Numerics::default().wall_mass_ratio)]
    pub wall_mass_ratio: f64,
    /// Packing fraction of the initial random gas.
    #[arg(long, default_value_t = Numerics::default().gas_fraction)]
    pub gas_fraction: f64,
    /// Cap on each contact's damping ratio (0 = apply c_n literally).
    #[arg(long, default_value_t = Numerics::default().damping_ratio_cap)]
    pub damping_ratio_cap: f64,
    /// Background viscous drag rate on particles and top wall, times the smallest-pair
    /// contact time (0 = none; damps slow collective modes, bounds the wall speed).
    #[arg(long, default_value_t = Numerics::default().drag)]
    pub drag: f64,
    /// Cap on the top wall's speed, m/s (0 = none): bounds the compaction rate, so the wall
    /// does not slam into the forming packing.
    #[arg(long, default_value_t = Numerics::default().wall_speed_cap)]
    pub wall_speed_cap: f64,
    /// Steps between stop-criterion checks.
    #[arg(long, default_value_t = StopCriterion::default().check_every)]
    pub check_every: u64,
    /// Stop when KE < ke_tol * sigma * V ...
    #[arg(long, default_value_t = StopCriterion::default().ke_tol)]
    pub ke_tol: f64,
    /// ... and |d phi| between checks < phi_tol ...
    #[arg(long, default_value_t = StopCriterion::default().phi_tol)]
    pub phi_tol: f64,
    /// ... and contact-number changes between checks <= net_tol * N ...
    #[arg(long, default_value_t = StopCriterion::default().net_tol)]
    pub net_tol: f64,
    /// ... or the contact-number distribution P_c moved by <= pc_tol between checks
    /// (total-variation distance; weak contacts of a large packing flicker long after P_c is
    /// settled) ...
    #[arg(long, default_value_t = StopCriterion::default().pc_tol)]
    pub pc_tol: f64,
    /// ... for this many consecutive checks.
    #[arg(long, default_value_t = StopCriterion::default().window)]
    pub window: u32,
    /// Give up (exit code 1) after this many steps.
    #[arg(long, default_value_t = StopCriterion::default().max_steps)]
    pub max_steps: u64,
    /// Once those tests pass, settle: set the background drag to this (gamma times the
    /// smallest-pair contact time, like --drag; 0 = keep it) ...
    #[arg(long, default_value_t = StopCriterion::default().settle_drag)]
    pub settle_drag: f64,
    /// ... and stop when, with the tests above, the particles' force on the top wall is
    /// within wall_tol of the load for --window checks (0 = no wall test; with
    /// --settle-drag 0 too, no settle phase).
    #[arg(long, default_value_t = StopCriterion::default().wall_tol)]
    pub wall_tol: f64,
}

impl Common {
    /// The configuration of one packing: the flags, then the `--config` file's values for
    /// every key whose flag was not given (`explicit`: ids of flags on the command line).
    pub fn config(
        &self,
        alpha: f64,
        seed: u64,
        explicit: &[String],
    ) -> Result<RunConfig, InputError> {
        check_seed(seed)?;
        let mut c = self.flag_config(alpha, seed);
        let mut particles_from_file = false;
        if let Some(path) = &self.config {
            let file = crate::config_file::read(path)?;
            file.apply_unless(&mut c, |key| explicit.iter().any(|e| e == key));
            if !explicit.iter().any(|e| e == "d_max") && !file.has("physics", "d_max") {
                c.physics.d_max = scene::default_d_max(c.physics.stiffness, c.physics.stress);
            }
            particles_from_file = file.has("", "particles");
        }
        match &self.init {
            Some(path) => {
                let bytes = std::fs::read(path).map_err(|e| {
                    InputError(format!("--init {}: cannot read: {e}", path.display()))
                })?;
                let fnv = crate::config::init_fnv(&bytes);
                if c.init_fnv != 0 && c.init_fnv != fnv {
                    return Err(InputError(format!(
                        "--init {}: not the state this configuration started from (init_fnv {} in the file, {fnv} here)",
                        path.display(),
                        c.init_fnv
                    )));
                }
                let text = String::from_utf8_lossy(&bytes);
                let data = crate::lammps::parse_data(&text, path)?;
                if !explicit.iter().any(|e| e == "particles") && !particles_from_file {
                    c.particles = data.atoms.len();
                }
                if c.particles != data.atoms.len() {
                    return Err(InputError(format!(
                        "--init {} holds {} atoms, --particles is {}",
                        path.display(),
                        data.atoms.len(),
                        c.particles
                    )));
                }
                c.init = Some(path.clone());
                c.init_fnv = fnv;
            }
            None if c.init_fnv != 0 => {
                return Err(InputError(
                    "this configuration starts from an imported state (init_fnv): pass the same file with --init".into(),
                ))
            }
            None => {}
        }
        Ok(c)
    }

    /// The configuration from the flags alone.
    fn flag_config(&self, alpha: f64, seed: u64) -> RunConfig {
        RunConfig {
            alpha,
            particles: self.particles,
            seed,
            physics: Physics {
                stiffness: self.kn,
                damping: self.cn,
                density: self.density,
                stress: self.sigma,
                d_max: self
                    .d_max
                    .unwrap_or_else(|| scene::default_d_max(self.kn, self.sigma)),
                gravity: self.gravity,
            },
            numerics: Numerics {
                dt_factor: self.dt_factor,
                skin: self.skin,
                wall_mass_ratio: self.wall_mass_ratio,
                gas_fraction: self.gas_fraction,
                damping_ratio_cap: self.damping_ratio_cap,
                drag: self.drag,
                wall_speed_cap: self.wall_speed_cap,
            },
            stop: StopCriterion {
                check_every: self.check_every,
                ke_tol: self.ke_tol,
                phi_tol: self.phi_tol,
                net_tol: self.net_tol,
                pc_tol: self.pc_tol,
                window: self.window,
                max_steps: self.max_steps,
                settle_drag: self.settle_drag,
                wall_tol: self.wall_tol,
            },
            init: None,
            init_fnv: 0,
        }
    }
}

/// What a command printed and its exit code (0 ok, 1 a run failed, 2 bad input).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outcome {
    /// Exit code.
    pub code: u8,
    /// Standard output.
    pub stdout: String,
    /// Standard error (progress lines go straight to stderr and are not included).
    pub stderr: String,
}

/// Runs the command line `args` (program name first).
pub fn execute<I, T>(args: I) -> Outcome
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let parsed = Cli::command()
        .try_get_matches_from(args)
        .and_then(|m| Cli::from_arg_matches(&m).map(|c| (c, m)));
    let (cli, matches) = match parsed {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let text = e.render().to_string();
            return if code == 0 {
                Outcome {
                    code,
                    stdout: text,
                    stderr: String::new(),
                }
            } else {
                Outcome {
                    code,
                    stdout: String::new(),
                    stderr: text,
                }
            };
        }
    };
    // Flags given on the command line win over a --config file.
    let explicit: Vec<String> = matches
        .subcommand()
        .map(|(_, m)| {
            m.ids()
                .filter(|id| m.value_source(id.as_str()) == Some(ValueSource::CommandLine))
                .map(|id| id.to_string())
                .collect()
        })
        .unwrap_or_default();
    let mut stdout = String::new();
    let result = match cli.command {
        Command::Completions { shell } => {
            let mut buf = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "host", &mut buf);
            stdout.push_str(&String::from_utf8_lossy(&buf));
            Ok(())
        }
        Command::Config { default: _ } => {
            stdout.push_str(&default_config());
            Ok(())
        }
        Command::Table1 => {
            stdout.push_str(&table1());
            Ok(())
        }
        Command::Figures { dir, pdc_alpha } => {
            if dir.is_dir() {
                OutLock::acquire(&dir)
                    .map_err(SweepError::Input)
                    .and_then(|_lock| figures(&dir, pdc_alpha, false))
            } else {
                Err(SweepError::Input(InputError(format!(
                    "{} is not a directory (give the output directory of a run or sweep)",
                    dir.display()
                ))))
            }
        }
        Command::Run {
            alpha,
            seed,
            common,
        } => common
            .config(alpha, seed, &explicit)
            .map_err(SweepError::Input)
            .and_then(|c| {
                run(
                    Sweep {
                        jobs: vec![c],
                        out: common.out.clone(),
                        force: common.force,
                        quiet: common.quiet,
                        labels: Vec::new(),
                        restart: common.restart,
                        whole: None,
                    },
                    common.threads,
                    &mut stdout,
                )
            }),
        Command::ExportLammps { dir, out } => export_lammps(&dir, &out),
        Command::Merge { out, shards, quiet } => {
            crate::merge::merge(&out, &shards).and_then(|(rows, _lock)| {
                figures(&out, None, quiet)?;
                print_rows(&rows, &mut stdout);
                Ok(())
            })
        }
        Command::Sweep {
            alpha,
            seeds,
            shard,
            common,
        } => jobs(&alpha, &seeds, &common, &explicit)
            .and_then(|s| match &shard {
                Some(text) => spec::shard(text).map(|(i, n)| s.share(i, n)),
                None => Ok(s),
            })
            .map_err(SweepError::Input)
            .and_then(|s| run(s, common.threads, &mut stdout)),
        Command::Convergence {
            alpha,
            seed,
            common,
        } => common
            .config(alpha, seed, &explicit)
            .map_err(SweepError::Input)
            .and_then(|c| {
                crate::convergence::run(
                    &c,
                    common.out.clone(),
                    common.force,
                    common.quiet,
                    common.threads,
                )
            })
            .map(|t| stdout.push_str(&t)),
    };
    match result {
        Ok(()) => Outcome {
            code: 0,
            stdout,
            stderr: String::new(),
        },
        Err(SweepError::Input(e)) => Outcome {
            code: 2,
            stdout,
            stderr: format!("error: {e}\n"),
        },
        Err(SweepError::Run(e)) => Outcome {
            code: 1,
            stdout,
            stderr: format!("error: {e}\n"),
        },
        Err(SweepError::Interrupted(e)) => Outcome {
            code: 130,
            stdout,
            stderr: format!("error: {e}\n"),
        },
    }
}

/// Seeds are TOML integers in a packing's record: at most `i64::MAX`.
fn check_seed(seed: u64) -> Result<(), InputError> {
    if seed > i64::MAX as u64 {
        return Err(InputError(format!(
            "--seed = {seed} is not allowed: must be in 0..={}",
            i64::MAX
        )));
    }
    Ok(())
}

/// The paper's Table 1 as CSV (per-class counts rounded down in f64).
pub fn table1() -> String {
    let mut s = String::from("alpha,classes,min_per_class,np_min\n");
    for alpha in 1..=5 {
        let a = f64::from(alpha);
        let classes = if alpha == 1 { 1 } else { CLASSES };
        debug_assert_eq!(class_diameters(a).len(), classes);
        debug_assert_eq!(min_class_counts(a).len(), classes);
        let min = np_min(a).map_or("-".to_string(), |n| n.to_string());
        let _ = writeln!(s, "{alpha},{classes},{MIN_PER_CLASS},{min}");
    }
    s
}

fn jobs(
    alpha: &str,
    seeds: &str,
    common: &Common,
    explicit: &[String],
) -> Result<Sweep, InputError> {
    let alphas = spec::alphas(alpha)?;
    let seeds = spec::seeds(seeds)?;
    // A sweep's α and seeds are its lists: a file's alpha and seed do not apply.
    let mut explicit = explicit.to_vec();
    explicit.extend(["alpha".to_string(), "seed".to_string()]);
    let mut jobs = Vec::new();
    for &a in &alphas {
        for &s in &seeds {
            jobs.push(common.config(a, s, &explicit)?);
        }
    }
    Ok(Sweep {
        jobs,
        out: common.out.clone(),
        force: common.force,
        quiet: common.quiet,
        labels: Vec::new(),
        restart: common.restart,
        whole: None,
    })
}

/// Validates the whole sweep, then locks its output directory for the runs and the figures.
fn run(sweep: Sweep, threads: usize, stdout: &mut String) -> Result<(), SweepError> {
    sweep.validate(threads)?;
    let lock = OutLock::acquire(&sweep.out)?;
    let rows = sweep.run_locked(&lock, threads)?;
    figures(&sweep.out, None, sweep.quiet)?;
    print_rows(&rows, stdout);
    Ok(())
}

/// The summary table on stdout.
fn print_rows(rows: &[Vec<String>], stdout: &mut String) {
    let _ = writeln!(stdout, "{}", crate::report::SUMMARY_HEADER.join(","));
    for r in rows {
        let _ = writeln!(stdout, "{}", r.join(","));
    }
}

/// Draws the figures of `dir`; a missing or malformed CSV is bad input (exit code 2).
fn figures(dir: &std::path::Path, pdc_alpha: Option<f64>, quiet: bool) -> Result<(), SweepError> {
    let written = crate::figures::draw_all(dir, pdc_alpha)
        .map_err(|e| SweepError::Input(InputError(e.to_string())))?;
    if !quiet {
        let place = written
            .first()
            .and_then(|p| p.parent())
            .unwrap_or(dir)
            .display();
        eprintln!("figures: {} SVG files in {place}", written.len());
    }
    Ok(())
}

/// The default configuration as a commented TOML file for `--config`.
pub fn default_config() -> String {
    let mut s = String::from(
        "# polypack configuration: `host run --config FILE` (flags on the command line win).\n\
         # Every key is optional; a missing one takes the default shown here. In a sweep, alpha\n\
         # and seed come from --alpha and --seeds. Units: SI. d_max defaults to\n\
         # 1e-3 kn / (4 sigma), so that delta_max / d_max ~ 1e-3.\n",
    );
    s.push_str(&RunConfig::default().to_toml());
    s
}

/// `host export-lammps`: the packing of `dir` (its config.toml and checkpoint) as LAMMPS data.
fn export_lammps(dir: &std::path::Path, out: &std::path::Path) -> Result<(), SweepError> {
    let (_, p) = crate::sweep::load_packing(dir)?;
    crate::atomic::write(out, crate::lammps::data_file(&p).as_bytes())
        .map_err(|e| SweepError::Run(format!("{}: {e}", out.display())))
}
