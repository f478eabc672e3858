//! The configuration file (TOML, read with the `toml` crate and walked against
//! [`KEYS`](crate::config::keys::KEYS)): integers stay integers (a seed above 2^53 is kept
//! exactly), floats are written in a form that reads back to the same bits, unknown keys and
//! sections are refused, and every error names the file, the line and what is allowed.

use crate::config::keys::{find, Key, Role, Value, KEYS};
use crate::config::RunConfig;
use crate::error::{show, InputError};
use crate::setup::sizes::{GivenSizes, Sizes};
use std::path::Path;

/// The tables a file may have besides the top level.
const SECTIONS: [&str; 4] = ["physics", "numerics", "stop", "relax"];

/// Keys added after polypack first wrote records, whose default changed what a run does, with
/// the value polypack ran with before them: a record (a file with polypack's `version` line)
/// that lacks one means that value, not today's default. Where the last field is true, the
/// job hash leaves the key out at that value, so those records keep the hash they were
/// written with ([`keeps_the_old_hash`]).
const BEFORE_THE_KEY: &[(&str, &str, Value, bool)] = &[
    ("stop", "settle_drag", Value::Real(0.0), false),
    ("stop", "wall_tol", Value::Real(0.0), false),
    ("relax", "relax", Value::Name("damped"), false),
    ("", "contact_law", Value::Count(1), true),
    ("relax", "fire_wall", Value::Name("shared"), true),
    ("relax", "approach_phi", Value::Real(0.0), true),
];

/// Keys that once counted in the job hash and were then found never to change the bits
/// ([`Role::Speed`](crate::config::keys::Role::Speed)), with the value every record had
/// then: the hash takes that value whatever the setting, so those records keep their hash.
const LEFT_THE_JOB: &[(&str, &str, Value)] = &[("numerics", "skin", Value::Real(0.15))];

/// The value the job hash takes for a [`Role::Speed`](crate::config::keys::Role::Speed) key
/// that was once part of the job (`None`: the key adds nothing).
pub fn hashed_as(key: &Key) -> Option<Value> {
    LEFT_THE_JOB
        .iter()
        .find(|&&(section, name, _)| key.section == section && key.name == name)
        .map(|&(_, _, v)| v)
}

/// Whether `key` at `value` is left out of the job hash: the value of records written before
/// the key existed, for a key whose hash counts only from then on.
pub fn keeps_the_old_hash(key: &Key, value: Value) -> bool {
    BEFORE_THE_KEY.iter().any(|&(section, name, v, keeps)| {
        keeps && key.section == section && key.name == name && value == v
    })
}

/// The settings of one file, and which keys it set.
#[derive(Debug, Clone, Default)]
pub struct FileSettings {
    entries: Vec<(&'static Key, Value)>,
    /// The `[sizes]` table: a requested distribution's classes.
    sizes: Option<GivenSizes>,
}

impl FileSettings {
    /// Whether the file set `section.key` (`section` "" for the top level).
    pub fn has(&self, section: &str, key: &str) -> bool {
        self.entries
            .iter()
            .any(|(k, _)| k.section == section && k.name == key)
    }

    /// Writes every setting of the file into `config`.
    pub fn apply(&self, config: &mut RunConfig) {
        self.apply_unless(config, |_| false);
    }

    /// Writes the settings of the file into `config`, except those whose key `skip` names
    /// (the flags given on the command line, which win).
    pub fn apply_unless(&self, config: &mut RunConfig, skip: impl Fn(&str) -> bool) {
        for (key, value) in &self.entries {
            if !skip(key.name) {
                (key.set)(config, *value);
            }
        }
        if let (Some(g), false) = (&self.sizes, skip("psd")) {
            config.sizes = Sizes::Given(g.clone());
        }
    }

