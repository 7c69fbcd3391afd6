//! RibardiereAnisotropic: the anisotropic Student's t-distribution (STD) microfacet model
//! (Ribardière, Bringier, Meneveaux, Simonot 2017, "STD: Student's t-Distribution of Slopes
//! for Microfacet Based BSDFs", CGF 36(2)), Walter et al. 2007 form, uncorrelated masking.
//!
//! f = albedo · D_STD(h) G1(i) G1(o) F_cook(η, ½(i·h + o·h)) / (4 i.z o.z), with the
//! anisotropic D_STD and G1 of models/ndf/studentt.rs. Sampling draws the stretched STD slope,
//! tan²θ = r² (αx² cos²φ + αy² sin²φ) along normalize(αx cos φ, αy sin φ), which follows D
//! (BBM's radial scale 1/((cos φ/αx)² + (sin φ/αy)²) does not: docs/deviations.md).
//! pdf = D(h) h.z / (4 |o·h|); reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` (αx, αy) (0.1, [eps, 1]),
//! `gamma` γ (2, [1.5 + eps, 40]), `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::math::special_of::SpecialOf;
use crate::models::common_params::{ETA, ROUGHNESS_XY, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::uncorrelated::Uncorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::studentt::StudentT;
use crate::models::ribardiere::GAMMA;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ROUGHNESS_XY.describe("STD (αx, αy)"),
    GAMMA,
    ETA,
];

/// The model over the number type `T`.
fn model<T: SpecialOf>(p: &dyn ParamsOf<T>) -> Microfacet<StudentT<T>, Uncorrelated, Cook<T>, T> {
    let [ax, ay] = p.vec2_of("roughness");
    let ndf = StudentT::anisotropic(ax, ay, p.scalar_of("gamma"));
    Microfacet::walter_cook("RibardiereAnisotropic", p, ndf, Uncorrelated)
}

inventory::submit! {
    ModelRegistration {
        name: "RibardiereAnisotropic",
        description: "anisotropic Student's t-distribution (STD) microfacet reflection",
        citation: "Ribardière, Bringier, Meneveaux, Simonot 2017, STD: Student's t-Distribution of Slopes for Microfacet Based BSDFs, CGF 36(2)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model(p))),
        differentiable: Some(|p, _| Ok(Box::new(model(p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing as checks;

    #[test]
    fn samples_follow_the_pdf_for_unequal_roughness() {
        for (k, s) in [
            "RibardiereAnisotropic(roughness = [0.2, 0.6], gamma = 3)",
            "RibardiereAnisotropic(roughness = [0.5, 0.15], gamma = 1.8)",
            "RibardiereAnisotropic(roughness = [0.4, 0.4], gamma = 2)",
        ]
        .into_iter()
        .enumerate()
        {
            let b = checks::model(s);
            checks::assert_bsdf_chi2_passes(b.as_ref(), 90 + 10 * k as u64);
        }
    }

    #[test]
    fn equal_roughness_is_the_isotropic_model() {
        let a = checks::model("RibardiereAnisotropic(roughness = [0.3, 0.3], gamma = 5)");
        let b = checks::model("Ribardiere(roughness = 0.3, gamma = 5)");
        let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
        let i = DVec3::new(0.3, -0.05, 0.9).normalize();
        let (x, y) = (
            a.eval(i, o, Component::ALL, TransportMode::Radiance),
            b.eval(i, o, Component::ALL, TransportMode::Radiance),
        );
        assert!((x - y).abs().max_channel() < 1e-12 * y.max_channel());
        assert_eq!(
            a.pdf(i, o, Component::ALL, TransportMode::Radiance),
            b.pdf(i, o, Component::ALL, TransportMode::Radiance)
        );
    }

    #[test]
    fn sample_pdf_consistent_and_pdf_integrates_to_at_most_one() {
        for s in [
            "RibardiereAnisotropic()",
            "RibardiereAnisotropic(roughness = [0.2, 0.6], gamma = 3)",
        ] {
            let b = checks::model(s);
            checks::assert_sample_pdf_consistent(b.as_ref(), 2000, 4);
            checks::assert_pdf_integral_within(b.as_ref(), 0.3, 1.0 + 1e-3);
        }
    }

    #[test]
    fn finite_everywhere() {
        checks::assert_model_finite("RibardiereAnisotropic", 100);
    }
}
