//! What a model file needs, in one import.

pub use crate::bsdf::{
    Bsdf, BsdfSample, Component, DirectionalAlbedoOf, MicrofacetLobeOf, ModelError,
    ModelRegistration, TransportMode,
};
pub use crate::math::frame::Frame;
pub use crate::math::rgb::Rgb;
pub use crate::math::spherical;
pub use crate::math::{clamp_of, Mask, Real, V3};
pub use crate::math::{
    div_by_product, halfway, reflect, reflect_z, safe_sqrt, saturate, sign, DVec2, DVec3, EPS,
};
pub use crate::params::{ParamFlags, ParamKind, ParamSpec, ParamValue, Params, FLT_MAX};
pub use crate::spectrum::Spectrum;
pub use std::f64::consts::PI;

/// True when both numbers of a sample are in [0, 1] (BBM's validity rule for `u`).
#[inline]
pub fn valid_u(u: [f64; 2]) -> bool {
    (0.0..=1.0).contains(&u[0]) && (0.0..=1.0).contains(&u[1])
}
