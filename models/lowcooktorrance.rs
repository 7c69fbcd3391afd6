//! LowCookTorrance: the Cook-Torrance model (Cook & Torrance 1982, "A Reflectance Model for
//! Computer Graphics", ACM TOG 1(1)) under the name of the fits of Low, Kronander, Ynnerman &
//! Unger 2012, "BRDF Models for Accurate and Efficient Rendering of Glossy Surfaces", ACM TOG
//! 31(1). Identical to [`crate::models::cooktorrance`] except for the name:
//!
//! f = albedo · D_u(h) G_vgroove F_cook(η, ½(i·h + o·h)) / (π i.z o.z),
//! D_u = exp(−tan²θ_h/m²)/(m² cos⁴θ_h).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` m (0.1, [eps, 1]), `eta` (index of
//! refraction, 1.3, [1, 5]).

use crate::models::cooktorrance::{model, PARAMS};
use crate::prelude::*;

inventory::submit! {
    ModelRegistration {
        name: "LowCookTorrance",
        description: "Cook-Torrance as fitted by Low et al. 2012 (identical to CookTorrance)",
        citation: "Low, Kronander, Ynnerman, Unger 2012, BRDF Models for Accurate and Efficient Rendering of Glossy Surfaces, ACM TOG 31(1); model: Cook, Torrance 1982",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model("LowCookTorrance", p))),
        differentiable: Some(|p, _| Ok(Box::new(model("LowCookTorrance", p)))),
        ..ModelRegistration::DEFAULT
    }
}
