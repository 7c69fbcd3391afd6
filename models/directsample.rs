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

/// Whether no specular density is defined: the request lacks the specular component, or `wi`
/// or `wo` lies below the horizon (where the densities are 0).
#[inline]
pub fn outside_specular(wi: DVec3, wo: DVec3, c: Component) -> bool {
    !c.has_specular() || wi.z < 0.0 || wo.z < 0.0
}
