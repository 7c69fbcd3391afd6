//! EPD: the microfacet model with the exponential power distribution of Holzschuch &
//! Pacanowski 2017, "A Two-Scale Microfacet Reflectance Model Combining Reflection and
//! Diffraction", ACM TOG 36(4) (SIGGRAPH), eqs. 34–38 and 49–50; the reflection part only,
//! without the specular albedo term of eq. 25 (as BBM).
//!
//! f = D_EPD(h) G(i, o, h) F_complex((n, k), ½(i·h + o·h)) / (4 i.z o.z), with
//! D_EPD = p/(π Γ(1/p) β²) · exp(−(tan²θ_h/β²)^p)/cos⁴θ_h, the van Ginneken masking-shadowing
//! built from the tabulated Smith G1 (models/ndf/epd/g1table.rs) and the exact conductor
//! Fresnel term. Sampling draws h from D cosθ (eqs. 49–50); pdf = D h.z/(4 |o·h|).
//! reflectance ≈ F_complex(o.z).
//!
//! Exact derivatives (written over bbm's number type): G1 is differentiated as the bilinear
//! interpolation of its table, so its derivative is constant inside a cell and jumps at the
//! table's nodes (in β tanθ and in 5/p); ln Γ(1/p) of the normalisation through ψ.
//!
//! Parameters: `beta` β (roughness, 0.003, [0, 0.5]), `p` (kurtosis, 0.2, [0, 5]), `eta`
//! (complex index of refraction (n, k), (1.3, 0), [(0.1, 0), (5, 10)]).

use crate::generic::ParamsOf;
use crate::math::special_of::SpecialOf;
use crate::models::fresnel::complex::Complex;
use crate::models::masking::vanginneken::VanGinneken;
use crate::models::microfacet::{Microfacet, WALTER};
use crate::models::ndf::epd::Epd;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::scalar(
        "beta",
        0.003,
        0.0,
        0.5,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::ROUGHNESS),
    )
    .describe("EPD roughness β"),
    ParamSpec::scalar("p", 0.2, 0.0, 5.0, ParamFlags::SPECULAR_PARAM).describe("EPD kurtosis p"),
    ParamSpec::complex(
        "eta",
        [1.3, 0.0],
        [0.1, 0.0],
        [5.0, 10.0],
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
    )
    .describe("complex index of refraction (n, k)"),
];

/// The model over the number type `T`.
fn epd<T: SpecialOf>(p: &dyn ParamsOf<T>) -> Microfacet<Epd<T>, VanGinneken, Complex<T>, T> {
    let [n, k] = p.vec2_of("eta");
    Microfacet {
        name: "EPD",
        values: p.params().values().to_vec(),
        albedo: Rgb::splat(T::from(1.0)),
        ndf: Epd::new(p.scalar_of("beta"), p.scalar_of("p")),
        masking: VanGinneken,
        fresnel: Complex::scalar(n, k),
        normalization: WALTER,
    }
}

inventory::submit! {
    ModelRegistration {
        name: "EPD",
        description: "exponential power distribution microfacet reflection (Holzschuch-Pacanowski)",
        citation: "Holzschuch, Pacanowski 2017, A Two-Scale Microfacet Reflectance Model Combining Reflection and Diffraction, ACM TOG 36(4)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(epd(p))),
        differentiable: Some(|p, _| Ok(Box::new(epd(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;

    fn io() -> (DVec3, DVec3) {
        (
            DVec3::new(0.3, -0.05, 0.9).normalize(),
            DVec3::new(-0.4, 0.1, 0.8).normalize(),
        )
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn matches_bbm_reference_values() {
        // BBM 0.5.1 (float32), spec section 7: (eval, pdf, reflectance).
        let (i, o) = io();
        for (s, e, p, r) in [
            ("EPD()", 0.0393578, 2.0742, 0.017631),
            (
                "EPD(beta = 0.3, p = 0.8, eta = [1.3, 0])",
                0.014487,
                0.763354,
                0.017631,
            ),
            (
                "EPD(beta = 0.1, p = 2, eta = [0.2, 3])",
                7.01384,
                6.92705,
                0.923074,
            ),
        ] {
            let b = crate::parse_bsdf(s).unwrap();
            let ev = b.eval(i, o, Component::ALL, TransportMode::Radiance);
            assert!(close(ev[0], e, 1e-4) && ev[0] == ev[2], "{s}: eval {ev:?}");
            let pd = b.pdf(i, o, Component::ALL, TransportMode::Radiance);
            assert!(close(pd, p, 1e-4), "{s}: pdf {pd}");
            let rf = b.reflectance(o, Component::ALL, TransportMode::Radiance);
            assert!(close(rf[1], r, 1e-4), "{s}: reflectance {rf:?}");
        }
    }

    #[test]
    fn sampling_matches_bbm_for_the_same_numbers() {
        // BBM: sample(o, (0.3, 0.7)) = (0.402349, 0.0184443, 0.9153), pdf 2.17037; the same
        // mapping φ = 2πξ₀, tan²θ = β² Q⁻¹(1/p, ξ₁)^(1/p) gives the same direction.
        let (_, o) = io();
        let b = crate::parse_bsdf("EPD()").unwrap();
        let s = b
            .sample(o, [0.3, 0.7], Component::ALL, TransportMode::Radiance)
            .unwrap();
        let e = DVec3::new(0.402349, 0.0184443, 0.9153);
        assert!((s.direction - e).length() < 2e-5, "{:?}", s.direction);
        assert!(close(s.pdf, 2.17037, 1e-3), "{}", s.pdf);
        assert_eq!(s.component, Component::SPECULAR);
    }
}
