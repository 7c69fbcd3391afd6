//! Forward-mode dual numbers: a value and its partial derivatives with respect to `N` inputs,
//! carried through every operation by the chain rule (exact to rounding, no step size).
//!
//! The value part of every operation is the f64 operation itself, so a model evaluated over
//! `Dual` gives the bits it gives over `f64`; the partials follow the textbook rules. Where a
//! function has no derivative (|x| at 0, √x at 0, a select's switch point) the one-sided rule
//! of the branch taken is used, as automatic differentiation does (docs/gradients.md).
//!
//! `N` is a const: [`Grad`] (8 partials) is the width the gradient paths use, seeding 8 inputs
//! per pass, so that one instantiation of each model serves any number of parameters.

use crate::math::real::Real;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A value with `N` partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    pub v: f64,
    pub d: [f64; N],
}

/// The dual number of the gradient paths: 8 partials per pass.
pub type Grad = Dual<8>;

impl<const N: usize> Dual<N> {
    /// A constant (every partial 0).
    #[inline(always)]
    pub const fn constant(v: f64) -> Self {
        Dual { v, d: [0.0; N] }
    }
    /// The input number `slot`: partial 1 in its slot, 0 elsewhere (a constant where `slot`
    /// is not below `N`).
    #[inline(always)]
    pub fn variable(v: f64, slot: usize) -> Self {
        let mut d = [0.0; N];
        if slot < N {
            d[slot] = 1.0;
        }
        Dual { v, d }
    }
    /// Input number `index` of a computation whose dual numbers carry the inputs from
    /// `window` on: a variable in slot `index − window`, a constant outside the window.
    #[inline(always)]
    pub fn input(v: f64, index: usize, window: usize) -> Self {
        match index.checked_sub(window) {
            Some(slot) => Dual::variable(v, slot),
            None => Dual::constant(v),
        }
    }
    /// The chain rule for a function of one argument: value `v`, derivative `dv` at self.
    #[inline(always)]
    fn chain(self, v: f64, dv: f64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            *x *= dv;
        }
        Dual { v, d }
    }
    /// a·self' + b·o' with value v.
    #[inline(always)]
    fn combine(self, a: f64, o: Self, b: f64, v: f64) -> Self {
        let mut d = [0.0; N];
        for ((x, &p), &q) in d.iter_mut().zip(&self.d).zip(&o.d) {
            *x = a * p + b * q;
        }
        Dual { v, d }
    }
}

impl<const N: usize> From<f64> for Dual<N> {
    #[inline(always)]
    fn from(v: f64) -> Self {
        Dual::constant(v)
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.combine(1.0, o, 1.0, self.v + o.v)
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.combine(1.0, o, -1.0, self.v - o.v)
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.combine(o.v, o, self.v, self.v * o.v)
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        // (a/b)' = a'/b − a b'/b².
        let r = 1.0 / o.v;
        self.combine(r, o, -self.v * r * r, self.v / o.v)
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.chain(-self.v, -1.0)
    }
}
impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Dual {
            v: self.v + o,
            d: self.d,
        }
    }
}
impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Dual {
            v: self.v - o,
            d: self.d,
        }
    }
}
impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.chain(self.v * o, o)
    }
}
impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self.chain(self.v / o, 1.0 / o)
    }
}

macro_rules! assign_ops {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl<const N: usize> $tr for Dual<N> {
            #[inline(always)]
            fn $f(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    )*};
}
assign_ops!(AddAssign add_assign +, SubAssign sub_assign -, MulAssign mul_assign *, DivAssign div_assign /);

const FRAC_2_SQRT_PI: f64 = std::f64::consts::FRAC_2_SQRT_PI;

impl<const N: usize> Real for Dual<N> {
    type Mask = bool;

