//! PhongWalter: the Phong microfacet distribution in the Walter et al. 2007 microfacet model
//! (Walter, Marschner, Li, Torrance 2007, "Microfacet Models for Refraction through Rough
//! Surfaces", EGSR, eqs. 30-32), reflection only.
//!
//! f = albedo · (n + 2)/(2π) cosⁿθ_h · G1(i) G1(o) · F_cook(η, ½(i·h + o·h)) / (4 i.z o.z),
//! with the uncorrelated Smith G of Walter's rational G1 at a = √(n/2 + 1)/tanθ
//! (models/ndf/phong.rs). Sampling: cosθ_h = ξ0^(1/(n+2)), φ = 2πξ1, i = reflect(o, h);
//! pdf = D(h) h.z / (4 |o·h|). reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `sharpness` n (32, [0, FLT_MAX]),
//! `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::models::common_params::{ETA, SHARPNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::uncorrelated::Uncorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::phong::Phong;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[SPECULAR_ALBEDO, SHARPNESS.typical(1.0, 1000.0), ETA];

/// The model over the number type `T`.
fn phong_walter<T: Real>(p: &dyn ParamsOf<T>) -> Microfacet<Phong<T>, Uncorrelated, Cook<T>, T> {
    Microfacet::walter_cook(
        "PhongWalter",
        p,
        Phong::new(p.scalar_of("sharpness")),
        Uncorrelated,
    )
}

inventory::submit! {
    ModelRegistration {
        name: "PhongWalter",
        description: "Phong-distribution microfacet reflection (Walter et al.'s Phong NDF)",
        citation: "Walter, Marschner, Li, Torrance 2007, Microfacet Models for Refraction through Rough Surfaces, EGSR",
        params: PARAMS,
        build: |p, _| Ok(Box::new(phong_walter(p))),
        differentiable: Some(|p, _| Ok(Box::new(phong_walter(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing as checks;

    #[test]
    fn samples_follow_the_pdf() {
        for (k, n) in [5.0, 32.0, 200.0].into_iter().enumerate() {
            let b = checks::model(&format!("PhongWalter(sharpness = {n})"));
            checks::assert_bsdf_chi2_passes(b.as_ref(), 20 + 10 * k as u64);
        }
    }

    #[test]
    fn sample_pdf_consistent_and_pdf_integrates_to_at_most_one() {
        for n in [5.0, 32.0, 100.0] {
            let b = checks::model(&format!("PhongWalter(sharpness = {n})"));
            checks::assert_sample_pdf_consistent(b.as_ref(), 2000, 2);
            checks::assert_pdf_integral_within(b.as_ref(), 0.3, 1.0 + 1e-3);
        }
        // At the normal nothing is lost below the horizon for a sharp lobe.
        let b = checks::model("PhongWalter(sharpness = 100)");
        let v = checks::pdf_integral(b.as_ref(), DVec3::Z);
        assert!((v - 1.0).abs() < 2e-3, "{v}");
    }

    #[test]
    fn finite_everywhere() {
        checks::assert_model_finite("PhongWalter", 100);
    }
}
