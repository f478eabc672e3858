//! Where the contact-number changes between stop checks come from, on a saved packing:
//! `cargo run --release -p polypack-host --example network_probe -- results/paper-damped/alpha-1-seed-1 5`
//! (packing directory, rounds of 1000 steps). Per round it prints the changes (sum of |Δc| / 2,
//! the `--net-tol` measure) over all particles, over the rattler-free backbone, and over
//! contacts with overlap above 1e-3, 1e-2 and 1e-1 of the mean overlap; the rattlers; and the
//! P_c shift (the `--pc-tol` measure) over all particles and over the backbone.

use polypack_core::Error;
use polypack_host::analysis::structure::{remove_rattlers, Link};
use polypack_host::protocol::compaction::{changes, distribution_shift};
use polypack_host::setup::packing::Packing;
use polypack_host::sweep::load_packing;

/// Overlap thresholds, as fractions of the mean overlap, for the weak-contact columns.
const WEAK: [f64; 3] = [1e-3, 1e-2, 1e-1];

/// Contact numbers of one configuration, counted several ways.
struct Counts {
    all: Vec<u16>,
    backbone: Vec<u16>,
    above: Vec<Vec<u16>>,
}

fn counts(p: &mut Packing) -> Result<Counts, Error> {
    let c = p.sim.census()?;
    let n = p.sim.len();
    let links: Vec<Link> = c.contacts.iter().map(Link::from).collect();
    let all = (0..n)
        .map(|i| c.pair_counts[i] + u16::from(c.wall_counts[i]))
        .collect();
    let (removed, kept) = remove_rattlers(n, &links);
    let backbone = (0..n)
        .map(|i| if removed[i] { 0 } else { kept[i] as u16 })
        .collect();
    let overlap = |k: &polypack_core::Contact| k.overlap.to_num::<f64>();
    let mean = c.contacts.iter().map(overlap).sum::<f64>() / c.contacts.len().max(1) as f64;
    let above = WEAK
        .iter()
        .map(|f| {
            let mut v = vec![0u16; n];
            for (k, l) in c.contacts.iter().zip(&links) {
                if overlap(k) > f * mean {
                    v[l.i] += 1;
                    if let Some(j) = l.j {
                        v[j] += 1;
                    }
                }
            }
            v
        })
        .collect();
    Ok(Counts {
        all,
        backbone,
        above,
    })
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (dir, rounds) = match args.as_slice() {
        [dir] => (dir, 5),
        [dir, r] => (dir, r.parse().map_err(|e| format!("rounds {r}: {e}"))?),
        _ => return Err("usage: network_probe DIR [ROUNDS]".into()),
    };
    let (_, mut p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let mut prev = counts(&mut p).map_err(|e| e.to_string())?;
    println!("step all backbone >1e-3mean >1e-2mean >1e-1mean rattlers shift_all shift_backbone");
    for _ in 0..rounds {
        p.sim.run(1000).map_err(|e| e.to_string())?;
        let now = counts(&mut p).map_err(|e| e.to_string())?;
        let weak: Vec<String> = prev
            .above
            .iter()
            .zip(&now.above)
            .map(|(a, b)| changes(a, b).to_string())
            .collect();
        println!(
            "{} {} {} {} {} {:.2e} {:.2e}",
            p.sim.steps,
            changes(&prev.all, &now.all),
            changes(&prev.backbone, &now.backbone),
            weak.join(" "),
            now.backbone.iter().filter(|&&c| c == 0).count(),
            distribution_shift(&prev.all, &now.all),
            distribution_shift(&prev.backbone, &now.backbone)
        );
        prev = now;
    }
    Ok(())
}
