//! Fresnel reflectance of a smooth dielectric interface, from either side, with the cosine of
//! the refracted direction (Born & Wolf, "Principles of Optics", §1.5; the exact unpolarised
//! formula, as Walter et al. 2007 eq. 22 and Mitsuba 3's `fresnel`).
//!
//! The interface has normal n (+z side outside, index 1; the other side index η). For the
//! signed cosine c = w·n of a direction w on the incident side, the relative index is
//! η' = η (c > 0, from outside) or 1/η (c < 0, from inside); with sin²θt = (1 − c²)/η'²,
//! cos θt = √(1 − sin²θt) (total internal reflection when sin²θt ≥ 1: F = 1),
//! rs = (|c| − η' cos θt)/(|c| + η' cos θt), rp = (η'|c| − cos θt)/(η'|c| + cos θt),
//! F = ½(rs² + rp²). The refracted cosine is returned with the sign of the far side (−sign c).

use super::FresnelOf;
use crate::math::rgb::Rgb;
use crate::math::{clamp_of, Real};

/// A dielectric interface, over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dielectric<T = f64> {
    /// Index of refraction of the medium on the −n side relative to the +n side.
    pub eta: T,
}

/// The reflectance and the refracted direction's cosine at a dielectric interface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refraction<T = f64> {
    /// Fresnel reflectance F ∈ [0, 1] (1 under total internal reflection).
    pub reflectance: T,
    /// Signed cosine of the refracted direction (opposite sign to the incident cosine; 0
    /// under total internal reflection).
    pub cos_t: T,
    /// Index of the far side over the incident side (η' above).
    pub eta_t: T,
}

impl<T: Real> Dielectric<T> {
    /// [`Refraction`] for the signed cosine `cos_i` between the incident direction and n.
    /// The special cases (no interface at η' = 1, total internal reflection) are selects,
    /// so that one code serves values and derivatives.
    #[inline]
    pub fn refraction(&self, cos_i: T) -> Refraction<T> {
        let (zero, one) = (T::from(0.0), T::from(1.0));
        let outside = cos_i.ge(0.0);
        let eta_t = T::select(outside, self.eta, one / self.eta);
        let c = cos_i.abs().min(one);
        // At η' = 1 nothing reflects and the direction goes straight on.
        let matched = eta_t.eq(1.0);
        let sin2_t = (one - c * c) / (eta_t * eta_t);
        let tir = sin2_t.gt(1.0);
        let ct = (one - sin2_t).sqrt();
        let rs = (c - eta_t * ct) / (c + eta_t * ct);
        let rp = (eta_t * c - ct) / (eta_t * c + ct);
        // c = ct = 0 only for η' = 1 at grazing incidence, where nothing is reflected.
        let f = (rs * rs + rp * rp) * 0.5;
        let f = T::select(f.is_finite(), clamp_of(f, 0.0, 1.0), zero);
        let cos_t = T::select(outside, -ct, ct);
        Refraction {
            reflectance: T::select(matched, zero, T::select(tir, one, f)),
            cos_t: T::select(
                matched,
                -clamp_of(cos_i, -1.0, 1.0),
                T::select(tir, zero, cos_t),
            ),
            eta_t,
        }
    }

    /// The transmittance 1 − F of a refraction between directions at cosines `c1` and `c2`
    /// (magnitudes) to the normal, on sides of relative index `n21` = η₂/η₁: ½(ts + tp) with
    /// ts = 4 n c1 c2/(c1 + n c2)², tp = 4 n c1 c2/(n c1 + c2)². Written without 1 − F, which
    /// loses all precision where F is near 1 (grazing): swapping the sides (c2, c1, 1/n)
    /// gives the same value to round-off, as generalised reciprocity needs.
    pub fn transmittance(c1: T, c2: T, n21: T) -> T {
        let p = n21 * 4.0 * c1 * c2;
        let (s, q) = (c1 + n21 * c2, n21 * c1 + c2);
        let t = (p / (s * s) + p / (q * q)) * 0.5;
        T::select(t.is_finite(), clamp_of(t, 0.0, 1.0), T::from(0.0))
    }

