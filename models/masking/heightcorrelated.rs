//! Height-correlated Smith masking-shadowing (Heitz 2014, JCGT 3(2), eq. 99), written with
//! G1 as BBM does: G = G1(i) G1(o) / (G1(i) + G1(o) − G1(i) G1(o)) = 1 / (1 + Λ(i) + Λ(o)).

use super::MaskingShadowing;
use crate::math::{Real, EPS, V3};
use crate::models::ndf::Distribution;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeightCorrelated;

impl MaskingShadowing for HeightCorrelated {
    #[inline(always)]
    fn g_of<T: Real, D: Distribution<T>>(&self, ndf: &D, wi: V3<T>, wo: V3<T>, m: V3<T>) -> T {
        let (gi, go) = (ndf.g1_of(wi, m), ndf.g1_of(wo, m));
        let den = gi + go - gi * go;
        let zero = wi.dot(m).le(0.0) | wo.dot(m).le(0.0) | den.le(EPS);
        T::select(zero, T::from(0.0), gi * go / den)
    }
}
