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
//! starts at a term t_{m0} near the peak (computed in log space, so it neither overflows for
//! large g nor underflows for large E) and walks outwards, the ratios computed side by side
//! in vector registers; past the peak each side stops once the geometric bound on
//! what it leaves out (t·r/(1 − r) above the peak, with r the current ratio, which bounds
//! every later ratio, and the same with 1/r below it, or the count of the terms left times the
//! current term) is at most [`TOLERANCE`]/2 of the partial sum, or half the absolute
//! tolerance the caller gives (the He models ask for f within 1e-30, so that the many terms of
//! a negligible value are not summed). So every channel's sum has a relative error of at most
//! [`TOLERANCE`] (or is within the absolute one), whatever g and E are, unlike BBM's rule (stop
//! after the first term below eps that is smaller than its predecessor, judged on the smallest
//! channel), which leaves the channels with larger g short (by 7 % in blue in the default
//! He's specular direction) and stops before the peak when the terms are below eps there.
//!
//! The result is returned as (ln t_{m0}, T/t_{m0}) and as T·e^{−ln_scale}, so that callers
//! can divide by v_z² (g ∝ v_z²) in log space near grazing angles where g underflows.

use crate::math::exp4;
use crate::math::special::ln_gamma;
use crate::math::EPS;

/// Relative accuracy of every channel's sum: BBM's eps, as a relative bound.
pub const TOLERANCE: f64 = EPS;

/// Most terms one sum may take (a bound on the work for absurd g; the He models switch to the
/// rough approximation long before: 11√g terms are needed, about 3500 at g = 10⁵).
pub const MAX_TERMS: usize = 8192;

/// Largest start index (far beyond any g the He models sum the series for).
const PEAK_LIMIT: f64 = 1e15;

/// A summed series: T = e^{ln_start} · relative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sum {
    /// ln t_{m0}, the logarithm of the term the walk started at, near the largest (−∞ when
    /// the sum is 0).
    pub ln_start: f64,
    /// T/t_{m0}.
    pub relative: f64,
    /// T·e^{−ln_scale} for the `ln_scale` the sum was asked for (what the He models need).
    pub q: f64,
    /// The index m* of the largest term.
    pub peak: f64,
    /// Terms summed.
    pub terms: usize,
}

impl Sum {
    const ZERO: Sum = Sum {
        ln_start: f64::NEG_INFINITY,
        relative: 0.0,
        q: 0.0,
        peak: 1.0,
        terms: 0,
    };

    /// T.
    pub fn value(&self) -> f64 {
        self.ln_start.exp() * self.relative
    }

    /// T·e^{−ln_scale} (e.g. T/v_z² with ln_scale = ln v_z²), without overflow or underflow of
    /// T itself.
    pub fn scaled(&self, ln_scale: f64) -> f64 {
        (self.ln_start - ln_scale).exp() * self.relative
    }
}

/// Terms whose index is below this take their constants from [`Tables`]; beyond it (g in
/// the thousands, only HeHolzschuch sums there) they are computed.
const TABLE_LEN: usize = 2048;

/// Per-index constants of the series, so that neither a logarithm nor a division is left in
/// the summing loops: ln m and ln m! = ln Γ(m + 1) (for the start term), and for the ratio
/// r_m = g·m/(m + 1)²·e^{E/(m(m+1))}: m/(m + 1)², (m + 1)²/m and 1/(m(m + 1)).
struct Tables {
    ln: Vec<f64>,
    ln_fact: Vec<f64>,
    /// m/(m + 1)², (m + 1)²/m and 1/(m(m + 1)) at [`PAD`] + m, so that four consecutive
    /// indices are one vector load; the [`PAD`] entries before m = 1 are 0 (a ratio of 0 ends
    /// a walk, and those lanes are never used).
    up: Vec<f64>,
    down: Vec<f64>,
    exponent: Vec<f64>,
}

/// Entries before m = 1 in the ratio tables: a block of a downward walk may reach below 1.
const PAD: usize = FIRST;

