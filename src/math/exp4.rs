//! e^x on four lanes at once, in vector registers.
//!
//! glibc's `exp` is a call per value: in a loop of independent exponentials (eq. 78's series
//! in the He models) the calls serialise and the vector units stay idle. This one reduces
//! x = n·ln2 + r with n = round(x/ln2) (Cody and Waite's two-part ln2, so r is exact to a few
//! ulp), |r| ≤ ln2/2 + 2⁻³⁰, and evaluates e^r by its Taylor polynomial of degree 13 with
//! Estrin's scheme; the truncation error is below (ln2/2)¹⁴/14!·e^{ln2} < 10⁻¹⁷ relative (a
//! tenth of an ulp). With the rounding of the polynomial's steps the result is within 2 ulp of
//! e^x (the tests measure it against `f64::exp`, itself within 0.5 + 2⁻¹¹ ulp).
//!
//! It saturates: the result is e^{clamp(x, −707, 709.78)}, so below −707 it is e^−707
//! (≈ 10⁻³⁰⁷) rather than smaller, above 709.78 the largest finite exponential rather than
//! ∞. Its callers use it where both ends mean "negligible" and "huge" alike, and save the
//! selects that exact edges would cost (a quarter of the operations). NaN gives an
//! unspecified value: callers pass finite arguments.
//!
//! The lanes are computed with SSE2 (part of every x86-64) or, where the processor has it,
//! by the caller's AVX2 path ([`avx2::exp4`]), elsewhere one lane at a time
//! ([`exp_scalar`]); all three perform the same IEEE operations and give the same bits.

use crate::math::dual::Dual;

/// Largest x with a finite e^x.
pub const MAX: f64 = 709.782_712_893_384;
/// Smallest argument computed as such (e^x normal, with a margin for the scaling).
pub const MIN: f64 = -707.0;
const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// ln 2 in two parts: the high part has 32 significant bits, so n·LN2_HI is exact for |n| <
/// 2²¹.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // 0.693147180369123816490
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // 1.90821492927058770002e-10
/// 1.5·2⁵²: adding it rounds a value below 2⁵¹ in magnitude to an integer (ties to even).
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// 1/k! for k = 0 to 13.
const TAYLOR: [f64; 14] = {
    let mut c = [0.0; 14];
    let mut k = 0;
    let mut f = 1.0;
    while k < 14 {
        c[k] = 1.0 / f;
        k += 1;
        f *= k as f64;
    }
    c
};

/// Σ_{k≤13} r^k/k! by Estrin's scheme (pairs, then quadruples, … combined with r², r⁴, r⁸):
/// a dependency chain of 5 multiply-adds instead of Horner's 13. Generic over the scalar
/// and the vector types.
#[inline(always)]
fn estrin<T: Copy, const D: usize>(
    r: T,
    add: impl Fn(T, T) -> T,
    mul: impl Fn(T, T) -> T,
    splat: impl Fn(f64) -> T,
) -> T {
    let c = |k: usize| splat(TAYLOR[k]);
    let pair = |k: usize| add(c(k), mul(c(k + 1), r));
    let r2 = mul(r, r);
    let r4 = mul(r2, r2);
    let r8 = mul(r4, r4);
    let q0 = add(pair(0), mul(pair(2), r2));
    let q1 = add(pair(4), mul(pair(6), r2));
    let o0 = add(q0, mul(q1, r4));
    if D == 9 {
        return add(o0, mul(pair(8), r8));
    }
    let q2 = add(pair(8), mul(pair(10), r2));
    let o1 = add(q2, mul(pair(12), r4));
    add(o0, mul(o1, r8))
}

/// e^{clamp(x, MIN, MAX)} for each lane (SSE2 on x86-64).
#[inline(always)]
pub fn exp4(x: [f64; 4]) -> [f64; 4] {
    exp4_d::<13>(x)
}

