//! Student's t-distribution of slopes, STD (Ribardière, Bringier, Meneveaux, Simonot 2017,
//! "STD: Student's t-Distribution of Slopes for Microfacet Based BSDFs", CGF 36(2)),
//! isotropic and anisotropic.
//!
//! D(m) = 1 / (π αx αy cos⁴θ (1 + ((m.x/αx)² + (m.y/αy)²)/((γ − 1) m.z²))^γ)  (eq. 6).
//!
//! Sampling (not visible normals): the stretched slope radius has the survival function
//! (1 + r²/(γ − 1))^(1−γ), so r² = (ξ1^(1/(1−γ)) − 1)(γ − 1); with φ = 2πξ0 and (c, s) =
//! (cos φ, sin φ) the slope is r (αx c, αy s), i.e. tan²θ = r² (αx² c² + αy² s²) along
//! normalize(αx c, αy s). pdf = D(m) m.z. (BBM's anisotropic sampler scales by
//! 1/((c/αx)² + (s/αy)²) instead, which does not follow D: see docs/deviations.md.)
//!
//! G1 = 1/(1 + Λ) with the paper's approximation (eqs. 13, 14, 22, 23): with
//! z = v.z/√(v.x²αx² + v.y²αy²), S1 = ((γ − 1) + z²)^(3/2 − γ)/z,
//! S2 = F21(z)(F22(γ) + F23(γ) F24(z)),
//! Λ = Γ(γ − ½)/(Γ(γ)√π) ((γ − 1)^γ/(2γ − 3) S1 + √(γ − 1) S2) − ½; G1 = 1 for v.z ≥ 1 − eps.
//!
//! Parameters: roughness (αx, αy) and the shape γ > 1.5 (γ → ∞ tends to Beckmann, γ = 2 is GGX).

use super::{finite_or_zero, projected_normal_pdf_of, Distribution, Ndf};
use crate::math::special_of::SpecialOf;
use crate::math::{safe_sqrt, DVec3, Real, EPS, V3};
use std::f64::consts::PI;

/// The STD over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudentT<T = f64> {
    pub alpha_x: T,
    pub alpha_y: T,
    pub gamma: T,
    /// −ln(π αx αy), for D in log space.
    ln_norm: T,
    /// Γ(γ − ½)/(Γ(γ)√π).
    lambda_scale: T,
    /// (γ − 1)^γ/(2γ − 3).
    s1_scale: T,
    f22: T,
    f23: T,
}

impl<T: SpecialOf> StudentT<T> {
    pub fn isotropic(alpha: T, gamma: T) -> Self {
        Self::anisotropic(alpha, alpha, gamma)
    }

    pub fn anisotropic(alpha_x: T, alpha_y: T, gamma: T) -> Self {
        let g = gamma;
        let g2 = g * g;
        let g3 = g2 * g;
        StudentT {
            alpha_x,
            alpha_y,
            gamma,
            ln_norm: -(alpha_x * PI * alpha_y).ln(),
            lambda_scale: ((g - 0.5).ln_gamma_of() - g.ln_gamma_of()).exp() / PI.sqrt(),
            s1_scale: (g - 1.0).powf(g) / (g * 2.0 - 3.0),
            f22: (T::from(14.402) - g * 27.145 + g2 * 20.574 - g3 * 2.745)
                / (T::from(-30.612) + g * 86.567 - g2 * 84.341 + g3 * 29.938),
            f23: (T::from(-129.404) + g * 324.987 - g2 * 299.305 + g3 * 93.268)
                / (T::from(-92.609) + g * 256.006 - g2 * 245.663 + g3 * 86.064),
        }
    }
}

