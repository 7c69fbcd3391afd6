//! GGX: Walter, Marschner, Li & Torrance 2007, "Microfacet Models for Refraction through Rough
//! Surfaces" (EGSR), reflection only, with visible-normal sampling (Heitz 2018, JCGT 7(4)).
//!
//! f = albedo · D_GGX(h) G1(i) G1(o) F_cook(η, ½(i·h + o·h)) / (4 i.z o.z)
//! (uncorrelated Smith G). pdf = D G1(o, h) / (4 o.z). reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` α (0.1, [eps, 1]),
//! `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::models::common_params::{ETA, ROUGHNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::uncorrelated::Uncorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::ggx::Ggx;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[SPECULAR_ALBEDO, ROUGHNESS.describe("GGX α"), ETA];

/// The model over the number type `T`.
pub fn ggx<T: Real>(p: &dyn ParamsOf<T>) -> Microfacet<Ggx<T>, Uncorrelated, Cook<T>, T> {
    Microfacet::walter_cook(
        "GGX",
        p,
        Ggx::isotropic(p.scalar_of("roughness")),
        Uncorrelated,
    )
}

inventory::submit! {
    ModelRegistration {
        name: "GGX",
        description: "GGX microfacet reflection with visible-normal sampling",
        citation: "Walter, Marschner, Li, Torrance 2007, Microfacet Models for Refraction through Rough Surfaces, EGSR",
        params: PARAMS,
        build: |p, _| Ok(Box::new(ggx(p))),
        differentiable: Some(|p, _| Ok(Box::new(ggx(p)))),
        ..ModelRegistration::DEFAULT
    }
}
