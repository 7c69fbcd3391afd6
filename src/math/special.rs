//! Special functions that the models and checks need.

/// Complementary error function: fdlibm's rational approximations (the `libm` crate, a port
/// of musl's), whose documented error is below 1 ulp over the whole range. It is in the inner
/// loops of the Beckmann and He samplers and pdfs.
#[inline]
pub fn erfc(x: f64) -> f64 {
    libm::erfc(x)
}

/// Error function (fdlibm's, as [`erfc`]).
#[inline]
pub fn erf(x: f64) -> f64 {
    libm::erf(x)
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9; ~1e-15 relative).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Γ(x) for x > 0.
pub fn gamma(x: f64) -> f64 {
    ln_gamma(x).exp()
}

/// ψ(x) = d ln Γ(x)/dx for x > 0 (and its reflection below ½): shifted to x ≥ 10 by
/// ψ(x) = ψ(x + 1) − 1/x, then the asymptotic series to x⁻¹⁰ (its truncation is below 1e-14
/// there; with the rounding of the shift, ψ is within 1e-13).
/// ψ(x) = d ln Γ(x)/dx: the derivative that `special_of::SpecialOf::ln_gamma_of` carries.
pub fn digamma(x: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if x < 0.5 {
        return digamma(1.0 - x) - pi / (pi * x).tan();
    }
    let (mut x, mut shift) = (x, 0.0);
    while x < 10.0 {
        shift += 1.0 / x;
        x += 1.0;
    }
    let r = 1.0 / (x * x);
    let tail =
        r * (1.0 / 12.0 - r * (1.0 / 120.0 - r * (1.0 / 252.0 - r * (1.0 / 240.0 - r / 132.0))));
    x.ln() - 0.5 / x - tail - shift
}

// The regularised incomplete gamma functions P(a, x) = γ(a, x) / Γ(a), Q(a, x) = 1 − P(a, x)
// and the inverse x = Q⁻¹(a, q), used by the EPD sampler (Holzschuch & Pacanowski 2017,
// eqs. 49–50) and by the chi-square survival function of the checks.
//
// P and Q: the power series of P for x < a + 1 and Legendre's continued fraction of Q
// (Lentz's method) otherwise, with the prefactor xᵃ e⁻ˣ / Γ(a) in log space (Press et al.,
// "Numerical Recipes", 3rd ed., §6.2). The inverse: an initial guess (Wilson–Hilferty for
// a > 1, the small-a power law otherwise; Numerical Recipes §6.2.1), then Newton steps on
// whichever of P or Q is the smaller tail (Newton on its logarithm), so both tails keep
// their relative accuracy.

/// ln(xᵃ e⁻ˣ / Γ(a)).
#[inline]
fn ln_prefactor(a: f64, x: f64) -> f64 {
    a * x.ln() - x - ln_gamma(a)
}

/// ln P(a, x) by its series, x < a + 1.
fn p_series(a: f64, x: f64) -> f64 {
    let mut ap = a;
    let mut del = 1.0 / a;
    let mut sum = del;
    for _ in 0..1_000_000 {
        ap += 1.0;
        del *= x / ap;
        sum += del;
        if del.abs() < sum.abs() * 1e-16 {
            break;
        }
    }
    sum.ln() + ln_prefactor(a, x)
}

/// ln Q(a, x) by its continued fraction, x ≥ a + 1.
fn q_fraction(a: f64, x: f64) -> f64 {
    let tiny = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..1_000_000 {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < tiny {
            d = tiny;
        }
        c = b + an / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h.ln() + ln_prefactor(a, x)
}

/// (ln P(a, x), ln Q(a, x)) for a > 0, x ≥ 0 (no underflow in either tail);
/// NaN for a NaN argument or a ≤ 0.
pub fn ln_gamma_pq(a: f64, x: f64) -> (f64, f64) {
    if x.is_nan() || a.is_nan() || a <= 0.0 {
        return (f64::NAN, f64::NAN);
    }
    if x <= 0.0 {
        return (f64::NEG_INFINITY, 0.0);
    }
    if !x.is_finite() {
        return (0.0, f64::NEG_INFINITY);
    }
    if x < a + 1.0 {
        let lp = p_series(a, x).min(0.0);
        (lp, (-lp.exp()).ln_1p())
    } else {
        let lq = q_fraction(a, x).min(0.0);
        ((-lq.exp()).ln_1p(), lq)
    }
}

/// (P(a, x), Q(a, x)) for a > 0, x ≥ 0.
pub fn gamma_pq(a: f64, x: f64) -> (f64, f64) {
    let (lp, lq) = ln_gamma_pq(a, x);
    (lp.exp(), lq.exp())
}

/// The regularised upper incomplete gamma function Q(a, x).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    gamma_pq(a, x).1
}

