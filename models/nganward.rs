//! NganWard: the isotropic Ward model as fitted by Ngan, Durand & Matusik 2005, "Experimental
//! Analysis of BRDF Models" (EGSR); Ward 1992, "Measuring and Modeling Anisotropic Reflection".
//!
//! f(i, o) = albedo · exp(−|H.xy|²/(α² H.z²)) / (4π α² √(i.z o.z)), H = i + o, for i.z, o.z > 0.
//! Sampling, pdf and reflectance are Ward's ([`crate::models::ward`]) with αx = αy = α.
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` α (scalar, 0.1, [eps, 1]).

use crate::models::ward::{Original, Ward, ISOTROPIC_PARAMS};
use crate::prelude::*;

inventory::submit! {
    ModelRegistration {
        name: "NganWard",
        description: "isotropic Ward lobe (Ngan et al.'s fits)",
        citation: "Ngan, Durand, Matusik 2005, Experimental Analysis of BRDF Models, EGSR; Ward 1992, SIGGRAPH",
        params: ISOTROPIC_PARAMS,
        build: |p, _| Ok(Box::new(Ward::new("NganWard", Original, p))),
        differentiable: Some(|p, _| Ok(Box::new(Ward::new("NganWard", Original, p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing::*;

    #[test]
    fn is_isotropic_ward() {
        let a = crate::parse_bsdf("NganWard(roughness = 0.2)").unwrap();
        let b = crate::parse_bsdf("Ward(roughness = [0.2, 0.2])").unwrap();
        let (i, o) = spec_directions();
        let f = a.eval(i, o, Component::ALL, TransportMode::Radiance);
        assert_eq!(f, b.eval(i, o, Component::ALL, TransportMode::Radiance));
        assert!(f.r() > 0.0);
        let d = crate::parse_bsdf("NganWard()").unwrap();
        assert!(rel_close(
            d.eval(i, o, Component::ALL, TransportMode::Radiance).r(),
            2.39794,
            1e-5
        ));
    }

    #[test]
    fn sampling_matches_pdf() {
        let m = crate::parse_bsdf("NganWard(roughness = 0.25)").unwrap();
        check_sampling(m.as_ref(), false, &[0.95, 0.4]);
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("NganWard");
    }
}
