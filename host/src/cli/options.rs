//! The options `run`, `sweep` and `convergence` share, and the configuration of one packing
//! they resolve to (flags over a `--config` file over the defaults).

use crate::config::keys::{Key, Value, KEYS};
use crate::config::RunConfig;
use crate::error::InputError;
use crate::setup::physics;
use crate::sweep::Sweep;
use clap::{Arg, ArgMatches, Args, FromArgMatches};
use std::path::PathBuf;

/// Options shared by `run` and `sweep`.
#[derive(Debug, Args)]
pub struct Common {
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
    #[arg(long, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Every check's full line (each stop test with its value) above the live progress lines.
    #[arg(long)]
    pub verbose: bool,
    /// Configuration file (TOML, as `host config --default` prints or a packing's
    /// config.toml); flags given on the command line override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start from this LAMMPS data file (atom_style sphere, SI units, as `write_data` or
    /// `host export-lammps` writes it) instead of a random gas; --particles follows it.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Size distribution instead of the paper's uniform-in-volume one over --alpha: a CSV
    /// curve (columns diameter_m, _mm, _um or _relative and cumulative_number, _volume or
    /// _mass, optionally _percent) or lognormal:d50=D,sigma=S with optional basis=volume,
    /// number or mass and cut quantiles lo=Q, hi=Q (d50 in m); split into --psd-classes
    /// classes of equal volume. A curve in metres sets --d-max.
    #[arg(long, value_name = "FILE.csv|lognormal:...")]
    pub psd: Option<String>,
    /// Classes a --psd distribution is split into (1 to 16).
    #[arg(long, default_value_t = crate::setup::sizes::DEFAULT_CLASSES, requires = "psd")]
    pub psd_classes: usize,
    /// The flags of the key table: physics, numerics, stop criterion, particle number.
    #[command(flatten)]
    pub keys: KeyArgs,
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
        let given = |key: &str| explicit.iter().any(|e| e == key);
        let mut c = self.flag_config(alpha, seed);
        let mut particles_from_file = false;
        if let Some(path) = &self.config {
            let file = crate::config::file::read(path)?;
            file.apply_unless(&mut c, |key| {
                given(key) || (key == "psd" && self.psd.is_some())
            });
            if !given("d_max") && !file.has("physics", "d_max") {
                c.physics.d_max = physics::default_d_max(c.physics.stiffness, c.physics.stress);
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
                let data = crate::io::lammps::parse_data(&text, path)?;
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
        if let Some(spec) = &self.psd {
            let resolved = crate::setup::sizes::resolve(spec, self.psd_classes, c.particles)?;
            if let Some(d_max) = resolved.d_max {
                if given("d_max") {
                    return Err(InputError(format!(
                        "--d-max and --psd {spec} are not allowed together: the curve is in metres and sets d_max = {} m (give its diameters as diameter_relative to choose the scale)",
                        crate::error::show(d_max)
                    )));
                }
                c.physics.d_max = d_max;
            }
            c.sizes = crate::setup::sizes::Sizes::Given(resolved.sizes);
        }
        if let Some(ratio) = c.sizes.alpha() {
            if given("alpha") {
                return Err(InputError(
                    "--alpha is not allowed with a requested size distribution (--psd, or the [sizes] of --config): its classes set the size ratio".into(),
                ));
            }
            c.alpha = ratio;
        }
        Ok(c)
    }

    /// Whether the packings have a requested size distribution (`--psd`, or a `--config`
    /// file's `[sizes]`), which sets α.
    pub fn requests_sizes(&self) -> Result<bool, InputError> {
        match (&self.psd, &self.config) {
            (Some(_), _) => Ok(true),
            (None, Some(path)) => Ok(crate::config::file::read(path)?.has_sizes()),
            (None, None) => Ok(false),
        }
    }

    /// How much progress `--quiet` and `--verbose` ask for.
    pub fn verbosity(&self) -> crate::protocol::progress::Verbosity {
        use crate::protocol::progress::Verbosity;
        match (self.quiet, self.verbose) {
            (true, _) => Verbosity::Quiet,
            (_, true) => Verbosity::Verbose,
            _ => Verbosity::Normal,
        }
    }

    /// A sweep of `jobs` into `--out` with these options.
    pub fn sweep(&self, jobs: Vec<RunConfig>) -> Sweep {
        Sweep {
            jobs,
            out: self.out.clone(),
            force: self.force,
            progress: self.verbosity(),
            labels: Vec::new(),
            restart: self.restart,
            whole: None,
        }
    }

    /// The configuration from the flags alone (every key not given at its default; `d_max`
    /// at its default for the given `k_n` and σ).
    fn flag_config(&self, alpha: f64, seed: u64) -> RunConfig {
        let mut c = RunConfig {
            alpha,
            seed,
            ..RunConfig::default()
        };
        for (key, value) in &self.keys.values {
            (key.set)(&mut c, *value);
        }
        if !self.keys.values.iter().any(|(k, _)| k.name == "d_max") {
            c.physics.d_max = physics::default_d_max(c.physics.stiffness, c.physics.stress);
        }
        c
    }
}

/// The command-line flags of [`KEYS`]: one per key that has a flag, with the key's meaning as
/// its help and its default from [`RunConfig::default`] (none for `--d-max`, whose default
/// follows `--kn` and `--sigma`).
#[derive(Debug, Clone, Default)]
pub struct KeyArgs {
    /// The value of every flag that has one (given or default).
    pub values: Vec<(&'static Key, Value)>,
}

impl FromArgMatches for KeyArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let values = KEYS
            .iter()
            .filter(|k| !k.flag.is_empty())
            .filter_map(|k| {
                let v = if !k.choices.is_empty() {
                    m.get_one::<String>(k.name).and_then(|v| {
                        k.choices
                            .iter()
                            .find(|c| **c == v.as_str())
                            .map(|c| Value::Name(c))
                    })
                } else if k.count {
                    m.get_one::<u64>(k.name).map(|v| Value::Count(*v))
                } else {
                    m.get_one::<f64>(k.name).map(|v| Value::Real(*v))
                };
                v.map(|v| (k, v))
            })
            .collect();
        Ok(KeyArgs { values })
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = KeyArgs::from_arg_matches(m)?;
        Ok(())
    }
}

impl Args for KeyArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        let defaults = RunConfig::default();
        cmd.args(KEYS.iter().filter(|k| !k.flag.is_empty()).map(|k| {
            let arg = Arg::new(k.name)
                .long(k.flag)
                .value_name(k.name.to_uppercase())
                .help(k.help);
            let arg = if !k.choices.is_empty() {
                arg.value_parser(clap::builder::PossibleValuesParser::new(k.choices))
            } else if k.count {
                arg.value_parser(clap::value_parser!(u64))
            } else {
                arg.value_parser(clap::value_parser!(f64))
                    .allow_negative_numbers(true)
            };
            match (k.name, (k.get)(&defaults)) {
                ("d_max", _) => arg,
                (_, Value::Real(v)) => arg.default_value(v.to_string()),
                (_, Value::Count(n)) => arg.default_value(n.to_string()),
                (_, Value::Name(n)) => arg.default_value(n),
            }
        }))
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        KeyArgs::augment_args(cmd)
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
