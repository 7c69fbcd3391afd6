//! The series of He et al.'s eq. 78, summed per channel to a stated relative tolerance.
//!
//! X. D. He, K. E. Torrance, F. X. Sillion, D. P. Greenberg, 1991, "A Comprehensive Physical
//! Model for Light Reflection", SIGGRAPH '91, eq. 78:
//!
//! T(g, E) = Σ_{m≥1} t_m,  t_m = gᵐ/(m!·m) · e^{−g − E/m},
//!
//! with g the roughness factor of eq. 79 and E = v_xy²τ²/4 (v carrying the wave number).
//!
//! The ratio of consecutive terms, r_m = t_{m+1}/t_m = g·m/(m + 1)² · e^{E/(m(m+1))}, falls
//! with m, so the terms rise to one peak t* at m* and fall on both sides of it. The sum
//! starts at a term t_{m0} near the peak (a closed-form Newton step, no exponential) and walks
//! outwards in blocks of terms, each term computed from its logarithm relative to t_{m0} (so
//! it neither overflows for large g nor underflows for large E), a block's exponentials side
//! by side in vector registers. Past the peak each side stops once the geometric bound on
//! what it leaves out (t·r/(1 − r) above the peak, with t the block's last term and r its
//! ratio to the one before, which bounds every later ratio, and the same with 1/r below it,
//! or the count of the terms left times the next term) is at most half of [`TOLERANCE`] less
//! the terms' own error (their exponential's, within 1e-11, and their logarithms'
//! rounding) of the partial sum, or half the absolute tolerance the caller gives (the He
//! models ask for f within 1e-30, so that the many terms of a negligible value are not
//! summed). So every channel's sum has a relative error of at most [`TOLERANCE`] (or is
//! within the absolute one), whatever g and E are, unlike BBM's rule (stop after the first
//! term below eps that is smaller than its predecessor, judged on the smallest channel),
//! which leaves the channels with larger g short (by 7 % in blue in the default He's
//! specular direction) and stops before the peak when the terms are below eps there.
//!
//! The result is returned as (ln t_{m0}, T/t_{m0}) and as T·e^{−ln_scale}, so that callers
//! can divide by v_z² (g ∝ v_z²) in log space near grazing angles where g underflows.

use crate::math::dual::Dual;
use crate::math::exp4;
use crate::math::special::ln_gamma;
use crate::math::{Real, EPS};

/// Relative accuracy of every channel's sum: BBM's eps, as a relative bound.
pub const TOLERANCE: f64 = EPS;

/// Most terms one sum may take (a bound on the work for absurd g; the He models switch to the
/// rough approximation long before: 11√g terms are needed, about 3500 at g = 10⁵).
pub const MAX_TERMS: usize = 8192;

/// Largest start index (far beyond any g the He models sum the series for).
const PEAK_LIMIT: f64 = 1e15;

/// A summed series over the number type `T`: T = e^{ln_start} · relative.
///
/// Over dual numbers each term carries its derivative (t_m' = t_m·(ln t_m)', through the
/// exponential's rule); which terms are summed (the start, the stopping rule) is a choice
/// made on the values, so the derivative is that of the sum of the terms taken: within the
/// series' tolerance of the full series' derivative, and exact for the function bbm
/// evaluates wherever a small change of the inputs takes the same terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sum<T = f64> {
    /// ln t_{m0}, the logarithm of the term the walk started at, near the largest (−∞ when
    /// the sum is 0).
    pub ln_start: T,
    /// T/t_{m0}.
    pub relative: T,
    /// T·e^{−ln_scale} for the `ln_scale` the sum was asked for (what the He models need).
    pub q: T,
    /// Terms summed.
    pub terms: usize,
}

impl<T: Real> Sum<T> {
    fn zero() -> Self {
        Sum {
            ln_start: T::from(f64::NEG_INFINITY),
            relative: T::from(0.0),
            q: T::from(0.0),
            terms: 0,
        }
    }

    /// T.
    pub fn value(&self) -> T {
        self.ln_start.exp() * self.relative
    }

    /// T·e^{−ln_scale} (e.g. T/v_z² with ln_scale = ln v_z²), without overflow or underflow of
    /// T itself.
    pub fn scaled(&self, ln_scale: T) -> T {
        (self.ln_start - ln_scale).exp() * self.relative
    }
}

/// Indices whose constants are tabulated (beyond, g in the thousands, only HeHolzschuch sums
/// there, they are computed).
const TABLE_LEN: usize = 2048;

