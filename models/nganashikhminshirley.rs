//! NganAshikhminShirley: the isotropic Ashikhmin-Shirley specular lobe (Schlick Fresnel) as
//! fitted by Ngan, Durand & Matusik 2005, "Experimental Analysis of BRDF Models" (EGSR); lobe
//! from Ashikhmin & Shirley 2000, "An Anisotropic Phong BRDF Model" (JGT 5(2)).
//!
//! f(i, o) = albedo · (n + 1)/(8π) · h.zⁿ · F(h·i) / ((h·i) · max(i.z, o.z)) for i.z, o.z > 0,
//! F(c) = R0 + (1 − R0)(1 − c)⁵. Sampling and pdf are the isotropic A&S lobe's
//! ([`crate::models::ashikhminshirley`]); reflectance ≈ albedo · F(o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `fresnelReflectance` R0 (scalar, 0.1, [0, 1]),
//! `sharpness` n (32, [0, FLT_MAX]).

use crate::generic::ParamsOf;
use crate::models::ashikhminshirley::{scaled_isotropic, AshikhminShirley};
use crate::models::common_params::{SHARPNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::schlick::Schlick;
use crate::models::scaled::Scaled;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ParamSpec::scalar(
        "fresnelReflectance",
        0.1,
        0.0,
        1.0,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
    )
    .describe("Fresnel reflectance at normal incidence R0"),
    SHARPNESS,
];

/// The model over the number type `T`.
fn model<T: Real>(p: &dyn ParamsOf<T>) -> Scaled<AshikhminShirley<Schlick<T>, T>, Rgb<T>> {
    scaled_isotropic(
        "NganAshikhminShirley",
        p,
        Schlick {
            r0: Rgb::splat(p.scalar_of("fresnelReflectance")),
        },
    )
}

inventory::submit! {
    ModelRegistration {
        name: "NganAshikhminShirley",
        description: "isotropic Ashikhmin-Shirley specular lobe with Schlick Fresnel (Ngan et al.'s fits)",
        citation: "Ngan, Durand, Matusik 2005, Experimental Analysis of BRDF Models, EGSR; Ashikhmin, Shirley 2000, JGT 5(2)",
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
        let m = crate::parse_bsdf("NganAshikhminShirley()").unwrap();
        let (i, o) = spec_directions();
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, 0.0684723, 1e-5), "{f}");
        assert!(rel_close(
            m.pdf(i, o, Component::ALL, TransportMode::Radiance),
            1.29733,
            1e-5
        ));
        let r = m
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.0500076, 1e-5), "{r}");
    }

    #[test]
    fn sampling_matches_pdf() {
        let m = crate::parse_bsdf("NganAshikhminShirley(sharpness = 8)").unwrap();
        check_sampling(m.as_ref(), true, &[1.0, 0.4]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("NganAshikhminShirley");
    }
}
