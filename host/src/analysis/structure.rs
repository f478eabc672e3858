//! Structure of a packing, as pure functions of the configuration and its contact list:
//! packing fraction (whole cell and a bulk window with exact cap volumes), coordination,
//! rattlers removed iteratively, floating particles, P_c(c) and P_dc(d_r, c).

use std::f64::consts::PI;

/// A contact for the analysis: particle `i` with particle `j`, or with a wall (`j = None`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// First particle.
    pub i: usize,
    /// Second particle, `None` for a wall.
    pub j: Option<usize>,
}

impl From<&polypack_core::Contact> for Link {
    fn from(c: &polypack_core::Contact) -> Link {
        Link {
            i: c.i as usize,
            j: match c.partner {
                polypack_core::ContactPartner::Particle(j) => Some(j as usize),
                _ => None,
            },
        }
    }
}

/// Mean contact number of the particles [`remove_rattlers`] kept (`removed`, `kept` as it
/// returns them); 0 when it kept none.
pub fn mean_stable_contacts(removed: &[bool], kept: &[usize]) -> f64 {
    let stable = removed.iter().filter(|r| !**r).count();
    if stable == 0 {
        return 0.0;
    }
    let sum: usize = kept
        .iter()
        .zip(removed)
        .filter(|(_, r)| !**r)
        .map(|(c, _)| c)
        .sum();
    sum as f64 / stable as f64
}

/// Fewest contacts of a mechanically stable frictionless sphere in 3D (d + 1).
pub const STABLE_CONTACTS: usize = 4;

/// Contact number of every particle (a wall contact counts for the particle).
pub fn contact_numbers(n: usize, links: &[Link]) -> Vec<usize> {
    let mut c = vec![0; n];
    for l in links {
        c[l.i] += 1;
        if let Some(j) = l.j {
            c[j] += 1;
        }
    }
    c
}

/// Removes rattlers (fewer than [`STABLE_CONTACTS`] contacts) together with their contacts,
/// repeatedly, until every remaining particle has at least 4. Returns the mask of removed
/// particles and the contact numbers of the rest.
pub fn remove_rattlers(n: usize, links: &[Link]) -> (Vec<bool>, Vec<usize>) {
    let mut c = contact_numbers(n, links);
    let mut removed = vec![false; n];
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for l in links {
        if let Some(j) = l.j {
            adj[l.i].push(j);
            adj[j].push(l.i);
        }
    }
    let mut stack: Vec<usize> = (0..n).filter(|&i| c[i] < STABLE_CONTACTS).collect();
    while let Some(i) = stack.pop() {
        if removed[i] {
            continue;
        }
        removed[i] = true;
        for &j in &adj[i] {
            if !removed[j] {
                c[j] -= 1;
                if c[j] < STABLE_CONTACTS {
                    stack.push(j);
                }
            }
        }
    }
    (removed, c)
}

/// Volume of a sphere of radius `r` centred at height `zc` between the planes `lo < hi`.
pub fn slab_volume(zc: f64, r: f64, lo: f64, hi: f64) -> f64 {
    let u1 = (lo - zc).max(-r);
    let u2 = (hi - zc).min(r);
    if u2 <= u1 {
        return 0.0;
    }
    PI * (r * r * (u2 - u1) - (u2 * u2 * u2 - u1 * u1 * u1) / 3.0)
}

