//! The lanes on AVX-512F and IFMA (`vpmadd52luq`, `vpmadd52huq`: 52 × 52-bit products, low
//! and high halves): the force kernel's contact tests, a dynamic step's kick, the drift,
//! FIRE's sums and mixing kick; and the blocked kernel's prefetch hint. The only `unsafe` code of the crate: the feature test's `xgetbv`,
//! the calls into the `target_feature` functions, their loads, gathers and stores, each on
//! memory of a reference it is given, and `prefetcht0`.
#![allow(unsafe_code)]

use super::{
    Block, Drift, LaneLaws, BLOCK, DOT_RANGE, DRIFT_GROUP, G_RANGE, LANES, NO_LANE, PACKED_FIELD,
};
use crate::model::MAX_CLASSES;

// The radii's permutes read sixteen classes from two vectors.
const _: () = assert!(MAX_CLASSES == 16);
use crate::contact_law::{LIMB, SERIES, SERIES_RANGE};
use crate::pair::norm2;
use crate::units::LENGTH_FRAC;
use crate::units::{Length, Speed};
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
pub(super) fn classify<const DAMPED: bool>(
    laws: &LaneLaws,
    block: &mut Block,
    n: usize,
    single: bool,
) {
    // SAFETY: the CPU has AVX-512F and IFMA (the model's `lanes` flag, which gates this
    // call, is only set where `available()` holds).
    unsafe { classify_lanes::<DAMPED>(laws, block, n.min(BLOCK), single) }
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

/// The low 52 bits, in every lane.
#[target_feature(enable = "avx512f")]
fn low_limb() -> __m512i {
    _mm512_set1_epi64(((1u64 << LIMB) - 1) as i64)
}

/// A factor below 2^63 in two limbs and a shift, per lane: a pair's dashpot constants
/// (`c/S²` and its shift), or a kick's damping reciprocal (`2^62 / (1 + b)`, shift 62).
#[derive(Clone, Copy)]
struct Scale {
    coef_hi: __m512i,
    coef_lo: __m512i,
    shift: __m512i,
}

/// `round(x · c / 2^s)` to nearest with ties towards +∞ (the scalar `mul_round`, as
/// `scaled_dot` uses it) as a magnitude, for `|x|` (`abs`, below 2^52; `negative` its sign)
/// and `c` below 2^63, `s` from 1 to 115; and whether it is below 2^62. With `|dot| c = M 2^52 + lo`: for `s ≤ 52`,
/// `M 2^(52 − s) + ((lo + 2^(s−1) − neg) >> s)`; beyond, `(M + 2^(s−53) − (lo = 0 and
/// neg)) >> (s − 52)` (the floor of a floor).
#[inline]
#[target_feature(enable = "avx512f,avx512ifma")]
fn scaled(abs: __m512i, negative: __mmask8, p: Scale) -> (__m512i, __mmask8) {
    let zero = _mm512_setzero_si512();
    let one = _mm512_set1_epi64(1);
    let limb = _mm512_set1_epi64(LIMB as i64);
    let lo = _mm512_madd52lo_epu64(zero, abs, p.coef_lo);
    let m = _mm512_add_epi64(
        _mm512_add_epi64(
            _mm512_madd52hi_epu64(zero, abs, p.coef_lo),
            _mm512_madd52lo_epu64(zero, abs, p.coef_hi),
        ),
        _mm512_slli_epi64::<52>(_mm512_madd52hi_epu64(zero, abs, p.coef_hi)),
    );
    let wide = _mm512_cmpgt_epu64_mask(p.shift, limb);
    let half = _mm512_sllv_epi64(one, _mm512_sub_epi64(p.shift, one));
    let half = _mm512_mask_sub_epi64(half, negative, half, one);
    let narrow = _mm512_add_epi64(
        _mm512_sllv_epi64(m, _mm512_sub_epi64(limb, p.shift)),
        _mm512_srlv_epi64(_mm512_add_epi64(lo, half), p.shift),
    );
    // M below 2^(10 + s), or the shifted M alone reaches 2^62.
    let narrow_fits = _mm512_cmpeq_epi64_mask(
        _mm512_srlv_epi64(m, _mm512_add_epi64(p.shift, _mm512_set1_epi64(10))),
        zero,
    );
    let up = _mm512_add_epi64(
        m,
        _mm512_sllv_epi64(one, _mm512_sub_epi64(p.shift, _mm512_set1_epi64(53))),
    );
    let up = _mm512_mask_sub_epi64(up, _mm512_cmpeq_epi64_mask(lo, zero) & negative, up, one);
    let wide_t = _mm512_srlv_epi64(up, _mm512_sub_epi64(p.shift, limb));
    let t = _mm512_mask_mov_epi64(narrow, wide, wide_t);
    let fits = (narrow_fits | wide) & _mm512_cmplt_epu64_mask(t, _mm512_set1_epi64(1 << G_RANGE));
    (t, fits)
}

/// `round(x · c / 2^S)` to nearest with ties towards +∞ as a magnitude, for `|x|` (`abs`,
/// below 2^52; `negative` its sign), `c` from 0 to 2^62 and a fixed `S` from 53 to 115:
/// [`scaled`]'s wide case, `(M + 2^(S−53) − (lo = 0 and neg)) >> (S − 52)` with
/// `|x| c = M 2^52 + lo`.
#[inline]
#[target_feature(enable = "avx512f,avx512ifma")]
fn scaled_down<const S: u32>(abs: __m512i, negative: __mmask8, c: __m512i) -> __m512i {
    const { assert!(S > 52 && S <= 115) };
    let zero = _mm512_setzero_si512();
    let (hi, lo) = (_mm512_srli_epi64::<52>(c), _mm512_and_si512(c, low_limb()));
    let low = _mm512_madd52lo_epu64(zero, abs, lo);
    let m = _mm512_add_epi64(
        _mm512_madd52lo_epu64(_mm512_madd52hi_epu64(zero, abs, lo), abs, hi),
        _mm512_slli_epi64::<52>(_mm512_madd52hi_epu64(zero, abs, hi)),
    );
    let up = _mm512_add_epi64(m, _mm512_set1_epi64(1 << (S - 53)));
    let up = _mm512_mask_sub_epi64(
        up,
        _mm512_cmpeq_epi64_mask(low, zero) & negative,
        up,
        _mm512_set1_epi64(1),
    );
    _mm512_srl_epi64(up, _mm_set_epi64x(0, (S - 52) as i64))
}

/// The dashpot `t + ⌊t v / 2^64⌋` of [`crate::contact_law::PairLaw::dashpot`], signed, for
/// `t` as its magnitude (below 2^62) and sign and the overlap `q52` (Q.52, below 2^46), with
/// `v = 2q + ⌊q² / 2^64⌋` in Q.64 (`(1 + q)² − 1`).
#[inline]
#[target_feature(enable = "avx512f,avx512ifma")]
fn dashpot(t: __m512i, negative: __mmask8, q52: __m512i) -> __m512i {
    const UP: u32 = 64 - LIMB;
    let zero = _mm512_setzero_si512();
    let low = low_limb();
    // q² in Q.64 is (q52² = hi 2^52 + lo) >> 40.
    let v = _mm512_add_epi64(
        _mm512_add_epi64(
            _mm512_slli_epi64::<{ UP + 1 }>(q52),
            _mm512_slli_epi64::<UP>(_mm512_madd52hi_epu64(zero, q52, q52)),
        ),
        _mm512_srli_epi64::<{ LIMB - UP }>(_mm512_madd52lo_epu64(zero, q52, q52)),
    );
    let (vh, vl) = (_mm512_srli_epi64::<52>(v), _mm512_and_si512(v, low));
    let (th, tl) = (_mm512_srli_epi64::<52>(t), _mm512_and_si512(t, low));
    // |t| v = upper 2^104 + mid 2^52 + c0 (mid below 3 · 2^52).
    let upper = _mm512_add_epi64(
        _mm512_madd52lo_epu64(_mm512_madd52hi_epu64(zero, th, vl), th, vh),
        _mm512_madd52hi_epu64(zero, tl, vh),
    );
    let mid = _mm512_madd52hi_epu64(
        _mm512_madd52lo_epu64(_mm512_madd52lo_epu64(zero, th, vl), tl, vh),
        tl,
        vl,
    );
    let c0 = _mm512_madd52lo_epu64(zero, tl, vl);
    // A negative t's floor is minus the magnitude's ceiling: + 2^64 − 1 before the shift.
    let round = _mm512_maskz_mov_epi64(negative, _mm512_set1_epi64(1 << UP));
    let round = _mm512_mask_sub_epi64(
        round,
        negative & _mm512_cmpeq_epi64_mask(c0, zero),
        round,
        _mm512_set1_epi64(1),
    );
    let w = _mm512_add_epi64(
        _mm512_slli_epi64::<{ LIMB - UP }>(upper),
        _mm512_srli_epi64::<UP>(_mm512_add_epi64(mid, round)),
    );
    signed(_mm512_add_epi64(t, w), negative)
}

/// A component of the force vector, `(g d + 2^63) >> 64` (the scalar `force_vector`) for
/// `g` below 2^62 and a component `d` (`a = |d|` below 2^52): with `g |d| = K 2^52 + r0`,
/// `(K + 2^11) >> 12`, and for a negative `d` minus `(K + 2^11 − (r0 = 0)) >> 12`.
#[inline]
#[target_feature(enable = "avx512f,avx512ifma")]
fn wide_force_component(g: __m512i, d: __m512i, a: __m512i) -> __m512i {
    const UP: u32 = 64 - LIMB;
    let zero = _mm512_setzero_si512();
    let (gh, gl) = (_mm512_srli_epi64::<52>(g), _mm512_and_si512(g, low_limb()));
    let r0 = _mm512_madd52lo_epu64(zero, gl, a);
    let k = _mm512_add_epi64(
        _mm512_madd52lo_epu64(_mm512_madd52hi_epu64(zero, gl, a), gh, a),
        _mm512_slli_epi64::<52>(_mm512_madd52hi_epu64(zero, gh, a)),
    );
    let negative = _mm512_cmplt_epi64_mask(d, zero);
    let half = _mm512_set1_epi64(1 << (UP - 1));
    let half = _mm512_mask_sub_epi64(
        half,
        negative & _mm512_cmpeq_epi64_mask(r0, zero),
        half,
        _mm512_set1_epi64(1),
    );
    signed(_mm512_srli_epi64::<UP>(_mm512_add_epi64(k, half)), negative)
}

/// Eight damped contacts' forces ([`super::damped_force`]) from their overlaps `q52` (Q.52),
/// separations `d` (magnitudes `a`, below 2^52) and velocity differences `dv`: the lanes that
/// push, those in the lanes' ranges, and the force vectors (zero where a lane does not push).
#[inline]
#[target_feature(enable = "avx512f,avx512ifma")]
fn damped_forces(
    q52: __m512i,
    d: [__m512i; 3],
    a: [__m512i; 3],
    dv: [__m512i; 3],
    pair: Scale,
) -> (__mmask8, __mmask8, [__m512i; 3]) {
    let zero = _mm512_setzero_si512();
    // v·d = sh 2^52 + sl, exactly, from the magnitudes' limb products and their signs.
    let (mut sl, mut sh) = (zero, zero);
    let mut fits: __mmask8 = 0xff;
    for k in 0..3 {
        let va = _mm512_abs_epi64(dv[k]);
        fits &= _mm512_cmplt_epu64_mask(va, _mm512_set1_epi64(1 << LIMB));
        let neg = _mm512_cmplt_epi64_mask(dv[k], zero) ^ _mm512_cmplt_epi64_mask(d[k], zero);
        let lo = _mm512_madd52lo_epu64(zero, va, a[k]);
        let hi = _mm512_madd52hi_epu64(zero, va, a[k]);
        sl = _mm512_mask_sub_epi64(_mm512_add_epi64(sl, lo), neg, sl, lo);
        sh = _mm512_mask_sub_epi64(_mm512_add_epi64(sh, hi), neg, sh, hi);
    }
    // dot = ⌊v·d / 2^40⌋ = sh 2^12 + ⌊sl / 2^40⌋, computed while |sh| < 2^40 (so that
    // sh 2^12 stays below 2^52; a larger one puts |dot| past the range anyway).
    fits &= _mm512_cmplt_epu64_mask(_mm512_abs_epi64(sh), _mm512_set1_epi64(1 << LENGTH_FRAC));
    let dot = _mm512_add_epi64(
        _mm512_slli_epi64::<{ LIMB - LENGTH_FRAC }>(sh),
        _mm512_srai_epi64::<LENGTH_FRAC>(sl),
    );
    let dot_abs = _mm512_abs_epi64(dot);
    fits &= _mm512_cmplt_epu64_mask(dot_abs, _mm512_set1_epi64(1 << DOT_RANGE));
    let negative = _mm512_cmplt_epi64_mask(dot, zero);
    let (t, t_fits) = scaled(dot_abs, negative, pair);
    fits &= t_fits;
    let dash = dashpot(t, negative, q52);
    // G = q − dashpot: a force where the spring pushes harder than the dashpot pulls.
    let q = _mm512_slli_epi64::<{ 64 - LIMB }>(q52);
    let push = _mm512_cmplt_epi64_mask(dash, q);
    let g = _mm512_sub_epi64(q, dash);
    fits &= !push | _mm512_cmplt_epu64_mask(g, _mm512_set1_epi64(1 << G_RANGE));
    let f =
        core::array::from_fn(|k| _mm512_maskz_mov_epi64(push, wide_force_component(g, d[k], a[k])));
    (push & fits, fits, f)
}

/// What the damped lanes compute, for the tests.
#[cfg(test)]
pub(super) struct DampedLanes {
    /// The lanes that push.
    pub(super) push: u8,
    /// The lanes in the lanes' ranges.
    pub(super) fits: u8,
    /// The forces, by axis.
    pub(super) f: [[i64; 8]; 3],
    /// [`scaled`] of `dot`, signed (where it fits).
    pub(super) scaled: [i64; 8],
    /// [`dashpot`] of it and `q52`.
    pub(super) dashpot: [i64; 8],
}

/// [`damped_forces`] of eight lanes of pair `pair`, and [`scaled`] and [`dashpot`] of
/// `dot` (below 2^51) and `q52`, for the tests; `available()` must hold.
#[cfg(test)]
pub(super) fn damped_lane_forces(
    q52: &[u64; 8],
    d: &[[i64; 8]; 3],
    dv: &[[i64; 8]; 3],
    dot: &[i64; 8],
    laws: &LaneLaws,
    pair: usize,
) -> DampedLanes {
    assert!(available());
    let mut out = DampedLanes {
        push: 0,
        fits: 0,
        f: [[0; 8]; 3],
        scaled: [0; 8],
        dashpot: [0; 8],
    };
    // SAFETY: the CPU has AVX-512F and IFMA (asserted); the loads and the stores are of
    // eight-element arrays of 64-bit integers.
    unsafe {
        let load = |a: &[i64; 8]| _mm512_loadu_si512(a.as_ptr().cast());
        let packed = laws.packed[pair];
        let pair = Scale {
            coef_hi: _mm512_set1_epi64((packed >> (2 * PACKED_FIELD)) as i64),
            coef_lo: _mm512_set1_epi64(laws.coef_lo[pair] as i64),
            shift: _mm512_set1_epi64((packed >> PACKED_FIELD & 0xff) as i64),
        };
        let dl = [load(&d[0]), load(&d[1]), load(&d[2])];
        let a = dl.map(|x| _mm512_abs_epi64(x));
        let dvl = [load(&dv[0]), load(&dv[1]), load(&dv[2])];
        let q = _mm512_loadu_si512(q52.as_ptr().cast());
        let (push, fits, f) = damped_forces(q, dl, a, dvl, pair);
        for axis in 0..3 {
            _mm512_storeu_si512(out.f[axis].as_mut_ptr().cast(), f[axis]);
        }
        (out.push, out.fits) = (push, fits);
        let dot = load(dot);
        let negative = _mm512_cmplt_epi64_mask(dot, _mm512_setzero_si512());
        let (t, _) = scaled(_mm512_abs_epi64(dot), negative, pair);
        _mm512_storeu_si512(out.scaled.as_mut_ptr().cast(), signed(t, negative));
        let dash = dashpot(t, negative, q);
        _mm512_storeu_si512(out.dashpot.as_mut_ptr().cast(), dash);
    }
    out
}

#[target_feature(enable = "avx512f,avx512ifma")]
fn classify_lanes<const DAMPED: bool>(laws: &LaneLaws, block: &mut Block, n: usize, single: bool) {
    let zero = _mm512_setzero_si512();
    let low = _mm512_set1_epi64(((1u64 << LIMB) - 1) as i64);
    let unit = _mm512_set1_epi64(1 << LIMB);
    let one = _mm512_set1_epi64(1);
    let limb = _mm512_set1_epi64(LIMB as i64);
    let last_pre = _mm512_set1_epi64(LIMB as i64 - 1);
    let c = SERIES.map(|c| _mm512_set1_epi64(c as i64));
    let pair0 = |t: &[u64]| _mm512_set1_epi64(t[0] as i64);
    let (mut s2h, mut s2l, mut packed, mut inv, mut coef_lo) = (
        pair0(&laws.s2_hi),
        pair0(&laws.s2_lo),
        pair0(&laws.packed),
        pair0(&laws.inv),
        pair0(&laws.coef_lo),
    );
    // S² of 2^104 or more: the pair's every entry goes to the one-entry path.
    let mut huge = _mm512_cmpge_epu64_mask(s2h, unit);
    // SAFETY: `radius` holds 16 u64: two vectors of eight (unaligned).
    let (radius_lo, radius_hi) = unsafe {
        (
            _mm512_loadu_si512(laws.radius.as_ptr().cast()),
            _mm512_loadu_si512(laws.radius.as_ptr().add(8).cast()),
        )
    };
    let class_mask = _mm512_set1_epi64(MAX_CLASSES as i64 - 1);
    let _ = NO_LANE;
    let (mut contacts, mut pushes, mut scalars) = (0u64, 0u64, 0u64);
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
                packed = _mm512_i32gather_epi64::<8>(idx, laws.packed.as_ptr().cast());
                inv = _mm512_i32gather_epi64::<8>(idx, laws.inv.as_ptr().cast());
                if DAMPED {
                    coef_lo = _mm512_i32gather_epi64::<8>(idx, laws.coef_lo.as_ptr().cast());
                }
            }
            // S = R_i + R_j, each radius by a permute of the class's; S² in two limbs.
            let classes = _mm512_cvtepu32_epi64(idx);
            let ci = _mm512_srli_epi64::<{ MAX_CLASSES.trailing_zeros() }>(classes);
            let cj = _mm512_and_si512(classes, class_mask);
            let s = _mm512_add_epi64(
                _mm512_permutex2var_epi64(radius_lo, ci, radius_hi),
                _mm512_permutex2var_epi64(radius_lo, cj, radius_hi),
            );
            huge = _mm512_cmpge_epu64_mask(s, unit);
            let (l, h) = (
                _mm512_madd52lo_epu64(zero, s, s),
                _mm512_madd52hi_epu64(zero, s, s),
            );
            (s2h, s2l) = (
                _mm512_add_epi64(h, _mm512_srli_epi64::<52>(l)),
                _mm512_and_si512(l, low),
            );
        }
        let field = _mm512_set1_epi64((1 << PACKED_FIELD) - 1);
        let pre = _mm512_and_si512(packed, field);
        let dashpot = Scale {
            coef_hi: _mm512_srli_epi64::<{ 2 * PACKED_FIELD }>(packed),
            coef_lo,
            shift: _mm512_and_si512(_mm512_srli_epi64::<PACKED_FIELD>(packed), field),
        };
        let (ax, ay, az) = (
            _mm512_abs_epi64(dx),
            _mm512_abs_epi64(dy),
            _mm512_abs_epi64(dz),
        );
        // A separation of 2^52 or more leaves the limbs: the one-entry path.
        let big =
            _mm512_cmpge_epu64_mask(_mm512_or_si512(_mm512_or_si512(ax, ay), az), unit) | huge;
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
        if contact == 0 {
            // No contact (most groups of a gas): nothing more to compute, q and f unread.
            scalars |= (big as u64) << o;
            continue;
        }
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
        let (good, push) = if DAMPED {
            let dv = [load(&block.v[0]), load(&block.v[1]), load(&block.v[2])];
            let (push, fits, f) = damped_forces(q52, [dx, dy, dz], [ax, ay, az], dv, dashpot);
            for (axis, f) in f.into_iter().enumerate() {
                store(&mut block.f[axis], f);
            }
            let good = contact & !beyond & laned & !big & fits;
            (good, good & push)
        } else {
            for (axis, (d, a)) in [(dx, ax), (dy, ay), (dz, az)].into_iter().enumerate() {
                store(&mut block.f[axis], force_component(q52, d, a));
            }
            let good = contact & !beyond & laned & !big;
            (good, good)
        };
        contacts |= (good as u64) << o;
        pushes |= (push as u64) << o;
        scalars |= ((big | (contact & !good)) as u64) << o;
    }
    // Bits past entry n are garbage lanes: cleared, as the one-entry function leaves them.
    let valid = if n >= BLOCK {
        u64::MAX
    } else {
        (1u64 << n) - 1
    };
    block.contact = contacts & valid;
    block.push = pushes & valid;
    block.scalar = scalars & valid;
}

