//! Smith's Λ for an isotropic slope distribution P22(ρ) (∫ P22 d²slope = 1), by quadrature
//! (used where no closed form exists: the EPD and SGD masking tables).
//!
//! For μ = cot θ_v, Λ(μ) = (1/μ) ∫∫_{x > μ} (x − μ) P22 dx dy. In polar coordinates the
//! inner integral over the angle is 2(√(ρ² − μ²) − μ acos(μ/ρ)); with ρ = μ cosh u:
//!
//! Λ = 2 μ² ∫₀^∞ P22(μ cosh u) cosh u sinh u (sinh u − atan(sinh u)) du,
//!
//! a smooth integrand (the ε^(3/2) behaviour at ρ = μ is absorbed by the substitution).
//!
//! Everything is written over the number type `T` as well (the `_of` functions), with the
//! f64 operations in the f64 order: the quadrature then runs on the same nodes over dual
//! numbers, and the derivative of a tabulated Λ is that of the value computed. Decisions
//! (refining a panel, the integration bounds' search) are taken on the values.

use crate::math::quadrature::{GL8_W, GL8_X};
use crate::math::{Mask, Real};

/// s − atan(s), accurate for small s (its series below 0.05).
#[inline(always)]
fn s_minus_atan_of<T: Real>(s: T) -> T {
    let small = s.lt(0.05);
    let s2 = s * s;
    let series = s
        * s2
        * (T::from(1.0 / 3.0)
            - s2 * (T::from(1.0 / 5.0) - s2 * (T::from(1.0 / 7.0) - s2 * (1.0 / 9.0))));
    if small.all() {
        return series;
    }
    T::select(small, series, s - s.atan())
}

/// ∫₀^{u_max} (μ cosh u)(μ sinh u)(sinh u − atan sinh u) p22(μ cosh u) du over `PANELS`
/// panels to about `rel` relative, where P22 = scale · p22 and p22 is negligible beyond
/// ρ = μ cosh u_max; Λ = 2·scale·this.
pub fn lambda_integral<const PANELS: usize>(
    mu: f64,
    u_max: f64,
    rel: f64,
    p22: impl Fn(f64) -> f64,
) -> f64 {
    lambda_integral_of::<PANELS, f64>(mu, u_max, rel, p22)
}

/// [`lambda_integral`] over `T` (the same nodes and operations).
pub fn lambda_integral_of<const PANELS: usize, T: Real>(
    mu: T,
    u_max: T,
    rel: f64,
    p22: impl Fn(T) -> T,
) -> T {
    // μ is folded into the hyperbolic factors, so nothing overflows for small μ.
    let f = |u: T| {
        let e = u.exp();
        let ch = (e + T::from(1.0) / e) * 0.5;
        let small = u.lt(1e-3);
        let sh = if small.all() {
            u.sinh()
        } else {
            T::select(small, u.sinh(), (e - T::from(1.0) / e) * 0.5)
        };
        let (mch, msh) = (mu * ch, mu * sh);
        let v = mch * msh * s_minus_atan_of(sh) * p22(mch);
        T::select(u.le(0.0), T::from(0.0), v)
    };
    integrate_of::<PANELS, T>(&f, T::from(0.0), u_max, rel)
}

/// u_max = acosh(ρ_max/μ) for ln ρ_max and ln μ (in log form for huge ratios); `None` when
/// ρ_max ≤ μ (then Λ = 0).
pub fn u_max(ln_rho_max: f64, ln_mu: f64) -> Option<f64> {
    let (some, u) = u_max_of(ln_rho_max, ln_mu);
    some.then_some(u)
}

/// [`u_max`] over `T`: where it exists (the mask), and its value there.
#[inline(always)]
pub fn u_max_of<T: Real>(ln_rho_max: T, ln_mu: T) -> (T::Mask, T) {
    let lr = ln_rho_max - ln_mu;
    let far = lr.gt(20.0);
    let u = if far.all() {
        lr + 2f64.ln()
    } else {
        T::select(far, lr + 2f64.ln(), lr.exp().acosh())
    };
    (!ln_rho_max.le(ln_mu), u)
}