/// Entries before m = 1 in the tables: a block of a downward walk may reach below 1.
const PAD: usize = 8;

/// Terms per block of a walk, but where 4 will do: two vectors of exponentials (the
/// bookkeeping of a block, its sum, ratio and stop test, costs as much as the exponentials of
/// four terms; blocks of 4 alone took 8% more instructions for the He sphere, the few more
/// terms a block of 8 takes included).
const BLOCK: usize = 8;

/// Per-index constants of ln t_m = m ln g − g − ln(m!·m) − E/m, so that neither a logarithm
/// nor a division is left in the summing loops; at [`PAD`] + m, so that four consecutive
/// indices are one vector load (the entries before m = 1 are 0, and masked off).
struct Tables {
    /// ln(m!·m) = ln Γ(m + 1) + ln m.
    ln_fact_m: Vec<f64>,
    /// 1/m.
    inv: Vec<f64>,
}

static TABLES: std::sync::LazyLock<Tables> = std::sync::LazyLock::new(|| {
    let padded = |f: fn(f64) -> f64| {
        let mut v = vec![0.0; PAD + 1];
        v.extend((1..TABLE_LEN).map(|m| f(m as f64)));
        v
    };
    Tables {
        ln_fact_m: padded(ln_fact_m),
        inv: padded(|m| 1.0 / m),
    }
});

/// ln(m!·m).
fn ln_fact_m(m: f64) -> f64 {
    ln_gamma(m + 1.0) + m.ln()
}

/// What the terms of one series relative to its start term need: ln t_m − ln t_{m0} =
/// (m − m0) ln g − (ln(m!·m) − ln(m0!·m0)) − E (1/m − 1/m0), differences that stay exact
/// where the terms themselves would overflow.
#[derive(Clone, Copy)]
struct Relative<T> {
    m0: usize,
    ln_g: T,
    e: T,
    ln_fact_m0: f64,
    inv_m0: f64,
}

impl Tables {
    /// ln(m!·m) and 1/m for an integer m ≥ 1.
    #[inline(always)]
    fn at(&self, m: usize) -> (f64, f64) {
        match (self.ln_fact_m.get(PAD + m), self.inv.get(PAD + m)) {
            (Some(&a), Some(&b)) => (a, b),
            _ => (ln_fact_m(m as f64), 1.0 / m as f64),
        }
    }

    /// ln t_m.
    #[inline]
    fn ln_term<T: Real>(&self, m: usize, ln_g: T, g: T, e: T) -> T {
        let (lf, inv) = self.at(m);
        ln_g * m as f64 - g - lf - e * inv
    }

    /// ln t_m − ln t_{m0} for m = lo, lo + 1, …, lo + B − 1 (lo ≥ 1 − PAD; lanes below 1
    /// are garbage, for the caller to mask).
    #[inline(always)]
    fn block<T: Real, const B: usize>(&self, s: &Relative<T>, lo: isize) -> [T; B] {
        let d0 = (lo - s.m0 as isize) as f64;
        let i = PAD as isize + lo; // ≥ 1: lo ≥ 1 − PAD
        let (lf, inv): ([f64; B], [f64; B]) = match (
            self.ln_fact_m.get(i as usize..i as usize + B),
            self.inv.get(i as usize..i as usize + B),
        ) {
            (Some(lf), Some(inv)) => (
                std::array::from_fn(|l| lf[l]),
                std::array::from_fn(|l| inv[l]),
            ),
            _ => Self::computed(lo),
        };
        std::array::from_fn(|l| {
            s.ln_g * (d0 + l as f64) - (lf[l] - s.ln_fact_m0) - s.e * (inv[l] - s.inv_m0)
        })
    }

    /// The constants of [`Tables::block`] beyond the tables.
    #[cold]
    fn computed<const B: usize>(lo: isize) -> ([f64; B], [f64; B]) {
        let m = |l: usize| (lo + l as isize).max(1) as f64;
        (
            std::array::from_fn(|l| ln_fact_m(m(l))),
            std::array::from_fn(|l| 1.0 / m(l)),
        )
    }
}

/// ln t_m, computed directly (for the tests).
#[cfg(test)]
fn ln_term(m: f64, ln_g: f64, g: f64, e: f64) -> f64 {
    m * ln_g - g - ln_gamma(m + 1.0) - m.ln() - e / m
}