impl<T: Real> StudentT<T> {
    /// Smith's Λ(v) (0 at the normal).
    #[inline(always)]
    pub fn lambda_of(&self, v: V3<T>) -> T {
        let s = ((v.x * self.alpha_x).powi(2) + (v.y * self.alpha_y).powi(2)).sqrt();
        let z = v.z / s;
        let g = self.gamma;
        let s1 = ((g - 1.0) + z * z).powf(T::from(1.5) - g) / z;
        let s2 = f21(z) * (self.f22 + self.f23 * f24(z));
        let l = self.lambda_scale * (self.s1_scale * s1 + (g - 1.0).sqrt() * s2) - 0.5;
        T::select(v.z.ge(1.0 - EPS) | s.eq(0.0), T::from(0.0), l)
    }
}

impl StudentT {
    /// Smith's Λ(v) (0 at the normal).
    pub fn lambda(&self, v: DVec3) -> f64 {
        self.lambda_of(v.into())
    }

    /// The sampler with an arbitrary radial scale N(c, s): the correct one is
    /// αx² c² + αy² s²; tests plant BBM's scale through this.
    pub(crate) fn sample_with(&self, u: [f64; 2], scale: impl Fn(f64, f64) -> f64) -> DVec3 {
        if !crate::prelude::valid_u(u) {
            return DVec3::ZERO;
        }
        let (s, c) = (2.0 * PI * u[0]).sin_cos();
        let n = scale(c, s);
        let dir = glam::DVec2::new(c * self.alpha_x, s * self.alpha_y).normalize_or_zero();
        let dir = if dir == glam::DVec2::ZERO {
            glam::DVec2::X
        } else {
            dir
        };
        // ξ^(1/(1−γ)) − 1 computed as expm1 for accuracy near ξ = 1; ξ = 0 gives ∞ (horizon).
        let r2 = (u[1].ln() / (1.0 - self.gamma)).exp_m1() * (self.gamma - 1.0);
        let tan2 = r2 * n;
        let cos_t = 1.0 / (1.0 + tan2).sqrt();
        let sin_t = if tan2.is_finite() {
            safe_sqrt(tan2 / (1.0 + tan2))
        } else {
            1.0
        };
        DVec3::new(dir.x * sin_t, dir.y * sin_t, cos_t)
    }
}

#[inline(always)]
fn f21<T: Real>(z: T) -> T {
    let (z2, z3) = (z * z, z * z * z);
    (z * 1.066 + z2 * 2.655 + z3 * 4.892) / (T::from(1.038) + z * 2.969 + z2 * 4.305 + z3 * 4.418)
}

#[inline(always)]
fn f24<T: Real>(z: T) -> T {
    let (z2, z3) = (z * z, z * z * z);
    (T::from(6.537) + z * 6.074 - z2 * 0.623 + z3 * 5.223)
        / (T::from(6.538) + z * 6.103 - z2 * 3.218 + z3 * 6.347)
}

impl<T: Real> Distribution<T> for StudentT<T> {
    #[inline(always)]
    fn d_of(&self, m: V3<T>) -> T {
        // m.z⁴ (1 + q/((γ−1) m.z²))^γ = m.z^(4−2γ) (m.z² + q/(γ−1))^γ, in log space so that
        // neither factor under- or overflows near the horizon.
        let g = self.gamma;
        let q = (m.x / self.alpha_x).powi(2) + (m.y / self.alpha_y).powi(2);
        let ln_den = (T::from(4.0) - g * 2.0) * m.z.ln() + g * (m.z * m.z + q / (g - 1.0)).ln();
        let d = finite_or_zero((self.ln_norm - ln_den).exp());
        T::select(m.z.le(0.0), T::from(0.0), d)
    }

    #[inline(always)]
    fn g1_of(&self, v: V3<T>, m: V3<T>) -> T {
        let g = finite_or_zero(T::from(1.0) / (self.lambda_of(v) + 1.0));
        T::select(v.z.le(0.0) | v.dot(m).le(0.0), T::from(0.0), g)
    }

    #[inline(always)]
    fn pdf_of(&self, _wo: V3<T>, m: V3<T>) -> T {
        projected_normal_pdf_of(self, m)
    }
}

