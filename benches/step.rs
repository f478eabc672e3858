//! Step throughput on dense packings, and the neighbour-list rebuild alone.
//!
//! Fixture: a packing of `BASE` spheres compacted by the host protocol (taken from
//! `results/quick/` when the README's quick sweep has run, else cached under
//! `target/polypack-bench/`, built on first use: minutes), tiled 3 × 3 across the periodic
//! plane to 27,000 spheres, so every particle sits in a real jammed environment.
//! Run: `cargo bench --bench step` (ids `step/alpha1`, `step-2-threads/alpha1`,
//! `rebuild/alpha1`, `contacts/alpha1`, ..., and `scaling/N` for α = 1 at N = 3,000 to
//! 972,000: the cost per particle-step should not grow with N).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use polypack_host::config::RunConfig;
use polypack_host::io::checkpoint::{encode, restore};
use polypack_host::protocol::{compact, Hooks, StopCriterion, Watch};
use polypack_host::setup::packing::{setup, tile, Numerics, Packing};
use polypack_host::setup::physics::Physics;
use std::path::PathBuf;

const BASE: usize = 3000;
const TILE: usize = 3;
const STEPS: u64 = 20;

/// The dense `BASE`-sphere packing at `alpha`.
fn base(alpha: f64) -> Packing {
    let num = Numerics::default();
    let mut p = setup(
        &Physics::default(),
        &polypack_host::setup::sizes::Sizes::Paper,
        alpha,
        BASE,
        1,
        &num,
    )
    .expect("setup");
    // The job of these defaults, which the cached checkpoint carries.
    let id = RunConfig {
        alpha,
        particles: BASE,
        ..RunConfig::default()
    }
    .identity();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/polypack-bench");
    let file = dir.join(format!("dense-a{alpha}-n{BASE}.ckpt"));
    // The quick sweep (seed 1, its own record) leaves this packing; its config.toml says how.
    let quick =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("results/quick/alpha-{alpha}"));
    if quick.join("result.csv").exists() {
        if let Ok((_, p)) = polypack_host::sweep::load_packing(&quick) {
            return p;
        }
    }
    match std::fs::read(&file) {
        Ok(bytes) => {
            restore(&mut p, &bytes, id).expect("cached fixture");
        }
        Err(_) => {
            eprintln!(
                "building the dense fixture for alpha {alpha} (cached in {})",
                file.display()
            );
            compact(
                &mut p,
                &StopCriterion::default(),
                None,
                &mut Watch::default(),
                &mut Hooks {
                    checkpoint_every: 0,
                    checkpoint: &mut |_, _| Ok(()),
                    progress: &mut |_| {},
                    interrupted: &|| false,
                },
            )
            .expect("fixture compacts");
            std::fs::create_dir_all(&dir).expect("cache dir");
            std::fs::write(&file, encode(&p, &Watch::default(), id)).expect("cache");
        }
    }
    p
}

/// [`base`] tiled `k × k`, after one warm-up step (which builds the neighbour list).
fn tiled(p: &Packing, k: usize) -> Packing {
    let mut t = tile(p, k).expect("tile");
    t.sim.run(1).expect("warm-up step");
    t
}

fn benches(c: &mut Criterion) {
    // POLYPACK_BENCH_ALPHAS=1,5 limits the size ratios (each fixture may take minutes to build).
    let alphas: Vec<f64> = std::env::var("POLYPACK_BENCH_ALPHAS")
        .ok()
        .map(|s| s.split(',').filter_map(|a| a.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![1.0, 3.0, 5.0]);
    for alpha in alphas {
        let dense = base(alpha);
        let mut p = tiled(&dense, TILE);
        let n = p.sim.len() as u64;
        let census = p.sim.census().expect("census");
        eprintln!(
            "alpha {alpha}: {n} spheres, phi {:.4}, {:.2} contacts and {:.2} list entries per sphere, {:.0} bytes per sphere",
            p.phi(),
            census.contacts.len() as f64 / n as f64,
            p.sim.neighbor_entries() as f64 / n as f64,
            p.sim.bytes_per_particle()
        );
        let mut g = c.benchmark_group("step");
        g.sample_size(10);
        g.throughput(Throughput::Elements(n * STEPS));
        g.bench_function(format!("alpha{alpha}"), |b| {
            b.iter(|| p.sim.run(STEPS).expect("steps"))
        });
        g.finish();
        let mut g = c.benchmark_group("step-2-threads");
        g.sample_size(10);
        g.throughput(Throughput::Elements(n * STEPS));
        p.sim.set_threads(2);
        g.bench_function(format!("alpha{alpha}"), |b| {
            b.iter(|| p.sim.run(STEPS).expect("steps"))
        });
        p.sim.set_threads(1);
        g.finish();
        let mut g = c.benchmark_group("rebuild");
        g.sample_size(10);
        g.throughput(Throughput::Elements(n));
        g.bench_function(format!("alpha{alpha}"), |b| {
            b.iter(|| p.sim.rebuild_neighbors().expect("rebuild"))
        });
        g.finish();
        let mut g = c.benchmark_group("contacts");
        g.sample_size(10);
        g.throughput(Throughput::Elements(n));
        g.bench_function(format!("alpha{alpha}"), |b| {
            b.iter(|| p.sim.census().expect("census"))
        });
        g.finish();
        if alpha == 1.0 {
            scaling(c, &dense);
        }
    }
}

/// Cost per particle-step against N: the 3000-sphere packing tiled 1, 3, 6 and 18 times per
/// side (3,000 to 972,000 spheres).
fn scaling(c: &mut Criterion, dense: &Packing) {
    let mut g = c.benchmark_group("scaling");
    g.sample_size(10);
    for k in [1, 3, 6, 18] {
        let mut p = tiled(dense, k);
        let n = p.sim.len() as u64;
        eprintln!(
            "scaling: {n} spheres, {:.0} bytes per sphere",
            p.sim.bytes_per_particle()
        );
        // At least 5 steps: every call moves the particles into the stepping order and back
        // (see `polypack_host::engine::storage_order`), which one step alone would overweight.
        let steps = (STEPS * 27_000 / n).max(5);
        g.throughput(Throughput::Elements(n * steps));
        g.bench_function(format!("{n}"), |b| {
            b.iter(|| p.sim.run(steps).expect("steps"))
        });
    }
    g.finish();
}

criterion_group!(step, benches);
criterion_main!(step);
