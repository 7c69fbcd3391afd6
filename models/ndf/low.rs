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

use super::{density_or_zero, Distribution, Ndf};
use crate::math::V3;
use crate::math::{powf_safe, DVec3};
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Low {
    pub b: f64,
    pub c: f64,
    /// ln(1 + B).
    ln1p_b: f64,
    /// (1 + B)^(1−C) − 1 = expm1((1 − C) ln(1 + B)).
    e: f64,
    /// B / I: the pdf is S · ratio / (2π).
    ratio: f64,
}

impl Low {
    pub fn new(b: f64, c: f64) -> Self {
        let ln1p_b = b.ln_1p();
        let delta = 1.0 - c;
        let e = (delta * ln1p_b).exp_m1();
        let i = if delta == 0.0 { ln1p_b } else { e / delta };
        let ratio = if b > 0.0 && i > 0.0 && (b / i).is_finite() {
            b / i
        } else {
            1.0
        };
        Low {
            b,
            c,
            ln1p_b,
            e,
            ratio,
        }
    }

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

impl Distribution<f64> for Low {
    fn d_of(&self, m: V3<f64>) -> f64 {
        let m = DVec3::from(m);
        if m.z <= 0.0 {
            return 0.0;
        }
        powf_safe(1.0 + self.b * (1.0 - m.z), -self.c)
    }

    fn g1_of(&self, v: V3<f64>, m: V3<f64>) -> f64 {
        let v = DVec3::from(v);
        let m = DVec3::from(m);
        if v.z <= 0.0 || v.dot(m) <= 0.0 {
            0.0
        } else {
            1.0
        }
    }

    fn pdf_of(&self, _wo: V3<f64>, m: V3<f64>) -> f64 {
        let m = DVec3::from(m);
        if m.z <= 0.0 {
            return 0.0;
        }
        density_or_zero(self.d(m) * self.ratio / (2.0 * PI))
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
