//! The microfacet reflection base (Walter, Marschner, Li, Torrance 2007, "Microfacet Models for
//! Refraction through Rough Surfaces", EGSR), shared by every microfacet model:
//!
//! f(i, o) = albedo · D(h) G(i, o, h) F(½(i·h + o·h)) / (N · i.z · o.z),  h = normalize(i + o),
//!
//! with N the normalisation: 4 (Walter), π (Cook & Torrance 1982) or 1. The two dot products
//! are averaged so that eval stays reciprocal under round-off. Sampling draws a microfacet
//! normal m from the NDF and reflects `wo` about it; pdf = pdf_m(wo, h) / (4 |wo·h|).
//! The reflectance approximation treats the surface as a mirror: albedo · F(o.z) · 4 / N.

use crate::generic::{BsdfOf, ParamsOf};
use crate::math::rgb::Rgb;
use crate::math::{Real, V3};
use crate::models::albedotable;
use crate::models::fresnel::cook::Cook;
use crate::models::fresnel::{Fresnel, FresnelOf};
use crate::models::masking::MaskingShadowing;
use crate::models::ndf::{Distribution, FamilyVisitor, Ndf};
use crate::prelude::*;

/// Walter et al.'s normalisation constant (the 4 of 4 i.z o.z).
pub const WALTER: f64 = 4.0;
/// Cook & Torrance's constant (π), used with unnormalised or Cook-form NDFs.
pub const COOK: f64 = PI;

/// A microfacet reflection model with an NDF, a masking-shadowing term and a Fresnel term,
/// over the number type `T` (f64 for values, dual numbers for derivatives).
#[derive(Debug, Clone)]
pub struct Microfacet<D, G, F, T = f64> {
    /// Registered name (for printing).
    pub name: &'static str,
    /// Parameter values in table order (for printing).
    pub values: Vec<ParamValue>,
    /// Overall RGB scale (1 for unscaled models).
    pub albedo: Rgb<T>,
    pub ndf: D,
    pub masking: G,
    pub fresnel: F,
    /// N in the denominator (see [`WALTER`], [`COOK`]).
    pub normalization: f64,
}

impl<T: Real, D, G> Microfacet<D, G, Cook<T>, T> {
    /// A Walter-normalised lobe (N = 4) with Cook's Fresnel at the parameter `eta`, scaled by
    /// the parameter `albedo`: GGX, CookTorranceWalter, GGXHeitz and CookTorranceHeitz differ
    /// only in `name`, `ndf` and `masking`.
    pub fn walter_cook(name: &'static str, p: &dyn ParamsOf<T>, ndf: D, masking: G) -> Self {
        Microfacet {
            name,
            values: p.params().values().to_vec(),
            albedo: p.rgb_of("albedo"),
            ndf,
            masking,
            fresnel: Cook {
                eta: p.scalar_of("eta"),
            },
            normalization: WALTER,
        }
    }
}

impl<T: Real, D: Distribution<T>, G: MaskingShadowing, F: FresnelOf<T>> Microfacet<D, G, F, T> {
    /// The unscaled specular value D G F / (N i.z o.z), for use by models that wrap the base.
    #[inline(always)]
    pub fn eval_unscaled_of(&self, wi: V3<T>, wo: V3<T>) -> Rgb<T> {
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        if !above.any() {
            return Rgb::zero();
        }
        let h = wi.halfway(wo);
        let (shape, lit) = self.shape_of(wi, wo, h);
        let f = self.fresnel.fresnel((wi.dot(h) + wo.dot(h)) * 0.5);
        Rgb::select(above & lit, f * shape, Rgb::zero())
    }

    /// D G / (N i.z o.z) at the half vector h, and where D G is not 0 (for i and o above the
    /// horizon).
    #[inline(always)]
    fn shape_of(&self, wi: V3<T>, wo: V3<T>, h: V3<T>) -> (T, T::Mask) {
        let d = self.ndf.d_of(h);
        let g = self.masking.g_of(&self.ndf, wi, wo, h);
        // i.z·o.z may underflow near the horizon, where the exact value can also exceed the
        // f64 range and saturates.
        let shape = saturate(div_by_product(d * g / self.normalization, wi.z, wo.z));
        (shape, !d.eq(0.0) & !g.eq(0.0))
    }

    /// Density of [`Microfacet::sample_direction`].
    #[inline(always)]
    pub fn pdf_unscaled_of(&self, wi: V3<T>, wo: V3<T>) -> T {
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        if !above.any() {
            return T::from(0.0);
        }
        let h = wi.halfway(wo);
        let p = reflected_density(wi, wo, h, self.ndf.pdf_of(wo, h));
        T::select(above, p, T::from(0.0))
    }
}

impl<D: Ndf, G: MaskingShadowing, F: Fresnel> Microfacet<D, G, F> {
    /// The unscaled specular value D G F / (N i.z o.z), for use by models that wrap the base.
    #[inline]
    pub fn eval_unscaled(&self, wi: DVec3, wo: DVec3) -> Spectrum {
        self.eval_unscaled_of(wi.into(), wo.into()).into()
    }