/// [`exp4`] with the polynomial of degree 9: within 1e-11 relative (the truncation, relative
/// to e^r, is below (ln2/2)¹⁰/10!·e^{ln2/2} < 9.8e-12 at r = −ln2/2), with 8 fewer
/// operations of 30, for sums of many positive terms whose tolerance is far above that.
#[inline(always)]
pub fn exp4_deg9(x: [f64; 4]) -> [f64; 4] {
    exp4_d::<9>(x)
}

#[inline(always)]
fn exp4_d<const D: usize>(x: [f64; 4]) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        let lo = sse2::exp2::<D>([x[0], x[1]]);
        let hi = sse2::exp2::<D>([x[2], x[3]]);
        [lo[0], lo[1], hi[0], hi[1]]
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x.map(exp_scalar_d::<D>)
    }
}

/// One lane of [`exp4`], operation for operation.
#[inline(always)]
pub fn exp_scalar(x: f64) -> f64 {
    exp_scalar_d::<13>(x)
}

/// One lane of [`exp4_deg9`], operation for operation.
#[inline(always)]
pub fn exp_scalar_deg9(x: f64) -> f64 {
    exp_scalar_d::<9>(x)
}

#[inline(always)]
#[allow(clippy::manual_clamp)] // max then min, as the vector paths (clamp would keep a NaN)
fn exp_scalar_d<const D: usize>(x: f64) -> f64 {
    let xc = x.max(MIN).min(MAX);
    let k = xc * LOG2_E + SHIFT;
    let n = k - SHIFT;
    let r = (xc - n * LN2_HI) - n * LN2_LO;
    let p = estrin::<_, D>(r, |a, b| a + b, |a, b| a * b, |c| c);
    // 2ⁿ⁻¹ from the integer n in k's low bits (biased by 1022: n − 1 + 1023 is in [1, 2046]
    // for x in [MIN, MAX]), and e^x = e^r·2ⁿ⁻¹·2 so that n = 1024 (x near MAX) needs no
    // exponent beyond 1023.
    let bits = k.to_bits().wrapping_sub(SHIFT.to_bits()).wrapping_add(1022);
    p * f64::from_bits(bits << 52) * 2.0
}

/// [`exp4_deg9`] over dual numbers: each value is [`exp_scalar_deg9`]'s (the bits of every
/// vector path), each derivative e(x)·x' with e(x) that value, inside the clamp [MIN, MAX],
/// and 0 outside it (where the function saturates). e(x)·x' is the exact derivative of e^x
/// evaluated within exp4_deg9's proven relative error of e^x (1e-11), far inside the 1e-6 at
/// which derivatives are checked; the polynomial's own derivative differs from it by as
/// little.
#[inline(always)]
pub fn exp4_deg9_dual<const N: usize>(x: [Dual<N>; 4]) -> [Dual<N>; 4] {
    x.map(|x| {
        let v = exp_scalar_deg9(x.v);
        let dv = if (MIN..=MAX).contains(&x.v) { v } else { 0.0 };
        Dual {
            v,
            d: x.d.map(|p| p * dv),
        }
    })
}

/// Whether [`avx2::exp4`] may be called (the answer is cached by std).
#[inline]
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(target_arch = "x86_64")]
mod sse2 {
    use super::*;
    use std::arch::x86_64::*;

    /// [`exp_scalar`] on two lanes.
    #[inline(always)]
    pub fn exp2<const D: usize>(x: [f64; 2]) -> [f64; 2] {
        // SAFETY: SSE2 is part of every x86-64 target, so its intrinsics are always
        // available; the one store writes the two f64 of `out`.
        unsafe {
            let splat = |v: f64| _mm_set1_pd(v);
            let xv = _mm_loadu_pd(x.as_ptr());
            let xc = _mm_min_pd(_mm_max_pd(xv, splat(MIN)), splat(MAX));
            let k = _mm_add_pd(_mm_mul_pd(xc, splat(LOG2_E)), splat(SHIFT));
            let n = _mm_sub_pd(k, splat(SHIFT));
            let r = _mm_sub_pd(
                _mm_sub_pd(xc, _mm_mul_pd(n, splat(LN2_HI))),
                _mm_mul_pd(n, splat(LN2_LO)),
            );
            let p = estrin::<_, D>(r, |a, b| _mm_add_pd(a, b), |a, b| _mm_mul_pd(a, b), splat);
            let bits = _mm_add_epi64(
                _mm_castpd_si128(k),
                _mm_set1_epi64x(1022i64.wrapping_sub(SHIFT.to_bits() as i64)),
            );
            let scale = _mm_castsi128_pd(_mm_slli_epi64::<52>(bits));
            let y = _mm_mul_pd(_mm_mul_pd(p, scale), splat(2.0));
            let mut out = [0.0; 2];
            _mm_storeu_pd(out.as_mut_ptr(), y);
            out
        }
    }
}