/// What the analysis reports for one packing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Structure {
    /// Particle volume over cell volume (bottom to top wall).
    pub phi: f64,
    /// Same in the bulk window `[lo, hi]`, spheres cut by it counted by their caps.
    pub phi_bulk: f64,
    /// Mean contact number over all particles.
    pub z: f64,
    /// Mean contact number over the mechanically stable particles.
    pub z_mech: f64,
    /// Mean contact number of particles centred in the bulk window.
    pub z_bulk: f64,
    /// Mean contact number of the mechanically stable particles centred in the bulk window
    /// (their contacts in the stable network, partners outside the window included).
    pub z_mech_bulk: f64,
    /// Fraction of particles removed as rattlers.
    pub rattler_fraction: f64,
    /// Fraction with no contact at all.
    pub floating_fraction: f64,
    /// `counts[c]`: particles with exactly `c` contacts.
    pub pc_counts: Vec<usize>,
    /// `[class][c]`: particles of a class with exactly `c` contacts.
    pub pdc_counts: Vec<Vec<usize>>,
    /// `counts[c]` over the particles centred in the bulk window (contacts with partners
    /// outside it count), as long as `pc_counts`.
    pub pc_counts_bulk: Vec<usize>,
    /// Bulk window used.
    pub bulk_window: (f64, f64),
}

impl Structure {
    /// Fraction of all particles with exactly `c` contacts.
    pub fn pc(&self, c: usize) -> f64 {
        fraction(&self.pc_counts, c)
    }

    /// Fraction of the particles centred in the bulk window with exactly `c` contacts.
    pub fn pc_bulk(&self, c: usize) -> f64 {
        fraction(&self.pc_counts_bulk, c)
    }
}

/// `counts[c]` over the sum of `counts` (0 for an empty histogram or `c` beyond it).
fn fraction(counts: &[usize], c: usize) -> f64 {
    let n: usize = counts.iter().sum();
    counts.get(c).map_or(0.0, |&k| k as f64 / n.max(1) as f64)
}

/// Geometry the analysis needs: per-particle height, diameter and class, and the cell.
#[derive(Debug, Clone, Copy)]
pub struct Cell<'a> {
    /// Height of each particle centre.
    pub z: &'a [f64],
    /// Diameter of each particle.
    pub diameter: &'a [f64],
    /// Class of each particle.
    pub class: &'a [usize],
    /// Number of classes.
    pub classes: usize,
    /// Cross-section `L_x L_y`.
    pub area: f64,
    /// Top wall height (bottom wall at 0).
    pub height: f64,
}

