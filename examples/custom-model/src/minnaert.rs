//! Minnaert: M. Minnaert 1941, "The reciprocity principle in lunar photometry", Astrophysical
//! Journal 93, 403–410.
//!
//! f(i, o) = albedo · (k + 1)/(2π) · (i.z · o.z)^(k − 1) for i.z, o.z > 0 (k = 1: Lambertian
//! with albedo / π… times (k + 1)/2 = 1). Reciprocal by construction. Sampling draws i with
//! density pdf(i) = (k + 1)/(2π) · i.z^k (cos θ = u₁^(1/(k+1)), φ = 2π u₂), so f cos / pdf =
//! albedo · o.z^(k − 1) is constant in i; reflectance(o) = albedo · o.z^(k − 1) exactly.
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `k` (limb darkening, 1.5, [1, 10]).

use bbm::prelude::*;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::rgb("albedo", 0.5, 0.0, 1.0, ParamFlags::DIFFUSE_SCALE).describe("albedo"),
    ParamSpec::scalar("k", 1.5, 1.0, 10.0, ParamFlags::DIFFUSE_PARAM)
        .describe("limb-darkening exponent (1: Lambertian)"),
];

#[derive(Debug, Clone)]
pub struct Minnaert {
    albedo: Spectrum,
    k: f64,
}

fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
    Ok(Box::new(Minnaert {
        albedo: p.rgb("albedo"),
        k: p.scalar("k"),
    }))
}

impl Minnaert {
    fn lobe_pdf(&self, wi: DVec3) -> f64 {
        if wi.z > 0.0 {
            (self.k + 1.0) / (2.0 * PI) * wi.z.powf(self.k)
        } else {
            0.0
        }
    }
}

impl Bsdf for Minnaert {
    fn name(&self) -> &'static str {
        "Minnaert"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![ParamValue::Rgb(self.albedo.0), ParamValue::Scalar(self.k)]
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.has_diffuse() || wi.z <= 0.0 || wo.z <= 0.0 {
            return Spectrum::ZERO;
        }
        self.albedo * ((self.k + 1.0) / (2.0 * PI) * (wi.z * wo.z).powf(self.k - 1.0))
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.has_diffuse() || !valid_u(u) || wo.z <= 0.0 {
            return None;
        }
        let cos = u[0].powf(1.0 / (self.k + 1.0));
        let sin = safe_sqrt(1.0 - cos * cos);
        let phi = 2.0 * PI * u[1];
        let wi = DVec3::new(sin * phi.cos(), sin * phi.sin(), cos);
        Some(BsdfSample {
            direction: wi,
            pdf: self.lobe_pdf(wi),
            component: Component::DIFFUSE,
        })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> f64 {
        if !c.has_diffuse() || wo.z <= 0.0 {
            return 0.0;
        }
        self.lobe_pdf(wi)
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.has_diffuse() || wo.z <= 0.0 {
            return Spectrum::ZERO;
        }
        self.albedo * wo.z.powf(self.k - 1.0)
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Minnaert",
        description: "Minnaert's limb-darkening reflector (example of a model outside bbm)",
        citation: "M. Minnaert 1941, The reciprocity principle in lunar photometry, Astrophysical Journal 93",
        params: PARAMS,
        build,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bbm::registry::Registry;

    #[test]
    fn the_registry_sees_the_model_and_it_round_trips() {
        assert!(Registry::global().unwrap().get("Minnaert").is_some());
        let b = bbm::parse_bsdf("Minnaert(albedo = 0.8, k = 2)").unwrap();
        assert_eq!(b.to_string(), "Minnaert(albedo = [0.8, 0.8, 0.8], k = 2)");
    }

    #[test]
    fn k_one_is_lambertian() {
        let m = bbm::parse_bsdf("Minnaert(albedo = 0.6, k = 1)").unwrap();
        let l = bbm::parse_bsdf("Lambertian(albedo = 0.6)").unwrap();
        let (i, o) = (
            DVec3::new(0.3, 0.4, 0.866).normalize(),
            DVec3::new(-0.5, 0.1, 0.86).normalize(),
        );
        let (a, b) = (
            m.eval(i, o, Component::ALL, TransportMode::Radiance),
            l.eval(i, o, Component::ALL, TransportMode::Radiance),
        );
        assert!((a - b).abs().max_channel() < 1e-15, "{a:?} {b:?}");
    }

    #[test]
    fn sample_weight_is_the_reflectance() {
        let m = bbm::parse_bsdf("Minnaert(albedo = 0.7, k = 3)").unwrap();
        let o = DVec3::new(0.6, 0.0, 0.8);
        let s = m
            .sample(o, [0.3, 0.7], Component::ALL, TransportMode::Radiance)
            .unwrap();
        let w = m.eval(s.direction, o, Component::ALL, TransportMode::Radiance)
            * (s.direction.z / s.pdf);
        let r = m.reflectance(o, Component::ALL, TransportMode::Radiance);
        assert!((w - r).abs().max_channel() < 1e-12, "{w:?} {r:?}");
        assert_eq!(
            s.pdf,
            m.pdf(s.direction, o, Component::ALL, TransportMode::Radiance)
        );
    }
}
