//! Cook-Torrance Fresnel (Cook & Torrance 1982, "A Reflectance Model for Computer Graphics",
//! ACM TOG 1(1)): the exact unpolarised dielectric Fresnel reflectance for index η.
//!
//! g = √(η² + c² − 1), F = ½ ((g − c)/(g + c))² (1 + ((c(g + c) − 1)/(c(g − c) + 1))²).

use super::FresnelOf;
use crate::math::rgb::Rgb;
use crate::math::Real;

/// Cook & Torrance's Fresnel term for the index η, over the number type `T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cook<T = f64> {
    pub eta: T,
}

impl<T: Real> Cook<T> {
    #[inline(always)]
    pub fn scalar(&self, c: T) -> T {
        let g = (self.eta * self.eta + c * c - 1.0).safe_sqrt();
        let a = (g - c) / (g + c);
        let b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
        let f = a * 0.5 * a * (b * b + 1.0);
        T::select(f.gt(0.0), f, T::from(0.0))
    }
}

impl<T: Real> FresnelOf<T> for Cook<T> {
    #[inline(always)]
    fn fresnel(&self, c: T) -> Rgb<T> {
        Rgb::splat(self.scalar(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_r0_at_normal_incidence_and_one_at_grazing() {
        let f = Cook { eta: 1.5 };
        assert!((f.scalar(1.0) - super::super::ior_to_r0(1.5)).abs() < 1e-12);
        assert!((f.scalar(1e-9) - 1.0).abs() < 1e-6);
    }
}