/// The regularised lower incomplete gamma function P(a, x).
pub fn gamma_p(a: f64, x: f64) -> f64 {
    gamma_pq(a, x).0
}

/// x ≥ 0 with Q(a, x) = q, for a > 0 and q ∈ [0, 1] (Q⁻¹(a, 1) = 0, Q⁻¹(a, 0) = ∞).
pub fn gamma_q_inv(a: f64, q: f64) -> f64 {
    if a.is_nan() || a <= 0.0 || q >= 1.0 {
        return 0.0;
    }
    if q <= 0.0 {
        return f64::INFINITY;
    }
    let p = 1.0 - q;
    // Iterate on the smaller tail.
    let lower = p < q;
    let target = if lower { p } else { q };
    let lga = ln_gamma(a);
    let a1 = a - 1.0;
    // Initial guess.
    let mut x = if a > 1.0 {
        let pp = if p < 0.5 { p } else { q };
        let t = (-2.0 * pp.ln()).sqrt();
        let mut z = (2.30753 + t * 0.27061) / (1.0 + t * (0.99229 + t * 0.04481)) - t;
        if p < 0.5 {
            z = -z;
        }
        (a * (1.0 - 1.0 / (9.0 * a) - z / (3.0 * a.sqrt())).powi(3)).max(1e-3)
    } else {
        let t = 1.0 - a * (0.253 + a * 0.12);
        if p < t {
            (p / t).powf(1.0 / a)
        } else {
            1.0 - (q / (1.0 - t)).ln()
        }
    };
    if !(x > 0.0 && x.is_finite()) {
        x = a.max(1e-3);
    }
    let ln_target = target.ln();
    for _ in 0..200 {
        let (lp, lq) = ln_gamma_pq(a, x);
        let ln_tail = if lower { lp } else { lq };
        // d P / dx = x^(a−1) e^(−x) / Γ(a)
        let ln_dens = a1 * x.ln() - x - lga;
        if !ln_tail.is_finite() || !ln_dens.is_finite() {
            break;
        }
        // Newton on ln(tail) − ln(target): the tails' logarithms are close to linear far
        // out, so this converges from a rough guess even for q ~ 1e-300.
        let g = ln_tail - ln_target;
        let dg = (ln_dens - ln_tail).exp() * if lower { 1.0 } else { -1.0 };
        if dg == 0.0 || !dg.is_finite() {
            break;
        }
        let mut nx = x - g / dg;
        if nx <= 0.0 {
            nx = 0.5 * x;
        }
        let done = (nx - x).abs() <= 1e-14 * nx.max(1e-300);
        x = nx;
        if done {
            break;
        }
    }
    x
}

