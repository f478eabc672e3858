//! Size-aware neighbour search: a grid per size level and a Verlet half list with a skin.
//!
//! Classes are grouped into levels, one per doubling of the diameter; level `l` is binned
//! in a grid of cell size `2 R_max(l) + skin`. A particle scans its own level and every larger
//! one, at most 3 cells per axis each, so a small particle never scans the hundreds of small
//! cells that a single grid sized for `d_max` would make it visit. A pair is owned by the
//! particle of the smaller level, or within a level by the lower id (see
//! [`NeighborBuffers::ids`]). Which of the two owns a pair decides the sign of the separation
//! its force is computed from, and so the rounding of that force: tying ownership to ids, not
//! to where particles are stored, lets the caller store them in any order (a spatial one, for
//! the cache) and get the same bits.
//!
//! A pair is listed once: in its owner's list, or (from [`LATER_FROM`] particles on, by
//! default: [`PairListing`]) in the list of the one stored later, marked
//! [`crate::image::reversed`] when the other owns it. So in a large system every partner is
//! stored before the particle whose list holds it, and the force loop, going through the
//! particles in storage order, finds the partner's position and sums where it has just left
//! them, in the cache: with the partner stored after, the loop's first touch of it went to
//! the last-level cache or to memory. A particle then also scans the smaller levels' grids,
//! for the partners stored before it there, which costs a list build more cells.
//!
//! The list is rebuilt when some particle has moved more than half the skin since the last
//! build, so any pair not in the list is still apart.

use crate::classes::ClassMap;
use crate::error::{Buffer, Error};
use crate::image;
use crate::model::{Model, PairListing, MAX_LEVELS};
use crate::pair::{norm2, separation};
use crate::units::Length;
use crate::vectors::{Vectors, VectorsMut};

/// Particles from which a pair is listed with the particle stored later by default
/// ([`PairListing::BySize`]; see the module's documentation): within a level FIRE iterations
/// at 147,000 spheres ran 1.41× faster so, at 972,000 1.11×, and across levels as well
/// another 1.28× at 972,000 (α = 5); at 27,000, whose state the last-level cache holds,
/// 0.96–0.99×, and at 3000 0.90× (the forces' pass there sums each particle's share while
/// its entries last, and reversed pairs break those runs; `docs/performance.md`).
pub const LATER_FROM: usize = 1 << 16;

/// Caller-provided storage of the neighbour search.
#[derive(Debug)]
pub struct NeighborBuffers<'a> {
    /// Cell offsets, at least [`Model::grid_cells_needed`] long.
    pub cell_start: &'a mut [u32],
    /// Particle indices sorted by cell; one per particle.
    pub cell_items: &'a mut [u32],
    /// Cell of each particle; one per particle.
    pub cell_of: &'a mut [u32],
    /// Start of each particle's neighbours in `list`; particles + 1.
    pub list_start: &'a mut [u32],
    /// Neighbour indices (half list).
    pub list: &'a mut [u32],
    /// Positions at the last build; one per particle.
    pub reference: &'a mut [[Length; 3]],
    /// The id of the particle stored at each index, one per particle, or empty when ids are
    /// the indices. Within a level the pair belongs to the lower id.
    pub ids: &'a [u32],
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct LevelGrid {
    n: [i64; 3],
    offset: usize,
}

/// What a [`NeighborList`] knows besides its buffers: whether the list is valid and how the
/// grid was laid out. Plain data, so an owner of the buffers can keep it between steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ListState {
    grids: [LevelGrid; MAX_LEVELS],
    z_lo: i64,
    valid: bool,
    builds: u64,
    later: bool,
}

impl ListState {
    /// Whether the list holds its pairs with the particle stored later (and so
    /// may hold [`crate::image::reversed`] entries): fixed when a build bins the particles,
    /// by [`crate::PairListing`].
    pub fn later(&self) -> bool {
        self.later
    }
    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }
    /// Whether the list is valid for the current positions.
    pub fn valid(&self) -> bool {
        self.valid
    }
    /// Marks the list invalid (it is rebuilt at the next use); the build count stays.
    pub fn invalidate(&mut self) {
        self.valid = false;
    }
}

/// The Verlet list and the grid it was built from.
#[derive(Debug)]
pub struct NeighborList<'a> {
    bufs: NeighborBuffers<'a>,
    st: ListState,
}

impl<'a> NeighborList<'a> {
    /// Wraps buffers; the first [`NeighborList::ensure`] builds the list.
    pub fn new(bufs: NeighborBuffers<'a>) -> Self {
        NeighborList {
            bufs,
            st: ListState::default(),
        }
    }