static TABLES: std::sync::LazyLock<Tables> = std::sync::LazyLock::new(|| {
    let col = |f: fn(f64) -> f64| (0..TABLE_LEN).map(|m| f(m as f64)).collect();
    let padded = |f: fn(f64) -> f64| {
        let mut v = vec![0.0; PAD + 1];
        v.extend((1..TABLE_LEN).map(|m| f(m as f64)));
        v
    };
    Tables {
        ln: col(f64::ln),
        ln_fact: col(|m| ln_gamma(m + 1.0)),
        up: padded(ratio_up),
        down: padded(ratio_down),
        exponent: padded(ratio_exponent),
    }
});

/// m/(m + 1)², the algebraic part of r_m/g.
fn ratio_up(m: f64) -> f64 {
    m / ((m + 1.0) * (m + 1.0))
}
/// (m + 1)²/m = 1/[`ratio_up`].
fn ratio_down(m: f64) -> f64 {
    (m + 1.0) * (m + 1.0) / m
}
/// 1/(m(m + 1)), r_m's exponent per unit E.
fn ratio_exponent(m: f64) -> f64 {
    1.0 / (m * (m + 1.0))
}

impl Tables {
    /// ln m for an integer m ≥ 1.
    #[inline(always)]
    fn ln(&self, m: usize) -> f64 {
        match self.ln.get(m) {
            Some(&v) => v,
            None => (m as f64).ln(),
        }
    }
    /// ln m! for an integer m ≥ 1.
    #[inline(always)]
    fn ln_fact(&self, m: usize) -> f64 {
        match self.ln_fact.get(m) {
            Some(&v) => v,
            None => ln_gamma(m as f64 + 1.0),
        }
    }

    /// ln t_m.
    #[inline]
    fn ln_term(&self, m: usize, ln_g: f64, g: f64, e: f64) -> f64 {
        let mf = m as f64;
        mf * ln_g - g - self.ln_fact(m) - self.ln(m) - e / mf
    }

    /// Fills `out` with the ratios r_m (`up`) or 1/r_m for m = lo, lo + 1, …, lo + BATCH − 1
    /// (indices below 1 give 0 and must not be used). The exponentials are independent: four
    /// at a time in vector registers, with AVX2 where the processor has it (the same bits).
    #[inline(always)]
    fn ratios(&self, out: &mut [f64], lo: isize, up: bool, (g, e): (f64, f64)) {
        let n = out.len(); // a multiple of 4, at most PAD
        let (scale, sign_e) = if up { (g, e) } else { (1.0 / g, -e) };
        if lo + n as isize > TABLE_LEN as isize {
            return Self::ratios_computed(out, lo, up, scale, sign_e);
        }
        let base = (PAD as isize + lo) as usize; // ≥ 0: lo ≥ −PAD
        let alg = if up { &self.up } else { &self.down };
        let (alg, exponent) = (&alg[base..base + n], &self.exponent[base..base + n]);
        #[cfg(target_arch = "x86_64")]
        if exp4::has_avx2() {
            // SAFETY: the processor has AVX2.
            unsafe { ratios_avx2(out, alg, exponent, scale, sign_e) };
            return;
        }
        for (b, chunk) in out.chunks_exact_mut(4).enumerate() {
            let arg: [f64; 4] = std::array::from_fn(|l| sign_e * exponent[4 * b + l]);
            let x = exp4::exp4(arg);
            for l in 0..4 {
                chunk[l] = scale * alg[4 * b + l] * x[l];
            }
        }
    }

    /// [`Tables::ratios`] beyond the tables (g in the thousands), term by term.
    #[cold]
    fn ratios_computed(out: &mut [f64], lo: isize, up: bool, scale: f64, sign_e: f64) {
        for (b, chunk) in out.chunks_exact_mut(4).enumerate() {
            let m: [f64; 4] = std::array::from_fn(|l| (lo + (4 * b + l) as isize).max(1) as f64);
            let x = exp4::exp4(m.map(|m| sign_e * ratio_exponent(m)));
            for l in 0..4 {
                let alg = if up { ratio_up(m[l]) } else { ratio_down(m[l]) };
                chunk[l] = scale * alg * x[l];
            }
        }
    }
}

