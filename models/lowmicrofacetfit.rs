//! LowMicrofacetFit: Low et al.'s microfacet model (Low, Kronander, Ynnerman, Unger 2012,
//! "BRDF Models for Accurate and Efficient Rendering of Glossy Surfaces", ACM TOG 31(1),
//! eq. 15) in the form of the MERL fits of their supplemental material, which divide by π:
//!
//! f = A · S(h) G_vgroove(i, o, h) F_cook(η, ½(i·h + o·h)) / (π i.z o.z),
//! S(h) = (1 + B (1 − h.z))^(−C).
//!
//! This is BBM's LowMicrofacet/LowMicrofacetFit value, and what fits/low_lowmicrofacet_E2.fit
//! was fitted with; `LowMicrofacet` is the paper's form without π (docs/deviations.md).
//! Sampling, pdf and parameters as LowMicrofacet; reflectance ≈ A · 4 F_cook(η, o.z)/π.
//!
//! Parameters: `A` (RGB amplitude, 1, [0, FLT_MAX]), `B` (1, [0, FLT_MAX]),
//! `C` (1, [0, FLT_MAX]), `eta` (index of refraction, 1.3, [1, 5]).

use crate::models::lowmicrofacet::{low, PARAMS};
use crate::models::microfacet::COOK;
use crate::prelude::*;

inventory::submit! {
    ModelRegistration {
        name: "LowMicrofacetFit",
        description: "Low et al.'s microfacet model as in their published MERL fits (with 1/π)",
        citation: "Low, Kronander, Ynnerman, Unger 2012, BRDF Models for Accurate and Efficient Rendering of Glossy Surfaces, ACM TOG 31(1)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(low("LowMicrofacetFit", p, COOK))),
        differentiable: Some(|p, _| Ok(Box::new(low("LowMicrofacetFit", p, COOK)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing as checks;

    #[test]
    fn fit_form_is_the_paper_form_over_pi() {
        let s = "(A = [0.8, 1.4, 0.6], B = 0.77, C = 1.38, eta = 1.96)";
        let fit = checks::model(&format!("LowMicrofacetFit{s}"));
        let paper = checks::model(&format!("LowMicrofacet{s}"));
        let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
        for i in [DVec3::new(0.3, -0.05, 0.9), DVec3::new(-0.7, 0.2, 0.2)] {
            let i = i.normalize();
            let a = fit.eval(i, o, Component::ALL, TransportMode::Radiance);
            let b = paper.eval(i, o, Component::ALL, TransportMode::Radiance) / PI;
            assert!((a - b).abs().max_channel() < 1e-12 * b.max_channel());
            assert_eq!(
                fit.pdf(i, o, Component::ALL, TransportMode::Radiance),
                paper.pdf(i, o, Component::ALL, TransportMode::Radiance)
            );
        }
    }

    #[test]
    fn samples_follow_the_pdf_for_a_published_fit() {
        // low_lowmicrofacet_E2:alum-bronze
        let b = checks::model("LowMicrofacetFit(A = [51.71455, 37.93269, 27.37309], B = 10482.133785, C = 0.816737, eta = 2.23652)");
        checks::assert_bsdf_chi2_passes(b.as_ref(), 170);
    }
}
