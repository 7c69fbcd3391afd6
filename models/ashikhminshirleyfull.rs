//! AshikhminShirleyFull: the complete model of Ashikhmin & Shirley 2000, "An Anisotropic
//! Phong BRDF Model" (JGT 5(2)): the specular lobe of [`crate::models::ashikhminshirley`] plus
//! the paper's coupled diffuse term (eq. 5)
//!
//! f_d(i, o) = 28/(23π) · Rd · (1 − R0) · (1 − (1 − i.z/2)⁵) · (1 − (1 − o.z/2)⁵),
//!
//! for i.z, o.z > 0 (the diffuse and specular components).
//!
//! Sampling mixes the specular lobe (probability ps) and cosine-weighted sampling (1 − ps);
//! ps = ΣR0/(ΣR0 + ΣRd(1 − R0)) (sums over RGB: the approximate albedos of the two terms).
//! The pdf of a sample is the mixture density of the returned direction, ps · pdf_s + (1 − ps)
//! · i.z/π, equal to pdf(). (BBM mixes the pdfs of two different directions and lets the
//! diffuse weight go negative; docs/deviations.md, "AshikhminShirleyFull: the sampling pdf".)
//! With one component requested only that lobe is sampled. reflectance ≈ F(o.z) + Rd(1 − R0).
//!
//! Parameters: `diffuseReflectance` Rd (RGB, 0.5, [0, 1]), `fresnelReflectance` R0 (RGB, 0.1,
//! [0, 1]), `sharpness` (nu, nv) (32 each, [0, FLT_MAX]).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::ashikhminshirley::{AsLobe, R0_RGB, SHARPNESS_VEC2};
use crate::models::fresnel::schlick::Schlick;
use crate::models::halfvectorlobe::{HalfVectorLobe, HalfVectorSampler};
use crate::models::lambertian::{pdf_cosine_of, sample_cosine};
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::rgb(
        "diffuseReflectance",
        0.5,
        0.0,
        1.0,
        ParamFlags::DIFFUSE_SCALE,
    )
    .describe("diffuse reflectance Rd"),
    R0_RGB,
    SHARPNESS_VEC2,
];

/// The model over the number type `T`.
#[derive(Debug, Clone)]
pub struct AshikhminShirleyFull<T = f64> {
    pub values: Vec<ParamValue>,
    pub rd: Rgb<T>,
    pub r0: Rgb<T>,
    pub lobe: AsLobe<Schlick<T>, T>,
    /// Probability of sampling the specular lobe when both components are requested.
    pub p_spec: T,
}

/// The sum of the channels of `s` clamped at 0 from below.
#[inline(always)]
fn positive_sum<T: Real>(s: Rgb<T>) -> T {
    let [r, g, b] = s.map(|v| v.max(T::from(0.0))).0;
    r + g + b
}

impl<T: Real> AshikhminShirleyFull<T> {
    pub fn new(values: Vec<ParamValue>, rd: Rgb<T>, r0: Rgb<T>, nu: T, nv: T) -> Self {
        // Approximate albedos of the two terms, each ≥ 0 (clamped for out-of-bound values).
        let ws = positive_sum(r0);
        let wd = positive_sum(rd * (Rgb::splat(T::from(1.0)) - r0));
        let total = ws + wd;
        AshikhminShirleyFull {
            values,
            rd,
            r0,
            lobe: AsLobe::anisotropic(nu, nv, Schlick { r0 }),
            p_spec: T::select(total.gt(0.0), ws / total, T::from(1.0)),
        }
    }

    fn from_params(p: &dyn ParamsOf<T>) -> Self {
        let [nu, nv] = p.vec2_of("sharpness");
        AshikhminShirleyFull::new(
            p.params().values().to_vec(),
            p.rgb_of("diffuseReflectance"),
            p.rgb_of("fresnelReflectance"),
            nu,
            nv,
        )
    }

    /// The diffuse albedo Rd(1 − R0).
    #[inline(always)]
    fn diffuse_albedo(&self) -> Rgb<T> {
        self.rd * (Rgb::splat(T::from(1.0)) - self.r0)
    }

    /// The diffuse term (i.z, o.z > 0).
    #[inline(always)]
    pub fn eval_diffuse(&self, wi: V3<T>, wo: V3<T>) -> Rgb<T> {
        let below = wi.z.le(0.0) | wo.z.le(0.0);
        if below.all() {
            return Rgb::zero();
        }
        let g = |z: T| T::from(1.0) - (T::from(1.0) - z * 0.5).powi(5);
        let f = self.diffuse_albedo() * (g(wi.z) * (28.0 / (23.0 * PI)) * g(wo.z));
        Rgb::select(below, Rgb::zero(), f)
    }
}

impl<T: Real> BsdfOf<T> for AshikhminShirleyFull<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let mut f = Rgb::zero();
        if c.has_specular() {
            f = f + self.lobe.eval_of(wi, wo);
        }
        if c.has_diffuse() {
            f = f + self.eval_diffuse(wi, wo);
        }
        f
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        match (c.has_diffuse(), c.has_specular()) {
            (false, false) => T::from(0.0),
            (true, false) => pdf_cosine_of(wi, wo),
            (false, true) => self.lobe.pdf_of(wi, wo),
            (true, true) => {
                let ps = self.p_spec;
                let p = ps * self.lobe.pdf_of(wi, wo);
                let mixed = p + (T::from(1.0) - ps) * pdf_cosine_of(wi, wo);
                T::select(ps.lt(1.0), mixed, p)
            }
        }
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let below = wo.z.le(0.0);
        if below.all() {
            return Rgb::zero();
        }
        let mut r = Rgb::zero();
        if c.has_specular() {
            r = r + self.lobe.reflectance_of(wo);
        }
        if c.has_diffuse() {
            r = r + self.diffuse_albedo();
        }
        Rgb::select(below, Rgb::zero(), r)
    }
}