    /// Wraps buffers that already hold the list described by `st` (from [`NeighborList::state`]).
    pub fn resume(bufs: NeighborBuffers<'a>, st: ListState) -> Self {
        NeighborList { bufs, st }
    }

    /// The list's state, to keep between borrows of the buffers.
    pub fn state(&self) -> ListState {
        self.st
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.st.builds
    }

    /// Number of entries of the current list.
    pub fn len(&self, particles: usize) -> usize {
        self.bufs
            .list_start
            .get(particles)
            .map_or(0, |&e| e as usize)
    }

    /// Whether the list is empty.
    pub fn is_empty(&self, particles: usize) -> bool {
        self.len(particles) == 0
    }

    /// Forces a rebuild at the next [`NeighborList::ensure`].
    pub fn invalidate(&mut self) {
        self.st.valid = false;
    }

    /// The list entries of particle `i`'s neighbours (as [`crate::PairListing`] says, those
    /// it owns, or those stored before it): each is
    /// the partner's index ([`crate::image::partner`]), the periodic image the pair uses and
    /// whether the partner owns the pair ([`crate::image::reversed`]).
    #[inline(always)]
    pub fn neighbors(&self, i: usize) -> &[u32] {
        self.span(i, i + 1)
    }

    /// The entries of particles `first..end`, one after another: the concatenation of
    /// their [`NeighborList::neighbors`].
    #[inline(always)]
    pub(crate) fn span(&self, first: usize, end: usize) -> &[u32] {
        let s = self.bufs.list_start[first] as usize;
        let e = self.bufs.list_start[end] as usize;
        &self.bufs.list[s..e]
    }

    /// Rebuilds the list if it is invalid, after wrapping the positions into the box (see
    /// [`wrap_positions`]). Returns whether it rebuilt.
    pub fn ensure<C: ClassMap, P: VectorsMut<Length> + ?Sized>(
        &mut self,
        model: &Model,
        classes: &C,
        positions: &mut P,
    ) -> Result<bool, Error> {
        if self.st.valid {
            return Ok(false);
        }
        wrap_positions(model, positions);
        self.build(model, classes, positions)?;
        Ok(true)
    }

    /// Wraps the positions back into the box (x and y in `[0, L)`) and keeps a valid list
    /// valid: each entry's image and each reference position follow the wrap, so every
    /// listed separation and every distance moved since the build is unchanged. The steps
    /// leave positions unwrapped between builds ([`crate::image`]); a caller wraps them
    /// before it reads them (the [`crate::Stepper`] does when it is dropped).
    pub fn wrap_into_box<P: VectorsMut<Length> + ?Sized>(
        &mut self,
        model: &Model,
        positions: &mut P,
    ) {
        let n = positions.count();
        if !self.st.valid {
            wrap_positions(model, positions);
            return;
        }
        let b = &mut self.bufs;
        let n = n.min(b.cell_of.len()).min(b.reference.len());
        // The wrap step of each particle, as an image code, in the binning scratch (which
        // only a build uses).
        let mut any = false;
        for i in 0..n {
            let mut x = positions.at(i);
            let w = [0, 1].map(|a| image::wrap_step(x[a].to_bits(), model.box_len[a]));
            b.cell_of[i] = image::code_of(w);
            if w != [0, 0] {
                any = true;
                let r = &mut b.reference[i];
                for a in 0..2 {
                    let shift = w[a] * model.box_len[a];
                    x[a] = Length::from_bits(x[a].to_bits() + shift);
                    r[a] = Length::from_bits(r[a].to_bits() + shift);
                }
                positions.set(i, x);
            }
        }
        if !any {
            return;
        }
        let end = b.list_start.get(n).map_or(0, |&e| e as usize);
        for i in 0..n {
            let wi = image::shifts_of(b.cell_of[i]);
            let (s, e) = (b.list_start[i] as usize, b.list_start[i + 1] as usize);
            for e in &mut b.list[s.min(end)..e.min(end)] {
                let j = image::partner(*e);
                let wj = image::shifts_of(b.cell_of[j]);
                if wi != wj {
                    let code = image::rewrapped(image::code(*e) as u32, wi, wj);
                    *e = image::entry(j, code, image::reversed(*e));
                }
            }
        }
    }

    /// Start of each particle's neighbours in the list, particles + 1 entries: a prefix sum of
    /// the pair work, for splitting particles into ranges of equal work.
    pub fn offsets(&self) -> &[u32] {
        &self.bufs.list_start[..]
    }

