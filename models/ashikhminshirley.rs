//! AshikhminShirley: the specular term of Ashikhmin & Shirley 2000, "An Anisotropic Phong BRDF
//! Model" (JGT 5(2)).
//!
//! With h = normalize(i + o) and sharpness (nu, nv):
//! f(i, o) = √((nu + 1)(nv + 1))/(8π) · h.z^e · F(h·i) / ((h·i) · max(i.z, o.z)),
//! e = (nu h.x² + nv h.y²)/(1 − h.z²), for i.z, o.z > 0 (specular component), with Schlick's
//! Fresnel F(c) = R0 + (1 − R0)(1 − c)⁵.
//!
//! Sampling (the paper's eq. 9–10): φ = atan(√((nu + 1)/(nv + 1)) tan(2πu0)) in the quadrant
//! of 2πu0, cos θh = u1^(1/(nu cos²φ + nv sin²φ + 1)), i = reflect(o, h). This draws h with the
//! exactly normalised density √((nu + 1)(nv + 1))/(2π) · h.z^e, so pdf(i) = that /(4 h·i)
//! (0 below the horizon). reflectance ≈ F(o.z).
//!
//! Parameters: `fresnelReflectance` R0 (RGB, 0.1, [0, 1]), `sharpness` (nu, nv) (32 each,
//! [0, FLT_MAX]).
//!
//! The lobe ([`AsLobe`]) is generic over its Fresnel term and shared by AshikhminShirleyFull,
//! LowAshikhminShirley (Cook-Torrance Fresnel) and NganAshikhminShirley (isotropic). It is
//! written over bbm's number type (exact derivatives, docs/gradients.md); its pdf's guards
//! and its sampling are the half-vector lobe's shared with Ward (models/halfvectorlobe.rs).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::fresnel::schlick::Schlick;
use crate::models::fresnel::{Fresnel, FresnelOf};
use crate::models::halfvectorlobe::{HalfVectorLobe, HalfVectorSampler};
use crate::models::scaled::Scaled;
use crate::models::ward::exp_capped;
use crate::prelude::*;

/// `fresnelReflectance` as an RGB R0 (AshikhminShirley, AshikhminShirleyFull).
pub const R0_RGB: ParamSpec = ParamSpec::rgb(
    "fresnelReflectance",
    0.1,
    0.0,
    1.0,
    ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
)
.describe("Fresnel reflectance at normal incidence R0");

/// `sharpness` as (nu, nv).
pub const SHARPNESS_VEC2: ParamSpec = ParamSpec::vec2(
    "sharpness",
    [32.0, 32.0],
    0.0,
    FLT_MAX,
    ParamFlags::SPECULAR_PARAM.union(ParamFlags::ROUGHNESS),
)
.typical(1.0, 10000.0)
.describe("Phong exponents (nu, nv) along x and y");

const PARAMS: &[ParamSpec] = &[R0_RGB, SHARPNESS_VEC2];

/// The Ashikhmin-Shirley specular lobe with Fresnel term `F`, over the number type `T`.
#[derive(Debug, Clone)]
pub struct AsLobe<F, T = f64> {
    pub nu: T,
    pub nv: T,
    /// Use the isotropic forms (exponent n, normalisation n + 1); requires nu = nv.
    pub isotropic: bool,
    pub fresnel: F,
}

impl<F, T: Real> AsLobe<F, T> {
    /// Anisotropic lobe.
    pub fn anisotropic(nu: T, nv: T, fresnel: F) -> Self {
        AsLobe {
            nu,
            nv,
            isotropic: false,
            fresnel,
        }
    }
    /// Isotropic lobe.
    pub fn isotropic(n: T, fresnel: F) -> Self {
        AsLobe {
            nu: n,
            nv: n,
            isotropic: true,
            fresnel,
        }
    }

    /// The exponent e(h) = (nu h.x² + nv h.y²)/(h.x² + h.y²) (n for the isotropic lobe).
    #[inline(always)]
    fn exponent(&self, h: V3<T>) -> T {
        if self.isotropic {
            return self.nu;
        }
        let (x2, y2) = (h.x * h.x, h.y * h.y);
        let s = x2 + y2;
        // At h = ẑ, h.z^e = 1 for any e.
        T::select(s.gt(0.0), (self.nu * x2 + self.nv * y2) / s, T::from(0.0))
    }

    /// ln √((nu + 1)(nv + 1)) (ln(n + 1) for the isotropic lobe).
    #[inline(always)]
    fn ln_norm(&self) -> T {
        if self.isotropic {
            (self.nu + 1.0).ln()
        } else {
            ((self.nu + 1.0).ln() + (self.nv + 1.0).ln()) * 0.5
        }
    }
}