/// [`super::drift`]: `available()` must hold (the model's `lanes` flag, which gates the call,
/// is only set where it does).
#[inline]
pub(super) fn drift<const BACK: bool>(
    d: &Drift,
    first: usize,
    new_v: &[[i64; 3]],
    velocities: &mut [[Speed; 3]],
    positions: &mut [[Length; 3]],
    reference: &[[Length; 3]],
) -> (usize, bool) {
    let n = new_v
        .len()
        .min(velocities.len())
        .min(positions.len())
        .min(reference.len());
    // SAFETY: the CPU has AVX-512F and IFMA (see above).
    unsafe { drift_lanes::<BACK>(d, first, n, new_v, velocities, positions, reference) }
}

/// `2^(S−1)` where `negative` is clear, `2^(S−1) − 1` where it is set: what a magnitude's
/// product takes before its shift by `S` so that the signed value rounds to nearest with
/// ties towards +∞.
#[target_feature(enable = "avx512f")]
fn rounding_half<const S: u32>(negative: __mmask8) -> __m512i {
    let half = _mm512_set1_epi64(1 << (S - 1));
    _mm512_mask_sub_epi64(half, negative, half, _mm512_set1_epi64(1))
}

/// `round(a · m / 2^S)` of a signed `a` as `|a|` and its sign mask, to nearest with ties
/// towards +∞ (the scalar `mul_round`), for `|a|, m < 2^52` and `S ≤ 52`, modulo 2^64 as
/// the scalar's `as i64`: `(|a| m + 2^(S−1)) >> S`, and for a negative `a`, minus
/// `(|a| m + 2^(S−1) − 1) >> S`.
#[target_feature(enable = "avx512f,avx512ifma")]
fn round_product<const S: u32>(abs: __m512i, negative: __mmask8, m: __m512i) -> __m512i {
    let zero = _mm512_setzero_si512();
    let lo = _mm512_madd52lo_epu64(zero, abs, m);
    let hi = _mm512_madd52hi_epu64(zero, abs, m);
    let lo = _mm512_add_epi64(lo, rounding_half::<S>(negative));
    let hi = _mm512_add_epi64(hi, _mm512_srli_epi64::<52>(lo));
    let lo = _mm512_and_si512(lo, _mm512_set1_epi64(((1u64 << 52) - 1) as i64));
    // floor((hi · 2^52 + lo) / 2^S) with lo < 2^52.
    let r = _mm512_add_epi64(
        _mm512_sllv_epi64(hi, _mm512_set1_epi64(52 - S as i64)),
        _mm512_srlv_epi64(lo, _mm512_set1_epi64(S as i64)),
    );
    _mm512_mask_sub_epi64(r, negative, zero, r)
}