/// The four lanes in one AVX2 register.
#[cfg(target_arch = "x86_64")]
pub mod avx2 {
    use super::*;
    use std::arch::x86_64::*;

    /// [`exp_scalar`] on four lanes.
    ///
    /// # Safety
    /// The processor must have AVX2 ([`has_avx2`]).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn exp4(x: [f64; 4]) -> [f64; 4] {
        // SAFETY: AVX2 is the caller's promise.
        unsafe { exp4_d::<13>(x) }
    }

    /// [`super::exp_scalar_deg9`] on four lanes.
    ///
    /// # Safety
    /// The processor must have AVX2 ([`has_avx2`]).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn exp4_deg9(x: [f64; 4]) -> [f64; 4] {
        // SAFETY: AVX2 is the caller's promise.
        unsafe { exp4_d::<9>(x) }
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn exp4_d<const D: usize>(x: [f64; 4]) -> [f64; 4] {
        // SAFETY: `x` and `out` hold four f64 each, read and written unaligned; AVX2 is the
        // caller's promise.
        unsafe {
            let y = exp_v_d::<D>(_mm256_loadu_pd(x.as_ptr()));
            let mut out = [0.0; 4];
            _mm256_storeu_pd(out.as_mut_ptr(), y);
            out
        }
    }

    /// [`exp4`] on a register.
    ///
    /// # Safety
    /// The processor must have AVX2 ([`has_avx2`]).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn exp_v(xv: __m256d) -> __m256d {
        exp_v_d::<13>(xv)
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn exp_v_d<const D: usize>(xv: __m256d) -> __m256d {
        let splat = |v: f64| _mm256_set1_pd(v);
        let xc = _mm256_min_pd(_mm256_max_pd(xv, splat(MIN)), splat(MAX));
        let k = _mm256_add_pd(_mm256_mul_pd(xc, splat(LOG2_E)), splat(SHIFT));
        let n = _mm256_sub_pd(k, splat(SHIFT));
        let r = _mm256_sub_pd(
            _mm256_sub_pd(xc, _mm256_mul_pd(n, splat(LN2_HI))),
            _mm256_mul_pd(n, splat(LN2_LO)),
        );
        let p = estrin::<_, D>(
            r,
            |a, b| _mm256_add_pd(a, b),
            |a, b| _mm256_mul_pd(a, b),
            splat,
        );
        let bits = _mm256_add_epi64(
            _mm256_castpd_si256(k),
            _mm256_set1_epi64x(1022i64.wrapping_sub(SHIFT.to_bits() as i64)),
        );
        let scale = _mm256_castsi256_pd(_mm256_slli_epi64::<52>(bits));
        _mm256_mul_pd(_mm256_mul_pd(p, scale), splat(2.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Distance in units in the last place between two positive finite values.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn within_two_ulp_of_the_libm_exp_over_the_whole_domain() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let mut worst = 0;
        for _ in 0..400_000 {
            let x = rng.gen_range(MIN..MAX);
            let xs = [x, -x.abs().min(700.0), x / 64.0, x * 1e-9];
            let got = exp4(xs);
            for l in 0..4 {
                worst = worst.max(ulps(got[l], xs[l].exp()));
            }
        }
        assert!(worst <= 2, "{worst} ulp");
    }

    #[test]
    fn exact_at_zero_and_saturating_at_the_edges() {
        let one = exp4([0.0, -0.0, 1.0, -1.0]);
        assert_eq!(&one[..2], &[1.0, 1.0]);
        assert!(ulps(one[2], 1f64.exp()) <= 2 && ulps(one[3], (-1f64).exp()) <= 2);
        let big = exp4([709.78, MAX, 710.0, f64::INFINITY]);
        assert!(ulps(big[0], 709.78f64.exp()) <= 2 && big[0].is_finite());
        assert!(big[1] > 1.79e308 && big[1].is_finite());
        assert_eq!(big[2], big[1]);
        assert_eq!(big[3], big[1]);
        let small = exp4([-706.9, MIN, -1e4, f64::NEG_INFINITY]);
        assert!(ulps(small[0], (-706.9f64).exp()) <= 2);
        assert!(ulps(small[1], MIN.exp()) <= 2);
        assert_eq!(small[2], small[1]);
        assert_eq!(small[3], small[1]);
    }

    #[test]
    fn every_path_gives_the_same_bits() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(8);
        let edges = [f64::INFINITY, f64::NEG_INFINITY, MIN, MAX, -0.0, 1e-300];
        let mut cases: Vec<[f64; 4]> = (0..100_000)
            .map(|_| std::array::from_fn(|_| rng.gen_range(-800.0..800.0)))
            .collect();
        cases.extend(edges.map(|v| [v; 4]));
        for x in cases {
            let scalar = x.map(|v| exp_scalar(v).to_bits());
            assert_eq!(exp4(x).map(f64::to_bits), scalar, "{x:?}");
            let scalar9 = x.map(|v| exp_scalar_deg9(v).to_bits());
            assert_eq!(exp4_deg9(x).map(f64::to_bits), scalar9, "{x:?}");
            #[cfg(target_arch = "x86_64")]
            if has_avx2() {
                // SAFETY: checked just above.
                let (v, v9) = unsafe { (avx2::exp4(x), avx2::exp4_deg9(x)) };
                assert_eq!(v.map(f64::to_bits), scalar, "{x:?}");
                assert_eq!(v9.map(f64::to_bits), scalar9, "{x:?}");
            }
        }
    }

    #[test]
    fn degree_nine_is_within_1e_11_relative_and_no_closer_than_it_needs() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let mut worst = 0.0f64;
        for _ in 0..400_000 {
            let x = rng.gen_range(MIN..MAX);
            for v in [x, x / 64.0, x * 1e-9] {
                worst = worst.max((exp_scalar_deg9(v) / v.exp() - 1.0).abs());
            }
        }
        assert!(worst <= 1e-11, "{worst:e}");
        // The bound is the truncation's, not slack: the error at r = ±ln2/2 is near it.
        assert!(worst > 5e-12, "{worst:e}");
    }

    #[test]
    fn ties_of_the_reduction_are_harmless() {
        // x = (n + ½)·ln2 rounds n either way; both reductions give the same value to 2 ulp.
        for n in -1000..1000 {
            let x = (n as f64 + 0.5) * std::f64::consts::LN_2;
            if x > MIN && x < MAX {
                let got = exp4([x; 4])[0];
                assert!(ulps(got, x.exp()) <= 2, "x {x}");
            }
        }
    }

    #[test]
    fn the_dual_exponential_has_the_values_bits_and_the_exponentials_derivative() {
        for x in [-706.0, -30.0, -1.3, 0.0, 0.4, 5.0, 700.0] {
            let [y, ..] = exp4_deg9_dual([Dual::<2>::variable(x, 1); 4]);
            assert_eq!(y.v.to_bits(), exp_scalar_deg9(x).to_bits());
            assert!((y.d[1] / x.exp() - 1.0).abs() < 1e-10, "{x}: {}", y.d[1]);
            assert_eq!(y.d[0], 0.0);
        }
        // Saturated: a constant.
        let [y, ..] = exp4_deg9_dual([Dual::<1>::variable(-800.0, 0); 4]);
        assert_eq!(y.d[0], 0.0);
    }
}