/// A start near the largest term: for large m, ln r_m ≈ ln g − ln m + E/m², so one Newton
/// step on x = ln m for x − E e^{−2x} = ln g (concave and increasing in x: the iterates rise
/// towards the root), from the larger of the two regimes' roots, x = ln g (E small) and, for
/// E e^{−2x} dominant, x = ½ ln(E/(x − ln g)). Within two terms of the peak at the He
/// models' arguments (three steps were no closer); the sum does not depend on it being exact
/// (see [`sum`]).
fn start_index(ln_g: f64, g: f64, e: f64) -> usize {
    // E ≤ g² with g ≥ 1 (the He models' usual case near the normal): the larger root is
    // ln g, with no logarithm to take.
    if ln_g >= 0.0 && e <= g * g {
        return newton_start(ln_g, g, e / (g * g), ln_g);
    }
    start_general(ln_g, g, e)
}

/// [`start_index`] of any arguments. A start needs no more than a few digits: approximate
/// logarithms, and no exponential (see [`newton_start`]).
fn start_general(ln_g: f64, g: f64, e: f64) -> usize {
    let half_ln_e = 0.5 * ln_approx(e.max(1.0));
    let a = (half_ln_e - ln_g).max(1.0);
    let root_e = half_ln_e - 0.5 * ln_approx(a);
    if ln_g >= root_e && ln_g >= 0.0 {
        newton_start(ln_g, g, e / (g * g), ln_g)
    } else if root_e >= 0.0 && e >= 1.0 {
        newton_start(root_e, (e / a).sqrt(), a, ln_g) // e^{2x0} = E/a
    } else {
        newton_start(0.0, 1.0, e, ln_g)
    }
}

/// The index e^{x0 + δ} after one Newton step δ from x0, given e^{x0} and w = E e^{−2x0},
/// both known in closed form at each candidate x0: the step δ = −f/(1 + 2w) is in [0, ½)
/// (f = x0 − w − ln g is −w at ln g, −½ ln a at the E root, −E − ln g at 0), so
/// e^{x0 + δ} = e^{x0}·e^δ with e^δ to δ⁵ (relative error below 4e-5).
#[inline(always)]
fn newton_start(x0: f64, e_x0: f64, w: f64, ln_g: f64) -> usize {
    let f = x0 - w - ln_g;
    let d = if f < 0.0 { -f / (1.0 + 2.0 * w) } else { 0.0 };
    let e_d = 1.0 + d * (1.0 + d * (0.5 + d * (1.0 / 6.0 + d * (1.0 / 24.0 + d * (1.0 / 120.0)))));
    nearest_index(e_x0 * e_d)
}

/// The integer nearest to v in [1, PEAK_LIMIT] (v ≥ 0 or NaN; no call to `round`, which
/// x86-64 without SSE4.1 makes a library call).
#[inline(always)]
fn nearest_index(v: f64) -> usize {
    (v.clamp(1.0, PEAK_LIMIT) + 0.5) as usize
}

/// ln x for x ≥ 1 (finite), within 3e-8 absolute: the exponent's share plus 2 atanh(s) of
/// the mantissa f ∈ [√½, √2), s = (f − 1)/(f + 1) ∈ (−0.172, 0.172), to s⁷ (what is left
/// is below 2|s|⁹/9 < 3e-8), the polynomial in Estrin's form (a start is a chain of dependent
/// operations: its length is its cost).
#[inline(always)]
fn ln_approx(x: f64) -> f64 {
    let bits = x.to_bits();
    let f = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
    // f/2 and one more in the exponent above √2, without a branch (it would be taken at
    // random: a misprediction per call cost more than glibc's logarithm).
    let high = u64::from(f > std::f64::consts::SQRT_2);
    let f = f64::from_bits(f.to_bits() - (high << 52));
    let k = ((bits >> 52) & 0x7ff) as i64 - 1023 + high as i64;
    let s = (f - 1.0) / (f + 1.0);
    let s2 = s * s;
    let series = (1.0 + s2 * (1.0 / 3.0)) + (s2 * s2) * (1.0 / 5.0 + s2 * (1.0 / 7.0));
    k as f64 * std::f64::consts::LN_2 + 2.0 * s * series
}

