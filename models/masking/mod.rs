//! Joint masking-shadowing terms G(wi, wo, m) built from an NDF's G1 (Heitz 2014, JCGT 3(2)).

pub mod heightcorrelated;
pub mod uncorrelated;
pub mod vanginneken;
pub mod vgroove;

use crate::math::{DVec3, Real, V3};
use crate::models::ndf::{Distribution, Ndf};

/// A joint masking-shadowing function, written once over the number type.
pub trait MaskingShadowing: Send + Sync + std::fmt::Debug + Clone + Default {
    /// G(wi, wo, m); 0 unless wi·m > 0 and wo·m > 0.
    fn g_of<T: Real, D: Distribution<T>>(&self, ndf: &D, wi: V3<T>, wo: V3<T>, m: V3<T>) -> T;
    /// [`MaskingShadowing::g_of`] on f64 directions.
    #[inline(always)]
    fn g<D: Ndf>(&self, ndf: &D, wi: DVec3, wo: DVec3, m: DVec3) -> f64 {
        self.g_of(ndf, wi.into(), wo.into(), m.into())
    }
}
