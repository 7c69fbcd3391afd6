//! LowMicrofacet: Low, Kronander, Ynnerman & Unger's microfacet model (Low et al. 2012, "BRDF
//! Models for Accurate and Efficient Rendering of Glossy Surfaces", ACM TOG 31(1), eq. 15), as
//! the paper writes it, without a normalisation constant:
//!
//! f = A · S(h) G_vgroove(i, o, h) F_cook(η, ½(i·h + o·h)) / (i.z o.z),
//! S(h) = (1 + B (1 − h.z))^(−C).
//!
//! BBM divides by π here as well (its LowMicrofacet and LowMicrofacetFit are identical,
//! contradicting its own documentation); bbm keeps that π form only under
//! `LowMicrofacetFit`, the name of Low et al.'s published MERL fits (docs/deviations.md).
//! Sampling draws h from the density ∝ S (models/ndf/low.rs), i = reflect(o, h);
//! pdf = pdf_S(h)/(4 |o·h|). reflectance ≈ A · 4 F_cook(η, o.z) (mirror approximation).
//!
//! Parameters: `A` (RGB amplitude, 1, [0, FLT_MAX]), `B` (1, [0, FLT_MAX]),
//! `C` (1, [0, FLT_MAX]), `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::models::common_params::ETA;
use crate::models::fresnel::cook::Cook;
use crate::models::masking::vgroove::VGroove;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::low::Low;
use crate::prelude::*;

/// The parameter table of LowMicrofacet and LowMicrofacetFit.
pub(crate) const PARAMS: &[ParamSpec] = &[
    ParamSpec::rgb("A", 1.0, 0.0, FLT_MAX, ParamFlags::SPECULAR_PARAM)
        .typical(0.0, 10.0)
        .describe("amplitude"),
    ParamSpec::scalar("B", 1.0, 0.0, FLT_MAX, ParamFlags::SPECULAR_PARAM)
        .typical(0.0, 1000.0)
        .describe("sharpness of the lobe"),
    ParamSpec::scalar("C", 1.0, 0.0, FLT_MAX, ParamFlags::SPECULAR_PARAM)
        .typical(0.0, 5.0)
        .describe("falloff of the lobe"),
    ETA,
];

/// Low et al.'s model over the number type `T`.
pub(crate) type LowModel<T> = Microfacet<Low<T>, VGroove, Cook<T>, T>;

/// Low et al.'s model with the normalisation `n` (1 for the paper, π for the fits), over the
/// number type `T`.
pub(crate) fn low<T: Real>(name: &'static str, p: &dyn ParamsOf<T>, n: f64) -> LowModel<T> {
    Microfacet {
        name,
        values: p.params().values().to_vec(),
        albedo: p.rgb_of("A"),
        ndf: Low::new(p.scalar_of("B"), p.scalar_of("C")),
        masking: VGroove,
        fresnel: Cook {
            eta: p.scalar_of("eta"),
        },
        normalization: n,
    }
}

inventory::submit! {
    ModelRegistration {
        name: "LowMicrofacet",
        description: "Low et al.'s microfacet model (paper form, eq. 15, no π)",
        citation: "Low, Kronander, Ynnerman, Unger 2012, BRDF Models for Accurate and Efficient Rendering of Glossy Surfaces, ACM TOG 31(1)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(low("LowMicrofacet", p, 1.0))),
        differentiable: Some(|p, _| Ok(Box::new(low("LowMicrofacet", p, 1.0)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing as checks;

    #[test]
    fn eval_is_the_paper_formula_without_pi() {
        // §7 check: BBM gives 0.0376507 for this string, which includes its extra 1/π.
        let s = "LowMicrofacet(A = [1, 1, 1], B = 20, C = 2, eta = 2)";
        let b = checks::model(s);
        let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
        let i = DVec3::new(0.3, -0.05, 0.9).normalize();
        let h = halfway(i, o);
        let sh = (1.0 + 20.0 * (1.0 - h.z)).powf(-2.0);
        let g = (2.0 * h.z * i.z / i.dot(h))
            .min(2.0 * h.z * o.z / o.dot(h))
            .min(1.0);
        let f = crate::models::fresnel::cook::Cook { eta: 2.0 }.scalar(0.5 * (i.dot(h) + o.dot(h)));
        let e = sh * g * f / (i.z * o.z);
        let v = b.eval(i, o, Component::ALL, TransportMode::Radiance)[0];
        assert!((v / e - 1.0).abs() < 1e-12, "{v} vs {e}");
        assert!((v / (0.0376507 * PI) - 1.0).abs() < 1e-5, "{v}");
        let fit = checks::model(&s.replace("LowMicrofacet", "LowMicrofacetFit"));
        let w = fit.eval(i, o, Component::ALL, TransportMode::Radiance)[0];
        assert!((w / 0.0376507 - 1.0).abs() < 1e-5, "{w}");
    }

    #[test]
    fn samples_follow_the_pdf() {
        for (k, s) in [
            "LowMicrofacet()",
            "LowMicrofacet(B = 20, C = 2)",
            "LowMicrofacet(B = 300, C = 1.1)",
        ]
        .into_iter()
        .enumerate()
        {
            let b = checks::model(s);
            checks::assert_bsdf_chi2_passes(b.as_ref(), 130 + 10 * k as u64);
        }
    }

    #[test]
    fn sample_pdf_consistent_and_pdf_integrates_to_at_most_one() {
        for s in [
            "LowMicrofacet()",
            "LowMicrofacet(B = 20, C = 2)",
            "LowMicrofacetFit(A = [1137.95678, 1090.75182, 1113.8792], B = 218716.59754, C = 1.092006, eta = 6.28268)",
        ] {
            let b = checks::model(s);
            checks::assert_sample_pdf_consistent(b.as_ref(), 2000, 5);
            checks::assert_pdf_integral_within(b.as_ref(), f64::NEG_INFINITY, 1.0 + 2e-3);
        }
    }

    #[test]
    fn finite_everywhere() {
        checks::assert_model_finite("LowMicrofacet", 100);
        checks::assert_model_finite("LowMicrofacetFit", 100);
    }
}
