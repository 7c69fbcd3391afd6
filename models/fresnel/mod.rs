//! Fresnel terms: reflectance of a microfacet as a function of the cosine of incidence.

pub mod complex;
pub mod cook;
pub mod dielectric;
pub mod schlick;

use crate::math::rgb::Rgb;
use crate::math::Real;
use crate::spectrum::Spectrum;

/// A Fresnel reflectance term over the number type `T`: written once, for values (f64) and
/// derivatives (dual numbers).
pub trait FresnelOf<T: Real> {
    /// Reflectance for the cosine `cos` between the direction and the microfacet normal.
    fn fresnel(&self, cos: T) -> Rgb<T>;
}

/// A Fresnel reflectance term on f64 (every [`FresnelOf<f64>`]).
pub trait Fresnel: FresnelOf<f64> + Send + Sync + std::fmt::Debug + Clone {
    /// Reflectance for the cosine `cos` between the direction and the microfacet normal.
    #[inline(always)]
    fn eval(&self, cos: f64) -> Spectrum {
        self.fresnel(cos).into()
    }
}

impl<F: FresnelOf<f64> + Send + Sync + std::fmt::Debug + Clone> Fresnel for F {}

/// Normal-incidence reflectance of a dielectric: ((η − 1)/(η + 1))².
pub fn ior_to_r0<T: crate::math::Real>(eta: T) -> T {
    ((eta - 1.0) / (eta + 1.0)).powi(2)
}

/// Index of refraction from normal-incidence reflectance: (1 + √R0)/(1 − √R0).
pub fn r0_to_ior(r0: f64) -> f64 {
    let s = crate::math::safe_sqrt(r0);
    (1.0 + s) / (1.0 - s)
}
pub mod bagher;