    /// Positions at the last build (the skin is measured from them).
    pub fn reference(&self) -> &[[Length; 3]] {
        &self.bufs.reference[..]
    }

    fn check_len(buffer: Buffer, needed: usize, provided: usize) -> Result<(), Error> {
        if provided < needed {
            Err(Error::BufferTooSmall {
                buffer,
                needed,
                provided,
            })
        } else {
            Ok(())
        }
    }

    /// Bins every particle and builds the half list.
    pub fn build<C: ClassMap, P: Vectors<Length> + ?Sized>(
        &mut self,
        model: &Model,
        classes: &C,
        positions: &P,
    ) -> Result<(), Error> {
        self.bin(model, classes, positions)?;
        let n = positions.count();
        let b = &mut self.bufs;
        let grid = Grid {
            st: &self.st,
            cell_start: b.cell_start,
            cell_items: b.cell_items,
            ids: b.ids,
        };
        let count = grid.search(
            model,
            classes,
            positions,
            0..n,
            &mut b.list_start[..=n],
            b.list,
        );
        Self::check_len(Buffer::NeighborList, count, b.list.len())?;
        self.finish(positions);
        Ok(())
    }

    /// The first part of a build that threads share: checks the buffers and the positions and
    /// bins every particle. The list is invalid until [`NeighborList::install`] has put in the
    /// [`NeighborList::search`] results of every particle.
    pub fn bin<C: ClassMap, P: Vectors<Length> + ?Sized>(
        &mut self,
        model: &Model,
        classes: &C,
        positions: &P,
    ) -> Result<(), Error> {
        self.st.valid = false;
        let n = positions.count();
        self.st.later = match model.pair_listing {
            PairListing::BySize => n >= LATER_FROM,
            PairListing::Owner => false,
            PairListing::Later => true,
        };
        let b = &mut self.bufs;
        for (len, need) in [
            (b.cell_items.len(), n),
            (b.cell_of.len(), n),
            (b.reference.len(), n),
            (b.list_start.len(), n + 1),
        ] {
            Self::check_len(Buffer::Particles, need, len)?;
        }
        if !b.ids.is_empty() {
            Self::check_len(Buffer::Particles, n, b.ids.len())?;
        }
        if n > image::MAX_PARTICLES {
            return Err(Error::InvalidParameter {
                name: "particles",
                allowed: "at most 2^27 particles (the list entry's index bits)",
            });
        }
        if classes.covers().is_some_and(|c| c < n) {
            return Err(Error::BufferTooSmall {
                buffer: Buffer::Particles,
                needed: n,
                provided: classes.covers().unwrap_or(0),
            });
        }
        let (mut z_lo, mut z_hi) = (i64::MAX, i64::MIN);
        for i in 0..n {
            let x = positions.at(i);
            model.check_position(i, &x)?;
            z_lo = z_lo.min(x[2].to_bits());
            z_hi = z_hi.max(x[2].to_bits());
        }
        if n == 0 {
            z_lo = 0;
            z_hi = 0;
        }
        self.st.z_lo = z_lo;
        let mut total = 0usize;
        for l in 0..model.n_levels {
            let h = model.level_cell[l];
            let g = LevelGrid {
                n: [
                    (model.box_len[0] / h).max(1),
                    (model.box_len[1] / h).max(1),
                    (z_hi - z_lo) / h + 1,
                ],
                offset: total,
            };
            // Cell indices are u32: a grid finer than that is a scene the search cannot bin.
            total = (g.n[0] as u128 * g.n[1] as u128 * g.n[2] as u128)
                .checked_add(total as u128)
                .filter(|t| *t < u32::MAX as u128)
                .ok_or(Error::InvalidParameter {
                    name: "grid",
                    allowed: "fewer than 2^32 cells (particles too small for the cell)",
                })? as usize;
            self.st.grids[l] = g;
        }
        Self::check_len(Buffer::GridCells, total + 1, b.cell_start.len())?;

        // Counting sort of particles by cell, stable in index order.
        let starts = &mut b.cell_start[..=total];
        starts.fill(0);
        for i in 0..n {
            let x = positions.at(i);
            let c = classes.class_of(i);
            let l = model.level_of[c] as usize;
            let g = &self.st.grids[l];
            let h = model.level_cell[l];
            let ix = cell_coord(x[0].to_bits(), model.box_len[0], g.n[0]);
            let iy = cell_coord(x[1].to_bits(), model.box_len[1], g.n[1]);
            let iz = (x[2].to_bits() - z_lo) / h;
            let cell = g.offset + ((iz * g.n[1] + iy) * g.n[0] + ix) as usize;
            b.cell_of[i] = cell as u32;
            starts[cell + 1] += 1;
        }
        for k in 1..=total {
            starts[k] += starts[k - 1];
        }
        for i in 0..n {
            let cell = b.cell_of[i] as usize;
            b.cell_items[starts[cell] as usize] = i as u32;
            starts[cell] += 1;
        }
        for k in (1..=total).rev() {
            starts[k] = starts[k - 1];
        }
        starts[0] = 0;
        Ok(())
    }

