//! Command-line interface of the `host` binary.

mod default_config;
mod export;
mod figures;
pub(crate) mod lists;
mod options;
mod run;
mod table1;

pub use default_config::default_config;
pub use options::Common;
pub use table1::table1;

use crate::error::Error;
use crate::error::InputError;
use crate::io::out_lock::OutLock;
use clap::parser::ValueSource;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::ffi::OsString;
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
    let result = dispatch(cli.command, &explicit, &mut stdout);
    match result {
        Ok(()) => Outcome {
            code: 0,
            stdout,
            stderr: String::new(),
        },
        Err(e) => Outcome {
            code: e.exit_code(),
            stdout,
            stderr: format!("error: {e}\n"),
        },
    }
}

/// Runs one parsed command; what it prints goes to `stdout`. `explicit`: the flags given on
/// the command line (they win over a `--config` file).
fn dispatch(command: Command, explicit: &[String], stdout: &mut String) -> Result<(), Error> {
    match command {
        Command::Completions { shell } => {
            let mut buf = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "host", &mut buf);
            stdout.push_str(&String::from_utf8_lossy(&buf));
            Ok(())
        }
        Command::Config { default: _ } => {
            stdout.push_str(&default_config::default_config());
            Ok(())
        }
        Command::Table1 => {
            stdout.push_str(&table1::table1());
            Ok(())
        }
        Command::Figures { dir, pdc_alpha } => {
            if dir.is_dir() {
                OutLock::acquire(&dir)
                    .map_err(Error::Input)
                    .and_then(|_lock| figures::figures(&dir, pdc_alpha, false))
            } else {
                Err(Error::Input(InputError(format!(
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
            .config(alpha, seed, explicit)
            .map_err(Error::Input)
            .and_then(|c| run::run(common.sweep(vec![c]), common.threads, stdout)),
        Command::ExportLammps { dir, out } => export::export_lammps(&dir, &out),
        Command::Merge { out, shards, quiet } => crate::sweep::merge::merge(&out, &shards)
            .and_then(|(rows, _lock)| {
                figures::figures(&out, None, quiet)?;
                run::print_rows(&rows, stdout);
                Ok(())
            }),
        Command::Sweep {
            alpha,
            seeds,
            shard,
            common,
        } => run::jobs(&alpha, &seeds, &common, explicit)
            .and_then(|s| match &shard {
                Some(text) => lists::shard(text).map(|(i, n)| s.share(i, n)),
                None => Ok(s),
            })
            .map_err(Error::Input)
            .and_then(|s| run::run(s, common.threads, stdout)),
        Command::Convergence {
            alpha,
            seed,
            common,
        } => common
            .config(alpha, seed, explicit)
            .map_err(Error::Input)
            .and_then(|c| {
                crate::sweep::convergence::run(
                    &c,
                    common.out.clone(),
                    common.force,
                    common.verbosity(),
                    common.threads,
                )
            })
            .map(|t| stdout.push_str(&t)),
    }
}
