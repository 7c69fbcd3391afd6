//! Schlick's Fresnel approximation (Schlick 1994, "An Inexpensive BRDF Model for
//! Physically-based Rendering", CGF 13(3)): F = R0 + (1 − R0)(1 − c)⁵, per RGB channel.

use super::FresnelOf;
use crate::math::rgb::Rgb;
use crate::math::Real;

/// Schlick's approximation over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schlick<T = f64> {
    /// Reflectance at normal incidence.
    pub r0: Rgb<T>,
}

impl<T: Real> FresnelOf<T> for Schlick<T> {
    #[inline(always)]
    fn fresnel(&self, c: T) -> Rgb<T> {
        let k = (T::from(1.0) - c).powi(5);
        self.r0 + (Rgb::splat(T::from(1.0)) - self.r0) * k
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fresnel::Fresnel;
    use crate::spectrum::Spectrum;

    #[test]
    fn interpolates_from_r0_to_one() {
        let f = Schlick {
            r0: Spectrum::splat(0.04).into(),
        };
        assert_eq!(f.eval(1.0), Spectrum::splat(0.04));
        assert_eq!(f.eval(0.0), Spectrum::ONE);
    }
}
