//! HeHolzschuch: the He et al. 1991 BRDF as implemented by Holzschuch and Pacanowski.
//!
//! X. D. He, K. E. Torrance, F. X. Sillion, D. P. Greenberg, 1991, "A Comprehensive Physical
//! Model for Light Reflection", SIGGRAPH '91, following N. Holzschuch and R. Pacanowski,
//! "Demystifying the He-Torrance-Sillion-Greenberg BRDF" (notes and errata). Formula: see
//! [`super`]: eq. 25 with the errata's exp(−x²), eq. 78 with the paper's wave number in the
//! exponent and without the rough approximation: its series is summed until it has converged
//! at any roughness (BBM stops after 10 terms, as their code does, which its own header calls
//! insufficient: rough surfaces collapsed to ~0 and their sampling table underflowed). Only
//! beyond g = 10⁵ ([`super::SERIES_LIMIT`], σ0 ≳ 10 µm), where the series would take thousands
//! of terms, it takes Beckmann's rough limit, within 1.1e-5 of the lobe's peak there. Below
//! g = 18 it equals HeWestin. Sampled with the tabulated half-vector sampler.
//!
//! Parameters: `roughness` σ0 (µm, 0.18), `autocorrelation` τ (µm, 3), `eta` complex index
//! per channel (n = 1.3, k = 0).

use super::{build_complex, complex_of, COMPLEX_PARAMS, HE_HOLZSCHUCH};
use crate::prelude::*;

fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
    build_complex("HeHolzschuch", HE_HOLZSCHUCH, p)
}

inventory::submit! {
    ModelRegistration {
        name: "HeHolzschuch",
        description: "He-Torrance-Sillion-Greenberg BRDF, Holzschuch-Pacanowski formulation (the series without the rough approximation)",
        citation: "He, Torrance, Sillion, Greenberg 1991, A Comprehensive Physical Model for Light Reflection, SIGGRAPH (Holzschuch and Pacanowski's implementation)",
        params: COMPLEX_PARAMS,
        build,
        differentiable: Some(|p, _| Ok(Box::new(complex_of("HeHolzschuch", HE_HOLZSCHUCH, p)))),
        ..ModelRegistration::DEFAULT
    }
}
