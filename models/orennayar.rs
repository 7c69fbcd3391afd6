//! OrenNayar: the qualitative model of Oren & Nayar 1994, "Generalization of Lambert's
//! Reflectance Model" (SIGGRAPH), for rough diffuse surfaces.
//!
//! With σ the roughness, A = 1 − 0.5σ²/(σ² + 0.33) and B = 0.45σ²/(σ² + 0.09):
//! f(i, o) = albedo/π · (A + B · max(0, cos(φi − φo)) · sin α · tan β), α = max(θi, θo),
//! β = min(θi, θo), which equals albedo/π · (A + B · max(0, i.x o.x + i.y o.y)/max(i.z, o.z))
//! for i.z, o.z > 0 (diffuse component). Sampling is cosine-weighted (pdf i.z/π);
//! reflectance ≈ albedo (the true albedo is somewhat lower).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` σ (0.1, [eps, 1]).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::common_params::DIFFUSE_ALBEDO;
use crate::models::lambertian::{pdf_cosine_of, sample_cosine};
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    DIFFUSE_ALBEDO,
    ParamSpec::scalar(
        "roughness",
        0.1,
        EPS,
        1.0,
        ParamFlags::DIFFUSE_PARAM.union(ParamFlags::ROUGHNESS),
    )
    .describe("standard deviation σ of the facet slope angle"),
];

/// The Oren-Nayar model over the number type `T` (f64 by default).
#[derive(Debug, Clone)]
pub struct OrenNayar<T = f64> {
    pub albedo: Rgb<T>,
    pub roughness: T,
    a: T,
    b: T,
}

impl<T: Real> OrenNayar<T> {
    pub fn new(albedo: Rgb<T>, roughness: T) -> Self {
        let s2 = roughness * roughness;
        OrenNayar {
            albedo,
            roughness,
            a: T::from(1.0) - s2 * 0.5 / (s2 + 0.33),
            b: s2 * 0.45 / (s2 + 0.09),
        }
    }

    fn from_params(p: &dyn ParamsOf<T>) -> Self {
        OrenNayar::new(p.rgb_of("albedo"), p.scalar_of("roughness"))
    }
}

impl<T: Real> BsdfOf<T> for OrenNayar<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        if !c.has_diffuse() || !above.any() {
            return Rgb::zero();
        }
        let dot_xy = (wi.x * wo.x + wi.y * wo.y).max(T::from(0.0));
        let factor = self.a + self.b * dot_xy / wi.z.max(wo.z);
        Rgb::select(above, self.albedo * (factor / PI), Rgb::zero())
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        if c.has_diffuse() {
            pdf_cosine_of(wi, wo)
        } else {
            T::from(0.0)
        }
    }
    fn reflectance_of(&self, _: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if c.has_diffuse() {
            self.albedo
        } else {
            Rgb::zero()
        }
    }
}

impl Bsdf for OrenNayar {
    fn name(&self) -> &'static str {
        "OrenNayar"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![
            ParamValue::Rgb(self.albedo.0),
            ParamValue::Scalar(self.roughness),
        ]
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
    fn reflectance(&self, _: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_diffuse() {
            self.albedo.into()
        } else {
            Spectrum::ZERO
        }
    }
}

inventory::submit! {
    ModelRegistration {
        name: "OrenNayar",
        description: "rough diffuse reflection (qualitative Oren-Nayar model)",
        citation: "Oren, Nayar 1994, Generalization of Lambert's Reflectance Model, SIGGRAPH",
        params: PARAMS,
        build: |p, _| Ok(Box::new(OrenNayar::from_params(p))),
        differentiable: Some(|p, _| Ok(Box::new(OrenNayar::from_params(p)))),
        // Cosine sampling is a placeholder, not an importance sampling of eval.
        importance_samples_eval: false,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;

    #[test]
    fn matches_the_spherical_form_of_the_paper() {
        // A + B max(0, cos Δφ) sin α tan β, α = max(θi, θo), β = min(θi, θo).
        let m = OrenNayar::new(Spectrum::splat(1.0).into(), 0.5);
        let (ti, to, pi, po): (f64, f64, f64, f64) = (0.4, 1.1, 0.3, 0.9);
        let wi = spherical::from_angles(pi, ti);
        let wo = spherical::from_angles(po, to);
        let (al, be) = (ti.max(to), ti.min(to));
        let e = (m.a + m.b * (pi - po).cos().max(0.0) * al.sin() * be.tan()) / PI;
        let f = m.eval(wi, wo, Component::ALL, TransportMode::Radiance);
        assert!((f.r() - e).abs() < 1e-12, "{} vs {e}", f.r());
        // Section 7 of the spec.
        let (i, o) = spec_directions();
        let f = OrenNayar::new(Spectrum::splat(0.5).into(), 0.1).eval(
            i,
            o,
            Component::ALL,
            TransportMode::Radiance,
        );
        assert!(rel_close(f.r(), 0.156814, 1e-5), "{f:?}");
        let f = OrenNayar::new(Spectrum::splat(0.5).into(), 0.5).eval(
            i,
            o,
            Component::ALL,
            TransportMode::Radiance,
        );
        assert!(rel_close(f.r(), 0.124854, 1e-5), "{f:?}");
        assert!(m
            .eval(wi, wo, Component::SPECULAR, TransportMode::Radiance)
            .is_zero());
    }

    #[test]
    fn sampling_matches_pdf() {
        let m = OrenNayar::new(Spectrum::splat(0.5).into(), 0.5);
        check_sampling(&m, true, &[1.0, 0.3]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("OrenNayar");
    }
}
