//! CookTorranceWalter: Walter, Marschner, Li & Torrance 2007, "Microfacet Models for
//! Refraction through Rough Surfaces" (EGSR), reflection only, with the Beckmann NDF.
//!
//! f = albedo · D_B(h) G1(i) G1(o) F_cook(η, ½(i·h + o·h)) / (4 i.z o.z), with the normalised
//! Beckmann D_B and Walter's rational fit of the Beckmann Smith G1 (uncorrelated).
//! Sampling: exact Beckmann visible normals; pdf = D_B G1*(o) / (4 o.z) with the exact Smith
//! G1* (the true density of the samples; see models/ndf/beckmann.rs). reflectance ≈
//! albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` α (0.1, [eps, 1]), `eta` (index of
//! refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::models::cooktorrance::PARAMS;
use crate::models::fresnel::cook::Cook;
use crate::models::masking::uncorrelated::Uncorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::beckmann::Beckmann;
use crate::prelude::*;

/// The model over the number type `T`.
fn model<T: Real>(p: &dyn ParamsOf<T>) -> Microfacet<Beckmann<T>, Uncorrelated, Cook<T>, T> {
    Microfacet::walter_cook(
        "CookTorranceWalter",
        p,
        Beckmann::isotropic(p.scalar_of("roughness")),
        Uncorrelated,
    )
}

inventory::submit! {
    ModelRegistration {
        name: "CookTorranceWalter",
        description: "Beckmann microfacet reflection in Walter et al.'s form, visible-normal sampling",
        citation: "Walter, Marschner, Li, Torrance 2007, Microfacet Models for Refraction through Rough Surfaces, EGSR",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model(p))),
        differentiable: Some(|p, _| Ok(Box::new(model(p)))),
        ..ModelRegistration::DEFAULT
    }
}
