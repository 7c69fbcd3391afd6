//! Core math: spherical coordinates, shading frames, warps and small numeric helpers.

pub mod chi2;
pub mod cubature;
pub mod dual;
pub mod exp4;
pub mod frame;
pub mod marginal2d;
pub mod packet;
pub mod quadrature;
pub mod real;
pub mod rgb;
pub mod small_angle;
pub mod special;
pub mod special_of;
pub mod spherical;
pub mod stats;
pub mod vec3;
pub mod warp;

pub use glam::{DVec2, DVec3};
pub use real::{clamp_of, Mask, Real};
pub use vec3::V3;

/// BBM's epsilon: the single-precision machine epsilon. BBM's models use it as the
/// threshold of their horizon and degeneracy tests; bbm keeps the same thresholds so that
/// values agree with the reference near those edges.
pub const EPS: f64 = f32::EPSILON as f64;

/// sqrt(max(x, 0)).
#[inline]
pub fn safe_sqrt(x: f64) -> f64 {
    x.max(0.0).sqrt()
}

/// copysign(1, x): +1 for +0, -1 for -0.
#[inline]
pub fn sign(x: f64) -> f64 {
    1f64.copysign(x)
}

/// Normalised half vector of `a` and `b`.
#[inline]
pub fn halfway(a: DVec3, b: DVec3) -> DVec3 {
    (a + b).normalize_or_zero()
}

/// The unit vector of `v`, scaled by its largest component first so that the length
/// neither overflows (`[1e308, 1e308, 1e308]`) nor underflows (`[1e-320, 0, 0]`); `None`
/// for a zero or non-finite vector.
pub fn normalize_safely(v: DVec3) -> Option<DVec3> {
    let m = v.abs().max_element();
    if !v.is_finite() || m <= 0.0 {
        return None;
    }
    Some((v / m).normalize())
}

/// Mirror `v` about the unit vector `n`: 2(n·v)n − v.
#[inline]
pub fn reflect(v: DVec3, n: DVec3) -> DVec3 {
    2.0 * n.dot(v) * n - v
}

/// Mirror `v` about the normal +z: (−x, −y, z).
#[inline]
pub fn reflect_z(v: DVec3) -> DVec3 {
    DVec3::new(-v.x, -v.y, v.z)
}

/// x^n computed as exp(n·ln x) with the conventions 0^0 = 1 and 0^n = 0 for n > 0,
/// so large exponents never overflow to inf·0.
#[inline]
pub fn powf_safe(x: f64, n: f64) -> f64 {
    if x <= 0.0 {
        if n == 0.0 {
            1.0
        } else {
            0.0
        }
    } else {
        x.powf(n)
    }
}

/// The ceiling of BSDF values and densities: far beyond any physical value, with headroom
/// (1e8) below the f64 range so that mixture weights and sums of capped values stay finite.
pub const HUGE: f64 = 1e300;

/// Cap a BSDF value or density at ±[`HUGE`] (NaN passes through). For values whose exact
/// value exceeds the f64 range, e.g. a microfacet lobe divided by i.z·o.z ≈ 1e-312 at
/// grazing angles.
#[inline(always)]
pub fn saturate<T: Real>(x: T) -> T {
    // f64::clamp's rule, as selects.
    let capped = T::select(x.gt(HUGE), T::from(HUGE), x);
    T::select(x.lt(-HUGE), T::from(-HUGE), capped)
}

/// x / (a·b) for a, b > 0 without letting a·b underflow to 0: divides by the larger factor
/// first, so the result is the same for (a, b) and (b, a) (reciprocity survives round-off).
#[inline(always)]
pub fn div_by_product<T: Real>(x: T, a: T, b: T) -> T {
    let a_larger = a.ge(b);
    let (big, small) = (T::select(a_larger, a, b), T::select(a_larger, b, a));
    let p = big * small;
    let normal = p.ge(f64::MIN_POSITIVE);
    if normal.all() {
        return x / p;
    }
    T::select(normal, x / p, x / big / small)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalising_survives_extreme_lengths() {
        let big = normalize_safely(DVec3::splat(1e308)).unwrap();
        assert!(
            (big - DVec3::splat(1.0 / 3f64.sqrt())).length() < 1e-15,
            "{big}"
        );
        assert_eq!(
            normalize_safely(DVec3::new(5e-324, 0.0, 0.0)),
            Some(DVec3::X)
        );
        assert_eq!(
            normalize_safely(DVec3::new(0.0, -2.0, 0.0)),
            Some(-DVec3::Y)
        );
        assert_eq!(normalize_safely(DVec3::ZERO), None);
        assert_eq!(normalize_safely(DVec3::new(f64::NAN, 0.0, 1.0)), None);
        assert_eq!(normalize_safely(DVec3::new(f64::INFINITY, 0.0, 1.0)), None);
    }

    #[test]
    fn div_by_product_is_symmetric_and_does_not_underflow() {
        assert_eq!(
            div_by_product(1.0, 1e-300, 1e-12),
            div_by_product(1.0, 1e-12, 1e-300)
        );
        assert!(div_by_product(1e-20, 1e-300, 1e-12).is_finite());
        assert_eq!(div_by_product(6.0, 2.0, 3.0), 1.0);
        for (x, a, b) in [
            (3.7e-300, 0.0172, 0.3),
            (1e-310, 0.5, 0.25),
            (2.0, 1e-160, 1e-170),
        ] {
            assert_eq!(div_by_product(x, a, b), div_by_product(x, b, a));
        }
        assert_eq!(saturate(f64::INFINITY), HUGE);
        assert!(saturate(f64::NAN).is_nan());
    }
}
