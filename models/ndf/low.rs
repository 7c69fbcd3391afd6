//! Low et al.'s microfacet distribution (Low, Kronander, Ynnerman, Unger 2012, "BRDF Models
//! for Accurate and Efficient Rendering of Glossy Surfaces", ACM TOG 31(1), eq. 15):
//!
//! S(m) = (1 + B (1 − m.z))^(−C).
//!
//! It is not normalised (the amplitude A lives in the model) and has no Smith masking of its
//! own (G1 ≡ 1; Low et al. use the V-groove term). Sampling draws cosθ from the density
//! ∝ S over the hemisphere: with w = 1 + B(1 − cosθ) ∈ [1, 1 + B] and
//! I = ∫₁^{1+B} w^(−C) dw = ((1 + B)^(1−C) − 1)/(1 − C) (ln(1 + B) for C = 1), w solves
//! ∫₁^w t^(−C) dt = ξ0 I; φ = 2πξ1. pdf = S(m) B/(2π I), a solid-angle density without a
//! cosθ factor (B/I → 1 and pdf → 1/(2π) as B → 0). All of it is evaluated with expm1/ln1p
//! so that small B, C near 1 and huge B, C stay accurate and finite.
//!
//! Parameters: B ≥ 0 and C ≥ 0.

use super::{density_or_zero, powf_safe_of, Distribution, Ndf};
use crate::math::{DVec3, Real, V3};
use std::f64::consts::PI;

/// Low et al.'s distribution over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Low<T = f64> {
    pub b: T,
    pub c: T,
    /// ln(1 + B).
    ln1p_b: T,
    /// (1 + B)^(1−C) − 1 = expm1((1 − C) ln(1 + B)).
    e: T,
    /// B / I: the pdf is S · ratio / (2π).
    ratio: T,
}

impl<T: Real> Low<T> {
    pub fn new(b: T, c: T) -> Self {
        let ln1p_b = b.ln_1p();
        let delta = T::from(1.0) - c;
        let e = (delta * ln1p_b).exp_m1();
        // I = e/δ → ln(1 + B) as δ → 0, a removable singularity: there the value is ln(1 + B)
        // and the derivative that of its series ln(1 + B) + δ ln²(1 + B)/2 (δ = 0 leaves the
        // value's bits alone), so that d/dC is right at C = 1 itself.
        let at_one = ln1p_b + delta * (ln1p_b * ln1p_b * 0.5);
        let i = T::select(delta.eq(0.0), at_one, e / delta);
        let r = b / i;
        let usable = b.gt(0.0) & i.gt(0.0) & r.is_finite();
        Low {
            b,
            c,
            ln1p_b,
            e,
            ratio: T::select(usable, r, T::from(1.0)),
        }
    }
}

impl Low {
    /// 1 − cosθ for the sample ξ0 (in [0, 1]).
    fn one_minus_cos(&self, u0: f64) -> f64 {
        if self.b <= 0.0 {
            return u0;
        }
        let delta = 1.0 - self.c;
        // ln w = ln(1 + ξ0 (w_max^δ − 1))/δ, or ξ0 ln(1 + B) for δ = 0.
        let ln_w = if delta == 0.0 {
            u0 * self.ln1p_b
        } else {
            (u0 * self.e).ln_1p() / delta
        };
        let t = ln_w.exp_m1() / self.b;
        if t.is_nan() {
            1.0
        } else {
            t.clamp(0.0, 1.0)
        }
    }
}

impl<T: Real> Distribution<T> for Low<T> {
    #[inline(always)]
    fn d_of(&self, m: V3<T>) -> T {
        let s = powf_safe_of(self.b * (T::from(1.0) - m.z) + 1.0, -self.c);
        T::select(m.z.le(0.0), T::from(0.0), s)
    }

    #[inline(always)]
    fn g1_of(&self, v: V3<T>, m: V3<T>) -> T {
        let zero = v.z.le(0.0) | v.dot(m).le(0.0);
        T::select(zero, T::from(0.0), T::from(1.0))
    }

    #[inline(always)]
    fn pdf_of(&self, _wo: V3<T>, m: V3<T>) -> T {
        let p = density_or_zero(self.d_of(m) * self.ratio / (2.0 * PI));
        T::select(m.z.le(0.0), T::from(0.0), p)
    }
}