/// [`Tables::ratios`] on AVX2: two loads, the exponential and two products per four ratios.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn ratios_avx2(out: &mut [f64], alg: &[f64], exponent: &[f64], scale: f64, sign_e: f64) {
    use std::arch::x86_64::*;
    let n = out.len();
    assert!(alg.len() == n && exponent.len() == n && n % 4 == 0);
    for b in 0..n / 4 {
        // SAFETY: 4b + 3 < n, the length of all three slices.
        unsafe {
            let a = _mm256_loadu_pd(alg.as_ptr().add(4 * b));
            let x = _mm256_loadu_pd(exponent.as_ptr().add(4 * b));
            let ex = exp4::avx2::exp_v(_mm256_mul_pd(_mm256_set1_pd(sign_e), x));
            let r = _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(scale), a), ex);
            _mm256_storeu_pd(out.as_mut_ptr().add(4 * b), r);
        }
    }
}

/// Ratios computed per sweep: two vectors' worth, a fraction of the 10 to 20 terms one side of
/// a sum takes at the He models' roughness (so that little is computed past the stop).
const BATCH: usize = 8;

/// Ratios computed for each side before either walk starts: both sides' exponentials are
/// independent of each other, so computing them together keeps the vector units busy while
/// the first results are still on their way (most sides need no more).
const FIRST: usize = 16;

/// ln t_m, computed directly (for the tests).
#[cfg(test)]
fn ln_term(m: f64, ln_g: f64, g: f64, e: f64) -> f64 {
    m * ln_g - g - ln_gamma(m + 1.0) - m.ln() - e / m
}

/// A start near the largest term: for large m, ln r_m ≈ ln g − ln m + E/m², so a few Newton
/// steps on x = ln m for x − E e^{−2x} = ln g (concave and increasing in x: the iterates rise
/// towards the root), from the larger of the two regimes' roots, x = ln g (E small) and, for
/// E e^{−2x} dominant, x = ½ ln(E/(x − ln g)). Within two terms of the peak at the He
/// models' arguments; the sum does not depend on it being exact (see [`sum`]).
fn start_index(ln_g: f64, e: f64) -> usize {
    let half_ln_e = 0.5 * e.max(1.0).ln();
    let mut x = ln_g
        .max(half_ln_e - 0.5 * (half_ln_e - ln_g).max(1.0).ln())
        .max(0.0);
    for _ in 0..START_NEWTON_STEPS {
        let w = e * (-2.0 * x).exp();
        let f = x - w - ln_g;
        if f >= 0.0 {
            break;
        }
        x -= f / (1.0 + 2.0 * w);
    }
    x.exp().round().clamp(1.0, PEAK_LIMIT) as usize
}

/// Newton steps of [`start_index`]: one already lands within two terms of the peak (three
/// were no closer), and the walk does not need the exact peak.
const START_NEWTON_STEPS: usize = 1;

/// The walk of one side of the sum from the start term (t = 1 relative to it).
struct Walk {
    /// Σ of the terms taken so far (both sides, the start term once).
    total: f64,
    /// Terms taken so far.
    terms: usize,
    /// The largest term this side met (relative to the start) and its index.
    max: f64,
    max_at: usize,
}

impl Walk {
    /// The error a side may leave out: half the relative tolerance of the sum so far (a
    /// partial sum, no larger than the final one, so the bound holds) or half the absolute.
    #[inline(always)]
    fn allowed(&self, half_abs: f64) -> f64 {
        (0.5 * TOLERANCE * self.total).max(half_abs)
    }

    /// Take the term t = t_m/t_{m0}; a term still `rising` is the largest so far.
    #[inline(always)]
    fn take(&mut self, t: f64, m: usize, rising: bool) {
        self.total += t;
        self.terms += 1;
        if rising {
            self.max = t;
            self.max_at = m;
        }
    }
}

