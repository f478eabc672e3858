//! The lanes on AVX-512F and IFMA (`vpmadd52luq`, `vpmadd52huq`: 52 × 52-bit products, low
//! and high halves), and the blocked kernel's prefetch hint. The only `unsafe` code of the
//! crate: the feature test's `xgetbv`, the call into the `target_feature` function, its
//! loads, gathers and stores, each on memory of a reference it is given, and `prefetcht0`.
#![allow(unsafe_code)]

use super::{Block, LaneLaws, BLOCK, LANES, NO_LANE};
use crate::contact_law::{LIMB, SERIES, SERIES_RANGE};
use core::arch::x86_64::*;

/// AVX-512F and IFMA by `cpuid`, and the ZMM and mask state enabled by the operating system
/// (`XCR0` bits 1, 2, 5, 6, 7).
pub(super) fn available() -> bool {
    if cfg!(all(
        target_feature = "avx512f",
        target_feature = "avx512ifma"
    )) {
        return true;
    }
    let leaf1 = __cpuid(1);
    if leaf1.ecx & (1 << 27) == 0 || __cpuid(0).eax < 7 {
        return false;
    }
    let leaf7 = __cpuid_count(7, 0);
    if leaf7.ebx & (1 << 16) == 0 || leaf7.ebx & (1 << 21) == 0 {
        return false;
    }
    // SAFETY: OSXSAVE (leaf 1, ECX bit 27) is set, so XGETBV may be executed.
    let xcr0 = unsafe { xcr0() };
    xcr0 & 0xe6 == 0xe6
}

/// `prefetcht0` of the line at `p`.
#[inline(always)]
pub(super) fn prefetch(p: *const i8) {
    // SAFETY: `prefetcht0` is SSE, which every x86-64 CPU has; it is a hint that reads
    // nothing the program sees and does not fault, whatever the address.
    unsafe { _mm_prefetch::<_MM_HINT_T0>(p) }
}

/// `XCR0`.
///
/// # Safety
/// The CPU must report OSXSAVE.
#[target_feature(enable = "xsave")]
unsafe fn xcr0() -> u64 {
    // SAFETY: the caller checked OSXSAVE.
    unsafe { _xgetbv(0) }
}

/// [`super::classify`] on the lanes; `available()` must hold (the model only sets its
/// `lanes` flag where it does).
#[inline]
pub(super) fn classify<const FORCES: bool>(
    laws: &LaneLaws,
    block: &mut Block,
    n: usize,
    single: bool,
) {
    // SAFETY: the CPU has AVX-512F and IFMA (the model's `lanes` flag, which gates this
    // call, is only set where `available()` holds).
    unsafe { classify_lanes::<FORCES>(laws, block, n.min(BLOCK), single) }
}

/// `a < b` for two-limb numbers `(hi, lo)`.
#[inline]
#[target_feature(enable = "avx512f")]
fn less(ah: __m512i, al: __m512i, bh: __m512i, bl: __m512i) -> __mmask8 {
    _mm512_cmplt_epu64_mask(ah, bh)
        | (_mm512_cmpeq_epu64_mask(ah, bh) & _mm512_cmplt_epu64_mask(al, bl))
}

/// A component of the elastic force vector, `(q d + 2^51) >> 52` for the Q.52 overlap `q`
/// (below 2^52) and a component `d` (`a = |d|` below 2^52), rounded as
/// [`crate::contact_law::force_vector`] rounds `q · 2^12` (half up), from the product of `q`
/// and `|d|`.
#[inline]
#[target_feature(enable = "avx512f,avx512ifma")]
fn force_component(q: __m512i, d: __m512i, a: __m512i) -> __m512i {
    let zero = _mm512_setzero_si512();
    let half = _mm512_set1_epi64(1 << (LIMB - 1));
    let lo = _mm512_madd52lo_epu64(zero, q, a);
    let hi = _mm512_madd52hi_epu64(zero, q, a);
    let negative = _mm512_cmplt_epi64_mask(d, zero);
    // d ≥ 0: hi + (lo ≥ 2^51); d < 0: −(hi + (lo > 2^51)).
    let up = (_mm512_cmpge_epu64_mask(lo, half) & !negative)
        | (_mm512_cmpgt_epu64_mask(lo, half) & negative);
    let m = _mm512_mask_add_epi64(hi, up, hi, _mm512_set1_epi64(1));
    _mm512_mask_sub_epi64(m, negative, zero, m)
}

/// [`force_component`] of eight lanes, for the tests; `available()` must hold.
#[cfg(test)]
pub(super) fn force_components(q: &[u64; 8], d: &[i64; 8]) -> [i64; 8] {
    assert!(available());
    let mut out = [0i64; 8];
    // SAFETY: the CPU has AVX-512F and IFMA (asserted); the loads and the store are of
    // eight-element arrays of 64-bit integers.
    unsafe {
        let q = _mm512_loadu_si512(q.as_ptr().cast());
        let d = _mm512_loadu_si512(d.as_ptr().cast());
        let f = force_component(q, d, _mm512_abs_epi64(d));
        _mm512_storeu_si512(out.as_mut_ptr().cast(), f);
    }
    out
}