    #[inline(always)]
    fn value(self) -> f64 {
        self.v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        self.chain(self.v.ln(), 1.0 / self.v)
    }
    fn powf(self, e: Self) -> Self {
        let v = self.v.powf(e.v);
        if e.d.iter().all(|&x| x == 0.0) {
            // A constant exponent: (aᵉ)' = e a^(e−1) a' (defined at a = 0 for e ≥ 1).
            return self.chain(v, e.v * self.v.powf(e.v - 1.0));
        }
        // (aᵇ)' = aᵇ (b' ln a + b a'/a).
        self.combine(e.v * self.v.powf(e.v - 1.0), e, v * self.v.ln(), v)
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        let dv = if n == 0 {
            0.0
        } else {
            n as f64 * self.v.powi(n - 1)
        };
        self.chain(self.v.powi(n), dv)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }
    #[inline(always)]
    fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }
    #[inline(always)]
    fn tan(self) -> Self {
        let t = self.v.tan();
        self.chain(t, 1.0 + t * t)
    }
    #[inline(always)]
    fn asin(self) -> Self {
        self.chain(self.v.asin(), 1.0 / (1.0 - self.v * self.v).sqrt())
    }
    #[inline(always)]
    fn acos(self) -> Self {
        self.chain(self.v.acos(), -1.0 / (1.0 - self.v * self.v).sqrt())
    }
    #[inline(always)]
    fn atan(self) -> Self {
        self.chain(self.v.atan(), 1.0 / (1.0 + self.v * self.v))
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        // ∂/∂y = x/(x² + y²), ∂/∂x = −y/(x² + y²).
        let r = 1.0 / (x.v * x.v + self.v * self.v);
        self.combine(x.v * r, x, -self.v * r, self.v.atan2(x.v))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // The derivative of |x| at 0 is taken as +1 (the branch x ≥ 0), -0 as −1.
        let s = if self.v.is_sign_negative() { -1.0 } else { 1.0 };
        self.chain(self.v.abs(), s)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        let r = self.v.recip();
        self.chain(r, -r * r)
    }
    #[inline(always)]
    fn erf(self) -> Self {
        let dv = FRAC_2_SQRT_PI * (-self.v * self.v).exp();
        self.chain(crate::math::special::erf(self.v), dv)
    }
    #[inline(always)]
    fn erfc(self) -> Self {
        let dv = -FRAC_2_SQRT_PI * (-self.v * self.v).exp();
        self.chain(crate::math::special::erfc(self.v), dv)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        // f64::min: the other where one is NaN.
        if o.v < self.v || self.v.is_nan() {
            o
        } else {
            self
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if o.v > self.v || self.v.is_nan() {
            o
        } else {
            self
        }
    }
    #[inline(always)]
    fn lt(self, o: impl Into<Self>) -> bool {
        self.v < o.into().v
    }
    #[inline(always)]
    fn le(self, o: impl Into<Self>) -> bool {
        self.v <= o.into().v
    }
    #[inline(always)]
    fn gt(self, o: impl Into<Self>) -> bool {
        self.v > o.into().v
    }
    #[inline(always)]
    fn ge(self, o: impl Into<Self>) -> bool {
        self.v >= o.into().v
    }
    #[inline(always)]
    fn eq(self, o: impl Into<Self>) -> bool {
        self.v == o.into().v
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        self.v.is_finite()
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
        self.chain(self.v.ln_1p(), 1.0 / (1.0 + self.v))
    }
    #[inline(always)]
    fn exp_m1(self) -> Self {
        self.chain(self.v.exp_m1(), self.v.exp())
    }
    #[inline(always)]
    fn sinh(self) -> Self {
        self.chain(self.v.sinh(), self.v.cosh())
    }
    #[inline(always)]
    fn acosh(self) -> Self {
        self.chain(self.v.acosh(), 1.0 / (self.v * self.v - 1.0).sqrt())
    }
    #[inline(always)]
    fn powf_nonneg(self, e: Self) -> Self {
        if self.v > 0.0 {
            return self.powf(e);
        }
        // 0ᵉ is 0 for every e > 0 (1 at e = 0): no partial from the exponent, and
        // e·0^(e−1) (0, 1 or ∞) times only the base's nonzero partials.
        let db = if e.v == 0.0 {
            0.0
        } else {
            e.v * self.v.powf(e.v - 1.0)
        };
        let mut d = [0.0; N];
        for (x, &p) in d.iter_mut().zip(&self.d) {
            if p != 0.0 {
                *x = db * p;
            }
        }
        Dual {
            v: self.v.powf(e.v),
            d,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type D = Dual<2>;

    /// Central differences with Richardson extrapolation (error O(h⁴)).
    fn richardson(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-3 * x.abs().max(1e-3);
        let c = |h: f64| (f(x + h) - f(x - h)) / (2.0 * h);
        (4.0 * c(h / 2.0) - c(h)) / 3.0
    }

    fn check_unary(name: &str, f: impl Fn(D) -> D, g: impl Fn(f64) -> f64, xs: &[f64]) {
        for &x in xs {
            let y = f(D::variable(x, 0));
            assert_eq!(y.v.to_bits(), g(x).to_bits(), "{name}({x}): value bits");
            let want = richardson(&g, x);
            let err = (y.d[0] - want).abs() / want.abs().max(1e-12);
            assert!(err < 1e-7, "{name}'({x}) = {} vs {want}", y.d[0]);
            assert_eq!(y.d[1], 0.0, "{name}: a partial without input");
        }
    }

    #[test]
    fn elementary_functions_have_their_derivatives_and_f64_values() {
        let xs = [0.3, 0.7, 1.9];
        check_unary("sqrt", |x| x.sqrt(), f64::sqrt, &xs);
        check_unary("exp", |x| x.exp(), f64::exp, &xs);
        check_unary("ln", |x| x.ln(), f64::ln, &xs);
        check_unary("sin", |x| x.sin(), f64::sin, &xs);
        check_unary("cos", |x| x.cos(), f64::cos, &xs);
        check_unary("tan", |x| x.tan(), f64::tan, &xs);
        check_unary("atan", |x| x.atan(), f64::atan, &xs);
        check_unary("recip", |x| x.recip(), f64::recip, &xs);
        check_unary("powi3", |x| x.powi(3), |x| x.powi(3), &xs);
        check_unary("powf", |x| x.powf(D::from(2.5)), |x| x.powf(2.5), &xs);
        check_unary("erf", |x| x.erf(), crate::math::special::erf, &xs);
        check_unary("erfc", |x| x.erfc(), crate::math::special::erfc, &xs);
        check_unary("neg abs", |x| (-x).abs(), |x| (-x).abs(), &xs);
        let small = [-0.6, 0.1, 0.8];
        check_unary("asin", |x| x.asin(), f64::asin, &small);
        check_unary("acos", |x| x.acos(), f64::acos, &small);
        let near_zero = [-0.4, 1e-3, 0.6];
        check_unary("ln_1p", |x| x.ln_1p(), f64::ln_1p, &near_zero);
        check_unary("exp_m1", |x| x.exp_m1(), f64::exp_m1, &near_zero);
        check_unary("sinh", |x| x.sinh(), f64::sinh, &near_zero);
        check_unary("acosh", |x| x.acosh(), f64::acosh, &[1.2, 2.0, 30.0]);
    }

    #[test]
    fn binary_operations_follow_the_product_and_quotient_rules() {
        let (a, b) = (D::variable(1.3, 0), D::variable(0.4, 1));
        let q = a / b;
        assert_eq!(q.v, 1.3 / 0.4);
        assert!((q.d[0] - 1.0 / 0.4).abs() < 1e-15);
        assert!((q.d[1] + 1.3 / (0.4 * 0.4)).abs() < 1e-14);
        let p = a * b - a;
        assert_eq!(p.d, [0.4 - 1.0, 1.3]);
        let t = b.atan2(a);
        let r = 1.3 * 1.3 + 0.4 * 0.4;
        assert!((t.d[0] + 0.4 / r).abs() < 1e-15 && (t.d[1] - 1.3 / r).abs() < 1e-15);
        let e = a.powf(b);
        let want = [0.4 * 1.3f64.powf(-0.6), 1.3f64.powf(0.4) * 1.3f64.ln()];
        assert!((e.d[0] - want[0]).abs() < 1e-15 && (e.d[1] - want[1]).abs() < 1e-15);
    }

    #[test]
    fn a_planted_wrong_rule_is_caught() {
        // The same check as above on a deliberately wrong derivative (sin' = sin) must fail.
        let wrong = |x: D| x.chain(x.v.sin(), x.v.sin());
        let caught = std::panic::catch_unwind(|| check_unary("bad", wrong, f64::sin, &[0.7]));
        assert!(caught.is_err());
    }

    #[test]
    fn min_max_and_select_take_the_chosen_branch_derivative() {
        let (a, b) = (D::variable(1.0, 0), D::variable(2.0, 1));
        assert_eq!(a.max(b).d, [0.0, 1.0]);
        assert_eq!(a.min(b).d, [1.0, 0.0]);
        assert_eq!(D::from(f64::NAN).max(a).d, [1.0, 0.0]);
        assert_eq!(D::select(a.lt(b), a, b).d, [1.0, 0.0]);
        assert_eq!(Dual::<2>::variable(3.0, 5).d, [0.0, 0.0]);
    }

    #[test]
    fn log_and_exp_near_zero_and_powers_of_a_nonnegative_base() {
        let xs = [1e-9, 0.3, 1.9];
        check_unary("ln_1p", |x| x.ln_1p(), f64::ln_1p, &xs);
        check_unary("exp_m1", |x| x.exp_m1(), f64::exp_m1, &[-0.4, 1e-9, 1.9]);
        let e = D::from(2.5);
        check_unary(
            "powf_nonneg",
            |x| x.powf_nonneg(e),
            |x| x.powf(2.5),
            &[0.3, 0.7, 1.9],
        );
        // In the exponent, away from a zero base: (aᵉ)' = aᵉ ln a.
        check_unary(
            "powf_nonneg e",
            |e| D::from(0.7).powf_nonneg(e),
            |e| 0.7f64.powf(e),
            &xs,
        );
        // A base at 0: the value's bits, partials 0 (not NaN) from the exponent and from a
        // base without partials, e·0^(e−1)·a' from a base with one.
        let n = D::variable(3.0, 1);
        let clamped = D::from(0.0).powf_nonneg(n);
        assert_eq!((clamped.v, clamped.d), (0.0, [0.0, 0.0]));
        let one = D::from(0.0).powf_nonneg(D::variable(0.0, 1));
        assert_eq!((one.v, one.d), (1.0, [0.0, 0.0]));
        let linear = D::variable(0.0, 0).powf_nonneg(D::from(1.0));
        assert_eq!((linear.v, linear.d), (0.0, [1.0, 0.0]));
        assert_eq!(
            (-0.0f64).powf_nonneg(3.0).to_bits(),
            (-0.0f64).powf(3.0).to_bits()
        );
    }
}