/// T = Σ_{m≥1} gᵐ/(m!·m)·e^{−g−E/m} for g = e^{ln_g}, such that the quantity the caller
/// needs, Q = T·e^{−ln_scale}, is within max([`TOLERANCE`]·Q, `abs`) of the full series (or
/// truncated at [`MAX_TERMS`] terms around the peak). `abs` = 0 asks for the relative accuracy
/// alone; a Q that underflows (t_{m0}·e^{−ln_scale} below ~1e-323) is returned as 0.
///
/// The walk starts at a term m0 near the peak ([`start_index`]) and goes up and down from
/// it. While the terms still rise (r ≥ 1 going up, 1/r ≥ 1 going down: m0 was on the other
/// side of the peak) every term is taken; past the peak the ratios fall monotonically and the
/// geometric bounds apply. So the terms taken, and the error bound, are those of a walk from
/// the exact peak, without searching for it.
pub fn sum(ln_g: f64, e: f64, ln_scale: f64, abs: f64) -> Sum {
    sum_with_g(ln_g, ln_g.exp(), e, ln_scale, abs)
}

/// [`sum`] for a caller that has g = e^{ln g} at hand (g may underflow to 0 where ln g is
/// finite: the sum is then 0 or, scaled, carried by ln g).
pub fn sum_with_g(ln_g: f64, g: f64, e: f64, ln_scale: f64, abs: f64) -> Sum {
    if !(ln_g > f64::NEG_INFINITY && ln_g.is_finite() && e >= 0.0 && e.is_finite()) {
        return Sum::ZERO;
    }
    // Below the peak the walk multiplies by 1/g: where that overflows (grazing angles, g
    // underflowing) start at m = 1 and walk up only. A peak above 1 there means E > 2·(−ln g)
    // and every term is below e^{−E/m}·g ≈ e^{−1380}: the result is 0 either way.
    let m0 = if g > 1e-300 { start_index(ln_g, e) } else { 1 };
    sum_from(m0, ln_g, g, e, ln_scale, abs)
}

/// [`sum`] walking from the term m0 (any index not far from the peak: the terms between it
/// and the peak are taken, relative to t_{m0}).
fn sum_from(m0: usize, ln_g: f64, g: f64, e: f64, ln_scale: f64, abs: f64) -> Sum {
    let tables = &*TABLES;
    let ln_t0 = tables.ln_term(m0, ln_g, g, e);
    if !(ln_t0 - ln_scale > -1000.0) {
        return Sum::ZERO; // the peak is within a few terms of m0: far below −800 too
    }
    // t_{m0}·e^{−ln_scale}, and the absolute tolerance in units of the start term, halved
    // per side. Where it underflows (Q below ~1e-323 even at the peak, a few terms away)
    // the result is 0.
    let scale = (ln_t0 - ln_scale).exp();
    if scale == 0.0 {
        return Sum::ZERO;
    }
    let half_abs = 0.5 * abs / scale;
    let (mut first_up, mut first_down) = ([0.0; FIRST], [0.0; FIRST]);
    tables.ratios(&mut first_up, m0 as isize, true, (g, e));
    tables.ratios(&mut first_down, m0 as isize - FIRST as isize, false, (g, e));
    let start = Walk {
        total: 1.0,
        terms: 1,
        max: 1.0,
        max_at: m0,
    };
    let up = walk_up(tables, &first_up, m0, (g, e), half_abs, start);
    let total = Walk {
        max: 1.0,
        max_at: m0,
        ..up
    };
    let down = walk_down(tables, &first_down, m0, (g, e), half_abs, total);
    let peak = if up.max >= down.max {
        up.max_at
    } else {
        down.max_at
    };
    Sum {
        ln_start: ln_t0,
        relative: down.total,
        q: scale * down.total,
        peak: peak as f64,
        terms: down.terms,
    }
}

