//! The size-aware Verlet list finds exactly the contacts of an O(N²) brute force.

use polypack_core::{
    count_contacts, Length, Model, ModelSpec, NeighborBuffers, NeighborList, PerParticle, Ratio,
    Speed,
};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Brute-force contact pairs (i < j) with an independent minimum-image computation.
fn brute(pos: &[[i64; 3]], radius: &[i64], box_len: [i64; 2]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let mut r2: i128 = 0;
            for k in 0..3 {
                let mut d = (pos[j][k] - pos[i][k]) as i128;
                if k < 2 {
                    let l = box_len[k] as i128;
                    d = d.rem_euclid(l);
                    if d >= l - d {
                        d -= l;
                    }
                }
                r2 += d * d;
            }
            let s = (radius[i] + radius[j]) as i128;
            if r2 < s * s {
                out.push((i, j));
            }
        }
    }
    out
}

struct Case {
    model: Model,
    classes: Vec<u8>,
    pos: Vec<[Length; 3]>,
    radius: Vec<i64>,
}

fn random_case(alpha: f64, n: usize, seed: u64, skin: f64) -> Case {
    let nc = if alpha == 1.0 { 1 } else { 10 };
    let radii: Vec<Length> = (0..nc)
        .map(|i| Length::from_num(0.5 * (1.0 + i as f64 * (alpha - 1.0) / 9.0)))
        .collect();
    let masses = vec![Ratio::ONE; nc];
    let side = 2.0 * (alpha + skin) + 1.0 + (n as f64).cbrt() * 0.7 * alpha.sqrt();
    let model = Model::new(&ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_num(side),
        box_y: Length::from_num(side * 1.13),
        damping: Ratio::ZERO,
        damping_ratio_cap: Ratio::ZERO,
        drag: Ratio::ZERO,
        dt: Ratio::from_num(0.01),
        skin: Length::from_num(skin),
        wall_mass: Ratio::from_num(1e3),
        wall_load: polypack_core::Force::ZERO,
        wall_speed_cap: Speed::ZERO,
        gravity_kick: polypack_core::Speed::ZERO,
    })
    .expect("model");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let [lx, ly] = model.box_len().map(|l| l.to_bits());
    let h = Length::from_num(side).to_bits();
    let mut classes = Vec::new();
    let mut pos = Vec::new();
    for k in 0..n {
        let c = (rng.next_u64() % nc as u64) as u8;
        let mut x = [
            (rng.next_u64() % lx as u64) as i64,
            (rng.next_u64() % ly as u64) as i64,
            (rng.next_u64() % h as u64) as i64,
        ];
        // Every few particles sit exactly on a periodic seam or a cell boundary.
        match k % 7 {
            0 => x[0] = 0,
            1 => x[1] = ly - 1,
            2 => x[0] = lx - 1,
            3 => x[2] = 0,
            _ => {}
        }
        classes.push(c);
        pos.push(x.map(Length::from_bits));
    }
    let radius = classes
        .iter()
        .map(|&c| radii[c as usize].to_bits())
        .collect();
    Case {
        model,
        classes,
        pos,
        radius,
    }
}

/// The census of `case` at `pos` by the list `nl`: its contacts (with the walls far away)
/// and each particle's pair count.
fn census(
    case: &Case,
    nl: &NeighborList<'_>,
    pos: &[[Length; 3]],
) -> (Vec<polypack_core::Contact>, Vec<u16>) {
    let n = case.pos.len();
    let mut contacts = vec![
        polypack_core::Contact {
            i: 0,
            partner: polypack_core::ContactPartner::BottomWall,
            overlap: Length::ZERO
        };
        64 * n
    ];
    let (mut pc, mut wc) = (vec![0u16; n], vec![0u8; n]);
    let t = count_contacts(
        &case.model,
        &PerParticle(&case.classes),
        pos,
        Length::from_num(1e6),
        nl,
        &mut pc,
        &mut wc,
        Some(&mut contacts),
    )
    .expect("census");
    contacts.truncate(t.pairs + t.bottom + t.top);
    (contacts, pc)
}

