//! RGB spectra: three f64 channels with component-wise arithmetic.

use std::ops::{
    Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign,
};

/// An RGB spectrum (linear, unbounded). All arithmetic is per channel. `repr(transparent)`:
/// a slice of spectra has the layout of a slice of `[f64; 3]`, so bindings can write results
/// straight into an `(N, 3)` float64 buffer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(transparent)]
pub struct Spectrum(pub [f64; 3]);

impl Spectrum {
    pub const ZERO: Spectrum = Spectrum([0.0; 3]);
    pub const ONE: Spectrum = Spectrum([1.0; 3]);

    pub const fn new(r: f64, g: f64, b: f64) -> Self {
        Spectrum([r, g, b])
    }
    /// The same value in every channel.
    pub const fn splat(v: f64) -> Self {
        Spectrum([v; 3])
    }
    pub fn r(self) -> f64 {
        self.0[0]
    }
    pub fn g(self) -> f64 {
        self.0[1]
    }
    pub fn b(self) -> f64 {
        self.0[2]
    }
    /// Apply `f` to every channel.
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Spectrum([f(self.0[0]), f(self.0[1]), f(self.0[2])])
    }
    /// Combine two spectra channel by channel.
    pub fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Spectrum([
            f(self.0[0], o.0[0]),
            f(self.0[1], o.0[1]),
            f(self.0[2], o.0[2]),
        ])
    }
    /// Sum of the channels (BBM's `hsum`).
    pub fn sum(self) -> f64 {
        self.0[0] + self.0[1] + self.0[2]
    }
    /// Mean of the channels.
    pub fn mean(self) -> f64 {
        self.sum() / 3.0
    }
    /// Smallest channel (BBM's `hmin`).
    pub fn min_channel(self) -> f64 {
        self.0[0].min(self.0[1]).min(self.0[2])
    }
    /// Largest channel.
    pub fn max_channel(self) -> f64 {
        self.0[0].max(self.0[1]).max(self.0[2])
    }
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
    pub fn is_zero(self) -> bool {
        self.0.iter().all(|&v| v == 0.0)
    }
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }
    pub fn max(self, o: Self) -> Self {
        self.zip(o, f64::max)
    }
    pub fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }
}

impl From<[f64; 3]> for Spectrum {
    fn from(v: [f64; 3]) -> Self {
        Spectrum(v)
    }
}
impl From<f64> for Spectrum {
    fn from(v: f64) -> Self {
        Spectrum::splat(v)
    }
}
impl Index<usize> for Spectrum {
    type Output = f64;
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}
impl IndexMut<usize> for Spectrum {
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.0[i]
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl $tr for Spectrum {
            type Output = Spectrum;
            #[inline]
            fn $f(self, o: Spectrum) -> Spectrum {
                Spectrum([self.0[0] $op o.0[0], self.0[1] $op o.0[1], self.0[2] $op o.0[2]])
            }
        }
        impl $tr<f64> for Spectrum {
            type Output = Spectrum;
            #[inline]
            fn $f(self, o: f64) -> Spectrum {
                Spectrum([self.0[0] $op o, self.0[1] $op o, self.0[2] $op o])
            }
        }
        impl $atr for Spectrum {
            #[inline]
            fn $af(&mut self, o: Spectrum) {
                *self = *self $op o;
            }
        }
        impl $atr<f64> for Spectrum {
            #[inline]
            fn $af(&mut self, o: f64) {
                *self = *self $op o;
            }
        }
    };
}
binop!(Add, add, AddAssign, add_assign, +);
binop!(Sub, sub, SubAssign, sub_assign, -);
binop!(Mul, mul, MulAssign, mul_assign, *);
binop!(Div, div, DivAssign, div_assign, /);

impl Mul<Spectrum> for f64 {
    type Output = Spectrum;
    #[inline]
    fn mul(self, s: Spectrum) -> Spectrum {
        s * self
    }
}
impl Neg for Spectrum {
    type Output = Spectrum;
    fn neg(self) -> Spectrum {
        self.map(|v| -v)
    }
}
impl std::iter::Sum for Spectrum {
    fn sum<I: Iterator<Item = Spectrum>>(iter: I) -> Spectrum {
        iter.fold(Spectrum::ZERO, |a, b| a + b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_is_per_channel() {
        let a = Spectrum::new(1.0, 2.0, 3.0);
        let b = Spectrum::new(2.0, 4.0, 8.0);
        assert_eq!(a * b, Spectrum::new(2.0, 8.0, 24.0));
        assert_eq!(b / a, Spectrum::new(2.0, 2.0, 8.0 / 3.0));
        assert_eq!(a + 1.0, Spectrum::new(2.0, 3.0, 4.0));
        assert_eq!(a.sum(), 6.0);
        assert_eq!(b.min_channel(), 2.0);
        assert_eq!(2.0 * a, Spectrum::new(2.0, 4.0, 6.0));
    }
}
