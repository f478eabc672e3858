//! Limits checked before anything is allocated: thread counts, particle numbers the core can
//! index, and the memory a job needs against what the machine has.

use crate::error::InputError;

/// Most threads a command takes: beyond this a thread pool only costs memory and start-up.
pub const MAX_THREADS: usize = 256;

/// Most particles of one packing: as many as the core's neighbour-list entries can index.
pub const MAX_PARTICLES: usize = polypack_core::image::MAX_PARTICLES;

/// Bytes one particle of a running packing needs at most (state, force sums, cells, the
/// neighbour list, which grows with density; measured ~155 on one thread and ~335 on two):
/// generous, so that running out of memory is refused here instead of aborting later.
const BYTES_PER_PARTICLE: u64 = 1024;

/// Extra bytes per particle for each thread stepping it (its copies and sums).
const BYTES_PER_PARTICLE_THREAD: u64 = 64;

/// Checks `--threads`.
pub fn validate_threads(threads: usize) -> Result<(), InputError> {
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(InputError(format!(
            "--threads = {threads} is not allowed: must be in 1..={MAX_THREADS}"
        )));
    }
    Ok(())
}

/// Refuses `concurrent` packings of up to `particles` particles on `threads` threads that
/// the core cannot index or the machine cannot hold.
pub fn check_memory(particles: usize, concurrent: usize, threads: usize) -> Result<(), InputError> {
    if particles > MAX_PARTICLES {
        return Err(InputError(format!(
            "--particles = {particles} is not allowed: at most {MAX_PARTICLES}"
        )));
    }
    let need = (particles as u64)
        .saturating_mul(BYTES_PER_PARTICLE + BYTES_PER_PARTICLE_THREAD * threads as u64)
        .saturating_mul(concurrent as u64);
    if let Some(available) = available_memory() {
        if need > available {
            let gib = |b: u64| b as f64 / f64::from(1u32 << 30);
            return Err(InputError(format!(
                "--particles = {particles} needs about {:.1} GiB ({concurrent} packing(s) at once), but {:.1} GiB of memory are available",
                gib(need),
                gib(available)
            )));
        }
    }
    Ok(())
}

/// `MemAvailable` of `/proc/meminfo`, bytes (`None` where there is no such file).
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absurd_sizes_are_refused_and_sane_ones_pass() {
        assert!(validate_threads(0).is_err());
        assert!(validate_threads(MAX_THREADS + 1).is_err());
        assert!(validate_threads(usize::MAX).is_err());
        assert!(validate_threads(2).is_ok());
        let e = check_memory(usize::MAX, 1, 1).expect_err("too many").0;
        assert!(e.contains("at most 134217728"), "{e}");
        assert!(check_memory(1000, 2, 2).is_ok());
        if available_memory().is_some() {
            let e = check_memory(MAX_PARTICLES, 64, 256).expect_err("too big").0;
            assert!(e.contains("GiB of memory are available"), "{e}");
        }
    }
}