/// [`crate::math::quadrature::gl8`] over `T`.
fn gl8_of<T: Real>(f: &impl Fn(T) -> T, a: T, b: T) -> T {
    let (c, h) = ((a + b) * 0.5, (b - a) * 0.5);
    let mut s = T::from(0.0);
    for k in 0..4 {
        s += (f(c - h * GL8_X[k]) + f(c + h * GL8_X[k])) * GL8_W[k];
    }
    s * h
}

/// [`crate::math::quadrature::adaptive`] over `T`: a panel is halved while any lane's halves
/// disagree with it.
fn adaptive_of<T: Real>(f: &impl Fn(T) -> T, a: T, b: T, whole: T, tol: T, depth: u32) -> T {
    let m = (a + b) * 0.5;
    let (l, r) = (gl8_of(f, a, m), gl8_of(f, m, b));
    if depth == 0 || (l + r - whole).abs().le(tol).all() {
        return l + r;
    }
    adaptive_of(f, a, m, l, tol * 0.5, depth - 1) + adaptive_of(f, m, b, r, tol * 0.5, depth - 1)
}

/// [`crate::math::quadrature::integrate`] over `T`: the same panels, nodes and refinements
/// (bit for bit on f64), so over dual numbers the derivative of the computed integral,
/// the moving bounds included.
pub fn integrate_of<const PANELS: usize, T: Real>(f: &impl Fn(T) -> T, a: T, b: T, rel: f64) -> T {
    let h = (b - a) / PANELS as f64;
    let mut coarse = [T::from(0.0); PANELS];
    for (k, c) in coarse.iter_mut().enumerate() {
        *c = gl8_of(f, a + h * k as f64, a + h * (k + 1) as f64);
    }
    let total = coarse.iter().fold(T::from(0.0), |s, &c| s + c);
    // Not positive (or NaN): nothing to refine against.
    if !total.gt(0.0).any() {
        return T::from(0.0);
    }
    let tol = total * rel / PANELS as f64;
    let mut sum = T::from(0.0);
    for (k, c) in coarse.iter().enumerate() {
        sum += adaptive_of(f, a + h * k as f64, a + h * (k + 1) as f64, *c, tol, 12);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dual::Dual;
    use crate::math::quadrature::integrate;

    #[test]
    fn the_generic_quadrature_is_the_f64_one_bit_for_bit() {
        let f = |x: f64| (-x * x).exp() * (1.0 + x).ln();
        for (a, b) in [(0.0, 3.0), (0.2, 0.7), (1.0, 40.0)] {
            let want = integrate::<6>(&f, a, b, 1e-9);
            assert_eq!(
                integrate_of::<6, f64>(&f, a, b, 1e-9).to_bits(),
                want.to_bits()
            );
        }
        assert_eq!(u_max(3.0, 1.0), Some((2f64).exp().acosh()));
        assert_eq!(u_max(1.0, 3.0), None);
    }

    /// d/dk ∫₀^b e^(−k x²) dx and d/db: the quadrature differentiated through its nodes
    /// equals the derivative of the integral, −∫ x² e^(−k x²) and e^(−k b²).
    #[test]
    fn the_quadrature_over_duals_differentiates_the_integral() {
        let (k, b) = (Dual::<2>::variable(0.7, 0), Dual::<2>::variable(1.3, 1));
        let i = integrate_of::<6, Dual<2>>(
            &|x: Dual<2>| (-(k * x * x)).exp(),
            Dual::from(0.0),
            b,
            1e-12,
        );
        let dk = -integrate::<6>(&|x: f64| x * x * (-0.7 * x * x).exp(), 0.0, 1.3, 1e-12);
        assert!((i.d[0] - dk).abs() < 1e-12 * dk.abs(), "{} vs {dk}", i.d[0]);
        let db = (-0.7f64 * 1.3 * 1.3).exp();
        assert!((i.d[1] - db).abs() < 1e-12, "{} vs {db}", i.d[1]);
    }
}
