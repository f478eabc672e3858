//! Two structure measures next to Φ and Z: the packing-fraction profile Φ(z) between the
//! walls (the layering the bulk window leaves out) and the radial distribution function g(r)
//! of the centres in the bulk window. Pure functions of the configuration, in `d_min` units.

use crate::analysis::structure::slab_volume;
use std::f64::consts::PI;

/// Width of a Φ(z) slab, in `d_min`: a tenth of the smallest diameter resolves the first
/// layers at each wall.
pub const PROFILE_BIN: f64 = 0.1;

/// Width of a g(r) shell, in `d_min`.
pub const RDF_BIN: f64 = 0.02;

/// Largest g(r) distance, in units of `d_max` (and at most half the shorter box side).
pub const RDF_RANGE_DMAX: f64 = 3.0;

/// One slab of the Φ(z) profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slab {
    /// Bottom of the slab (distance from the bottom wall).
    pub lo: f64,
    /// Top of the slab.
    pub hi: f64,
    /// Solid volume in the slab over the slab's volume (sphere caps exact).
    pub phi: f64,
}

/// Φ(z) from the bottom wall (`z = 0`) to the top wall (`height`) in slabs of `bin` (the
/// last one ends at the wall): each sphere's volume between a slab's planes, exactly, over
/// the slab's volume `area · (hi − lo)`.
pub fn phi_profile(z: &[f64], diameter: &[f64], area: f64, height: f64, bin: f64) -> Vec<Slab> {
    let slabs = (height / bin).ceil().max(1.0) as usize;
    let bounds = |k: usize| (k as f64 * bin, ((k + 1) as f64 * bin).min(height));
    let mut solid = vec![0.0; slabs];
    for (&zc, &d) in z.iter().zip(diameter) {
        let r = d / 2.0;
        let first = (((zc - r) / bin).floor().max(0.0) as usize).min(slabs - 1);
        let last = (((zc + r) / bin).floor().max(0.0) as usize).min(slabs - 1);
        for (k, s) in solid.iter_mut().enumerate().take(last + 1).skip(first) {
            let (lo, hi) = bounds(k);
            *s += slab_volume(zc, r, lo, hi);
        }
    }
    solid
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let (lo, hi) = bounds(k);
            Slab {
                lo,
                hi,
                phi: v / (area * (hi - lo)),
            }
        })
        .collect()
}

/// One shell of g(r).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shell {
    /// Inner radius.
    pub lo: f64,
    /// Outer radius.
    pub hi: f64,
    /// Pairs at a distance in `[lo, hi)` per centre, over what an ideal gas of the same
    /// density would have.
    pub g: f64,
}

/// The configuration g(r) reads: centres (x, y periodic with `box_len`, z between walls).
#[derive(Debug, Clone, Copy)]
pub struct Centres<'a> {
    /// Positions, `d_min`.
    pub positions: &'a [[f64; 3]],
    /// Periodic box sides along x and y.
    pub box_len: [f64; 2],
}

/// g(r) of the centres in the window `lo ≤ z ≤ hi`, out to `r_max` in shells of `bin`: each
/// window centre's partners anywhere in the cell (minimum image in x and y), counted per
/// shell, over the window's centres and the ideal-gas count `ρ · 4/3 π (hi³ − lo³)`, with `ρ`
/// the window's number density. A window at least `r_max` from each wall keeps every shell
/// inside the cell, so no wall correction is needed.
pub fn radial_distribution(
    c: &Centres<'_>,
    window: (f64, f64),
    r_max: f64,
    bin: f64,
) -> Vec<Shell> {
    let shells = (r_max / bin).floor().max(1.0) as usize;
    let inside: Vec<usize> = (0..c.positions.len())
        .filter(|&i| (window.0..=window.1).contains(&c.positions[i][2]))
        .collect();
    let mut counts = vec![0u64; shells];
    let grid = Grid::new(c, r_max);
    let image = |d: f64, l: f64| d - l * (d / l).round();
    for &i in &inside {
        let a = c.positions[i];
        grid.near(a, |j| {
            if j == i {
                return;
            }
            let b = c.positions[j];
            let dx = image(b[0] - a[0], c.box_len[0]);
            let dy = image(b[1] - a[1], c.box_len[1]);
            let dz = b[2] - a[2];
            let r = (dx * dx + dy * dy + dz * dz).sqrt();
            let k = (r / bin).floor();
            if k < shells as f64 {
                counts[k as usize] += 1;
            }
        });
    }
    let volume = c.box_len[0] * c.box_len[1] * (window.1 - window.0);
    let density = inside.len() as f64 / volume;
    counts
        .iter()
        .enumerate()
        .map(|(k, &n)| {
            let (lo, hi) = (k as f64 * bin, (k + 1) as f64 * bin);
            let ideal = density * 4.0 / 3.0 * PI * (hi.powi(3) - lo.powi(3));
            let per_centre = n as f64 / inside.len().max(1) as f64;
            Shell {
                lo,
                hi,
                g: if ideal > 0.0 { per_centre / ideal } else { 0.0 },
            }
        })
        .collect()
}