    /// Density of [`Microfacet::sample_direction`].
    #[inline]
    pub fn pdf_unscaled(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.pdf_unscaled_of(wi.into(), wo.into())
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
    reflected_density(wi.into(), wo.into(), h.into(), normal_pdf(wo, h))
}

/// [`reflected_pdf`] over any number type.
#[inline(always)]
pub fn reflected_pdf_of<T: Real>(
    wi: V3<T>,
    wo: V3<T>,
    normal_pdf: impl FnOnce(V3<T>, V3<T>) -> T,
) -> T {
    let above = !(wi.z.le(0.0) | wo.z.le(0.0));
    if !above.any() {
        return T::from(0.0);
    }
    let h = wi.halfway(wo);
    let p = reflected_density(wi, wo, h, normal_pdf(wo, h));
    T::select(above, p, T::from(0.0))
}

/// The specular component's sample of a lobe that draws half vectors with `sample_half(u)`
/// and keeps its own solid-angle density `pdf(wi)` (Ward's and Ashikhmin & Shirley's, in log
/// form so that it does not overflow where the lobe is sharp, rather than
/// [`reflected_pdf`]); none for a request without the specular component.
#[inline]
pub fn sample_half_vector_lobe(
    wo: DVec3,
    u: [f64; 2],
    c: Component,
    sample_half: impl FnOnce([f64; 2]) -> DVec3,
    pdf: impl FnOnce(DVec3) -> f64,
) -> Option<BsdfSample> {
    if !c.has_specular() {
        return None;
    }
    sample_reflected(wo, u, |_, u| sample_half(u), pdf)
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

/// Queries of one view that the batch methods hand to the NDF at once (stack buffers).
const VIEW_RUN: usize = 64;

/// The length (at most [`VIEW_RUN`]) of the run of views from `wo[k]` on with its bits.
#[inline]
fn view_run(wo: &[DVec3], k: usize) -> usize {
    let bits = |v: DVec3| v.to_array().map(f64::to_bits);
    let b = bits(wo[k]);
    1 + wo[k + 1..]
        .iter()
        .take(VIEW_RUN - 1)
        .take_while(|&&v| bits(v) == b)
        .count()
}

impl<D: Ndf, G: MaskingShadowing, F: Fresnel> Microfacet<D, G, F> {
    /// [`Microfacet::sample_direction`] for up to [`VIEW_RUN`] u at one view, the NDF's
    /// per-view work done once ([`Ndf::sample_many`], [`Ndf::pdf_many`]): the same bits.
    fn sample_one_view(&self, wo: DVec3, u: &[[f64; 2]], out: &mut [Option<BsdfSample>]) {
        let n = u.len();
        if wo.z <= 0.0 {
            return out.fill(None);
        }
        // An invalid u draws nothing (and is not handed to the NDF).
        let mut uu = [[0.5; 2]; VIEW_RUN];
        for (d, &u) in uu.iter_mut().zip(u) {
            if valid_u(u) {
                *d = u;
            }
        }
        let mut m = [DVec3::ZERO; VIEW_RUN];
        self.ndf.sample_many(wo, &uu[..n], &mut m[..n]);
        let mut wi = [DVec3::Z; VIEW_RUN];
        let mut h = [DVec3::Z; VIEW_RUN];
        for j in 0..n {
            if m[j] != DVec3::ZERO && m[j].is_finite() {
                wi[j] = reflect(wo, m[j]).normalize();
                h[j] = halfway(wi[j], wo);
            }
        }
        let mut p = [0.0; VIEW_RUN];
        self.ndf.pdf_many(wo, &h[..n], &mut p[..n]);
        for j in 0..n {
            let drawn = valid_u(u[j]) && m[j] != DVec3::ZERO && m[j].is_finite();
            out[j] = drawn.then(|| BsdfSample {
                direction: wi[j],
                pdf: reflected_density(wi[j].into(), wo.into(), h[j].into(), p[j]),
                component: Component::SPECULAR,
            });
        }
    }

    /// [`Microfacet::pdf_unscaled`] for up to [`VIEW_RUN`] pairs of one view (the same bits).
    fn pdf_one_view(&self, wi: &[DVec3], wo: DVec3, out: &mut [f64]) {
        let n = wi.len();
        if wo.z <= 0.0 {
            return out.fill(0.0);
        }
        let mut h = [DVec3::Z; VIEW_RUN];
        for (h, &wi) in h.iter_mut().zip(wi) {
            *h = halfway(wi, wo);
        }
        let mut p = [0.0; VIEW_RUN];
        self.ndf.pdf_many(wo, &h[..n], &mut p[..n]);
        for j in 0..n {
            out[j] = reflected_density(wi[j].into(), wo.into(), h[j].into(), p[j]);
        }
    }
}

/// [`reflected_pdf`] given the half vector h of (wi, wo) and the normal density p at h, for
/// wo above the horizon (the batch paths compute p for many h at once).
#[inline(always)]
fn reflected_density<T: Real>(wi: V3<T>, wo: V3<T>, h: V3<T>, p: T) -> T {
    let c = wo.dot(h).abs();
    let zero = wi.z.le(0.0) | c.eq(0.0);
    T::select(zero, T::from(0.0), saturate(p / (c * 4.0)))
}

/// Hands the family's f64 member to the table of its NDF and `G` (models/albedotable.rs).
struct FamilyTable<'a, G>(&'a G);

impl<G: MaskingShadowing + 'static> FamilyVisitor for FamilyTable<'_, G> {
    type Output = Option<&'static albedotable::AlbedoTable>;
    fn visit<N: Ndf + 'static>(self, member: &N) -> Self::Output {
        albedotable::table(member, self.0)
    }
}

