//! Reading a configuration file: the TOML subset that [`RunConfig::to_toml`] writes
//! (`key = number` lines, `[physics]`, `[numerics]` and `[stop]` sections, `#` comments).
//! Every key of a packing is allowed, none is required; an unknown key or a bad value is an
//! error naming the file, the line and what is allowed.

use crate::config::RunConfig;
use crate::scene::InputError;
use std::path::Path;

/// How a key's value is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A finite number.
    Real,
    /// A non-negative integer.
    Count,
}

/// Sets one field of a configuration.
type Setter = fn(&mut RunConfig, f64);

/// Every key: section ("" = top level), name, kind and where it goes.
const KEYS: &[(&str, &str, Kind, Setter)] = &[
    ("", "alpha", Kind::Real, |c, v| c.alpha = v),
    ("", "particles", Kind::Count, |c, v| {
        c.particles = v as usize
    }),
    ("", "seed", Kind::Count, |c, v| c.seed = v as u64),
    ("", "init_fnv", Kind::Count, |c, v| c.init_fnv = v as u64),
    ("physics", "kn", Kind::Real, |c, v| c.physics.stiffness = v),
    ("physics", "cn", Kind::Real, |c, v| c.physics.damping = v),
    ("physics", "density", Kind::Real, |c, v| {
        c.physics.density = v
    }),
    ("physics", "sigma", Kind::Real, |c, v| c.physics.stress = v),
    ("physics", "d_max", Kind::Real, |c, v| c.physics.d_max = v),
    ("physics", "gravity", Kind::Real, |c, v| {
        c.physics.gravity = v
    }),
    ("numerics", "dt_factor", Kind::Real, |c, v| {
        c.numerics.dt_factor = v
    }),
    ("numerics", "skin", Kind::Real, |c, v| c.numerics.skin = v),
    ("numerics", "wall_mass_ratio", Kind::Real, |c, v| {
        c.numerics.wall_mass_ratio = v
    }),
    ("numerics", "gas_fraction", Kind::Real, |c, v| {
        c.numerics.gas_fraction = v
    }),
    ("numerics", "damping_ratio_cap", Kind::Real, |c, v| {
        c.numerics.damping_ratio_cap = v
    }),
    ("numerics", "drag", Kind::Real, |c, v| c.numerics.drag = v),
    ("numerics", "wall_speed_cap", Kind::Real, |c, v| {
        c.numerics.wall_speed_cap = v
    }),
    ("stop", "check_every", Kind::Count, |c, v| {
        c.stop.check_every = v as u64
    }),
    ("stop", "ke_tol", Kind::Real, |c, v| c.stop.ke_tol = v),
    ("stop", "phi_tol", Kind::Real, |c, v| c.stop.phi_tol = v),
    ("stop", "net_tol", Kind::Real, |c, v| c.stop.net_tol = v),
    ("stop", "pc_tol", Kind::Real, |c, v| c.stop.pc_tol = v),
    ("stop", "window", Kind::Count, |c, v| {
        c.stop.window = v as u32
    }),
    ("stop", "max_steps", Kind::Count, |c, v| {
        c.stop.max_steps = v as u64
    }),
    ("stop", "settle_drag", Kind::Real, |c, v| {
        c.stop.settle_drag = v
    }),
    ("stop", "wall_tol", Kind::Real, |c, v| c.stop.wall_tol = v),
];

/// Keys added after polypack first wrote records, whose default changed what a run does, with
/// the value polypack ran with before them. A record (a file with the `version` line polypack
/// writes) that lacks one of them means that value, not today's default, so an old record
/// still says what was run: before the settle phase, runs stopped after the compaction.
const BEFORE_THE_KEY: &[(&str, &str, f64)] =
    &[("stop", "settle_drag", 0.0), ("stop", "wall_tol", 0.0)];

/// Which keys a file set, so the command line can tell what it gave explicitly.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileSettings {
    /// `(section, key, value)` in file order.
    pub entries: Vec<(&'static str, &'static str, f64)>,
}

impl FileSettings {
    /// Whether the file set `section.key`.
    pub fn has(&self, section: &str, key: &str) -> bool {
        self.entries
            .iter()
            .any(|(s, k, _)| *s == section && *k == key)
    }

    /// Writes every setting of the file into `config`.
    pub fn apply(&self, config: &mut RunConfig) {
        self.apply_unless(config, |_| false);
    }

    /// Writes the settings of the file into `config`, except those whose key `skip` names
    /// (the flags given on the command line, which win).
    pub fn apply_unless(&self, config: &mut RunConfig, skip: impl Fn(&str) -> bool) {
        for (s, k, v) in &self.entries {
            if skip(k) {
                continue;
            }
            if let Some((.., set)) = KEYS.iter().find(|(ks, kk, ..)| ks == s && kk == k) {
                set(config, *v);
            }
        }
    }
}