#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx512f,avx512ifma")]
fn drift_lanes<const BACK: bool>(
    d: &Drift,
    first: usize,
    n: usize,
    new_v: &[[i64; 3]],
    velocities: &mut [[Speed; 3]],
    positions: &mut [[Length; 3]],
    reference: &[[Length; 3]],
) -> (usize, bool) {
    const SHIFT: u32 = crate::step::DRIFT_SHIFT;
    let limb = _mm512_set1_epi64(1 << 52);
    let dt = _mm512_set1_epi64(d.dt);
    let back = _mm512_set1_epi64(d.back);
    let axis = _mm512_set1_epi64(d.axis_half_skin as i64);
    let mut moved = false;
    let mut k = first;
    while k + DRIFT_GROUP <= n {
        // Three vectors of eight coordinates each: particles k..k + 8, x y z interleaved.
        let at = |p: *const i64, r: usize| {
            // SAFETY: the caller's slices hold particles k..k + 8, whose 24 coordinates
            // (Speed, Length and i64 are all 8-byte, `Speed` and `Length` transparent over
            // i64) start at `p`; vector `r < 3` reads eight of them (unaligned).
            unsafe { _mm512_loadu_si512(p.add(8 * r).cast()) }
        };
        let nv_at = new_v[k..k + DRIFT_GROUP].as_ptr().cast::<i64>();
        let old_at = velocities[k..k + DRIFT_GROUP].as_ptr().cast::<i64>();
        let nv = [at(nv_at, 0), at(nv_at, 1), at(nv_at, 2)];
        let old = [at(old_at, 0), at(old_at, 1), at(old_at, 2)];
        let (mut nv_abs, mut old_abs) = ([_mm512_setzero_si512(); 3], [_mm512_setzero_si512(); 3]);
        let mut wide = 0;
        for r in 0..3 {
            nv_abs[r] = _mm512_abs_epi64(nv[r]);
            old_abs[r] = _mm512_abs_epi64(old[r]);
            wide |= _mm512_cmpge_epu64_mask(nv_abs[r], limb);
            if BACK {
                wide |= _mm512_cmpge_epu64_mask(old_abs[r], limb);
            }
        }
        if wide != 0 {
            // A speed of 2^52 or more: the caller's scalar loop takes this group.
            break;
        }
        let x_at = positions[k..k + DRIFT_GROUP].as_mut_ptr().cast::<i64>();
        let v_at = velocities[k..k + DRIFT_GROUP].as_mut_ptr().cast::<i64>();
        let ref_at = reference[k..k + DRIFT_GROUP].as_ptr().cast::<i64>();
        let mut far = 0;
        for r in 0..3 {
            let mut x = at(x_at, r);
            if BACK {
                let neg = _mm512_cmplt_epi64_mask(old[r], _mm512_setzero_si512());
                x = _mm512_sub_epi64(x, round_product::<{ SHIFT + 1 }>(old_abs[r], neg, back));
            }
            let neg = _mm512_cmplt_epi64_mask(nv[r], _mm512_setzero_si512());
            x = _mm512_add_epi64(x, round_product::<SHIFT>(nv_abs[r], neg, dt));
            // SAFETY: as the loads: eight of the group's coordinates, written (unaligned).
            unsafe {
                _mm512_storeu_si512(x_at.add(8 * r).cast(), x);
                _mm512_storeu_si512(v_at.add(8 * r).cast(), nv[r]);
            }
            let moved_by = _mm512_abs_epi64(_mm512_sub_epi64(x, at(ref_at, r)));
            far |= _mm512_cmpgt_epu64_mask(moved_by, axis);
        }
        if far != 0 {
            // Some coordinate moved past the per-axis bound: the exact test for the group.
            for j in k..k + DRIFT_GROUP {
                let (x, r) = (positions[j], reference[j]);
                let sep = core::array::from_fn(|a| x[a].to_bits() - r[a].to_bits());
                moved |= norm2(&sep) > d.half_skin2;
            }
        }
        k += DRIFT_GROUP;
    }
    (k, moved)
}

