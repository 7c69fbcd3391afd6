//! Phong microfacet distribution (Walter, Marschner, Li, Torrance 2007, "Microfacet Models for
//! Refraction through Rough Surfaces", EGSR, eqs. 30–32).
//!
//! D(m) = (n + 2)/(2π) cosⁿθ_m, sampled as cosθ = ξ0^(1/(n+2)), φ = 2πξ1 (ξ0 and ξ1 swap
//! roles relative to the other NDFs, as in BBM); pdf = D(m) m.z.
//! G1 is Walter's rational approximation of the Beckmann Smith term with
//! a = √(n/2 + 1)/tanθ_v: G1 = (3.535a + 2.181a²)/(1 + 2.276a + 2.577a²) for a < 1.6, else 1.
//!
//! Parameter: the sharpness n ≥ 0.

use super::{Distribution, Ndf};
use crate::math::V3;
use crate::math::{powf_safe, safe_sqrt, spherical, DVec3};
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phong {
    /// Sharpness n (the exponent of cos θ_m).
    pub sharpness: f64,
}

impl Phong {
    pub fn new(sharpness: f64) -> Self {
        Phong { sharpness }
    }
}

/// Walter et al.'s rational fit of the Beckmann Smith G1 as a function of a = 1/(α tanθ).
#[inline]
pub fn rational_g1(a: f64) -> f64 {
    if a < 1.6 {
        (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    } else {
        1.0
    }
}

impl Distribution<f64> for Phong {
    fn d_of(&self, m: V3<f64>) -> f64 {
        let m = DVec3::from(m);
        if m.z <= 0.0 {
            return 0.0;
        }
        let n = self.sharpness;
        (n + 2.0) / (2.0 * PI) * powf_safe(m.z, n)
    }

    fn g1_of(&self, v: V3<f64>, m: V3<f64>) -> f64 {
        let v = DVec3::from(v);
        let m = DVec3::from(m);
        if v.z <= 0.0 || v.dot(m) <= 0.0 {
            return 0.0;
        }
        // tan θ = 0 at the normal gives a = ∞ and G1 = 1.
        let a = (0.5 * self.sharpness + 1.0).sqrt() / spherical::tan_theta(v);
        rational_g1(a)
    }

    fn pdf_of(&self, _wo: V3<f64>, m: V3<f64>) -> f64 {
        let m = DVec3::from(m);
        if m.z <= 0.0 {
            return 0.0;
        }
        let p = self.d(m) * m.z;
        if p > 0.0 {
            p
        } else {
            0.0
        }
    }
}

impl Ndf for Phong {
    fn sample(&self, _wo: DVec3, u: [f64; 2]) -> DVec3 {
        if !crate::prelude::valid_u(u) {
            return DVec3::ZERO;
        }
        let cos_t = u[0].powf(1.0 / (self.sharpness + 2.0));
        let sin_t = safe_sqrt(1.0 - cos_t * cos_t);
        let (sp, cp) = (2.0 * PI * u[1]).sin_cos();
        DVec3::new(cp * sin_t, sp * sin_t, cos_t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing as checks;

    #[test]
    fn projected_area_integrates_to_one() {
        for n in [0.0, 10.0, 100.0] {
            let s = checks::projected_area(&Phong::new(n));
            assert!((s - 1.0).abs() < 1e-3, "n = {n}: {s}");
        }
    }

    #[test]
    fn g1_approximates_the_smith_relation() {
        // G1 is a rational fit of the Beckmann masking with the matching roughness, so the
        // Smith relation ∫ G1 max(v·m, 0) D dω = v.z holds to the accuracy of that fit.
        for n in [10.0, 100.0] {
            let views = [
                DVec3::Z,
                DVec3::new(0.6, 0.0, 0.8),
                DVec3::new(0.0, 0.95, 0.312),
            ];
            checks::assert_smith_relation(&Phong::new(n), &views, 0.03);
        }
    }

    #[test]
    fn samples_follow_the_pdf() {
        for (k, n) in [2.0, 20.0, 80.0].into_iter().enumerate() {
            let r = checks::ndf_chi2(&Phong::new(n), DVec3::Z, 200_000, 100 + k as u64);
            assert!(r.passes(), "n = {n}: {r:?}");
        }
        // Planted defect: the exponent 1/(n + 1) (the cosθ-less density) must be rejected.
        let ndf = Phong::new(20.0);
        let r = checks::chi2(
            |u| {
                let c = u[0].powf(1.0 / 21.0);
                let s = safe_sqrt(1.0 - c * c);
                let (sp, cp) = (2.0 * PI * u[1]).sin_cos();
                Some(DVec3::new(cp * s, sp * s, c))
            },
            |m| ndf.pdf(DVec3::Z, m),
            200_000,
            1,
        );
        assert!(!r.passes(), "{r:?}");
    }

    #[test]
    fn infinite_sharpness_stays_finite() {
        let ndf = Phong::new(f32::MAX as f64);
        assert!(ndf.d(DVec3::Z).is_finite());
        assert_eq!(ndf.d(DVec3::new(0.1, 0.0, 1.0).normalize()), 0.0);
        assert_eq!(ndf.sample(DVec3::Z, [0.5, 0.5]), DVec3::Z);
    }
}
