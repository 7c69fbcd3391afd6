//! Lambertian: the ideal diffuse reflector (Lambert 1760, "Photometria").
//!
//! f(i, o) = albedo / π for i.z ≥ 0 and o.z ≥ 0 (diffuse component).
//! Sampling is cosine-weighted, pdf = i.z / π; the reflectance is exactly `albedo`.
//!
//! Parameters: `albedo` (RGB, default 0.5, bounds [0, 1]).

use crate::generic::{BsdfOf, ParamsOf};
use crate::math::warp;
use crate::models::common_params::DIFFUSE_ALBEDO;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[DIFFUSE_ALBEDO];

/// The Lambertian reflector over the number type `T` (f64 by default).
#[derive(Debug, Clone)]
pub struct Lambertian<T = f64> {
    pub albedo: Rgb<T>,
}

impl<T: Real> Lambertian<T> {
    fn new(p: &dyn ParamsOf<T>) -> Self {
        Lambertian {
            albedo: p.rgb_of("albedo"),
        }
    }
}

/// Cosine-weighted sampling shared by every model that samples a diffuse lobe (BBM's
/// Lambertian placeholder sampler): `wo` is not used except for the horizon test.
pub fn sample_cosine(wo: DVec3, u: [f64; 2]) -> Option<BsdfSample> {
    if !valid_u(u) || wo.z < 0.0 {
        return None;
    }
    let wi = warp::cosine_hemisphere(u);
    Some(BsdfSample {
        direction: wi,
        pdf: pdf_cosine(wi, wo),
        component: Component::DIFFUSE,
    })
}

/// Density of [`sample_cosine`].
pub fn pdf_cosine(wi: DVec3, wo: DVec3) -> f64 {
    pdf_cosine_of(wi.into(), wo.into())
}

/// [`pdf_cosine`] over any number type.
#[inline(always)]
pub fn pdf_cosine_of<T: Real>(wi: V3<T>, wo: V3<T>) -> T {
    T::select(wi.z.ge(0.0) & wo.z.ge(0.0), wi.z / PI, T::from(0.0))
}

impl<T: Real> BsdfOf<T> for Lambertian<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = wi.z.ge(0.0) & wo.z.ge(0.0);
        if !c.has_diffuse() || !above.any() {
            return Rgb::zero();
        }
        Rgb::select(above, self.albedo / T::from(PI), Rgb::zero())
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        if !c.has_diffuse() {
            return T::from(0.0);
        }
        pdf_cosine_of(wi, wo)
    }
    fn reflectance_of(&self, _: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if c.has_diffuse() {
            self.albedo
        } else {
            Rgb::zero()
        }
    }
}

impl Bsdf for Lambertian {
    fn name(&self) -> &'static str {
        "Lambertian"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![ParamValue::Rgb(self.albedo.0)]
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.has_diffuse() {
            return None;
        }
        sample_cosine(wo, u)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, mode)
    }
    fn reflectance(&self, _wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_diffuse() {
            self.albedo.into()
        } else {
            Spectrum::ZERO
        }
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Lambertian",
        description: "ideal diffuse reflector",
        citation: "J. H. Lambert, Photometria, 1760",
        params: PARAMS,
        build: |p, _| Ok(Box::new(Lambertian::new(p))),
        differentiable: Some(|p, _| Ok(Box::new(Lambertian::new(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_is_albedo_over_pi_above_the_horizon() {
        let l = Lambertian {
            albedo: Spectrum::new(0.2, 0.4, 0.6).into(),
        };
        let (i, o) = (DVec3::new(0.0, 0.6, 0.8), DVec3::Z);
        assert_eq!(
            l.eval(i, o, Component::ALL, TransportMode::Radiance),
            Spectrum::new(0.2, 0.4, 0.6) / PI
        );
        assert!(l
            .eval(-i, o, Component::ALL, TransportMode::Radiance)
            .is_zero());
        assert!(l
            .eval(i, o, Component::SPECULAR, TransportMode::Radiance)
            .is_zero());
    }
}
