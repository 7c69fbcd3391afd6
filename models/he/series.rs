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
//! starts at the peak (computed in log space, so it neither overflows for large g nor
//! underflows for large E) and walks outwards; each side stops once the geometric bound on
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
//! The result is returned as (ln t*, T/t*), so that callers can divide by v_z² (g ∝ v_z²)
//! in log space near grazing angles where g underflows.

use crate::math::special::ln_gamma;
use crate::math::EPS;

/// Relative accuracy of every channel's sum: BBM's eps, as a relative bound.
pub const TOLERANCE: f64 = EPS;

/// Most terms one sum may take (a bound on the work for absurd g; the He models switch to the
/// rough approximation long before: 11√g terms are needed, about 3500 at g = 10⁵).
pub const MAX_TERMS: usize = 8192;

/// Largest peak index searched (far beyond any g the He models sum the series for).
const PEAK_LIMIT: f64 = 1e15;

/// A summed series: T = e^{ln_peak} · relative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sum {
    /// ln t*, the logarithm of the largest term (−∞ when the sum is 0).
    pub ln_peak: f64,
    /// T/t* (≥ 1).
    pub relative: f64,
    /// The index m* of the largest term.
    pub peak: f64,
    /// Terms summed.
    pub terms: usize,
}

impl Sum {
    const ZERO: Sum = Sum {
        ln_peak: f64::NEG_INFINITY,
        relative: 0.0,
        peak: 1.0,
        terms: 0,
    };

    /// T.
    pub fn value(&self) -> f64 {
        self.ln_peak.exp() * self.relative
    }

    /// T·e^{−ln_scale} (e.g. T/v_z² with ln_scale = ln v_z²), without overflow or underflow of
    /// T itself.
    pub fn scaled(&self, ln_scale: f64) -> f64 {
        (self.ln_peak - ln_scale).exp() * self.relative
    }
}

/// ln r_m = ln(t_{m+1}/t_m).
#[inline]
fn ln_ratio(m: f64, ln_g: f64, e: f64) -> f64 {
    ln_g + m.ln() - 2.0 * (m + 1.0).ln() + e / (m * (m + 1.0))
}

/// r_m in linear space (one exp, no logarithm: the summing loops' cost), for g = e^{ln g}.
#[inline]
fn ratio(m: f64, g: f64, e: f64) -> f64 {
    let m1 = m + 1.0;
    g * m / (m1 * m1) * (e / (m * m1)).exp()
}

/// ln t_m.
#[inline]
fn ln_term(m: f64, ln_g: f64, g: f64, e: f64) -> f64 {
    m * ln_g - g - ln_gamma(m + 1.0) - m.ln() - e / m
}

/// The index of the largest term: the smallest m ≥ 1 with r_m < 1 (ln r_m falls with m).
fn peak(ln_g: f64, e: f64) -> f64 {
    let past = |m: f64| ln_ratio(m, ln_g, e) < 0.0;
    if past(1.0) {
        return 1.0;
    }
    // A guess: for large m, ln r_m ≈ ln g − ln m + E/m², so a few Newton steps on x = ln m
    // for x − E e^{−2x} = ln g (concave and increasing in x: the iterates rise towards the
    // root).
    // Start at the larger of the two regimes' roots: x = ln g (E small) and, for E e^{−2x}
    // dominant, x = ½ ln(E/(x − ln g)) once (a point left of or near the root).
    let half_ln_e = 0.5 * e.max(1.0).ln();
    let mut x = ln_g
        .max(half_ln_e - 0.5 * (half_ln_e - ln_g).max(1.0).ln())
        .max(0.0);
    for _ in 0..3 {
        let w = e * (-2.0 * x).exp();
        let f = x - w - ln_g;
        if f >= 0.0 {
            break;
        }
        x -= f / (1.0 + 2.0 * w);
    }
    let guess = x.exp().round().clamp(2.0, PEAK_LIMIT);
    // Gallop from the guess to a bracket (lo not past the peak, hi past it), then bisect.
    let (mut lo, mut hi);
    let mut step = 1.0;
    if past(guess) {
        hi = guess;
        lo = (guess - step).max(1.0);
        while past(lo) {
            hi = lo;
            step *= 2.0;
            lo = (guess - step).max(1.0);
        }
    } else {
        lo = guess;
        hi = (guess + step).min(PEAK_LIMIT);
        while !past(hi) && hi < PEAK_LIMIT {
            lo = hi;
            step *= 2.0;
            hi = (guess + step).min(PEAK_LIMIT);
        }
    }
    while hi - lo > 1.0 {
        let mid = (0.5 * (lo + hi)).floor();
        if past(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// T = Σ_{m≥1} gᵐ/(m!·m)·e^{−g−E/m} for g = e^{ln_g}, such that the quantity the caller
/// needs, Q = T·e^{−ln_scale}, is within max([`TOLERANCE`]·Q, `abs`) of the full series (or
/// truncated at [`MAX_TERMS`] terms around the peak). `abs` = 0 asks for the relative accuracy
/// alone; Q below ~1e-348 is returned as 0.
pub fn sum(ln_g: f64, e: f64, ln_scale: f64, abs: f64) -> Sum {
    let g = ln_g.exp();
    if !(ln_g > f64::NEG_INFINITY && ln_g.is_finite() && e >= 0.0 && e.is_finite()) {
        return Sum::ZERO;
    }
    let m_star = peak(ln_g, e);
    let ln_peak = ln_term(m_star, ln_g, g, e);
    if !(ln_peak - ln_scale > -800.0) {
        return Sum::ZERO;
    }
    // The absolute tolerance in units of the peak term, halved per side.
    let half_abs = 0.5 * abs * (ln_scale - ln_peak).exp();
    let half = 0.5 * TOLERANCE;
    let mut total = 1.0;
    let mut terms = 1;
    // Above the peak: ratios below 1 and falling.
    let (mut m, mut t) = (m_star, 1.0);
    while terms < MAX_TERMS {
        let r = ratio(m, g, e);
        if t * r <= (half * total).max(half_abs) * (1.0 - r) {
            break;
        }
        t *= r;
        m += 1.0;
        total += t;
        terms += 1;
    }
    // Below the peak: ratios 1/r_{m−1} below 1 and falling further down.
    let (mut m, mut t) = (m_star, 1.0);
    while m > 1.0 && terms < MAX_TERMS {
        let q = 1.0 / ratio(m - 1.0, g, e);
        let left = (m - 1.0) * t * q; // at most m − 1 terms, each below t·q
        if left.min(t * q / (1.0 - q)) <= (half * total).max(half_abs) {
            break;
        }
        t *= q;
        m -= 1.0;
        total += t;
        terms += 1;
    }
    Sum {
        ln_peak,
        relative: total,
        peak: m_star,
        terms,
    }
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