    /// Whether the file has a `[sizes]` table.
    pub fn has_sizes(&self) -> bool {
        self.sizes.is_some()
    }
}

/// The 1-based line of byte offset `at` in `text`.
fn line_at(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The line where `name` is set in `section` (or where `[name]` opens, for a section).
fn line_of(text: &str, section: &str, name: &str) -> Option<usize> {
    let mut current = "";
    for (k, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if let Some(s) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = s.trim();
            if section.is_empty() && current == name {
                return Some(k + 1);
            }
            continue;
        }
        let key = line.split('=').next().unwrap_or("").trim();
        if current == section && (key == name || key.ends_with(&format!(".{name}"))) {
            return Some(k + 1);
        }
    }
    None
}

/// Parses a configuration file's text (`file` names it in errors).
pub fn parse(text: &str, file: &Path) -> Result<FileSettings, InputError> {
    let at = |line: Option<usize>, msg: String| {
        let line = line.map_or(String::new(), |l| format!(" line {l}"));
        InputError(format!("{}{line}: {msg}", file.display()))
    };
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let line = e.span().map(|s| line_at(text, s.start));
        at(line, e.message().trim().replace('\n', "; "))
    })?;
    let mut settings = FileSettings::default();
    let mut record = false;
    for (name, value) in &table {
        match value {
            toml::Value::Table(t) if name == "sizes" => {
                settings.sizes =
                    Some(sizes_table(t).map_err(|m| at(line_of(text, "", name), m))?);
            }
            toml::Value::Table(t) if SECTIONS.contains(&name.as_str()) => {
                for (k, v) in t {
                    settings
                        .entries
                        .push(entry(name, k, v).map_err(|m| at(line_of(text, name, k), m))?);
                }
            }
            toml::Value::Table(_) => {
                return Err(at(
                    line_of(text, "", name),
                    format!(
                    "unknown section [{name}] (allowed: [physics], [numerics], [stop], [relax], [sizes])"
                ),
                ))
            }
            toml::Value::String(_) if name == "version" => record = true,
            _ => settings
                .entries
                .push(entry("", name, value).map_err(|m| at(line_of(text, "", name), m))?),
        }
    }
    if record {
        for &(section, name, v, _) in BEFORE_THE_KEY {
            if let (false, Some(key)) = (settings.has(section, name), find(section, name)) {
                settings.entries.push((key, v));
            }
        }
    }
    Ok(settings)
}