/// The particle of each of a kick group's three vectors' eight coordinates (eight particles'
/// x, y, z in a row).
const KICK_OWNER: [[i64; 8]; 3] = [
    [0, 0, 0, 1, 1, 1, 2, 2],
    [2, 3, 3, 3, 4, 4, 4, 5],
    [5, 5, 6, 6, 6, 7, 7, 7],
];

/// [`super::kicked_velocities`]: `available()` must hold (see above).
#[inline]
pub(super) fn kicked_velocities<const DAMPED: bool>(
    f: &[[i64; 3]; DRIFT_GROUP],
    v: &[[Speed; 3]; DRIFT_GROUP],
    class: &[i64; DRIFT_GROUP],
    kick: &[i64; MAX_CLASSES],
    rec: &[i64; DRIFT_GROUP],
    gravity: i64,
    limit: u64,
) -> Option<[[i64; 3]; DRIFT_GROUP]> {
    if gravity.unsigned_abs() >= 1 << 61 || limit >= 1 << 62 {
        return None;
    }
    let mut out = [[0i64; 3]; DRIFT_GROUP];
    // SAFETY: the CPU has AVX-512F and IFMA (see above).
    let fits = unsafe { kicked_lanes::<DAMPED>(f, v, class, kick, rec, gravity, limit, &mut out) };
    fits.then_some(out)
}