/// The contacts the list built at `list_pos` finds at `query_pos` (moved from `list_pos`
/// without wrapping); with `wrap`, after [`NeighborList::wrap_into_box`] has wrapped the
/// moved positions back into the box (it must keep the list valid).
fn listed(
    case: &Case,
    list_pos: &[[Length; 3]],
    query_pos: &[[Length; 3]],
    wrap: bool,
) -> Vec<(usize, usize)> {
    let n = case.pos.len();
    let mut cell_start = vec![0u32; case.model.grid_cells_needed(Length::from_num(200)) + 8];
    let (mut items, mut of, mut ls, mut list, mut refp) = (
        vec![0; n],
        vec![0; n],
        vec![0; n + 1],
        vec![0; 64 * n],
        vec![[Length::ZERO; 3]; n],
    );
    let mut nl = NeighborList::new(NeighborBuffers {
        cell_start: &mut cell_start,
        cell_items: &mut items,
        cell_of: &mut of,
        list_start: &mut ls,
        list: &mut list,
        reference: &mut refp,
        ids: &[],
    });
    let classes = PerParticle(&case.classes);
    nl.build(&case.model, &classes, list_pos).expect("build");
    let mut query_pos = query_pos.to_vec();
    if wrap {
        nl.wrap_into_box(&case.model, &mut query_pos[..]);
        let l = case.model.box_len().map(|l| l.to_bits());
        assert!(
            query_pos
                .iter()
                .all(|x| (0..2).all(|k| (0..l[k]).contains(&x[k].to_bits()))),
            "a wrapped position is outside the box"
        );
    }
    let (contacts, pc) = census(case, &nl, &query_pos[..]);
    let mut out: Vec<(usize, usize)> = contacts
        .iter()
        .filter_map(|c| match c.partner {
            polypack_core::ContactPartner::Particle(j) => Some((c.i as usize, j as usize)),
            _ => None,
        })
        .filter(|_| true)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    let total: usize = pc.iter().map(|&k| k as usize).sum();
    assert_eq!(
        total,
        2 * out.len(),
        "per-particle counts agree with the list"
    );
    out.sort();
    out
}

#[test]
fn grid_contacts_equal_brute_force_for_alpha_1_5_20() {
    for (alpha, n) in [(1.0, 400), (5.0, 300), (20.0, 250)] {
        for seed in 0..10 {
            let case = random_case(alpha, n, seed, 0.1);
            let raw: Vec<[i64; 3]> = case.pos.iter().map(|x| x.map(|c| c.to_bits())).collect();
            let expect = brute(
                &raw,
                &case.radius,
                case.model.box_len().map(|l| l.to_bits()),
            );
            let got = listed(&case, &case.pos, &case.pos, false);
            assert!(!expect.is_empty());
            assert_eq!(got, expect, "alpha {alpha} seed {seed}");
        }
    }
}

/// After moves shorter than half the skin, the old list still holds every contact.
#[test]
fn verlet_list_with_skin_survives_moves_below_half_the_skin() {
    let mut left_box = false;
    for (alpha, n) in [(1.0, 400), (5.0, 300), (20.0, 200)] {
        for seed in 0..5 {
            let skin = 0.2;
            let case = random_case(alpha, n, 100 + seed, skin);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let [lx, ly] = case.model.box_len().map(|l| l.to_bits());
            let half = Length::from_num(skin / 2.0 / 3f64.sqrt()).to_bits() as u64;
            let moved: Vec<[Length; 3]> = case
                .pos
                .iter()
                .map(|x| {
                    let mut y = x.map(|c| c.to_bits());
                    // Moved as the steps move them: not wrapped back into the box.
                    for c in y.iter_mut() {
                        *c += (rng.next_u64() % (2 * half)) as i64 - half as i64;
                    }
                    y.map(Length::from_bits)
                })
                .collect();
            left_box |= moved.iter().any(|x| {
                let (x, y) = (x[0].to_bits(), x[1].to_bits());
                !(0..lx).contains(&x) || !(0..ly).contains(&y)
            });
            let raw: Vec<[i64; 3]> = moved.iter().map(|x| x.map(|c| c.to_bits())).collect();
            let expect = brute(&raw, &case.radius, [lx, ly]);
            for wrap in [false, true] {
                let got = listed(&case, &case.pos, &moved, wrap);
                assert_eq!(got, expect, "alpha {alpha} seed {seed} wrapped {wrap}");
            }
        }
    }
    assert!(
        left_box,
        "no move left the box: the stored images were not exercised"
    );
}