/// One `name = value` of `section`, checked against its key.
fn entry(section: &str, name: &str, value: &toml::Value) -> Result<(&'static Key, Value), String> {
    let Some(key) = find(section, name) else {
        let allowed: Vec<&str> = KEYS
            .iter()
            .filter(|k| k.section == section)
            .map(|k| k.name)
            .chain(section.is_empty().then_some("version"))
            .collect();
        let place = if section.is_empty() {
            "at the top level".to_string()
        } else {
            format!("in [{section}]")
        };
        return Err(format!(
            "unknown key `{name}` {place} (allowed: {})",
            allowed.join(", ")
        ));
    };
    if !key.choices.is_empty() {
        let chosen = match value {
            toml::Value::String(s) => key.choices.iter().find(|c| **c == s.as_str()),
            _ => None,
        };
        return chosen.map(|c| (key, Value::Name(c))).ok_or_else(|| {
            format!(
                "`{name}` = {value} is not allowed (allowed: {})",
                key.choices
                    .iter()
                    .map(|c| format!("\"{c}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        });
    }
    let v = match (key.count, value) {
        (true, toml::Value::Integer(i)) if *i >= 0 => Value::Count(*i as u64),
        (true, _) => return Err(format!("`{name}` = {value} is not a non-negative integer")),
        (false, toml::Value::Integer(i)) => Value::Real(*i as f64),
        (false, toml::Value::Float(f)) => Value::Real(*f),
        (false, _) => return Err(format!("`{name}` = {value} is not a number")),
    };
    Ok((key, v))
}

/// The `[sizes]` table: `source`, `diameters` and `volume_fractions` (arrays of numbers), and
/// the discretisation's errors.
fn sizes_table(t: &toml::Table) -> Result<GivenSizes, String> {
    let numbers = |name: &str| -> Result<Vec<f64>, String> {
        match t.get(name) {
            Some(toml::Value::Array(a)) => a
                .iter()
                .map(|v| match v {
                    toml::Value::Float(f) => Ok(*f),
                    toml::Value::Integer(i) => Ok(*i as f64),
                    other => Err(format!("[sizes] `{name}` holds {other}, not a number")),
                })
                .collect(),
            _ => Err(format!("[sizes] needs `{name}`, an array of numbers")),
        }
    };
    let number = |name: &str| match t.get(name) {
        Some(toml::Value::Float(f)) => Ok(*f),
        Some(toml::Value::Integer(i)) => Ok(*i as f64),
        _ => Err(format!("[sizes] needs `{name}`, a number")),
    };
    for k in t.keys() {
        if !SIZES_KEYS.contains(&k.as_str()) {
            return Err(format!(
                "unknown key `{k}` in [sizes] (allowed: {})",
                SIZES_KEYS.join(", ")
            ));
        }
    }
    Ok(GivenSizes {
        source: match t.get("source") {
            Some(toml::Value::String(s)) => s.clone(),
            _ => return Err("[sizes] needs `source`, a string".into()),
        },
        diameters: numbers("diameters")?,
        volume_fractions: numbers("volume_fractions")?,
        cumulative_error: number("cumulative_error")?,
        sauter_error: number("sauter_error")?,
        left_out: number("left_out")?,
    })
}

/// The keys of `[sizes]`, in file order.
const SIZES_KEYS: [&str; 6] = [
    "source",
    "diameters",
    "volume_fractions",
    "cumulative_error",
    "sauter_error",
    "left_out",
];

/// `[sizes]` as TOML (comments when `comments`).
fn render_sizes(g: &GivenSizes, comments: bool) -> String {
    let array = |v: &[f64]| {
        let items: Vec<String> = v.iter().map(|x| toml_value(Value::Real(*x))).collect();
        format!("[{}]", items.join(", "))
    };
    let mut s = String::from("\n[sizes]\n");
    let lines = [
        (
            "The requested distribution (--psd).",
            "source",
            toml::Value::String(g.source.clone()).to_string(),
        ),
        (
            "Class diameters in d_min (the largest is alpha).",
            "diameters",
            array(&g.diameters),
        ),
        (
            "Requested volume fraction of each class.",
            "volume_fractions",
            array(&g.volume_fractions),
        ),
        (
            "Largest gap between the requested and the packing's cumulative volume curve.",
            "cumulative_error",
            toml_value(Value::Real(g.cumulative_error)),
        ),
        (
            "Relative error of the packing's Sauter diameter d32.",
            "sauter_error",
            toml_value(Value::Real(g.sauter_error)),
        ),
        (
            "Fraction of the request outside its range, left out.",
            "left_out",
            toml_value(Value::Real(g.left_out)),
        ),
    ];
    for (help, name, value) in lines {
        if comments {
            s.push_str(&format!("# {help}\n"));
        }
        s.push_str(&format!("{name} = {value}\n"));
    }
    s
}

/// Reads and parses the configuration file at `path`.
pub fn read(path: &Path) -> Result<FileSettings, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("{}: cannot read: {e}", path.display())))?;
    parse(&text, path)
}

/// A value as TOML writes it (a float reads back to the same bits).
fn toml_value(v: Value) -> String {
    match v {
        Value::Real(f) => toml::Value::Float(f).to_string(),
        Value::Count(n) => n.to_string(),
        Value::Name(n) => toml::Value::String(n.to_string()).to_string(),
    }
}

/// `config` as TOML: every key (`init_fnv` only for an imported state), each after its
/// meaning as a comment when `comments`.
fn render(config: &RunConfig, comments: bool) -> String {
    let mut s = format!("version = \"{}\"\n", env!("CARGO_PKG_VERSION"));
    for section in std::iter::once("").chain(SECTIONS) {
        if !section.is_empty() {
            s.push_str(&format!("\n[{section}]\n"));
        }
        for key in KEYS.iter().filter(|k| k.section == section) {
            if key.name == "init_fnv" && config.init_fnv == 0 {
                continue;
            }
            if comments {
                s.push_str(&format!("# {} (flag {})\n", key.help, key.flag_name()));
            }
            s.push_str(&format!(
                "{} = {}\n",
                key.name,
                toml_value((key.get)(config))
            ));
        }
    }
    if let Sizes::Given(g) = &config.sizes {
        s.push_str(&render_sizes(g, comments));
    }
    s
}

/// `config` as a packing's record.
pub fn write(config: &RunConfig) -> String {
    render(config, false)
}

/// `config` with every key's meaning as a comment above it (`host config --default`).
pub fn write_commented(config: &RunConfig) -> String {
    render(config, true)
}

/// The keys of the job in which two configurations differ, as `section.key old -> new` (for
/// the message that refuses to replace a packing; the step limit and the skin, which may
/// differ within one job, are left out).
pub fn differences(old: &RunConfig, new: &RunConfig) -> Vec<String> {
    let shown = |v: Value| match v {
        Value::Real(f) => show(f),
        Value::Count(n) => n.to_string(),
        Value::Name(n) => n.to_string(),
    };
    KEYS.iter()
        .filter(|k| !matches!(k.role, Role::StopOnly | Role::Speed))
        .filter_map(|k| {
            let (a, b) = ((k.get)(old), (k.get)(new));
            let name = if k.section.is_empty() {
                k.name.to_string()
            } else {
                format!("{}.{}", k.section, k.name)
            };
            (a.bits() != b.bits()).then(|| format!("{name} {} -> {}", shown(a), shown(b)))
        })
        .chain((old.sizes != new.sizes).then(|| {
            let of = |s: &Sizes| match s {
                Sizes::Paper => "the paper's".to_string(),
                Sizes::Given(g) => format!("--psd {} ({} classes)", g.source, g.diameters.len()),
            };
            format!("sizes {} -> {}", of(&old.sizes), of(&new.sizes))
        }))
        .collect()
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
        c.seed = (1 << 60) + 1;
        c.physics.d_max = 1.0 / 3.0 * 1e-3;
        c.numerics.dt_factor = 0.1 + 0.2;
        c.stop.max_steps = 123_456_789;
        c.stop.ke_tol = 1e-300;
        c.init_fnv = 77;
        c.sizes = Sizes::Given(GivenSizes {
            source: "sieve \"A\".csv".into(),
            diameters: vec![1.0, 1.0 / 3.0 + 1.0, 3.7],
            volume_fractions: vec![0.1, 0.2, 0.7],
            cumulative_error: 0.1 + 0.2,
            sauter_error: -1e-3,
            left_out: 0.0,
        });
        let text = write(&c);
        let f = parse(&text, Path::new("c.toml")).expect("parse");
        let mut back = base();
        f.apply(&mut back);
        assert_eq!(back, c, "{text}");
    }

    /// TOML's own forms: digit separators, integers for floats; a seed beyond 2^53 exactly.
    #[test]
    fn toml_forms_are_read_as_toml_means_them() {
        let f = parse(
            "particles = 25_000\nseed = 9007199254740993\nalpha = 2\n",
            Path::new("x.toml"),
        )
        .expect("parse");
        let mut c = base();
        f.apply(&mut c);
        assert_eq!(
            (c.particles, c.seed, c.alpha),
            (25_000, 9_007_199_254_740_993, 2.0)
        );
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
        let cases = [
            (
                "alpha = 2\n[numerics]\ndt = 0.1\n",
                "my.toml line 3: unknown key `dt` in [numerics] (allowed: dt_factor,",
            ),
            (
                "[stop]\nwindow = 2.5\n",
                "my.toml line 2: `window` = 2.5 is not a non-negative integer",
            ),
            (
                "[physic]\n",
                "my.toml line 1: unknown section [physic] (allowed: [physics]",
            ),
            (
                "physic = 1\n",
                "my.toml line 1: unknown key `physic` at the top level",
            ),
            ("seed = 1\nseed = 2\n", "my.toml line 2: duplicate key"),
            ("[stop]\n[stop]\n", "my.toml line 2: duplicate key"),
            (
                "seed = -1\n",
                "my.toml line 1: `seed` = -1 is not a non-negative integer",
            ),
            ("just text\n", "my.toml line 1:"),
            (
                "alpha = \"2\"\n",
                "my.toml line 1: `alpha` = \"2\" is not a number",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text, p).expect_err(text).0;
            assert!(e.starts_with(want), "{text:?}: {e}");
            assert!(!e.contains('\n'), "one line: {e}");
        }
        let e = parse("alpha = 2\n[numerics]\ndt = 0.1\n", p).unwrap_err().0;
        assert!(e.contains("dt_factor"), "names the allowed keys: {e}");
    }

    #[test]
    fn comments_and_a_partial_file_leave_the_rest_alone() {
        let f = parse("# mine\n[physics]\nsigma = 1e5 # half\n", Path::new("x")).unwrap();
        let mut c = base();
        f.apply(&mut c);
        assert_eq!(c.physics.stress, 1e5);
        assert_eq!(c.numerics, base().numerics);
        assert!(f.has("physics", "sigma") && !f.has("physics", "kn"));
        assert!(!f.has("", "particles"));
    }

    #[test]
    fn differences_name_each_changed_key() {
        let mut b = base();
        b.numerics.dt_factor = 0.5;
        b.seed = 3;
        b.numerics.skin = 0.3;
        b.stop.max_steps = 7;
        let d = differences(&base(), &b);
        assert_eq!(d, ["seed 1 -> 3", "numerics.dt_factor 0.02 -> 0.5"]);
        b.stop.ke_tol = 1e-300;
        let d = differences(&base(), &b);
        assert!(
            d.contains(&"stop.ke_tol 0.00001 -> 1e-300".to_string()),
            "{d:?}"
        );
        assert!(differences(&b, &b).is_empty());
    }
}