/// The scalar kick of a dynamic step without drag, per coordinate in sign and magnitude:
/// `dv = round(f k / 2^52)` (`k` the class's `dt/m`), the weight's kick added to z, then
/// when `DAMPED` `round(dv rec / 2^62)` (the implicit dashpot's divisor; `rec = 2^62`, the
/// identity, without contacts), and `v + dv` within the speed limit. Writes `out` and
/// returns whether every coordinate was in the lanes' ranges and the scalar's.
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx512f,avx512ifma")]
fn kicked_lanes<const DAMPED: bool>(
    f: &[[i64; 3]; DRIFT_GROUP],
    v: &[[Speed; 3]; DRIFT_GROUP],
    class: &[i64; DRIFT_GROUP],
    kick: &[i64; MAX_CLASSES],
    rec: &[i64; DRIFT_GROUP],
    gravity: i64,
    limit: u64,
    out: &mut [[i64; 3]; DRIFT_GROUP],
) -> bool {
    // The vector's z coordinates.
    const Z: [__mmask8; 3] = [0x24, 0x49, 0x92];
    let zero = _mm512_setzero_si512();
    let low = low_limb();
    let limb = _mm512_set1_epi64(1 << LIMB);
    let load = |p: *const i64| {
        // SAFETY: every pointer below is to eight i64 of an array handed in (unaligned).
        unsafe { _mm512_loadu_si512(p.cast()) }
    };
    let (classes, recs) = (load(class.as_ptr()), load(rec.as_ptr()));
    let (kick_lo, kick_hi) = (load(kick.as_ptr()), load(kick[8..].as_ptr()));
    let (limit_v, gravity) = (_mm512_set1_epi64(limit as i64), _mm512_set1_epi64(gravity));
    let (f_at, v_at) = (f.as_ptr().cast::<i64>(), v.as_ptr().cast::<i64>());
    let mut bad: __mmask8 = 0;
    for r in 0..3 {
        let owner = load(KICK_OWNER[r].as_ptr());
        // SAFETY: `f` and `v` hold 24 i64 each (`Speed` is transparent over i64); vector
        // `r < 3` is eight of them.
        let (fv, vv) = unsafe { (load(f_at.add(8 * r)), load(v_at.add(8 * r))) };
        let kv =
            _mm512_permutex2var_epi64(kick_lo, _mm512_permutexvar_epi64(owner, classes), kick_hi);
        let a = _mm512_abs_epi64(fv);
        let neg = _mm512_cmplt_epi64_mask(fv, zero);
        bad |= _mm512_cmpge_epu64_mask(a, limb) | _mm512_cmplt_epi64_mask(kv, zero);
        let [l0, h0, l1, h1] =
            limb_products(a, _mm512_and_si512(kv, low), _mm512_srli_epi64::<52>(kv));
        let r1 = _mm512_add_epi64(
            _mm512_add_epi64(h0, l1),
            _mm512_add_epi64(
                _mm512_slli_epi64::<52>(h1),
                _mm512_srli_epi64::<52>(_mm512_add_epi64(l0, rounding_half::<52>(neg))),
            ),
        );
        bad |= _mm512_cmpge_epu64_mask(r1, _mm512_set1_epi64(1 << 62));
        let mut dv = signed(r1, neg);
        dv = _mm512_mask_add_epi64(dv, Z[r], dv, gravity);
        if DAMPED {
            let (da, dn) = (_mm512_abs_epi64(dv), _mm512_cmplt_epi64_mask(dv, zero));
            bad |= _mm512_cmpge_epu64_mask(da, limb);
            let rv = _mm512_permutexvar_epi64(owner, recs);
            let q = scaled_down::<{ crate::units::RECIP_FRAC }>(da, dn, rv);
            dv = signed(q, dn);
        }
        bad |= _mm512_cmpge_epu64_mask(_mm512_abs_epi64(vv), _mm512_set1_epi64(1 << 62));
        let nv = _mm512_add_epi64(vv, dv);
        bad |= _mm512_cmpgt_epu64_mask(_mm512_abs_epi64(nv), limit_v);
        // SAFETY: `out` holds 24 i64; vector `r < 3` writes eight of them (unaligned).
        unsafe { _mm512_storeu_si512(out.as_mut_ptr().cast::<i64>().add(8 * r).cast(), nv) };
    }
    bad == 0
}

