//! The half-vector lobe shared by Ward's models (models/ward.rs and its variants) and
//! Ashikhmin & Shirley's (models/ashikhminshirley.rs and its variants): a specular lobe that
//! draws a half vector h from a density of its own, exactly normalised, and reflects `wo`
//! about it. The solid-angle density of the reflected direction i is p_h(h)/(4 i·h)
//! (Walter 2005, "Notes on the Ward BRDF"; Ashikhmin & Shirley 2000, eq. 8), 0 below the
//! horizon. Both lobes give it in log form, so that it does not overflow where the lobe is
//! sharp; this file holds the guards, the cap and the sampling around it, once.

use crate::models::microfacet::sample_half_vector_lobe;
use crate::models::ward::exp_capped;
use crate::prelude::*;

/// A half-vector lobe's density, over the number type `T`.
pub trait HalfVectorLobe<T: Real> {
    /// ln of the solid-angle density of i, given the unit half vector h of (i, o) with
    /// h.z > 0 and i·h = `ih` > 0.
    fn ln_pdf(&self, h: V3<T>, ih: T) -> T;

    /// The solid-angle density of `wi` drawn for `wo`: 0 where either is below the horizon
    /// or the half vector is not in front of both, else e^[`HalfVectorLobe::ln_pdf`] (capped).
    #[inline(always)]
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>) -> T {
        let zero = T::from(0.0);
        let below = wi.z.lt(0.0) | wo.z.lt(0.0);
        if below.all() {
            return zero;
        }
        let h = wi.halfway(wo);
        let ih = wi.dot(h);
        let none = below | h.z.le(0.0) | ih.le(0.0);
        if none.all() {
            return zero;
        }
        T::select(none, zero, exp_capped(self.ln_pdf(h, ih)))
    }
}

/// The sampling of a half-vector lobe (f64: a drawn direction has no derivative to ask for).
pub trait HalfVectorSampler: HalfVectorLobe<f64> {
    /// A half vector drawn from the lobe's density with the numbers `u`.
    fn sample_half(&self, u: [f64; 2]) -> DVec3;

    /// [`HalfVectorLobe::pdf_of`] on f64 directions.
    #[inline]
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.pdf_of(wi.into(), wo.into())
    }

    /// `wo` reflected about a drawn half vector (no horizon test).
    #[inline]
    fn sample_reflected(&self, wo: DVec3, u: [f64; 2]) -> DVec3 {
        reflect(wo, self.sample_half(u)).normalize()
    }

    /// The specular component's sample, with its density [`HalfVectorSampler::pdf`]; none
    /// for a request without the specular component, an invalid `u` or `wo` below the
    /// horizon.
    #[inline]
    fn sample_specular(&self, wo: DVec3, u: [f64; 2], c: Component) -> Option<BsdfSample> {
        sample_half_vector_lobe(wo, u, c, |u| self.sample_half(u), |wi| self.pdf(wi, wo))
    }
}