impl<F: FresnelOf<T>, T: Real> AsLobe<F, T> {
    /// The specular value (i.z, o.z > 0, else 0).
    #[inline(always)]
    pub fn eval_of(&self, wi: V3<T>, wo: V3<T>) -> Rgb<T> {
        let below = wi.z.le(0.0) | wo.z.le(0.0);
        if below.all() {
            return Rgb::zero();
        }
        let h = wi.halfway(wo);
        let hi = h.dot(wi);
        let none = below | hi.le(0.0) | h.z.le(0.0);
        if none.all() {
            return Rgb::zero();
        }
        let ln_s = self.ln_norm() - (8.0 * PI).ln() + self.exponent(h) * h.z.ln()
            - hi.ln()
            - wi.z.max(wo.z).ln();
        let f = self.fresnel.fresnel(hi) * exp_capped(ln_s);
        Rgb::select(none, Rgb::zero(), f)
    }

    /// Approximate albedo F(o.z) (o.z > 0, else 0).
    #[inline(always)]
    pub fn reflectance_of(&self, wo: V3<T>) -> Rgb<T> {
        let above = wo.z.gt(0.0);
        if !above.any() {
            return Rgb::zero();
        }
        Rgb::select(above, self.fresnel.fresnel(wo.z), Rgb::zero())
    }
}

impl<F, T: Real> HalfVectorLobe<T> for AsLobe<F, T> {
    /// ln(p_h(h)/(4 h·i)) with p_h(h) = √((nu + 1)(nv + 1))/(2π) · h.z^e.
    #[inline(always)]
    fn ln_pdf(&self, h: V3<T>, hi: T) -> T {
        self.ln_norm() - (2.0 * PI).ln() + self.exponent(h) * h.z.ln() - (hi * 4.0).ln()
    }
}

impl<F> HalfVectorSampler for AsLobe<F> {
    /// Half-vector sample (the paper's eq. 9–10).
    #[inline]
    fn sample_half(&self, u: [f64; 2]) -> DVec3 {
        let t = 2.0 * PI * u[0];
        let (cs, exponent) = if self.isotropic {
            let (s, c) = t.sin_cos();
            (DVec2::new(c, s), self.nu)
        } else {
            // tan φ = √((nu + 1)/(nv + 1)) tan t, in the quadrant of t.
            let (s, c) = t.sin_cos();
            let phi = ((self.nu + 1.0).sqrt() * s).atan2((self.nv + 1.0).sqrt() * c);
            let (s, c) = phi.sin_cos();
            (DVec2::new(c, s), self.nu * c * c + self.nv * s * s)
        };
        let cos_t = u[1].powf(1.0 / (exponent + 1.0));
        let sin_t = safe_sqrt(1.0 - cos_t * cos_t);
        DVec3::new(cs.x * sin_t, cs.y * sin_t, cos_t)
    }
}

impl<F: Fresnel> AsLobe<F> {
    /// [`AsLobe::eval_of`] on f64.
    #[inline]
    pub fn eval(&self, wi: DVec3, wo: DVec3) -> Spectrum {
        self.eval_of(wi.into(), wo.into()).into()
    }
    /// [`AsLobe::reflectance_of`] on f64.
    #[inline]
    pub fn reflectance(&self, wo: DVec3) -> Spectrum {
        self.reflectance_of(wo.into()).into()
    }
}

/// The specular-only Ashikhmin-Shirley model with Fresnel term `F`, over the number type `T`.
#[derive(Debug, Clone)]
pub struct AshikhminShirley<F, T = f64> {
    pub name: &'static str,
    pub values: Vec<ParamValue>,
    pub lobe: AsLobe<F, T>,
}

impl<T: Real> AshikhminShirley<Schlick<T>, T> {
    /// The registered model over the number type `T`.
    fn new(p: &dyn ParamsOf<T>) -> Self {
        let [nu, nv] = p.vec2_of("sharpness");
        AshikhminShirley {
            name: "AshikhminShirley",
            values: p.params().values().to_vec(),
            lobe: AsLobe::anisotropic(
                nu,
                nv,
                Schlick {
                    r0: p.rgb_of("fresnelReflectance"),
                },
            ),
        }
    }
}