impl<T, D, G, F> MicrofacetLobeOf<T> for Microfacet<D, G, F, T>
where
    T: Real,
    D: Distribution<T> + Send + Sync,
    G: MaskingShadowing + 'static,
    F: FresnelOf<T> + Send + Sync,
{
    fn white_of(&self, wi: V3<T>, wo: V3<T>) -> T {
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        if !above.any() {
            return T::from(0.0);
        }
        // The normalisation is Walter's wherever the lobe is exposed (microfacet_lobe_of).
        let (shape, lit) = self.shape_of(wi, wo, wi.halfway(wo));
        T::select(above & lit, shape, T::from(0.0))
    }
    fn facet_reflectance_of(&self, cos: T) -> Rgb<T> {
        self.albedo * self.fresnel.fresnel(cos)
    }
    fn albedo_table_of(&self) -> Option<(&'static dyn DirectionalAlbedoOf<T>, [T; 2])> {
        let roughness = self.ndf.roughness_of()?;
        let table = self.ndf.visit_family(FamilyTable(&self.masking))??;
        Some((table, roughness))
    }
}

impl<D: Ndf + 'static, G: MaskingShadowing + 'static, F: Fresnel + 'static> Bsdf
    for Microfacet<D, G, F>
{
    fn name(&self) -> &'static str {
        self.name
    }
    fn microfacet_lobe(&self) -> Option<&dyn MicrofacetLobeOf<f64>> {
        self.microfacet_lobe_of()
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.has_specular() {
            return None;
        }
        self.sample_direction(wo, u)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, mode)
    }
    /// By runs of one view (a plot's, a check's): see [`Microfacet::sample_one_view`].
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        _: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        debug_assert!(wo.len() == u.len() && u.len() == out.len());
        if !c.has_specular() {
            return out.fill(None);
        }
        let mut k = 0;
        while k < wo.len() {
            let n = view_run(wo, k);
            self.sample_one_view(wo[k], &u[k..k + n], &mut out[k..k + n]);
            k += n;
        }
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        _: TransportMode,
        out: &mut [f64],
    ) {
        debug_assert!(wi.len() == wo.len() && wo.len() == out.len());
        if !c.has_specular() {
            return out.fill(0.0);
        }
        let mut k = 0;
        while k < wo.len() {
            let n = view_run(wo, k);
            self.pdf_one_view(&wi[k..k + n], wo[k], &mut out[k..k + n]);
            k += n;
        }
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.has_specular() || wo.z <= 0.0 {
            return Spectrum::ZERO;
        }
        Spectrum::from(self.albedo) * self.fresnel.eval(wo.z) * (4.0 / self.normalization)
    }
}

impl<T, D, G, F> BsdfOf<T> for Microfacet<D, G, F, T>
where
    T: Real,
    D: Distribution<T> + Send + Sync,
    G: MaskingShadowing + 'static,
    F: FresnelOf<T> + Send + Sync,
{
    #[inline(always)]
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if !c.has_specular() {
            return Rgb::zero();
        }
        (self.eval_unscaled_of(wi, wo) * self.albedo).map(saturate)
    }
    #[inline(always)]
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        if !c.has_specular() {
            return T::from(0.0);
        }
        self.pdf_unscaled_of(wi, wo)
    }
    #[inline(always)]
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = wo.z.gt(0.0);
        if !c.has_specular() || !above.any() {
            return Rgb::zero();
        }
        let r = self.albedo * self.fresnel.fresnel(wo.z) * T::from(4.0 / self.normalization);
        Rgb::select(above, r, Rgb::zero())
    }
    /// The lobe, where Walter's normalisation makes it a microfacet distribution and its NDF
    /// is of a one-parameter family ([`Distribution::roughness_of`]).
    fn microfacet_lobe_of(&self) -> Option<&dyn MicrofacetLobeOf<T>> {
        let tabulated = self.normalization == WALTER && self.ndf.roughness_of().is_some();
        tabulated.then_some(self)
    }
}