    /// The half-list entries of the particles of `range`, after [`NeighborList::bin`] with the
    /// same positions: `starts[k]` (`range.len() + 1` of them) is where particle
    /// `range.start + k`'s entries start in `out`. Returns the number of entries; entries
    /// beyond `out.len()` are counted but not written (call again with room for them). Any
    /// split of the particles into ranges gives the same entries as [`NeighborList::build`].
    pub fn search<C: ClassMap, P: Vectors<Length> + ?Sized>(
        &self,
        model: &Model,
        classes: &C,
        positions: &P,
        range: core::ops::Range<usize>,
        starts: &mut [u32],
        out: &mut [u32],
    ) -> usize {
        let b = &self.bufs;
        let grid = Grid {
            st: &self.st,
            cell_start: b.cell_start,
            cell_items: b.cell_items,
            ids: b.ids,
        };
        grid.search(model, classes, positions, range, starts, out)
    }

    /// Completes a shared build: puts the [`NeighborList::search`] results `parts` (each the
    /// range it covers, its starts and its entries, in particle order, covering every
    /// particle) into the list.
    pub fn install<'p, P: Vectors<Length> + ?Sized>(
        &mut self,
        positions: &P,
        parts: impl IntoIterator<Item = (core::ops::Range<usize>, &'p [u32], &'p [u32])>,
    ) -> Result<(), Error> {
        let n = positions.count();
        let b = &mut self.bufs;
        Self::check_len(Buffer::Particles, n + 1, b.list_start.len())?;
        let mut next = 0usize;
        let mut count = 0usize;
        for (range, starts, entries) in parts {
            let len = range.len();
            if range.start != next || range.end > n || starts.len() < len + 1 {
                return Err(Error::InvalidParameter {
                    name: "neighbour search parts",
                    allowed: "consecutive ranges from particle 0, each with its starts",
                });
            }
            let found = starts[len] as usize;
            let end = count + found;
            Self::check_len(Buffer::NeighborList, end, b.list.len())?;
            b.list[count..end].copy_from_slice(&entries[..found]);
            for (dst, &s) in b.list_start[range].iter_mut().zip(&starts[..len]) {
                *dst = (count + s as usize) as u32;
            }
            count = end;
            next += len;
        }
        if next != n {
            return Err(Error::InvalidParameter {
                name: "neighbour search parts",
                allowed: "consecutive ranges from particle 0, each with its starts",
            });
        }
        b.list_start[n] = count as u32;
        self.finish(positions);
        Ok(())
    }

    /// Records the positions the list was built at and marks it valid.
    fn finish<P: Vectors<Length> + ?Sized>(&mut self, positions: &P) {
        let n = positions.count();
        for (i, r) in self.bufs.reference[..n].iter_mut().enumerate() {
            *r = positions.at(i);
        }
        self.st.valid = true;
        self.st.builds += 1;
    }
}

/// Wraps every position into the box along x and y (an exact ±L, only for a position one
/// box length would bring in; any other is left for the build to refuse). The list is not
/// touched: call it on an invalid list only ([`NeighborList::wrap_into_box`] keeps a valid
/// one valid).
pub fn wrap_positions<P: VectorsMut<Length> + ?Sized>(model: &Model, positions: &mut P) {
    for i in 0..positions.count() {
        let mut x = positions.at(i);
        let w = [0, 1].map(|a| image::wrap_step(x[a].to_bits(), model.box_len[a]));
        if w != [0, 0] {
            for a in 0..2 {
                x[a] = Length::from_bits(x[a].to_bits() + w[a] * model.box_len[a]);
            }
            positions.set(i, x);
        }
    }
}

/// The binned particles, as the search reads them.
struct Grid<'g> {
    st: &'g ListState,
    cell_start: &'g [u32],
    cell_items: &'g [u32],
    ids: &'g [u32],
}

