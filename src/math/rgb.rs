//! RGB triples over any [`Real`]: the spectra of the generic model code. `Rgb<f64>` is
//! [`Spectrum`] (free conversions; every operation per channel, as `Spectrum`'s).

use crate::math::real::Real;
use crate::spectrum::Spectrum;
use std::ops::{Add, Div, Mul, Sub};

/// An RGB triple of numbers of type `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgb<T>(pub [T; 3]);

impl<T: Real> Rgb<T> {
    /// The same value in every channel.
    #[inline(always)]
    pub fn splat(v: T) -> Self {
        Rgb([v; 3])
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Rgb::splat(T::from(0.0))
    }
    /// The mean of the channels (as [`Spectrum::mean`]).
    #[inline(always)]
    pub fn mean(self) -> T {
        (self.0[0] + self.0[1] + self.0[2]) / 3.0
    }
    #[inline(always)]
    pub fn map(self, f: impl Fn(T) -> T) -> Self {
        Rgb(self.0.map(f))
    }
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(T, T) -> T) -> Self {
        let [a, b, c] = self.0;
        let [x, y, z] = o.0;
        Rgb([f(a, x), f(b, y), f(c, z)])
    }
    /// `t` where `m` is set, else `f`, in every channel.
    #[inline(always)]
    pub fn select(m: T::Mask, t: Self, f: Self) -> Self {
        t.zip(f, |a, b| T::select(m, a, b))
    }
    /// The f64 values (the first lane of a packet).
    #[inline(always)]
    pub fn value(self) -> Spectrum {
        Spectrum(self.0.map(T::value))
    }
}

impl From<Spectrum> for Rgb<f64> {
    #[inline(always)]
    fn from(s: Spectrum) -> Self {
        Rgb(s.0)
    }
}

impl From<Rgb<f64>> for Spectrum {
    #[inline(always)]
    fn from(s: Rgb<f64>) -> Self {
        Spectrum(s.0)
    }
}

macro_rules! ops {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl<T: Real> $tr for Rgb<T> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<T: Real> $tr<T> for Rgb<T> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: T) -> Self {
                self.map(|a| a $op o)
            }
        }
    )*};
}
ops!(Add add +, Sub sub -, Mul mul *, Div div /);
