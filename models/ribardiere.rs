//! Ribardiere: the Student's t-distribution (STD) microfacet model, isotropic (Ribardière,
//! Bringier, Meneveaux, Simonot 2017, "STD: Student's t-Distribution of Slopes for Microfacet
//! Based BSDFs", CGF 36(2)), in the Walter et al. 2007 form with uncorrelated Smith masking.
//!
//! f = albedo · D_STD(h) G1(i) G1(o) F_cook(η, ½(i·h + o·h)) / (4 i.z o.z), with D_STD and the
//! paper's approximate G1 from models/ndf/studentt.rs. Sampling: the STD slope distribution
//! (not visible normals), i = reflect(o, h); pdf = D(h) h.z / (4 |o·h|).
//! reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` α (0.1, [eps, 1]),
//! `gamma` γ (2, [1.5 + eps, 40]), `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::math::special_of::SpecialOf;
use crate::models::common_params::{ETA, ROUGHNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::uncorrelated::Uncorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::studentt::StudentT;
use crate::prelude::*;

/// The STD shape parameter γ, shared with RibardiereAnisotropic.
pub(crate) const GAMMA: ParamSpec =
    ParamSpec::scalar("gamma", 2.0, 1.5 + EPS, 40.0, ParamFlags::SPECULAR_PARAM)
        .describe("STD shape γ (2 = GGX, ∞ = Beckmann)");

const PARAMS: &[ParamSpec] = &[SPECULAR_ALBEDO, ROUGHNESS.describe("STD α"), GAMMA, ETA];

/// The model over the number type `T`.
fn model<T: SpecialOf>(p: &dyn ParamsOf<T>) -> Microfacet<StudentT<T>, Uncorrelated, Cook<T>, T> {
    let ndf = StudentT::isotropic(p.scalar_of("roughness"), p.scalar_of("gamma"));
    Microfacet::walter_cook("Ribardiere", p, ndf, Uncorrelated)
}

inventory::submit! {
    ModelRegistration {
        name: "Ribardiere",
        description: "Student's t-distribution (STD) microfacet reflection",
        citation: "Ribardière, Bringier, Meneveaux, Simonot 2017, STD: Student's t-Distribution of Slopes for Microfacet Based BSDFs, CGF 36(2)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model(p))),
        differentiable: Some(|p, _| Ok(Box::new(model(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing as checks;

    #[test]
    fn gamma_two_matches_ggx() {
        // STD with γ = 2 has the GGX distribution; with uncorrelated masking and its fitted
        // Λ the model stays within the fit's accuracy of the GGX model.
        let s = checks::model("Ribardiere(roughness = 0.3, gamma = 2)");
        let g = checks::model("GGX(roughness = 0.3)");
        let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
        for i in [DVec3::new(0.3, -0.05, 0.9), DVec3::new(0.5, 0.2, 0.3)] {
            let i = i.normalize();
            let (a, b) = (
                s.eval(i, o, Component::ALL, TransportMode::Radiance)[0],
                g.eval(i, o, Component::ALL, TransportMode::Radiance)[0],
            );
            assert!((a / b - 1.0).abs() < 0.02, "{i:?}: {a} vs {b}");
        }
    }

    #[test]
    fn samples_follow_the_pdf() {
        for (k, s) in [
            "Ribardiere(roughness = 0.3, gamma = 2)",
            "Ribardiere(roughness = 0.5, gamma = 6)",
            "Ribardiere(roughness = 0.2, gamma = 1.6)",
        ]
        .into_iter()
        .enumerate()
        {
            let b = checks::model(s);
            checks::assert_bsdf_chi2_passes(b.as_ref(), 60 + 10 * k as u64);
        }
    }

    #[test]
    fn sample_pdf_consistent_and_pdf_integrates_to_at_most_one() {
        for s in ["Ribardiere()", "Ribardiere(roughness = 0.5, gamma = 3)"] {
            let b = checks::model(s);
            checks::assert_sample_pdf_consistent(b.as_ref(), 2000, 3);
            checks::assert_pdf_integral_within(b.as_ref(), 0.3, 1.0 + 1e-3);
        }
    }

    #[test]
    fn finite_everywhere() {
        checks::assert_model_finite("Ribardiere", 100);
    }
}
