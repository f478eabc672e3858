//! What the stepping examples (`force_kernels`, `size_scaling`, `profile_step`) share: their
//! options and a tiled packing that steps dynamically or by FIRE iterations.

use polypack_core::{Fire, FireModel, WallPower};
use polypack_host::setup::packing::{tile, Packing};

/// The options after an example's positional arguments: `fire` (FIRE iterations of the
/// relaxation's model at its default settings instead of dynamic steps) and `threads=T`
/// (default 1).
pub struct Options {
    /// FIRE iterations instead of dynamic steps.
    pub fire: bool,
    /// Threads each system steps on.
    pub threads: usize,
}

impl Options {
    /// The options of `args`; `usage` for anything else.
    pub fn parse(args: &[String], usage: &str) -> Result<Self, String> {
        let mut o = Options {
            fire: false,
            threads: 1,
        };
        for a in args {
            match a.strip_prefix("threads=") {
                Some(t) => o.threads = number(t)?,
                None if a == "fire" => o.fire = true,
                None => return Err(usage.to_string()),
            }
        }
        Ok(o)
    }
}

/// `s` as a count, or an error naming it.
pub fn number(s: &str) -> Result<usize, String> {
    s.parse::<usize>().map_err(|e| format!("{s}: {e}"))
}

/// A packing tiled `k` times per side, set up to step as `options` say.
pub struct Stepped {
    /// The tiled packing.
    pub packing: Packing,
    relaxation: Option<(FireModel, Fire)>,
}

impl Stepped {
    /// `p` tiled `k` times per side, on `options.threads` threads.
    pub fn new(p: &Packing, k: usize, options: &Options) -> Result<Self, String> {
        let err = |e: polypack_core::Error| e.to_string();
        let mut packing = tile(p, k).map_err(err)?;
        packing.sim.set_threads(options.threads);
        let relaxation = if options.fire {
            let fm = packing
                .start_relaxation(1e-4, 10.0, &[], WallPower::Own)
                .map_err(err)?;
            Some((fm, Fire::default()))
        } else {
            None
        };
        Ok(Stepped {
            packing,
            relaxation,
        })
    }

    /// `steps` dynamic steps, or FIRE iterations.
    pub fn step(&mut self, steps: u64) -> Result<(), String> {
        let sim = &mut self.packing.sim;
        match &mut self.relaxation {
            Some((fm, fire)) => sim.relax(fm, fire, steps, false).map(|_| ()),
            None => sim.run(steps).map(|_| ()),
        }
        .map_err(|e| e.to_string())
    }

    /// Particles.
    pub fn len(&self) -> u64 {
        self.packing.sim.len() as u64
    }
}
