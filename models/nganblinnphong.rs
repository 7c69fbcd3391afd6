//! NganBlinnPhong: the Phong model as fitted by Ngan, Durand & Matusik 2005, "Experimental
//! Analysis of BRDF Models" (EGSR). Despite the name, BBM (and hence bbm) implements it as the
//! mirror-vector modified Phong lobe, identical to `Phong` apart from its name:
//!
//! f(i, o) = albedo · (n + 2)/(2π) · max(r·o, 0)ⁿ, r = (−i.x, −i.y, i.z), for i.z, o.z ≥ 0.
//!
//! Sampling, pdf and reflectance are Phong's ([`crate::models::phong`]).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `sharpness` n (32, [0, FLT_MAX]).

use crate::models::phong::{Phong, PARAMS};
use crate::prelude::*;

inventory::submit! {
    ModelRegistration {
        name: "NganBlinnPhong",
        description: "Ngan et al.'s Phong fit model (the mirror-vector modified Phong lobe)",
        citation: "Ngan, Durand, Matusik 2005, Experimental Analysis of BRDF Models, EGSR",
        params: PARAMS,
        build: |p, _| Ok(Box::new(Phong::from_params("NganBlinnPhong", p))),
        differentiable: Some(|p, _| {
            Ok(Box::new(Phong::from_params("NganBlinnPhong", p)))
        }),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::testing::*;

    #[test]
    fn sampling_matches_pdf() {
        let m = crate::parse_bsdf("NganBlinnPhong(sharpness = 12)").unwrap();
        check_sampling(m.as_ref(), false, &[0.95, 0.4]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("NganBlinnPhong");
    }

    #[test]
    fn is_phong_under_another_name() {
        let a = crate::parse_bsdf("NganBlinnPhong(sharpness = 7)").unwrap();
        let b = crate::parse_bsdf("Phong(sharpness = 7)").unwrap();
        assert_eq!(a.name(), "NganBlinnPhong");
        let (i, o) = spec_directions();
        let c = crate::Component::ALL;
        let u = crate::TransportMode::Radiance;
        assert_eq!(a.eval(i, o, c, u), b.eval(i, o, c, u));
        assert_eq!(a.pdf(i, o, c, u), b.pdf(i, o, c, u));
    }
}
