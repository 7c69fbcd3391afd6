//! CookTorranceHeitz: anisotropic Beckmann microfacet reflection with height-correlated
//! masking-shadowing, Heitz 2014, "Understanding the Masking-Shadowing Function in
//! Microfacet-Based BRDFs", JCGT 3(2).
//!
//! f = albedo · D_B(h) G(i, o, h) F_cook(η, ½(i·h + o·h)) / (4 i.z o.z), with
//! D_B = exp(−((h.x/αx)² + (h.y/αy)²)/cos²θ)/(π αx αy cos⁴θ) and
//! G = G1(i) G1(o)/(G1(i) + G1(o) − G1(i) G1(o)), G1 Walter's rational fit at
//! a = v.z/√(v.x²αx² + v.y²αy²) (as BBM). Sampling: exact anisotropic Beckmann visible
//! normals; pdf = D_B G1*(o)/(4 o.z) with the exact anisotropic Smith G1*.
//! reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` (αx, αy) (2-vector, 0.1, [eps, 1]),
//! `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::models::common_params::{ETA, ROUGHNESS_XY, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::heightcorrelated::HeightCorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::beckmann::Beckmann;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ROUGHNESS_XY.describe("Beckmann roughness (αx, αy)"),
    ETA,
];

/// The model over the number type `T`.
fn model<T: Real>(p: &dyn ParamsOf<T>) -> Microfacet<Beckmann<T>, HeightCorrelated, Cook<T>, T> {
    let [ax, ay] = p.vec2_of("roughness");
    Microfacet::walter_cook(
        "CookTorranceHeitz",
        p,
        Beckmann::anisotropic(ax, ay),
        HeightCorrelated,
    )
}

inventory::submit! {
    ModelRegistration {
        name: "CookTorranceHeitz",
        description: "anisotropic Beckmann microfacet reflection, height-correlated masking",
        citation: "Heitz 2014, Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs, JCGT 3(2)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model(p))),
        differentiable: Some(|p, _| Ok(Box::new(model(p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}
