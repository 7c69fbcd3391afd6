//! NganLafortune: the isotropic Lafortune lobe with the normalisation used by Ngan, Durand &
//! Matusik 2005, "Experimental Analysis of BRDF Models" (EGSR); Lafortune, Foo, Torrance &
//! Greenberg 1997, "Non-Linear Approximation of Reflectance Functions" (SIGGRAPH).
//!
//! f(i, o) = albedo · (n + 2)/(2π) · (max(C·(i∘o), 0) / max(|Cz|, |Cxy|))ⁿ for i.z, o.z > 0,
//! with C = (Cxy, Cxy, Cz) (specular component). This equals BBM's
//! Lafortune · (n + 2)/(2π)/max(Cz², Cxy²)^(n/2), computed so that the base of the power is at
//! most 1: with Ngan's fitted sharpness (thousands) BBM's two factors underflow to 0 and
//! overflow to ∞ and give NaN, bbm gives the finite value (docs/deviations.md,
//! "NganLafortune: NaN for Ngan's fitted sharpness").
//!
//! Sampling and pdf are Lafortune's ([`crate::models::lafortune`]); reflectance ≈ albedo ·
//! (|C∘o|/max(|Cz|, |Cxy|))ⁿ.
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `Cxy` (scalar, −0.57735026919, [−FLT_MAX, FLT_MAX]),
//! `Cz` (0.57735026919, [FLT_MIN, FLT_MAX]), `sharpness` n (32, [0, FLT_MAX]).

use crate::models::common_params::{SHARPNESS, SPECULAR_ALBEDO};
use crate::models::lafortune::{Lafortune, FLT_MIN};
use crate::prelude::*;

const DEFAULT_C: f64 = 0.57735026919;

const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ParamSpec::scalar(
        "Cxy",
        -DEFAULT_C,
        -FLT_MAX,
        FLT_MAX,
        ParamFlags::SPECULAR_PARAM,
    )
    .typical(-1.0, 1.0)
    .describe("lobe coefficient Cx = Cy; negative for a forward (mirror) lobe"),
    ParamSpec::scalar(
        "Cz",
        DEFAULT_C,
        FLT_MIN,
        FLT_MAX,
        ParamFlags::SPECULAR_PARAM,
    )
    .typical(0.01, 1.0)
    .describe("lobe coefficient Cz"),
    SHARPNESS.describe("lobe exponent n"),
];

inventory::submit! {
    ModelRegistration {
        name: "NganLafortune",
        description: "isotropic Lafortune lobe with Ngan et al.'s normalisation",
        citation: "Ngan, Durand, Matusik 2005, Experimental Analysis of BRDF Models, EGSR; Lafortune et al. 1997, SIGGRAPH",
        params: PARAMS,
        build: |p, _| Ok(Box::new(Lafortune::from_params("NganLafortune", true, p))),
        differentiable: Some(|p, _| {
            Ok(Box::new(Lafortune::from_params("NganLafortune", true, p)))
        }),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::models::lafortune::tests::lafortune;
    use crate::prelude::*;
    use crate::testing::*;

    #[test]
    fn eval_matches_the_formula_and_bbm_reference_values() {
        let (i, o) = spec_directions();
        let m = lafortune(DVec3::new(-0.7, -0.7, 0.6), 10.0, true);
        let x: f64 = -0.7 * i.x * o.x - 0.7 * i.y * o.y + 0.6 * i.z * o.z;
        let e = 0.5 * x.powi(10) * 12.0 / (2.0 * PI) / 0.7f64.powi(10);
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, e, 1e-12), "{f} vs {e}");
        // Section 7 of the spec (float32 BBM).
        assert!(rel_close(f, 0.231839, 1e-5), "{f}");
        let r = m
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.154219, 1e-5), "{r}");
        assert!(rel_close(
            m.pdf(i, o, Component::ALL, TransportMode::Radiance),
            1.37803,
            1e-5
        ));
        let d = crate::parse_bsdf("NganLafortune()").unwrap();
        let f = d.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, 1.85681, 1e-5), "{f}");
    }

    #[test]
    fn ngan_fits_give_finite_values_not_nan() {
        // fits/ngan_lafortune.fit: blue-acrylic, n = 4060. BBM gives NaN (0 · ∞). bbm's value
        // is the formula's, here checked against an independent log-space evaluation at the
        // mirror configuration of the lobe.
        let b = crate::parse_bsdf(
            "NganLafortune(albedo = [0.0238, 0.0164, 0.01], Cxy = -0.577, Cz = 0.577, sharpness = 4060.0)",
        )
        .unwrap();
        let o = DVec3::new(0.3, -0.2, 0.9).normalize();
        let i = DVec3::new(-o.x, -o.y, o.z);
        let f = b.eval(i, o, Component::ALL, TransportMode::Radiance);
        let x: f64 = 0.577 * (i.x * -o.x + i.y * -o.y + i.z * o.z) / 0.577;
        let e = 0.0238 * 4062.0 / (2.0 * PI) * (4060.0 * x.ln()).exp();
        assert!(rel_close(f.r(), e, 1e-9), "{f:?} vs {e}");
        assert!(f.r() > 10.0, "a sharp lobe peaks high: {f:?}");
        let r = b.reflectance(o, Component::ALL, TransportMode::Radiance);
        assert!(r.is_finite() && r.r() > 0.0, "{r:?}");
    }

    #[test]
    fn sampling_matches_pdf() {
        let m = lafortune(DVec3::new(-0.6, -0.6, 0.5), 15.0, true);
        check_sampling(&m, true, &[0.9, 0.4]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("NganLafortune");
    }
}
