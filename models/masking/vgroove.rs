//! V-groove masking-shadowing (Torrance & Sparrow 1967, "Theory for Off-Specular Reflection
//! from Roughened Surfaces", JOSA 57(9)), as used by Cook & Torrance 1982:
//! G = min(1, 2 m.z i.z / (i·m), 2 m.z o.z / (o·m)). It does not depend on the NDF.

use super::MaskingShadowing;
use crate::math::{Real, V3};
use crate::models::ndf::Distribution;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VGroove;

impl MaskingShadowing for VGroove {
    #[inline(always)]
    fn g_of<T: Real, D: Distribution<T>>(&self, _: &D, wi: V3<T>, wo: V3<T>, m: V3<T>) -> T {
        let (im, om) = (wi.dot(m), wo.dot(m));
        let g = (m.z * 2.0 * wi.z / im)
            .min(m.z * 2.0 * wo.z / om)
            .min(T::from(1.0));
        T::select(im.le(0.0) | om.le(0.0), T::from(0.0), g)
    }
}
