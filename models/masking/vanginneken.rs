//! Van Ginneken et al. 1998 ("Diffuse and specular reflectance from rough surfaces", Applied
//! Optics 37(1)) interpolation between correlated and uncorrelated masking (Heitz 2014,
//! eq. 101): with φ = |φ_i − φ_o| (BBM: in [0, 2π), not folded) and λ = 4.41φ / (4.41φ + 1),
//! G = G1(i) G1(o) / (max(G1(i), G1(o)) + λ (min(G1(i), G1(o)) − G1(i) G1(o))).

use super::MaskingShadowing;
use crate::math::{Real, EPS, V3};
use crate::models::ndf::Distribution;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VanGinneken;

impl MaskingShadowing for VanGinneken {
    #[inline(always)]
    fn g_of<T: Real, D: Distribution<T>>(&self, ndf: &D, wi: V3<T>, wo: V3<T>, m: V3<T>) -> T {
        let (gi, go) = (ndf.g1_of(wi, m), ndf.g1_of(wo, m));
        let phi = (wi.phi() - wo.phi()).abs();
        let lambda = phi * 4.41 / (phi * 4.41 + 1.0);
        let den = gi.max(go) + lambda * (gi.min(go) - gi * go);
        let zero = wi.dot(m).le(0.0) | wo.dot(m).le(0.0) | den.le(EPS);
        T::select(zero, T::from(0.0), gi * go / den)
    }
}
