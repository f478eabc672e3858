//! Where do contact-number changes between stop checks come from? Loads a packing directory and
//! prints, per 1000 steps, the change count over all particles, over the rattler-free backbone,
//! and over contacts with overlap above fractions of the mean overlap.
use polypack_core::ContactPartner;
use polypack_host::analysis::{remove_rattlers, Link};
use polypack_host::sweep::load_packing;

fn counts(p: &mut polypack_host::packing::Packing) -> (Vec<u16>, Vec<u16>, Vec<Vec<u16>>) {
    let c = p.sim.census().unwrap();
    let n = p.sim.len();
    let links: Vec<Link> = c
        .contacts
        .iter()
        .map(|k| Link {
            i: k.i as usize,
            j: match k.partner {
                ContactPartner::Particle(j) => Some(j as usize),
                _ => None,
            },
        })
        .collect();
    let all: Vec<u16> = (0..n)
        .map(|i| c.pair_counts[i] + u16::from(c.wall_counts[i]))
        .collect();
    let (removed, bc) = remove_rattlers(n, &links);
    let backbone: Vec<u16> = (0..n)
        .map(|i| if removed[i] { 0 } else { bc[i] as u16 })
        .collect();
    let mean: f64 = c
        .contacts
        .iter()
        .map(|k| k.overlap.to_num::<f64>())
        .sum::<f64>()
        / c.contacts.len() as f64;
    let mut thr = vec![];
    for f in [1e-3, 1e-2, 1e-1] {
        let mut v = vec![0u16; n];
        for (k, l) in c.contacts.iter().zip(&links) {
            if k.overlap.to_num::<f64>() > f * mean {
                v[l.i] += 1;
                if let Some(j) = l.j {
                    v[j] += 1;
                }
            }
        }
        thr.push(v);
    }
    (all, backbone, thr)
}

fn ch(a: &[u16], b: &[u16]) -> u64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| u64::from(x.abs_diff(*y)))
        .sum::<u64>()
        .div_ceil(2)
}

/// Total-variation distance between the contact-number distributions of two count vectors.
fn tv(a: &[u16], b: &[u16]) -> f64 {
    let mut h = [0i64; 64];
    for (x, y) in a.iter().zip(b) {
        h[(*x as usize).min(63)] += 1;
        h[(*y as usize).min(63)] -= 1;
    }
    h.iter().map(|d| d.unsigned_abs()).sum::<u64>() as f64 / (2.0 * a.len() as f64)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (_, mut p) = load_packing(std::path::Path::new(&a[1])).unwrap();
    let rounds: usize = a.get(2).map_or(5, |s| s.parse().unwrap());
    let mut prev = counts(&mut p);
    println!("step all backbone >1e-3mean >1e-2mean >1e-1mean rattlers tv_all tv_backbone");
    for _ in 0..rounds {
        p.sim.run(1000).unwrap();
        let now = counts(&mut p);
        let ratt = now.1.iter().filter(|&&c| c == 0).count();
        println!(
            "{} {} {} {} {} {} {} {:.2e} {:.2e}",
            p.sim.steps,
            ch(&prev.0, &now.0),
            ch(&prev.1, &now.1),
            ch(&prev.2[0], &now.2[0]),
            ch(&prev.2[1], &now.2[1]),
            ch(&prev.2[2], &now.2[2]),
            ratt,
            tv(&prev.0, &now.0),
            tv(&prev.1, &now.1)
        );
        prev = now;
    }
}
