//! Packets: [`F64x4`], four f64 lanes as one [`Real`], so that a model written once over its
//! number type evaluates four queries at a time (the C++ BBM's Enoki packets, Dr.Jit's
//! vectorised arrays). Branches in model code are masks ([`M4`]) and selects, which act lane
//! by lane here.
//!
//! Every lane computes exactly what f64 computes: arithmetic is lane-wise IEEE (which the
//! compiler turns into SIMD instructions), and the elementary functions call f64's
//! [`Real`] implementation per lane, so a packet's lanes are bit-identical to four scalar
//! evaluations (the tests below and models/ggx.rs's packet test prove it). Faster packet
//! versions of the transcendental functions, with their error bounds, come on top of this.

use super::real::{Mask, Real};
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// The number of lanes of [`F64x4`].
pub const LANES: usize = 4;

/// Four f64 lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F64x4(pub [f64; LANES]);

/// A lane mask of [`F64x4`]: the result of a comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct M4(pub [bool; LANES]);

impl F64x4 {
    /// Lane k is `f(k)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F64x4(std::array::from_fn(f))
    }

    /// `f` applied to every lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        F64x4(self.0.map(f))
    }

    /// `f` applied to the lanes of `self` and `o` pairwise.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        F64x4::from_fn(|k| f(self.0[k], o.0[k]))
    }

    /// The mask of the lanes where `f` holds.
    #[inline(always)]
    fn test(self, o: Self, f: impl Fn(f64, f64) -> bool) -> M4 {
        M4(std::array::from_fn(|k| f(self.0[k], o.0[k])))
    }
}

impl Mask for M4 {
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().all(|&b| b)
    }
}

impl BitAnd for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitand(self, o: M4) -> M4 {
        M4(std::array::from_fn(|k| self.0[k] & o.0[k]))
    }
}

impl BitOr for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitor(self, o: M4) -> M4 {
        M4(std::array::from_fn(|k| self.0[k] | o.0[k]))
    }
}

impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        M4(self.0.map(|b| !b))
    }
}

impl From<f64> for F64x4 {
    #[inline(always)]
    fn from(x: f64) -> Self {
        F64x4([x; LANES])
    }
}

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        self.map(|x| -x)
    }
}

/// The lane-wise binary operators, with a packet or an f64 (broadcast) on the right.
macro_rules! lanewise {
    ($($op:ident $f:ident $assign:ident $fa:ident => $sym:tt),*) => {$(
        impl $op for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                self.zip(o, |a, b| a $sym b)
            }
        }
        impl $op<f64> for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: f64) -> F64x4 {
                self.map(|a| a $sym o)
            }
        }
        impl $assign for F64x4 {
            #[inline(always)]
            fn $fa(&mut self, o: F64x4) {
                *self = *self $sym o;
            }
        }
    )*};
}

lanewise!(
    Add add AddAssign add_assign => +,
    Sub sub SubAssign sub_assign => -,
    Mul mul MulAssign mul_assign => *,
    Div div DivAssign div_assign => /
);

/// Methods that are f64's per lane, with no argument besides the packet.
macro_rules! per_lane {
    ($($f:ident),*) => {$(
        #[inline(always)]
        fn $f(self) -> Self {
            self.map(<f64 as Real>::$f)
        }
    )*};
}

/// Comparisons per lane.
macro_rules! compare {
    ($($f:ident => $sym:tt),*) => {$(
        #[inline(always)]
        fn $f(self, o: impl Into<Self>) -> M4 {
            self.test(o.into(), |a, b| a $sym b)
        }
    )*};
}

impl Real for F64x4 {
    type Mask = M4;

    #[inline(always)]
    fn value(self) -> f64 {
        self.0[0]
    }

    per_lane!(
        sqrt, exp, ln, sin, cos, tan, asin, acos, atan, abs, recip, erf, erfc, ln_1p, exp_m1, sinh,
        acosh
    );

    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        self.zip(e, <f64 as Real>::powf)
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        self.map(|x| <f64 as Real>::powi(x, n))
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        self.zip(x, <f64 as Real>::atan2)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, <f64 as Real>::min)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, <f64 as Real>::max)
    }
    #[inline(always)]
    fn powf_nonneg(self, e: Self) -> Self {
        self.zip(e, <f64 as Real>::powf_nonneg)
    }

    compare!(lt => <, le => <=, gt => >, ge => >=, eq => ==);

    #[inline(always)]
    fn is_finite(self) -> M4 {
        M4(self.0.map(f64::is_finite))
    }

    #[inline(always)]
    fn select(m: M4, t: Self, f: Self) -> Self {
        F64x4::from_fn(|k| if m.0[k] { t.0[k] } else { f.0[k] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lanes() -> [f64; LANES] {
        [0.3, -1.7, 2.5e-8, 41.0]
    }

    /// f(packet) lane k equals f(lane k) to the bit, for each function of the trait.
    fn same_bits(name: &str, p: impl Fn(F64x4) -> F64x4, s: impl Fn(f64) -> f64) {
        let x = F64x4(lanes());
        let got = p(x);
        for k in 0..LANES {
            assert_eq!(
                got.0[k].to_bits(),
                s(x.0[k]).to_bits(),
                "{name} lane {k}: {} vs {}",
                got.0[k],
                s(x.0[k])
            );
        }
    }

    #[test]
    fn every_lane_is_the_scalar_value() {
        same_bits("sqrt", Real::sqrt, Real::sqrt);
        same_bits("exp", Real::exp, Real::exp);
        same_bits("ln", Real::ln, Real::ln);
        same_bits("erf", Real::erf, Real::erf);
        same_bits(
            "atan2",
            |x| x.atan2(x * 0.5 - 1.0),
            |x| x.atan2(x * 0.5 - 1.0),
        );
        same_bits("powf", |x| x.abs().powf(x), |x| x.abs().powf(x));
        same_bits(
            "arith",
            |x| (x * 3.0 + x / 7.0 - x) / (x - 2.0),
            |x| (x * 3.0 + x / 7.0 - x) / (x - 2.0),
        );
        same_bits("min", |x| x.min(F64x4::from(0.5)), |x| x.min(0.5));
        same_bits("powf_nonneg", |x| x.powf_nonneg(x), |x| x.powf_nonneg(x));
        use crate::math::special_of::SpecialOf;
        same_bits(
            "ln_gamma",
            |x| x.abs().ln_gamma_of(),
            |x| x.abs().ln_gamma_of(),
        );
    }

    #[test]
    fn masks_and_selects_act_lane_by_lane() {
        let x = F64x4(lanes());
        let m = x.gt(0.0);
        assert_eq!(m, M4([true, false, true, true]));
        assert!(m.any() && !m.all());
        assert_eq!((!m).0, [false, true, false, false]);
        assert_eq!((m & x.lt(1.0)).0, [true, false, true, false]);
        assert_eq!((m | x.lt(0.0)).0, [true; 4]);
        let s = F64x4::select(m, x, F64x4::from(-9.0));
        assert_eq!(s.0, [0.3, -9.0, 2.5e-8, 41.0]);
        let n = F64x4([f64::NAN, f64::INFINITY, 1.0, -0.0]);
        assert_eq!(n.is_finite().0, [false, false, true, true]);
    }
}