/// Analyses a packing; the bulk window leaves out `margin` next to each wall.
pub fn analyse(cell: &Cell<'_>, links: &[Link], margin: f64) -> Structure {
    let n = cell.z.len();
    let vol = |d: f64| PI / 6.0 * d * d * d;
    let total: f64 = cell.diameter.iter().map(|&d| vol(d)).sum();
    let (lo, hi) = (margin, cell.height - margin);
    let bulk: f64 = if hi > lo {
        cell.z
            .iter()
            .zip(cell.diameter)
            .map(|(&z, &d)| slab_volume(z, d / 2.0, lo, hi))
            .sum::<f64>()
            / (cell.area * (hi - lo))
    } else {
        f64::NAN
    };
    let c = contact_numbers(n, links);
    let (removed, c_stable) = remove_rattlers(n, links);
    let kept = removed.iter().filter(|r| !**r).count();
    let z_mech = mean_stable_contacts(&removed, &c_stable);
    let inside: Vec<usize> = (0..n)
        .filter(|&i| cell.z[i] >= lo && cell.z[i] <= hi)
        .collect();
    let z_bulk = inside.iter().map(|&i| c[i]).sum::<usize>() as f64 / inside.len().max(1) as f64;
    let mut removed_outside = removed.clone();
    for (i, r) in removed_outside.iter_mut().enumerate() {
        *r |= cell.z[i] < lo || cell.z[i] > hi;
    }
    let z_mech_bulk = mean_stable_contacts(&removed_outside, &c_stable);
    let cmax = c.iter().copied().max().unwrap_or(0).max(12);
    let mut pc_counts = vec![0; cmax + 1];
    let mut pdc_counts = vec![vec![0; cmax + 1]; cell.classes];
    for i in 0..n {
        pc_counts[c[i]] += 1;
        pdc_counts[cell.class[i]][c[i]] += 1;
    }
    let mut pc_counts_bulk = vec![0; cmax + 1];
    for &i in &inside {
        pc_counts_bulk[c[i]] += 1;
    }
    let nf = n.max(1) as f64;
    Structure {
        phi: total / (cell.area * cell.height),
        phi_bulk: bulk,
        z: c.iter().sum::<usize>() as f64 / nf,
        z_mech,
        z_bulk,
        z_mech_bulk,
        rattler_fraction: (n - kept) as f64 / nf,
        floating_fraction: c.iter().filter(|&&k| k == 0).count() as f64 / nf,
        pc_counts,
        pdc_counts,
        pc_counts_bulk,
        bulk_window: (lo, hi),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_volume_of_whole_and_half_sphere() {
        let v = 4.0 / 3.0 * PI;
        assert!((slab_volume(0.0, 1.0, -5.0, 5.0) - v).abs() < 1e-12);
        assert!((slab_volume(0.0, 1.0, 0.0, 5.0) - v / 2.0).abs() < 1e-12);
        assert_eq!(slab_volume(0.0, 1.0, 2.0, 5.0), 0.0);
    }

    /// Bulk statistics count the particles centred in the window, with all their contacts,
    /// and the stable network as the whole cell's iterated removal leaves it (hand-counted).
    #[test]
    fn bulk_window_statistics_by_hand() {
        // Centres: 0 and 5 next to the walls, 1..=4 inside [1, 9].
        let z = [0.5, 5.0, 5.0, 5.0, 5.0, 9.5];
        let d = [1.0; 6];
        let class = [0; 6];
        let cell = Cell {
            z: &z,
            diameter: &d,
            class: &class,
            classes: 1,
            area: 4.0,
            height: 10.0,
        };
        let wall = |i| Link { i, j: None };
        let pair = |i, j| Link { i, j: Some(j) };
        let mut links = vec![pair(1, 4), pair(2, 0), pair(2, 5)];
        links.extend([0, 0, 0, 0, 1, 1, 1, 1, 4, 4, 4].map(wall));
        // Contacts: 0:5, 1:5, 2:2, 3:0, 4:4, 5:1. Removal takes 5 and 2, which leaves 0 with 4:
        // stable 0 (4), 1 (5), 4 (4).
        let s = analyse(&cell, &links, 1.0);
        assert_eq!(s.pc_counts_bulk[..6], [1, 0, 1, 0, 1, 1]);
        assert_eq!(s.pc_bulk(0), 0.25);
        assert_eq!(s.z_bulk, 11.0 / 4.0);
        assert_eq!(s.z_mech, 13.0 / 3.0);
        assert_eq!(s.z_mech_bulk, 4.5);
        assert_eq!(s.pc_counts[..6], [1, 1, 1, 0, 1, 2]);
    }

    #[test]
    fn rattler_cascade_needs_iteration() {
        // Particle 0 has 4 contacts, but one of them is particle 1, which has 3 (a rattler).
        // Removing 1 leaves 0 with 3: a single pass would keep 0, iteration removes it.
        // Particles 2..=4 and the walls hold 0; 5, 6 hold 1.
        let mut links = vec![
            Link { i: 0, j: Some(1) },
            Link { i: 1, j: Some(5) },
            Link { i: 1, j: Some(6) },
        ];
        links.extend([2, 3, 4].map(|j| Link { i: 0, j: Some(j) }));
        // hmm: 0 now has 4 contacts (1,2,3,4); make 2..4 stable with four wall-like contacts each
        for k in [2, 3, 4, 5, 6] {
            for _ in 0..4 {
                links.push(Link { i: k, j: None });
            }
        }
        let (removed, _) = remove_rattlers(7, &links);
        let single_pass: Vec<bool> = contact_numbers(7, &links).iter().map(|&c| c < 4).collect();
        assert_eq!(
            single_pass,
            vec![false, true, false, false, false, false, false]
        );
        assert_eq!(removed, vec![true, true, false, false, false, false, false]);
    }
}