/// T = Σ_{m≥1} gᵐ/(m!·m)·e^{−g−E/m} for g = e^{ln_g}, such that the quantity the caller
/// needs, Q = T·e^{−ln_scale}, is within max([`TOLERANCE`]·Q, `abs`) of the full series (or
/// truncated at [`MAX_TERMS`] terms around the peak). `abs` = 0 asks for the relative accuracy
/// alone; a Q that underflows (t_{m0}·e^{−ln_scale} below ~1e-323) is returned as 0.
///
/// The walk starts at a term m0 near the peak ([`start_index`]) and goes up and down from
/// it in blocks of terms ([`walk_with`]), each term computed from its logarithm relative to
/// t_{m0} (vectors of exponentials, no chain of products). While the terms still rise
/// (the ratio r of a block's last two terms ≥ 1 going up, 1/r ≥ 1 going down: m0 was on the
/// other side of the peak) the walk goes on; past the peak the ratios fall monotonically and
/// each side stops once the geometric bound on what it leaves out (t·r/(1 − r) above the
/// peak, with t the last term taken and r its ratio to the one before, which bounds every
/// later ratio; below it the same with 1/r, or the count of the terms left times t/r) is at
/// most half of [`TOLERANCE`], less the terms' own error, of the partial sum, or half the
/// absolute tolerance. So the terms
/// taken include those of a walk from the exact peak, without searching for it.
pub fn sum<T: SeriesReal>(ln_g: T, e: T, ln_scale: T, abs: f64) -> Sum<T> {
    sum_with_g(ln_g, ln_g.exp(), e, ln_scale, abs)
}

/// [`sum`] for a caller that has g = e^{ln g} at hand (g may underflow to 0 where ln g is
/// finite: the sum is then 0 or, scaled, carried by ln g).
pub fn sum_with_g<T: SeriesReal>(ln_g: T, g: T, e: T, ln_scale: T, abs: f64) -> Sum<T> {
    sum_many([Terms { ln_g, g, e, abs }], ln_scale)[0]
}

/// The arguments of one series of [`sum_many`]: g = e^{ln_g} (g may underflow to 0 where
/// ln g is finite), E, and the absolute tolerance of the scaled sum T·e^{−ln_scale} (a
/// stopping rule's, no number to differentiate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms<T = f64> {
    pub ln_g: T,
    pub g: T,
    pub e: T,
    pub abs: f64,
}

/// [`sum_with_g`] of several series (the He models' three channels), all scaled by
/// e^{−ln_scale}, each as it would be alone. Every start is found before any walk: the
/// starts are chains of dependent operations (logarithms, divisions, the Newton step), which
/// the processor overlaps when they are side by side but not across a walk.
pub fn sum_many<T: SeriesReal, const N: usize>(series: [Terms<T>; N], ln_scale: T) -> [Sum<T>; N] {
    // Which series are summed and where their walks start are choices made on the values
    // (an index per series).
    let values = series.map(|s| (s.ln_g.value(), s.g.value(), s.e.value()));
    let valid = values.map(|(ln_g, _, e)| {
        ln_g > f64::NEG_INFINITY && ln_g.is_finite() && e >= 0.0 && e.is_finite()
    });
    // Below the peak the walk multiplies by 1/g: where that overflows (grazing angles, g
    // underflowing) start at m = 1 and walk up only. A peak above 1 there means E > 2·(−ln g)
    // and every term is below e^{−E/m}·g ≈ e^{−1380}: the result is 0 either way.
    let m0: [usize; N] = std::array::from_fn(|c| {
        let (ln_g, g, e) = values[c];
        if valid[c] && g > 1e-300 {
            start_index(ln_g, g, e)
        } else {
            1
        }
    });
    std::array::from_fn(|c| {
        let s = &series[c];
        if valid[c] {
            sum_from(m0[c], s.ln_g, s.g, s.e, ln_scale, s.abs)
        } else {
            Sum::zero()
        }
    })
}

/// [`sum`] walking from the term m0 (any index not far from the peak: the terms between it
/// and the peak are taken, relative to t_{m0}).
fn sum_from<T: SeriesReal>(m0: usize, ln_g: T, g: T, e: T, ln_scale: T, abs: f64) -> Sum<T> {
    let tables = &*TABLES;
    let ln_t0 = tables.ln_term(m0, ln_g, g, e);
    if !((ln_t0 - ln_scale).value() > -1000.0) {
        return Sum::zero(); // the peak is within a few terms of m0: far below −800 too
    }
    // t_{m0}·e^{−ln_scale}, and the absolute tolerance in units of the start term, halved
    // per side. Where it underflows (Q below ~1e-323 even at the peak, a few terms away)
    // the result is 0.
    let scale = (ln_t0 - ln_scale).exp();
    if scale.value() == 0.0 {
        return Sum::zero();
    }
    let (ln_fact_m0, inv_m0) = tables.at(m0);
    let rel = Relative {
        m0,
        ln_g,
        e,
        ln_fact_m0,
        inv_m0,
    };
    let (total, terms) = T::walk(Walk {
        tables,
        s: &rel,
        half_abs: 0.5 * abs / scale.value(),
    });
    Sum {
        ln_start: ln_t0,
        relative: total,
        q: scale * total,
        terms,
    }
}

