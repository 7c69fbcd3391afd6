//! Uncorrelated (separable) Smith masking-shadowing: G = G1(wi) G1(wo) (Heitz 2014, eq. 98).

use super::MaskingShadowing;
use crate::math::{Real, V3};
use crate::models::ndf::Distribution;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Uncorrelated;

impl MaskingShadowing for Uncorrelated {
    #[inline(always)]
    fn g_of<T: Real, D: Distribution<T>>(&self, ndf: &D, wi: V3<T>, wo: V3<T>, m: V3<T>) -> T {
        let back = wi.dot(m).le(0.0) | wo.dot(m).le(0.0);
        T::select(back, T::from(0.0), ndf.g1_of(wi, m) * ndf.g1_of(wo, m))
    }
}