/// Storage for one neighbour list of `n` particles.
struct ListStorage {
    cell_start: Vec<u32>,
    items: Vec<u32>,
    of: Vec<u32>,
    starts: Vec<u32>,
    list: Vec<u32>,
    reference: Vec<[Length; 3]>,
}

impl ListStorage {
    fn new(case: &Case) -> Self {
        let n = case.pos.len();
        ListStorage {
            cell_start: vec![0; case.model.grid_cells_needed(Length::from_num(200)) + 8],
            items: vec![0; n],
            of: vec![0; n],
            starts: vec![0; n + 1],
            list: vec![0; 64 * n],
            reference: vec![[Length::ZERO; 3]; n],
        }
    }

    fn list(&mut self) -> NeighborList<'_> {
        NeighborList::new(NeighborBuffers {
            cell_start: &mut self.cell_start,
            cell_items: &mut self.items,
            cell_of: &mut self.of,
            list_start: &mut self.starts,
            list: &mut self.list,
            reference: &mut self.reference,
            ids: &[],
        })
    }
}

/// A list searched in uneven parts (as the threads of the host search it) and put together
/// has the same entries as the list built whole; parts that do not cover every particle in
/// order are refused.
#[test]
fn a_list_searched_in_parts_equals_the_list_built_whole() {
    for (alpha, n) in [(1.0, 400), (5.0, 300), (20.0, 200)] {
        let case = random_case(alpha, n, 42, 0.2);
        let classes = PerParticle(&case.classes);
        let mut whole = ListStorage::new(&case);
        let mut nl = whole.list();
        nl.build(&case.model, &classes, &case.pos[..])
            .expect("build");
        let entries = nl.len(n);
        let expect: Vec<Vec<u32>> = (0..n).map(|i| nl.neighbors(i).to_vec()).collect();

        let mut parted = ListStorage::new(&case);
        let mut nl = parted.list();
        nl.bin(&case.model, &classes, &case.pos[..]).expect("bin");
        assert!(!nl.state().valid(), "a binned list is not yet valid");
        let cuts = [0, 1, n / 3, n / 3, n - 7, n];
        let mut parts = Vec::new();
        for w in cuts.windows(2) {
            let range = w[0]..w[1];
            let mut starts = vec![0u32; range.len() + 1];
            // Room for a few entries only: the count says how many there are.
            let mut out = vec![0u32; 3];
            let count = nl.search(
                &case.model,
                &classes,
                &case.pos[..],
                range.clone(),
                &mut starts,
                &mut out,
            );
            out.resize(count, 0);
            let again = nl.search(
                &case.model,
                &classes,
                &case.pos[..],
                range.clone(),
                &mut starts,
                &mut out,
            );
            assert_eq!(again, count);
            parts.push((range, starts, out));
        }
        let shuffled = [&parts[1], &parts[0]]
            .into_iter()
            .chain(&parts[2..])
            .map(|(r, s, o)| (r.clone(), &s[..], &o[..]));
        assert!(
            nl.install(&case.pos[..], shuffled).is_err(),
            "parts out of order"
        );
        let missing = parts[..parts.len() - 1]
            .iter()
            .map(|(r, s, o)| (r.clone(), &s[..], &o[..]));
        assert!(
            nl.install(&case.pos[..], missing).is_err(),
            "a part missing"
        );
        let all = parts.iter().map(|(r, s, o)| (r.clone(), &s[..], &o[..]));
        nl.install(&case.pos[..], all).expect("install");
        assert!(nl.state().valid());
        assert_eq!(nl.len(n), entries, "alpha {alpha}");
        for (i, e) in expect.iter().enumerate() {
            assert_eq!(nl.neighbors(i), &e[..], "alpha {alpha} particle {i}");
        }
        assert_eq!(nl.reference(), &case.pos[..]);
    }
}

