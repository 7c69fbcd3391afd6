//! WardDuer: Dür 2006, "An Improved Normalization for the Ward Reflectance Model" (JGT 11(1)).
//!
//! f(i, o) = albedo · exp(−((H.x/αx)² + (H.y/αy)²)/H.z²) / (4π αx αy i.z o.z), H = i + o,
//! for i.z > 0 and o.z > 0 (specular component): Ward's lobe with 1/(i.z o.z) in place of
//! 1/√(i.z o.z). Sampling, pdf and reflectance are Ward's ([`crate::models::ward`]).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` (αx, αy) (0.1 each, [eps, 1]).

use crate::models::ward::{Ward, WardForm, PARAMS};
use crate::prelude::*;

/// Dür's normalisation, G = 1/(i.z o.z).
#[derive(Debug, Clone, Copy)]
pub struct Duer;

impl WardForm for Duer {
    const STRICT_HORIZON: bool = true;
    #[inline(always)]
    fn ln_geometry<T: Real>(wi: V3<T>, wo: V3<T>, _: V3<T>) -> T {
        -(wi.z.ln() + wo.z.ln())
    }
}

inventory::submit! {
    ModelRegistration {
        name: "WardDuer",
        description: "anisotropic Ward lobe with Duer's normalisation",
        citation: "Dür 2006, An Improved Normalization for the Ward Reflectance Model, JGT 11(1)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(Ward::new("WardDuer", Duer, p))),
        differentiable: Some(|p, _| Ok(Box::new(Ward::new("WardDuer", Duer, p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::ward::tests::ward;
    use crate::testing::*;

    #[test]
    fn eval_matches_the_formula_and_bbm_reference_values() {
        let (i, o) = spec_directions();
        let m = ward(Duer, 0.1, 0.2);
        let h = i + o;
        let e = 0.5 * (-((h.x / 0.1).powi(2) + (h.y / 0.2).powi(2)) / (h.z * h.z)).exp()
            / (4.0 * PI * 0.02 * i.z * o.z);
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, e, 1e-12), "{f} vs {e}");
        let f = ward(Duer, 0.1, 0.1)
            .eval(i, o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(f, 2.61309, 1e-5), "{f}");
        // Finite (0) at the horizon where BBM gives +∞, finite just above it.
        assert!(m
            .eval(DVec3::Z, DVec3::X, Component::ALL, TransportMode::Radiance)
            .is_zero());
        let g = DVec3::new(-1.0, 0.0, 1e-300);
        assert!(m
            .eval(
                -g.with_z(1e-300),
                g,
                Component::ALL,
                TransportMode::Radiance
            )
            .is_finite());
    }

    #[test]
    fn sampling_matches_pdf() {
        let m = ward(Duer, 0.15, 0.4);
        check_sampling(&m, false, &[0.8, 0.3]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("WardDuer");
    }
}
