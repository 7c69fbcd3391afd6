//! Bagher, Soler & Holzschuch's modified Schlick Fresnel term (Bagher et al. 2012, "Accurate
//! Fitting of Measured Reflectances Using a Shifted Gamma Micro-facet Distribution", CGF 31(4)):
//!
//! F(c) = F0 + (1 − F0)(1 − c)⁵ − F1 c, per RGB channel,
//!
//! with the pair (F0, F1) as the parameter (BBM stores it in the model's `eta`). The fitted
//! values may make F negative or larger than 1; the term is used as given.

use super::FresnelOf;
use crate::math::rgb::Rgb;
use crate::math::Real;

/// The term over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bagher<T = f64> {
    /// Normal-incidence Schlick reflectance F0.
    pub f0: Rgb<T>,
    /// The linear correction F1.
    pub f1: Rgb<T>,
}

impl<T: Real> FresnelOf<T> for Bagher<T> {
    #[inline(always)]
    fn fresnel(&self, c: T) -> Rgb<T> {
        let k = (T::from(1.0) - c).powi(5);
        self.f0 + (Rgb::splat(T::from(1.0)) - self.f0) * k - self.f1 * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fresnel::Fresnel;
    use crate::spectrum::Spectrum;

    #[test]
    fn reduces_to_schlick_without_f1_and_subtracts_f1_linearly() {
        let f0 = Spectrum::new(0.04, 0.5, 0.9);
        let s = super::super::schlick::Schlick { r0: f0.into() };
        let b = Bagher {
            f0: f0.into(),
            f1: Spectrum::ZERO.into(),
        };
        for c in [0.0, 0.3, 1.0] {
            assert_eq!(b.eval(c), s.eval(c));
        }
        let b = Bagher {
            f0: f0.into(),
            f1: Spectrum::new(0.1, 0.2, -0.3).into(),
        };
        let e = f0 + (Spectrum::ONE - f0) * 0.5f64.powi(5) - Spectrum::new(0.05, 0.1, -0.15);
        let d = b.eval(0.5) - e;
        assert!(d.abs().max_channel() < 1e-15, "{d:?}");
    }
}
