//! Phong: the modified (energy-normalised) Phong model of Lafortune & Willems 1994, "Using the
//! Modified Phong Reflectance Model for Physically Based Rendering" (Report CW 197,
//! KU Leuven).
//!
//! f(i, o) = albedo · (n + 2)/(2π) · max(r·o, 0)ⁿ for i.z ≥ 0 and o.z ≥ 0, with r = (−i.x, −i.y,
//! i.z) the mirror direction of i (specular component). Sampling draws a cosⁿ lobe about the
//! mirror direction of `wo`: cos α = u1^(1/(n+1)), φ = 2π u0, mapped with Duff et al.'s
//! orthonormal basis; pdf = (n + 1)/(2π) · cosⁿα (directions below the horizon are returned with
//! pdf 0). reflectance = albedo (exact at normal incidence only).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `sharpness` n (32, [0, FLT_MAX]).
//!
//! The lobe ([`PhongLobe`]) and the parameter table are shared with `NganBlinnPhong`.

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::common_params::{SHARPNESS, SPECULAR_ALBEDO};
use crate::models::directsample::{below_horizon, sample_specular};
use crate::prelude::*;

/// Parameter table of Phong and NganBlinnPhong.
pub const PARAMS: &[ParamSpec] = &[SPECULAR_ALBEDO, SHARPNESS];

/// A normalised cosⁿ lobe about an axis: density (n + 1)/(2π) cosⁿα over the sphere of
/// directions (the part behind the axis has density 0). Shared by Phong and Lafortune; over
/// the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhongLobe<T = f64> {
    /// The exponent n ≥ 0.
    pub n: T,
}

impl<T: Real> PhongLobe<T> {
    /// Density of a direction at cosine `cos_alpha` from the lobe axis.
    #[inline(always)]
    pub fn density_of(&self, cos_alpha: T) -> T {
        // The sampler never produces directions behind the axis (not even for n = 0).
        let p = (self.n + 1.0) / (2.0 * PI) * cos_alpha.min(T::from(1.0)).powf_nonneg(self.n);
        T::select(cos_alpha.lt(0.0), T::from(0.0), p)
    }
}

impl PhongLobe {
    /// [`PhongLobe::density_of`] on f64.
    #[inline]
    pub fn density(&self, cos_alpha: f64) -> f64 {
        self.density_of(cos_alpha)
    }

    /// A direction of the lobe about the unit `axis` (φ = 2π u0, cos α = u1^(1/(n+1))).
    #[inline]
    pub fn sample(&self, axis: DVec3, u: [f64; 2]) -> DVec3 {
        let (s, c) = (2.0 * PI * u[0]).sin_cos();
        let cos_t = u[1].powf(1.0 / (self.n + 1.0));
        let sin_t = safe_sqrt(1.0 - cos_t * cos_t);
        let local = DVec3::new(c * sin_t, s * sin_t, cos_t);
        Frame::from_normal(axis).to_world(local).normalize()
    }
}

/// The modified Phong model (also registered as NganBlinnPhong), over the number type `T`.
#[derive(Debug, Clone)]
pub struct Phong<T = f64> {
    pub name: &'static str,
    pub albedo: Rgb<T>,
    pub lobe: PhongLobe<T>,
}

impl<T: Real> Phong<T> {
    /// Build from the [`PARAMS`] table under the registered `name`.
    pub fn from_params(name: &'static str, p: &dyn ParamsOf<T>) -> Self {
        Phong {
            name,
            albedo: p.rgb_of("albedo"),
            lobe: PhongLobe {
                n: p.scalar_of("sharpness"),
            },
        }
    }
}

/// cos α between the mirror direction of `wi` and `wo`.
#[inline(always)]
fn cos_alpha<T: Real>(wi: V3<T>, wo: V3<T>) -> T {
    V3::new(-wi.x, -wi.y, wi.z).dot(wo)
}

impl<T: Real> BsdfOf<T> for Phong<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let below = below_horizon(wi, wo);
        if !c.has_specular() || below.all() {
            return Rgb::zero();
        }
        let ca = clamp_of(cos_alpha(wi, wo), 0.0, 1.0);
        let n = self.lobe.n;
        let f = self.albedo * ((n + 2.0) / (2.0 * PI) * ca.powf_nonneg(n));
        Rgb::select(below, Rgb::zero(), f)
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        let below = below_horizon(wi, wo);
        if !c.has_specular() || below.all() {
            return T::from(0.0);
        }
        let p = self.lobe.density_of(cos_alpha(wi, wo));
        T::select(below, T::from(0.0), p)
    }
    fn reflectance_of(&self, _: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if c.has_specular() {
            self.albedo
        } else {
            Rgb::zero()
        }
    }
}

impl Bsdf for Phong {
    fn name(&self) -> &'static str {
        self.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![
            ParamValue::Rgb(self.albedo.0),
            ParamValue::Scalar(self.lobe.n),
        ]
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
        sample_specular(
            u,
            c,
            |u| Some(self.lobe.sample(reflect_z(wo), u)),
            |wi| self.pdf(wi, wo, c, unit),
        )
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, mode)
    }
    fn reflectance(&self, _: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_specular() {
            self.albedo.into()
        } else {
            Spectrum::ZERO
        }
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Phong",
        description: "energy-normalised modified Phong lobe about the mirror direction",
        citation: "Lafortune, Willems 1994, Using the Modified Phong Reflectance Model for Physically Based Rendering, Report CW 197, KU Leuven",
        params: PARAMS,
        build: |p, _| Ok(Box::new(Phong::from_params("Phong", p))),
        differentiable: Some(|p, _| Ok(Box::new(Phong::from_params("Phong", p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;

    fn phong(n: f64) -> Phong {
        Phong {
            name: "Phong",
            albedo: Spectrum::splat(0.5).into(),
            lobe: PhongLobe { n },
        }
    }

    #[test]
    fn eval_is_the_normalised_lobe_about_the_mirror_direction() {
        // At the exact mirror direction cos α = 1: f = albedo (n + 2)/(2π).
        let o = DVec3::new(0.6, 0.0, 0.8);
        let i = DVec3::new(-0.6, 0.0, 0.8);
        let f = phong(10.0).eval(i, o, Component::ALL, TransportMode::Radiance);
        assert!((f.r() - 0.5 * 12.0 / (2.0 * PI)).abs() < 1e-12);
        // Section 7 of the spec: Phong() at its reference directions.
        let (i, o) = spec_directions();
        let f = phong(32.0).eval(i, o, Component::ALL, TransportMode::Radiance);
        assert!((f.r() / 1.85681 - 1.0).abs() < 1e-5, "{f:?}");
        let f = phong(10.0).eval(i, o, Component::ALL, TransportMode::Radiance);
        assert!((f.r() / 0.848941 - 1.0).abs() < 1e-5, "{f:?}");
        assert!(
            (phong(10.0).pdf(i, o, Component::ALL, TransportMode::Radiance) / 1.55639 - 1.0).abs()
                < 1e-5
        );
    }

    #[test]
    fn sampling_matches_pdf() {
        for n in [0.0, 3.0, 20.0] {
            let m = phong(n);
            check_sampling(&m, true, &[0.0, 0.5, 0.9]);
        }
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("Phong");
    }
}