/// [`super::mixed_velocities`]: `available()` must hold (see above).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn mixed_velocities(
    f: &[[i64; 3]; DRIFT_GROUP],
    v: &[[Speed; 3]; DRIFT_GROUP],
    class: &[i64; DRIFT_GROUP],
    kick: &[i64; MAX_CLASSES],
    keep: i64,
    steer: (i64, u64),
    limit: u64,
) -> Option<[[i64; 3]; DRIFT_GROUP]> {
    if !(0..1 << 33).contains(&keep) || !(0..1 << 10).contains(&steer.0) || limit >= 1 << 62 {
        return None;
    }
    let mut out = [[0i64; 3]; DRIFT_GROUP];
    // SAFETY: the CPU has AVX-512F and IFMA (see above).
    let fits = unsafe { mixed_lanes(f, v, class, kick, keep, steer, limit, &mut out) };
    fits.then_some(out)
}

/// `x` and its magnitude's two 52-bit limbs' products with `m` (below 2^52 and 2^12):
/// `(lo(x m0), hi(x m0), lo(x m1), hi(x m1))`.
#[target_feature(enable = "avx512f,avx512ifma")]
fn limb_products(a: __m512i, m0: __m512i, m1: __m512i) -> [__m512i; 4] {
    let zero = _mm512_setzero_si512();
    [
        _mm512_madd52lo_epu64(zero, a, m0),
        _mm512_madd52hi_epu64(zero, a, m0),
        _mm512_madd52lo_epu64(zero, a, m1),
        _mm512_madd52hi_epu64(zero, a, m1),
    ]
}

/// `negative ? −r : r`.
#[target_feature(enable = "avx512f")]
fn signed(r: __m512i, negative: __mmask8) -> __m512i {
    _mm512_mask_sub_epi64(r, negative, _mm512_setzero_si512(), r)
}