/// The centres binned in cells at least `r_max` wide, so a centre's partners within `r_max`
/// are in its own and the neighbouring cells (periodic in x and y).
struct Grid {
    n: [usize; 3],
    size: [f64; 3],
    z_lo: f64,
    start: Vec<usize>,
    items: Vec<usize>,
}

impl Grid {
    fn new(c: &Centres<'_>, r_max: f64) -> Grid {
        let (z_lo, z_hi) = c
            .positions
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), x| {
                (lo.min(x[2]), hi.max(x[2]))
            });
        let (z_lo, z_hi) = if z_lo <= z_hi {
            (z_lo, z_hi)
        } else {
            (0.0, 0.0)
        };
        let extent = [c.box_len[0], c.box_len[1], (z_hi - z_lo).max(r_max)];
        let n = extent.map(|e| ((e / r_max).floor() as usize).clamp(1, 1024));
        let size = [0, 1, 2].map(|k| extent[k] / n[k] as f64);
        let mut g = Grid {
            n,
            size,
            z_lo,
            start: vec![0; n[0] * n[1] * n[2] + 1],
            items: vec![0; c.positions.len()],
        };
        let cells: Vec<usize> = c.positions.iter().map(|x| g.cell_of(*x)).collect();
        for &k in &cells {
            g.start[k + 1] += 1;
        }
        for k in 1..g.start.len() {
            g.start[k] += g.start[k - 1];
        }
        let mut next = g.start.clone();
        for (i, &k) in cells.iter().enumerate() {
            g.items[next[k]] = i;
            next[k] += 1;
        }
        g
    }

    fn coord(&self, x: [f64; 3]) -> [usize; 3] {
        let at =
            |v: f64, k: usize| ((v / self.size[k]).floor().max(0.0) as usize).min(self.n[k] - 1);
        let wrap = |v: f64, l: f64| v.rem_euclid(l);
        [
            at(wrap(x[0], self.size[0] * self.n[0] as f64), 0),
            at(wrap(x[1], self.size[1] * self.n[1] as f64), 1),
            at(x[2] - self.z_lo, 2),
        ]
    }

    fn cell_of(&self, x: [f64; 3]) -> usize {
        let [i, j, k] = self.coord(x);
        (k * self.n[1] + j) * self.n[0] + i
    }

    /// Calls `f` with every centre in the cells around `x` (each cell once).
    fn near(&self, x: [f64; 3], mut f: impl FnMut(usize)) {
        let c = self.coord(x);
        let around = |k: usize, periodic: bool| -> Vec<usize> {
            let n = self.n[k];
            let mut v: Vec<usize> = if periodic {
                [n - 1, 0, 1].iter().map(|d| (c[k] + d) % n).collect()
            } else {
                (c[k].saturating_sub(1)..=(c[k] + 1).min(n - 1)).collect()
            };
            v.sort_unstable();
            v.dedup();
            v
        };
        let (xs, ys, zs) = (around(0, true), around(1, true), around(2, false));
        for &k in &zs {
            for &j in &ys {
                for &i in &xs {
                    let cell = (k * self.n[1] + j) * self.n[0] + i;
                    for &p in &self.items[self.start[cell]..self.start[cell + 1]] {
                        f(p);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_profile_is_its_disc_areas_and_sums_to_its_volume() {
        // One sphere of diameter 1 centred at z = 0.55 in a 2 x 2 cell: in each slab the
        // solid fraction is π ∫ (R² − (z − c)²) dz / (A Δz), computed here independently.
        let (zc, r, area, bin) = (0.55, 0.5, 4.0, 0.1);
        let p = phi_profile(&[zc], &[1.0], area, 1.2, bin);
        assert_eq!(p.len(), 12);
        let mut total = 0.0;
        for s in &p {
            let (a, b) = ((s.lo - zc).max(-r), (s.hi - zc).min(r));
            let expect = if b > a {
                PI * (r * r * (b - a) - (b.powi(3) - a.powi(3)) / 3.0) / (area * (s.hi - s.lo))
            } else {
                0.0
            };
            assert!((s.phi - expect).abs() < 1e-12, "{s:?} against {expect}");
            total += s.phi * area * (s.hi - s.lo);
        }
        assert!((total - PI / 6.0).abs() < 1e-12);
        // A 0.05-wide last slab ends at the wall.
        let q = phi_profile(&[zc], &[1.0], area, 1.15, bin);
        assert!((q[11].hi - 1.15).abs() < 1e-12);
    }

    #[test]
    fn a_simple_cubic_lattice_has_its_shells_at_1_sqrt2_sqrt3() {
        // 6 x 6 x 12 lattice of spacing 1, periodic in x and y; centres of the middle layers:
        // 6 neighbours at 1, 12 at √2, 8 at √3, 6 at 2.
        let mut pos = vec![];
        for z in 0..12 {
            for y in 0..6 {
                for x in 0..6 {
                    pos.push([x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5]);
                }
            }
        }
        let c = Centres {
            positions: &pos,
            box_len: [6.0, 6.0],
        };
        let (window, bin) = ((4.0, 8.0), 0.07);
        let g = radial_distribution(&c, window, 2.2, bin);
        let density = 1.0; // 144 centres in 6 x 6 x 4
        let count = |r: f64| {
            let s = g.iter().find(|s| s.lo <= r && r < s.hi).expect("shell");
            s.g * density * 4.0 / 3.0 * PI * (s.hi.powi(3) - s.lo.powi(3))
        };
        for (r, n) in [
            (1.0, 6.0),
            (2f64.sqrt(), 12.0),
            (3f64.sqrt(), 8.0),
            (2.0, 6.0),
        ] {
            assert!(
                (count(r) - n).abs() < 1e-9,
                "{n} neighbours at {r}: {}",
                count(r)
            );
        }
        let total: f64 = g
            .iter()
            .map(|s| s.g * density * 4.0 / 3.0 * PI * (s.hi.powi(3) - s.lo.powi(3)))
            .sum();
        assert!((total - 32.0).abs() < 1e-9, "{total}");
    }

    #[test]
    fn the_cell_search_finds_what_every_pair_finds() {
        // Random centres (a fixed LCG, so the test is the same everywhere) in a 7.3 x 5.1 x 9
        // cell: the binned count per shell equals the count over all pairs.
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let box_len = [7.3, 5.1];
        let pos: Vec<[f64; 3]> = (0..400)
            .map(|_| [next() * box_len[0], next() * box_len[1], next() * 9.0])
            .collect();
        let c = Centres {
            positions: &pos,
            box_len,
        };
        let (window, r_max, bin) = ((2.0, 7.0), 2.0, 0.1);
        let g = radial_distribution(&c, window, r_max, bin);
        let image = |d: f64, l: f64| d - l * (d / l).round();
        let mut brute = vec![0u64; g.len()];
        for (i, a) in pos.iter().enumerate() {
            if !(window.0..=window.1).contains(&a[2]) {
                continue;
            }
            for (j, b) in pos.iter().enumerate() {
                let d = [
                    image(b[0] - a[0], box_len[0]),
                    image(b[1] - a[1], box_len[1]),
                    b[2] - a[2],
                ];
                let k = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / bin).floor();
                if j != i && k < g.len() as f64 {
                    brute[k as usize] += 1;
                }
            }
        }
        let inside = pos
            .iter()
            .filter(|a| (window.0..=window.1).contains(&a[2]))
            .count() as f64;
        let density = inside / (box_len[0] * box_len[1] * (window.1 - window.0));
        for (s, &n) in g.iter().zip(&brute) {
            let ideal = density * 4.0 / 3.0 * PI * (s.hi.powi(3) - s.lo.powi(3));
            assert!((s.g * ideal * inside - n as f64).abs() < 1e-6, "{s:?}: {n}");
        }
        assert!(brute.iter().sum::<u64>() > 1000);
    }
}