/// The isotropic lobe of the parameter `sharpness` with the Fresnel term `fresnel`, scaled by
/// the parameter `albedo` (NganAshikhminShirley, LowAshikhminShirley).
pub fn scaled_isotropic<F, T: Real>(
    name: &'static str,
    p: &dyn ParamsOf<T>,
    fresnel: F,
) -> Scaled<AshikhminShirley<F, T>, Rgb<T>> {
    Scaled {
        name,
        values: p.params().values().to_vec(),
        albedo: p.rgb_of("albedo"),
        inner: AshikhminShirley {
            name,
            values: vec![],
            lobe: AsLobe::isotropic(p.scalar_of("sharpness"), fresnel),
        },
    }
}

impl<F: FresnelOf<T> + Send + Sync, T: Real> BsdfOf<T> for AshikhminShirley<F, T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if !c.has_specular() {
            return Rgb::zero();
        }
        self.lobe.eval_of(wi, wo)
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        if !c.has_specular() {
            return T::from(0.0);
        }
        self.lobe.pdf_of(wi, wo)
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if !c.has_specular() {
            return Rgb::zero();
        }
        self.lobe.reflectance_of(wo)
    }
}

impl<F: Fresnel + 'static> Bsdf for AshikhminShirley<F> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        self.lobe.sample_specular(wo, u, c)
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
        name: "AshikhminShirley",
        description: "anisotropic Phong specular lobe with Schlick Fresnel (Ashikhmin-Shirley)",
        citation: "Ashikhmin, Shirley 2000, An Anisotropic Phong BRDF Model, JGT 5(2)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(AshikhminShirley::new(p))),
        differentiable: Some(|p, _| Ok(Box::new(AshikhminShirley::new(p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::testing::*;

    pub fn as_model(nu: f64, nv: f64) -> AshikhminShirley<Schlick> {
        AshikhminShirley {
            name: "AshikhminShirley",
            values: vec![],
            lobe: AsLobe::anisotropic(
                nu,
                nv,
                Schlick {
                    r0: Spectrum::splat(0.1).into(),
                },
            ),
        }
    }

    #[test]
    fn eval_matches_the_formula_and_bbm_reference_values() {
        let (i, o) = spec_directions();
        let m = as_model(10.0, 100.0);
        let h = (i + o).normalize();
        let e = (10.0 * h.x * h.x + 100.0 * h.y * h.y) / (1.0 - h.z * h.z);
        let hi = h.dot(i);
        let f_s = 0.1 + 0.9 * (1.0 - hi).powi(5);
        let expect =
            (11.0f64 * 101.0).sqrt() / (8.0 * PI) * h.z.powf(e) * f_s / (hi * i.z.max(o.z));
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, expect, 1e-12), "{f} vs {expect}");
        // Section 7 of the spec (float32 BBM).
        assert!(rel_close(f, 0.141038, 1e-5), "{f}");
        assert!(rel_close(
            m.pdf(i, o, Component::ALL, TransportMode::Radiance),
            1.33612,
            1e-5
        ));
        let d = as_model(32.0, 32.0);
        assert!(rel_close(
            d.eval(i, o, Component::ALL, TransportMode::Radiance).r(),
            0.136944,
            1e-5
        ));
        assert!(rel_close(
            d.pdf(i, o, Component::ALL, TransportMode::Radiance),
            1.29733,
            1e-5
        ));
        let r = d
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.100015, 1e-5), "{r}");
    }

    #[test]
    fn isotropic_lobe_equals_anisotropic_with_equal_exponents() {
        let f = Schlick {
            r0: Spectrum::splat(0.3).into(),
        };
        let a = AsLobe::anisotropic(20.0, 20.0, f);
        let b = AsLobe::isotropic(20.0, f);
        let (i, o) = spec_directions();
        assert!(rel_close(a.eval(i, o).r(), b.eval(i, o).r(), 1e-12));
        assert!(rel_close(a.pdf(i, o), b.pdf(i, o), 1e-12));
    }

    #[test]
    fn sampling_matches_pdf() {
        for (nu, nv) in [(20.0, 20.0), (5.0, 60.0), (0.0, 3.0)] {
            let m = as_model(nu, nv);
            check_sampling(&m, nu >= 5.0, &[1.0, 0.6, 0.2]);
        }
        let m = AshikhminShirley {
            name: "AshikhminShirley",
            values: vec![],
            lobe: AsLobe::isotropic(
                15.0,
                Schlick {
                    r0: Spectrum::splat(0.1).into(),
                },
            ),
        };
        check_sample_pdf_consistency(&m);
        check_chi_square(&m, &[0.8, 0.3]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("AshikhminShirley");
    }
}
