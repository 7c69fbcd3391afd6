//! LowAshikhminShirley: the isotropic Ashikhmin-Shirley specular lobe with Cook-Torrance
//! Fresnel, as used for the fits of Low, Kronander, Ynnerman & Unger 2012, "BRDF Models for
//! Accurate and Efficient Rendering of Glossy Surfaces" (ACM TOG 31(1)); lobe from Ashikhmin &
//! Shirley 2000, "An Anisotropic Phong BRDF Model" (JGT 5(2)).
//!
//! f(i, o) = albedo · (n + 1)/(8π) · h.zⁿ · F_cook(η, h·i) / ((h·i) · max(i.z, o.z)) for
//! i.z, o.z > 0. Sampling and pdf are the isotropic A&S lobe's
//! ([`crate::models::ashikhminshirley`]); reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `fresnelReflectance` (a scalar index of
//! refraction η despite its name, 1.3, [1, 5]), `sharpness` n (32, [0, FLT_MAX]).

use crate::generic::ParamsOf;
use crate::models::ashikhminshirley::{scaled_isotropic, AshikhminShirley};
use crate::models::common_params::{SHARPNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::scaled::Scaled;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ParamSpec::scalar(
        "fresnelReflectance",
        1.3,
        1.0,
        5.0,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
    )
    .describe("index of refraction η (BBM's name)"),
    SHARPNESS,
];

/// The model over the number type `T`.
fn model<T: Real>(p: &dyn ParamsOf<T>) -> Scaled<AshikhminShirley<Cook<T>, T>, Rgb<T>> {
    scaled_isotropic(
        "LowAshikhminShirley",
        p,
        Cook {
            eta: p.scalar_of("fresnelReflectance"),
        },
    )
}

inventory::submit! {
    ModelRegistration {
        name: "LowAshikhminShirley",
        description: "isotropic Ashikhmin-Shirley specular lobe with Cook-Torrance Fresnel (Low et al.'s fits)",
        citation: "Low, Kronander, Ynnerman, Unger 2012, BRDF Models for Accurate and Efficient Rendering of Glossy Surfaces, ACM TOG 31(1); Ashikhmin, Shirley 2000, JGT 5(2)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model(p))),
        differentiable: Some(|p, _| Ok(Box::new(model(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing::*;

    #[test]
    fn matches_bbm_reference_values() {
        let m = crate::parse_bsdf("LowAshikhminShirley()").unwrap();
        let (i, o) = spec_directions();
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, 0.0118482, 1e-5), "{f}");
        assert!(rel_close(
            m.pdf(i, o, Component::ALL, TransportMode::Radiance),
            1.29733,
            1e-5
        ));
        let r = m
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.00881552, 1e-5), "{r}");
    }

    #[test]
    fn sampling_matches_pdf() {
        let m = crate::parse_bsdf("LowAshikhminShirley(sharpness = 25, fresnelReflectance = 1.6)")
            .unwrap();
        check_sampling(m.as_ref(), true, &[0.9, 0.3]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("LowAshikhminShirley");
    }
}
