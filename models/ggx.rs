//! GGX: Walter, Marschner, Li & Torrance 2007, "Microfacet Models for Refraction through Rough
//! Surfaces" (EGSR), reflection only, with visible-normal sampling (Heitz 2018, JCGT 7(4)).
//!
//! f = albedo · D_GGX(h) G1(i) G1(o) F_cook(η, ½(i·h + o·h)) / (4 i.z o.z)
//! (uncorrelated Smith G). pdf = D G1(o, h) / (4 o.z). reflectance ≈ albedo · F_cook(η, o.z).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` α (0.1, [eps, 1]),
//! `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::ParamsOf;
use crate::models::common_params::{ETA, ROUGHNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::uncorrelated::Uncorrelated;
use crate::models::microfacet::Microfacet;
use crate::models::ndf::ggx::Ggx;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[SPECULAR_ALBEDO, ROUGHNESS.describe("GGX α"), ETA];

/// The model over the number type `T`.
fn ggx<T: Real>(p: &dyn ParamsOf<T>) -> Microfacet<Ggx<T>, Uncorrelated, Cook<T>, T> {
    Microfacet::walter_cook(
        "GGX",
        p,
        Ggx::isotropic(p.scalar_of("roughness")),
        Uncorrelated,
    )
}

inventory::submit! {
    ModelRegistration {
        name: "GGX",
        description: "GGX microfacet reflection with visible-normal sampling",
        citation: "Walter, Marschner, Li, Torrance 2007, Microfacet Models for Refraction through Rough Surfaces, EGSR",
        params: PARAMS,
        build: |p, _| Ok(Box::new(ggx(p))),
        differentiable: Some(|p, _| Ok(Box::new(ggx(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Written once over T, GGX runs as a packet: each lane's eval and pdf are the scalar bits.
    #[test]
    fn over_packets_each_lane_is_the_scalar_value() {
        use crate::generic::{BsdfOf, Splat};
        use crate::math::packet::{F64x4, LANES};
        let reg = crate::registry::Registry::global()
            .unwrap()
            .get("GGX")
            .unwrap();
        let p = Params::defaults(reg.params);
        let (scalar, packet) = (ggx::<f64>(&p), ggx::<F64x4>(&Splat(&p)));
        let d = [
            (0.3, 0.1, 0.9),
            (-0.5, 0.2, 0.6),
            (0.0, 0.0, 1.0),
            (0.9, -0.3, 0.05),
        ]
        .map(|(x, y, z)| DVec3::new(x, y, z).normalize());
        let v = |rot: usize| {
            let lane = |f: fn(DVec3) -> f64| F64x4::from_fn(|k| f(d[(k + rot) % LANES]));
            V3 {
                x: lane(|v| v.x),
                y: lane(|v| v.y),
                z: lane(|v| v.z),
            }
        };
        let (c, m) = (Component::ALL, TransportMode::Radiance);
        let f = packet.eval_of(v(0), v(1), c, m);
        let pdf = packet.pdf_of(v(0), v(1), c, m);
        for k in 0..LANES {
            let (i, o) = (d[k].into(), d[(k + 1) % LANES].into());
            let s = scalar.eval_of(i, o, c, m);
            for ch in 0..3 {
                assert_eq!(f.0[ch].0[k].to_bits(), s.0[ch].to_bits(), "lane {k}");
            }
            assert_eq!(pdf.0[k].to_bits(), scalar.pdf_of(i, o, c, m).to_bits());
        }
    }
}