/// Terms above m0: while r ≥ 1 each is taken; then ratios below 1 and falling, so what is
/// left after t is at most t·r/(1 − r): stop once that is within the allowed error.
fn walk_up(
    tables: &Tables,
    first: &[f64; FIRST],
    m0: usize,
    (g, e): (f64, f64),
    half_abs: f64,
    mut w: Walk,
) -> Walk {
    let (mut m, mut t) = (m0, 1.0);
    let mut refill = [0.0; BATCH];
    let mut block: &[f64] = first;
    'walk: while w.terms < MAX_TERMS {
        for &r in block {
            let x = w.allowed(half_abs);
            if w.terms >= MAX_TERMS || (r < 1.0 && t * r <= x * (1.0 - r)) {
                break 'walk;
            }
            t *= r;
            m += 1;
            w.take(t, m, r >= 1.0);
        }
        tables.ratios(&mut refill, m as isize, true, (g, e));
        block = &refill;
    }
    w
}

/// Terms below m0: while 1/r ≥ 1 each is taken; then q = 1/r_{m−1} below 1 and falling
/// further down, and what is left is at most min((m − 1)·t·q, t·q/(1 − q)).
fn walk_down(
    tables: &Tables,
    first: &[f64; FIRST],
    m0: usize,
    (g, e): (f64, f64),
    half_abs: f64,
    mut w: Walk,
) -> Walk {
    let (mut m, mut t) = (m0, 1.0);
    // q for m − 1, m − 2, …: each block ends at m − 1 and is read backwards.
    let mut refill = [0.0; BATCH];
    let mut block: &[f64] = first;
    'walk: while m > 1 && w.terms < MAX_TERMS {
        for &q in block.iter().rev() {
            let next = t * q;
            let x = w.allowed(half_abs);
            let small = (m - 1) as f64 * next <= x || next <= x * (1.0 - q);
            if m <= 1 || w.terms >= MAX_TERMS || (q < 1.0 && small) {
                break 'walk;
            }
            t = next;
            m -= 1;
            w.take(t, m, q >= 1.0);
        }
        tables.ratios(&mut refill, m as isize - BATCH as isize, false, (g, e));
        block = &refill;
    }
    w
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

    #[test]
    fn the_sum_does_not_depend_on_where_the_walk_starts() {
        for (g, e) in [(20.0f64, 10.0), (5.0, 400.0), (300.0, 3000.0), (0.5, 2.0)] {
            let b = brute(g, e);
            let at_peak = sum(g.ln(), e, 0.0, 0.0);
            let m = at_peak.peak as usize;
            for m0 in [
                m.saturating_sub(12).max(1),
                m.saturating_sub(3).max(1),
                m + 3,
                m + 12,
            ] {
                let s = sum_from(m0, g.ln(), g, e, 0.0, 0.0);
                let rel = (s.value() / b - 1.0).abs();
                assert!(rel <= TOLERANCE + 1e-12, "g {g} E {e} m0 {m0}: {rel:e}");
                assert_eq!(s.peak, at_peak.peak, "g {g} E {e} m0 {m0}");
                // The same stopping rules past the peak; a start in a tail judges that tail
                // against a smaller partial sum, so it may take a few more of its terms.
                let (t, t_peak) = (s.terms, at_peak.terms);
                assert!(
                    t + 2 >= t_peak && t <= t_peak + m.abs_diff(m0),
                    "{g} {e} {m0}: {t} {t_peak}"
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
                let m0 = start_index(g.ln(), e) as f64;
                let s = sum(g.ln(), e, 0.0, 0.0);
                if s.terms == 0 {
                    continue; // below 1e-348: no walk
                }
                let peak = s.peak;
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
    fn the_peak_is_the_largest_term() {
        for (g, e) in [
            (0.3, 0.0),
            (5.0, 0.0),
            (5.0, 400.0),
            (30.0, 2.0),
            (1e4, 1e5),
        ] {
            let m = sum(f64::ln(g), e, 0.0, 0.0).peak;
            let at = |k: f64| ln_term(k, f64::ln(g), g, e);
            assert!(at(m) >= at(m + 1.0), "g {g} E {e} m* {m}");
            if m > 1.0 {
                assert!(at(m) >= at(m - 1.0), "g {g} E {e} m* {m}");
            }
        }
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
