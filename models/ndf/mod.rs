//! Microfacet normal distributions. Each NDF gives D(m), Smith's G1(v, m), and a sampling
//! routine for microfacet normals m with its density `pdf(wo, m)` (solid angle over m).

pub mod beckmann;
pub mod epd;
pub mod ggx;
pub mod low;
pub mod phong;
pub mod sgd;
pub mod smith;
pub mod studentt;

use crate::math::{DVec3, Real, V3};

/// The differentiable part of a microfacet normal distribution, over any number type (f64 for
/// values, dual numbers for derivatives): D, Smith's G1 and the density of the sampler. Each
/// NDF writes these once; [`Ndf`] gives them to f64 code on `DVec3`.
pub trait Distribution<T: Real> {
    /// D(m): the density of microfacet normals (projected-area normalised). 0 for m.z ≤ 0.
    fn d_of(&self, m: V3<T>) -> T;
    /// Smith's monodirectional masking G1(v, m). 0 unless v.z > 0 and v·m > 0.
    fn g1_of(&self, v: V3<T>, m: V3<T>) -> T;
    /// The density of [`Ndf::sample`] at m (solid angle over m).
    fn pdf_of(&self, wo: V3<T>, m: V3<T>) -> T;
    /// The roughness (αx, αy) of a distribution whose shape the roughness alone sets (GGX,
    /// normalised Beckmann), so that [`Ndf::with_roughness`] spans its family; `None` for
    /// the others. The energy-compensation tables (models/albedotable.rs) rely on it.
    fn roughness_of(&self) -> Option<[T; 2]> {
        None
    }
    /// Hand `visitor` an f64 member of this distribution's one-parameter family (see
    /// [`Distribution::roughness_of`]), so that code over dual numbers finds the family's
    /// f64 tables; `None` for a distribution of no such family.
    fn visit_family<V: FamilyVisitor>(&self, _visitor: V) -> Option<V::Output>
    where
        Self: Sized,
    {
        None
    }
}

/// What [`Distribution::visit_family`] calls with the family's f64 member.
pub trait FamilyVisitor {
    type Output;
    fn visit<N: Ndf + 'static>(self, member: &N) -> Self::Output;
}

/// A microfacet normal distribution.
pub trait Ndf: Distribution<f64> + Send + Sync + std::fmt::Debug + Clone {
    /// D(m): the density of microfacet normals (projected-area normalised). 0 for m.z ≤ 0.
    #[inline(always)]
    fn d(&self, m: DVec3) -> f64 {
        self.d_of(m.into())
    }
    /// Smith's monodirectional masking G1(v, m). 0 unless v.z > 0 and v·m > 0.
    #[inline(always)]
    fn g1(&self, v: DVec3, m: DVec3) -> f64 {
        self.g1_of(v.into(), m.into())
    }
    /// Draw a microfacet normal for the view `wo` from u ∈ [0, 1]².
    fn sample(&self, wo: DVec3, u: [f64; 2]) -> DVec3;
    /// The density of [`Ndf::sample`] at m (solid angle over m).
    #[inline(always)]
    fn pdf(&self, wo: DVec3, m: DVec3) -> f64 {
        self.pdf_of(wo.into(), m.into())
    }
    /// [`Ndf::sample`] for many u at one view, bit for bit: `out[k] = sample(wo, u[k])`. An
    /// NDF whose sampler does work per view overrides it to do that work once.
    fn sample_many(&self, wo: DVec3, u: &[[f64; 2]], out: &mut [DVec3]) {
        for (m, &u) in out.iter_mut().zip(u) {
            *m = self.sample(wo, u);
        }
    }
    /// [`Ndf::pdf`] for many normals at one view, bit for bit: `out[k] = pdf(wo, m[k])`.
    fn pdf_many(&self, wo: DVec3, m: &[DVec3], out: &mut [f64]) {
        for (p, &m) in out.iter_mut().zip(m) {
            *p = self.pdf(wo, m);
        }
    }
    /// The member of this family with isotropic roughness α (see
    /// [`Distribution::roughness_of`]).
    fn with_roughness(&self, _alpha: f64) -> Option<Self> {
        None
    }
}

/// `p` where it is a positive finite density, else 0 (a guard for the sampling densities).
#[inline(always)]
pub(crate) fn density_or_zero<T: Real>(p: T) -> T {
    T::select(p.gt(0.0) & p.is_finite(), p, T::from(0.0))
}

/// `x`, or 0 where it over- or underflowed to ±∞ or NaN (an NDF value or a masking term in
/// closed form near the horizon).
#[inline(always)]
pub(crate) fn finite_or_zero<T: Real>(x: T) -> T {
    T::select(x.is_finite(), x, T::from(0.0))
}

/// x^n with 0^0 = 1 and 0^n = 0 (n > 0), over any number type: [`crate::math::powf_safe`].
#[inline(always)]
pub(crate) fn powf_safe_of<T: Real>(x: T, n: T) -> T {
    let at_zero = T::select(n.eq(0.0), T::from(1.0), T::from(0.0));
    T::select(x.le(0.0), at_zero, x.powf(n))
}

/// The density D(m) m.z of sampling the normal m from D itself (not visible normals), over
/// any number type; 0 for m.z ≤ 0 or where it is not a positive finite number.
#[inline(always)]
pub(crate) fn projected_normal_pdf_of<T: Real, D: Distribution<T>>(ndf: &D, m: V3<T>) -> T {
    let p = density_or_zero(ndf.d_of(m) * m.z);
    T::select(m.z.le(0.0), T::from(0.0), p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::assert_ndf_corners_clean;

    #[test]
    fn every_visible_normal_sampler_is_clean_at_the_corners_of_u() {
        for a in [1e-3, 0.1, 0.5, 1.5] {
            assert_ndf_corners_clean(&beckmann::Beckmann::isotropic(a));
            assert_ndf_corners_clean(&ggx::Ggx::isotropic(a));
            assert_ndf_corners_clean(&studentt::StudentT::isotropic(a, 2.0));
        }
        assert_ndf_corners_clean(&beckmann::Beckmann::anisotropic(0.05, 0.8));
        assert_ndf_corners_clean(&beckmann::Beckmann::unnormalized(0.3));
        assert_ndf_corners_clean(&ggx::Ggx::anisotropic(0.05, 0.8));
        assert_ndf_corners_clean(&studentt::StudentT::anisotropic(0.05, 0.8, 5.0));
        for n in [1.0, 30.0, 3000.0] {
            assert_ndf_corners_clean(&phong::Phong::new(n));
        }
        for (beta, p) in [(0.2, 0.7), (2.0, 1.5)] {
            assert_ndf_corners_clean(&epd::Epd::new(beta, p));
        }
        for (b, c) in [(10.0, 0.5), (1000.0, 0.9)] {
            assert_ndf_corners_clean(&low::Low::new(b, c));
        }
    }
}
