//! GGXHeitz: anisotropic GGX with height-correlated Smith masking-shadowing (Heitz 2014,
//! "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2),
//! eqs. 85-86 and 99), in the Walter et al. 2007 microfacet form, with visible-normal sampling
//! (Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4)).
//!
//! f = albedo · D(h) G2(i, o) F_cook(η, ½(i·h + o·h)) / (4 i.z o.z), with
//! D(h) = 1/(π αx αy ((h.x/αx)² + (h.y/αy)² + h.z²)²), G2 = 1/(1 + Λ(i) + Λ(o)) (written as
//! G1(i) G1(o)/(G1(i) + G1(o) − G1(i) G1(o))), and Λ(v) = (−1 + √(1 + α(φ)² tan²θ))/2 with the
//! projected roughness α(φ)² = cos²φ αx² + sin²φ αy² (eq. 80). BBM uses αx·αy in place of
//! α(φ)², which is not the Smith masking of the anisotropic D (docs/deviations.md).
//! pdf = D G1(o) / (4 o.z); reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` (αx, αy) (0.1, [eps, 1]),
//! `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::models::common_params::{ETA, ROUGHNESS_XY, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::heightcorrelated::HeightCorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::ggx::Ggx;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[SPECULAR_ALBEDO, ROUGHNESS_XY.describe("GGX (αx, αy)"), ETA];

/// The model over the number type `T`.
fn model<T: Real>(p: &dyn ParamsOf<T>) -> Microfacet<Ggx<T>, HeightCorrelated, Cook<T>, T> {
    let [ax, ay] = p.vec2_of("roughness");
    Microfacet::walter_cook("GGXHeitz", p, Ggx::anisotropic(ax, ay), HeightCorrelated)
}

inventory::submit! {
    ModelRegistration {
        name: "GGXHeitz",
        description: "anisotropic GGX microfacet reflection with height-correlated Smith masking",
        citation: "Heitz 2014, Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs, JCGT 3(2)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model(p))),
        differentiable: Some(|p, _| Ok(Box::new(model(p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::models::ndf::ggx::Ggx;
    use crate::models::ndf::Ndf;
    use crate::prelude::*;
    use crate::testing as checks;

    const ANISO: &str = "GGXHeitz(albedo = [0.5, 0.5, 0.5], roughness = [0.2, 0.6], eta = 1.3)";

    #[test]
    fn anisotropic_eval_uses_the_projected_roughness() {
        // Pins bbm's value where BBM (αx·αy in G1) differs: the §7 check value
        // GGXHeitz(roughness = [0.1, 0.3]) is 0.0121867 in BBM.
        let b =
            checks::model("GGXHeitz(albedo = [0.5, 0.5, 0.5], roughness = [0.1, 0.3], eta = 1.3)");
        let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
        let i = DVec3::new(0.3, -0.05, 0.9).normalize();
        let h = halfway(i, o);
        let g = Ggx::anisotropic(0.1, 0.3);
        let lam = |v: DVec3| {
            let a2 = ((v.x * 0.1).powi(2) + (v.y * 0.3).powi(2)) / (v.x * v.x + v.y * v.y);
            0.5 * (-1.0 + (1.0 + a2 * spherical::tan2_theta(v)).sqrt())
        };
        let f = crate::models::fresnel::cook::Cook { eta: 1.3 }.scalar(0.5 * (i.dot(h) + o.dot(h)));
        let e = 0.5 * g.d(h) * f / (1.0 + lam(i) + lam(o)) / (4.0 * i.z * o.z);
        let v = b.eval(i, o, Component::ALL, TransportMode::Radiance);
        assert!((v[0] / e - 1.0).abs() < 1e-12, "{v:?} vs {e}");
        // and it differs from BBM's αx·αy value by more than the reference tolerance
        assert!((v[0] / 0.0121867 - 1.0).abs() > 1e-3, "{v:?}");
    }

    #[test]
    fn ggx_smith_relation_holds_for_anisotropic_roughness() {
        let g = Ggx::anisotropic(0.2, 0.6);
        let views = [
            DVec3::Z,
            DVec3::new(0.6, 0.0, 0.8),
            DVec3::new(0.0, 0.6, 0.8),
            DVec3::new(0.7, 0.5, 0.3),
        ];
        checks::assert_smith_relation(&g, &views, 2e-3);
    }

    #[test]
    fn samples_follow_the_pdf() {
        for (k, s) in [
            ANISO,
            "GGXHeitz(roughness = [0.5, 0.5])",
            "GGXHeitz(roughness = [0.6, 0.15])",
        ]
        .into_iter()
        .enumerate()
        {
            let b = checks::model(s);
            checks::assert_bsdf_chi2_passes(b.as_ref(), 10 * k as u64);
        }
    }

    #[test]
    fn bbm_g1_does_not_match_the_visible_normal_sampler() {
        // Planted defect: a pdf built from BBM's G1 (αx·αy instead of α(φ)²) is rejected.
        let g = Ggx::anisotropic(0.2, 0.6);
        let wo = DVec3::new(0.1, 0.8, 0.4).normalize();
        let g1_bbm = |v: DVec3| 2.0 / (1.0 + (1.0 + 0.2 * 0.6 * spherical::tan2_theta(v)).sqrt());
        let r = checks::chi2(
            |u| Some(g.sample(wo, u)),
            |m| {
                if m.z <= 0.0 || wo.dot(m) <= 0.0 {
                    0.0
                } else {
                    g.d(m) * g1_bbm(wo) * wo.dot(m) / wo.z
                }
            },
            200_000,
            9,
        );
        assert!(!r.passes(), "{r:?}");
    }

    #[test]
    fn sample_pdf_consistent_and_pdf_integrates_to_at_most_one() {
        for s in [ANISO, "GGXHeitz()"] {
            let b = checks::model(s);
            checks::assert_sample_pdf_consistent(b.as_ref(), 2000, 1);
            checks::assert_pdf_integral_within(b.as_ref(), 0.5, 1.0 + 1e-3);
        }
    }

    #[test]
    fn finite_everywhere() {
        checks::assert_model_finite("GGXHeitz", 100);
    }
}
