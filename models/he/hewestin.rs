//! HeWestin: the He et al. 1991 BRDF as implemented by Westin et al.
//!
//! X. D. He, K. E. Torrance, F. X. Sillion, D. P. Greenberg, 1991, "A Comprehensive Physical
//! Model for Light Reflection", SIGGRAPH '91, following the reference code of S. H. Westin
//! et al. (Cornell). Formula: see [`super`]: eq. 25 with the errata's exp(−x²), eq. 78 with
//! the exponent base v_xy²τ²π²/λ² (the paper's, with the wave number written out), its series
//! converged per channel, rough approximation blended in above g = 18. BBM judges this
//! variant the most consistent. Sampled with the tabulated half-vector sampler.
//!
//! Parameters: `roughness` σ0 (µm, 0.18), `autocorrelation` τ (µm, 3), `eta` complex index
//! per channel (n = 1.3, k = 0).

use super::{build_complex, complex_of, COMPLEX_PARAMS, HE_WESTIN};
use crate::prelude::*;

fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
    build_complex("HeWestin", HE_WESTIN, p)
}

inventory::submit! {
    ModelRegistration {
        name: "HeWestin",
        description: "He-Torrance-Sillion-Greenberg BRDF, Westin et al.'s formulation",
        citation: "He, Torrance, Sillion, Greenberg 1991, A Comprehensive Physical Model for Light Reflection, SIGGRAPH (Westin et al.'s implementation)",
        params: COMPLEX_PARAMS,
        build,
        differentiable: Some(|p, _| Ok(Box::new(complex_of("HeWestin", HE_WESTIN, p)))),
        ..ModelRegistration::DEFAULT
    }
}
