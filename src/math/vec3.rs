//! Three-vectors over any [`Real`]: the directions of the generic model code.
//!
//! Every operation is written as glam's `DVec3` writes it (the same operations in the same
//! order), so `V3<f64>` gives glam's bits and a model moved from `DVec3` to `V3<T>` keeps its
//! values exactly; the conversions to and from `DVec3` are free.

use crate::math::real::Real;
use crate::math::DVec3;
use std::ops::{Add, Mul, Neg, Sub};

/// A vector (x, y, z) of numbers of type `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Real> V3<T> {
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        V3 { x, y, z }
    }
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = T::from(0.0);
        V3 { x: z, y: z, z }
    }
    /// glam's `dot`: (x·x') + (y·y') + (z·z').
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }
    #[inline(always)]
    pub fn length(self) -> T {
        self.dot(self).sqrt()
    }
    /// glam's `normalize`: self · (1/|self|).
    #[inline(always)]
    pub fn normalize(self) -> Self {
        self * self.length().recip()
    }
    /// glam's `normalize_or_zero`: zero where 1/|self| is not a positive finite number.
    #[inline(always)]
    pub fn normalize_or_zero(self) -> Self {
        let rcp = self.length().recip();
        let ok = rcp.is_finite() & rcp.gt(0.0);
        let n = self * rcp;
        let zero = T::from(0.0);
        V3::new(
            T::select(ok, n.x, zero),
            T::select(ok, n.y, zero),
            T::select(ok, n.z, zero),
        )
    }
    /// glam's `reflect` (`self` about the unit `normal`): self − 2 (self·n) n.
    #[inline(always)]
    pub fn reflect(self, normal: Self) -> Self {
        self - normal * (self.dot(normal) * 2.0)
    }
    /// The normalised half vector of `self` and `o` (glam's `(a + b).normalize_or_zero()`).
    #[inline(always)]
    pub fn halfway(self, o: Self) -> Self {
        (self + o).normalize_or_zero()
    }
    /// The azimuth in [0, 2π) ([`crate::math::spherical::phi`]).
    #[inline(always)]
    pub fn phi(self) -> T {
        let p = self.y.atan2(self.x);
        T::select(p.lt(0.0), p + 2.0 * std::f64::consts::PI, p)
    }
    /// The f64 values (the first lane of a packet).
    #[inline(always)]
    pub fn value(self) -> DVec3 {
        DVec3::new(self.x.value(), self.y.value(), self.z.value())
    }
}

impl From<DVec3> for V3<f64> {
    #[inline(always)]
    fn from(v: DVec3) -> Self {
        V3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<V3<f64>> for DVec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        DVec3::new(v.x, v.y, v.z)
    }
}

impl<T: Real> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl<T: Real> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl<T: Real> Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3::new(-self.x, -self.y, -self.z)
    }
}
impl<T: Real> Mul<T> for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The generic operations give glam's bits on f64.
    #[test]
    fn f64_vectors_give_glams_bits() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let mut v = || DVec3::new(rng.gen_range(-2.0..2.0), rng.gen(), rng.gen::<f64>() - 0.3);
        for _ in 0..1000 {
            let (a, b) = (v(), v());
            let (ga, gb) = (V3::from(a), V3::from(b));
            assert_eq!(ga.dot(gb).to_bits(), a.dot(b).to_bits());
            assert_eq!(DVec3::from(ga.cross(gb)), a.cross(b));
            assert_eq!(DVec3::from(ga.normalize()), a.normalize());
            assert_eq!(
                DVec3::from((ga + gb).normalize_or_zero()),
                (a + b).normalize_or_zero()
            );
            let n = b.normalize();
            assert_eq!(DVec3::from(ga.reflect(V3::from(n))), a.reflect(n));
        }
        assert_eq!(
            DVec3::from(V3::<f64>::zero().normalize_or_zero()),
            DVec3::ZERO
        );
    }
}
