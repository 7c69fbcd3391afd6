//! The microfacet reflection base (Walter, Marschner, Li, Torrance 2007, "Microfacet Models for
//! Refraction through Rough Surfaces", EGSR), shared by every microfacet model:
//!
//! f(i, o) = albedo · D(h) G(i, o, h) F(½(i·h + o·h)) / (N · i.z · o.z),  h = normalize(i + o),
//!
//! with N the normalisation: 4 (Walter), π (Cook & Torrance 1982) or 1. The two dot products
//! are averaged so that eval stays reciprocal under round-off. Sampling draws a microfacet
//! normal m from the NDF and reflects `wo` about it; pdf = pdf_m(wo, h) / (4 |wo·h|).
//! The reflectance approximation treats the surface as a mirror: albedo · F(o.z) · 4 / N.

use crate::models::albedotable::{self, AlbedoTable};
use crate::models::fresnel::Fresnel;
use crate::models::masking::MaskingShadowing;
use crate::models::ndf::Ndf;
use crate::prelude::*;

/// What a wrapper that restores the energy a single-scattering microfacet lobe loses
/// (models/energycompensated.rs) needs from it; models give it through
/// [`Bsdf::microfacet_lobe`].
pub trait MicrofacetLobe: Send + Sync + std::fmt::Debug {
    /// D G / (4 i.z o.z): the lobe with Fresnel 1 and albedo 1 (0 unless both directions
    /// are above the horizon).
    fn white(&self, wi: DVec3, wo: DVec3) -> f64;
    /// The reflectance of one microfacet at the cosine `cos`: albedo times Fresnel.
    fn facet_reflectance(&self, cos: f64) -> Spectrum;
    /// The roughness (αx, αy) and the directional-albedo table of the lobe's NDF and masking
    /// family (built on first use); `None` where the family has none.
    fn albedo_table(&self) -> Option<(&'static AlbedoTable, [f64; 2])>;
}

/// Walter et al.'s normalisation constant (the 4 of 4 i.z o.z).
pub const WALTER: f64 = 4.0;
/// Cook & Torrance's constant (π), used with unnormalised or Cook-form NDFs.
pub const COOK: f64 = PI;

/// A microfacet reflection model with an NDF, a masking-shadowing term and a Fresnel term.
#[derive(Debug, Clone)]
pub struct Microfacet<D, G, F> {
    /// Registered name (for printing).
    pub name: &'static str,
    /// Parameter values in table order (for printing).
    pub values: Vec<ParamValue>,
    /// Overall RGB scale (1 for unscaled models).
    pub albedo: Spectrum,
    pub ndf: D,
    pub masking: G,
    pub fresnel: F,
    /// N in the denominator (see [`WALTER`], [`COOK`]).
    pub normalization: f64,
}

impl<D: Ndf, G: MaskingShadowing, F: Fresnel> Microfacet<D, G, F> {
    /// The unscaled specular value D G F / (N i.z o.z), for use by models that wrap the base.
    #[inline]
    pub fn eval_unscaled(&self, wi: DVec3, wo: DVec3) -> Spectrum {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Spectrum::ZERO;
        }
        let h = halfway(wi, wo);
        let d = self.ndf.d(h);
        if d == 0.0 {
            return Spectrum::ZERO;
        }
        let g = self.masking.g(&self.ndf, wi, wo, h);
        if g == 0.0 {
            return Spectrum::ZERO;
        }
        let f = self.fresnel.eval(0.5 * (wi.dot(h) + wo.dot(h)));
        // i.z·o.z may underflow near the horizon, where the exact value can also exceed the
        // f64 range and saturates.
        f * saturate(div_by_product(d * g / self.normalization, wi.z, wo.z))
    }

    /// Density of [`Microfacet::sample_direction`].
    #[inline]
    pub fn pdf_unscaled(&self, wi: DVec3, wo: DVec3) -> f64 {
        reflected_pdf(wi, wo, |wo, h| self.ndf.pdf(wo, h))
    }

