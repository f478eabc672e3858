//! The configuration file (TOML), read and written with the `toml` crate: integers stay
//! integers (a seed above 2^53 is kept exactly), floats are written in a form that reads back
//! to the same bits, unknown keys and sections are refused, and every error names the file,
//! the line and what is wrong.

use crate::config::RunConfig;
use crate::error::InputError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `[physics]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhysicsKeys {
    kn: Option<f64>,
    cn: Option<f64>,
    density: Option<f64>,
    sigma: Option<f64>,
    d_max: Option<f64>,
    gravity: Option<f64>,
}

/// `[numerics]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NumericsKeys {
    dt_factor: Option<f64>,
    skin: Option<f64>,
    wall_mass_ratio: Option<f64>,
    gas_fraction: Option<f64>,
    damping_ratio_cap: Option<f64>,
    drag: Option<f64>,
    wall_speed_cap: Option<f64>,
}

/// `[stop]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StopKeys {
    check_every: Option<u64>,
    ke_tol: Option<f64>,
    phi_tol: Option<f64>,
    net_tol: Option<f64>,
    pc_tol: Option<f64>,
    window: Option<u32>,
    max_steps: Option<u64>,
    settle_drag: Option<f64>,
    wall_tol: Option<f64>,
}

/// A whole file: every key optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Keys {
    /// The polypack that wrote a packing's record (absent in a hand-written file).
    version: Option<String>,
    alpha: Option<f64>,
    particles: Option<u64>,
    seed: Option<u64>,
    init_fnv: Option<u64>,
    physics: Option<PhysicsKeys>,
    numerics: Option<NumericsKeys>,
    stop: Option<StopKeys>,
}

/// The settings of one file, and which keys it set.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileSettings {
    keys: Keys,
}

/// Sets `$dst` from `$src` unless the key is skipped.
macro_rules! set {
    ($skip:expr, $src:expr, $key:ident => $dst:expr) => {
        if let Some(v) = $src.$key {
            if !$skip(stringify!($key)) {
                $dst = v;
            }
        }
    };
}

impl FileSettings {
    /// Whether the file set `section.key` (`section` "" for the top level).
    pub fn has(&self, section: &str, key: &str) -> bool {
        let table = match section {
            "" => toml::Table::try_from(&self.keys),
            "physics" => toml::Table::try_from(self.keys.physics.clone().unwrap_or_default()),
            "numerics" => toml::Table::try_from(self.keys.numerics.clone().unwrap_or_default()),
            "stop" => toml::Table::try_from(self.keys.stop.clone().unwrap_or_default()),
            _ => return false,
        };
        table.is_ok_and(|t| t.contains_key(key))
    }

    /// Writes every setting of the file into `config`.
    pub fn apply(&self, config: &mut RunConfig) {
        self.apply_unless(config, |_| false);
    }

    /// Writes the settings of the file into `config`, except those whose key `skip` names
    /// (the flags given on the command line, which win).
    pub fn apply_unless(&self, c: &mut RunConfig, skip: impl Fn(&str) -> bool) {
        let k = &self.keys;
        set!(skip, k, alpha => c.alpha);
        if let Some(n) = k.particles.filter(|_| !skip("particles")) {
            // Larger than any address space: refused by the particle check, not wrapped.
            c.particles = usize::try_from(n).unwrap_or(usize::MAX);
        }
        set!(skip, k, seed => c.seed);
        set!(skip, k, init_fnv => c.init_fnv);
        let p = k.physics.clone().unwrap_or_default();
        set!(skip, p, kn => c.physics.stiffness);
        set!(skip, p, cn => c.physics.damping);
        set!(skip, p, density => c.physics.density);
        set!(skip, p, sigma => c.physics.stress);
        set!(skip, p, d_max => c.physics.d_max);
        set!(skip, p, gravity => c.physics.gravity);
        let n = k.numerics.clone().unwrap_or_default();
        set!(skip, n, dt_factor => c.numerics.dt_factor);
        set!(skip, n, skin => c.numerics.skin);
        set!(skip, n, wall_mass_ratio => c.numerics.wall_mass_ratio);
        set!(skip, n, gas_fraction => c.numerics.gas_fraction);
        set!(skip, n, damping_ratio_cap => c.numerics.damping_ratio_cap);
        set!(skip, n, drag => c.numerics.drag);
        set!(skip, n, wall_speed_cap => c.numerics.wall_speed_cap);
        let s = k.stop.clone().unwrap_or_default();
        set!(skip, s, check_every => c.stop.check_every);
        set!(skip, s, ke_tol => c.stop.ke_tol);
        set!(skip, s, phi_tol => c.stop.phi_tol);
        set!(skip, s, net_tol => c.stop.net_tol);
        set!(skip, s, pc_tol => c.stop.pc_tol);
        set!(skip, s, window => c.stop.window);
        set!(skip, s, max_steps => c.stop.max_steps);
        set!(skip, s, settle_drag => c.stop.settle_drag);
        set!(skip, s, wall_tol => c.stop.wall_tol);
    }
}