impl Ndf for StudentT {
    fn sample(&self, _wo: DVec3, u: [f64; 2]) -> DVec3 {
        let (ax2, ay2) = (self.alpha_x * self.alpha_x, self.alpha_y * self.alpha_y);
        self.sample_with(u, |c, s| ax2 * c * c + ay2 * s * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing as checks;

    #[test]
    fn projected_area_integrates_to_one() {
        for t in [
            StudentT::isotropic(0.3, 2.0),
            StudentT::isotropic(0.1, 5.0),
            StudentT::anisotropic(0.2, 0.5, 3.0),
            StudentT::anisotropic(0.4, 0.15, 1.8),
        ] {
            let s = checks::projected_area(&t);
            assert!((s - 1.0).abs() < 2e-3, "{t:?}: {s}");
        }
    }

    #[test]
    fn gamma_two_is_ggx() {
        let t = StudentT::anisotropic(0.2, 0.5, 2.0);
        let g = crate::models::ndf::ggx::Ggx::anisotropic(0.2, 0.5);
        for m in [
            DVec3::Z,
            DVec3::new(0.3, -0.4, 0.8),
            DVec3::new(0.9, 0.1, 0.2),
        ] {
            let m = m.normalize();
            assert!((t.d(m) / g.d(m) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn g1_approximates_the_smith_relation() {
        // Λ is the paper's fitted approximation (eqs. 22-23), so the relation holds to its
        // accuracy; the projected roughness makes it hold along every azimuth.
        for t in [
            StudentT::isotropic(0.3, 2.0),
            StudentT::isotropic(0.5, 6.0),
            StudentT::anisotropic(0.2, 0.6, 3.0),
        ] {
            let views = [
                DVec3::Z,
                DVec3::new(0.6, 0.0, 0.8),
                DVec3::new(0.0, 0.6, 0.8),
                DVec3::new(0.7, 0.5, 0.3),
            ];
            checks::assert_smith_relation(&t, &views, 0.02);
        }
    }

    #[test]
    fn samples_follow_the_pdf() {
        let cases = [
            StudentT::isotropic(0.3, 2.0),
            StudentT::isotropic(0.5, 8.0),
            StudentT::anisotropic(0.2, 0.6, 3.0),
            StudentT::anisotropic(0.6, 0.25, 1.7),
        ];
        for (k, t) in cases.iter().enumerate() {
            let r = checks::ndf_chi2(t, DVec3::Z, 200_000, 200 + k as u64);
            assert!(r.passes(), "{t:?}: {r:?}");
        }
    }

    #[test]
    fn bbm_anisotropic_radial_scale_fails_the_chi2_test() {
        // BBM scales tan²θ by 1/((c/αx)² + (s/αy)²); the test must reject that sampler.
        let t = StudentT::anisotropic(0.2, 0.6, 3.0);
        let (ax, ay) = (t.alpha_x, t.alpha_y);
        let r = checks::chi2(
            |u| Some(t.sample_with(u, |c, s| 1.0 / ((c / ax).powi(2) + (s / ay).powi(2)))),
            |m| t.pdf(DVec3::Z, m),
            200_000,
            3,
        );
        assert!(!r.passes(), "{r:?}");
    }

    #[test]
    fn horizon_and_extremes_stay_finite() {
        for t in [
            StudentT::isotropic(EPS, 1.5 + EPS),
            StudentT::anisotropic(1.0, EPS, 40.0),
        ] {
            for m in [
                DVec3::new(1.0, 0.0, 1e-150).normalize(),
                DVec3::new(0.0, 1.0, 1e-300),
                DVec3::Z,
            ] {
                assert!(
                    t.d(m).is_finite() && t.g1(m, DVec3::Z).is_finite(),
                    "{t:?} {m:?}"
                );
            }
            for u in [[0.0, 0.0], [1.0, 1.0], [0.5, 0.0]] {
                assert!(t.sample(DVec3::Z, u).is_finite());
            }
        }
    }
}