/// Listed [`PairListing::Later`], every pair sits in the list of the particle stored later,
/// so that the force loop meets its partner where it has just left it, and is marked reversed
/// when the partner owns it (its force is computed from the owner's side): the partner is of
/// a smaller size level (one per doubling of the diameter), or of the same level with the
/// lower id. Listed [`PairListing::Owner`], a pair sits in its owner's list. The census names
/// the owner first either way.
#[test]
fn a_pair_is_listed_with_the_later_particle_and_marked_with_its_owner() {
    use polypack_core::image::{partner, reversed};
    use polypack_core::PairListing;
    for ((alpha, n), listing) in [(1.0, 400), (5.0, 300), (20.0, 250)]
        .into_iter()
        .flat_map(|c| [(c, PairListing::Later), (c, PairListing::Owner)])
    {
        let mut case = random_case(alpha, n, 9, 0.2);
        case.model.set_pair_listing(listing);
        let later = listing == PairListing::Later;
        let classes = PerParticle(&case.classes);
        // Ids in an order unrelated to storage, as a spatial sort leaves them.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut ids: Vec<u32> = (0..n as u32).collect();
        for k in (1..n).rev() {
            ids.swap(k, (rng.next_u64() % (k as u64 + 1)) as usize);
        }
        let mut s = ListStorage::new(&case);
        let mut nl = NeighborList::new(NeighborBuffers {
            cell_start: &mut s.cell_start,
            cell_items: &mut s.items,
            cell_of: &mut s.of,
            list_start: &mut s.starts,
            list: &mut s.list,
            reference: &mut s.reference,
            ids: &ids,
        });
        nl.build(&case.model, &classes, &case.pos[..])
            .expect("build");
        // The size level of a radius, counted as the model documents it: doublings of the
        // diameter above the smallest.
        let r_min = case.radius.iter().copied().min().expect("particles");
        let level = |r: i64| (0..).take_while(|&l| r >= r_min << (l + 1)).count();
        // Whether particle `a` owns its pair with `b`.
        let owns = |a: usize, b: usize| {
            let (la, lb) = (level(case.radius[a]), level(case.radius[b]));
            la < lb || (la == lb && ids[a] < ids[b])
        };
        let (mut earlier, mut turned, mut turned_across) = (0, 0, 0);
        for i in 0..n {
            for &e in nl.neighbors(i) {
                let j = partner(e);
                if later {
                    assert!(j < i, "alpha {alpha}: {i} lists a later {j}");
                    assert_eq!(reversed(e), owns(j, i), "alpha {alpha}: {i}, {j}");
                } else {
                    assert!(owns(i, j) && !reversed(e), "alpha {alpha}: {i} lists {j}");
                }
                turned += usize::from(reversed(e));
                earlier += usize::from(j < i);
                let across = level(case.radius[i]) != level(case.radius[j]);
                turned_across += usize::from(across && reversed(e));
            }
        }
        if later {
            assert!(turned > 0 && turned < earlier, "alpha {alpha}");
            // Pairs across levels are listed by their larger particle too, when it is
            // stored later.
            assert_eq!(turned_across > 0, alpha > 1.0, "alpha {alpha}");
        } else {
            assert_eq!(turned, 0, "alpha {alpha}");
        }
        let (contacts, _) = census(&case, &nl, &case.pos[..]);
        assert!(!contacts.is_empty());
        for c in &contacts {
            if let polypack_core::ContactPartner::Particle(b) = c.partner {
                let (a, b) = (c.i as usize, b as usize);
                assert!(
                    owns(a, b),
                    "alpha {alpha}: contact ({a}, {b}) does not name its owner first"
                );
            }
        }
    }
}