/// The 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Parses a configuration file's text (`file` names it in errors).
pub fn parse(text: &str, file: &Path) -> Result<FileSettings, InputError> {
    let mut keys: Keys = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(String::new(), |s| {
            format!(" line {}", line_of(text, s.start))
        });
        let message = e.message().trim().replace('\n', "; ");
        InputError(format!("{}{line}: {message}", file.display()))
    })?;
    if keys.version.is_some() {
        // A record written before the settle phase existed ran without one: it says what was
        // run, not today's default. A hand-written file without the keys means the defaults.
        let stop = keys.stop.get_or_insert_with(StopKeys::default);
        stop.settle_drag.get_or_insert(0.0);
        stop.wall_tol.get_or_insert(0.0);
    }
    let settings = FileSettings { keys };
    for (flag, value) in [
        ("particles", settings.keys.particles),
        ("seed", settings.keys.seed),
    ] {
        if value.is_some_and(|v| v > i64::MAX as u64) {
            return Err(InputError(format!(
                "{}: {flag} is out of range (at most {})",
                file.display(),
                i64::MAX
            )));
        }
    }
    Ok(settings)
}

/// Reads and parses the configuration file at `path`.
pub fn read(path: &Path) -> Result<FileSettings, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("{}: cannot read: {e}", path.display())))?;
    parse(&text, path)
}

/// `config` as TOML (every key; `init_fnv` only for an imported state). Largest seed and
/// particle count are TOML's integer range, which the command line enforces.
pub fn write(config: &RunConfig) -> String {
    let p = &config.physics;
    let n = &config.numerics;
    let s = &config.stop;
    let keys = Keys {
        version: Some(env!("CARGO_PKG_VERSION").to_string()),
        alpha: Some(config.alpha),
        particles: Some(config.particles as u64),
        seed: Some(config.seed),
        init_fnv: (config.init_fnv != 0).then_some(config.init_fnv),
        physics: Some(PhysicsKeys {
            kn: Some(p.stiffness),
            cn: Some(p.damping),
            density: Some(p.density),
            sigma: Some(p.stress),
            d_max: Some(p.d_max),
            gravity: Some(p.gravity),
        }),
        numerics: Some(NumericsKeys {
            dt_factor: Some(n.dt_factor),
            skin: Some(n.skin),
            wall_mass_ratio: Some(n.wall_mass_ratio),
            gas_fraction: Some(n.gas_fraction),
            damping_ratio_cap: Some(n.damping_ratio_cap),
            drag: Some(n.drag),
            wall_speed_cap: Some(n.wall_speed_cap),
        }),
        stop: Some(StopKeys {
            check_every: Some(s.check_every),
            ke_tol: Some(s.ke_tol),
            phi_tol: Some(s.phi_tol),
            net_tol: Some(s.net_tol),
            pc_tol: Some(s.pc_tol),
            window: Some(s.window),
            max_steps: Some(s.max_steps),
            settle_drag: Some(s.settle_drag),
            wall_tol: Some(s.wall_tol),
        }),
    };
    // Every value is a finite float or an integer within i64 (validated before a record is
    // written), which TOML always represents; the fallback keeps this total.
    toml::to_string(&keys).unwrap_or_else(|e| format!("# not representable in TOML: {e}\n"))
}

/// The keys in which two configurations differ, as `key: old -> new` (for the message that
/// refuses to replace a packing).
pub fn differences(old: &RunConfig, new: &RunConfig) -> Vec<String> {
    let (a, b) = (flatten(old), flatten(new));
    a.iter()
        .zip(&b)
        .filter(|(x, y)| x.1 != y.1)
        .map(|(x, y)| format!("{} {} -> {}", x.0, x.1, y.1))
        .collect()
}

/// `(section.key, value)` of every key of `config`, in file order.
fn flatten(config: &RunConfig) -> Vec<(String, String)> {
    let table: toml::Table = toml::from_str(&write(config)).unwrap_or_default();
    // Written only for an imported state: compared explicitly (0 = none).
    let mut out = vec![("init_fnv".to_string(), config.init_fnv.to_string())];
    let shown = |v: &toml::Value| match v {
        toml::Value::Float(f) => crate::error::show(*f),
        other => other.to_string(),
    };
    for (k, v) in &table {
        match v {
            toml::Value::Table(t) => {
                out.extend(t.iter().map(|(kk, vv)| (format!("{k}.{kk}"), shown(vv))))
            }
            _ if k == "version" || k == "init_fnv" => {}
            _ => out.push((k.clone(), shown(v))),
        }
    }
    out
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
                "my.toml line 3: unknown field `dt`",
            ),
            (
                "[stop]\nwindow = 2.5\n",
                "my.toml line 2: invalid type: floating point `2.5`",
            ),
            ("[physic]\n", "my.toml line 1: unknown field `physic`"),
            ("seed = 1\nseed = 2\n", "my.toml line 2: duplicate key"),
            ("[stop]\n[stop]\n", "my.toml line 2: duplicate key"),
            ("seed = -1\n", "my.toml line 1: invalid value: integer `-1`"),
            ("just text\n", "my.toml line 1:"),
            ("alpha = \"2\"\n", "my.toml line 1: invalid type: string"),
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
        let d = differences(&base(), &b);
        assert_eq!(d, ["numerics.dt_factor 0.02 -> 0.5", "seed 1 -> 3"]);
        b.stop.ke_tol = 1e-300;
        let d = differences(&base(), &b);
        assert!(
            d.contains(&"stop.ke_tol 0.00001 -> 1e-300".to_string()),
            "{d:?}"
        );
        assert!(differences(&b, &b).is_empty());
    }
}