impl Grid<'_> {
    /// See [`NeighborList::search`].
    fn search<C: ClassMap, P: Vectors<Length> + ?Sized>(
        &self,
        model: &Model,
        classes: &C,
        positions: &P,
        range: core::ops::Range<usize>,
        starts: &mut [u32],
        out: &mut [u32],
    ) -> usize {
        let ids = self.ids;
        let later = self.st.later;
        // Whether `j` has the lower id, and so owns a pair within a level.
        let lower = |j: usize, i: usize| {
            if ids.is_empty() {
                j < i
            } else {
                ids[j] < ids[i]
            }
        };
        // With the later particle's lists `i` lists the partners stored before it, of every
        // level, the pair reversed when the partner owns it: it is of a smaller level, or
        // of the same and has the lower id. Otherwise `i` lists the pairs it owns.
        let listed = |i: usize, j: usize| if later { j < i } else { lower(i, j) };
        let z_lo = self.st.z_lo;
        let mut count = 0usize;
        let cap = out.len();
        for (k, i) in range.clone().enumerate() {
            starts[k] = count.min(u32::MAX as usize) as u32;
            let ci = classes.class_of(i);
            let li = model.level_of[ci] as usize;
            let xi = &positions.at(i);
            // A particle scans the smaller levels only for the partners it lists there,
            // those stored before it.
            let first_level = if later { 0 } else { li };
            for l in first_level..model.n_levels {
                // Whether `i` lists only some of this level's near candidates (`listed`): with
                // the later particle's lists, or in its own level; in a larger one it owns
                // every pair. And whether the partner owns a pair listed here: always in a
                // smaller level, by id in its own.
                let filtered = later || l == li;
                let (partner_owns, by_id) = (later && l < li, later && l == li);
                let g = self.st.grids[l];
                let cut = model.radius[ci] + model.level_rmax[l] + model.skin;
                let h = model.level_cell[l];
                let rx = axis_range(xi[0].to_bits(), cut, model.box_len[0], g.n[0]);
                let ry = axis_range(xi[1].to_bits(), cut, model.box_len[1], g.n[1]);
                let z = xi[2].to_bits() - z_lo;
                let z0 = (z - cut).div_euclid(h).max(0);
                let z1 = (z + cut).div_euclid(h).min(g.n[2] - 1);
                for iz in z0..=z1 {
                    for iy in rx_iter(ry, g.n[1]) {
                        for ix in rx_iter(rx, g.n[0]) {
                            let cell = g.offset + ((iz * g.n[1] + iy) * g.n[0] + ix) as usize;
                            let (s, e) = (
                                self.cell_start[cell] as usize,
                                self.cell_start[cell + 1] as usize,
                            );
                            for &j in &self.cell_items[s..e] {
                                let j = j as usize;
                                let cj = classes.class_of(j);
                                let xj = positions.at(j);
                                let d = separation(xi, &xj, model.box_len);
                                // Without a branch on either test: which candidates a
                                // particle lists and which are near follow no pattern the
                                // CPU could predict. The entry goes into the next slot, which
                                // the next listed pair overwrites if this one is not.
                                let take = (norm2(&d) < model.cutoff2[ci][cj])
                                    & (!filtered || listed(i, j));
                                if count < cap {
                                    let code = image::minimum_image(xi, &xj, model.box_len);
                                    let rev = partner_owns | (by_id && lower(j, i));
                                    out[count] = image::entry(j, code, rev);
                                }
                                count += usize::from(take);
                            }
                        }
                    }
                }
            }
        }
        starts[range.len()] = count.min(u32::MAX as usize) as u32;
        count
    }
}

/// Cell coordinate of `x ∈ [0, l)` on an axis of `n` cells: `floor(x n / l)`, exact.
#[inline(always)]
fn cell_coord(x: i64, l: i64, n: i64) -> i64 {
    ((x as i128 * n as i128) / l as i128).clamp(0, n as i128 - 1) as i64
}

/// Cells `[lo, hi]` (unwrapped) covering `[x - cut, x + cut]` on a periodic axis.
#[inline(always)]
fn axis_range(x: i64, cut: i64, l: i64, n: i64) -> (i64, i64) {
    let lo = ((x - cut) as i128 * n as i128).div_euclid(l as i128) as i64;
    let hi = ((x + cut) as i128 * n as i128).div_euclid(l as i128) as i64;
    (lo, hi)
}

/// Iterates the wrapped cells of a range, each distinct cell once.
#[inline(always)]
fn rx_iter((lo, hi): (i64, i64), n: i64) -> impl Iterator<Item = i64> {
    let (lo, hi) = if hi - lo + 1 >= n {
        (0, n - 1)
    } else {
        (lo, hi)
    };
    (lo..=hi).map(move |k| k.rem_euclid(n))
}
