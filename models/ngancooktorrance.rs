//! NganCookTorrance: the Cook-Torrance model as fitted by Ngan, Durand & Matusik 2005,
//! "Experimental Analysis of BRDF Models" (EGSR), in BBM's form.
//!
//! f = albedo · D_B(h) G_vgroove(i, o, h) F_schlick(R0, ½(i·h + o·h)) / (π i.z o.z), with the
//! normalised Beckmann D_B (so the model carries 1/π²), the V-groove masking of Torrance &
//! Sparrow 1967 and Schlick's Fresnel (Schlick 1994). Sampling: exact Beckmann visible
//! normals; pdf = D_B G1*(o)/(4 o.z) (exact Smith G1*). reflectance ≈ albedo·4 F(R0, o.z)/π.
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` α (0.1, [eps, 1]), `eta` — despite
//! the name the normal-incidence reflectance R0 (scalar, 0.1, [0, 1]), as in BBM.

use crate::generic::ParamsOf;
use crate::models::common_params::{ROUGHNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::schlick::Schlick;
use crate::models::masking::vgroove::VGroove;
use crate::models::microfacet::{Microfacet, COOK};
use crate::models::ndf::beckmann::Beckmann;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ROUGHNESS.describe("Beckmann roughness α"),
    ParamSpec::scalar(
        "eta",
        0.1,
        0.0,
        1.0,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
    )
    .describe("normal-incidence reflectance R0 (named eta as in BBM)"),
];

/// The model over the number type `T`.
fn model<T: Real>(p: &dyn ParamsOf<T>) -> Microfacet<Beckmann<T>, VGroove, Schlick<T>, T> {
    Microfacet {
        name: "NganCookTorrance",
        values: p.params().values().to_vec(),
        albedo: p.rgb_of("albedo"),
        ndf: Beckmann::isotropic(p.scalar_of("roughness")),
        masking: VGroove,
        fresnel: Schlick {
            r0: Rgb::splat(p.scalar_of("eta")),
        },
        normalization: COOK,
    }
}

inventory::submit! {
    ModelRegistration {
        name: "NganCookTorrance",
        description: "Cook-Torrance (normalised Beckmann, V-groove, Schlick) as fitted by Ngan et al. 2005",
        citation: "Ngan, Durand, Matusik 2005, Experimental Analysis of BRDF Models, EGSR; model: Cook, Torrance 1982",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model(p))),
        differentiable: Some(|p, _| Ok(Box::new(model(p)))),
        ..ModelRegistration::DEFAULT
    }
}