    /// The reflectance alone, for the signed cosine `cos_i`.
    #[inline]
    pub fn scalar(&self, cos_i: T) -> T {
        self.refraction(cos_i).reflectance
    }
}

impl<T: Real> FresnelOf<T> for Dielectric<T> {
    fn fresnel(&self, cos: T) -> Rgb<T> {
        Rgb::splat(self.scalar(cos))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fresnel::cook::Cook;

    #[test]
    fn agrees_with_cook_from_outside() {
        for eta in [1.1, 1.5, 2.4] {
            for c in [1e-3, 0.2, 0.5, 0.8, 1.0] {
                let a = Dielectric { eta }.scalar(c);
                let b = Cook { eta }.scalar(c);
                assert!((a - b).abs() < 1e-12, "η {eta}, c {c}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn inside_is_the_inverse_index_with_total_internal_reflection() {
        let d = Dielectric { eta: 1.5 };
        // The critical angle: sin θc = 1/1.5.
        let cc = (1.0f64 - 1.0 / 2.25).sqrt();
        assert_eq!(d.scalar(-(cc - 1e-6)), 1.0);
        assert!(d.scalar(-(cc + 1e-3)) < 1.0);
        // Below the critical angle, from inside = Cook with 1/η.
        for c in [0.8, 0.95, 1.0] {
            let a = d.scalar(-c);
            let b = Cook { eta: 1.0 / 1.5 }.scalar(c);
            assert!((a - b).abs() < 1e-12, "{c}: {a} vs {b}");
        }
    }

    #[test]
    fn transmittance_is_the_same_from_both_sides_and_snell_holds() {
        // F(θi, η) = F(θt, 1/η) for the refracted pair (Stokes relations).
        let d = Dielectric { eta: 1.7 };
        for c in [0.05, 0.3, 0.7, 1.0] {
            let r = d.refraction(c);
            assert!(r.cos_t < 0.0);
            let back = d.refraction(r.cos_t);
            assert!((back.reflectance - r.reflectance).abs() < 1e-12, "{c}");
            assert!((back.cos_t - c).abs() < 1e-12, "{c}: {}", back.cos_t);
            // sin θi = η sin θt
            let (si, st) = ((1.0 - c * c).sqrt(), (1.0 - r.cos_t * r.cos_t).sqrt());
            assert!((si - 1.7 * st).abs() < 1e-12);
        }
        // Index matched: nothing reflects.
        assert_eq!(Dielectric { eta: 1.0 }.scalar(0.3), 0.0);
        assert_eq!(Dielectric { eta: 1.0 }.scalar(0.0), 0.0);
    }

    #[test]
    fn transmittance_is_one_minus_the_reflectance_without_its_cancellation() {
        let d = Dielectric { eta: 1.5 };
        for c in [1e-6, 1e-3, 0.1, 0.5, 1.0] {
            let r = d.refraction(c);
            let t = Dielectric::transmittance(c, r.cos_t.abs(), 1.5);
            assert!((t - (1.0 - r.reflectance)).abs() < 1e-12, "{c}");
            // From the other side with the inverse index: the same to round-off.
            let back = Dielectric::transmittance(r.cos_t.abs(), c, 1.0 / 1.5);
            assert!((back - t).abs() <= 4e-16 * t, "{c}: {back} vs {t}");
        }
        // At grazing incidence T → 0 and keeps its relative precision (1 − F would not).
        let t = Dielectric::transmittance(1e-12, 0.745, 1.5);
        let expected = 2e-12 * (1.0 / 1.5 + 1.5) / 0.745;
        assert!((t - expected).abs() < 1e-9 * expected, "{t} vs {expected}");
    }
}
