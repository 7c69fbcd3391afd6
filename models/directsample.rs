//! The specular sample of a lobe that draws `wi` itself (about an axis such as the mirror
//! direction, not by reflecting `wo` about a half vector): Phong, Lafortune and LowSmooth.
//! The sample carries the model's own density, so that `sample` and `pdf` agree.

use crate::prelude::*;

/// The specular component's sample `draw(u)` with density `pdf(wi)`; none for a request
/// without the specular component, an invalid `u`, or where `draw` finds no direction.
#[inline]
pub fn sample_specular(
    u: [f64; 2],
    c: Component,
    draw: impl FnOnce([f64; 2]) -> Option<DVec3>,
    pdf: impl FnOnce(DVec3) -> f64,
) -> Option<BsdfSample> {
    if !c.has_specular() || !valid_u(u) {
        return None;
    }
    let wi = draw(u)?;
    Some(BsdfSample {
        direction: wi,
        pdf: pdf(wi),
        component: Component::SPECULAR,
    })
}

/// Where no specular density is defined: `wi` or `wo` below the horizon (where the densities
/// are 0), lane by lane (the pdfs are written over the number type).
#[inline(always)]
pub fn below_horizon<T: Real>(wi: V3<T>, wo: V3<T>) -> T::Mask {
    wi.z.lt(0.0) | wo.z.lt(0.0)
}
