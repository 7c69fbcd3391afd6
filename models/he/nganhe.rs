//! NganHe: the He et al. 1991 BRDF in the form fitted by Ngan, Durand & Matusik.
//!
//! A. Ngan, F. Durand, W. Matusik, 2005, "Experimental Analysis of BRDF Models", EGSR; model:
//! X. D. He, K. E. Torrance, F. X. Sillion, D. P. Greenberg, 1991, "A Comprehensive Physical
//! Model for Light Reflection", SIGGRAPH '91.
//!
//! f = albedo · f_HeWestin with the real Fresnel term F_cook(η, cos θ_h) instead of the complex
//! one (BBM: Ngan's He "likely uses the Westin formulation but with non-complex eta"); see
//! [`super`] for the terms. Sampling uses the unscaled model's table;
//! reflectance = albedo · F_cook(η, o.z)·4/π.
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` σ0 (µm, 0.18), `autocorrelation`
//! τ (µm, 3), `eta` (real index of refraction, 1.3, [1, 5]).

use super::{HeBase, HE_WESTIN, NGAN_PARAMS};
use crate::generic::{BsdfOf, ParamsOf};
use crate::models::fresnel::cook::Cook;
use crate::models::he::series::SeriesReal;
use crate::models::scaled::Scaled;
use crate::prelude::*;

/// The unscaled He lobe of NganHe over the number type `T`.
fn lobe<T: Real>(p: &dyn ParamsOf<T>) -> HeBase<Cook<T>, T> {
    HeBase::new(
        "NganHe",
        p.params().values()[1..].to_vec(),
        p.scalar_of("roughness"),
        p.scalar_of("autocorrelation"),
        Cook {
            eta: p.scalar_of("eta"),
        },
        HE_WESTIN,
    )
}

fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
    Ok(Box::new(Scaled {
        name: "NganHe",
        values: p.values().to_vec(),
        albedo: p.rgb("albedo"),
        inner: lobe(p),
    }))
}

/// NganHe over the number type `T`: [`Scaled`]'s products (eval and reflectance times the
/// albedo, the lobe's pdf) over the lobe written once.
struct NganHeOf<T> {
    albedo: Rgb<T>,
    lobe: HeBase<Cook<T>, T>,
}

impl<T: SeriesReal> BsdfOf<T> for NganHeOf<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T> {
        self.lobe.eval_of(wi, wo, c, mode) * self.albedo
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> T {
        self.lobe.pdf_of(wi, wo, c, mode)
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T> {
        self.lobe.reflectance_of(wo, c, mode) * self.albedo
    }
}

/// The model over dual numbers (for its derivatives).
fn differentiable<T: SeriesReal>(p: &dyn ParamsOf<T>) -> NganHeOf<T> {
    NganHeOf {
        albedo: p.rgb_of("albedo"),
        lobe: lobe(p),
    }
}

inventory::submit! {
    ModelRegistration {
        name: "NganHe",
        description: "He BRDF (Westin form, real index) with an albedo, as fitted by Ngan et al.",
        citation: "Ngan, Durand, Matusik 2005, Experimental Analysis of BRDF Models, EGSR; He, Torrance, Sillion, Greenberg 1991, SIGGRAPH",
        params: NGAN_PARAMS,
        build,
        differentiable: Some(|p, _| Ok(Box::new(differentiable(p)))),
        ..ModelRegistration::DEFAULT
    }
}