impl Ndf for Low {
    fn sample(&self, _wo: DVec3, u: [f64; 2]) -> DVec3 {
        if !crate::prelude::valid_u(u) {
            return DVec3::ZERO;
        }
        let t = self.one_minus_cos(u[0]);
        let cos_t = 1.0 - t;
        let sin_t = (t * (2.0 - t)).max(0.0).sqrt();
        let (sp, cp) = (2.0 * PI * u[1]).sin_cos();
        DVec3::new(cp * sin_t, sp * sin_t, cos_t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing as checks;

    #[test]
    fn pdf_integrates_to_one_over_the_hemisphere() {
        for (b, c) in [
            (1.0, 1.0),
            (20.0, 2.0),
            (0.5, 0.3),
            (1e-9, 3.0),
            (5.0, 1.0 + 1e-10),
        ] {
            let l = Low::new(b, c);
            let s = checks::integrate(|m| l.pdf(DVec3::Z, m), PI / 2.0, 4000, 100);
            assert!((s - 1.0).abs() < 1e-3, "B = {b}, C = {c}: {s}");
        }
    }

    #[test]
    fn pdf_normalisation_matches_the_closed_form() {
        // K = (C − 1)/(1 − (1 + B)^(1−C)) and 1/ln(1 + B) for C = 1 (the Low NDF's pdf constant).
        for (b, c) in [(1.0f64, 1.0f64), (20.0, 2.0), (0.76831, 1.38386)] {
            let k = if c == 1.0 {
                1.0 / (1.0 + b).ln()
            } else {
                (c - 1.0) / (1.0 - (1.0 + b).powf(1.0 - c))
            };
            let l = Low::new(b, c);
            assert!((l.ratio / (b * k) - 1.0).abs() < 1e-12, "{b} {c}");
        }
    }

    #[test]
    fn the_normalisation_has_its_derivative_at_c_one() {
        // I = ((1 + B)^(1−C) − 1)/(1 − C) is smooth through C = 1, where the value takes the
        // limit ln(1 + B): its derivative there must be the series' one, not 0.
        use crate::math::dual::Dual;
        for b in [0.5, 20.0, 3000.0] {
            let at = |c: f64| Low::new(b, c).ratio;
            let h = 1e-3;
            let c = |h: f64| (at(1.0 + h) - at(1.0 - h)) / (2.0 * h);
            let numeric = (4.0 * c(h / 2.0) - c(h)) / 3.0;
            let dual = Low::new(Dual::<1>::from(b), Dual::variable(1.0, 0));
            assert_eq!(dual.ratio.v, at(1.0));
            let err = (dual.ratio.d[0] - numeric).abs() / numeric.abs();
            assert!(err < 1e-7, "B = {b}: {} vs {numeric}", dual.ratio.d[0]);
        }
    }

    #[test]
    fn samples_follow_the_pdf() {
        for (k, (b, c)) in [(1.0, 1.0), (20.0, 2.0), (3.0, 0.4), (1e-6, 1.0)]
            .into_iter()
            .enumerate()
        {
            let r = checks::ndf_chi2(&Low::new(b, c), DVec3::Z, 200_000, 300 + k as u64);
            assert!(r.passes(), "B = {b}, C = {c}: {r:?}");
        }
        // Planted defect: a pdf with the cosθ factor of a true NDF must be rejected.
        let l = Low::new(20.0, 2.0);
        let norm = checks::integrate(|m| l.d(m) * m.z, PI / 2.0, 4000, 100);
        let r = checks::chi2(
            |u| Some(l.sample(DVec3::Z, u)),
            |m| l.d(m) * m.z.max(0.0) / norm,
            200_000,
            5,
        );
        assert!(!r.passes(), "{r:?}");
    }

    #[test]
    fn extreme_parameters_stay_finite() {
        let big = f32::MAX as f64;
        for (b, c) in [
            (0.0, 0.0),
            (big, big),
            (big, 0.0),
            (0.0, big),
            (218716.6, 1.09),
        ] {
            let l = Low::new(b, c);
            for u in [[0.0, 0.0], [1.0, 1.0], [0.5, 0.25], [1e-12, 0.0]] {
                let m = l.sample(DVec3::Z, u);
                assert!(
                    m.is_finite() && (m.length() - 1.0).abs() < 1e-9,
                    "{b} {c} {u:?}"
                );
                let p = l.pdf(DVec3::Z, m);
                assert!(p.is_finite() && p >= 0.0, "{b} {c} {u:?}: {p}");
            }
        }
    }
}