/// The scalar `mixed_velocity` per coordinate, in sign and magnitude: each rounded product
/// `round(a m / 2^S)` of a signed `a` is `(|a| m + 2^(S−1)) >> S`, or for a negative `a`
/// minus `(|a| m + 2^(S−1) − 1) >> S` (to nearest, ties towards +∞, as `shr_round`), on
/// 52-bit limbs. Writes `out` and returns whether every coordinate was in the scalar's ranges
/// and the lanes'.
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx512f,avx512ifma")]
fn mixed_lanes(
    f: &[[i64; 3]; DRIFT_GROUP],
    v: &[[Speed; 3]; DRIFT_GROUP],
    class: &[i64; DRIFT_GROUP],
    kick: &[i64; MAX_CLASSES],
    keep: i64,
    steer: (i64, u64),
    limit: u64,
    out: &mut [[i64; 3]; DRIFT_GROUP],
) -> bool {
    let load = |p: *const i64| {
        // SAFETY: every pointer below is to eight i64 of an array handed in (unaligned).
        unsafe { _mm512_loadu_si512(p.cast()) }
    };
    let classes = load(class.as_ptr());
    let (kick_lo, kick_hi) = (load(kick.as_ptr()), load(kick[8..].as_ptr()));
    let (f_at, v_at) = (f.as_ptr().cast::<i64>(), v.as_ptr().cast::<i64>());
    let zero = _mm512_setzero_si512();
    let low = _mm512_set1_epi64(((1u64 << 52) - 1) as i64);
    let limb = _mm512_set1_epi64(1 << 52);
    let keep = _mm512_set1_epi64(keep);
    let s0 = _mm512_set1_epi64(steer.0);
    let s1_lo = _mm512_set1_epi64((steer.1 & ((1 << 52) - 1)) as i64);
    let s1_hi = _mm512_set1_epi64((steer.1 >> 52) as i64);
    let limit_v = _mm512_set1_epi64(limit as i64);
    let mut bad: __mmask8 = 0;
    for r in 0..3 {
        // SAFETY: `f` and `v` hold 24 i64 each (`Speed` is transparent over i64); vector
        // `r < 3` is eight of them.
        let (fv, vv) = unsafe { (load(f_at.add(8 * r)), load(v_at.add(8 * r))) };
        let owner = load(KICK_OWNER[r].as_ptr());
        let kv =
            _mm512_permutex2var_epi64(kick_lo, _mm512_permutexvar_epi64(owner, classes), kick_hi);
        let a = _mm512_abs_epi64(fv);
        let neg = _mm512_cmplt_epi64_mask(fv, zero);
        bad |= _mm512_cmpge_epu64_mask(a, limb);
        bad |= _mm512_cmpge_epu64_mask(_mm512_abs_epi64(vv), limb);
        bad |= _mm512_cmplt_epi64_mask(kv, zero);
        // x = v + round(f k / 2^52), k = k1 2^52 + k0.
        let [l0, h0, l1, h1] =
            limb_products(a, _mm512_and_si512(kv, low), _mm512_srli_epi64::<52>(kv));
        let c = rounding_half::<52>(neg);
        let r1 = _mm512_add_epi64(
            _mm512_add_epi64(h0, l1),
            _mm512_add_epi64(
                _mm512_slli_epi64::<52>(h1),
                _mm512_srli_epi64::<52>(_mm512_add_epi64(l0, c)),
            ),
        );
        bad |= _mm512_cmpge_epu64_mask(r1, _mm512_set1_epi64((1 << 62) + (1 << 52)));
        let x = _mm512_add_epi64(vv, signed(r1, neg));
        // The scalar's range: −2^62 ≤ x < 2^62.
        bad |= _mm512_cmpge_epu64_mask(
            _mm512_add_epi64(x, _mm512_set1_epi64(1 << 62)),
            _mm512_set1_epi64(i64::MIN),
        );
        // round(x keep / 2^32), |x| = x1 2^52 + x0.
        let xa = _mm512_abs_epi64(x);
        let xneg = _mm512_cmplt_epi64_mask(x, zero);
        let x0 = _mm512_and_si512(xa, low);
        let l = _mm512_madd52lo_epu64(zero, x0, keep);
        let h = _mm512_madd52lo_epu64(
            _mm512_madd52hi_epu64(zero, x0, keep),
            _mm512_srli_epi64::<52>(xa),
            keep,
        );
        let c = rounding_half::<32>(xneg);
        let r2 = _mm512_add_epi64(
            _mm512_slli_epi64::<20>(h),
            _mm512_srli_epi64::<32>(_mm512_add_epi64(l, c)),
        );
        // f s0, exact (below 2^62).
        let p3 = _mm512_add_epi64(
            _mm512_madd52lo_epu64(zero, a, s0),
            _mm512_slli_epi64::<52>(_mm512_madd52hi_epu64(zero, a, s0)),
        );
        // round(f s1 / 2^64), s1 = s1_hi 2^52 + s1_lo, plus 2^63 (or 2^63 − 1) in limbs.
        let [m0, m1a, m1b, m2] = limb_products(a, s1_lo, s1_hi);
        let c0 = _mm512_maskz_mov_epi64(neg, low);
        // 2^63 (or 2^63 − 1) above the low limb: 2^11 (or 2^11 − 1).
        let c1 = rounding_half::<12>(neg);
        let m0 = _mm512_add_epi64(m0, c0);
        let m1 = _mm512_add_epi64(
            _mm512_add_epi64(m1a, m1b),
            _mm512_add_epi64(c1, _mm512_srli_epi64::<52>(m0)),
        );
        let m2 = _mm512_add_epi64(m2, _mm512_srli_epi64::<52>(m1));
        let m1 = _mm512_and_si512(m1, low);
        let r4 = _mm512_add_epi64(_mm512_slli_epi64::<40>(m2), _mm512_srli_epi64::<12>(m1));
        let y = _mm512_add_epi64(
            signed(r2, xneg),
            _mm512_add_epi64(signed(p3, neg), signed(r4, neg)),
        );
        // The scalar's range: |y| ≤ limit.
        bad |= _mm512_cmpgt_epu64_mask(
            _mm512_add_epi64(y, limit_v),
            _mm512_slli_epi64::<1>(limit_v),
        );
        // SAFETY: `out` holds 24 i64; vector `r < 3` writes eight of them (unaligned).
        unsafe { _mm512_storeu_si512(out.as_mut_ptr().cast::<i64>().add(8 * r).cast(), y) };
    }
    bad == 0
}

/// Groups between two folds of FIRE's sums' lanes into 128-bit totals: a lane then holds at
/// most 3 · 1024 values below 2^52 (or 1024 below 3 · 2^52), less than 2^64.
const FOLD_GROUPS: usize = 1024;

/// The lanes of a group's three coordinate vectors that hold its eight particles' x, y and
/// z: the first five or six from the first two vectors (`permutex2var`), the rest (the mask's
/// lanes) from the third.
const AXIS_FROM_TWO: [[i64; 8]; 3] = [
    [0, 3, 6, 9, 12, 15, 0, 0],
    [1, 4, 7, 10, 13, 0, 0, 0],
    [2, 5, 8, 11, 14, 0, 0, 0],
];
const AXIS_FROM_THIRD: [[i64; 8]; 3] = [
    [0, 0, 0, 0, 0, 0, 2, 5],
    [0, 0, 0, 0, 0, 0, 3, 6],
    [0, 0, 0, 0, 0, 1, 4, 7],
];
const AXIS_THIRD_LANES: [__mmask8; 3] = [0xc0, 0xe0, 0xe0];

