//! `host config --default`: a configuration file with every key at its default.

use crate::config::RunConfig;

/// The default configuration as a commented TOML file for `--config`.
pub fn default_config() -> String {
    let mut s = String::from(
        "# polypack configuration: `host run --config FILE` (flags on the command line win).\n\
         # Every key is optional; a missing one takes the default shown here. In a sweep, alpha\n\
         # and seed come from --alpha and --seeds. Units: SI. d_max defaults to\n\
         # 1e-3 kn / (4 sigma), so that delta_max / d_max ~ 1e-3.\n",
    );
    s.push_str(&crate::config::file::write_commented(&RunConfig::default()));
    s
}