impl Bsdf for AshikhminShirleyFull {
    fn name(&self) -> &'static str {
        "AshikhminShirleyFull"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        if !valid_u(u) {
            return None;
        }
        match (c.has_diffuse(), c.has_specular()) {
            (false, false) => None,
            (true, false) => sample_cosine(wo, u),
            (false, true) => {
                let wi = self.lobe.sample_reflected(wo, u);
                Some(BsdfSample {
                    direction: wi,
                    pdf: self.lobe.pdf(wi, wo),
                    component: Component::SPECULAR,
                })
            }
            (true, true) => {
                let ps = self.p_spec;
                let (wi, component) = if u[0] < ps || ps >= 1.0 {
                    let u0 = (u[0] / ps).min(1.0);
                    (
                        self.lobe.sample_reflected(wo, [u0, u[1]]),
                        Component::SPECULAR,
                    )
                } else {
                    let u0 = ((u[0] - ps) / (1.0 - ps)).clamp(0.0, 1.0);
                    (sample_cosine(wo, [u0, u[1]])?.direction, Component::DIFFUSE)
                };
                Some(BsdfSample {
                    direction: wi,
                    pdf: self.pdf(wi, wo, c, unit),
                    component,
                })
            }
        }
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, mode)
    }
    fn reflectance(&self, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        self.reflectance_of(wo.into(), c, mode).into()
    }
}

inventory::submit! {
    ModelRegistration {
        name: "AshikhminShirleyFull",
        description: "Ashikhmin-Shirley anisotropic Phong specular lobe with its coupled diffuse term",
        citation: "Ashikhmin, Shirley 2000, An Anisotropic Phong BRDF Model, JGT 5(2)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(AshikhminShirleyFull::from_params(p))),
        differentiable: Some(|p, _| Ok(Box::new(AshikhminShirleyFull::from_params(p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;

    fn full(rd: f64, r0: f64, nu: f64, nv: f64) -> AshikhminShirleyFull {
        AshikhminShirleyFull::new(vec![], Rgb::splat(rd), Rgb::splat(r0), nu, nv)
    }

    #[test]
    fn eval_matches_the_formula_and_bbm_reference_values() {
        let (i, o) = spec_directions();
        let m = full(0.5, 0.1, 32.0, 32.0);
        let d = m
            .eval(i, o, Component::DIFFUSE, TransportMode::Radiance)
            .r();
        let g = |z: f64| 1.0 - (1.0 - 0.5 * z).powi(5);
        assert!(rel_close(
            d,
            28.0 / (23.0 * PI) * 0.5 * 0.9 * g(i.z) * g(o.z),
            1e-12
        ));
        // Section 7 of the spec (float32 BBM).
        assert!(rel_close(d, 0.15848, 1e-5), "{d}");
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, 0.295425, 1e-5), "{f}");
        let r = m
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.550015, 1e-5), "{r}");
        let f = full(0.5, 0.1, 10.0, 100.0).eval(i, o, Component::ALL, TransportMode::Radiance);
        assert!(rel_close(f.r(), 0.299519, 1e-5), "{f:?}");
    }

    #[test]
    fn sample_pdf_is_the_mixture_pdf_of_the_returned_direction() {
        // BBM returns ps·pdf_s(spec direction) + pd·pdf_d(diffuse direction); at the spec's
        // reference point (o, u = (0.3, 0.7)) that is 0.207136, while the density of the
        // returned direction is what pdf() says. bbm's sample pdf is pdf().
        let m = full(0.5, 0.1, 32.0, 32.0);
        let (_, o) = spec_directions();
        let s = m
            .sample(o, [0.3, 0.7], Component::ALL, TransportMode::Radiance)
            .unwrap();
        assert_eq!(
            s.pdf,
            m.pdf(s.direction, o, Component::ALL, TransportMode::Radiance)
        );
        // ps = 0.3/(0.3 + 1.35): the mixture of the two densities of this direction.
        let ps = 0.3 / 1.65;
        let e = ps * m.lobe.pdf(s.direction, o) + (1.0 - ps) * s.direction.z / PI;
        assert!(rel_close(s.pdf, e, 1e-12));
        assert!((s.pdf - 0.207136).abs() > 1e-3);
    }

    #[test]
    fn weights_stay_in_zero_one_when_the_fresnel_sum_exceeds_one() {
        // ΣR0 = 2.4 > 1: BBM's diffuse weight ΣRd(1 − ΣR0) is negative.
        let m = full(0.9, 0.8, 20.0, 20.0);
        assert!((0.0..=1.0).contains(&m.p_spec));
        check_sample_pdf_consistency(&m);
        check_chi_square(&m, &[0.9, 0.5]);
    }

    #[test]
    fn sampling_matches_pdf() {
        for (rd, r0, nu, nv) in [
            (0.5, 0.1, 32.0, 32.0),
            (0.8, 0.3, 5.0, 50.0),
            (0.0, 0.2, 10.0, 10.0),
        ] {
            let m = full(rd, r0, nu, nv);
            check_sampling(&m, true, &[1.0, 0.5, 0.15]);
            check_chi_square_component(&m, &[0.7], Component::DIFFUSE);
            check_chi_square_component(&m, &[0.7], Component::SPECULAR);
        }
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("AshikhminShirleyFull");
    }
}
