//! Lambertian: the ideal diffuse reflector (Lambert 1760, "Photometria").
//!
//! f(i, o) = albedo / π for i.z ≥ 0 and o.z ≥ 0 (diffuse component).
//! Sampling is cosine-weighted, pdf = i.z / π; the reflectance is exactly `albedo`.
//!
//! Parameters: `albedo` (RGB, default 0.5, bounds [0, 1]).

use crate::math::warp;
use crate::models::common_params::DIFFUSE_ALBEDO;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[DIFFUSE_ALBEDO];

#[derive(Debug, Clone)]
pub struct Lambertian {
    pub albedo: Spectrum,
}

impl Lambertian {
    fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        Ok(Box::new(Lambertian {
            albedo: p.rgb("albedo"),
        }))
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
    if wi.z >= 0.0 && wo.z >= 0.0 {
        wi.z / PI
    } else {
        0.0
    }
}

impl Bsdf for Lambertian {
    fn name(&self) -> &'static str {
        "Lambertian"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![ParamValue::Rgb(self.albedo.0)]
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_diffuse() && wi.z >= 0.0 && wo.z >= 0.0 {
            self.albedo / PI
        } else {
            Spectrum::ZERO
        }
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.has_diffuse() {
            return None;
        }
        sample_cosine(wo, u)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> f64 {
        if c.has_diffuse() {
            pdf_cosine(wi, wo)
        } else {
            0.0
        }
    }
    fn reflectance(&self, _wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_diffuse() {
            self.albedo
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
        build: Lambertian::build,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_is_albedo_over_pi_above_the_horizon() {
        let l = Lambertian {
            albedo: Spectrum::new(0.2, 0.4, 0.6),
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