/// One walk's inputs: the tables, the series relative to its start term and half the
/// absolute tolerance in units of the start term.
pub struct Walk<'a, T> {
    tables: &'a Tables,
    s: &'a Relative<T>,
    half_abs: f64,
}

/// The number types the series is summed over: f64 (with AVX2's exponential where the
/// processor has it, the same bits) and dual numbers (each term's exponential with its
/// derivative, [`exp4::exp4_deg9_dual`]).
pub trait SeriesReal: Real {
    /// Both sides of the walk: (Σ t_m/t_{m0}, terms taken).
    fn walk(w: Walk<'_, Self>) -> (Self, usize);
}

impl SeriesReal for f64 {
    #[inline]
    fn walk(w: Walk<'_, f64>) -> (f64, usize) {
        #[cfg(target_arch = "x86_64")]
        if exp4::has_avx2() {
            // SAFETY: the processor has AVX2.
            return unsafe { walk_avx2(&w) };
        }
        walk_with(&w, exp4::exp4_deg9)
    }
}

impl<const N: usize> SeriesReal for Dual<N> {
    fn walk(w: Walk<'_, Self>) -> (Self, usize) {
        walk_with(&w, exp4::exp4_deg9_dual)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn walk_avx2(w: &Walk<'_, f64>) -> (f64, usize) {
    // SAFETY: this function runs only where the processor has AVX2.
    walk_with(w, |x| unsafe { exp4::avx2::exp4_deg9(x) })
}

/// Relative error of each term, so at most that of the sum of the terms, set aside from
/// [`TOLERANCE`]: its exponential's ([`exp4::exp4_deg9`], below 1e-11) and its logarithm's
/// rounding (the tabulated ln(m!·m) are below 1.4e4 for m < [`TABLE_LEN`], a few ulp of which
/// is below 1e-11).
const TERM_ERROR: f64 = 2e-11;

/// The error a side may leave out: half the relative tolerance, less the terms' own error, of
/// the sum so far (a partial sum, no larger than the final one, so the bound holds) or half
/// the absolute.
#[inline(always)]
fn allowed(total: f64, half_abs: f64) -> f64 {
    (0.5 * (TOLERANCE - TERM_ERROR) * total).max(half_abs)
}

/// The ratio t_b/t_a of two terms from their logarithms u (relative to t_{m0}) and values
/// (the quotient of the values unless the exponential saturated).
#[inline(always)]
fn ratio(u_a: f64, u_b: f64, t_a: f64, t_b: f64) -> f64 {
    if u_a > -700.0 {
        t_b / t_a
    } else {
        (u_b - u_a).exp()
    }
}

/// The sum of a block's terms, pairwise in fours.
#[inline(always)]
fn block_sum<T: Real, const B: usize>(t: &[T; B]) -> T {
    t.chunks_exact(4)
        .map(|t| (t[0] + t[1]) + (t[2] + t[3]))
        .fold(T::from(0.0), |a, b| a + b)
}

/// What the blocks of a walk read: the tables, the series and the vector exponential.
struct Blocks<'a, T, E> {
    tables: &'a Tables,
    s: &'a Relative<T>,
    exp4: E,
}

/// The value (for the stopping rules: which terms are taken is no number to differentiate).
#[inline(always)]
fn v<T: Real>(x: T) -> f64 {
    x.value()
}

impl<T: Real, E: Fn([T; 4]) -> [T; 4]> Blocks<'_, T, E> {
    /// The terms t_m/t_{m0} for m = lo, …, lo + B − 1 and their logarithms.
    #[inline(always)]
    fn terms<const B: usize>(&self, lo: isize) -> ([T; B], [T; B]) {
        let u = self.tables.block::<T, B>(self.s, lo);
        let mut t = [T::from(0.0); B];
        for (t, u) in t.chunks_exact_mut(4).zip(u.chunks_exact(4)) {
            t.copy_from_slice(&(self.exp4)([u[0], u[1], u[2], u[3]]));
        }
        (t, u)
    }

    /// The block of B after the term m, added to the sum: its last term and the ratio of its
    /// last two.
    #[inline(always)]
    fn up<const B: usize>(&self, m: &mut usize, total: &mut T) -> (f64, f64) {
        let (t, u) = self.terms::<B>(*m as isize + 1);
        *total += block_sum(&t);
        *m += B;
        let (ua, ub, ta, tb) = (v(u[B - 2]), v(u[B - 1]), v(t[B - 2]), v(t[B - 1]));
        (tb, ratio(ua, ub, ta, tb))
    }

