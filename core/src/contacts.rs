//! Contact census of a configuration: per-particle contact numbers (particle and wall contacts
//! apart) and, optionally, the contact list with overlaps and elastic normal forces.

use crate::classes::ClassMap;
use crate::error::{Buffer, Error};
use crate::image::listed_separation;
use crate::model::Model;
use crate::neighbor::NeighborList;
use crate::pair::norm2;
use crate::units::{Force, Length, LENGTH_FRAC};

/// The other body of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ContactPartner {
    /// Another particle, by index (always larger level, or same level and larger id: see
    /// [`crate::NeighborBuffers::ids`]).
    Particle(u32),
    /// The bottom wall.
    BottomWall,
    /// The top wall.
    TopWall,
}

/// One contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// The particle.
    pub i: u32,
    /// What it touches.
    pub partner: ContactPartner,
    /// Overlap `R_i + R_j − r` (or into the wall).
    pub overlap: Length,
}

impl Contact {
    /// Elastic normal force `k_n δ`: the static contact force (at rest the dashpot is silent).
    pub fn force(&self) -> Force {
        Force::from_bits(self.overlap.to_bits() << (crate::units::FORCE_FRAC - LENGTH_FRAC))
    }
}

/// Totals of a census.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContactTotals {
    /// Particle–particle contacts.
    pub pairs: usize,
    /// Contacts with the bottom wall.
    pub bottom: usize,
    /// Contacts with the top wall.
    pub top: usize,
    /// Sum of elastic forces on the top wall (raw [`Force`]).
    pub top_force_bits: i64,
}

/// Counts contacts (strictly positive overlap) at `positions`, which must be the positions the
/// neighbour list is valid for (call [`NeighborList::ensure`] first, or right after a step).
/// `pair_counts[i]` gets particle contacts, `wall_counts[i]` wall contacts. If `out` is given,
/// contacts are written to it in particle order; if it is too short, the census still
/// completes and the error says how many entries were needed.
#[allow(clippy::too_many_arguments)]
pub fn count_contacts<C: ClassMap>(
    model: &Model,
    classes: &C,
    positions: &[[Length; 3]],
    wall_z: Length,
    neighbors: &NeighborList<'_>,
    pair_counts: &mut [u16],
    wall_counts: &mut [u8],
    mut out: Option<&mut [Contact]>,
) -> Result<ContactTotals, Error> {
    let n = positions.len();
    if pair_counts.len() < n || wall_counts.len() < n {
        return Err(Error::BufferTooSmall {
            buffer: Buffer::Particles,
            needed: n,
            provided: pair_counts.len().min(wall_counts.len()),
        });
    }
    pair_counts[..n].fill(0);
    wall_counts[..n].fill(0);
    let mut t = ContactTotals::default();
    let mut written = 0usize;
    let mut push = |c: Contact, out: &mut Option<&mut [Contact]>| {
        if let Some(buf) = out.as_deref_mut() {
            if let Some(slot) = buf.get_mut(written) {
                *slot = c;
            }
        }
        written += 1;
    };
    for i in 0..n {
        let ci = classes.class_of(i);
        let ri = model.radius[ci];
        for &e in neighbors.neighbors(i) {
            let jj = crate::image::partner(e);
            let j = jj as u32;
            let cj = classes.class_of(jj);
            let shift = model.image_shift[crate::image::code(e)];
            let r2 = norm2(&listed_separation(&positions[i], &positions[jj], shift));
            if r2 < model.contact2[ci][cj] {
                let r = r2.isqrt() as i64;
                t.pairs += 1;
                pair_counts[i] = pair_counts[i].saturating_add(1);
                pair_counts[jj] = pair_counts[jj].saturating_add(1);
                let overlap = Length::from_bits(ri + model.radius[cj] - r);
                // The pair's owner first, whichever list holds it.
                let (owner, other) = if crate::image::reversed(e) {
                    (j, i as u32)
                } else {
                    (i as u32, j)
                };
                push(
                    Contact {
                        i: owner,
                        partner: ContactPartner::Particle(other),
                        overlap,
                    },
                    &mut out,
                );
            }
        }
        let z = positions[i][2].to_bits();
        if ri - z > 0 {
            t.bottom += 1;
            wall_counts[i] += 1;
            push(
                Contact {
                    i: i as u32,
                    partner: ContactPartner::BottomWall,
                    overlap: Length::from_bits(ri - z),
                },
                &mut out,
            );
        }
        let top = z + ri - wall_z.to_bits();
        if top > 0 {
            t.top += 1;
            wall_counts[i] += 1;
            t.top_force_bits += top << (crate::units::FORCE_FRAC - LENGTH_FRAC);
            push(
                Contact {
                    i: i as u32,
                    partner: ContactPartner::TopWall,
                    overlap: Length::from_bits(top),
                },
                &mut out,
            );
        }
    }
    if let Some(buf) = out {
        if buf.len() < written {
            return Err(Error::BufferTooSmall {
                buffer: Buffer::Contacts,
                needed: written,
                provided: buf.len(),
            });
        }
    }
    Ok(t)
}