#[target_feature(enable = "avx512f,avx512ifma")]
fn classify_lanes<const FORCES: bool>(laws: &LaneLaws, block: &mut Block, n: usize, single: bool) {
    let zero = _mm512_setzero_si512();
    let low = _mm512_set1_epi64(((1u64 << LIMB) - 1) as i64);
    let unit = _mm512_set1_epi64(1 << LIMB);
    let one = _mm512_set1_epi64(1);
    let limb = _mm512_set1_epi64(LIMB as i64);
    let last_pre = _mm512_set1_epi64(LIMB as i64 - 1);
    let c = SERIES.map(|c| _mm512_set1_epi64(c as i64));
    let pair0 = |t: &[u64]| _mm512_set1_epi64(t[0] as i64);
    let (mut s2h, mut s2l, mut pre, mut inv) = (
        pair0(&laws.s2_hi),
        pair0(&laws.s2_lo),
        pair0(&laws.pre),
        pair0(&laws.inv),
    );
    let _ = NO_LANE;
    let (mut contacts, mut scalars) = (0u64, 0u64);
    for g in 0..n.div_ceil(LANES) {
        let o = g * LANES;
        let load = |a: &[i64; BLOCK]| {
            let a = &a[o..o + LANES];
            // SAFETY: `a` holds eight i64, the 64 bytes read (unaligned).
            unsafe { _mm512_loadu_si512(a.as_ptr().cast()) }
        };
        let (dx, dy, dz) = (load(&block.d[0]), load(&block.d[1]), load(&block.d[2]));
        if !single {
            let p = &block.pair[o..o + LANES];
            // SAFETY: `p` holds eight u32, the 32 bytes read.
            let idx = unsafe { _mm256_loadu_si256(p.as_ptr().cast()) };
            // SAFETY: every pair index is below MAX_CLASSES², the tables' length (the
            // kernel writes `ci · MAX_CLASSES + cj` with both classes below MAX_CLASSES).
            unsafe {
                s2h = _mm512_i32gather_epi64::<8>(idx, laws.s2_hi.as_ptr().cast());
                s2l = _mm512_i32gather_epi64::<8>(idx, laws.s2_lo.as_ptr().cast());
                pre = _mm512_i32gather_epi64::<8>(idx, laws.pre.as_ptr().cast());
                inv = _mm512_i32gather_epi64::<8>(idx, laws.inv.as_ptr().cast());
            }
        }
        let (ax, ay, az) = (
            _mm512_abs_epi64(dx),
            _mm512_abs_epi64(dy),
            _mm512_abs_epi64(dz),
        );
        // A separation of 2^52 or more leaves the limbs: the one-entry path.
        let big = _mm512_cmpge_epu64_mask(_mm512_or_si512(_mm512_or_si512(ax, ay), az), unit);
        // r² = hi · 2^52 + lo, exactly.
        let lo = _mm512_madd52lo_epu64(
            _mm512_madd52lo_epu64(_mm512_madd52lo_epu64(zero, ax, ax), ay, ay),
            az,
            az,
        );
        let hi = _mm512_madd52hi_epu64(
            _mm512_madd52hi_epu64(_mm512_madd52hi_epu64(zero, ax, ax), ay, ay),
            az,
            az,
        );
        let hi = _mm512_add_epi64(hi, _mm512_srli_epi64::<52>(lo));
        let lo = _mm512_and_si512(lo, low);
        let contact = less(hi, lo, s2h, s2l);
        // ε = S² − r² in two limbs (for the lanes in contact).
        let el = _mm512_sub_epi64(s2l, lo);
        let borrow = _mm512_cmplt_epi64_mask(el, zero);
        let el = _mm512_mask_add_epi64(el, borrow, el, unit);
        let eh = _mm512_sub_epi64(s2h, hi);
        let eh = _mm512_mask_sub_epi64(eh, borrow, eh, one);
        // The series' range: ε ≤ S² >> 6 (an overlap past half the contact distance, which
        // the one-entry path refuses, is far past it).
        let mh = _mm512_srli_epi64::<{ SERIES_RANGE }>(s2h);
        let ml = _mm512_or_si512(
            _mm512_slli_epi64::<{ LIMB - SERIES_RANGE }>(_mm512_and_si512(
                s2h,
                _mm512_set1_epi64((1 << SERIES_RANGE) - 1),
            )),
            _mm512_srli_epi64::<{ SERIES_RANGE }>(s2l),
        );
        let beyond = less(mh, ml, eh, el);
        let laned = _mm512_cmple_epu64_mask(pre, last_pre);
        // x = ε >> pre (below 2^47 in the series), from the two limbs.
        let x = _mm512_add_epi64(
            _mm512_sllv_epi64(eh, _mm512_sub_epi64(limb, pre)),
            _mm512_srlv_epi64(el, pre),
        );
        let u = _mm512_madd52hi_epu64(zero, x, inv);
        let mut acc = c[6];
        for k in (0..6).rev() {
            acc = _mm512_madd52hi_epu64(c[k], u, acc);
        }
        let q52 = _mm512_madd52hi_epu64(zero, u, acc);
        let q = _mm512_slli_epi64::<{ 64 - LIMB }>(q52);
        let store = |a: &mut [i64; BLOCK], v: __m512i| {
            let a = &mut a[o..o + LANES];
            // SAFETY: `a` holds eight i64, the 64 bytes written (unaligned).
            unsafe { _mm512_storeu_si512(a.as_mut_ptr().cast(), v) };
        };
        let q_out = &mut block.q[o..o + LANES];
        // SAFETY: `q_out` holds eight u64, the 64 bytes written (unaligned).
        unsafe { _mm512_storeu_si512(q_out.as_mut_ptr().cast(), q) };
        if FORCES {
            for (axis, (d, a)) in [(dx, ax), (dy, ay), (dz, az)].into_iter().enumerate() {
                store(&mut block.f[axis], force_component(q52, d, a));
            }
        }
        let good = contact & !beyond & laned & !big;
        contacts |= (good as u64) << o;
        scalars |= ((big | (contact & !good)) as u64) << o;
    }
    // Bits past entry n are garbage lanes: cleared, as the one-entry function leaves them.
    let valid = if n >= BLOCK {
        u64::MAX
    } else {
        (1u64 << n) - 1
    };
    block.contact = contacts & valid;
    block.scalar = scalars & valid;
}
