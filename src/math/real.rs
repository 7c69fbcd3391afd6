//! The number type a model is written over: one model code, instantiated for `f64` (the
//! values every tool uses), for forward-mode dual numbers ([`crate::math::dual::Dual`], exact
//! derivatives) and, later, for SIMD lanes of f64 (the C++ BBM's "backbones", Enoki's and
//! Dr.Jit's style).
//!
//! The trait is kept small: arithmetic, the elementary functions the models use, comparisons
//! that return a [`Mask`] and [`Real::select`]. Model code writes a branch on a number as a
//! mask and a select (`T::select(wi.z.le(0.0), zero, f)`), so that a packet type can drive it
//! lane by lane; a shortcut that skips work when no lane needs it is `if !mask.any()`.
//!
//! For `f64` every method is the plain f64 operation (the same bits as code written on f64
//! directly); for a dual number the value part is computed by the same operations, so values
//! with derivatives are bit-identical to values without.

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// The result of comparing numbers: `bool` for a scalar or a dual number, a lane mask for a
/// packet.
pub trait Mask:
    Copy + Debug + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// True when any lane is set.
    fn any(self) -> bool;
    /// True when every lane is set.
    fn all(self) -> bool;
}

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
}

/// A real number type that models are generic over (see the module docs).
pub trait Real:
    Copy
    + Debug
    + Send
    + Sync
    + 'static
    + From<f64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// What a comparison returns.
    type Mask: Mask;

    /// The f64 value (of the first lane, for a packet): for messages and tests, not for
    /// model arithmetic.
    fn value(self) -> f64;

    fn sqrt(self) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    fn powf(self, e: Self) -> Self;
    fn powi(self, n: i32) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn asin(self) -> Self;
    fn acos(self) -> Self;
    fn atan(self) -> Self;
    /// atan2(self, x), self being y.
    fn atan2(self, x: Self) -> Self;
    fn abs(self) -> Self;
    /// 1/self.
    fn recip(self) -> Self;
    /// The error function (fdlibm's, as [`crate::math::special::erf`]).
    fn erf(self) -> Self;
    /// The complementary error function (as [`crate::math::special::erfc`]).
    fn erfc(self) -> Self;
    /// f64::min's rule: the other number where one is NaN.
    fn min(self, o: Self) -> Self;
    /// f64::max's rule: the other number where one is NaN.
    fn max(self, o: Self) -> Self;

    fn lt(self, o: impl Into<Self>) -> Self::Mask;
    fn le(self, o: impl Into<Self>) -> Self::Mask;
    fn gt(self, o: impl Into<Self>) -> Self::Mask;
    fn ge(self, o: impl Into<Self>) -> Self::Mask;
    fn eq(self, o: impl Into<Self>) -> Self::Mask;
    /// Finite (neither infinite nor NaN), by the value.
    fn is_finite(self) -> Self::Mask;

    /// `t` where `m` is set, else `f` (lane by lane).
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;

    /// √max(self, 0).
    #[inline(always)]
    fn safe_sqrt(self) -> Self {
        self.max(Self::from(0.0)).sqrt()
    }

    /// ln(1 + self), accurate near 0 (f64::ln_1p).
    fn ln_1p(self) -> Self;
    /// e^self − 1, accurate near 0 (f64::exp_m1).
    fn exp_m1(self) -> Self;
    /// The hyperbolic sine (f64::sinh).
    fn sinh(self) -> Self;
    /// The inverse hyperbolic cosine, for self ≥ 1 (f64::acosh).
    fn acosh(self) -> Self;
    /// self^e for a base self ≥ 0: f64::powf's value. Where the base is 0 its derivative is
    /// the limit from above: 0ᵉ is constant in e, and the base contributes e·0^(e−1) only
    /// through partials it has (so a clamped base at 0 gives 0, not 0·∞ = NaN).
    fn powf_nonneg(self, e: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn value(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        f64::powf(self, e)
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        f64::tan(self)
    }
    #[inline(always)]
    fn asin(self) -> Self {
        f64::asin(self)
    }
    #[inline(always)]
    fn acos(self) -> Self {
        f64::acos(self)
    }
    #[inline(always)]
    fn atan(self) -> Self {
        f64::atan(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        f64::recip(self)
    }
    #[inline(always)]
    fn erf(self) -> Self {
        crate::math::special::erf(self)
    }
    #[inline(always)]
    fn erfc(self) -> Self {
        crate::math::special::erfc(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn lt(self, o: impl Into<Self>) -> bool {
        self < o.into()
    }
    #[inline(always)]
    fn le(self, o: impl Into<Self>) -> bool {
        self <= o.into()
    }
    #[inline(always)]
    fn gt(self, o: impl Into<Self>) -> bool {
        self > o.into()
    }
    #[inline(always)]
    fn ge(self, o: impl Into<Self>) -> bool {
        self >= o.into()
    }
    #[inline(always)]
    fn eq(self, o: impl Into<Self>) -> bool {
        self == o.into()
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(m: bool, t: Self, f: Self) -> Self {
        if m {
            t
        } else {
            f
        }
    }
    #[inline(always)]
    fn ln_1p(self) -> Self {
        f64::ln_1p(self)
    }
    #[inline(always)]
    fn exp_m1(self) -> Self {
        f64::exp_m1(self)
    }
    #[inline(always)]
    fn sinh(self) -> Self {
        f64::sinh(self)
    }
    #[inline(always)]
    fn acosh(self) -> Self {
        f64::acosh(self)
    }
    #[inline(always)]
    fn powf_nonneg(self, e: Self) -> Self {
        f64::powf(self, e)
    }
}

/// x clamped to [lo, hi] by f64::clamp's rule (NaN stays NaN), as selects: the clamp of model
/// code written over any number type.
#[inline(always)]
pub fn clamp_of<T: Real>(x: T, lo: f64, hi: f64) -> T {
    let x = T::select(x.lt(lo), T::from(lo), x);
    T::select(x.gt(hi), T::from(hi), x)
}
