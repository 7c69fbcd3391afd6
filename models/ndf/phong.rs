//! Phong microfacet distribution (Walter, Marschner, Li, Torrance 2007, "Microfacet Models for
//! Refraction through Rough Surfaces", EGSR, eqs. 30–32).
//!
//! D(m) = (n + 2)/(2π) cosⁿθ_m, sampled as cosθ = ξ0^(1/(n+2)), φ = 2πξ1 (ξ0 and ξ1 swap
//! roles relative to the other NDFs, as in BBM); pdf = D(m) m.z.
//! G1 is Walter's rational approximation of the Beckmann Smith term with
//! a = √(n/2 + 1)/tanθ_v: G1 = (3.535a + 2.181a²)/(1 + 2.276a + 2.577a²) for a < 1.6, else 1.
//!
//! Parameter: the sharpness n ≥ 0.

use super::{beckmann, Distribution, Ndf};
use crate::math::{safe_sqrt, DVec3, Real, V3};
use std::f64::consts::PI;

/// The Phong distribution of sharpness n, over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phong<T = f64> {
    /// Sharpness n (the exponent of cos θ_m).
    pub sharpness: T,
}

impl<T: Real> Phong<T> {
    pub fn new(sharpness: T) -> Self {
        Phong { sharpness }
    }
}

impl<T: Real> Distribution<T> for Phong<T> {
    #[inline(always)]
    fn d_of(&self, m: V3<T>) -> T {
        let n = self.sharpness;
        // The branch taken has m.z > 0 (where BBM's powf_safe is powf).
        let d = (n + 2.0) / (2.0 * PI) * m.z.powf(n);
        T::select(m.z.le(0.0), T::from(0.0), d)
    }

    #[inline(always)]
    fn g1_of(&self, v: V3<T>, m: V3<T>) -> T {
        // tan θ = 0 at the normal gives a = ∞ and G1 = 1 (Walter's rational fit of the
        // Beckmann Smith G1, shared with models/ndf/beckmann.rs).
        let tan_theta = (T::from(1.0) - v.z * v.z).safe_sqrt() / v.z;
        let a = (self.sharpness * 0.5 + 1.0).sqrt() / tan_theta;
        T::select(
            v.z.le(0.0) | v.dot(m).le(0.0),
            T::from(0.0),
            beckmann::rational_g1(a),
        )
    }

    #[inline(always)]
    fn pdf_of(&self, _wo: V3<T>, m: V3<T>) -> T {
        let p = self.d_of(m) * m.z;
        let zero = T::from(0.0);
        T::select(m.z.le(0.0), zero, T::select(p.gt(0.0), p, zero))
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