    /// The block of B below the term m, or down to m = 1 (lanes below 1 are not terms),
    /// added to the sum: its last term and q = its ratio to the one above.
    #[inline(always)]
    fn down<const B: usize>(&self, m: &mut usize, total: &mut T) -> (f64, f64) {
        let lo = *m as isize - B as isize;
        let (mut t, u) = self.terms::<B>(lo);
        if lo < 1 {
            t = std::array::from_fn(|l| {
                if lo + l as isize >= 1 {
                    t[l]
                } else {
                    T::from(0.0)
                }
            });
        }
        *total += block_sum(&t);
        *m = lo.max(1) as usize;
        (v(t[0]), ratio(v(u[1]), v(u[0]), v(t[1]), v(t[0])))
    }
}

/// Blocks of [`BLOCK`] terms, and of 4 where 4 are likely to do: where the bound says so
/// (past the peak every later ratio is at most the last one, r: after 4 more terms what is
/// left is at most t·r⁵/(1 − r)), and first where the start term itself is below the absolute
/// tolerance (the value is negligible: most of an eval plot away from the lobe).
#[inline(always)]
fn walk_with<T: Real>(w: &Walk<'_, T>, exp4: impl Fn([T; 4]) -> [T; 4]) -> (T, usize) {
    let (s, half_abs) = (w.s, w.half_abs);
    let blocks = Blocks {
        tables: w.tables,
        s,
        exp4,
    };
    let mut total = T::from(1.0);
    // Up: blocks m + 1, m + 2, … after the last term m taken.
    let negligible = half_abs >= 1.0;
    let (mut m, mut short) = (s.m0, negligible);
    while m - s.m0 < MAX_TERMS {
        let (t, r) = if short {
            blocks.up::<4>(&mut m, &mut total)
        } else {
            blocks.up::<BLOCK>(&mut m, &mut total)
        };
        let x = allowed(v(total), half_abs);
        if r < 1.0 && t * r <= x * (1.0 - r) {
            break;
        }
        short = r < 1.0 && t * (r * r) * (r * r) * r <= x * (1.0 - r);
    }
    let mut terms = m - s.m0 + 1;
    // Down: blocks m − 1, m − 2, … below the last term m taken; q = t_m/t_{m+1} bounds every
    // later ratio, and at most m − 1 terms are left, each below t·q.
    let (mut m, mut short) = (s.m0, negligible);
    while m > 1 && terms < MAX_TERMS {
        let before = m;
        let (t, q) = if short {
            blocks.down::<4>(&mut m, &mut total)
        } else {
            blocks.down::<BLOCK>(&mut m, &mut total)
        };
        terms += before - m;
        if m <= 1 {
            break;
        }
        let x = allowed(v(total), half_abs);
        let next = t * q;
        if q < 1.0 && ((m - 1) as f64 * next <= x || next <= x * (1.0 - q)) {
            break;
        }
        let after_four = next * (q * q) * (q * q);
        short = m <= 5
            || (q < 1.0 && ((m - 5) as f64 * after_four <= x || after_four <= x * (1.0 - q)));
    }
    (total, terms)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The brute-force sum: every term from m = 1 far beyond the peak, each in log space.
    fn brute(g: f64, e: f64) -> f64 {
        let last = (g + 60.0 * g.sqrt() + 400.0) as usize + (e.sqrt() as usize) * 4;
        (1..=last)
            .map(|m| ln_term(m as f64, g.ln(), g, e).exp())
            .sum()
    }

    #[test]
    fn every_sum_meets_its_tolerance_against_a_brute_force_series() {
        for g in [
            1e-6f64, 1e-3, 0.1, 0.7, 1.0, 3.0, 9.9, 18.0, 40.0, 150.0, 1000.0, 2e4,
        ] {
            for e in [0.0, 1e-3, 0.5, 3.0, 30.0, 300.0, 3e3, 3e4] {
                let s = sum(g.ln(), e, 0.0, 0.0);
                let b = brute(g, e);
                if b < 1e-290 {
                    assert!(s.value() < 1e-280, "g {g} E {e}: {} vs {b}", s.value());
                    continue;
                }
                let rel = (s.value() / b - 1.0).abs();
                assert!(
                    rel <= TOLERANCE + 1e-12,
                    "g {g} E {e}: {} vs {b} ({rel:e}, {} terms)",
                    s.value(),
                    s.terms
                );
            }
        }
    }

    #[test]
    fn an_absolute_tolerance_bounds_the_error_and_saves_terms() {
        for (g, e) in [(20.0f64, 400.0), (5.0, 3000.0), (40.0, 10.0)] {
            let b = brute(g, e);
            let full = sum(g.ln(), e, 0.0, 0.0);
            for abs in [1e-3 * b, 1e-12, b] {
                let s = sum(g.ln(), e, 0.0, abs);
                assert!(
                    (s.value() - b).abs() <= (TOLERANCE * b).max(abs),
                    "g {g} E {e} abs {abs}"
                );
                assert!(s.terms <= full.terms);
            }
            assert!(
                sum(g.ln(), e, 0.0, 1e-3 * b).terms < full.terms,
                "g {g} E {e}"
            );
        }
    }

    /// The index of the largest term, by brute force.
    fn peak(g: f64, e: f64) -> usize {
        let last = (g + 60.0 * g.sqrt() + 400.0) as usize + (e.sqrt() as usize) * 4;
        (1..=last)
            .max_by(|&a, &b| {
                let t = |m: usize| ln_term(m as f64, g.ln(), g, e);
                t(a).total_cmp(&t(b))
            })
            .unwrap()
    }

    #[test]
    fn the_sum_does_not_depend_on_where_the_walk_starts() {
        for (g, e) in [(20.0f64, 10.0), (5.0, 400.0), (300.0, 3000.0), (0.5, 2.0)] {
            let b = brute(g, e);
            let m = peak(g, e);
            let at_peak = sum_from(m, g.ln(), g, e, 0.0, 0.0);
            for m0 in [
                m.saturating_sub(12).max(1),
                m.saturating_sub(3).max(1),
                m + 3,
                m + 12,
            ] {
                let s = sum_from(m0, g.ln(), g, e, 0.0, 0.0);
                let rel = (s.value() / b - 1.0).abs();
                assert!(rel <= TOLERANCE + 1e-12, "g {g} E {e} m0 {m0}: {rel:e}");
                // The same stopping rules past the peak, judged on whole blocks; a start in
                // a tail judges that tail against a smaller partial sum, so it may take a few
                // more of its terms.
                let (t, t_peak) = (s.terms, at_peak.terms);
                assert!(
                    t + 2 * BLOCK >= t_peak && t <= t_peak + m.abs_diff(m0) + 2 * BLOCK,
                    "{g} {e} {m0}: {t} {t_peak}"
                );
            }
        }
    }

    #[test]
    fn the_approximate_logarithm_meets_its_bound() {
        let mut x = 1.0f64;
        while x < 1e300 {
            for y in [x, x * 1.414, x * 1.4143, x * 1.9999] {
                assert!((ln_approx(y) - y.ln()).abs() <= 3e-8, "ln {y}");
            }
            x *= 1.37;
        }
        assert_eq!(nearest_index(2.5), 3);
        assert_eq!(nearest_index(2.49), 2);
        assert_eq!(nearest_index(0.2), 1);
        assert_eq!(nearest_index(f64::INFINITY), PEAK_LIMIT as usize);
    }

    #[test]
    fn the_start_in_closed_form_is_one_newton_step_from_the_larger_root() {
        // The start as its doc describes it, with libm's logarithms and exponentials, over
        // each of its cases: the root ln g, the E root (also with E − g² small and a = 1),
        // and 0 (g and E below 1, and g far below 1 with large E).
        let newton = |ln_g: f64, e: f64| {
            let half_ln_e = 0.5 * e.max(1.0).ln();
            let x = ln_g
                .max(half_ln_e - 0.5 * (half_ln_e - ln_g).max(1.0).ln())
                .max(0.0);
            let w = e * (-2.0 * x).exp();
            let f = x - w - ln_g;
            let x = if f < 0.0 { x - f / (1.0 + 2.0 * w) } else { x };
            x.exp()
        };
        for g in [1e-6f64, 0.01, 0.3, 0.9, 1.0, 2.0, 11.1, 40.0, 1e3, 1e5] {
            for e in [0.0, 0.2, 0.99, 1.0, 3.0, 30.0, 1e3, 1e5, 1e8] {
                let want = newton(g.ln(), e);
                let got = start_general(g.ln(), g, e) as f64;
                assert!(
                    (got - want.clamp(1.0, PEAK_LIMIT)).abs() <= 0.5 + 4e-5 * want,
                    "g {g} E {e}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn the_start_without_exponentials_is_the_general_one() {
        // The general path against the shortcut for E ≤ g².
        let general = |g: f64, e: f64| start_general(g.ln(), g, e);
        for g in [1.0f64, 1.7, 5.0, 11.1, 23.4, 300.0, 1e4] {
            for f in [0.0, 1e-3, 0.1, 0.5, 0.99, 1.0] {
                let e = f * g * g;
                let (fast, slow) = (start_index(g.ln(), g, e), general(g, e));
                assert!(
                    fast.abs_diff(slow) <= 1 + slow / 10_000,
                    "g {g} E {e}: {fast} {slow}"
                );
            }
        }
    }

    #[test]
    fn the_start_is_near_the_peak_over_the_he_models_range() {
        // σ0 up to 1 µm, τ up to 30 µm, every angle: the walk through the rising terms stays
        // short (each of them is needed anyway, but far starts would overflow t/t_{m0}).
        for g in [1e-3f64, 0.1, 1.0, 5.0, 18.0, 100.0, 1e3, 1e4] {
            for e in [0.0, 1.0, 30.0, 300.0, 3e3, 3e4, 3e5] {
                let m0 = start_index(g.ln(), g, e) as f64;
                if brute(g, e) < 1e-300 {
                    continue; // below 1e-300: no walk
                }
                let peak = peak(g, e) as f64;
                assert!(
                    (m0 - peak).abs() <= 3.0 + 0.05 * peak,
                    "g {g} E {e}: {m0} vs {peak}"
                );
            }
        }
    }

    #[test]
    fn the_tolerance_is_not_far_exceeded_either() {
        // The stopping rule is not wasteful: a tolerance 100 times tighter needs more terms.
        let s = sum(20f64.ln(), 10.0, 0.0, 0.0);
        assert!(s.terms < 60, "{} terms", s.terms);
        assert!(s.terms > 20, "{} terms", s.terms);
    }

    #[test]
    fn bbms_rule_leaves_large_g_short_and_this_one_does_not() {
        // BBM's rule on the default He's specular direction at θ = 0.2 (σ ≈ 0.178 µm):
        // red g ≈ 11.1, blue g ≈ 23.4, E = 0, stopped on the smallest channel's term.
        let (gr, gb) = (11.1f64, 11.1 * (0.645f64 / 0.444).powi(2));
        let term = |g: f64, m: usize| ln_term(m as f64, g.ln(), g, 0.0).exp();
        let (mut blue, mut last) = (0.0, 0.0);
        for m in 1..=64 {
            blue += term(gb, m);
            let t = term(gr, m).min(term(gb, m));
            if t < EPS && t < last {
                break;
            }
            last = t;
        }
        let full = brute(gb, 0.0);
        assert!(blue < 0.95 * full, "BBM's blue {blue} vs {full}");
        assert!((sum(gb.ln(), 0.0, 0.0, 0.0).value() / full - 1.0).abs() <= TOLERANCE);
    }

    #[test]
    fn an_underflowing_g_gives_a_finite_sum() {
        for ln_g in [-700.0, -709.0, -720.0, -745.0, -800.0] {
            for e in [0.0, 10.0, 1e3, 1.4e3, 3e3, 1e4, 1e5] {
                for ln_scale in [ln_g, ln_g - 10.0, 0.0] {
                    let s = sum(ln_g, e, ln_scale, 0.0);
                    let q = s.scaled(ln_scale);
                    assert!(q.is_finite() && q >= 0.0, "{ln_g} {e} {ln_scale}: {s:?}");
                }
            }
        }
    }

    #[test]
    fn degenerate_arguments_give_zero() {
        for (ln_g, e) in [
            (f64::NEG_INFINITY, 0.0),
            (0.0, f64::INFINITY),
            (f64::NAN, 1.0),
            (1.0, f64::NAN),
            (0.0, 1e300),
        ] {
            assert_eq!(sum(ln_g, e, 0.0, 0.0).value(), 0.0, "{ln_g} {e}");
        }
        // g underflows (grazing), T/v_z² stays finite: g = γ v_z² with v_z = 1e-200.
        let ln_vz2 = 2.0 * (1e-200f64).ln();
        let s = sum(3f64.ln() + ln_vz2, 2.0, ln_vz2, 0.0);
        assert_eq!(s.value(), 0.0);
        let q = s.scaled(ln_vz2);
        assert!((q / (3.0 * (-2.0f64).exp()) - 1.0).abs() < 1e-12, "{q}");
    }
}