/// [`super::fire_sums`]: `available()` must hold (see above).
#[inline]
pub(super) fn fire_sums<C: crate::classes::ClassMap>(
    limit2: &[u128; MAX_CLASSES],
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
    velocities: &[[Speed; 3]],
) -> Option<(i128, u128, u128, u64)> {
    // A particle's |F|² is below 2^106 on the lanes, so a limit past it compares as 2^106;
    // then both limbs fit a lane.
    let clamped = limit2.map(|l| l.min(1 << super::FIRE_SUMS_BODY_BITS));
    let limit_hi = clamped.map(|l| (l >> LIMB) as u64);
    let limit_lo = clamped.map(|l| (l & ((1 << LIMB) - 1)) as u64);
    let groups = forces.len().min(velocities.len()) / DRIFT_GROUP;
    // SAFETY: the CPU has AVX-512F and IFMA (see above).
    unsafe {
        fire_sums_lanes(
            &limit_hi,
            &limit_lo,
            classes,
            first,
            &forces[..groups * DRIFT_GROUP],
            &velocities[..groups * DRIFT_GROUP],
        )
    }
}

/// The sums of [`fire_sums`] over `forces` and `velocities` (whole groups, as many of each)
/// in 52-bit limbs: each product of two magnitudes below 2^52 is its low and high limb,
/// added into lanes that fold into 128-bit totals every [`FOLD_GROUPS`] groups; a product's
/// sign picks the positive or the negative total of the power.
#[target_feature(enable = "avx512f,avx512ifma")]
fn fire_sums_lanes<C: crate::classes::ClassMap>(
    limit_hi: &[u64; MAX_CLASSES],
    limit_lo: &[u64; MAX_CLASSES],
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
    velocities: &[[Speed; 3]],
) -> Option<(i128, u128, u128, u64)> {
    let load = |p: *const i64| {
        // SAFETY: every pointer below is to eight i64 of a slice or array handed in.
        unsafe { _mm512_loadu_si512(p.cast()) }
    };
    let zero = _mm512_setzero_si512();
    let low = low_limb();
    let (hi_a, hi_b) = (
        load(limit_hi.as_ptr().cast()),
        load(limit_hi[8..].as_ptr().cast()),
    );
    let (lo_a, lo_b) = (
        load(limit_lo.as_ptr().cast()),
        load(limit_lo[8..].as_ptr().cast()),
    );
    let from_two = AXIS_FROM_TWO.map(|x| load(x.as_ptr()));
    let from_third = AXIS_FROM_THIRD.map(|x| load(x.as_ptr()));
    let groups = forces.len().min(velocities.len()) / DRIFT_GROUP;
    // Totals of: the power's positive products' low and high limbs, its negative ones',
    // |F|²'s and |v|²'s.
    let mut totals = [0u128; 8];
    let mut over = 0u64;
    let mut g = 0;
    while g < groups {
        let end = (g + FOLD_GROUPS).min(groups);
        let mut acc = [zero; 8];
        let mut magnitudes = zero;
        for group in g..end {
            let o = group * DRIFT_GROUP;
            let (f_at, v_at) = (
                forces[o..].as_ptr().cast::<i64>(),
                velocities[o..].as_ptr().cast::<i64>(),
            );
            let mut fa = [zero; 3];
            for (r, a_r) in fa.iter_mut().enumerate() {
                // SAFETY: `o + 8 ≤` both lengths, so each holds 24 i64 from `o` on
                // (`Speed` is transparent over i64); vector `r < 3` is eight of them.
                let (fv, vv) = unsafe { (load(f_at.add(8 * r)), load(v_at.add(8 * r))) };
                let (a, b) = (_mm512_abs_epi64(fv), _mm512_abs_epi64(vv));
                magnitudes = _mm512_or_si512(magnitudes, _mm512_or_si512(a, b));
                let negative = _mm512_cmplt_epi64_mask(_mm512_xor_si512(fv, vv), zero);
                acc[0] = _mm512_mask_madd52lo_epu64(acc[0], !negative, a, b);
                acc[1] = _mm512_mask_madd52hi_epu64(acc[1], !negative, a, b);
                acc[2] = _mm512_mask_madd52lo_epu64(acc[2], negative, a, b);
                acc[3] = _mm512_mask_madd52hi_epu64(acc[3], negative, a, b);
                acc[6] = _mm512_madd52lo_epu64(acc[6], b, b);
                acc[7] = _mm512_madd52hi_epu64(acc[7], b, b);
                *a_r = a;
            }
            // Each particle's |F|², its coordinates gathered into one lane.
            let (mut lo, mut hi) = (zero, zero);
            for axis in 0..3 {
                let two = _mm512_permutex2var_epi64(fa[0], from_two[axis], fa[1]);
                let x = _mm512_mask_permutexvar_epi64(
                    two,
                    AXIS_THIRD_LANES[axis],
                    from_third[axis],
                    fa[2],
                );
                lo = _mm512_madd52lo_epu64(lo, x, x);
                hi = _mm512_madd52hi_epu64(hi, x, x);
            }
            acc[4] = _mm512_add_epi64(acc[4], lo);
            acc[5] = _mm512_add_epi64(acc[5], hi);
            let class = |k: usize| classes.class_of(first + o + k) as i64;
            let c = _mm512_set_epi64(
                class(7),
                class(6),
                class(5),
                class(4),
                class(3),
                class(2),
                class(1),
                class(0),
            );
            let (l_hi, l_lo) = (
                _mm512_permutex2var_epi64(hi_a, c, hi_b),
                _mm512_permutex2var_epi64(lo_a, c, lo_b),
            );
            let f2_hi = _mm512_add_epi64(hi, _mm512_srli_epi64::<52>(lo));
            let f2_lo = _mm512_and_si512(lo, low);
            over += u64::from(less(l_hi, l_lo, f2_hi, f2_lo).count_ones());
        }
        if _mm512_cmpge_epu64_mask(magnitudes, _mm512_set1_epi64(1 << LIMB)) != 0 {
            return None;
        }
        for (total, lanes) in totals.iter_mut().zip(acc) {
            let mut lane = [0u64; 8];
            // SAFETY: `lane` holds eight u64 (unaligned store).
            unsafe { _mm512_storeu_si512(lane.as_mut_ptr().cast(), lanes) };
            *total = total.wrapping_add(lane.iter().map(|&x| u128::from(x)).sum::<u128>());
        }
        g = end;
    }
    let limbs = |lo: u128, hi: u128| (hi << LIMB).wrapping_add(lo);
    let power = limbs(totals[0], totals[1]).wrapping_sub(limbs(totals[2], totals[3]));
    Some((
        power as i128,
        limbs(totals[4], totals[5]),
        limbs(totals[6], totals[7]),
        over,
    ))
}