#[cfg(test)]
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;

    #[test]
    fn erf_matches_known_values() {
        let cases = [
            (0.0, 0.0),
            (0.5, 0.520_499_877_813_046_5),
            (1.0, 0.842_700_792_949_714_9),
            (2.5, 0.999_593_047_982_555),
            (-1.0, -0.842_700_792_949_714_9),
        ];
        for (x, e) in cases {
            assert!((erf(x) - e).abs() < 1e-14, "erf({x})");
        }
        assert!((erfc(3.0) - 2.209_049_699_858_544e-5).abs() < 1e-18);
        assert!((erfc(6.0) / 2.151_973_671_249_891_3e-17 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn gamma_matches_factorials() {
        assert!((gamma(5.0) - 24.0).abs() < 1e-12);
        assert!((gamma(0.5) - std::f64::consts::PI.sqrt()).abs() < 1e-13);
        assert!((ln_gamma(100.0) - 359.134_205_369_575_4).abs() < 1e-10);
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    #[test]
    fn incomplete_gamma_matches_reference_values() {
        // (a, x, P(a, x), Q(a, x)) computed with mpmath at 30 digits.
        let cases = [
            (
                1.0,
                0.01,
                0.009_950_166_250_831_946_6,
                0.990_049_833_749_168_05,
            ),
            (0.5, 3.0, 0.985_694_121_564_570_36, 0.014_305_878_435_429_64),
            (
                2.0,
                0.01,
                4.966_791_334_026_589_2e-5,
                0.999_950_332_086_659_73,
            ),
            (
                2.0,
                40.0,
                0.999_999_999_999_999_83,
                1.741_825_244_669_551_5e-16,
            ),
            (
                50.0,
                67.9,
                0.989_989_642_385_653_26,
                0.010_010_357_614_346_739,
            ),
            (50.0, 200.0, 1.0, 1.692_797_995_885_708_8e-37),
            (
                7.5,
                2.0,
                0.002_262_655_847_083_079_3,
                0.997_737_344_152_916_92,
            ),
            (0.25, 9.0, 0.999_993_912_440_378_6, 6.087_559_621_403_343e-6),
        ];
        for (a, x, p, q) in cases {
            assert!(
                close(gamma_p(a, x), p, 1e-12),
                "P({a}, {x}) = {}",
                gamma_p(a, x)
            );
            assert!(
                close(gamma_q(a, x), q, 1e-11),
                "Q({a}, {x}) = {}",
                gamma_q(a, x)
            );
        }
        assert_eq!(gamma_q(3.0, 0.0), 1.0);
        assert_eq!(gamma_p(3.0, 0.0), 0.0);
        assert!(gamma_p(0.0, 1.0).is_nan() && gamma_q(-1.0, 1.0).is_nan());
        assert!(gamma_p(1.0, f64::NAN).is_nan() && gamma_q(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn incomplete_gamma_closed_forms() {
        // Q(1, x) = e^(−x); Q(½, x) = erfc(√x); Q(3, x) = e^(−x)(1 + x + x²/2).
        for &x in &[1e-6, 0.01, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 40.0, 100.0] {
            assert!(
                (gamma_q(1.0, x) / (-x).exp() - 1.0).abs() < 1e-13,
                "Q(1, {x})"
            );
            assert!(
                (gamma_q(0.5, x) / erfc(x.sqrt()) - 1.0).abs() < 1e-12,
                "Q(0.5, {x})"
            );
            let q3 = (-x).exp() * (1.0 + x + 0.5 * x * x);
            assert!((gamma_q(3.0, x) / q3 - 1.0).abs() < 1e-12, "Q(3, {x})");
        }
    }

    #[test]
    fn inverse_incomplete_gamma_matches_closed_forms_and_round_trips() {
        for &q in &[1e-300, 1e-30, 1e-8, 0.01, 0.3, 0.5, 0.7, 0.99, 1.0 - 1e-9] {
            let x = gamma_q_inv(1.0, q);
            assert!((x / -q.ln() - 1.0).abs() < 1e-10, "Q⁻¹(1, {q}) = {x}");
            for &a in &[0.2, 0.5, 0.9, 1.7, 5.0, 20.0, 300.0, 1e4] {
                let x = gamma_q_inv(a, q);
                let (p, qq) = gamma_pq(a, x);
                let ok = if q < 0.5 {
                    (qq / q - 1.0).abs() < 1e-9
                } else {
                    ((1.0 - q) == 0.0 && p < 1e-15) || (p / (1.0 - q) - 1.0).abs() < 1e-7
                };
                assert!(ok, "a = {a}, q = {q}: x = {x}, Q = {qq}");
            }
        }
        assert_eq!(gamma_q_inv(2.0, 1.0), 0.0);
        assert!(gamma_q_inv(2.0, 0.0).is_infinite());
    }

    #[test]
    fn digamma_is_the_derivative_of_ln_gamma() {
        use crate::math::dual::Dual;
        use crate::math::special_of::SpecialOf;
        for x in [0.2, 0.5, 0.9, 1.0, 2.5, 7.3, 12.0, 40.0] {
            let h = 1e-3 * x;
            let c = |h: f64| (ln_gamma(x + h) - ln_gamma(x - h)) / (2.0 * h);
            let want = (4.0 * c(h / 2.0) - c(h)) / 3.0;
            let got = Dual::<1>::variable(x, 0).ln_gamma_of();
            assert_eq!(got.v.to_bits(), ln_gamma(x).to_bits());
            assert!(
                (got.d[0] - want).abs() <= 1e-9 * want.abs().max(1.0),
                "ψ({x}) = {} vs {want}",
                got.d[0]
            );
        }
        // ψ(1) = −γ.
        assert!((digamma(1.0) + 0.577_215_664_901_532_9).abs() < 1e-13);
    }
}