    /// Sample `wi` by reflecting `wo` about a sampled microfacet normal.
    #[inline]
    pub fn sample_direction(&self, wo: DVec3, u: [f64; 2]) -> Option<BsdfSample> {
        sample_reflected(
            wo,
            u,
            |wo, u| self.ndf.sample(wo, u),
            |wi| self.pdf_unscaled(wi, wo),
        )
    }
}

/// The solid-angle density of `wi` when `wo` is reflected about a microfacet normal drawn
/// with density `normal_pdf(wo, m)`: p(h)/(4 |wo·h|) with h the half vector; 0 unless wi
/// and wo are above the horizon.
#[inline]
pub fn reflected_pdf(wi: DVec3, wo: DVec3, normal_pdf: impl FnOnce(DVec3, DVec3) -> f64) -> f64 {
    if wi.z <= 0.0 || wo.z <= 0.0 {
        return 0.0;
    }
    let h = halfway(wi, wo);
    let c = wo.dot(h).abs();
    if c == 0.0 {
        return 0.0;
    }
    saturate(normal_pdf(wo, h) / (4.0 * c))
}

/// Sample `wi` by reflecting `wo` about the microfacet normal `sample_normal(wo, u)` (none
/// for an invalid u, `wo` below the horizon or a failed normal), with density `pdf(wi)`.
#[inline]
pub fn sample_reflected(
    wo: DVec3,
    u: [f64; 2],
    sample_normal: impl FnOnce(DVec3, [f64; 2]) -> DVec3,
    pdf: impl FnOnce(DVec3) -> f64,
) -> Option<BsdfSample> {
    if !valid_u(u) || wo.z <= 0.0 {
        return None;
    }
    let m = sample_normal(wo, u);
    if m == DVec3::ZERO || !m.is_finite() {
        return None;
    }
    let wi = reflect(wo, m).normalize();
    Some(BsdfSample {
        direction: wi,
        pdf: pdf(wi),
        component: Component::SPECULAR,
    })
}

impl<D: Ndf + 'static, G: MaskingShadowing + 'static, F: Fresnel> MicrofacetLobe
    for Microfacet<D, G, F>
{
    fn white(&self, wi: DVec3, wo: DVec3) -> f64 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let h = halfway(wi, wo);
        let d = self.ndf.d(h);
        if d == 0.0 {
            return 0.0;
        }
        let g = self.masking.g(&self.ndf, wi, wo, h);
        saturate(div_by_product(d * g / WALTER, wi.z, wo.z))
    }
    fn facet_reflectance(&self, cos: f64) -> Spectrum {
        self.albedo * self.fresnel.eval(cos)
    }
    fn albedo_table(&self) -> Option<(&'static AlbedoTable, [f64; 2])> {
        let roughness = self.ndf.roughness()?;
        Some((albedotable::table(&self.ndf, &self.masking)?, roughness))
    }
}

impl<D: Ndf + 'static, G: MaskingShadowing + 'static, F: Fresnel + 'static> Bsdf
    for Microfacet<D, G, F>
{
    fn name(&self) -> &'static str {
        self.name
    }
    /// The lobe, where Walter's normalisation makes it a microfacet distribution and its NDF
    /// is of a one-parameter family ([`Ndf::roughness`]).
    fn microfacet_lobe(&self) -> Option<&dyn MicrofacetLobe> {
        (self.normalization == WALTER && self.ndf.roughness().is_some()).then_some(self)
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, _: Unit) -> Spectrum {
        if !c.has_specular() {
            return Spectrum::ZERO;
        }
        (self.eval_unscaled(wi, wo) * self.albedo).map(saturate)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: Unit) -> Option<BsdfSample> {
        if !c.has_specular() {
            return None;
        }
        self.sample_direction(wo, u)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, _: Unit) -> f64 {
        if !c.has_specular() {
            return 0.0;
        }
        self.pdf_unscaled(wi, wo)
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: Unit) -> Spectrum {
        if !c.has_specular() || wo.z <= 0.0 {
            return Spectrum::ZERO;
        }
        self.albedo * self.fresnel.eval(wo.z) * (4.0 / self.normalization)
    }
}
