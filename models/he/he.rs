//! He: the He et al. 1991 BRDF as published (directional-specular term).
//!
//! X. D. He, K. E. Torrance, F. X. Sillion, D. P. Greenberg, 1991, "A Comprehensive Physical
//! Model for Light Reflection", SIGGRAPH '91. Formula: see [`super`]: eq. 25 as printed
//! (without the errata's exponential), eq. 78 with the paper's wave number in the exponent (so
//! D is HeWestin's), its series converged per channel, rough approximation blended in above
//! g = 18. Sampled with the tabulated half-vector sampler.
//!
//! Parameters: `roughness` σ0 (µm, 0.18, [0, FLT_MAX]), `autocorrelation` τ (µm, 3,
//! [0, FLT_MAX]), `eta` complex index per channel (n = 1.3, k = 0; [(0.1, 0), (5, 10)]).

use super::{build_complex, complex_of, COMPLEX_PARAMS, HE};
use crate::prelude::*;

fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
    build_complex("He", HE, p)
}

inventory::submit! {
    ModelRegistration {
        name: "He",
        description: "He-Torrance-Sillion-Greenberg physical BRDF (directional specular), as published",
        citation: "He, Torrance, Sillion, Greenberg 1991, A Comprehensive Physical Model for Light Reflection, SIGGRAPH",
        params: COMPLEX_PARAMS,
        build,
        differentiable: Some(|p, _| Ok(Box::new(complex_of("He", HE, p)))),
        ..ModelRegistration::DEFAULT
    }
}