/// Parses a configuration file's text (`file` names it in errors).
pub fn parse(text: &str, file: &Path) -> Result<FileSettings, InputError> {
    let at =
        |line: usize, msg: String| InputError(format!("{} line {line}: {msg}", file.display()));
    let mut section: &str = "";
    let mut out = FileSettings::default();
    let mut record = false;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        if let Some(name) = content.strip_prefix('[').and_then(|c| c.strip_suffix(']')) {
            let name = name.trim();
            section = ["physics", "numerics", "stop"]
                .into_iter()
                .find(|s| *s == name)
                .ok_or_else(|| {
                    at(
                        line,
                        format!(
                            "unknown section [{name}] (allowed: [physics], [numerics], [stop])"
                        ),
                    )
                })?;
            continue;
        }
        let (key, value) = content
            .split_once('=')
            .ok_or_else(|| at(line, format!("`{content}` is not `key = value`")))?;
        let (key, value) = (key.trim(), value.trim());
        if section.is_empty() && key == "version" {
            // Written for the record; any version's file is read by the same rules.
            record = true;
            continue;
        }
        let Some(&(s, name, kind, _)) = KEYS.iter().find(|(s, n, ..)| *s == section && *n == key)
        else {
            let allowed: Vec<&str> = KEYS
                .iter()
                .filter(|(s, ..)| *s == section)
                .map(|(_, n, ..)| *n)
                .collect();
            let place = if section.is_empty() {
                "at the top level".to_string()
            } else {
                format!("in [{section}]")
            };
            return Err(at(
                line,
                format!(
                    "unknown key `{key}` {place} (allowed: {})",
                    allowed.join(", ")
                ),
            ));
        };
        let v = match kind {
            Kind::Real => value.parse::<f64>().ok().filter(|v| v.is_finite()),
            Kind::Count => value.parse::<u64>().ok().map(|v| v as f64),
        }
        .ok_or_else(|| {
            let want = match kind {
                Kind::Real => "a finite number",
                Kind::Count => "a non-negative integer",
            };
            at(line, format!("`{key}` = `{value}` is not {want}"))
        })?;
        if out.has(s, name) {
            return Err(at(line, format!("`{key}` is set twice")));
        }
        out.entries.push((s, name, v));
    }
    if record {
        for &(s, k, v) in BEFORE_THE_KEY {
            if !out.has(s, k) {
                out.entries.push((s, k, v));
            }
        }
    }
    Ok(out)
}

/// Reads and parses the configuration file at `path`.
pub fn read(path: &Path) -> Result<FileSettings, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("--config {}: cannot read: {e}", path.display())))?;
    parse(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> RunConfig {
        RunConfig::default()
    }

    #[test]
    fn the_written_configuration_reads_back_exactly() {
        let mut c = base();
        c.alpha = 3.7;
        c.physics.d_max = 1.0 / 3.0 * 1e-3;
        c.numerics.dt_factor = 0.1 + 0.2;
        c.stop.max_steps = 123_456_789;
        let f = parse(&c.to_toml(), Path::new("c.toml")).expect("parse");
        let mut back = base();
        f.apply(&mut back);
        assert_eq!(back, c);
        // Every key but init_fnv, which is written only for an imported state.
        assert_eq!(f.entries.len(), KEYS.len() - 1);
    }

    /// A record written before the settle phase existed means a run without one; a
    /// hand-written file that leaves the keys out means today's defaults.
    #[test]
    fn an_old_record_without_the_settle_keys_means_no_settle_phase() {
        let text = "version = \"0.1.0\"\n[stop]\nwindow = 5\n";
        let mut c = base();
        parse(text, Path::new("old.toml"))
            .expect("parse")
            .apply(&mut c);
        assert_eq!((c.stop.settle_drag, c.stop.wall_tol), (0.0, 0.0));
        let mut h = base();
        parse("[stop]\nwindow = 5\n", Path::new("mine.toml"))
            .expect("parse")
            .apply(&mut h);
        assert_eq!(h, base());
        assert!(h.stop.settles());
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_file_and_line() {
        let p = Path::new("my.toml");
        let e = parse("alpha = 2\n[numerics]\ndt = 0.1\n", p).unwrap_err().0;
        assert!(
            e.starts_with("my.toml line 3: unknown key `dt` in [numerics]")
                && e.contains("dt_factor"),
            "{e}"
        );
        let e = parse("[stop]\nwindow = 2.5\n", p).unwrap_err().0;
        assert!(
            e.contains("line 2") && e.contains("not a non-negative integer"),
            "{e}"
        );
        let e = parse("[physic]\n", p).unwrap_err().0;
        assert!(e.contains("line 1: unknown section [physic]"), "{e}");
        let e = parse("seed = 1\nseed = 2\n", p).unwrap_err().0;
        assert!(e.contains("line 2") && e.contains("twice"), "{e}");
        let e = parse("[physics]\nkn = inf\n", p).unwrap_err().0;
        assert!(e.contains("not a finite number"), "{e}");
        let e = parse("just text\n", p).unwrap_err().0;
        assert!(e.contains("not `key = value`"), "{e}");
    }

    #[test]
    fn comments_and_a_partial_file_leave_the_rest_alone() {
        let f = parse("# mine\n[physics]\nsigma = 1e5 # half\n", Path::new("x")).unwrap();
        let mut c = base();
        f.apply(&mut c);
        assert_eq!(c.physics.stress, 1e5);
        assert_eq!(c.numerics, base().numerics);
        assert!(f.has("physics", "sigma") && !f.has("physics", "kn"));
    }
}
